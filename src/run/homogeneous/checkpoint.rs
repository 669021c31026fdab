//! The checkpoint of a homogeneous Langevin ensemble: one HDF5 file, written atomically,
//! holding the resolved configuration and every member's resumable state
//! ([`MemberRun`]): clock, step count, `u'`, the xoshiro256++ state of its stream, the eps
//! it carries, and its record at the outputs reached (docs/output.md).

use super::member::MemberRun;
use super::STATE_LEN;
use crate::config::Loaded;
use crate::io::h5::{Dataset, RunFile};
use crate::scene::homogeneous::MemberState;
use anyhow::{bail, Result};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;

/// Marks the file as a checkpoint (root attribute `kind`).
pub const KIND: &str = "langevin-sph checkpoint";

pub(crate) fn rng_state(g: &Xoshiro256PlusPlus) -> [u64; 4] {
    let v = serde_json::to_value(g).expect("the generator serialises");
    serde_json::from_value(v["s"].clone()).expect("xoshiro256++ holds four words")
}

pub(crate) fn rng_from(s: [u64; 4]) -> Result<Xoshiro256PlusPlus> {
    Ok(serde_json::from_value(serde_json::json!({ "s": s }))?)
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
        "/members/rng",
        vec![m, 4],
        runs.iter().flat_map(|r| rng_state(&r.rng)).collect(),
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
    let (t, step, eps, outputs, rng) = (
        f64s("members/t")?,
        u64s("members/step")?,
        f64s("members/eps")?,
        u64s("members/outputs")?,
        u64s("members/rng")?,
    );
    let velocity = f64s("members/velocity")?;
    let states = f64s("members/state")?;
    let m = index.len();
    let nt = times.len();
    if [t.len(), step.len(), eps.len(), outputs.len()]
        .iter()
        .any(|&l| l != m)
        || rng.len() != 4 * m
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
            rng: rng_from(std::array::from_fn(|k| rng[4 * i + k]))?,
            eps: eps[i],
            states: recorded,
            velocities,
            failure: None,
        });
    }
    Ok(members)
}
