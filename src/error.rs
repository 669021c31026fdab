//! Errors a user meets: each names the file, the key and the allowed range.

use std::path::PathBuf;

#[derive(thiserror::Error, Debug)]
pub enum ConfigError {
    #[error("{file}: cannot read: {reason}")]
    Read { file: PathBuf, reason: String },
    #[error("{file}:{line}:{column}: invalid TOML: {message}")]
    Syntax {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}: key `{key}`: {message}")]
    Key {
        file: PathBuf,
        key: String,
        message: String,
    },
    #[error("{file}: `{key}` = {value}: allowed {allowed}")]
    Range {
        file: PathBuf,
        key: String,
        value: String,
        allowed: String,
    },
    #[error("--set {arg}: {message}")]
    Set { arg: String, message: String },
}

/// A run that had to stop: where and when.
#[derive(thiserror::Error, Debug, Clone)]
#[error("run stopped at step {step}, t = {time:.6e} s (member {member}): {message}")]
pub struct RunFailure {
    pub step: u64,
    pub time: f64,
    pub member: usize,
    pub message: String,
}

/// An OS error's text without the ` (os error N)` suffix.
pub fn plain_io(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}
