//! The cost of checkpoints against one step's time, and their size per particle: for a
//! homogeneous ensemble (64 members x 10^4 particles, homogeneous shear) the run with a
//! checkpoint at every output against the run without, side by side; for the laminar
//! and GLM channels, whose checkpoints cost less than the spread of whole runs, the write
//! of a state of their size timed alone. Best of three each.
//!
//! `cargo bench --bench checkpoint`

use langevin_sph::run::Loaded;
use langevin_sph::run::{channel, glm, homogeneous};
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

/// One row: `steps` steps of `step` seconds each, a checkpoint of `per` seconds in `file`.
fn report(name: &str, particles: usize, steps: u64, step: f64, per: f64, file: &Path) {
    let size = std::fs::metadata(file).map_or(0, |m| m.len());
    println!(
        "{name:<28} {particles:>9} {:>6} {:>10.4} {:>11.4} {:>8.1} {:>10.1} {:>9.1}",
        steps,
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
        "threads: {}; best of {REPEATS} each; homogeneous: runs with and without side by side; channel: the write timed alone",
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
        langevin_sph::run::load(&repo.join("ensembles/homogeneous-shear.toml"), &s).unwrap()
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
    // The time a checkpoint adds: the difference of the two runs over 19 checkpoints.
    let per = (with.0 - plain.0) / 19.0;
    report(
        "homogeneous-shear 64 x 1e4",
        640_000,
        plain.1,
        plain.0 / plain.1 as f64,
        per,
        &ck,
    );

    // Laminar channel: a checkpoint costs less than the run-to-run spread of a whole run,
    // so it is timed directly: the state of the finished run, written as a checkpoint.
    let path = repo.join("ensembles/poiseuille-laminar.toml");
    let loaded = langevin_sph::run::load(&path, &[]).unwrap();
    let ck = dir.path().join("c.checkpoint.h5");
    let t0 = Instant::now();
    let r = channel::integrate(&loaded, false);
    let run = (t0.elapsed().as_secs_f64(), r.steps);
    let n = r.kind.len();
    let dim = r.scene.dimension;
    let state = channel::checkpoint::ChannelState {
        members: vec![langevin_sph::run::members::MemberState {
            index: 0,
            t: loaded.resolved.end,
            steps: r.steps,
            y: vec![0.5; n * (2 * dim + 1)],
            noise: None,
            cached_y: vec![0.5; n * (2 * dim + 1)],
            rates: vec![0.5; n * (2 * dim + 1)],
            carried: Vec::new(),
            counters: [r.drift_evaluations, r.wall_reflections],
        }],
        record: channel::checkpoint::ChannelRecords {
            frames: r.frames,
            errors: r.errors,
            profiles: r.profiles,
        },
    };
    let bins = state.record.profiles.first().map_or(0, |p| p.u.len());
    let (write, _) = best(|| {
        channel::checkpoint::write(&ck, &loaded, &state, bins).unwrap();
        1
    });
    report(
        "poiseuille-laminar (direct)",
        n,
        run.1,
        run.0 / run.1 as f64,
        write,
        &ck,
    );

    // The GLM channel (4 members), timed the same way: a state of the finished run's
    // sizes (every member's SPH state with w', the kick-drift-kick cache, the fields its
    // next O step uses, its stream) and its recorded sums, written as a checkpoint.
    let path = repo.join("ensembles/channel-glm.toml");
    let loaded = langevin_sph::run::load(
        &path,
        &[
            "time.end=0.01".into(),
            "time.output_every=0.005".into(),
            "output.average_from=0.005".into(),
        ],
    )
    .unwrap();
    let ck = dir.path().join("g.checkpoint.h5");
    let r = glm::integrate(&loaded, false);
    let n = r.kind.len();
    let m = loaded.resolved.ensemble.members;
    let len = n * (2 * 2 + 1) + n;
    let members = (0..m)
        .map(|k| langevin_sph::run::members::MemberState {
            index: k,
            t: loaded.resolved.end,
            steps: r.steps,
            y: vec![0.5; len],
            noise: Some(langevin_sph::sde::Brownian::new(k as u64, 0)),
            cached_y: vec![0.5; len],
            rates: vec![0.5; len],
            carried: vec![0.5; n * langevin_sph::sph::SphSystem::<2>::carried_len()],
            counters: [0, 0],
        })
        .collect();
    let bins = r.sums.first().map_or(0, |f| f[0].bins.len());
    let state = glm::checkpoint::GlmState {
        members,
        record: glm::checkpoint::GlmRecords {
            time: r.time.clone(),
            sums: r.sums.clone(),
            stored: r.stored.clone(),
        },
    };
    let (write, _) = best(|| {
        glm::checkpoint::write(&ck, &loaded, &state, bins).unwrap();
        1
    });
    report(
        "channel-glm 4 members (direct)",
        n * m,
        r.steps,
        r.wall_seconds / r.steps as f64,
        write,
        &ck,
    );
}
