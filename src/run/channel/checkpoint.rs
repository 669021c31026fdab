//! The checkpoint of a channel run (one deterministic member): the member's state in the
//! one format of [`crate::run::members::checkpoint`] (the SPH state, the clock,
//! kick–drift–kick's cached forces, the counters), and everything recorded at the outputs
//! so far (`/channel`), in one HDF5 file written atomically (docs/output.md).

use super::profiles::ProfileFrame;
use super::{Frames, ProfileError};
use crate::io::h5::{Dataset, RunFile};
use crate::run::members::{self, Snapshot};
use anyhow::{anyhow, Result};

/// What a channel run recorded at its outputs.
#[derive(Default)]
pub struct ChannelRecords {
    pub frames: Frames,
    pub errors: Vec<ProfileError>,
    pub profiles: Vec<ProfileFrame>,
}

/// A channel run between two steps.
pub type ChannelState = Snapshot<ChannelRecords>;

/// Values per profile frame: time, u*, bulk (4), then six profiles of `nb` bins.
fn frame_len(nb: usize) -> usize {
    4 + 6 * nb
}

/// Write the channel state `s` (profiles of `bins` bins) to `path`.
pub fn write(
    path: &std::path::Path,
    loaded: &crate::run::Loaded,
    s: &ChannelState,
    bins: usize,
) -> Result<()> {
    members::checkpoint::write(path, loaded, "poiseuille", &s.members, |f| {
        push(f, &s.record, bins)
    })
}

/// Push the records `s` (profiles of `bins` bins) into a checkpoint.
pub fn push(f: &mut RunFile, s: &ChannelRecords, bins: usize) {
    f.string_attrs.push(("driver".into(), "channel".into()));
    members::push_times(f, &s.frames.time);
    for (name, v) in [
        ("frames/position", &s.frames.position),
        ("frames/velocity", &s.frames.velocity),
        ("frames/nu_t", &s.frames.nu_t),
    ] {
        f.push(Dataset::f64(
            format!("/channel/{name}"),
            vec![v.len()],
            v.to_vec(),
        ));
    }
    f.push(Dataset::f64(
        "/channel/errors",
        vec![s.errors.len(), 3],
        s.errors
            .iter()
            .flat_map(|e| [e.time, e.rel_l2, e.rel_max])
            .collect(),
    ));
    let mut pf = Vec::with_capacity(s.profiles.len() * frame_len(bins));
    for p in &s.profiles {
        pf.extend([p.time, p.u_star[0], p.u_star[1], p.bulk]);
        for v in [&p.u, &p.u_ref, &p.nu_t, &p.viscous, &p.eddy, &p.total] {
            assert_eq!(v.len(), bins, "a profile of {} bins", v.len());
            pf.extend_from_slice(v);
        }
    }
    f.push(Dataset::f64(
        "/channel/profiles",
        vec![s.profiles.len(), frame_len(bins)],
        pf,
    ));
    // The pair forces' momentum flux (turbulent channel: the bins', then the two
    // walls'; empty rows for a laminar one).
    let pw = s
        .profiles
        .first()
        .map_or(0, |p| p.pair.len() + 2 * usize::from(!p.pair.is_empty()));
    f.push(Dataset::f64(
        "/channel/pair_flux",
        vec![s.profiles.len(), pw],
        s.profiles
            .iter()
            .flat_map(|p| {
                let walls = if p.pair.is_empty() {
                    &[][..]
                } else {
                    &p.pair_wall[..]
                };
                p.pair.iter().chain(walls).copied().collect::<Vec<f64>>()
            })
            .collect(),
    ));
    // The particle-scale profiles (turbulent channel: three of `nb` bins; empty rows for
    // a laminar one).
    let ps = s
        .profiles
        .first()
        .map_or(0, |p| 3 * p.particle_scale[0].len());
    f.push(Dataset::f64(
        "/channel/particle_scale",
        vec![s.profiles.len(), ps],
        s.profiles
            .iter()
            .flat_map(|p| {
                p.particle_scale
                    .iter()
                    .flatten()
                    .copied()
                    .collect::<Vec<f64>>()
            })
            .collect(),
    ));
    // Per bin (turbulent channel: `nb` bins; empty rows for a laminar one): the viscous
    // operator's error and the model's stress on the mean profile.
    let per_bin = |name: &str, get: fn(&ProfileFrame) -> &[f64]| {
        let width = s.profiles.first().map_or(0, |p| get(p).len());
        Dataset::f64(
            name,
            vec![s.profiles.len(), width],
            s.profiles
                .iter()
                .flat_map(|p| get(p).iter().copied())
                .collect(),
        )
    };
    f.push(per_bin("/channel/viscous_error", |p| &p.viscous_error));
    f.push(per_bin("/channel/mean_profile_stress", |p| &p.mean_profile));
}

pub fn read(file: &hdf5::File, shown: &str) -> Result<ChannelState> {
    let f64s = |p: &str| crate::io::h5::read_all::<f64>(file, p, shown);
    let members = members::checkpoint::read(file, shown, false)?;
    let errors = f64s("channel/errors")?
        .chunks_exact(3)
        .map(|e| ProfileError {
            time: e[0],
            rel_l2: e[1],
            rel_max: e[2],
        })
        .collect();
    let pd = file
        .dataset("channel/profiles")
        .map_err(|e| anyhow!("{shown}: channel/profiles: {e}"))?;
    let width = pd.shape().get(1).copied().unwrap_or(4);
    let nb = width.saturating_sub(4) / 6;
    // Each optional dataset with its row width; absent from a checkpoint written before
    // it was recorded (NaN there).
    let rows = |name: &str| -> Option<(usize, Vec<f64>)> {
        file.dataset(name).ok().and_then(|d| {
            let w = d.shape().get(1).copied().unwrap_or(0);
            d.read_raw::<f64>().ok().map(|v| (w, v))
        })
    };
    let pair = rows("channel/pair_flux");
    let scale = rows("channel/particle_scale");
    let viscous = rows("channel/viscous_error");
    let mean_profile = rows("channel/mean_profile_stress");
    let profiles = pd
        .read_raw::<f64>()?
        .chunks_exact(width.max(1))
        .enumerate()
        .map(|(t, c)| {
            let v = |k: usize| c[4 + k * nb..4 + (k + 1) * nb].to_vec();
            let (pair, pair_wall) = match &pair {
                Some((w, p)) if *w == nb + 2 && p.len() >= (t + 1) * w => {
                    let row = &p[t * w..(t + 1) * w];
                    (row[..nb].to_vec(), [row[nb], row[nb + 1]])
                }
                Some((0, _)) => (Vec::new(), [f64::NAN; 2]),
                _ => (vec![f64::NAN; nb], [f64::NAN; 2]),
            };
            let particle_scale = match &scale {
                Some((w, p)) if *w == 3 * nb && p.len() >= (t + 1) * w => {
                    let row = &p[t * w..(t + 1) * w];
                    std::array::from_fn(|k| row[k * nb..(k + 1) * nb].to_vec())
                }
                Some((0, _)) => [Vec::new(), Vec::new(), Vec::new()],
                // Absent from a checkpoint written before it was recorded: NaN there
                // (a laminar checkpoint's frames have no pair flux either).
                _ if pair.is_empty() => [Vec::new(), Vec::new(), Vec::new()],
                _ => std::array::from_fn(|_| vec![f64::NAN; nb]),
            };
            // One value a bin: empty for a laminar frame (no pair flux either), NaN where
            // a checkpoint written before it was recorded lacks it.
            let bin_row = |rows: &Option<(usize, Vec<f64>)>| match rows {
                Some((w, p)) if *w == nb && p.len() >= (t + 1) * w => {
                    p[t * w..(t + 1) * w].to_vec()
                }
                _ if pair.is_empty() => Vec::new(),
                _ => vec![f64::NAN; nb],
            };
            let (viscous_error, mean_profile) = (bin_row(&viscous), bin_row(&mean_profile));
            ProfileFrame {
                mean_profile,
                viscous_error,
                particle_scale,
                pair,
                pair_wall,
                time: c[0],
                u_star: [c[1], c[2]],
                bulk: c[3],
                u: v(0),
                u_ref: v(1),
                nu_t: v(2),
                viscous: v(3),
                eddy: v(4),
                total: v(5),
            }
        })
        .collect();
    Ok(Snapshot {
        members,
        record: ChannelRecords {
            frames: Frames {
                time: f64s("times")?,
                position: f64s("channel/frames/position")?,
                velocity: f64s("channel/frames/velocity")?,
                nu_t: f64s("channel/frames/nu_t")?,
            },
            errors,
            profiles,
        },
    })
}
