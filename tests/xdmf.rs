//! `run.xmf` (ParaView's view of `run.h5`): every dataset it references exists with the
//! stated shape, every hyperslab lies inside its dataset, and there is one grid per stored
//! frame of each member, for a channel and a homogeneous run.

mod common;
use std::path::Path;

/// `(attribute value)` of `name="..."` in `tag`.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let k = format!("{name}=\"");
    let i = tag.find(&k)? + k.len();
    Some(&tag[i..i + tag[i..].find('"')?])
}

fn numbers(s: &str) -> Vec<usize> {
    s.split_whitespace().map(|x| x.parse().unwrap()).collect()
}

fn check(dir: &Path, members: usize) -> usize {
    let xmf = std::fs::read_to_string(dir.join("run.xmf")).unwrap();
    let h5 = hdf5::File::open(dir.join("run.h5")).unwrap();
    let mut checked = 0;
    // Each hyperslab: the selection (start, stride, count) then the dataset.
    for (i, _) in xmf.match_indices("<DataItem Dimensions=\"") {
        let tag = &xmf[i..i + xmf[i..].find('>').unwrap()];
        let body_start = i + tag.len() + 1;
        let body = &xmf[body_start..body_start + xmf[body_start..].find('<').unwrap()];
        let shape = numbers(attr(tag, "Dimensions").unwrap());
        if attr(tag, "Format") == Some("HDF") {
            let path = body.strip_prefix("run.h5:").expect("relative to run.h5");
            let d = h5.dataset(path).unwrap_or_else(|e| panic!("{path}: {e}"));
            assert_eq!(d.shape(), shape, "{path}");
            checked += 1;
        }
    }
    for (i, _) in xmf.match_indices("Format=\"XML\">") {
        let s = i + "Format=\"XML\">".len();
        let sel = numbers(&xmf[s..s + xmf[s..].find('<').unwrap()]);
        let rank = sel.len() / 3;
        // The dataset follows the selection.
        let rest = &xmf[s..];
        let j = rest.find("Format=\"HDF\">run.h5:").unwrap();
        let tag_start = rest[..j].rfind("<DataItem").unwrap();
        let shape = numbers(attr(&rest[tag_start..j + 10], "Dimensions").unwrap());
        for k in 0..rank {
            let (start, count) = (sel[k], sel[2 * rank + k]);
            assert!(start + count <= shape[k], "{sel:?} outside {shape:?}");
        }
    }
    let grids = xmf.matches("GridType=\"Uniform\"").count();
    let collections = xmf.matches("CollectionType=\"Temporal\"").count();
    assert_eq!(collections, members);
    let mut frames = 0;
    for m in 0..members {
        frames += h5.dataset(&format!("/members/{m}/time")).unwrap().shape()[0];
    }
    assert_eq!(grids, frames);
    checked
}

fn run(file: &str, sets: &[&str], out: &Path) {
    let o = common::run_cli(file, sets, &[], out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_sidecar_references_what_run_h5_holds() {
    let dir = tempfile::tempdir().unwrap();
    let channel = dir.path().join("channel");
    run(
        "channel-mixing-length.toml",
        &[
            "scene.nx=20",
            "time.end=0.02",
            "time.output_every=0.01",
            "output.average_from=0",
        ],
        &channel,
    );
    // Geometry, two velocity components and nu_t per frame, the kind once per frame.
    assert!(check(&channel, 1) >= 2 * 5);
    assert!(std::fs::read_to_string(channel.join("run.xmf"))
        .unwrap()
        .contains("\"nu_t\""));
    let homogeneous = dir.path().join("homogeneous");
    run(
        "frozen-ou.toml",
        &[
            "time.end=10",
            "scene.particles=100",
            "ensemble.members=4",
            "ensemble.store_members=2",
        ],
        &homogeneous,
    );
    assert!(check(&homogeneous, 2) > 0);
}
