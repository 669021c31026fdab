//! The checkpoint of a homogeneous Langevin ensemble: one HDF5 file, written atomically,
//! holding the resolved configuration and every member's resumable state
//! ([`MemberRun`]): clock, step count, `u'`, its Wiener process (key, refinement, steps), the eps
//! it carries, and its record at the outputs reached (docs/output.md).

use super::member::MemberRun;
use super::STATE_LEN;
use crate::config::Loaded;
use crate::io::h5::{Dataset, RunFile};
use crate::scene::homogeneous::MemberState;
use crate::sde::Brownian;
use anyhow::{anyhow, bail, Result};
use std::path::Path;

/// Marks the file as a checkpoint (root attribute `kind`).
pub const KIND: &str = "langevin-sph checkpoint";

/// Every member's Wiener process from the `[M, 3]` dataset `path` (key, refinement,
/// steps); a checkpoint written before the integrator owned the noise has none.
pub(crate) fn noise_states(f: &hdf5::File, shown: &str, path: &str) -> Result<Vec<Brownian>> {
    if f.dataset(path).is_err() {
        bail!(
            "{shown}: no {path}: a checkpoint written by an earlier version (members drew their normals from a generator's state); it cannot be continued with the same increments: re-run it"
        );
    }
    let v = crate::io::h5::read_all::<u64>(f, path, shown)?;
    if v.len() % 3 != 0 {
        bail!("{shown}: {path} holds {} values, not 3 per member", v.len());
    }
    v.chunks_exact(3)
        .map(|s| {
            Brownian::from_state([s[0], s[1], s[2]]).map_err(|e| anyhow!("{shown}: {path}: {e}"))
        })
        .collect()
}

/// Write every member's state to `path` (a temporary file renamed into place).
pub fn write(path: &Path, loaded: &Loaded, runs: &[MemberRun]) -> Result<()> {
    let m = runs.len();
    let n3 = runs.first().map_or(0, |r| r.y.len());
    let nt = runs.iter().map(|r| r.states.len()).max().unwrap_or(0);
    let mut f = RunFile::new(&loaded.resolved, "homogeneous", loaded.spec.ensemble.seed);
    f.string_attrs.push(("kind".into(), KIND.into()));
    f.u64_attrs.push((
        "first_member".into(),
        loaded.spec.ensemble.first_member as u64,
    ));
    f.push(Dataset::f64(
        "/times",
        vec![nt],
        loaded.spec.time.outputs()[..nt].to_vec(),
    ));
    f.push(Dataset::u64(
        "/members/index",
        vec![m],
        runs.iter().map(|r| r.index as u64).collect(),
    ));
    f.push(Dataset::f64(
        "/members/t",
        vec![m],
        runs.iter().map(|r| r.t).collect(),
    ));
    f.push(Dataset::u64(
        "/members/step",
        vec![m],
        runs.iter().map(|r| r.step).collect(),
    ));
    f.push(Dataset::f64(
        "/members/eps",
        vec![m],
        runs.iter().map(|r| r.eps).collect(),
    ));
    f.push(Dataset::u64(
        "/members/outputs",
        vec![m],
        runs.iter().map(|r| r.states.len() as u64).collect(),
    ));
    f.push(Dataset::u64(
        "/members/noise",
        vec![m, 3],
        runs.iter().flat_map(|r| r.noise.state()).collect(),
    ));
    f.push(Dataset::f64(
        "/members/velocity",
        vec![m, n3 / 3, 3],
        runs.iter().flat_map(|r| r.y.iter().copied()).collect(),
    ));
    let mut states = vec![f64::NAN; m * nt * STATE_LEN];
    for (i, r) in runs.iter().enumerate() {
        for (t, st) in r.states.iter().enumerate() {
            states[(i * nt + t) * STATE_LEN..(i * nt + t + 1) * STATE_LEN]
                .copy_from_slice(&st.pack());
        }
        if let Some(v) = &r.velocities {
            f.push(Dataset::f64(
                format!("/stored/{}/velocity", r.index),
                vec![v.len() / n3.max(1), n3 / 3, 3],
                v.clone(),
            ));
        }
    }
    f.push(Dataset::f64(
        "/members/state",
        vec![m, nt, STATE_LEN],
        states,
    ));
    f.write_checkpoint(path)
}

/// The members of the checkpoint `file` (opened, its kind and configuration checked by
/// [`crate::run::resumable`]); `shown` names it in errors.
pub fn read(f: &hdf5::File, shown: &str) -> Result<Vec<MemberRun>> {
    let u64s = |p: &str| crate::io::h5::read_all::<u64>(f, p, shown);
    let f64s = |p: &str| crate::io::h5::read_all::<f64>(f, p, shown);
    let times = f64s("times")?;
    let index = u64s("members/index")?;
    let noise = noise_states(f, shown, "members/noise")?;
    let (t, step, eps, outputs) = (
        f64s("members/t")?,
        u64s("members/step")?,
        f64s("members/eps")?,
        u64s("members/outputs")?,
    );
    let velocity = f64s("members/velocity")?;
    let states = f64s("members/state")?;
    let m = index.len();
    let nt = times.len();
    if [t.len(), step.len(), eps.len(), outputs.len()]
        .iter()
        .any(|&l| l != m)
        || noise.len() != m
        || states.len() != m * nt * STATE_LEN
        || (m > 0 && velocity.len() % m != 0)
    {
        bail!("{shown}: the member datasets disagree in shape (a damaged checkpoint)");
    }
    let n3 = velocity.len().checked_div(m).unwrap_or(0);
    let mut members = Vec::with_capacity(m);
    for i in 0..m {
        let recorded = (0..outputs[i] as usize)
            .map(|k| MemberState::unpack(&states[(i * nt + k) * STATE_LEN..]))
            .collect();
        let stored =
            f.link_exists("stored") && f.group("stored")?.link_exists(&index[i].to_string());
        let velocities = stored
            .then(|| f64s(&format!("stored/{}/velocity", index[i])))
            .transpose()?;
        members.push(MemberRun {
            index: index[i] as usize,
            t: t[i],
            step: step[i],
            y: velocity[i * n3..(i + 1) * n3].to_vec(),
            noise: noise[i].clone(),
            eps: eps[i],
            states: recorded,
            velocities,
            failure: None,
        });
    }
    Ok(members)
}
