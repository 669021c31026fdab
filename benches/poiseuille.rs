#![allow(clippy::needless_range_loop)]
//! Speed against error on the default laminar case (`ensembles/poiseuille-laminar.toml`):
//! particle-steps per second on 1 and 2 threads, wall time to t = 2000 s, and the error
//! against the Morris series, for each scheme at its largest stable step.
//!
//! `cargo bench --bench poiseuille` (add `-- --quick` for t = 500 s only).

mod common;
use std::path::PathBuf;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles/poiseuille-laminar.toml");
    let mut base = Vec::new();
    if quick {
        base.push("time.end=500".to_string());
        base.push("time.output_times=[500]".to_string());
    }
    common::header();
    let heun = "integrator.scheme=\"weak2\"";
    let cases: &[(&str, &[&str])] = &[
        ("kick-drift-kick, cfl 0.8 [default]", &[]),
        ("kick-drift-kick, cfl 1.0 (limit)", &["integrator.cfl=1.0"]),
        // cfl is a fraction of each scheme's own stable step: Heun's is 0.8 base steps,
        // forward Euler's 0.125.
        (
            "weak2 (Heun), cfl 0.625 (half a base step)",
            &[heun, "integrator.cfl=0.625"],
        ),
        (
            "weak2 (Heun), cfl 1.0 (limit)",
            &[heun, "integrator.cfl=1.0"],
        ),
        (
            "euler, cfl 1.0 (limit)",
            &["integrator.scheme=\"euler-maruyama\"", "integrator.cfl=1.0"],
        ),
    ];
    for (name, sets) in cases {
        for threads in [1, 2] {
            let mut s = base.clone();
            s.extend(sets.iter().map(|x| x.to_string()));
            let loaded = langevin_sph::run::load(&path, &s).expect("spec");
            common::measure(name, &loaded, threads);
        }
    }
}
