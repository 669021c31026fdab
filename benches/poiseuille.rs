#![allow(clippy::needless_range_loop)]
//! Speed against error on the default laminar case (`ensembles/poiseuille-laminar.toml`):
//! particle-steps per second on 1 and 2 threads, wall time to t = 2000 s, and the error
//! against the Morris series, for each scheme at its largest stable step.
//!
//! `cargo bench --bench poiseuille` (add `-- --quick` for t = 500 s only).

use langevin_sph::config;
use langevin_sph::run::channel;
use std::path::PathBuf;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles/poiseuille-laminar.toml");
    let mut base = Vec::new();
    if quick {
        base.push("time.end=500".to_string());
        base.push("time.output_times=[500]".to_string());
    }
    println!(
        "machine: {} threads available; figures are for this machine",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "{:<34} {:>7} {:>8} {:>7} {:>10} {:>14} {:>14} {:>10}",
        "case", "threads", "dt (s)", "steps", "wall (s)", "p-steps/s", "p-evals/s", "L2 @ end"
    );
    let cases: &[(&str, &[&str])] = &[
        ("weak2 (Heun), cfl 0.5 [default]", &[]),
        ("weak2 (Heun), cfl 0.8", &["integrator.cfl=0.8"]),
        (
            "euler, cfl 0.125 (its stable step)",
            &[
                "integrator.scheme=\"euler-maruyama\"",
                "integrator.cfl=0.125",
            ],
        ),
    ];
    for (name, sets) in cases {
        for threads in [1, 2] {
            let mut s = base.clone();
            s.extend(sets.iter().map(|x| x.to_string()));
            let loaded = config::load(&path, &s).expect("spec");
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let r = pool.install(|| channel::integrate(&loaded, false));
            let ps = r.fluid as f64 * r.steps as f64 / r.wall_seconds;
            let pe = r.fluid as f64 * r.drift_evaluations as f64 / r.wall_seconds;
            let err = r.errors.last().map_or(f64::NAN, |e| e.rel_l2);
            println!(
                "{:<34} {:>7} {:>8.4} {:>7} {:>10.2} {:>14.3e} {:>14.3e} {:>10.5}{}",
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
