//! The checkpoint of a GLM channel ensemble: every member's SPH state, Wiener process
//! (key, refinement, steps), kick–drift–kick cache and the fields its next step uses before any new
//! evaluation ([`SphSystem::carried`](crate::sph::SphSystem::carried)), the clock, and
//! everything recorded at the outputs so far, in one HDF5 file written atomically.

use super::stats::MemberSums;
use super::StoredMember;
use crate::config::Loaded;
use crate::io::h5::{Dataset, RunFile};
use crate::run::homogeneous::checkpoint::{noise_states, KIND};
use crate::sde::Brownian;
use anyhow::{anyhow, bail, Result};
use std::path::Path;

/// One member between two steps.
pub struct MemberState {
    pub index: usize,
    pub y: Vec<f64>,
    pub noise: Brownian,
    pub cached_y: Vec<f64>,
    pub rates: Vec<f64>,
    pub carried: Vec<f64>,
}

/// A GLM ensemble between two steps.
#[derive(Default)]
pub struct GlmState {
    pub t: f64,
    pub steps: u64,
    pub members: Vec<MemberState>,
    pub time: Vec<f64>,
    pub sums: Vec<Vec<MemberSums>>,
    pub stored: Vec<StoredMember>,
}

fn matrix(path: &str, rows: &[&Vec<f64>]) -> Dataset {
    let w = rows.first().map_or(0, |r| r.len());
    assert!(rows.iter().all(|r| r.len() == w), "{path}: ragged rows");
    Dataset::f64(
        path,
        vec![rows.len(), w],
        rows.iter().flat_map(|r| r.iter().copied()).collect(),
    )
}

pub fn write(path: &Path, loaded: &Loaded, s: &GlmState, nb: usize) -> Result<()> {
    let mut f = RunFile::new(&loaded.resolved, "poiseuille", loaded.spec.ensemble.seed);
    f.string_attrs.push(("kind".into(), KIND.into()));
    f.string_attrs.push(("driver".into(), "glm".into()));
    f.push(Dataset::f64("/times", vec![s.time.len()], s.time.clone()));
    f.push(Dataset::f64("/glm/t", vec![1], vec![s.t]));
    f.push(Dataset::u64("/glm/steps", vec![1], vec![s.steps]));
    let m = &s.members;
    f.push(Dataset::u64(
        "/glm/index",
        vec![m.len()],
        m.iter().map(|x| x.index as u64).collect(),
    ));
    f.push(Dataset::u64(
        "/glm/noise",
        vec![m.len(), 3],
        m.iter().flat_map(|x| x.noise.state()).collect(),
    ));
    f.push(matrix(
        "/glm/y",
        &m.iter().map(|x| &x.y).collect::<Vec<_>>(),
    ));
    f.push(matrix(
        "/glm/cached_y",
        &m.iter().map(|x| &x.cached_y).collect::<Vec<_>>(),
    ));
    f.push(matrix(
        "/glm/rates",
        &m.iter().map(|x| &x.rates).collect::<Vec<_>>(),
    ));
    f.push(matrix(
        "/glm/carried",
        &m.iter().map(|x| &x.carried).collect::<Vec<_>>(),
    ));
    let len = MemberSums::len(nb);
    f.push(Dataset::f64(
        "/glm/sums",
        vec![s.sums.len(), m.len(), len],
        s.sums.iter().flatten().flat_map(|x| x.flat()).collect(),
    ));
    f.push(Dataset::u64(
        "/glm/stored/index",
        vec![s.stored.len()],
        s.stored.iter().map(|x| x.0 as u64).collect(),
    ));
    for (k, name) in [(1, "position"), (2, "velocity"), (3, "w_prime")] {
        let rows: Vec<&Vec<f64>> = s
            .stored
            .iter()
            .map(|x| match k {
                1 => &x.1,
                2 => &x.2,
                _ => &x.3,
            })
            .collect();
        f.push(matrix(&format!("/glm/stored/{name}"), &rows));
    }
    f.write_checkpoint(path)
}

pub fn read(file: &hdf5::File, shown: &str, nb: usize) -> Result<GlmState> {
    let f64s = |p: &str| -> Result<(Vec<usize>, Vec<f64>)> {
        let d = file.dataset(p).map_err(|e| anyhow!("{shown}: {p}: {e}"))?;
        Ok((
            d.shape(),
            d.read_raw::<f64>()
                .map_err(|e| anyhow!("{shown}: {p}: {e}"))?,
        ))
    };
    let u64s = |p: &str| crate::io::h5::read_all::<u64>(file, p, shown);
    let rows = |p: &str, m: usize| -> Result<Vec<Vec<f64>>> {
        let (shape, v) = f64s(p)?;
        let w = shape.get(1).copied().unwrap_or(0);
        if shape.first() != Some(&m) {
            bail!("{shown}: {p}: {shape:?} for {m} members");
        }
        Ok(if w == 0 {
            vec![Vec::new(); m]
        } else {
            v.chunks_exact(w).map(|c| c.to_vec()).collect()
        })
    };
    let index = u64s("glm/index")?;
    let m = index.len();
    let noise = noise_states(file, shown, "glm/noise")?;
    if noise.len() != m {
        bail!(
            "{shown}: glm/noise for {} members, glm/index for {m}",
            noise.len()
        );
    }
    let (y, cached_y, rates, carried) = (
        rows("glm/y", m)?,
        rows("glm/cached_y", m)?,
        rows("glm/rates", m)?,
        rows("glm/carried", m)?,
    );
    let mut members = Vec::with_capacity(m);
    for k in 0..m {
        members.push(MemberState {
            index: index[k] as usize,
            noise: noise[k].clone(),
            y: y[k].clone(),
            cached_y: cached_y[k].clone(),
            rates: rates[k].clone(),
            carried: carried[k].clone(),
        });
    }
    let (shape, pf) = f64s("glm/sums")?;
    let len = MemberSums::len(nb);
    if shape.len() != 3 || shape[1] != m || shape[2] != len {
        bail!("{shown}: glm/sums has shape {shape:?}, expected [T, {m}, {len}]");
    }
    let sums = pf
        .chunks_exact(m * len)
        .map(|frame| {
            frame
                .chunks_exact(len)
                .map(|c| MemberSums::from_flat(nb, c))
                .collect()
        })
        .collect();
    let sidx = u64s("glm/stored/index")?;
    let (sp, sv, sw) = (
        rows("glm/stored/position", sidx.len())?,
        rows("glm/stored/velocity", sidx.len())?,
        rows("glm/stored/w_prime", sidx.len())?,
    );
    let stored = (0..sidx.len())
        .map(|k| {
            (
                sidx[k] as usize,
                sp[k].clone(),
                sv[k].clone(),
                sw[k].clone(),
            )
        })
        .collect();
    let steps = u64s("glm/steps")?;
    let (_, t) = f64s("glm/t")?;
    let (_, time) = f64s("times")?;
    Ok(GlmState {
        t: t[0],
        steps: steps[0],
        members,
        time,
        sums,
        stored,
    })
}
