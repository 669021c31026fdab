//! Cost of the turbulent channel (`ensembles/channel-mixing-length.toml`) against the
//! laminar one with the same 1840 particles: particle-steps and particle-evaluations per
//! second on 1 and 2 threads, and each run's error against its own reference. The ratio of
//! evaluations per second is what the eddy-viscosity passes (wall friction, corrected
//! gradient, nu_T, the wall function in the pair pass) add to one SPH evaluation.
//!
//! `cargo bench --bench channel` (turbulent to t = 0.25 s, laminar to 500 s; add
//! `-- --full` for the ensembles' own end times).

use langevin_sph::config;
use langevin_sph::run::channel;
use std::path::PathBuf;

fn main() {
    let full = std::env::args().any(|a| a == "--full");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles");
    println!(
        "machine: {} threads available; figures are for this machine",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "{:<28} {:>7} {:>10} {:>7} {:>9} {:>12} {:>12} {:>10}",
        "case", "threads", "dt (s)", "steps", "wall (s)", "p-steps/s", "p-evals/s", "error"
    );
    let short_turbulent = [
        "time.end=0.25",
        "time.output_every=0.05",
        "output.average_from=0.1",
    ];
    let short_laminar = ["time.end=500", "time.output_times=[500]"];
    let cases: [(&str, &str, &[&str]); 2] = [
        (
            "laminar (Fig. 1)",
            "poiseuille-laminar.toml",
            &short_laminar,
        ),
        (
            "mixing length (Fig. 2)",
            "channel-mixing-length.toml",
            &short_turbulent,
        ),
    ];
    for (name, file, sets) in cases {
        for threads in [1, 2] {
            let sets: Vec<String> = if full {
                Vec::new()
            } else {
                sets.iter().map(|s| s.to_string()).collect()
            };
            let loaded = config::load(&dir.join(file), &sets).expect("spec");
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let r = pool.install(|| channel::integrate(&loaded, false));
            let ps = r.fluid as f64 * r.steps as f64 / r.wall_seconds;
            let pe = r.fluid as f64 * r.drift_evaluations as f64 / r.wall_seconds;
            // Laminar: L2 against the Morris series at the end; turbulent: the averaged
            // profile against the 1-D solution over y+ >= 100.
            let err = match channel::wall_units(&r, &loaded.spec) {
                Some(w) => w.error_vs_1d,
                None => r.errors.last().map_or(f64::NAN, |e| e.rel_l2),
            };
            println!(
                "{:<28} {:>7} {:>10.3e} {:>7} {:>9.2} {:>12.3e} {:>12.3e} {:>10.5}{}",
                name,
                threads,
                r.dt,
                r.steps,
                r.wall_seconds,
                ps,
                pe,
                err,
                if r.failure.is_some() { "  FAILED" } else { "" }
            );
        }
    }
}
