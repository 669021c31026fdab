//! `langevin-sph merge SHARD_DIR... --out DIR`: the shards of one homogeneous ensemble
//! (the same configuration apart from `ensemble.first_member` and `ensemble.members`) into
//! the result one run of all the members would write. The statistics are recomputed from
//! every member's own record (`/per_member/state`), in member order, with the same code as
//! a run, so they are the same bits; the references come from the configuration.

use super::homogeneous::{self, MemberResult, STATE_LEN};
use super::RunOptions;
use crate::config::{EnsembleSpec, Loaded};
use crate::scene::homogeneous::MemberState;
use anyhow::{anyhow, bail, Context, Result};
use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// One shard as read back from its `run.h5`.
struct Shard {
    dir: PathBuf,
    config: Table,
    first: usize,
    count: usize,
    members: Vec<MemberResult>,
    wall_seconds: f64,
}

fn read(dir: &Path) -> Result<Shard> {
    let h5 = dir.join("run.h5");
    let shown = dir.display();
    let f = hdf5::File::open(&h5).map_err(|e| anyhow!("{shown}: cannot open run.h5: {e}"))?;
    let text: VarLenUnicode = f
        .attr("config")
        .and_then(|a| a.read_scalar())
        .map_err(|e| anyhow!("{shown}: run.h5 has no configuration: {e}"))?;
    let config: Table = text
        .as_str()
        .parse()
        .map_err(|e| anyhow!("{shown}: its configuration does not parse: {e}"))?;
    let e = config.get("ensemble").and_then(Value::as_table);
    let int = |k: &str, d: i64| {
        e.and_then(|t| t.get(k))
            .and_then(Value::as_integer)
            .unwrap_or(d) as usize
    };
    let (first, count) = (int("first_member", 0), int("members", 1));
    let per = f
        .dataset("per_member/state")
        .map_err(|_| {
            anyhow!("{shown}: run.h5 has no /per_member/state (a channel run, or written by an older version): only homogeneous ensembles merge")
        })?;
    let shape = per.shape();
    let data = per.read_raw::<f64>()?;
    let steps = f.dataset("per_member/steps")?.read_raw::<f64>()?;
    let (m, nt) = (shape[0], shape[1]);
    if m != count || shape[2] != STATE_LEN {
        bail!("{shown}: /per_member/state has shape {shape:?}, expected [{count}, T, {STATE_LEN}]");
    }
    let summary: serde_json::Value = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    if summary["status"] != "ok" {
        bail!(
            "{shown}: the shard did not complete (status {}); rerun it before merging",
            summary["status"]
        );
    }
    let mut members = Vec::with_capacity(m);
    for i in 0..m {
        let states = (0..nt)
            .map(|t| MemberState::unpack(&data[(i * nt + t) * STATE_LEN..]))
            .collect();
        let velocities = f
            .dataset(&format!("members/{}/velocity", first + i))
            .ok()
            .map(|d| d.read_raw::<f64>())
            .transpose()?;
        members.push(MemberResult {
            states,
            velocities,
            steps: steps[i] as u64,
            failure: None,
        });
    }
    Ok(Shard {
        dir: dir.to_path_buf(),
        config,
        first,
        count,
        members,
        wall_seconds: summary["wall_seconds"].as_f64().unwrap_or(0.0),
    })
}

/// The configuration without the keys shards may differ in.
fn common(t: &Table) -> Table {
    let mut t = t.clone();
    if let Some(Value::Table(e)) = t.get_mut("ensemble") {
        e.remove("first_member");
        e.remove("members");
    }
    t
}

/// The first key (dotted) whose value differs between `a` and `b`.
fn first_difference(a: &Table, b: &Table, prefix: &str) -> Option<(String, String, String)> {
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    for k in keys {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (a.get(k), b.get(k)) {
            (Some(Value::Table(x)), Some(Value::Table(y))) => {
                if let Some(d) = first_difference(x, y, &path) {
                    return Some(d);
                }
            }
            (x, y) if x != y => {
                let show = |v: Option<&Value>| v.map_or("(absent)".to_string(), |v| v.to_string());
                return Some((path, show(x), show(y)));
            }
            _ => {}
        }
    }
    None
}

/// Merge `dirs` into `opts.out`; returns the summary.
pub fn run(dirs: &[PathBuf], opts: &RunOptions) -> Result<serde_json::Value> {
    if dirs.len() < 2 {
        bail!(
            "merge needs two or more shard directories (given {})",
            dirs.len()
        );
    }
    let mut shards = dirs.iter().map(|d| read(d)).collect::<Result<Vec<_>>>()?;
    let base = common(&shards[0].config);
    for s in &shards[1..] {
        if let Some((key, a, b)) = first_difference(&base, &common(&s.config), "") {
            bail!(
                "{} and {}: `{key}` differs ({a} against {b}); shards of one ensemble differ only in ensemble.first_member and ensemble.members",
                shards[0].dir.display(),
                s.dir.display()
            );
        }
    }
    shards.sort_by_key(|s| s.first);
    for w in shards.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let end = a.first + a.count;
        let range = |s: &Shard| format!("{}..{}", s.first, s.first + s.count);
        if b.first < end {
            bail!(
                "members {}..{} are in both {} ({}) and {} ({})",
                b.first,
                end.min(b.first + b.count),
                a.dir.display(),
                range(a),
                b.dir.display(),
                range(b)
            );
        }
        if b.first > end {
            bail!(
                "members {end}..{} are in no shard: {} ends at {end}, {} starts at {}",
                b.first,
                a.dir.display(),
                b.dir.display(),
                b.first
            );
        }
    }
    let (first, total) = (
        shards[0].first,
        shards.iter().map(|s| s.count).sum::<usize>(),
    );
    let mut config = shards[0].config.clone();
    // As one run of the whole range would record it (no first_member key when it is 0).
    if let Some(Value::Table(e)) = config.get_mut("ensemble") {
        e.remove("first_member");
        if first > 0 {
            e.insert("first_member".into(), Value::Integer(first as i64));
        }
        e.insert("members".into(), Value::Integer(total as i64));
    }
    let spec: EnsembleSpec = config
        .clone()
        .try_into()
        .context("the shards' configuration")?;
    let path = shards[0].dir.join("run.h5");
    crate::config::validate::validate(&spec, &path)?;
    let loaded = Loaded {
        path,
        resolved: toml::to_string(&config)?,
        spec,
    };
    let wall = shards.iter().map(|s| s.wall_seconds).sum();
    let members: Vec<MemberResult> = shards.into_iter().flat_map(|s| s.members).collect();
    let merged = homogeneous::setup(&loaded)?.with_members(members, wall);
    homogeneous::write(&loaded, merged, opts)
}
