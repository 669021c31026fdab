//! Throughput of the homogeneous Langevin ensemble (10^6 particles: 100 members x 10^4)
//! against the floor set by drawing three standard normals per particle-step, on all
//! threads; and the error against the exact moments per scheme and dt.
//!
//! `cargo bench --bench homogeneous`

use langevin_sph::config;
use langevin_sph::run::homogeneous::integrate;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let threads = rayon::current_num_threads();
    // Floor: 3 normals per particle-step, drawn in parallel per member.
    let (members, n, steps) = (100usize, 10_000usize, 20usize);
    let t0 = Instant::now();
    let s: f64 = (0..members)
        .into_par_iter()
        .map(|m| {
            let mut g = Xoshiro256PlusPlus::seed_from_u64(m as u64);
            let mut acc = 0.0;
            for _ in 0..steps * n * 3 {
                acc += g.sample::<f64, _>(StandardNormal);
            }
            acc
        })
        .sum();
    let floor = (members * n * steps) as f64 / t0.elapsed().as_secs_f64();
    println!("threads: {threads}; normal-draw floor: {floor:.3e} particle-steps/s (3 normals each) [{s:.1}]");
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles/homogeneous-shear.toml");
    println!("scheme,dt,S_dt,particle_steps_per_s,fraction_of_floor,max_dev_se,rel_err_end,wall_s");
    for (scheme, dts) in [
        ("exponential", &[0.05, 0.2, 1.0][..]),
        ("weak2", &[0.05, 0.2][..]),
        ("euler-maruyama", &[0.05, 0.2][..]),
    ] {
        for &dt in dts {
            let sets = vec![
                format!("integrator.scheme=\"{scheme}\""),
                format!("integrator.dt={dt}"),
                "ensemble.members=100".into(),
                "scene.particles=10000".into(),
                "time.end=5".into(),
                "time.output_every=1".into(),
            ];
            let loaded = config::load(&path, &sets).unwrap();
            let r = integrate(&loaded, false).unwrap();
            let ps = (members * n) as f64 * r.steps as f64 / r.wall_seconds;
            let s = r.stats();
            let dev = s.max_deviation_in_se(&r.reference);
            let last = r.times.len() - 1;
            println!(
                "{scheme},{dt},{},{ps:.3e},{:.2},{dev:.2},{:.4},{:.2}",
                r.scene.shear_rate * dt,
                ps / floor,
                s.relative_error(last, &r.reference[last]),
                r.wall_seconds
            );
        }
    }
}
