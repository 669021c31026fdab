//! Ensemble specs (`ensembles/*.toml`) and model cards (`models/*.toml`).
//!
//! Loading order: the ensemble file; the model card it names (`model.card`, a path
//! relative to the ensemble file), whose keys the ensemble's own `[model]` keys override;
//! then `--set KEY=VALUE` overrides; then typed deserialisation (unknown keys rejected)
//! and range checks. The resolved TOML text is stored with every run.

mod load;
mod spec;
mod validate;

pub use load::{load, Loaded};
pub use spec::*;
