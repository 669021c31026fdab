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
    // The viscous operator's error (turbulent channel: `nb` bins; empty rows for a
    // laminar one).
    let ve = s.profiles.first().map_or(0, |p| p.viscous_error.len());
    f.push(Dataset::f64(
        "/channel/viscous_error",
        vec![s.profiles.len(), ve],
        s.profiles
            .iter()
            .flat_map(|p| p.viscous_error.iter().copied())
            .collect(),
    ));
    // The model's stress on the mean profile (the same shape).
    let mp = s.profiles.first().map_or(0, |p| p.mean_profile.len());
    f.push(Dataset::f64(
        "/channel/mean_profile_stress",
        vec![s.profiles.len(), mp],
        s.profiles
            .iter()
            .flat_map(|p| p.mean_profile.iter().copied())
            .collect(),
    ));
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
    // Absent from a checkpoint written before it was recorded: NaN there.
    let pair: Option<(usize, Vec<f64>)> = file.dataset("channel/pair_flux").ok().and_then(|d| {
        let w = d.shape().get(1).copied().unwrap_or(0);
        d.read_raw::<f64>().ok().map(|v| (w, v))
    });
    let scale: Option<(usize, Vec<f64>)> =
        file.dataset("channel/particle_scale").ok().and_then(|d| {
            let w = d.shape().get(1).copied().unwrap_or(0);
            d.read_raw::<f64>().ok().map(|v| (w, v))
        });
    let viscous: Option<(usize, Vec<f64>)> =
        file.dataset("channel/viscous_error").ok().and_then(|d| {
            let w = d.shape().get(1).copied().unwrap_or(0);
            d.read_raw::<f64>().ok().map(|v| (w, v))
        });
    let mean_profile: Option<(usize, Vec<f64>)> = file
        .dataset("channel/mean_profile_stress")
        .ok()
        .and_then(|d| {
            let w = d.shape().get(1).copied().unwrap_or(0);
            d.read_raw::<f64>().ok().map(|v| (w, v))
        });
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
            let viscous_error = match &viscous {
                Some((w, p)) if *w == nb && p.len() >= (t + 1) * w => {
                    p[t * w..(t + 1) * w].to_vec()
                }
                _ if pair.is_empty() => Vec::new(),
                // Absent from a checkpoint written before it was recorded: NaN there.
                _ => vec![f64::NAN; nb],
            };
            let mean_profile = match &mean_profile {
                Some((w, p)) if *w == nb && p.len() >= (t + 1) * w => {
                    p[t * w..(t + 1) * w].to_vec()
                }
                _ if pair.is_empty() => Vec::new(),
                // Absent from a checkpoint written before it was recorded: NaN there.
                _ => vec![f64::NAN; nb],
            };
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
