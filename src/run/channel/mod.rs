//! The channel driver: SPH plane Poiseuille flow, laminar (Fig. 1, against the Morris
//! series) or turbulent with the mixing-length model (Fig. 2, against the 1-D solution).

pub mod checkpoint;
pub mod plots;
pub mod profiles;

use super::RunOptions;
use crate::config::{EnsembleSpec, Loaded};
use crate::error::RunFailure;
use crate::io::{Dataset, RunFile};
use crate::run::runner::{Outcome, Stop};
use crate::scene::poiseuille::Poiseuille;
use crate::sde::{march, Integrator, SdeSystem};
use crate::sph::{ParticleKind, SphSystem};
use anyhow::Result;
use profiles::{Bins, ProfileFrame};
use serde_json::json;
use std::time::Instant;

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

/// The step the run uses: `integrator.dt`, or `cfl` times the scheme's stable step on
/// the scene (so a resolution change keeps the same fraction of it).
pub fn step_size(spec: &EnsembleSpec, scene: &Poiseuille) -> f64 {
    spec.integrator
        .dt
        .unwrap_or_else(|| spec.integrator.cfl * scene.stable_step_limit(spec.scheme()))
}

pub fn describe(loaded: &Loaded) -> serde_json::Value {
    let spec = &loaded.spec;
    let p = Poiseuille::from_spec(spec);
    let dt = step_size(spec, &p);
    let passes: Vec<&str> = crate::sph::system::Pass::list(
        p.turbulent.as_ref().map(|t| t.wall_function),
        p.langevin.is_some(),
    )
    .iter()
    .map(|x| x.name())
    .collect();
    let mut v = json!({
        "scene": p,
        "wall_layers": p.wall_layers(),
        "reynolds_number": spec.scene.reynolds.unwrap_or(p.reynolds),
        "body_force": p.body_force,
        "sound_speed": p.sound_speed,
        "scheme": spec.scheme().name(),
        "dt": dt,
        "dt_limit": p.stable_step_limit(spec.scheme()),
        "steps": crate::sde::march::step_count(&spec.time.outputs(), dt),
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
    let p = Poiseuille::from_spec(&loaded.spec);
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
    let spec = &loaded.spec;
    let (mut sys, y0) = p.build::<D>();
    let dt_max = step_size(spec, &p);
    let outputs = spec.time.outputs();
    let mut integ = Integrator::new(spec.scheme(), sys.dim());
    let fluid = sys
        .kind
        .iter()
        .filter(|k| **k == ParticleKind::Fluid)
        .count();
    let bins = Bins::new(&p);
    let pb = super::progress::bar(
        crate::sde::march::step_count(&outputs, dt_max),
        progress,
        "step",
    );
    let mut st = how.from.take().unwrap_or_else(|| checkpoint::ChannelState {
        y: y0,
        ..Default::default()
    });
    let steps_resumed = st.steps;
    if !st.cached_y.is_empty() {
        integ.restore_split_cache(
            std::mem::take(&mut st.cached_y),
            std::mem::take(&mut st.rates),
        );
    }
    sys.evaluations = st.evaluations;
    sys.reflections = st.reflections;
    pb.set_position(st.steps);
    let start = Instant::now();
    let mut run = Members {
        last_good: st.y.clone(),
        p: &p,
        sys,
        integ,
        st,
        bins: &bins,
        outputs: &outputs,
        dt: dt_max,
        loaded,
        pb,
        failure: None,
    };
    let outcome = super::runner::drive(&mut run, &outputs, spec.output.checkpoint_every, &how);
    run.pb.finish_and_clear();
    let Members {
        sys,
        st,
        mut failure,
        ..
    } = run;
    let stopped = |message: String| {
        let f = RunFailure {
            step: st.steps,
            time: st.t,
            member: 0,
            message,
        };
        Some((f, st.y.clone(), st.t))
    };
    match outcome {
        Outcome::Finished | Outcome::Failed => {}
        Outcome::Interrupted(message) => failure = stopped(message),
        Outcome::CheckpointFailed(e) => failure = stopped(format!("{e:#}")),
    }
    ChannelRun {
        kind: sys.kind.iter().map(|k| *k as u8).collect(),
        scene: p,
        frames: st.frames,
        errors: st.errors,
        profiles: st.profiles,
        steps: st.steps,
        dt: dt_max,
        drift_evaluations: sys.evaluations,
        wall_reflections: sys.reflections,
        steps_resumed,
        wall_seconds: start.elapsed().as_secs_f64(),
        fluid,
        failure,
    }
}

/// The channel's one deterministic member (laminar or eddy-viscosity: no random stream)
/// as the runner drives it; `st` is its live state and record.
struct Members<'a, const D: usize> {
    p: &'a Poiseuille,
    sys: SphSystem<D>,
    integ: Integrator,
    st: checkpoint::ChannelState,
    last_good: Vec<f64>,
    bins: &'a Bins,
    outputs: &'a [f64],
    dt: f64,
    loaded: &'a Loaded,
    pb: super::progress::Progress,
    failure: Option<(RunFailure, Vec<f64>, f64)>,
}

impl<const D: usize> super::runner::Ensemble for Members<'_, D> {
    fn recorded(&self) -> usize {
        self.st.frames.time.len()
    }

    fn advance(&mut self, n: usize) -> Result<(), Stop> {
        let turbulent = self.p.turbulent.is_some();
        while self.recorded() < n {
            let t_out = self.outputs[self.recorded()];
            let st = &mut self.st;
            let (sys, integ, last_good, pb) = (
                &mut self.sys,
                &mut self.integ,
                &mut self.last_good,
                &self.pb,
            );
            let (mut t, mut steps) = (st.t, st.steps);
            let y = &mut st.y;
            let marched = march::<Stop>(&mut t, t_out, self.dt, |t, dt| {
                super::runner::check()?;
                last_good.copy_from_slice(y);
                if let Err(e) = integ.step(sys, t, dt, y, None) {
                    let f = RunFailure {
                        step: steps + 1,
                        time: t + dt,
                        member: 0,
                        message: e.message,
                    };
                    self.failure = Some((f, last_good.clone(), t));
                    return Err(Stop::Failed);
                }
                steps += 1;
                if steps.is_multiple_of(64) {
                    pb.set_message(format!("t = {:.3} s", t + dt));
                    pb.set_position(steps);
                }
                Ok(())
            });
            (st.t, st.steps) = (t, steps);
            marched?;
            let (pos, vel, _) = self.sys.unpack(&st.y);
            st.frames.time.push(t);
            st.frames.position.extend(pos.iter().flatten());
            st.frames.velocity.extend(vel.iter().flatten());
            if turbulent {
                // The per-particle fields of this state, not of the last stage.
                self.sys.field_passes(&st.y);
                st.frames.nu_t.extend_from_slice(&self.sys.fields.nu_t);
            } else {
                st.errors.push(profile_error(self.p, &self.sys, &st.y, t));
            }
            st.profiles
                .push(profiles::sample(self.p, self.bins, &self.sys, &st.y, t));
        }
        Ok(())
    }

    fn checkpoint(&self, path: &std::path::Path) -> anyhow::Result<()> {
        checkpoint::write(
            path,
            self.loaded,
            &self.st,
            self.bins.count,
            self.integ.split_cache(),
            (self.sys.evaluations, self.sys.reflections),
        )
    }

    fn clock(&self) -> String {
        format!("t = {} s", crate::io::plot::short(self.st.t))
    }
}

/// The outputs the time average uses: `output.average_from` on, or the second half.
fn averaged<'a>(r: &'a ChannelRun, spec: &EnsembleSpec) -> Vec<&'a ProfileFrame> {
    let from = spec.output.average_from.unwrap_or(0.5 * spec.time.end);
    let v: Vec<&ProfileFrame> = r
        .profiles
        .iter()
        .filter(|f| f.time >= from - 1e-9 * spec.time.end)
        .collect();
    if v.is_empty() {
        r.profiles.last().into_iter().collect()
    } else {
        v
    }
}

/// The wall-unit diagnostics of a turbulent run's time-averaged profile (`None` for a
/// laminar scene or a run that stopped before its first output).
pub fn wall_units(r: &ChannelRun, spec: &EnsembleSpec) -> Option<profiles::WallUnits> {
    let bins = Bins::new(&r.scene);
    let avg = averaged(r, spec);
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
    let spec = &loaded.spec;
    std::fs::create_dir_all(&opts.out)?;
    let final_checkpoint = opts.out.join("checkpoint.h5");
    let how = Resumable::of(opts, &final_checkpoint, from);
    let r = integrate_with(loaded, opts.progress, how);
    let d = r.scene.dimension;
    let n = r.kind.len();
    let t_count = r.frames.time.len();
    let bins = Bins::new(&r.scene);
    let nb = bins.count;
    std::fs::create_dir_all(&opts.out)?;
    let mut file = RunFile::new(&loaded.resolved, "poiseuille", spec.ensemble.seed);
    file.push_particle_kinds(&r.kind);
    if spec.output.particles && spec.ensemble.store_members > 0 {
        file.push_member_frames(&crate::io::h5::MemberFrames {
            index: 0,
            particles: n,
            dimension: d,
            time: &r.frames.time,
            position: &r.frames.position,
            velocity: &r.frames.velocity,
            fields: vec![("nu_t", &r.frames.nu_t)],
        });
    }
    // Profiles: every output, then the time average. One deterministic member: the
    // SE of an output is NaN; that of the average is across the averaged outputs (what
    // varies between them is the sliding of the particle layers).
    let avg = averaged(&r, spec);
    file.push(Dataset::f64("/profiles/y", vec![nb], bins.centres()));
    file.push(Dataset::f64(
        "/profiles/time",
        vec![t_count],
        r.profiles.iter().map(|f| f.time).collect(),
    ));
    file.push(Dataset::f64(
        "/profiles/u_stderr",
        vec![t_count, nb],
        vec![f64::NAN; t_count * nb],
    ));
    let turbulent = r.scene.turbulent.is_some();
    let (mut u_avg, mut u_se) = (Vec::new(), Vec::new());
    for (name, get) in profiles::quantities(turbulent) {
        file.push(Dataset::f64(
            format!("/profiles/{name}"),
            vec![t_count, nb],
            r.profiles.iter().flat_map(|f| get(f).to_vec()).collect(),
        ));
        let (mean, se) = profiles::mean_and_stderr(nb, &avg, get);
        if name == "u" {
            file.push(Dataset::f64(
                "/profiles/average/u_stderr",
                vec![nb],
                se.clone(),
            ));
            (u_avg, u_se) = (mean.clone(), se);
        }
        file.push(Dataset::f64(
            format!("/profiles/average/{name}"),
            vec![nb],
            mean,
        ));
    }
    if turbulent {
        // The pair forces' flux across the two walls' planes: what the wall pairs pass.
        file.push(Dataset::f64(
            "/profiles/shear_stress/pair_flux_wall",
            vec![t_count, 2],
            r.profiles.iter().flat_map(|f| f.pair_wall).collect(),
        ));
        let n = avg.len().max(1) as f64;
        file.push(Dataset::f64(
            "/profiles/average/shear_stress/pair_flux_wall",
            vec![2],
            (0..2)
                .map(|w| avg.iter().map(|f| f.pair_wall[w]).sum::<f64>() / n)
                .collect(),
        ));
    }
    file.push(Dataset::f64(
        "/profiles/average/time_range",
        vec![2],
        vec![
            avg.first().map_or(f64::NAN, |f| f.time),
            avg.last().map_or(f64::NAN, |f| f.time),
        ],
    ));
    let ref_y: Vec<f64> = (0..=400)
        .map(|j| r.scene.width * j as f64 / 400.0)
        .collect();
    if let Some(t) = &r.scene.turbulent {
        file.push(Dataset::f64(
            "/reference/profile_y",
            vec![ref_y.len()],
            ref_y.clone(),
        ));
        file.push(Dataset::f64(
            "/reference/profile_u",
            vec![ref_y.len()],
            ref_y.iter().map(|&y| t.reference.velocity(y)).collect(),
        ));
    } else {
        let ref_u: Vec<f64> = (0..t_count)
            .flat_map(|k| {
                let t = r.frames.time[k];
                let frame = &r.frames.position[k * n * d..(k + 1) * n * d];
                (0..n).map(move |i| (frame[i * d + 1], t))
            })
            .map(|(y, t)| {
                if y > 0.0 && y < r.scene.width {
                    r.scene.reference(y, t)
                } else {
                    0.0
                }
            })
            .collect();
        file.push(Dataset::f64(
            "/reference/velocity_x",
            vec![t_count, n],
            ref_u,
        ));
    }
    if let Some((f, state, t)) = &r.failure {
        file.push_last_good(*t, f.member, n, d, state);
    }
    file.write(&opts.out.join("run.h5"))?;

    let rate = r.fluid as f64 * (r.steps - r.steps_resumed) as f64 / r.wall_seconds.max(1e-12);
    let mut summary = json!({
        "status": if r.failure.is_some() { "failed" } else { "ok" },
        "failure": r.failure.as_ref().map(|f| f.0.to_string()),
        "scene": "poiseuille",
        "variant": spec.model.variant.name(),
        "dimension": d,
        "particles": n,
        "fluid_particles": r.fluid,
        "steps": r.steps,
        "dt": r.dt,
        "scheme": spec.scheme().name(),
        "drift_evaluations": r.drift_evaluations,
        "wall_reflections": r.wall_reflections,
        "wall_seconds": r.wall_seconds,
        "threads": rayon::current_num_threads(),
        "steps_resumed": r.steps_resumed,
        "particle_steps_per_second": rate,
        // The file's own value where it gives one (the solved 1-D channel's is that to
        // rounding: 63999.999999999935).
        "reynolds_target": spec.scene.reynolds.unwrap_or(r.scene.reynolds),
    });
    if turbulent {
        // A bin no fluid particle is in has no profile (NaN): say where and when, so that
        // the missing error figures are not misread.
        let empty: Vec<serde_json::Value> = r
            .profiles
            .iter()
            .filter_map(|f| {
                let b: Vec<usize> = (0..f.u.len()).filter(|&i| f.u[i].is_nan()).collect();
                (!b.is_empty()).then(|| json!({"time": f.time, "bins": b}))
            })
            .collect();
        if !empty.is_empty() {
            eprintln!(
                "warning: {} of {} outputs have profile bins without a fluid particle (first at t = {} s, bins {}): their profile is NaN and the error figures over them are null (empty_profile_bins in summary.json)",
                empty.len(),
                r.profiles.len(),
                empty[0]["time"],
                empty[0]["bins"]
            );
        }
        summary["empty_profile_bins"] = json!(empty);
        let wu = wall_units(&r, spec);
        if let (Some(wu), None) = (&wu, &r.failure) {
            let t = r.scene.turbulent.as_ref().expect("turbulent");
            summary["u_star"] = json!({
                "lower": wu.u_star_lower,
                "upper": wu.u_star_upper,
                "force_balance": wu.u_star_force_balance,
                "reference_1d": wu.u_star_reference,
            });
            summary["re_bulk"] = json!(wu.re_bulk);
            summary["re_tau"] = json!(wu.re_tau);
            summary["error_vs_1d"] = json!(wu.error_vs_1d);
            summary["log_law_slope"] = json!({
                "sph": wu.log_slope,
                "reference_1d": wu.log_slope_1d,
                "points": wu.log_slope_points,
                "range_y_plus": [100.0, 0.2 * t.reference.re_tau()],
            });
            summary["wall_function"] = json!(t.wall_function.name());
            summary["viscous_form"] = json!(r.scene.viscous_form);
            summary["averaged_outputs"] = json!(avg.len());
            summary["error_vs_1d_by_output"] = json!(r
                .profiles
                .iter()
                .map(
                    |f| json!({"time": f.time, "rel_l2": profiles::frame_error(&r.scene, &bins, f)})
                )
                .collect::<Vec<_>>());
        }
    } else {
        summary["u_max"] = json!(r.scene.u_max());
        summary["error_vs_morris_series"] = json!(r.errors);
        if r.failure.is_none() {
            summary["max_rel_l2"] = json!(r.errors.iter().map(|e| e.rel_l2).fold(0.0, f64::max));
        }
    }
    crate::io::atomic::write_json(&opts.out.join("summary.json"), &summary)?;
    if spec.output.plot && t_count > 0 {
        if turbulent {
            plots::turbulent(&r, &bins, &avg, &u_avg, &u_se, &opts.out)?;
        } else {
            plots::laminar(&r, &opts.out.join("profiles.png"))?;
        }
    }
    if let Some((f, _, _)) = r.failure {
        return Err(f.into());
    }
    Ok(summary)
}
