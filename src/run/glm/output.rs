//! The GLM run's outputs in three separate steps: its statistics ([`statistics`], pure
//! functions of the recorded profiles: means and SEs across members per output, the
//! shear-stress budgets, the time average and its wall-unit diagnostics, the implied 1-D
//! closure), the plots of those statistics, and the writing of `run.h5` and
//! `summary.json` from them ([`write`]).

use super::reference::{self, Implied};
use super::stats::{self, MemberProfile, MemberSums};
use super::summary::{own_weight_summary, shear_budget, slope_1d, Budget};
use super::*;
use crate::scene::mixing_length::MixingLengthChannel;

/// Per bin: the mean and SE across members of each scalar of [`stats::scalars`], by name.
type Scalars = Vec<(&'static str, Vec<f64>, Vec<f64>)>;

/// The statistics of a GLM run (or of its merged shards).
pub struct Statistics {
    pub bins: Bins,
    /// Per output (`[T, nb]` each): every scalar's mean and SE across members.
    pub profiles: Scalars,
    /// Per output, the Reynolds stress's mean and SE across members, `[T, nb, 3, 3]`.
    pub stress: (Vec<f64>, Vec<f64>),
    /// Per output, the shear-stress budget of the members' mean profile.
    budgets: Vec<Budget>,
    /// The closure the GLM implies in 1-D, and its channel.
    pub implied: Implied,
    pub glm_1d: MixingLengthChannel,
    /// The time average, when any output is in its range.
    pub average: Option<Averaged>,
}

/// The time-averaged statistics.
pub struct Averaged {
    pub a: Averages,
    /// Every scalar's mean and SE across members, `[nb]` each.
    pub profiles: Scalars,
    /// The Reynolds stress's mean and SE across members, `[nb, 3, 3]`.
    pub stress: (Vec<f64>, Vec<f64>),
    /// The wall-unit diagnostics and the shear-stress budget.
    pub s: Summary,
    /// The implied 1-D solution's log-law slope over the same range.
    pub implied_slope: Option<f64>,
}

/// The mean and SE across `frames` of every scalar of [`stats::scalars`], per bin.
fn scalars_across(frames: &[&MemberProfile], nb: usize) -> Scalars {
    stats::scalars()
        .into_iter()
        .map(|(name, get)| {
            let (mean, se) = stats::across(frames, nb, get);
            (name, mean, se)
        })
        .collect()
}

/// The Reynolds stress's mean and SE across `frames`, `[nb, 3, 3]`.
fn stress_across(frames: &[&MemberProfile], nb: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut mean, mut se) = (vec![0.0; nb * 9], vec![0.0; nb * 9]);
    for b in 0..nb {
        for c in 0..9 {
            let x: Vec<f64> = frames.iter().map(|p| p.stress[b][c / 3][c % 3]).collect();
            let (a, s) = crate::ensemble::mean_se(&x);
            mean[b * 9 + c] = a;
            se[b * 9 + c] = s;
        }
    }
    (mean, se)
}

/// The statistics of `r`: pure functions of its recorded profiles.
pub fn statistics(loaded: &Loaded, r: &GlmRun) -> Result<Statistics> {
    let bins = Bins::new(&r.scene);
    let nb = bins.count;
    let nu = r.scene.viscosity;
    let mut profiles: Scalars = stats::scalars()
        .into_iter()
        .map(|(name, _)| (name, Vec::new(), Vec::new()))
        .collect();
    let (mut rs, mut rs_se) = (Vec::new(), Vec::new());
    let mut budgets = Vec::new();
    for f in &r.profiles {
        let refs: Vec<&MemberProfile> = f.iter().collect();
        for (k, (_, mean, se)) in scalars_across(&refs, nb).into_iter().enumerate() {
            profiles[k].1.extend(mean);
            profiles[k].2.extend(se);
        }
        let (a, b) = stress_across(&refs, nb);
        rs.extend(a);
        rs_se.extend(b);
        budgets.push(shear_budget(&refs, &bins, nu));
    }
    let lm = r.scene.langevin.as_ref().expect("GLM");
    let implied = reference::implied(&lm.closure, lm.k_from, lm.eps_from)?;
    let turbulent = r.scene.turbulent.as_ref().expect("a turbulent scene");
    let glm_1d = reference::channel(&turbulent.reference, &implied);
    let average = averages(r, loaded).map(|a| {
        let refs: Vec<&MemberProfile> = a.members.iter().collect();
        let profiles = scalars_across(&refs, nb);
        let stress = stress_across(&refs, nb);
        let s = summarise(r, &bins, &a);
        let implied_slope = slope_1d(&glm_1d, &bins, &turbulent.reference);
        Averaged {
            a,
            profiles,
            stress,
            s,
            implied_slope,
        }
    });
    Ok(Statistics {
        bins,
        profiles,
        stress: (rs, rs_se),
        budgets,
        implied,
        glm_1d,
        average,
    })
}

/// `summary.json` of `r` from its statistics.
pub fn summary(loaded: &Loaded, r: &GlmRun, st: &Statistics) -> serde_json::Value {
    let e = &loaded.resolved.ensemble;
    let m = e.members;
    let lm = r.scene.langevin.as_ref().expect("GLM");
    let mut summary = crate::run::ChannelHead {
        cfg: &loaded.resolved,
        scene: &r.scene,
        failure: r.failure.as_ref().map(|f| f.0.to_string()),
        particles: r.kind.len(),
        fluid_particles: r.fluid,
        steps: r.steps,
        dt: r.dt,
        wall_seconds: r.wall_seconds,
        threads: r.threads,
        steps_resumed: r.steps_resumed,
    }
    .json();
    for (key, value) in [
        ("mean", json!(lm.mean.name())),
        ("pressure", json!(lm.pressure.name())),
        ("k_from", json!(lm.k_from.name())),
        ("epsilon", json!(lm.eps_from.name())),
        ("members", json!(m)),
        ("first_member", json!(e.first_member)),
        ("own_weight", own_weight_summary(&r.own_weight)),
    ] {
        summary[key] = value;
    }
    let Some(av) = &st.average else {
        return summary;
    };
    let (a, s, bins) = (&av.a, &av.s, &st.bins);
    if r.failure.is_none() {
        summary["u_star"] = json!({
            "lower": s.u_star[0], "upper": s.u_star[1],
            "force_balance": s.u_star_force_balance,
            "reference_1d": r.scene.turbulent.as_ref().map(|t| t.reference.u_star),
        });
        summary["re_bulk"] = json!(s.re_bulk);
        summary["re_tau"] = json!(s.re_tau);
        summary["error_vs_1d"] = json!(s.error_vs_1d);
        summary["log_law_slope"] = json!({"glm": s.log_slope, "glm_stderr": s.log_slope_se,
            "reference_1d": s.log_slope_1d,
            "glm_implied_1d": av.implied_slope,
            "range_y_plus": s.log_range});
        summary["turbulent_share_of_shear_stress"] = json!(s.turbulent_share);
        summary["mean_profile_rms"] = json!(mean_profile_rms(r, bins, a));
        summary["particle_dispersion"] = json!(dispersion(r, bins, a));
        summary["shear_stress_budget_error"] = json!(s.budget_error);
        let fe = s.u_star_force_balance.powi(2);
        let largest = |v: &[f64]| v.iter().map(|w| w.abs() / fe).fold(0.0, f64::max);
        summary["shear_stress_wall_max"] = json!(largest(&s.wall));
        summary["shear_stress_mean_operator_max"] = json!(largest(&s.mean_operator));
        // With the SE estimated from M members each bin's z is Student's t with M - 1
        // degrees of freedom: rms sqrt((M - 1)/(M - 3)) for a closed budget.
        let mf = m as f64;
        let expected = (m > 3).then(|| ((mf - 1.0) / (mf - 3.0)).sqrt());
        summary["shear_stress_budget_se"] = json!(s.budget_z.map(|z| json!({
            "max": z[0], "rms": z[1], "range_y_over_e": [0.1, 1.9],
            "rms_if_closed": expected,
        })));
        // The fraction of particles whose C0 was clipped at zero (`model.c0_clip`).
        let clipped = a.members.iter().flat_map(|p| &p.c0_clipped).sum::<f64>()
            / a.members
                .iter()
                .map(|p| p.c0_clipped.len())
                .sum::<usize>()
                .max(1) as f64;
        summary["c0_clipped_fraction"] = json!(clipped);
        summary["averaged_outputs"] = json!(a.outputs.len());
        summary["average_time_range"] = json!([a.from, a.to]);
    }
    let (implied, glm_1d) = (&st.implied, &st.glm_1d);
    let u_1d: Vec<f64> = bins.centres().iter().map(|&y| glm_1d.velocity(y)).collect();
    summary["glm_implied_1d"] = json!({
        "length_scale": implied.length_scale,
        "s_over_omega": implied.s_over_omega,
        "c0": implied.c0,
        "stress_over_k": implied.stress_over_k,
        "error_vs_glm_implied_1d": crate::run::channel::profiles::error_vs_reference(&r.scene, bins, &s.u, &u_1d),
        "u_centre": glm_1d.velocity(0.5 * r.scene.width),
    });
    summary
}

/// `run.h5` of `r` from its statistics (docs/output.md).
pub fn run_file(loaded: &Loaded, r: &GlmRun, st: &Statistics) -> RunFile {
    let d = r.scene.dimension;
    let n = r.kind.len();
    let (bins, nb, nt) = (&st.bins, st.bins.count, r.time.len());
    let m = loaded.resolved.ensemble.members;
    let mut file = crate::run::run_file(loaded, "poiseuille");
    file.push_particle_kinds(&r.kind);
    for (index, pos, vel, w) in &r.stored {
        file.push_member_frames(&crate::io::h5::MemberFrames {
            index: *index,
            particles: n,
            dimension: d,
            time: &r.time,
            position: pos,
            velocity: vel,
            fields: vec![("w_prime", w)],
        });
    }
    // Every member's sums, the record shards merge from (member-major).
    let len = MemberSums::len(nb);
    file.push(Dataset::f64(
        "/per_member/sums",
        vec![m, nt, len],
        (0..m)
            .flat_map(|k| r.sums.iter().flat_map(move |f| f[k].flat()))
            .collect(),
    ));
    file.push(Dataset::f64("/profiles/y", vec![nb], bins.centres()));
    file.push(Dataset::f64("/profiles/time", vec![nt], r.time.clone()));
    file.push(Dataset::f64(
        "/profiles/own_weight",
        vec![nb],
        r.own_weight.clone(),
    ));
    let push_scalars = |file: &mut RunFile, group: &str, shape: Vec<usize>, p: &Scalars| {
        for (name, mean, se) in p {
            let at = format!("{group}/{name}");
            file.push(Dataset::f64(at.clone(), shape.clone(), mean.clone()));
            file.push(Dataset::f64(
                format!("{at}_stderr"),
                shape.clone(),
                se.clone(),
            ));
        }
    };
    push_scalars(&mut file, "/profiles", vec![nt, nb], &st.profiles);
    file.push(Dataset::f64(
        "/profiles/reynolds_stress",
        vec![nt, nb, 3, 3],
        st.stress.0.clone(),
    ));
    file.push(Dataset::f64(
        "/profiles/reynolds_stress_stderr",
        vec![nt, nb, 3, 3],
        st.stress.1.clone(),
    ));
    for (k, name) in Budget::NAMES.iter().enumerate() {
        let data = st.budgets.iter().flat_map(|b| b.parts()[k].iter().copied());
        file.push(Dataset::f64(
            format!("/profiles/shear_stress/{name}"),
            vec![nt, nb],
            data.collect(),
        ));
    }
    if let Some(av) = &st.average {
        push_scalars(&mut file, "/profiles/average", vec![nb], &av.profiles);
        file.push(Dataset::f64(
            "/profiles/average/reynolds_stress",
            vec![nb, 3, 3],
            av.stress.0.clone(),
        ));
        file.push(Dataset::f64(
            "/profiles/average/reynolds_stress_stderr",
            vec![nb, 3, 3],
            av.stress.1.clone(),
        ));
        let s = &av.s;
        for (name, v) in [
            ("viscous", &s.viscous),
            ("wall", &s.wall),
            ("mean_operator", &s.mean_operator),
            ("total", &s.total),
        ] {
            file.push(Dataset::f64(
                format!("/profiles/average/shear_stress/{name}"),
                vec![nb],
                v.clone(),
            ));
        }
        file.push(Dataset::f64(
            "/profiles/average/time_range",
            vec![2],
            vec![av.a.from, av.a.to],
        ));
    }
    let t = r.scene.turbulent.as_ref().expect("a turbulent scene");
    let ref_y: Vec<f64> = (0..=400)
        .map(|j| r.scene.width * j as f64 / 400.0)
        .collect();
    file.push(Dataset::f64(
        "/reference/glm_implied/profile_u",
        vec![ref_y.len()],
        ref_y.iter().map(|&y| st.glm_1d.velocity(y)).collect(),
    ));
    file.push(Dataset::f64(
        "/reference/glm_implied/stress_over_k",
        vec![3, 3],
        st.implied.stress_over_k.iter().flatten().copied().collect(),
    ));
    file.push(Dataset::f64(
        "/reference/profile_u",
        vec![ref_y.len()],
        ref_y.iter().map(|&y| t.reference.velocity(y)).collect(),
    ));
    file.push(Dataset::f64(
        "/reference/profile_y",
        vec![ref_y.len()],
        ref_y,
    ));
    if let Some((f, state, t)) = &r.failure {
        file.push_last_good(*t, f.member, n, d, state);
    }
    file
}

/// Write `run.h5`, `summary.json` and the plots of a run (or of its merged shards): its
/// statistics, then the plots of them, then the files.
pub fn write(loaded: &Loaded, r: GlmRun, opts: &RunOptions) -> Result<serde_json::Value> {
    let st = statistics(loaded, &r)?;
    let summary = summary(loaded, &r, &st);
    if let (Some(av), true) = (&st.average, loaded.resolved.plot) {
        plots::all(
            &r,
            &st.bins,
            &av.a,
            &av.s,
            &st.implied,
            &st.glm_1d,
            &opts.out,
        )?;
    }
    run_file(loaded, &r, &st).write(&opts.out.join("run.h5"))?;
    crate::io::atomic::write_json(&opts.out.join("summary.json"), &summary)?;
    if let Some((f, _, _)) = r.failure {
        return Err(f.into());
    }
    Ok(summary)
}
