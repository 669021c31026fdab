//! Write-then-rename.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The temporary name used while `target` is being written.
pub fn temp_name(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".partial-{name}"))
}

/// Write with `write(tmp)`, then rename `tmp` to `target`; on failure the temporary is removed.
pub fn write_atomic(target: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temp_name(target);
    let res = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, target)
            .with_context(|| format!("renaming {} to {}", tmp.display(), target.display()))
    });
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

/// `serde_json` pretty text, atomically.
pub fn write_json(target: &Path, value: &serde_json::Value) -> Result<()> {
    write_atomic(target, |tmp| {
        let text = serde_json::to_string_pretty(value)?;
        std::fs::write(tmp, text + "\n").with_context(|| format!("writing {}", tmp.display()))
    })
}
