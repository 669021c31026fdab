//! Cost of the GLM on SPH particles (`ensembles/channel-glm.toml`) for each mean, against
//! the eddy-viscosity channel on the same scheme (kick–drift–kick) and particles: fluid
//! particle-steps per second summed over the members, on 2 threads. What the GLM adds to
//! an SPH step is the mean-fields pass (two kernel sums, or the slab, or the ensemble
//! kernel's fit over every member's neighbours), the coefficients, one exact OU step (a
//! 2 x 2 and a 1 x 1 block in 2-D) and three normals per particle; the slab pressure
//! replaces the pair pressure and the continuity equation by one deposit of every
//! member's particles; the cloud pressure replaces the slab's deposit by two SPH gathers
//! over every member's particles (M times a member's own). The last two
//! rows step the slab-pressure case with the exponential scheme (each particle's velocity
//! block with its own G, two force evaluations per step) and with Heun.
//!
//! `cargo bench --bench glm [-- --threads N --pairs P --only WORD]` (each case to t = 0.05 s). `/ EV`
//! is the ratio to the eddy-viscosity channel's fluid particle-steps per second, taken in
//! pairs: each case's run follows a run of the eddy-viscosity channel, P times (default
//! 3), and the median of the P ratios is printed with their range. The machine's speed
//! drifts (on this project's 2-vCPU machine by up to 1.8 times within minutes); a pair's
//! two runs see the same machine, so the ratio is what the drift leaves least touched.

mod args;
use langevin_sph::run::{channel, glm};
use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles");
    let short = [
        "time.end=0.05",
        "time.output_every=0.025",
        "output.average_from=0.025",
    ];
    println!(
        "machine: {} threads available; figures are for this machine",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "{:<44} {:>7} {:>7} {:>9} {:>12} {:>8}",
        "case", "members", "steps", "wall (s)", "p-steps/s", "/ EV"
    );
    // `-- --threads N` (default 2): the speed targets are for one thread.
    let threads = args::arg("--threads", 2);
    println!("threads: {threads}");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let pairs = args::arg("--pairs", 3usize).max(1);
    // `-- --only WORD`: the cases whose name contains it.
    let only = args::word("--only");
    println!("pairs: {pairs} (ratio: median [min, max])");
    // The eddy-viscosity channel on kick-drift-kick, one member: the yardstick, run
    // before each run of a case. With the background pressure in the momentum, as the
    // GLM's SPH has it (the ensemble's transport velocity, its default since b9c7b51, costs
    // one more gather a drift, 0.82-0.88 of this speed: a yardstick with it would flatter
    // every ratio).
    let mut sets: Vec<String> = short.iter().map(|s| s.to_string()).collect();
    sets.push("integrator.scheme=\"kick-drift-kick\"".into());
    sets.push("scene.background_pressure=0.002".into());
    let ev_spec =
        langevin_sph::run::load(&dir.join("channel-mixing-length.toml"), &sets).expect("spec");
    let ev_speed = || {
        let r = pool.install(|| channel::integrate(&ev_spec, false));
        (
            r.fluid as f64 * r.steps as f64 / r.wall_seconds,
            r.steps,
            r.wall_seconds,
        )
    };
    let (ev, steps, wall) = ev_speed();
    println!(
        "{:<44} {:>7} {:>7} {:>9.2} {:>12.3e} {:>8.3}",
        "mixing length, kdk 0.5", 1, steps, wall, ev, 1.0
    );
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    // Issue 21 part 2's estimator options on the paper's and the PDF case.
    let self_consistent: &[&str] = &["model.conserve_momentum=true", "model.leave_one_out=true"];
    let pdf_consistent: &[&str] = &[
        "model.conserve_momentum=true",
        "model.wall_mean=\"log-law\"",
    ];
    for (name, mean, members, extra) in [
        ("GLM, kernel mean", "kernel", 1, &[][..]),
        ("GLM, kernel mean", "kernel", 4, &[]),
        (
            "GLM, kernel, conserving + leave-one-out",
            "kernel",
            4,
            self_consistent,
        ),
        ("GLM, slab mean", "slab", 4, &[]),
        ("GLM, slab mean and slab pressure", "slab-pressure", 4, &[]),
        (
            "GLM, slab + pressure, carried frequency",
            "slab-pressure",
            4,
            &[
                "model.epsilon=\"frequency\"",
                "model.k_from=\"particles\"",
                "model.frequency.c3=\"log-law\"",
            ],
        ),
        (
            "GLM, slab + pressure, conserving + log-law",
            "slab-pressure",
            4,
            pdf_consistent,
        ),
        ("GLM, ensemble kernel", "ensemble-kernel", 4, &[]),
        (
            "GLM, slab mean + cloud pressure",
            "slab-pressure",
            4,
            &["model.pressure=\"cloud\""],
        ),
        (
            "GLM, slab mean + pressure, exponential",
            "slab-pressure-exp",
            4,
            &[],
        ),
        (
            "GLM, slab mean + pressure, weak2 (Heun)",
            "slab-pressure-heun",
            4,
            &[],
        ),
    ] {
        if only.as_ref().is_some_and(|w| !name.contains(w.as_str())) {
            continue;
        }
        let mut sets: Vec<String> = short.iter().map(|s| s.to_string()).collect();
        let (mean, scheme) = match mean.strip_suffix("-exp") {
            Some(m) => (m, Some("exponential")),
            None => match mean.strip_suffix("-heun") {
                Some(m) => (m, Some("weak2")),
                None => (mean, None),
            },
        };
        if let Some(s) = scheme {
            sets.push(format!("integrator.scheme=\"{s}\""));
        }
        sets.push(format!(
            "model.mean=\"{}\"",
            mean.trim_end_matches("-pressure")
        ));
        if mean == "slab-pressure" {
            sets.push("model.pressure=\"slab\"".into());
            sets.push("model.wall_function=\"reflection\"".into());
        }
        sets.push(format!("ensemble.members={members}"));
        sets.extend(extra.iter().map(|s| s.to_string()));
        let loaded = langevin_sph::run::load(&dir.join("channel-glm.toml"), &sets).expect("spec");
        let (mut ratios, mut speeds, mut walls) = (Vec::new(), Vec::new(), Vec::new());
        let (mut steps, mut failed) = (0, false);
        for _ in 0..pairs {
            let (ev, _, _) = ev_speed();
            let r = pool.install(|| glm::integrate(&loaded, false));
            let ps = (r.fluid * members) as f64 * r.steps as f64 / r.wall_seconds;
            ratios.push(ps / ev);
            speeds.push(ps);
            walls.push(r.wall_seconds);
            (steps, failed) = (r.steps, failed || r.failure.is_some());
        }
        let (lo, hi) = (
            ratios.iter().copied().fold(f64::INFINITY, f64::min),
            ratios.iter().copied().fold(0.0, f64::max),
        );
        println!(
            "{:<44} {:>7} {:>7} {:>9.2} {:>12.3e} {:>8.3} [{lo:.3}, {hi:.3}]{}",
            name,
            members,
            steps,
            median(&mut walls),
            median(&mut speeds),
            median(&mut ratios),
            if failed { "  FAILED" } else { "" }
        );
    }
}
