//! The configuration resolved once (issue 19 item 4): [`resolve`] turns a parsed,
//! validated spec into typed values with every default filled (the scene with its
//! derived quantities, the closure, the scheme, the step, the output grid, the ensemble
//! block) and checks what only the built scene can tell (the wall function's first layer,
//! a given step against the scheme's stable one). Every command works from
//! [`Loaded::resolved`]; nothing downstream reads an `Option` of the spec.

use crate::choice::Scheme;
use crate::closure::Closure;
use crate::config::{self, EnsembleBlock, EnsembleSpec, MemberKind, Parsed, Variant};
use crate::error::ConfigError;
use crate::scene::homogeneous::Homogeneous;
use crate::scene::poiseuille::Poiseuille;
use std::path::{Path, PathBuf};

/// A validated spec and what it resolves to.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub path: PathBuf,
    /// The configuration as TOML text (card merged, overrides applied): what a run stores.
    pub toml: String,
    /// The spec as parsed: what [`Loaded::with`] edits and [`resolve`] reads.
    pub spec: EnsembleSpec,
    /// What the command line changed beyond its own keys, for `check` and `run` to say.
    pub notes: Vec<String>,
    pub resolved: Resolved,
    /// What this build makes of the configuration ([`crate::run::effective`]), computed
    /// once here: the attribute every run file and checkpoint stores, and what `resume`
    /// holds a checkpoint's against.
    pub effective: serde_json::Value,
    parsed: Parsed,
}

/// The scene a spec resolves to.
#[derive(Clone, Debug)]
pub enum Scene {
    /// The SPH channel (laminar, eddy-viscosity or GLM).
    Channel(Box<Poiseuille>),
    /// A homogeneous ensemble (Langevin members or the eddy-viscosity ODE).
    Homogeneous(Homogeneous),
}

/// Every value a run uses, defaults filled.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The ensemble's name (`name`; default `langevin-sph`): the Slurm jobs' name.
    pub name: String,
    /// Which members the scene and closure make: every command dispatches on it.
    pub members: MemberKind,
    pub variant: Variant,
    pub scene: Scene,
    /// The card's Langevin constants, each default the variant's own (a channel's GLM
    /// carries its copy in the scene).
    pub closure: Closure,
    pub scheme: Scheme,
    /// The step: `integrator.dt`, or `cfl` times the scheme's stable step on the scene.
    pub dt: f64,
    /// Output times, sorted.
    pub outputs: Vec<f64>,
    pub end: f64,
    /// (Channels) profiles are averaged over the outputs at or after this time.
    pub average_from: f64,
    pub ensemble: EnsembleBlock,
    pub plot: bool,
    /// Whether particle data is stored (members `0 .. ensemble.store_members`).
    pub store_particles: bool,
    /// Simulated time between checkpoints (none: only at a stop).
    pub checkpoint_every: Option<f64>,
    /// How many times the members' Wiener process is refined below its base step.
    pub noise_refine: u32,
}

impl Resolved {
    /// The channel scene (the caller dispatched on [`Resolved::members`]).
    pub fn channel(&self) -> &Poiseuille {
        match &self.scene {
            Scene::Channel(p) => p,
            Scene::Homogeneous(_) => panic!("a homogeneous configuration has no channel"),
        }
    }

    /// The homogeneous scene (the caller dispatched on [`Resolved::members`]).
    pub fn homogeneous(&self) -> &Homogeneous {
        match &self.scene {
            Scene::Homogeneous(h) => h,
            Scene::Channel(_) => panic!("a channel configuration is not homogeneous"),
        }
    }

    /// Members stored with their particle data: `0 .. store_members` of the whole ensemble,
    /// none when `output.particles` is false.
    pub fn stored_members(&self) -> usize {
        if self.store_particles {
            self.ensemble.store_members
        } else {
            0
        }
    }
}

/// Resolve a parsed spec, checking what the built scene decides (errors name the file, or
/// the `--set` argument that gave the key).
pub fn resolve(parsed: Parsed) -> Result<Loaded, ConfigError> {
    let spec = &parsed.spec;
    let scheme = spec.scheme();
    let members = spec.members();
    let outputs = spec.time.outputs();
    let end = spec.time.end;
    let range = |key: &str, value: String, allowed: String| {
        parsed.blame(ConfigError::Range {
            file: parsed.path.clone(),
            key: key.into(),
            value,
            allowed,
        })
    };
    let (scene, dt) = if spec.scene.kind.is_homogeneous() {
        let sc = Homogeneous::from_spec(spec);
        let dt = spec
            .integrator
            .dt
            .unwrap_or(spec.integrator.cfl / sc.omega.max(sc.shear_rate.abs()));
        (Scene::Homogeneous(sc), dt)
    } else {
        let p = Poiseuille::from_spec(spec);
        if let Err((key, value, allowed)) = p.check() {
            return Err(range(&key, value, allowed));
        }
        let limit = p.stable_step_limit(scheme);
        // `integrator.cfl` (at most 1) is a fraction of this limit: only a given dt can
        // exceed it.
        if let Some(dt) = spec.integrator.dt.filter(|dt| *dt > limit) {
            return Err(range(
                "integrator.dt",
                dt.to_string(),
                format!(
                    "<= {limit:.4e} s, the stable step of scheme {} on this scene (from the acoustic, viscous and body-force limits)",
                    scheme.name()
                ),
            ));
        }
        let dt = spec.integrator.dt.unwrap_or(spec.integrator.cfl * limit);
        (Scene::Channel(Box::new(p)), dt)
    };
    let resolved = Resolved {
        name: spec.name.clone().unwrap_or_else(|| "langevin-sph".into()),
        members,
        variant: spec.model.variant,
        scene,
        closure: spec.model.closure(),
        scheme,
        dt,
        outputs,
        end,
        average_from: spec.output.average_from.unwrap_or(0.5 * end),
        ensemble: spec.ensemble.clone(),
        plot: spec.output.plot,
        store_particles: spec.output.particles,
        checkpoint_every: spec.output.checkpoint_every,
        noise_refine: spec.noise_refine(),
    };
    let mut loaded = Loaded {
        path: parsed.path.clone(),
        toml: parsed.toml.clone(),
        spec: parsed.spec.clone(),
        notes: parsed.notes.clone(),
        resolved,
        effective: serde_json::Value::Null,
        parsed,
    };
    loaded.effective = crate::run::effective(&loaded);
    Ok(loaded)
}

/// Load, validate and resolve an ensemble spec with `--set` overrides.
pub fn load(path: &Path, sets: &[String]) -> Result<Loaded, ConfigError> {
    resolve(config::load(path, sets)?)
}

/// Load and resolve a stored configuration (a run's or checkpoint's); errors name `origin`.
pub fn load_text(text: &str, origin: &Path, sets: &[String]) -> Result<Loaded, ConfigError> {
    resolve(config::load_text(text, origin, sets)?)
}

impl Loaded {
    /// This configuration with a typed edit (a sweep's point, c0-check's second run),
    /// validated and resolved as a file would be: the errors name this file and the key.
    pub fn with(&self, edit: impl FnOnce(&mut EnsembleSpec)) -> Result<Loaded, ConfigError> {
        resolve(self.parsed.with(edit)?)
    }

    /// A configuration that comes from a stored table (merge), validated and resolved.
    pub fn from_table(config: &toml::Table, path: &Path) -> anyhow::Result<Loaded> {
        Ok(resolve(Parsed::from_table(config, path)?)?)
    }
}
