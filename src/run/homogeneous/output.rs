//! Writing a homogeneous run: `run.h5`, `summary.json`, `reynolds_stress.png`.

use super::stats::max_z;
use super::{stationary, HomogeneousRun, Stats};
use crate::closure::{anisotropy, M3};
use crate::error::RunFailure;
use crate::io::plot::{plot, Figure, Legend, Series, Shape};
use crate::io::Dataset;
use crate::run::Loaded;
use crate::run::RunOptions;
use anyhow::Result;
use serde_json::json;

/// Values per member and output in `/per_member/state`: r_ij (row-major), k, eps, P, C0.
pub const STATE_LEN: usize = 13;

fn flat(v: &[M3]) -> Vec<f64> {
    v.iter().flat_map(|m| m.iter().flatten().copied()).collect()
}

/// Run, then write `run.h5`, `summary.json` and `reynolds_stress.png`.
pub fn run(loaded: &Loaded, opts: &RunOptions) -> Result<serde_json::Value> {
    resume(loaded, None, opts)
}

/// Run from these members (a checkpoint's), or from the start, keeping checkpoints where
/// `opts` says; the final state goes into the result as `checkpoint.h5` when the spec asks
/// for checkpoints.
pub fn resume(
    loaded: &Loaded,
    from: Option<super::From>,
    opts: &RunOptions,
) -> Result<serde_json::Value> {
    std::fs::create_dir_all(&opts.out)?;
    let final_checkpoint = opts.out.join("checkpoint.h5");
    let how = super::Resumable::of(opts, &final_checkpoint, from);
    write(
        loaded,
        super::integrate_with(loaded, opts.progress, how)?,
        opts,
    )
}

/// Write a run (integrated here, or merged from shards): `run.h5`, `summary.json`, plots.
pub fn write(loaded: &Loaded, r: HomogeneousRun, opts: &RunOptions) -> Result<serde_json::Value> {
    let failure = r.members.iter().find_map(|m| m.failure.clone());
    // Keep what every member completed: the output times all members reached.
    let nt = r.members.iter().map(|m| m.states.len()).min().unwrap_or(0);
    if let Some(f) = &failure {
        eprintln!("{f} (statistics are written for the {nt} output times all members reached)");
    }
    let r = HomogeneousRun {
        times: r.times[..nt].to_vec(),
        reference: r.reference[..nt.min(r.reference.len())].to_vec(),
        reference_eps: r.reference_eps[..nt.min(r.reference_eps.len())].to_vec(),
        eddy_viscosity: r.eddy_viscosity[..nt.min(r.eddy_viscosity.len())].to_vec(),
        lrr_ip: r.lrr_ip[..nt.min(r.lrr_ip.len())].to_vec(),
        members: r
            .members
            .into_iter()
            .map(|mut m| {
                m.states.truncate(nt);
                m
            })
            .collect(),
        ..r
    };
    let s = r.stats();
    std::fs::create_dir_all(&opts.out)?;
    let mut file = crate::run::run_file(loaded, r.scene.kind);
    let n = r.scene.particles;
    file.push_particle_kinds(&vec![0; n]);
    let first = loaded.resolved.ensemble.first_member;
    for (i, mem) in r.members.iter().enumerate() {
        let m = first + i;
        if let Some(v) = &mem.velocities {
            let t = v.len() / (3 * n);
            file.push_member_frames(&crate::io::h5::MemberFrames {
                index: m,
                particles: n,
                dimension: 3,
                time: &r.times[..t],
                position: &[],
                velocity: v,
                fields: Vec::new(),
            });
        }
    }
    // Every member's record at the outputs, so that shards merge from the members
    // themselves (`langevin-sph merge`): r_ij (9), k, eps, P, C0 per output.
    let ms = r.members.len();
    let mut per = Vec::with_capacity(ms * nt * STATE_LEN);
    for mem in &r.members {
        for st in &mem.states {
            per.extend(st.pack());
        }
    }
    file.push(Dataset::f64(
        "/per_member/state",
        vec![ms, nt, STATE_LEN],
        per,
    ));
    file.push(Dataset::u64(
        "/per_member/index",
        vec![ms],
        (0..ms).map(|i| (first + i) as u64).collect(),
    ));
    file.push(Dataset::u64(
        "/per_member/steps",
        vec![ms],
        r.members.iter().map(|m| m.steps).collect(),
    ));
    file.push(Dataset::f64("/stats/time", vec![nt], r.times.clone()));
    file.push(Dataset::f64(
        "/stats/reynolds_stress",
        vec![nt, 3, 3],
        flat(&s.r),
    ));
    file.push(Dataset::f64(
        "/stats/reynolds_stress_stderr",
        vec![nt, 3, 3],
        flat(&s.r_se),
    ));
    for (name, v) in [
        ("k", &s.k),
        ("epsilon", &s.eps),
        ("production", &s.production),
        ("c0", &s.c0),
    ] {
        file.push(Dataset::f64(
            format!("/stats/{name}"),
            vec![nt],
            v.iter().map(|x| x.0).collect(),
        ));
        file.push(Dataset::f64(
            format!("/stats/{name}_stderr"),
            vec![nt],
            v.iter().map(|x| x.1).collect(),
        ));
    }
    // Anisotropy b_ij of the ensemble-mean stresses and of the reference, and the
    // effective C_mu = -<u'v'> eps / (k^2 S) beside the eddy viscosity's 0.09.
    let b: Vec<M3> = s.r.iter().map(anisotropy).collect();
    let b_ref: Vec<M3> = r.reference.iter().map(anisotropy).collect();
    file.push(Dataset::f64("/stats/anisotropy", vec![nt, 3, 3], flat(&b)));
    file.push(Dataset::f64(
        "/reference/anisotropy",
        vec![nt, 3, 3],
        flat(&b_ref),
    ));
    let shear = r.scene.shear_rate;
    if shear != 0.0 {
        let c_mu: Vec<f64> = (0..nt)
            .map(|t| -s.r[t][0][1] * s.eps[t].0 / (s.k[t].0 * s.k[t].0 * shear))
            .collect();
        file.push(Dataset::f64("/stats/effective_c_mu", vec![nt], c_mu));
    }
    file.push(Dataset::f64(
        "/reference/reynolds_stress",
        vec![nt, 3, 3],
        flat(&r.reference),
    ));
    file.push(Dataset::f64(
        "/reference/eddy_viscosity_reynolds_stress",
        vec![nt, 3, 3],
        flat(&r.eddy_viscosity.iter().map(|m| m.r).collect::<Vec<_>>()),
    ));
    file.push(Dataset::f64(
        "/reference/eddy_viscosity_k",
        vec![nt],
        r.eddy_viscosity.iter().map(|m| m.k).collect(),
    ));
    file.push(Dataset::f64(
        "/reference/epsilon",
        vec![nt],
        r.reference_eps.clone(),
    ));
    if !r.lrr_ip.is_empty() {
        file.push(Dataset::f64(
            "/reference/lrr_ip_reynolds_stress",
            vec![nt, 3, 3],
            flat(&r.lrr_ip),
        ));
    }
    file.write(&opts.out.join("run.h5"))?;
    let summary = summarize(loaded, &r, &s, failure.as_ref());
    crate::io::atomic::write_json(&opts.out.join("summary.json"), &summary)?;
    if loaded.resolved.plot && nt > 1 {
        plot_stresses(&r, &s, &opts.out.join("reynolds_stress.png"))?;
        plot_k(&r, &s, &opts.out.join("k.png"))?;
    }
    if let Some(f) = failure {
        return Err(f.into());
    }
    Ok(summary)
}

fn summarize(
    loaded: &Loaded,
    r: &HomogeneousRun,
    s: &Stats,
    failure: Option<&RunFailure>,
) -> serde_json::Value {
    let nt = r.times.len();
    let m = r.members.len();
    let last = nt.saturating_sub(1);
    let (rl, kl, el) = (
        s.r.get(last).copied().unwrap_or_default(),
        s.k.get(last).map_or(0.0, |x| x.0),
        s.eps.get(last).map_or(0.0, |x| x.0),
    );
    let shear = r.scene.shear_rate;
    let c_mu = r.closure.c_mu;
    let nu_t = c_mu * kl * kl / el;
    let rel = if nt > 0 {
        s.relative_error(last, &r.reference[last])
    } else {
        f64::NAN
    };
    let member_steps: u64 = r.members.iter().map(|mm| mm.steps).sum();
    let ps = r.scene.particles as f64 * member_steps.saturating_sub(r.steps_resumed) as f64
        / r.wall_seconds.max(1e-12);
    // Frozen scenes are stationary after ~5 relaxation times (1/omega): average from there.
    let lyap = if r.scene.frozen {
        stationary(&r.closure, &r.scene).ok()
    } else {
        None
    };
    let avg = if m > 1 {
        r.time_average(5.0 / r.scene.omega)
    } else {
        None
    };
    json!({
        "status": if failure.is_some() { "failed" } else { "ok" },
        "failure": failure.map(|f| f.to_string()),
        "scene": r.scene.kind,
        "variant": r.closure.variant.name(),
        "members": m,
        "particles": r.scene.particles,
        "steps": r.steps,
        "dt": r.dt,
        "omega_dt": crate::io::plot::tidy(r.scene.omega * r.dt),
        "scheme": loaded.resolved.scheme.name(),
        "wall_seconds": r.wall_seconds,
        "threads": r.threads,
        "steps_resumed": r.steps_resumed,
        "particle_steps_per_second": ps,
        "max_deviation_from_reference_in_se": if m > 1 { s.max_deviation_in_se(&r.reference) } else { f64::NAN },
        "max_deviation_from_lrr_ip_in_se": if m > 1 && !r.lrr_ip.is_empty() { s.max_deviation_in_se(&r.lrr_ip) } else { f64::NAN },
        "relative_error_at_end": rel,
        "epsilon_equation": r.scene.epsilon_equation.map(|(c1, c2)| json!({"ceps1": c1, "ceps2": c2})),
        "max_deviation_of_epsilon_in_se": if m > 1 { s.eps_deviation_in_se(&r.reference_eps) } else { f64::NAN },
        "stationary_lyapunov": lyap.map(|x| x.0),
        "stationary_time_average": lyap.zip(avg).map(|((ly, _), a)| json!({
            "from_time": a.from_time,
            "outputs": a.outputs,
            "reynolds_stress": a.reynolds_stress,
            "stderr": a.stderr,
            "max_deviation_from_lyapunov_in_se": max_z(&a.reynolds_stress, &a.stderr, &ly),
        })),
        "final": {
            "time": r.times.get(last),
            "reynolds_stress": rl,
            "reference": r.reference.get(last),
            "k": kl,
            "epsilon": el,
            "anisotropy": if kl > 0.0 { Some(anisotropy(&rl)) } else { None },
            "minus_uv": -rl[0][1],
            "nu_t_S": nu_t * shear,
            "effective_c_mu": if shear != 0.0 { -rl[0][1] * el / (kl * kl * shear) } else { f64::NAN },
            "eddy_viscosity": r.eddy_viscosity.get(last).map(|e| json!({
                "k": e.k, "epsilon": e.eps, "minus_uv": -e.r[0][1], "c_mu": r.closure.c_mu,
            })),
        },
    })
}

fn plot_stresses(r: &HomogeneousRun, s: &Stats, path: &std::path::Path) -> Result<()> {
    let comps = [
        (0, 0, "<u'u'>"),
        (1, 1, "<v'v'>"),
        (2, 2, "<w'w'>"),
        (0, 1, "<u'v'>"),
    ];
    // Time from 0: the initial state (isotropic, 2k/3) is known exactly.
    let k0 = r.scene.k;
    let initial = |i: usize, j: usize| if i == j { 2.0 * k0 / 3.0 } else { 0.0 };
    let component = |v: &[M3], i: usize, j: usize| -> Vec<(f64, f64)> {
        std::iter::once((0.0, initial(i, j)))
            .chain(r.times.iter().zip(v).map(|(&t, m)| (t, m[i][j])))
            .collect()
    };
    let shapes = [Shape::Circle, Shape::Triangle, Shape::Square, Shape::Cross];
    let mut series = Vec::new();
    for (c, &(i, j, name)) in comps.iter().enumerate() {
        // The band first and wide enough to see: 3 SE either side of the mean.
        let mut sim = Series::line(
            format!("{name} ensemble (band: 3 SE)"),
            component(&s.r, i, j),
            c,
        );
        sim.band = std::iter::once((0.0, initial(i, j), initial(i, j)))
            .chain(
                r.times
                    .iter()
                    .zip(s.r.iter().zip(&s.r_se))
                    .map(|(&t, (m, e))| (t, m[i][j] - 3.0 * e[i][j], m[i][j] + 3.0 * e[i][j])),
            )
            .collect();
        series.push(sim);
        // The reference as hollow-looking markers of another shape per component, so that
        // a pair never shares a swatch with another pair and v'v' stays visible on w'w'.
        series.push(
            Series::markers(
                format!("{name} exact moments"),
                component(&r.reference, i, j),
                c,
            )
            .shaped(shapes[c]),
        );
    }
    // The deviation in standard errors: where the bands are thinner than the lines and
    // equal stresses (v'v' and w'w' in frozen-ou) lie on each other, this is what shows them.
    let mut dev = Vec::new();
    let (t0, t1) = (0.0, r.times.last().copied().unwrap_or(1.0));
    for (bound, name) in [(3.0, "+3 SE"), (-3.0, "-3 SE")] {
        let mut b = Series::line(name, vec![(t0, bound), (t1, bound)], 7);
        if bound < 0.0 {
            b.name = String::new();
        } else {
            b.name = "+-3 standard errors".into();
        }
        dev.push(b);
    }
    for (c, &(i, j, name)) in comps.iter().enumerate() {
        let z: Vec<(f64, f64)> = r
            .times
            .iter()
            .zip(s.r.iter().zip(&s.r_se))
            .zip(&r.reference)
            .filter(|((_, (_, e)), _)| e[i][j] > 0.0)
            .map(|((&t, (m, e)), rf)| (t, (m[i][j] - rf[i][j]) / e[i][j]))
            .collect();
        dev.push(Series::line("", z.clone(), c));
        dev.push(Series::markers(name, z, c).shaped(shapes[c]));
    }
    plot(
        &path.with_file_name("reynolds_stress_error.png"),
        &Figure {
            title: "Reynolds stresses: (ensemble mean - exact moments) / standard error",
            x_label: "time t (s)",
            y_label: "deviation (standard errors)",
            log_x: false,
            log_y: false,
            legend: Legend::Right,
        },
        &dev,
    )?;
    plot(
        path,
        &Figure {
            title:
                "Reynolds stresses: ensemble mean (lines, 3-SE bands) and exact moments (markers)",
            x_label: "time t (s)",
            y_label: "Reynolds stress (m^2/s^2)",
            log_x: false,
            log_y: false,
            legend: Legend::Right,
        },
        &series,
    )
}

/// k(t): the particles' energy `tr R / 2` (3-SE band) against the exact moment equations,
/// and the eddy-viscosity model of the same scene; in frozen-ou, the k held fixed.
fn plot_k(r: &HomogeneousRun, s: &Stats, path: &std::path::Path) -> Result<()> {
    let k0 = r.scene.k;
    let with0 = |v: Vec<(f64, f64)>, y0: f64| -> Vec<(f64, f64)> {
        std::iter::once((0.0, y0)).chain(v).collect()
    };
    let mut ens = Series::line(
        "particles' k = tr R / 2 (band: 3 SE)",
        with0(
            r.times
                .iter()
                .zip(&s.energy)
                .map(|(&t, k)| (t, k.0))
                .collect(),
            k0,
        ),
        0,
    );
    ens.band = std::iter::once((0.0, k0, k0))
        .chain(
            r.times
                .iter()
                .zip(&s.energy)
                .map(|(&t, k)| (t, k.0 - 3.0 * k.1, k.0 + 3.0 * k.1)),
        )
        .collect();
    let trace = |m: &M3| 0.5 * (m[0][0] + m[1][1] + m[2][2]);
    let moments = Series::markers(
        "exact moment equations, tr R / 2",
        with0(
            r.times
                .iter()
                .zip(&r.reference)
                .map(|(&t, m)| (t, trace(m)))
                .collect(),
            k0,
        ),
        1,
    );
    let eddy: Vec<(f64, f64)> = with0(
        r.times
            .iter()
            .zip(&r.eddy_viscosity)
            .map(|(&t, m)| (t, m.k))
            .collect(),
        k0,
    );
    let series = if r.scene.frozen {
        // The mean-field k the closure uses is held fixed, and the eddy-viscosity model's
        // k is that same value: one line, said once.
        vec![
            Series::line("k held fixed (closure and eddy-viscosity model)", eddy, 7),
            ens,
            moments,
        ]
    } else {
        // The model as crosses under the moments' dots, so that where all three agree
        // (decaying isotropic turbulence) each stays visible.
        vec![
            ens,
            Series::markers(
                format!("eddy-viscosity model (C_mu = {})", r.closure.c_mu),
                eddy,
                2,
            )
            .shaped(Shape::Cross),
            moments,
        ]
    };
    plot(
        path,
        &Figure {
            title: "Turbulent kinetic energy: the particles' tr R / 2 against the moment equations",
            x_label: "time t (s)",
            y_label: "k (m^2/s^2)",
            log_x: false,
            log_y: false,
            legend: Legend::Right,
        },
        &series,
    )
}
