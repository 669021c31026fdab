//! Throughput of the homogeneous Langevin ensemble (10^6 particles: 100 members x 10^4,
//! homogeneous shear, LRR-IP with the consistent C0) per scheme, against the floor set by
//! drawing three standard normals per particle-step on all threads. Best of three runs of
//! 40 steps each; the error against the exact moments is in `langevin-sph sweep`.
//!
//! `cargo bench --bench homogeneous [-- SCHEME]`

use langevin_sph::run::homogeneous::integrate;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

const MEMBERS: usize = 100;
const PARTICLES: usize = 10_000;
const STEPS: usize = 40;
const REPEATS: usize = 3;

/// Particle-steps per second of drawing 3 normals per particle-step, per member in parallel.
fn floor() -> f64 {
    let t0 = Instant::now();
    let s: f64 = (0..MEMBERS)
        .into_par_iter()
        .map(|m| {
            let mut g = Xoshiro256PlusPlus::seed_from_u64(m as u64);
            let mut acc = 0.0;
            for _ in 0..STEPS * PARTICLES * 3 {
                acc += g.sample::<f64, _>(StandardNormal);
            }
            acc
        })
        .sum();
    std::hint::black_box(s);
    (MEMBERS * PARTICLES * STEPS) as f64 / t0.elapsed().as_secs_f64()
}

fn main() {
    let threads = rayon::current_num_threads();
    let best_floor = (0..REPEATS).map(|_| floor()).fold(0.0, f64::max);
    println!(
        "threads: {threads}; {MEMBERS} members x {PARTICLES} particles, {STEPS} steps, best of {REPEATS}"
    );
    println!("normal-draw floor: {best_floor:.3e} particle-steps/s (3 normals each)");
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ensembles/homogeneous-shear.toml");
    let dt = 0.05;
    println!("scheme,dt,particle_steps_per_s,fraction_of_floor");
    // `cargo bench --bench homogeneous -- weak2` runs one scheme.
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    for scheme in ["exponential", "weak2", "euler-maruyama"] {
        if !only.is_empty() && !only.iter().any(|o| o == scheme) {
            continue;
        }
        let sets = vec![
            format!("integrator.scheme=\"{scheme}\""),
            format!("integrator.dt={dt}"),
            format!("ensemble.members={MEMBERS}"),
            format!("scene.particles={PARTICLES}"),
            format!("time.end={}", STEPS as f64 * dt),
            format!("time.output_every={}", STEPS as f64 * dt),
        ];
        let loaded = langevin_sph::run::load(&path, &sets).unwrap();
        let best = (0..REPEATS)
            .map(|_| {
                let r = integrate(&loaded, false).unwrap();
                (MEMBERS * PARTICLES) as f64 * r.steps as f64 / r.wall_seconds
            })
            .fold(0.0, f64::max);
        println!("{scheme},{dt},{best:.3e},{:.2}", best / best_floor);
    }
}
