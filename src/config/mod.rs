//! Ensemble specs (`ensembles/*.toml`) and model cards (`models/*.toml`).
//!
//! Loading order: the ensemble file; then `--set KEY=VALUE` overrides; then the model
//! card named by `model.card` (a path relative to the ensemble file), whose keys fill in
//! what the ensemble's `[model]` and the overrides leave unset; then typed
//! deserialisation (unknown keys rejected) and range checks. The resolved TOML text is
//! stored with every run; `run::resolve` turns the spec into the values a run uses.

mod closure;
mod load;
pub mod reference;
mod spec;
pub mod validate;

pub use load::{load, load_text, Parsed};
pub use spec::*;
