//! The channel benches' shared measurement: one run on a pool of `threads`, and its row.

use langevin_sph::run::channel;
use langevin_sph::run::Loaded;

pub fn header() {
    println!(
        "machine: {} threads available; figures are for this machine",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "{:<34} {:>7} {:>10} {:>7} {:>9} {:>12} {:>12} {:>10}",
        "case", "threads", "dt (s)", "steps", "wall (s)", "p-steps/s", "p-evals/s", "error"
    );
}

/// Run `loaded` on `threads` threads and print fluid particle-steps and
/// particle-evaluations per second with the error against the scene's reference (laminar:
/// L2 against the Morris series at the end; turbulent: the averaged profile against the
/// 1-D solution over y+ >= 100).
pub fn measure(name: &str, loaded: &Loaded, threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let r = pool.install(|| channel::integrate(loaded, false));
    let ps = r.fluid as f64 * r.steps as f64 / r.wall_seconds;
    let pe = r.fluid as f64 * r.drift_evaluations as f64 / r.wall_seconds;
    let err = match channel::wall_units(&r, &loaded.resolved) {
        Some(w) => w.error_vs_1d,
        None => r.errors.last().map_or(f64::NAN, |e| e.rel_l2),
    };
    println!(
        "{:<34} {:>7} {:>10.3e} {:>7} {:>9.2} {:>12.3e} {:>12.3e} {:>10.5}{}",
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
