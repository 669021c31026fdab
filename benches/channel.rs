//! Cost of the turbulent channel (`ensembles/channel-mixing-length.toml`) against the
//! laminar one with the same 1840 particles: particle-steps and particle-evaluations per
//! second on 1 and 2 threads, and each run's error against its own reference. The ratio of
//! evaluations per second is what the eddy-viscosity passes (wall friction, corrected
//! gradient, nu_T, the wall function in the pair pass) add to one SPH evaluation.
//!
//! `cargo bench --bench channel` (turbulent to t = 0.25 s, laminar to 500 s; add
//! `-- --full` for the ensembles' own end times).

mod common;
use std::path::PathBuf;

fn main() {
    let full = std::env::args().any(|a| a == "--full");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles");
    common::header();
    let short_turbulent = [
        "time.end=0.25",
        "time.output_every=0.05",
        "output.average_from=0.1",
    ];
    let short_laminar = ["time.end=500", "time.output_times=[500]"];
    // Half a base step: 0.625 of Heun's own stable step (0.8 base steps).
    let heun = ["integrator.scheme=\"weak2\"", "integrator.cfl=0.625"];
    let cases: [(&str, &str, &[&str], &[&str]); 4] = [
        (
            "laminar, kdk 0.8 [default]",
            "poiseuille-laminar.toml",
            &short_laminar,
            &[],
        ),
        (
            "laminar, weak2 0.5",
            "poiseuille-laminar.toml",
            &short_laminar,
            &heun,
        ),
        (
            "mixing length, weak2 0.5",
            "channel-mixing-length.toml",
            &short_turbulent,
            &heun,
        ),
        (
            "mixing length, kdk 0.8 [default]",
            "channel-mixing-length.toml",
            &short_turbulent,
            &[],
        ),
    ];
    for (name, file, sets, scheme) in cases {
        for threads in [1, 2] {
            let mut sets: Vec<String> = if full {
                Vec::new()
            } else {
                sets.iter().map(|s| s.to_string()).collect()
            };
            sets.extend(scheme.iter().map(|s| s.to_string()));
            let loaded = langevin_sph::run::load(&dir.join(file), &sets).expect("spec");
            common::measure(name, &loaded, threads);
        }
    }
}
