//! Output: `run.h5` (docs/output.md), `summary.json`, plots. Every file is written to a
//! temporary name beside its target and renamed, so a stopped run leaves no truncated file.

pub mod atomic;
pub mod dns;
pub mod h5;
pub mod outdir;
pub mod plot;
pub mod xdmf;

pub use h5::{Data, Dataset, RunFile};
