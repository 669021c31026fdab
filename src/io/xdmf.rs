//! `run.xmf`: an XDMF sidecar of `run.h5`, so that ParaView opens each stored member's
//! particles as a time series with no conversion: a temporal collection per member, one
//! grid of poly-vertices per output time, geometry from `position` (or, for homogeneous
//! members, whose particles carry velocities only, from `velocity`: the particles in
//! velocity space), and as point data the velocity, the particle kind and every other
//! per-particle field `[T, N]` the member stores. Each grid reads its time slice by an
//! HDF5 hyperslab; no data is copied.

use super::h5::{Data, Dataset, RunFile};
use std::fmt::Write as _;

fn dims(shape: &[usize]) -> String {
    shape
        .iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// A hyperslab of dataset `path` (shape `shape`) from `start` with `count`, stride 1.
fn slab(h5: &str, path: &str, shape: &[usize], start: &[usize], count: &[usize]) -> String {
    let out: Vec<usize> = count.iter().copied().filter(|&c| c != 1).collect();
    let out = if out.is_empty() { vec![1] } else { out };
    let ones = vec![1; shape.len()];
    format!(
        "<DataItem ItemType=\"HyperSlab\" Dimensions=\"{}\" Type=\"HyperSlab\">\
<DataItem Dimensions=\"3 {}\" Format=\"XML\">{} {} {}</DataItem>\
<DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{h5}:{path}</DataItem>\
</DataItem>",
        dims(&out),
        shape.len(),
        dims(start),
        dims(&ones),
        dims(count),
        dims(shape),
    )
}

/// The XDMF text for `file`, whose HDF5 file is named `h5` (relative to the `.xmf`).
/// `None` when the file stores no member particles.
pub fn xdmf(file: &RunFile, h5: &str) -> Option<String> {
    let find = |p: &str| file.datasets.iter().find(|d| d.path == p);
    let kind = find("/particles/kind");
    let mut members: Vec<usize> = file
        .datasets
        .iter()
        .filter_map(|d| {
            d.path
                .strip_prefix("/members/")?
                .split('/')
                .next()?
                .parse()
                .ok()
        })
        .collect();
    members.sort_unstable();
    members.dedup();
    let mut x = String::from("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n");
    let mut grids = 0;
    for m in members {
        let base = format!("/members/{m}");
        let (Some(time), Some(vel)) = (
            find(&format!("{base}/time")),
            find(&format!("{base}/velocity")),
        ) else {
            continue;
        };
        let Data::F64(times) = &time.data else {
            continue;
        };
        let pos = find(&format!("{base}/position"));
        let geo: &Dataset = pos.unwrap_or(vel);
        let (t, n, d) = (geo.shape[0], geo.shape[1], geo.shape[2]);
        let fields: Vec<&Dataset> = file
            .datasets
            .iter()
            .filter(|f| {
                f.path.starts_with(&format!("{base}/")) && f.shape.len() == 2 && f.shape == [t, n]
            })
            .collect();
        let _ = writeln!(
            x,
            "<Grid Name=\"member {m}\" GridType=\"Collection\" CollectionType=\"Temporal\">"
        );
        for (i, tv) in times.iter().enumerate().take(t) {
            grids += 1;
            let _ = writeln!(x, "<Grid Name=\"member {m} t={tv}\" GridType=\"Uniform\">");
            let _ = writeln!(x, "<Time Value=\"{tv}\"/>");
            let _ = writeln!(
                x,
                "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\"/>"
            );
            let gt = if d == 2 { "XY" } else { "XYZ" };
            let _ = writeln!(
                x,
                "<Geometry GeometryType=\"{gt}\">{}</Geometry>",
                slab(h5, &geo.path, &geo.shape, &[i, 0, 0], &[1, n, d])
            );
            // Velocity components as scalars (a 2-D vector is not an XDMF vector).
            let c = vel.shape[2];
            for k in 0..c {
                let _ = writeln!(
                    x,
                    "<Attribute Name=\"velocity_{}\" AttributeType=\"Scalar\" Center=\"Node\">{}</Attribute>",
                    ["x", "y", "z"][k],
                    slab(h5, &vel.path, &vel.shape, &[i, 0, k], &[1, n, 1])
                );
            }
            if let Some(kd) = kind.filter(|k| k.shape == [n]) {
                let _ = writeln!(
                    x,
                    "<Attribute Name=\"kind\" AttributeType=\"Scalar\" Center=\"Node\">\
<DataItem Dimensions=\"{n}\" NumberType=\"UChar\" Precision=\"1\" Format=\"HDF\">{h5}:{}</DataItem></Attribute>",
                    kd.path
                );
            }
            for f in &fields {
                let name = f.path.rsplit('/').next().unwrap_or("field");
                let _ = writeln!(
                    x,
                    "<Attribute Name=\"{name}\" AttributeType=\"Scalar\" Center=\"Node\">{}</Attribute>",
                    slab(h5, &f.path, &f.shape, &[i, 0], &[1, n])
                );
            }
            x.push_str("</Grid>\n");
        }
        x.push_str("</Grid>\n");
    }
    x.push_str("</Domain>\n</Xdmf>\n");
    (grids > 0).then_some(x)
}
