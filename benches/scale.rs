//! Speed and memory at scale (issue 19, item 6): the laminar channel
//! (`ensembles/poiseuille-laminar.toml`, kick–drift–kick) at nx = 40, 160 and 640 (1 840 to
//! 413 440 particles) on one thread: fluid particle-steps per second, the ratio to nx = 40,
//! and the process's peak resident memory per particle (VmHWM; the sizes run smallest
//! first, so each peak is that run's). Each size runs once to warm up (its first steps
//! fault in fresh pages), then `--repeat` times (default 2): the best is printed.
//!
//! `cargo bench --bench scale [-- --repeat N --max-nx N]`

mod args;
use langevin_sph::run::channel;
use std::path::PathBuf;

fn peak_rss_bytes() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

fn main() {
    let repeat = args::arg("--repeat", 2);
    let max_nx = args::arg("--max-nx", 640);
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles/poiseuille-laminar.toml");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    println!(
        "machine: {} threads available; runs on 1 thread; figures are for this machine",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "{:>5} {:>10} {:>7} {:>12} {:>10} {:>14}",
        "nx", "particles", "steps", "p-steps/s", "/ nx=40", "peak B/part."
    );
    let mut base = None;
    // The step shrinks as 1/nx (acoustic) then 1/nx^2 (viscous): end times that give a few
    // dozen steps at each size.
    for (nx, end) in [(40usize, "500"), (160, "4"), (640, "0.15")] {
        if nx > max_nx {
            break;
        }
        let sets = vec![
            format!("scene.nx={nx}"),
            format!("time.end={end}"),
            format!("time.output_times=[{end}]"),
        ];
        let loaded = langevin_sph::run::load(&path, &sets).expect("spec");
        let (mut ps, mut n, mut steps) = (0.0f64, 0, 0);
        for k in 0..=repeat {
            let r = pool.install(|| channel::integrate(&loaded, false));
            assert!(r.failure.is_none(), "nx = {nx} failed");
            if k > 0 {
                ps = ps.max(r.fluid as f64 * r.steps as f64 / r.wall_seconds);
            }
            (n, steps) = (r.kind.len(), r.steps);
        }
        let base_ps = *base.get_or_insert(ps);
        println!(
            "{:>5} {:>10} {:>7} {:>12.3e} {:>10.3} {:>14.0}",
            nx,
            n,
            steps,
            ps,
            ps / base_ps,
            peak_rss_bytes().map_or(f64::NAN, |b| b / n as f64)
        );
    }
}
