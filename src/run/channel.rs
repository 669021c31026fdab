//! The channel driver: SPH start-up Poiseuille flow, one deterministic member.

use super::RunOptions;
use crate::config::Loaded;
use crate::error::RunFailure;
use crate::io::plot::{plot, Figure, Series};
use crate::io::{Dataset, RunFile};
use crate::scene::poiseuille::Poiseuille;
use crate::sde::{march, Integrator, SdeSystem};
use crate::sph::{ParticleKind, SphSystem};
use anyhow::Result;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::json;
use std::time::Instant;

/// Error of the fluid x-velocity against the series at one output time.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ProfileError {
    pub time: f64,
    /// `sqrt(mean (u - u_ref)^2) / u_max`.
    pub rel_l2: f64,
    /// `max |u - u_ref| / u_max`.
    pub rel_max: f64,
}

/// Frames stored at the output times.
pub struct Frames {
    pub time: Vec<f64>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
}

/// The result of integrating a channel scene.
pub struct ChannelRun {
    pub scene: Poiseuille,
    pub kind: Vec<u8>,
    pub frames: Frames,
    pub errors: Vec<ProfileError>,
    pub steps: u64,
    pub dt: f64,
    pub drift_evaluations: u64,
    pub wall_seconds: f64,
    pub fluid: usize,
    pub failure: Option<(RunFailure, Vec<f64>, f64)>,
}

pub fn describe(loaded: &Loaded) -> serde_json::Value {
    let p = Poiseuille::from_spec(&loaded.spec);
    let dt = match p.dimension {
        3 => p.build::<3>().0.stable_dt(loaded.spec.integrator.cfl),
        _ => p.build::<2>().0.stable_dt(loaded.spec.integrator.cfl),
    };
    let dt = loaded.spec.integrator.dt.unwrap_or(dt);
    json!({
        "scene": p,
        "wall_layers": p.wall_layers(),
        "u_max": p.u_max(),
        "reynolds_number": p.body_force * (p.width / 2.0).powi(3) / (3.0 * p.viscosity * p.viscosity),
        "dt": dt,
        "steps": (loaded.spec.time.end / dt).ceil(),
    })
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

/// Integrate the channel scene (no output written).
pub fn integrate(loaded: &Loaded, progress: bool) -> ChannelRun {
    let p = Poiseuille::from_spec(&loaded.spec);
    match p.dimension {
        3 => integrate_d::<3>(loaded, p, progress),
        _ => integrate_d::<2>(loaded, p, progress),
    }
}

fn integrate_d<const D: usize>(loaded: &Loaded, p: Poiseuille, progress: bool) -> ChannelRun {
    let spec = &loaded.spec;
    let (mut sys, mut y) = p.build::<D>();
    let dt_max = spec
        .integrator
        .dt
        .unwrap_or_else(|| sys.stable_dt(spec.integrator.cfl));
    let outputs = spec.time.outputs();
    let mut integ = Integrator::new(spec.integrator.scheme, sys.dim());
    let fluid = sys
        .kind
        .iter()
        .filter(|k| **k == ParticleKind::Fluid)
        .count();
    let pb = super::progress::bar((spec.time.end / dt_max).ceil() as u64, progress);
    let mut frames = Frames {
        time: Vec::new(),
        position: Vec::new(),
        velocity: Vec::new(),
    };
    let mut errors = Vec::new();
    let mut last_good = y.clone();
    let (mut t, mut steps) = (0.0f64, 0u64);
    let mut failure = None;
    let start = Instant::now();
    for &t_out in &outputs {
        let marched = march(&mut t, t_out, dt_max, |t, dt| {
            last_good.copy_from_slice(&y);
            integ
                .step(&mut sys, t, dt, &mut y, None::<&mut Xoshiro256PlusPlus>)
                .map_err(|e| RunFailure {
                    step: steps + 1,
                    time: t + dt,
                    member: 0,
                    message: e.message,
                })?;
            steps += 1;
            if steps.is_multiple_of(64) {
                pb.set_position(steps);
                pb.set_message(format!("t = {:.1} s", t + dt));
            }
            Ok(())
        });
        if let Err(f) = marched {
            failure = Some((f, last_good.clone(), t));
            break;
        }
        let (pos, vel, _) = sys.unpack(&y);
        frames.time.push(t);
        frames.position.extend(pos.iter().flatten());
        frames.velocity.extend(vel.iter().flatten());
        errors.push(profile_error(&p, &sys, &y, t));
    }
    pb.finish_and_clear();
    ChannelRun {
        kind: sys.kind.iter().map(|k| *k as u8).collect(),
        scene: p,
        frames,
        errors,
        steps,
        dt: dt_max,
        drift_evaluations: sys.evaluations,
        wall_seconds: start.elapsed().as_secs_f64(),
        fluid,
        failure,
    }
}

/// Run, then write `run.h5`, `summary.json` and `profiles.png`.
pub fn run(loaded: &Loaded, opts: &RunOptions) -> Result<serde_json::Value> {
    let r = integrate(loaded, opts.progress);
    let d = r.scene.dimension;
    let n = r.kind.len();
    let t_count = r.frames.time.len();
    std::fs::create_dir_all(&opts.out)?;
    let mut file = RunFile::new(&loaded.resolved, "poiseuille", loaded.spec.ensemble.seed);
    file.push(Dataset::u8("/particles/kind", vec![n], r.kind.clone()));
    if loaded.spec.output.particles && loaded.spec.ensemble.store_members > 0 {
        file.push(Dataset::f64(
            "/members/0/time",
            vec![t_count],
            r.frames.time.clone(),
        ));
        file.push(Dataset::f64(
            "/members/0/position",
            vec![t_count, n, d],
            r.frames.position.clone(),
        ));
        file.push(Dataset::f64(
            "/members/0/velocity",
            vec![t_count, n, d],
            r.frames.velocity.clone(),
        ));
    }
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
    if let Some((_, state, t)) = &r.failure {
        file.push(Dataset::f64("/last_good/time", vec![1], vec![*t]));
        file.push(Dataset::f64(
            "/last_good/position",
            vec![n, d],
            state[..n * d].to_vec(),
        ));
        file.push(Dataset::f64(
            "/last_good/velocity",
            vec![n, d],
            state[n * d..2 * n * d].to_vec(),
        ));
    }
    file.write(&opts.out.join("run.h5"))?;

    let rate = r.fluid as f64 * r.steps as f64 / r.wall_seconds.max(1e-12);
    let summary = json!({
        "status": if r.failure.is_some() { "failed" } else { "ok" },
        "failure": r.failure.as_ref().map(|f| f.0.to_string()),
        "scene": "poiseuille",
        "dimension": d,
        "particles": n,
        "fluid_particles": r.fluid,
        "steps": r.steps,
        "dt": r.dt,
        "scheme": loaded.spec.integrator.scheme.name(),
        "drift_evaluations": r.drift_evaluations,
        "wall_seconds": r.wall_seconds,
        "threads": rayon::current_num_threads(),
        "particle_steps_per_second": rate,
        "u_max": r.scene.u_max(),
        "error_vs_morris_series": r.errors,
        "max_rel_l2": r.errors.iter().map(|e| e.rel_l2).fold(0.0, f64::max),
    });
    crate::io::atomic::write_json(&opts.out.join("summary.json"), &summary)?;
    if loaded.spec.output.plot && t_count > 0 {
        plot_profiles(&r, &opts.out.join("profiles.png"))?;
    }
    if let Some((f, _, _)) = r.failure {
        return Err(f.into());
    }
    Ok(summary)
}

fn plot_profiles(r: &ChannelRun, path: &std::path::Path) -> Result<()> {
    let d = r.scene.dimension;
    let n = r.kind.len();
    let mut series = Vec::new();
    for (k, &t) in r.frames.time.iter().enumerate() {
        let pos = &r.frames.position[k * n * d..(k + 1) * n * d];
        let vel = &r.frames.velocity[k * n * d..(k + 1) * n * d];
        let pts: Vec<(f64, f64)> = (0..n)
            .filter(|&i| r.kind[i] == 0)
            .map(|i| (vel[i * d] * 1e3, pos[i * d + 1] * 1e3))
            .collect();
        series.push(Series::markers(format!("SPH, t = {t} s"), pts, k));
        let line: Vec<(f64, f64)> = (0..=200)
            .map(|j| {
                let y = r.scene.width * j as f64 / 200.0;
                (r.scene.reference(y, t) * 1e3, y * 1e3)
            })
            .collect();
        let mut s = Series::line(format!("series, t = {t} s"), line, k);
        s.name = if k == 0 {
            "Morris series (lines)".into()
        } else {
            String::new()
        };
        series.push(s);
    }
    plot(
        path,
        &Figure {
            title: "Start-up Poiseuille flow: SPH (markers) against the Morris series (lines)",
            x_label: "velocity u_x (mm/s)",
            y_label: "height y (mm)",
            log_x: false,
            log_y: false,
        },
        &series,
    )
}
