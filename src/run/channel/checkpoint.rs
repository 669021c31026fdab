//! The checkpoint of a channel run (one deterministic member): the SPH state, the clock,
//! kick–drift–kick's cached forces, and everything recorded at the outputs so far, in one
//! HDF5 file written atomically (docs/output.md).

use super::profiles::ProfileFrame;
use super::{Frames, ProfileError};
use crate::config::Loaded;
use crate::io::h5::{Dataset, RunFile};
use anyhow::{anyhow, bail, Result};
use std::path::Path;

/// A channel run between two steps.
#[derive(Default)]
pub struct ChannelState {
    pub t: f64,
    pub steps: u64,
    pub evaluations: u64,
    /// Fluid particles put back above the reflection plane so far.
    pub reflections: u64,
    pub y: Vec<f64>,
    pub cached_y: Vec<f64>,
    pub rates: Vec<f64>,
    pub frames: Frames,
    pub errors: Vec<ProfileError>,
    pub profiles: Vec<ProfileFrame>,
}

/// Values per profile frame: time, u*, bulk (4), then six profiles of `nb` bins.
fn frame_len(nb: usize) -> usize {
    4 + 6 * nb
}

/// Write `s` with the integrator's split cache `(cached_y, rates)`, the drift
/// evaluations and the wall reflections so far (the live values; `s`'s own fields for
/// them are what `read` fills).
pub fn write(
    path: &Path,
    loaded: &Loaded,
    s: &ChannelState,
    bins: usize,
    cache: (&[f64], &[f64]),
    (evaluations, reflections): (u64, u64),
) -> Result<()> {
    let mut f = RunFile::new(&loaded.resolved, "poiseuille", loaded.spec.ensemble.seed);
    f.string_attrs.push((
        "kind".into(),
        crate::run::homogeneous::checkpoint::KIND.into(),
    ));
    let nt = s.frames.time.len();
    f.push(Dataset::f64("/times", vec![nt], s.frames.time.clone()));
    f.push(Dataset::f64("/channel/t", vec![1], vec![s.t]));
    f.push(Dataset::u64(
        "/channel/steps",
        vec![3],
        vec![s.steps, evaluations, reflections],
    ));
    for (name, v) in [
        ("y", &s.y[..]),
        ("cached_y", cache.0),
        ("rates", cache.1),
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
    f.write_checkpoint(path)
}

pub fn read(file: &hdf5::File, shown: &str) -> Result<ChannelState> {
    let f64s = |p: &str| crate::io::h5::read_all::<f64>(file, p, shown);
    let steps = crate::io::h5::read_all::<u64>(file, "channel/steps", shown)?;
    let t = f64s("channel/t")?;
    if !(2..=3).contains(&steps.len()) || t.len() != 1 {
        bail!("{shown}: a damaged checkpoint (channel/steps, channel/t)");
    }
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
            ProfileFrame {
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
    Ok(ChannelState {
        t: t[0],
        steps: steps[0],
        evaluations: steps[1],
        // Checkpoints written before the count was kept have two entries.
        reflections: steps.get(2).copied().unwrap_or(0),
        y: f64s("channel/y")?,
        cached_y: f64s("channel/cached_y")?,
        rates: f64s("channel/rates")?,
        frames: Frames {
            time: f64s("times")?,
            position: f64s("channel/frames/position")?,
            velocity: f64s("channel/frames/velocity")?,
            nu_t: f64s("channel/frames/nu_t")?,
        },
        errors,
        profiles,
    })
}
