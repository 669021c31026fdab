//! The channel driver: SPH plane Poiseuille flow, laminar (Fig. 1, against the Morris
//! series) or turbulent with the mixing-length model (Fig. 2, against the 1-D solution).

pub mod checkpoint;
pub mod output;
pub mod plots;
pub mod profiles;

use super::RunOptions;

use crate::error::RunFailure;
use crate::io::{Dataset, RunFile};
use crate::run::members::{self, Member, Members};
use crate::run::{Loaded, Resolved};
use crate::scene::poiseuille::Poiseuille;
use crate::sph::{ParticleKind, SphSystem};
use anyhow::Result;
use profiles::{Bins, ProfileFrame};
use serde_json::json;

/// Error of the fluid x-velocity against the Morris series at one output time.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ProfileError {
    pub time: f64,
    /// `sqrt(mean (u - u_ref)^2) / u_max`.
    pub rel_l2: f64,
    /// `max |u - u_ref| / u_max`.
    pub rel_max: f64,
}

/// Frames stored at the output times.
#[derive(Default)]
pub struct Frames {
    pub time: Vec<f64>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    /// Per-particle eddy viscosity (turbulent channel only).
    pub nu_t: Vec<f64>,
}

/// The result of integrating a channel scene.
pub struct ChannelRun {
    pub scene: Poiseuille,
    pub kind: Vec<u8>,
    pub frames: Frames,
    pub errors: Vec<ProfileError>,
    pub profiles: Vec<ProfileFrame>,
    pub steps: u64,
    pub dt: f64,
    pub drift_evaluations: u64,
    /// Fluid particles put back above the reflection plane (turbulent channel; 0 while
    /// the particles keep their layers).
    pub wall_reflections: u64,
    /// Steps already taken when this process began (a resumed run): the speed counts
    /// only the steps over `wall_seconds`, which is this process's.
    pub steps_resumed: u64,
    pub wall_seconds: f64,
    pub fluid: usize,
    pub failure: Option<(RunFailure, Vec<f64>, f64)>,
}

pub fn describe(loaded: &Loaded) -> serde_json::Value {
    let r = &loaded.resolved;
    let p = r.channel();
    let dt = r.dt;
    let (wall, glm) = (
        p.turbulent.as_ref().map(|t| t.wall_function),
        p.langevin.is_some(),
    );
    let passes: Vec<serde_json::Value> = crate::sph::system::Pass::list(wall, glm)
        .iter()
        .map(|x| {
            let (reads, writes) = x.io(wall, glm);
            json!({"pass": x.name(), "reads": reads, "writes": writes})
        })
        .collect();
    let mut v = json!({
        "scene": p,
        "wall_layers": p.wall_layers(),
        "reynolds_number": p.reynolds_target,
        "body_force": p.body_force,
        "sound_speed": p.sound_speed,
        "scheme": r.scheme.name(),
        "dt": dt,
        "dt_limit": p.stable_step_limit(r.scheme),
        "steps": crate::sde::march::step_count(&r.outputs, dt),
        "particle_closure": p.particle_closure().name(),
        "passes": passes,
    });
    if let Some(t) = &p.turbulent {
        v["u_star"] = json!(t.reference.u_star);
        v["re_tau"] = json!(t.reference.re_tau());
        v["u_centre"] = json!(t.u_centre);
        v["first_layer_y_plus"] = json!(t.first_layer_y_plus);
    } else {
        v["u_max"] = json!(p.u_max());
    }
    v
}

fn profile_error<const D: usize>(
    p: &Poiseuille,
    sys: &SphSystem<D>,
    y: &[f64],
    t: f64,
) -> ProfileError {
    let (pos, vel, _) = sys.unpack(y);
    let (mut s2, mut mx, mut n) = (0.0, 0.0f64, 0usize);
    for i in 0..sys.n() {
        if sys.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let e = vel[i][0] - p.reference(pos[i][1], t);
        s2 += e * e;
        mx = mx.max(e.abs());
        n += 1;
    }
    let u = p.u_max();
    ProfileError {
        time: t,
        rel_l2: (s2 / n as f64).sqrt() / u,
        rel_max: mx / u,
    }
}

/// Where a channel run keeps its checkpoints, and the state it resumes from.
pub type Resumable<'a> = super::Resumable<'a, checkpoint::ChannelState>;

/// Integrate the channel scene (no output written).
pub fn integrate(loaded: &Loaded, progress: bool) -> ChannelRun {
    integrate_with(loaded, progress, Resumable::default())
}

/// Integrate, keeping checkpoints where `how` says, from its state if it has one.
pub fn integrate_with(loaded: &Loaded, progress: bool, how: Resumable) -> ChannelRun {
    let p = loaded.resolved.channel().clone();
    match p.dimension {
        3 => integrate_d::<3>(loaded, p, progress, how),
        _ => integrate_d::<2>(loaded, p, progress, how),
    }
}

fn integrate_d<const D: usize>(
    loaded: &Loaded,
    p: Poiseuille,
    progress: bool,
    mut how: Resumable,
) -> ChannelRun {
    let r = &loaded.resolved;
    let (mut sys, y0) = p.build::<D>();
    let (dt_max, outputs) = (r.dt, r.outputs.clone());
    if let Some((_, tau)) = sys.p.transport.as_mut() {
        *tau = 0.5 * dt_max;
    }
    let fluid = sys
        .kind
        .iter()
        .filter(|k| **k == ParticleKind::Fluid)
        .count();
    let kind = sys.kind.iter().map(|k| *k as u8).collect();
    let bins = Bins::new(&p);
    let member = Member::new(0, sys, r.scheme, y0, None);
    let record = Recorder {
        p: &p,
        bins: &bins,
        data: checkpoint::ChannelRecords::default(),
    };
    let mut run = Members::new(
        vec![member],
        record,
        &outputs,
        dt_max,
        loaded,
        "poiseuille",
        progress,
    );
    if let Some(st) = how.from.take() {
        // `run::resumable` checked the configuration and the outputs.
        if let Err(e) = run.resume_from(st) {
            panic!("a checkpoint of another channel: {e:#}");
        }
    }
    let driven = run.drive(&how);
    let sys = &run.members[0].sys;
    let (drift_evaluations, wall_reflections) = (sys.evaluations, sys.reflections);
    let steps = run.steps();
    let data = run.record.data;
    ChannelRun {
        kind,
        frames: data.frames,
        errors: data.errors,
        profiles: data.profiles,
        steps,
        dt: dt_max,
        drift_evaluations,
        wall_reflections,
        steps_resumed: driven.steps_resumed,
        wall_seconds: driven.wall_seconds,
        fluid,
        failure: run.failure,
        scene: p,
    }
}

/// What the channel records at each output of its one deterministic member (laminar or
/// eddy-viscosity: no random stream).
struct Recorder<'a> {
    p: &'a Poiseuille,
    bins: &'a Bins,
    data: checkpoint::ChannelRecords,
}

impl<const D: usize> members::Record<SphSystem<D>> for Recorder<'_> {
    type Saved = checkpoint::ChannelRecords;
    /// One output's records.
    type Item = checkpoint::ChannelRecords;

    fn recorded(&self, _k: usize) -> usize {
        self.data.frames.time.len()
    }

    fn observe(
        &self,
        t: f64,
        _k: usize,
        m: &mut Member<SphSystem<D>>,
    ) -> Result<checkpoint::ChannelRecords, String> {
        let mut st = checkpoint::ChannelRecords::default();
        let (pos, vel, _) = m.sys.unpack(&m.y);
        st.frames.time.push(t);
        st.frames.position.extend(pos.iter().flatten());
        st.frames.velocity.extend(vel.iter().flatten());
        let mut viscous = Vec::new();
        if self.p.turbulent.is_some() {
            // The viscous operator on this arrangement with the 1-D solution's
            // velocities; then the per-particle fields of this state, not of the last
            // stage (nor of the substituted one).
            viscous = m.sys.viscous_acceleration_of(&m.y, |y| self.p.steady(y));
            m.sys.field_passes(&m.y);
            st.frames.nu_t.extend_from_slice(&m.sys.fields.nu_t);
        } else {
            st.errors.push(profile_error(self.p, &m.sys, &m.y, t));
        }
        st.profiles.push(profiles::sample(
            self.p, self.bins, &m.sys, &m.y, t, &viscous,
        ));
        Ok(st)
    }

    fn keep(&mut self, _k: usize, _t: f64, item: checkpoint::ChannelRecords) {
        let (d, f) = (&mut self.data, item.frames);
        d.frames.time.extend(f.time);
        d.frames.position.extend(f.position);
        d.frames.velocity.extend(f.velocity);
        d.frames.nu_t.extend(f.nu_t);
        d.errors.extend(item.errors);
        d.profiles.extend(item.profiles);
    }

    fn push(&self, f: &mut RunFile) {
        checkpoint::push(f, &self.data, self.bins.count);
    }

    fn restore(&mut self, saved: checkpoint::ChannelRecords) {
        self.data = saved;
    }
}

/// The outputs the time average uses: `output.average_from` on (the second half by
/// default).
fn averaged<'a>(r: &'a ChannelRun, cfg: &Resolved) -> Vec<&'a ProfileFrame> {
    let v: Vec<&ProfileFrame> = r
        .profiles
        .iter()
        .filter(|f| f.time >= cfg.average_from - 1e-9 * cfg.end)
        .collect();
    if v.is_empty() {
        r.profiles.last().into_iter().collect()
    } else {
        v
    }
}

/// The wall-unit diagnostics of a turbulent run's time-averaged profile (`None` for a
/// laminar scene or a run that stopped before its first output).
pub fn wall_units(r: &ChannelRun, cfg: &Resolved) -> Option<profiles::WallUnits> {
    let bins = Bins::new(&r.scene);
    let avg = averaged(r, cfg);
    if avg.is_empty() {
        return None;
    }
    let (u, _) = profiles::mean_and_stderr(bins.count, &avg, |f| &f.u);
    let (u_ref, _) = profiles::mean_and_stderr(bins.count, &avg, |f| &f.u_ref);
    profiles::wall_units(&r.scene, &bins, &avg, &u, &u_ref)
}

/// Run, then write `run.h5`, `summary.json` and the plots.
pub fn run(loaded: &Loaded, opts: &RunOptions) -> Result<serde_json::Value> {
    resume(loaded, None, opts)
}

/// Run from `from` (a checkpoint's state) or from the start, keeping checkpoints where
/// `opts` says, then write the outputs.
pub fn resume(
    loaded: &Loaded,
    from: Option<checkpoint::ChannelState>,
    opts: &RunOptions,
) -> Result<serde_json::Value> {
    std::fs::create_dir_all(&opts.out)?;
    let final_checkpoint = opts.out.join("checkpoint.h5");
    let how = Resumable::of(opts, &final_checkpoint, from);
    let r = integrate_with(loaded, opts.progress, how);
    output::write(loaded, r, opts)
}
