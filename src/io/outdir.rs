//! The output directory's lifecycle: every problem with `--out` is found before any
//! computation; a run writes into a fresh staging directory beside the target and moves
//! it into place whole when it is complete, so the target holds either the previous
//! complete result or the new one, never a mix. A previous result is replaced only when
//! asked (`--force`), and a failed run never replaces one.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// A run's staging directory and the target it will become. Dropped without
/// [`Staging::commit`], it removes itself.
#[derive(Debug)]
pub struct Staging {
    target: PathBuf,
    staging: PathBuf,
    /// Ancestors this run created for the staging directory, deepest first: removed
    /// again (when empty) if the run leaves nothing.
    created: Vec<PathBuf>,
    /// Whether a result in the target may be replaced (`--force`).
    force: bool,
    done: bool,
}

fn sibling(target: &Path, tag: &str) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    target.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

/// The file every result directory of this program holds: `--force` replaces only a
/// directory that has it (or an older result, [`is_result`]), never one a user made.
pub const MARKER: &str = ".langevin-sph-result";

/// Whether `dir` holds a result of this program: its [`MARKER`], or (a result written
/// before the marker) a `summary.json` among files only of the kinds a run writes.
fn is_result(dir: &Path) -> bool {
    if dir.join(MARKER).is_file() {
        return true;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    let names: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    let ours = |n: &String| {
        Path::new(n)
            .extension()
            .is_some_and(|x| ["h5", "xmf", "json", "png", "csv"].contains(&&*x.to_string_lossy()))
    };
    names.iter().any(|n| n == "summary.json") && names.iter().all(ours)
}

/// Up to four entries of `dir`, for a message.
fn some_entries(dir: &Path) -> String {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    let more = names.len().saturating_sub(4);
    names.truncate(4);
    let mut s = names.join(", ");
    if more > 0 {
        s.push_str(&format!(" and {more} more"));
    }
    s
}

/// `<target>.checkpoint.h5`, beside the target: a run's checkpoint, which outlives the
/// staging directory when the run is stopped.
pub fn checkpoint_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    target.with_file_name(format!("{name}.checkpoint.h5"))
}

/// The run's `--out` of the checkpoint `<out>.checkpoint.h5`.
pub fn checkpoint_target(checkpoint: &Path) -> PathBuf {
    let name = checkpoint
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    checkpoint.with_file_name(name.trim_end_matches(".checkpoint.h5"))
}

/// Remove the staging directories `.NAME.partial-PID` of runs of this target whose process
/// is gone (killed by SIGKILL or a node failure: their state, if any, is in the checkpoint),
/// so that they do not pile up hidden beside the results. A live run's is left alone.
fn remove_dead_stagings(target: &Path) {
    let (Some(parent), Some(name)) = (target.parent(), target.file_name()) else {
        return;
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let prefix = format!(".{}.partial-", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = file
            .strip_prefix(&prefix)
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        let alive = Path::new("/proc").join(pid.to_string()).exists();
        if !alive && pid != std::process::id() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

impl Staging {
    /// Check `target` and create the staging directory beside it. Refused: a file in the
    /// way, a parent that cannot be created or written, and (without `force`) a target
    /// that already holds something.
    pub fn prepare(target: &Path, force: bool) -> Result<Self> {
        let shown = target.display();
        if target.file_name().is_none() {
            bail!("--out {shown}: name a directory to create (not `.`, `..` or `/`)");
        }
        match std::fs::metadata(target) {
            Ok(m) if !m.is_dir() => {
                bail!("--out {shown}: a file is in the way (the output is a directory)")
            }
            Ok(_) => {
                let n = std::fs::read_dir(target)
                    .with_context(|| format!("--out {shown}: cannot read the directory"))?
                    .count();
                if n > 0 && !is_result(target) {
                    bail!(
                        "--out {shown}: holds {n} {} that {} not a result of this program ({}); choose another --out (--force replaces only a directory this program wrote)",
                        if n == 1 { "entry" } else { "entries" },
                        if n == 1 { "is" } else { "are" },
                        some_entries(target)
                    );
                }
                if n > 0 && !force {
                    bail!(
                        "--out {shown}: holds a previous result ({n} {}); choose another --out, or add --force to replace it whole when this run completes",
                        if n == 1 { "entry" } else { "entries" }
                    );
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => match target.ancestors().skip(1).find(|p| p.is_file()) {
                Some(f) => bail!("--out {shown}: {} is a file, not a directory", f.display()),
                None => bail!("--out {shown}: {}", crate::error::plain_io(&e)),
            },
        }
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let created: Vec<PathBuf> = parent
            .ancestors()
            .take_while(|p| !p.as_os_str().is_empty() && !p.exists())
            .map(Path::to_path_buf)
            .collect();
        std::fs::create_dir_all(&parent).map_err(|e| {
            anyhow::anyhow!(
                "--out {shown}: cannot create its parent {}: {}",
                parent.display(),
                crate::error::plain_io(&e)
            )
        })?;
        remove_dead_stagings(target);
        let staging = sibling(target, "partial");
        if staging.exists() {
            std::fs::remove_dir_all(&staging).ok();
        }
        std::fs::create_dir(&staging).map_err(|e| {
            anyhow::anyhow!(
                "--out {shown}: cannot write in {}: {}",
                parent.display(),
                crate::error::plain_io(&e)
            )
        })?;
        std::fs::write(
            staging.join(MARKER),
            concat!("a result of langevin-sph ", env!("CARGO_PKG_VERSION"), "\n"),
        )
        .with_context(|| format!("--out {shown}: cannot write in {}", staging.display()))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            created,
            force,
            done: false,
        })
    }

    /// Where the run writes.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Move the complete result into place, replacing a previous one whole.
    pub fn commit(mut self) -> Result<PathBuf> {
        let old = sibling(&self.target, "old");
        let had = self.target.exists();
        // Another run may have written the target since `prepare`: without --force, keep
        // both results rather than replace that one.
        let holds = std::fs::read_dir(&self.target).is_ok_and(|mut d| d.next().is_some());
        if holds && !(self.force && is_result(&self.target)) {
            let mut keep = self.target.clone().into_os_string();
            keep.push(format!(".{}", std::process::id()));
            let keep = PathBuf::from(keep);
            std::fs::rename(&self.staging, &keep)?;
            self.done = true;
            bail!(
                "--out {}: another run wrote a result there while this one ran; this run's result is in {}",
                self.target.display(),
                keep.display()
            );
        }
        if had {
            std::fs::rename(&self.target, &old).with_context(|| {
                format!("moving the previous result {} aside", self.target.display())
            })?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(e)
                .with_context(|| format!("moving the result into {}", self.target.display()));
        }
        self.done = true;
        if had {
            std::fs::remove_dir_all(&old).ok();
        }
        Ok(self.target.clone())
    }

    /// A failed run's diagnostics (summary, last good state): into the target when it is
    /// new or empty, else beside it as `<target>.failed`, so that a previous result stays
    /// whole. `None` when the run wrote nothing.
    pub fn commit_failed(mut self) -> Result<Option<PathBuf>> {
        let wrote = std::fs::read_dir(&self.staging)
            .map(|d| d.flatten().any(|e| e.file_name() != MARKER))
            .unwrap_or(false);
        if !wrote {
            return Ok(None);
        }
        let holds_result = std::fs::read_dir(&self.target)
            .map(|d| d.count() > 0)
            .unwrap_or(false);
        if !holds_result {
            let _ = std::fs::remove_dir(&self.target);
            std::fs::rename(&self.staging, &self.target)?;
            self.done = true;
            return Ok(Some(self.target.clone()));
        }
        let mut failed = self.target.clone().into_os_string();
        failed.push(".failed");
        let failed = PathBuf::from(failed);
        if failed.exists() {
            if !is_result(&failed) {
                bail!(
                    "{}: holds files that are not a result of this program ({}); the failed run's diagnostics were not written",
                    failed.display(),
                    some_entries(&failed)
                );
            }
            std::fs::remove_dir_all(&failed)
                .with_context(|| format!("replacing {}", failed.display()))?;
        }
        std::fs::rename(&self.staging, &failed)?;
        self.done = true;
        Ok(Some(failed))
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.staging);
            for p in &self.created {
                let _ = std::fs::remove_dir(p);
            }
        }
    }
}
