//! The channel run's outputs in three separate steps: its statistics ([`statistics`],
//! pure functions of the recorded frames and profiles: the time average of every profile,
//! the wall-unit diagnostics, the bins no fluid particle was in), `run.h5` and
//! `summary.json` from them, then the plots ([`write`]).

use super::*;

/// The statistics of a channel run.
pub struct Statistics<'a> {
    pub bins: Bins,
    /// The outputs the time average uses.
    pub avg: Vec<&'a ProfileFrame>,
    /// Per quantity of [`profiles::quantities`]: its time average and SE across the
    /// averaged outputs, `[nb]` each.
    pub averages: Vec<(&'static str, Vec<f64>, Vec<f64>)>,
    /// The wall-unit diagnostics of the averaged profile (turbulent runs).
    pub wall_units: Option<profiles::WallUnits>,
    /// The outputs with bins no fluid particle was in, and those bins (turbulent runs).
    pub empty_bins: Vec<(f64, Vec<usize>)>,
}

/// The statistics of `r`.
pub fn statistics<'a>(loaded: &Loaded, r: &'a ChannelRun) -> Statistics<'a> {
    let cfg = &loaded.resolved;
    let bins = Bins::new(&r.scene);
    let turbulent = r.scene.turbulent.is_some();
    // One deterministic member: the SE of the average is across the averaged outputs
    // (what varies between them is the sliding of the particle layers).
    let avg = averaged(r, cfg);
    let averages = profiles::quantities(turbulent)
        .into_iter()
        .map(|(name, get)| {
            let (mean, se) = profiles::mean_and_stderr(bins.count, &avg, get);
            (name, mean, se)
        })
        .collect();
    let empty_bins = if turbulent {
        r.profiles
            .iter()
            .filter_map(|f| {
                let b: Vec<usize> = (0..f.u.len()).filter(|&i| f.u[i].is_nan()).collect();
                (!b.is_empty()).then_some((f.time, b))
            })
            .collect()
    } else {
        Vec::new()
    };
    Statistics {
        wall_units: turbulent.then(|| wall_units(r, cfg)).flatten(),
        bins,
        avg,
        averages,
        empty_bins,
    }
}

/// `run.h5` of `r` from its statistics (docs/output.md).
pub fn run_file(loaded: &Loaded, r: &ChannelRun, st: &Statistics) -> RunFile {
    let (d, n, t_count) = (r.scene.dimension, r.kind.len(), r.frames.time.len());
    let nb = st.bins.count;
    let mut file = crate::run::run_file(loaded, "poiseuille");
    file.push_particle_kinds(&r.kind);
    if loaded.resolved.stored_members() > 0 {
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
    // Profiles: every output (one deterministic member: the SE of an output is NaN),
    // then the time average.
    file.push(Dataset::f64("/profiles/y", vec![nb], st.bins.centres()));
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
    for ((name, get), (_, mean, se)) in profiles::quantities(turbulent)
        .into_iter()
        .zip(&st.averages)
    {
        file.push(Dataset::f64(
            format!("/profiles/{name}"),
            vec![t_count, nb],
            r.profiles.iter().flat_map(|f| get(f).to_vec()).collect(),
        ));
        if name == "u" {
            file.push(Dataset::f64(
                "/profiles/average/u_stderr",
                vec![nb],
                se.clone(),
            ));
        }
        file.push(Dataset::f64(
            format!("/profiles/average/{name}"),
            vec![nb],
            mean.clone(),
        ));
    }
    let avg = &st.avg;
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
    file
}

/// `summary.json` of `r` from its statistics.
pub fn summary(loaded: &Loaded, r: &ChannelRun, st: &Statistics) -> serde_json::Value {
    let mut summary = crate::run::ChannelHead {
        cfg: &loaded.resolved,
        scene: &r.scene,
        failure: r.failure.as_ref().map(|f| f.0.to_string()),
        particles: r.kind.len(),
        fluid_particles: r.fluid,
        steps: r.steps,
        dt: r.dt,
        wall_seconds: r.wall_seconds,
        threads: rayon::current_num_threads(),
        steps_resumed: r.steps_resumed,
    }
    .json();
    summary["drift_evaluations"] = json!(r.drift_evaluations);
    summary["wall_reflections"] = json!(r.wall_reflections);
    let Some(t) = &r.scene.turbulent else {
        summary["u_max"] = json!(r.scene.u_max());
        summary["error_vs_morris_series"] = json!(r.errors);
        if r.failure.is_none() {
            summary["max_rel_l2"] = json!(r.errors.iter().map(|e| e.rel_l2).fold(0.0, f64::max));
        }
        return summary;
    };
    summary["empty_profile_bins"] = json!(st
        .empty_bins
        .iter()
        .map(|(time, b)| json!({"time": time, "bins": b}))
        .collect::<Vec<_>>());
    if let (Some(wu), None) = (&st.wall_units, &r.failure) {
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
        summary["averaged_outputs"] = json!(st.avg.len());
        summary["error_vs_1d_by_output"] = json!(r
            .profiles
            .iter()
            .map(
                |f| json!({"time": f.time, "rel_l2": profiles::frame_error(&r.scene, &st.bins, f)})
            )
            .collect::<Vec<_>>());
    }
    summary
}

/// Write `run.h5`, `summary.json` and the plots of a run: its statistics, the files from
/// them, then the plots.
pub fn write(loaded: &Loaded, r: ChannelRun, opts: &RunOptions) -> Result<serde_json::Value> {
    let st = statistics(loaded, &r);
    std::fs::create_dir_all(&opts.out)?;
    run_file(loaded, &r, &st).write(&opts.out.join("run.h5"))?;
    if let Some((time, bins)) = st.empty_bins.first() {
        // A bin no fluid particle is in has no profile (NaN): say where and when, so that
        // the missing error figures are not misread.
        eprintln!(
            "warning: {} of {} outputs have profile bins without a fluid particle (first at t = {time} s, bins {bins:?}): their profile is NaN and the error figures over them are null (empty_profile_bins in summary.json)",
            st.empty_bins.len(),
            r.profiles.len(),
        );
    }
    let summary = summary(loaded, &r, &st);
    crate::io::atomic::write_json(&opts.out.join("summary.json"), &summary)?;
    if loaded.resolved.plot && !r.frames.time.is_empty() {
        if r.scene.turbulent.is_some() {
            let (_, u_avg, u_se) = st
                .averages
                .iter()
                .find(|(name, _, _)| *name == "u")
                .expect("u is a quantity");
            plots::turbulent(&r, &st.bins, &st.avg, u_avg, u_se, &opts.out)?;
        } else {
            plots::laminar(&r, &opts.out.join("profiles.png"))?;
        }
    }
    if let Some((f, _, _)) = r.failure {
        return Err(f.into());
    }
    Ok(summary)
}
