//! Running an ensemble spec: pick the scene's driver, write the outputs.

pub mod c0check;
pub mod channel;
pub mod estimate;
pub mod glm;
pub mod homogeneous;
pub mod interrupt;
pub mod loaded;
pub mod members;
pub mod merge;
pub mod progress;
pub mod runner;
pub mod slurm;
pub mod sweep;

use crate::config::MemberKind;
use anyhow::Result;
pub use estimate::{estimate, Estimate};
pub use loaded::{load, load_text, resolve, Loaded, Resolved, Scene};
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
    match loaded.resolved.members {
        MemberKind::GlmParticles => glm::run(loaded, opts),
        MemberKind::SphChannel => channel::run(loaded, opts),
        MemberKind::LangevinParticles | MemberKind::EddyViscosityOde => {
            homogeneous::run(loaded, opts)
        }
    }
}

/// What `run` checks of a configuration beyond its keys and ranges before it computes
/// anything, and what `check` therefore reports too (one function for both): the
/// homogeneous set-up (Euler–Maruyama's stability for the drift, a frozen consistent C0's
/// stationary value) and the GLM's implied closure. `Err` names the file; `Ok` returns
/// warnings (a scheme's large known bias) to print.
pub fn preflight(loaded: &Loaded) -> Result<Vec<String>> {
    let file = loaded.path.display();
    let warnings = match loaded.resolved.members {
        MemberKind::GlmParticles => {
            let lm = loaded
                .resolved
                .channel()
                .langevin
                .as_ref()
                .expect("a GLM scene");
            glm::reference::implied(&lm.closure, lm.k_from, lm.eps_from)
                .map_err(|e| anyhow::anyhow!("{file}: {e:#}"))?;
            Vec::new()
        }
        MemberKind::SphChannel | MemberKind::EddyViscosityOde => Vec::new(),
        MemberKind::LangevinParticles => {
            let setup = homogeneous::setup(loaded).map_err(|e| anyhow::anyhow!("{file}: {e:#}"))?;
            homogeneous::scheme_bias(loaded, &setup)
                .into_iter()
                .map(|w| format!("{file}: {w}"))
                .collect()
        }
    };
    Ok(warnings)
}

/// Resolved derived quantities, for `check`, with the run's [`estimate`].
pub fn describe(loaded: &Loaded) -> serde_json::Value {
    let mut v = match loaded.resolved.members {
        MemberKind::GlmParticles => glm::describe(loaded),
        MemberKind::SphChannel => channel::describe(loaded),
        MemberKind::LangevinParticles | MemberKind::EddyViscosityOde => {
            homogeneous::describe(loaded)
        }
    };
    let r = &loaded.resolved;
    v["ensemble"] = serde_json::json!({
        "members": r.ensemble.members,
        "seed": r.ensemble.seed,
        "first_member": r.ensemble.first_member,
        "store_members": r.stored_members(),
        "noise_refine": r.noise_refine,
    });
    v["outputs"] = serde_json::json!({
        "count": r.outputs.len(),
        "end": r.end,
        "average_from": r.average_from,
        "checkpoint_every": r.checkpoint_every,
        "plot": r.plot,
    });
    if let Some(e) = estimate(loaded) {
        v["estimate"] = serde_json::json!({
            "steps": e.steps,
            "particle_steps": e.particle_steps,
            "wall_seconds_one_thread": e.seconds,
            "basis": e.basis,
        });
    }
    v
}

/// What this build makes of a configuration, beyond its keys: every resolved value of the
/// scene (defaults filled, derived quantities), the scheme, the step and the closure's
/// settings ([`describe`] without the run's length, which `resume --set time.end`
/// changes). A checkpoint stores it (attribute `effective`, JSON) and `resume` refuses a
/// build that resolves the same configuration differently (a default changed between the
/// two), instead of silently continuing another run.
pub fn effective(loaded: &Loaded) -> serde_json::Value {
    let mut v = describe(loaded);
    if let Some(o) = v.as_object_mut() {
        // What `resume --set` may change: the run's length and its outputs.
        o.remove("estimate");
        o.remove("steps");
        o.remove("outputs");
    }
    v
}

/// A result or checkpoint file of `scene` for `loaded`: its resolved configuration and what
/// this build made of it ([`Loaded::effective`], resolved once) as root attributes.
pub fn run_file(loaded: &Loaded, scene: &str) -> crate::io::RunFile {
    let mut f = crate::io::RunFile::new(&loaded.toml, scene, loaded.resolved.ensemble.seed);
    f.string_attrs
        .push(("effective".into(), loaded.effective.to_string()));
    f
}

/// The first place (a JSON path) where `a` and `b` differ, with both values.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(p), Some(q)) => first_difference(p, q, &format!("{at}.{k}")),
                (p, q) => Some(format!(
                    "{at}.{k}: {} in the checkpoint, {} in this build",
                    show(p),
                    show(q)
                )),
            })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{at}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!("{at}: {a} in the checkpoint, {b} in this build")),
    }
}

fn show(v: Option<&serde_json::Value>) -> String {
    v.map_or_else(|| "absent".into(), |v| v.to_string())
}

/// The output counts at which a checkpoint is taken: the first output at or after each
/// multiple of `every`, and the last.
pub fn checkpoint_stops(times: &[f64], every: Option<f64>) -> Vec<usize> {
    let mut stops = Vec::new();
    if let Some(every) = every {
        let mut next = every;
        for (i, &t) in times.iter().enumerate() {
            if t >= next * (1.0 - 1e-12) {
                stops.push(i + 1);
                // The first multiple beyond t, at once (a loop would take t / every turns).
                next = ((t * (1.0 + 1e-12) / every).floor() + 1.0) * every;
            }
        }
    }
    if stops.last() != Some(&times.len()) {
        stops.push(times.len());
    }
    stops
}

/// Where a run keeps its checkpoints, and the state `S` it resumes from.
pub struct Resumable<'a, S> {
    /// `<out>.checkpoint.h5`: written every `output.checkpoint_every` and on SIGINT/SIGTERM.
    pub checkpoint: Option<&'a std::path::Path>,
    /// The final state of a completed run (`<out>/checkpoint.h5`), with checkpoint_every.
    pub final_checkpoint: Option<&'a std::path::Path>,
    /// A checkpoint's state (`langevin-sph resume`), instead of a fresh start.
    pub from: Option<S>,
}

impl<S> Default for Resumable<'_, S> {
    fn default() -> Self {
        Self {
            checkpoint: None,
            final_checkpoint: None,
            from: None,
        }
    }
}

impl<'a, S> Resumable<'a, S> {
    /// The checkpoints of `run` and `resume` into `opts.out`, from `from`.
    pub fn of(
        opts: &'a RunOptions,
        final_checkpoint: &'a std::path::Path,
        from: Option<S>,
    ) -> Self {
        Self {
            checkpoint: opts.checkpoint.as_deref(),
            final_checkpoint: Some(final_checkpoint),
            from,
        }
    }

    /// Where to write the checkpoint at stop `n` of `last` outputs: the final state goes
    /// into the result only when the spec asks for checkpoints.
    pub fn at_stop(
        &self,
        n: usize,
        last: usize,
        every: Option<f64>,
    ) -> Option<&'a std::path::Path> {
        if n == last {
            self.final_checkpoint.filter(|_| every.is_some())
        } else {
            self.checkpoint
        }
    }
}

/// What a checkpoint resumes.
pub enum Resumed {
    Homogeneous(homogeneous::From),
    Channel(Box<channel::checkpoint::ChannelState>),
    Glm(Box<glm::checkpoint::GlmState>),
}

/// The configuration and state to resume from the checkpoint at `path`, with `sets`
/// (time.* keys, output.checkpoint_every, output.plot) applied and checked: the outputs
/// already recorded must stay where they are, and a finished run (`extend`) must be given
/// a later `time.end`.
pub fn resumable(
    path: &std::path::Path,
    sets: &[String],
    extend: bool,
) -> Result<(Loaded, Resumed)> {
    use anyhow::{anyhow, bail};
    const MAY_CHANGE: [&str; 2] = ["output.checkpoint_every", "output.plot"];
    for s in sets {
        let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k).trim();
        if !(key.starts_with("time.") || MAY_CHANGE.contains(&key)) {
            bail!(
                "resume --set {s}: allowed time.* keys, {} (a resumed run is the same ensemble; start a new run to change {key})",
                MAY_CHANGE.join(", ")
            );
        }
    }
    let shown = path.display().to_string();
    let file = hdf5::File::open(path).map_err(|e| anyhow!("{shown}: cannot open: {e}"))?;
    let attr = |k: &str| -> Result<String> {
        let v: hdf5::types::VarLenUnicode = file
            .attr(k)
            .and_then(|a| a.read_scalar())
            .map_err(|_| anyhow!("{shown}: not a langevin-sph checkpoint (no attribute `{k}`)"))?;
        Ok(v.as_str().to_string())
    };
    if attr("kind")? != homogeneous::checkpoint::KIND {
        bail!("{shown}: not a langevin-sph checkpoint");
    }
    let loaded = crate::run::load_text(&attr("config")?, path, sets)?;
    let Ok(stored) = attr("effective") else {
        bail!(
            "{shown}: no attribute `effective`: a checkpoint written by an earlier version of langevin-sph; continue it with the build that wrote it, or re-run"
        );
    };
    let stored: serde_json::Value = serde_json::from_str(&stored)
        .map_err(|e| anyhow!("{shown}: attribute `effective`: {e}"))?;
    if let Some(d) = first_difference(&stored, &loaded.effective, "") {
        bail!(
            "{shown}: this build resolves the run's configuration differently from the one that wrote the checkpoint ({}): continue it with that build, or re-run",
            d.trim_start_matches('.')
        );
    }
    let done: Vec<f64> = file
        .dataset("times")
        .and_then(|d| d.read_raw::<f64>())
        .map_err(|e| anyhow!("{shown}: times: {e}"))?;
    let outputs = &loaded.resolved.outputs;
    let n = done.len();
    if outputs.len() < n || outputs[..n] != done[..] {
        let last = done.last().copied().unwrap_or(0.0);
        bail!(
            "{shown}: the outputs up to t = {last} are recorded; `time.*` must keep them (time.end >= {last}, the same output times)"
        );
    }
    if extend && outputs.len() == n {
        bail!(
            "{shown}: the run is finished at time.end = {}; extend it with --set time.end=... (later, on the output grid)",
            loaded.resolved.end
        );
    }
    let state = match loaded.resolved.members {
        MemberKind::GlmParticles => {
            let nb = crate::run::channel::profiles::Bins::new(loaded.resolved.channel()).count;
            let st = glm::checkpoint::read(&file, &shown, nb)?;
            let e = &loaded.resolved.ensemble;
            let want: Vec<usize> = (0..e.members).map(|k| e.first_member + k).collect();
            let have: Vec<usize> = st.members.iter().map(|m| m.index).collect();
            if have != want {
                bail!("{shown}: holds members {have:?}, its configuration {want:?}");
            }
            Resumed::Glm(Box::new(st))
        }
        MemberKind::SphChannel => {
            Resumed::Channel(Box::new(channel::checkpoint::read(&file, &shown)?))
        }
        MemberKind::EddyViscosityOde => Resumed::Homogeneous(homogeneous::From::Eddy(
            homogeneous::eddy::read_checkpoint(&file, &shown)?,
        )),
        MemberKind::LangevinParticles => {
            let members = homogeneous::checkpoint::read(&file, &shown)?;
            if members.members.len() != loaded.resolved.ensemble.members {
                bail!(
                    "{shown}: holds {} members, its configuration {}",
                    members.members.len(),
                    loaded.resolved.ensemble.members
                );
            }
            Resumed::Homogeneous(homogeneous::From::Members(members))
        }
    };
    Ok((loaded, state))
}

/// Continue a checkpoint's run and write its outputs into `opts.out`.
pub fn resume(loaded: &Loaded, state: Resumed, opts: &RunOptions) -> Result<serde_json::Value> {
    match state {
        Resumed::Homogeneous(m) => homogeneous::resume(loaded, Some(m), opts),
        Resumed::Channel(c) => channel::resume(loaded, Some(*c), opts),
        Resumed::Glm(g) => glm::resume(loaded, Some(*g), opts),
    }
}

/// What `summary.json` of every SPH channel run starts with (docs/output.md): its status,
/// the scene, closure and scheme, the particles, the steps and the speed.
/// The speed is derived: fluid particle-steps per second summed over the members, over the
/// steps this process took; and the Reynolds number is the file's own where it gives one
/// (the solved 1-D channel's is that to rounding: 63999.999999999935), else the scene's.
pub struct ChannelHead<'a> {
    pub cfg: &'a Resolved,
    pub scene: &'a crate::scene::poiseuille::Poiseuille,
    pub failure: Option<String>,
    pub particles: usize,
    pub fluid_particles: usize,
    pub steps: u64,
    pub dt: f64,
    pub wall_seconds: f64,
    pub threads: usize,
    pub steps_resumed: u64,
}

impl ChannelHead<'_> {
    pub fn json(&self) -> serde_json::Value {
        let members = self.cfg.ensemble.members;
        let rate = (self.fluid_particles * members) as f64
            * (self.steps - self.steps_resumed) as f64
            / self.wall_seconds.max(1e-12);
        serde_json::json!({
            "status": if self.failure.is_some() { "failed" } else { "ok" },
            "failure": self.failure,
            "scene": "poiseuille",
            "variant": self.cfg.variant.name(),
            "dimension": self.scene.dimension,
            "particles": self.particles,
            "fluid_particles": self.fluid_particles,
            "steps": self.steps,
            "dt": self.dt,
            "scheme": self.cfg.scheme.name(),
            "wall_seconds": self.wall_seconds,
            "threads": self.threads,
            "steps_resumed": self.steps_resumed,
            "particle_steps_per_second": rate,
            "reynolds_target": self.scene.reynolds_target,
        })
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn checkpoint_stops_are_the_first_outputs_at_or_after_each_multiple() {
        use super::checkpoint_stops;
        let times = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0];
        assert_eq!(checkpoint_stops(&times, None), vec![6]);
        assert_eq!(checkpoint_stops(&times, Some(1.0)), vec![2, 4, 6]);
        assert_eq!(checkpoint_stops(&times, Some(0.7)), vec![2, 3, 5, 6]);
        // Every output, and immediately, for an interval far below the outputs'.
        assert_eq!(checkpoint_stops(&[1e3, 2e3], Some(1e-12)), vec![1, 2]);
    }
}
