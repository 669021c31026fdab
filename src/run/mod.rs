//! Running an ensemble spec: pick the scene's driver, write the outputs.

pub mod c0check;
pub mod channel;
pub mod homogeneous;
pub mod interrupt;
pub mod merge;
pub mod progress;
pub mod slurm;
pub mod sweep;

use crate::config::Loaded;
use anyhow::Result;
use std::path::PathBuf;

/// Command-line choices that are not part of the spec.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    pub progress: bool,
    /// Where the run keeps its checkpoint (`<target>.checkpoint.h5` of `run` and
    /// `resume`; none for sweeps and c0-check).
    pub checkpoint: Option<PathBuf>,
}

impl RunOptions {
    /// The same options writing into `dir` (a staging directory).
    pub fn at(&self, dir: &std::path::Path) -> Self {
        Self {
            out: dir.to_path_buf(),
            progress: self.progress,
            checkpoint: self.checkpoint.clone(),
        }
    }
}

/// Run `loaded` and write `run.h5`, `summary.json` and plots into `opts.out`.
/// Returns the summary.
pub fn run(loaded: &Loaded, opts: &RunOptions) -> Result<serde_json::Value> {
    match loaded.spec.scene.kind {
        crate::config::SceneKind::Poiseuille => channel::run(loaded, opts),
        _ => homogeneous::run(loaded, opts),
    }
}

/// Resolved derived quantities, for `check`.
pub fn describe(loaded: &Loaded) -> serde_json::Value {
    match loaded.spec.scene.kind {
        crate::config::SceneKind::Poiseuille => channel::describe(loaded),
        _ => homogeneous::describe(loaded),
    }
}
