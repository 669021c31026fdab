//! Cost of the GLM on SPH particles (`ensembles/channel-glm.toml`) for each mean, against
//! the eddy-viscosity channel on the same scheme (kick–drift–kick) and particles: fluid
//! particle-steps per second summed over the members, on 2 threads. What the GLM adds to
//! an SPH step is the mean-fields pass (two kernel sums, or the slab, or the ensemble
//! kernel's fit over every member's neighbours), the coefficients, one exact OU step (a
//! 2 x 2 and a 1 x 1 block in 2-D) and three normals per particle; the slab pressure
//! replaces the pair pressure and the continuity equation by one deposit of every
//! member's particles. The last two
//! rows step the slab-pressure case with the exponential scheme (each particle's velocity
//! block with its own G, two force evaluations per step) and with Heun.
//!
//! `cargo bench --bench glm [-- --threads N]` (each case to t = 0.05 s; `/ EV` is the
//! ratio to the eddy-viscosity channel's fluid particle-steps per second).

mod args;
use langevin_sph::config;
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
    // The eddy-viscosity channel on kick-drift-kick, one member.
    let mut sets: Vec<String> = short.iter().map(|s| s.to_string()).collect();
    sets.push("integrator.scheme=\"kick-drift-kick\"".into());
    let loaded = config::load(&dir.join("channel-mixing-length.toml"), &sets).expect("spec");
    // The yardstick: best of three (its run is the shortest, so the most at the mercy of
    // the machine).
    let runs: Vec<_> = (0..3)
        .map(|_| pool.install(|| channel::integrate(&loaded, false)))
        .collect();
    let speed = |r: &channel::ChannelRun| r.fluid as f64 * r.steps as f64 / r.wall_seconds;
    let r = runs
        .into_iter()
        .max_by(|a, b| speed(a).total_cmp(&speed(b)))
        .expect("three runs");
    let ev = speed(&r);
    println!(
        "{:<44} {:>7} {:>7} {:>9.2} {:>12.3e} {:>8.3}",
        "mixing length, kdk 0.5", 1, r.steps, r.wall_seconds, ev, 1.0
    );
    for (name, mean, members) in [
        ("GLM, kernel mean", "kernel", 1),
        ("GLM, kernel mean", "kernel", 4),
        ("GLM, slab mean", "slab", 4),
        ("GLM, slab mean and slab pressure", "slab-pressure", 4),
        ("GLM, ensemble kernel", "ensemble-kernel", 4),
        (
            "GLM, slab mean + pressure, exponential",
            "slab-pressure-exp",
            4,
        ),
        (
            "GLM, slab mean + pressure, weak2 (Heun)",
            "slab-pressure-heun",
            4,
        ),
    ] {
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
        let loaded = config::load(&dir.join("channel-glm.toml"), &sets).expect("spec");
        let r = pool.install(|| glm::integrate(&loaded, false));
        let ps = (r.fluid * members) as f64 * r.steps as f64 / r.wall_seconds;
        println!(
            "{:<44} {:>7} {:>7} {:>9.2} {:>12.3e} {:>8.3}{}",
            name,
            members,
            r.steps,
            r.wall_seconds,
            ps,
            ps / ev,
            if r.failure.is_some() { "  FAILED" } else { "" }
        );
    }
}
