//! The cost of checkpoints: for a homogeneous ensemble (64 members x 10^4 particles,
//! homogeneous shear) and the laminar channel, the run with a checkpoint at every output
//! against the run without, side by side (best of three each): the time one checkpoint
//! adds, against one step's time, and the checkpoint's size per particle.
//!
//! `cargo bench --bench checkpoint`

use langevin_sph::config::{self, Loaded};
use langevin_sph::run::{channel, homogeneous};
use std::path::{Path, PathBuf};
use std::time::Instant;

const REPEATS: usize = 3;

/// Best wall time of `run` over the repeats.
fn best(mut run: impl FnMut() -> u64) -> (f64, u64) {
    let mut t = f64::INFINITY;
    let mut steps = 0;
    for _ in 0..REPEATS {
        let t0 = Instant::now();
        steps = run();
        t = t.min(t0.elapsed().as_secs_f64());
    }
    (t, steps)
}

fn report(
    name: &str,
    particles: usize,
    checkpoints: usize,
    plain: (f64, u64),
    with: (f64, u64),
    file: &Path,
) {
    let size = std::fs::metadata(file).map_or(0, |m| m.len());
    let step = plain.0 / plain.1 as f64;
    let per = (with.0 - plain.0) / checkpoints as f64;
    println!(
        "{name:<28} {particles:>9} {:>6} {:>10.4} {:>11.4} {:>8.1} {:>10.1} {:>9.1}",
        plain.1,
        step * 1e3,
        per * 1e3,
        per / step,
        size as f64 / 1e6,
        size as f64 / particles as f64
    );
}

fn main() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    println!(
        "threads: {}; best of {REPEATS} each, the two runs of a case side by side",
        rayon::current_num_threads()
    );
    println!(
        "{:<28} {:>9} {:>6} {:>10} {:>11} {:>8} {:>10} {:>9}",
        "case", "particles", "steps", "step (ms)", "ckpt (ms)", "steps", "size (MB)", "B/part"
    );

    // Homogeneous: 20 outputs, a checkpoint at each but the last.
    let sets: Vec<String> = [
        "ensemble.members=64",
        "scene.particles=10000",
        "time.end=10",
        "time.output_every=0.5",
        "output.particles=false",
    ]
    .map(String::from)
    .to_vec();
    let load = |extra: &[&str]| -> Loaded {
        let mut s = sets.clone();
        s.extend(extra.iter().map(|x| x.to_string()));
        config::load(&repo.join("ensembles/homogeneous-shear.toml"), &s).unwrap()
    };
    let (plain_l, ck_l) = (load(&[]), load(&["output.checkpoint_every=0.5"]));
    let ck = dir.path().join("h.checkpoint.h5");
    let plain = best(|| homogeneous::integrate(&plain_l, false).unwrap().steps);
    let with = best(|| {
        let how = homogeneous::Resumable {
            checkpoint: Some(&ck),
            ..Default::default()
        };
        homogeneous::integrate_with(&ck_l, false, how)
            .unwrap()
            .steps
    });
    report("homogeneous-shear 64 x 1e4", 640_000, 19, plain, with, &ck);

    // Laminar channel: a checkpoint costs less than the run-to-run spread of a whole run,
    // so it is timed directly: the state of the finished run, written as a checkpoint.
    let path = repo.join("ensembles/poiseuille-laminar.toml");
    let loaded = config::load(&path, &[]).unwrap();
    let ck = dir.path().join("c.checkpoint.h5");
    let t0 = Instant::now();
    let r = channel::integrate(&loaded, false);
    let run = (t0.elapsed().as_secs_f64(), r.steps);
    let n = r.kind.len();
    let dim = r.scene.dimension;
    let state = channel::checkpoint::ChannelState {
        t: loaded.spec.time.end,
        steps: r.steps,
        evaluations: r.drift_evaluations,
        y: vec![0.5; n * (2 * dim + 1)],
        cached_y: vec![0.5; n * (2 * dim + 1)],
        rates: vec![0.5; n * (2 * dim + 1)],
        frames: r.frames,
        errors: r.errors,
        profiles: r.profiles,
    };
    let bins = state.profiles.first().map_or(0, |p| p.u.len());
    let (write, _) = best(|| {
        channel::checkpoint::write(&ck, &loaded, &state, bins).unwrap();
        1
    });
    report(
        "poiseuille-laminar (direct)",
        n,
        1,
        (run.0 - 0.0, run.1),
        (run.0 + write, run.1),
        &ck,
    );
}
