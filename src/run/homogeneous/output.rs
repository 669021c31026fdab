//! Writing a homogeneous run: `run.h5`, `summary.json`, `reynolds_stress.png`.

use super::stats::max_z;
use super::{integrate, stationary, HomogeneousRun, Stats};
use crate::closure::{anisotropy, M3};
use crate::config::Loaded;
use crate::error::RunFailure;
use crate::io::plot::{plot, Figure, Series};
use crate::io::{Dataset, RunFile};
use crate::run::RunOptions;
use anyhow::Result;
use serde_json::json;

fn flat(v: &[M3]) -> Vec<f64> {
    v.iter().flat_map(|m| m.iter().flatten().copied()).collect()
}

/// Run, then write `run.h5`, `summary.json` and `reynolds_stress.png`.
pub fn run(loaded: &Loaded, opts: &RunOptions) -> Result<serde_json::Value> {
    let r = integrate(loaded, opts.progress)?;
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
    let mut file = RunFile::new(&loaded.resolved, r.scene.kind, loaded.spec.ensemble.seed);
    let n = r.scene.particles;
    file.push(Dataset::u8("/particles/kind", vec![n], vec![0; n]));
    let first = loaded.spec.ensemble.first_member;
    for (i, mem) in r.members.iter().enumerate() {
        let m = first + i;
        if let Some(v) = &mem.velocities {
            let t = v.len() / (3 * n);
            file.push(Dataset::f64(
                format!("/members/{m}/time"),
                vec![t],
                r.times[..t].to_vec(),
            ));
            file.push(Dataset::f64(
                format!("/members/{m}/velocity"),
                vec![t, n, 3],
                v.clone(),
            ));
        }
    }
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
    if loaded.spec.output.plot && nt > 1 {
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
    let ps = (m * r.scene.particles) as f64 * r.steps as f64 / r.wall_seconds.max(1e-12);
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
        "omega_dt": r.scene.omega * r.dt,
        "scheme": loaded.spec.scheme().name(),
        "wall_seconds": r.wall_seconds,
        "threads": rayon::current_num_threads(),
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
    let component = |v: &[M3], i: usize, j: usize| -> Vec<(f64, f64)> {
        r.times.iter().zip(v).map(|(&t, m)| (t, m[i][j])).collect()
    };
    let mut series = Vec::new();
    for (c, &(i, j, name)) in comps.iter().enumerate() {
        let mut sim = Series::line(format!("{name} ensemble"), component(&s.r, i, j), c);
        sim.band = r
            .times
            .iter()
            .zip(s.r.iter().zip(&s.r_se))
            .map(|(&t, (m, e))| (t, m[i][j] - 3.0 * e[i][j], m[i][j] + 3.0 * e[i][j]))
            .collect();
        series.push(sim);
        series.push(Series::markers(
            format!("{name} moment equations"),
            component(&r.reference, i, j),
            c,
        ));
    }
    plot(
        path,
        &Figure {
            title: "Reynolds stresses: ensemble mean (band: 3 standard errors) and exact moments",
            x_label: "time t (s)",
            y_label: "Reynolds stress (m^2/s^2)",
            log_x: false,
            log_y: false,
            legend: Default::default(),
        },
        &series,
    )
}

/// k(t): the ensemble (3-SE band), the exact moment equations and the eddy-viscosity model
/// of the same scene.
fn plot_k(r: &HomogeneousRun, s: &Stats, path: &std::path::Path) -> Result<()> {
    let mut ens = Series::line(
        "ensemble k",
        r.times.iter().zip(&s.k).map(|(&t, k)| (t, k.0)).collect(),
        0,
    );
    ens.band = r
        .times
        .iter()
        .zip(&s.k)
        .map(|(&t, k)| (t, k.0 - 3.0 * k.1, k.0 + 3.0 * k.1))
        .collect();
    let trace = |m: &M3| 0.5 * (m[0][0] + m[1][1] + m[2][2]);
    let series = [
        ens,
        Series::markers(
            "moment equations",
            r.times
                .iter()
                .zip(&r.reference)
                .map(|(&t, m)| (t, trace(m)))
                .collect(),
            1,
        ),
        Series::line(
            format!("eddy viscosity (C_mu = {})", r.closure.c_mu),
            r.times
                .iter()
                .zip(&r.eddy_viscosity)
                .map(|(&t, m)| (t, m.k))
                .collect(),
            2,
        ),
    ];
    plot(
        path,
        &Figure {
            title:
                "Turbulent kinetic energy: Langevin ensemble (band: 3 SE), moments, eddy viscosity",
            x_label: "time t (s)",
            y_label: "k (m^2/s^2)",
            log_x: false,
            log_y: false,
            legend: Default::default(),
        },
        &series,
    )
}
