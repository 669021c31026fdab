//! `langevin-sph slurm ENSEMBLE.toml --shards K`: a Slurm job array for an ensemble whose
//! shards merge (homogeneous, or a GLM channel with the kernel mean), as plain scripts a user can read and edit, in `<out>.slurm/`:
//! - `shard.sbatch`: one array task per shard, each a `run` of its member range
//!   (`first_member`, `members` from `SLURM_ARRAY_TASK_ID`) with `--threads` from
//!   `SLURM_CPUS_PER_TASK`, into `<out>.shards/shard-<i>`;
//! - `merge.sbatch`: the merge of every shard into `<out>`;
//! - `submit.sh`: submits the array, then the merge with `--dependency=afterok:<array>`,
//!   and prints both job ids and the output directory (`--submit` runs it).

use crate::run::Loaded;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// A word for a POSIX shell, single-quoted.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn with_suffix(p: &Path, suffix: &str) -> PathBuf {
    let mut s = p.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// What the scripts are made of.
pub struct Plan<'a> {
    pub loaded: &'a Loaded,
    pub ensemble: &'a Path,
    pub sets: &'a [String],
    pub shards: usize,
    pub out: &'a Path,
    pub sbatch_args: &'a [String],
}

/// Write the scripts; returns their directory.
pub fn write(plan: &Plan) -> Result<PathBuf> {
    let cfg = &plan.loaded.resolved;
    let file = plan.ensemble.display();
    if let Some(why) = crate::run::merge::unmergeable(cfg) {
        bail!("{file}: its shards could not be merged: {why}");
    }
    let (m, first) = (cfg.ensemble.members, cfg.ensemble.first_member);
    if plan.shards == 0 || plan.shards > m {
        bail!(
            "--shards {}: allowed 1 to ensemble.members = {m}",
            plan.shards
        );
    }
    let abs = |p: &Path| -> Result<PathBuf> {
        Ok(if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir()?.join(p)
        })
    };
    let out = abs(plan.out)?;
    if out.exists() {
        bail!(
            "--out {}: holds a previous result; the merge would refuse to replace it",
            plan.out.display()
        );
    }
    let scripts = with_suffix(&out, ".slurm");
    let shards_dir = with_suffix(&out, ".shards");
    // A requeued task skips a complete shard and resumes a stopped one: shards of an
    // earlier submission would be taken for this one's.
    if std::fs::read_dir(&shards_dir).is_ok_and(|mut d| d.next().is_some()) {
        bail!(
            "--out {}: {} holds the shards of an earlier submission, which this one's tasks would reuse; remove it first",
            plan.out.display(),
            shards_dir.display()
        );
    }
    let bin = std::env::current_exe().context("locating the langevin-sph binary")?;
    let ensemble = abs(plan.ensemble)?;
    let name = cfg.name.clone();
    let sets: String = plan
        .sets
        .iter()
        .map(|s| format!(" --set {}", quote(s)))
        .collect();
    let extra: String = plan
        .sbatch_args
        .iter()
        .map(|a| format!("#SBATCH {a}\n"))
        .collect();
    let k = plan.shards;
    let shard = format!(
        r#"#!/usr/bin/env bash
# Shard i of {k} of ensemble {ens}: members {first} + [i*{m}/{k}, (i+1)*{m}/{k}).
#SBATCH --job-name={name}-shard
#SBATCH --array=0-{last}
#SBATCH --output={scripts}/shard-%a.log
#SBATCH --open-mode=append
#SBATCH --requeue
{extra}set -euo pipefail
i=${{SLURM_ARRAY_TASK_ID:?run as a Slurm array task (or set SLURM_ARRAY_TASK_ID)}}
lo=$(( i * {m} / {k} ))
hi=$(( (i + 1) * {m} / {k} ))
out={shards}/shard-"$i"
threads="${{SLURM_CPUS_PER_TASK:-1}}"
if [ -e "$out.checkpoint.h5" ]; then
  # Stopped before (time limit, pre-emption, scancel --signal=TERM) and requeued or
  # resubmitted: continue from the checkpoint, to the bits of an uninterrupted shard.
  exec {bin} resume "$out" --threads "$threads"
fi
if [ -e "$out/summary.json" ] && grep -q '"status": "ok"' "$out/summary.json"; then
  echo "shard $i: already complete in $out"
  exit 0
fi
exec {bin} run {ensq}{sets} \
  --set ensemble.first_member=$(( {first} + lo )) --set ensemble.members=$(( hi - lo )) \
  --threads "$threads" --force --out "$out"
"#,
        ens = ensemble.display(),
        last = k - 1,
        scripts = scripts.display(),
        bin = quote(&bin.to_string_lossy()),
        ensq = quote(&ensemble.to_string_lossy()),
        shards = quote(&shards_dir.to_string_lossy()),
    );
    let list: String = (0..k)
        .map(|i| {
            format!(
                " {}",
                quote(&shards_dir.join(format!("shard-{i}")).to_string_lossy())
            )
        })
        .collect();
    let merge = format!(
        r#"#!/usr/bin/env bash
# Merge the {k} shards of {ens} into {out}.
#SBATCH --job-name={name}-merge
#SBATCH --output={scripts}/merge.log
{extra}set -euo pipefail
exec {bin} merge{list} --out {outq}
"#,
        ens = ensemble.display(),
        out = out.display(),
        scripts = scripts.display(),
        bin = quote(&bin.to_string_lossy()),
        outq = quote(&out.to_string_lossy()),
    );
    let submit = format!(
        r#"#!/usr/bin/env bash
# Submit the shard array, then the merge once every shard has succeeded.
set -euo pipefail
cd {dir}
array=$(sbatch --parsable shard.sbatch)
merge=$(sbatch --parsable --dependency=afterok:"${{array%%;*}}" merge.sbatch)
echo "shards: job $array ({k} array tasks)"
echo "merge:  job $merge (after the shards)"
echo "result: {out}"
"#,
        dir = quote(&scripts.to_string_lossy()),
        out = out.display(),
    );
    std::fs::create_dir_all(&scripts).with_context(|| format!("creating {}", scripts.display()))?;
    for (f, text) in [
        ("shard.sbatch", shard),
        ("merge.sbatch", merge),
        ("submit.sh", submit),
    ] {
        let p = scripts.join(f);
        crate::io::atomic::write_atomic(&p, |tmp| {
            std::fs::write(tmp, &text).with_context(|| format!("writing {}", tmp.display()))
        })?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755))?;
        }
    }
    Ok(scripts)
}
