//! The one checkpoint format of every scene's members: per member its index, clock and
//! step count, state, Wiener process (key, refinement, steps; none for a member without
//! noise), the splitting's first-same-as-last cache, the fields its system carries into
//! the next step, and its counters, under `/members` (docs/output.md). What a scene
//! records at the outputs goes beside it, in the scene's own group.

use crate::io::h5::{read_all, Dataset, RunFile};
use crate::run::Loaded;
use crate::sde::Brownian;
use anyhow::{anyhow, bail, Result};

/// One member between two steps, as a checkpoint keeps it.
#[derive(Clone, Debug, Default)]
pub struct MemberState {
    /// Index in the whole ensemble.
    pub index: usize,
    pub t: f64,
    pub steps: u64,
    pub y: Vec<f64>,
    pub noise: Option<Brownian>,
    /// Kick–drift–kick's cached state and rates (empty for the other schemes).
    pub cached_y: Vec<f64>,
    pub rates: Vec<f64>,
    /// What the system carries from its last evaluation into the next step.
    pub carried: Vec<f64>,
    /// The system's counters (drift evaluations, wall reflections).
    pub counters: [u64; 2],
}

/// `rows` as one `[M, width]` dataset (every row the same length).
pub fn matrix(path: &str, rows: &[&[f64]]) -> Dataset {
    let w = rows.first().map_or(0, |r| r.len());
    assert!(rows.iter().all(|r| r.len() == w), "{path}: ragged rows");
    Dataset::f64(
        path,
        vec![rows.len(), w],
        rows.iter().flat_map(|r| r.iter().copied()).collect(),
    )
}

/// Push every member's state into `f` under `/members`.
pub fn push(f: &mut RunFile, members: &[MemberState]) {
    let m = members.len();
    f.push(Dataset::u64(
        "/members/index",
        vec![m],
        members.iter().map(|x| x.index as u64).collect(),
    ));
    f.push(Dataset::f64(
        "/members/t",
        vec![m],
        members.iter().map(|x| x.t).collect(),
    ));
    f.push(Dataset::u64(
        "/members/steps",
        vec![m],
        members.iter().map(|x| x.steps).collect(),
    ));
    f.push(Dataset::u64(
        "/members/counters",
        vec![m, 2],
        members.iter().flat_map(|x| x.counters).collect(),
    ));
    if members.iter().any(|x| x.noise.is_some()) {
        f.push(Dataset::u64(
            "/members/noise",
            vec![m, 3],
            members
                .iter()
                .flat_map(|x| x.noise.as_ref().expect("every member has noise").state())
                .collect(),
        ));
    }
    let rows = |pick: fn(&MemberState) -> &[f64]| members.iter().map(pick).collect::<Vec<_>>();
    f.push(matrix("/members/y", &rows(|x| &x.y)));
    f.push(matrix("/members/cached_y", &rows(|x| &x.cached_y)));
    f.push(matrix("/members/rates", &rows(|x| &x.rates)));
    f.push(matrix("/members/carried", &rows(|x| &x.carried)));
}

/// Write a checkpoint of `scene` to `path` (a temporary file renamed into place):
/// every member's state, then what `records` pushes (the scene's records and `/times`).
pub fn write(
    path: &std::path::Path,
    loaded: &Loaded,
    scene: &str,
    members: &[MemberState],
    records: impl FnOnce(&mut RunFile),
) -> Result<()> {
    let mut f = crate::run::run_file(loaded, scene);
    f.string_attrs.push(("kind".into(), KIND.into()));
    push(&mut f, members);
    records(&mut f);
    f.write_checkpoint(path)
}

/// Marks the file as a checkpoint (root attribute `kind`).
pub const KIND: &str = "langevin-sph checkpoint";

/// Every member's state of the checkpoint `file`; `noisy` says whether its members have a
/// Wiener process. `shown` names the file in errors.
pub fn read(file: &hdf5::File, shown: &str, noisy: bool) -> Result<Vec<MemberState>> {
    if file.dataset("members/y").is_err() {
        bail!(
            "{shown}: no members/y: a checkpoint written by an earlier version of langevin-sph (before every scene's members shared one format); continue it with that version, or re-run"
        );
    }
    let u64s = |p: &str| read_all::<u64>(file, p, shown);
    let f64s = |p: &str| read_all::<f64>(file, p, shown);
    let index = u64s("members/index")?;
    let m = index.len();
    let (t, steps, counters) = (
        f64s("members/t")?,
        u64s("members/steps")?,
        u64s("members/counters")?,
    );
    if t.len() != m || steps.len() != m || counters.len() != 2 * m {
        bail!("{shown}: the member datasets disagree in length (a damaged checkpoint)");
    }
    let noise: Vec<Option<Brownian>> = if noisy {
        if file.dataset("members/noise").is_err() {
            bail!("{shown}: no members/noise for members that draw noise (a damaged checkpoint)");
        }
        let v = u64s("members/noise")?;
        if v.len() != 3 * m {
            bail!(
                "{shown}: members/noise holds {} values for {m} members",
                v.len()
            );
        }
        v.chunks_exact(3)
            .map(|s| {
                Brownian::from_state([s[0], s[1], s[2]])
                    .map(Some)
                    .map_err(|e| anyhow!("{shown}: members/noise: {e}"))
            })
            .collect::<Result<_>>()?
    } else {
        vec![None; m]
    };
    let rows = |p: &str| -> Result<Vec<Vec<f64>>> {
        let d = file.dataset(p).map_err(|e| anyhow!("{shown}: {p}: {e}"))?;
        let shape = d.shape();
        if shape.len() != 2 || shape[0] != m {
            bail!("{shown}: {p} has shape {shape:?} for {m} members");
        }
        let v = d
            .read_raw::<f64>()
            .map_err(|e| anyhow!("{shown}: {p}: {e}"))?;
        Ok(if shape[1] == 0 {
            vec![Vec::new(); m]
        } else {
            v.chunks_exact(shape[1]).map(<[f64]>::to_vec).collect()
        })
    };
    let (y, cached_y, rates, carried) = (
        rows("members/y")?,
        rows("members/cached_y")?,
        rows("members/rates")?,
        rows("members/carried")?,
    );
    Ok((0..m)
        .map(|k| MemberState {
            index: index[k] as usize,
            t: t[k],
            steps: steps[k],
            y: y[k].clone(),
            noise: noise[k].clone(),
            cached_y: cached_y[k].clone(),
            rates: rates[k].clone(),
            carried: carried[k].clone(),
            counters: [counters[2 * k], counters[2 * k + 1]],
        })
        .collect())
}
