//! `langevin-sph sweep`: speed against error. Every combination of the axes is run against
//! the scene's own reference, and the rows (CSV on stdout and in `sweep.csv`) and plots of
//! error against wall time are written. Homogeneous ensembles sweep scheme x dt x N x M
//! (`homogeneous`), the channels scheme x dt x nx (`channel`).

pub mod channel;
pub mod homogeneous;

use super::RunOptions;
use crate::config;
use crate::io::atomic::write_atomic;
use crate::sde::Scheme;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// The axes of the sweep; empty axes take their defaults from the ensemble file.
#[derive(Clone, Debug, Default)]
pub struct Axes {
    pub schemes: Vec<Scheme>,
    pub dts: Vec<f64>,
    /// Particles per member (homogeneous).
    pub particles: Vec<usize>,
    /// Members (homogeneous).
    pub members: Vec<usize>,
    /// Fluid particles across the channel (channels).
    pub nx: Vec<usize>,
}

/// Run the sweep the scene calls for; axes that do not apply to it are refused.
pub fn run(path: &Path, sets: &[String], axes: &Axes, opts: &RunOptions) -> Result<()> {
    let base = crate::run::load(path, sets)?;
    let file = path.display();
    if base.spec.scene.kind.is_homogeneous() {
        if !axes.nx.is_empty() {
            bail!("{file}: --nx applies to the channels; a homogeneous sweep takes --particles and --members");
        }
        let rows = homogeneous::run(&base, axes, opts)?;
        some_row_ran(rows.iter().map(|r| (r.status, r.message.as_str())))?;
    } else {
        if !axes.particles.is_empty() || !axes.members.is_empty() {
            bail!("{file}: --particles and --members apply to homogeneous ensembles; a channel sweep takes --nx (particles across)");
        }
        if base.resolved.members == config::MemberKind::GlmParticles {
            bail!(
                "{file}: key model.variant: sweep serves the laminar and eddy-viscosity channels and the homogeneous ensembles, not yet a GLM channel (\"{}\"); run each point with `run` and compare their summary.json",
                base.resolved.variant.name()
            );
        }
        let rows = channel::run(&base, axes, opts)?;
        some_row_ran(rows.iter().map(|r| (r.status, r.message.as_str())))?;
    }
    Ok(())
}

/// `Err` when no row of a sweep ran to its end, naming the first row's reason: a sweep
/// of nothing but failures is a failed command, not a result.
fn some_row_ran<'a>(rows: impl Iterator<Item = (&'a str, &'a str)>) -> Result<()> {
    let mut first = None;
    for (status, message) in rows {
        if status == "ok" {
            return Ok(());
        }
        first.get_or_insert(message);
    }
    match first {
        Some(m) => bail!("every row of the sweep failed or was refused (the first: {m})"),
        None => bail!("the sweep has no rows"),
    }
}

/// Dedup an axis, or take its default.
fn axis<T: Clone + PartialEq>(given: &[T], default: Vec<T>) -> Vec<T> {
    let mut v = if given.is_empty() {
        default
    } else {
        given.to_vec()
    };
    v.dedup();
    v
}

/// Write the CSV (header and rows) into `out/sweep.csv`, atomically.
fn write_csv(out: &Path, header: &str, rows: &[String]) -> Result<()> {
    let mut text = format!("{header}\n");
    for r in rows {
        text.push_str(r);
        text.push('\n');
    }
    let csv = out.join("sweep.csv");
    write_atomic(&csv, |tmp| {
        std::fs::write(tmp, &text).with_context(|| format!("writing {}", tmp.display()))
    })
}
