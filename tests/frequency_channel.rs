//! The turbulent frequency the GLM channel's particles carry (issue 21, part 2, item 4;
//! `ensembles/channel-pdf-frequency.toml`): the particles' O step against the frequency
//! model's exact stationary moments, the same bits for any thread count, and what the
//! carried frequency refuses before a run.

mod common;

use common::{dataset, equal_bits as same_bits, load, repo};
use langevin_sph::sde::SdeSystem;
use langevin_sph::sph::langevin::SlabMean;
use langevin_sph::sph::ParticleKind;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_langevin-sph"))
}

/// Frozen mean fields (a slab with `<omega> = w0`, shear `S`, a fixed stress): repeated O
/// steps of the channel's particles must bring each particle's `omega` to the square-root
/// process's stationary mean `C3 w0 / (C3 + S_w)` and variance `C3^2 C4 w0^2 / (C3 +
/// S_w)^2` ([`langevin_sph::sde::feller::Feller`]), with `S_w = C_w2 - C_w1 P/eps` from the
/// particle's own `P/eps = -R_12 S / (k w0)`: the wiring of the state, the increments
/// and the coefficients, against theory. Both a production-dominated (`S_w < 0`) and a
/// decaying (`S_w > 0`) shear.
#[test]
fn the_particles_frequencies_reach_the_models_stationary_moments() {
    let loaded = load("channel-pdf-frequency.toml", &[]);
    let p = loaded.resolved.channel().clone();
    let f = p.langevin.as_ref().unwrap().frequency.unwrap().model;
    let (mut sys, y0) = p.build::<2>();
    let n = sys.n();
    let nb = 20;
    let w0 = 8.0;
    let r = [
        [0.012, -0.004, 0.0],
        [-0.004, 0.006, 0.0],
        [0.0, 0.0, 0.006],
    ];
    let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
    for s in [60.0, 5.0] {
        let p_over_eps = 0.004 * s / (k * w0);
        let sw = f.s_omega(p_over_eps);
        let process = f.process(w0, sw);
        let (want_mean, want_var) = (
            process.mean(1.0, f64::INFINITY),
            process.stationary_variance(),
        );
        sys.slab = Some(SlabMean {
            bin_width: 0.1 / nb as f64,
            u: vec![0.0; nb],
            dudy: vec![s; nb],
            stress: vec![r; nb],
            accel_y: vec![0.0; nb],
            log_wall: false,
            omega: vec![w0; nb],
        });
        let mut y = y0.clone();
        let fluid: Vec<usize> = (0..n)
            .filter(|&i| sys.kind[i] == ParticleKind::Fluid)
            .collect();
        for &i in &fluid {
            y[sys.omega_index(i)] = w0;
        }
        let mut noise = langevin_sph::sde::Brownian::new(5, 0);
        let (mut xi, mut new) = (Vec::new(), langevin_sph::sde::split::OuScratch::default());
        // omega relaxes at (C3 + S_w) w0 (above 20/s); samples every 2/((C3 + S_w) w0)
        // decorrelate to exp(-2) = 0.14 (the SE below counts them as independent, and the
        // 4 SE bound absorbs that and the scheme's O(dt) bias at (C3 + S_w) w0 dt = 0.03).
        let rate = (f.c3 + sw) * w0;
        let dt = 0.03 / rate;
        let relax = (10.0 / rate / dt) as usize;
        let every = (2.0 / rate / dt) as usize;
        let mut samples = Vec::new();
        for step in 0..relax + 40 * every {
            noise.next_into(sys.noise_dim(), &mut xi);
            let blocks = sys.ou_blocks(0.0, &y).unwrap().unwrap();
            langevin_sph::sde::split::ou_step(blocks, dt, &mut y, &xi, &mut new).unwrap();
            if step >= relax && (step - relax).is_multiple_of(every) {
                samples.extend(fluid.iter().map(|&i| sys.omega(&y)[i]));
            }
        }
        let ns = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / ns;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (ns - 1.0);
        let m4 = samples.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / ns;
        let (se_m, se_v) = ((var / ns).sqrt(), ((m4 - var * var) / ns).sqrt());
        assert!(
            (mean - want_mean).abs() < 4.0 * se_m,
            "S = {s}: <omega> {mean:.4} against {want_mean:.4} (SE {se_m:.4}, S_w {sw:.3})"
        );
        assert!(
            (var - want_var).abs() < 4.0 * se_v,
            "S = {s}: var {var:.4} against {want_var:.4} (SE {se_v:.4})"
        );
        // The production term is really there (the test can fail): without it the mean
        // would be w0.
        assert!((want_mean - w0).abs() > 10.0 * se_m, "S = {s}");
    }
}

/// `run ensembles/channel-pdf-frequency.toml` into `out` on `threads` threads.
fn run(out: &std::path::Path, sets: &[&str], threads: usize) -> std::process::Output {
    let t = threads.to_string();
    common::run_cli("channel-pdf-frequency.toml", sets, &["--threads", &t], out)
}

/// The frequencies' increments follow the velocities' in each member's stream and their
/// steps run in particle order: the same bits on 1, 2 and 3 threads; a different C4 gives
/// different velocities (the frequency is really in the flow: eps = k <omega>).
#[test]
fn the_carried_frequency_gives_the_same_bits_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "time.end=0.02",
        "time.output_every=0.01",
        "ensemble.members=2",
        "ensemble.store_members=2",
        "output.plot=false",
        "output.average_from=0",
        "time.output_every=0.005",
    ];
    let outs: Vec<_> = [1, 2, 3]
        .iter()
        .map(|&t| {
            let out = dir.path().join(format!("t{t}"));
            let o = run(&out, &sets, t);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            out
        })
        .collect();
    let name = "/members/1/velocity";
    let a = dataset(&outs[0], name);
    assert!(a.iter().all(|x| x.is_finite()) && a.iter().any(|x| *x != 0.0));
    for other in &outs[1..] {
        assert!(
            same_bits(&a, &dataset(other, name)),
            "{name} differs in {}",
            other.display()
        );
    }
    // Each particle's <u> is stored beside u (the paper's Fig. 3), and the summary says
    // what the frequency implies and how fast the bulk moves.
    let mu = dataset(&outs[0], "/members/1/mean_u");
    assert!(same_bits(&mu, &dataset(&outs[2], "/members/1/mean_u")));
    assert!(mu.iter().all(|x| x.is_finite()) && mu.iter().filter(|x| **x > 0.5).count() > 100);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(outs[0].join("summary.json")).unwrap())
            .unwrap();
    let kappa = summary["frequency"]["implied_log_law"]["kappa"]
        .as_f64()
        .unwrap();
    assert!((kappa - 0.41).abs() < 1e-9, "{kappa}");
    assert!(summary["bulk_acceleration"]["percent_per_second"]
        .as_f64()
        .is_some_and(f64::is_finite));
    let out = dir.path().join("c4");
    let mut other = sets.to_vec();
    other.push("model.frequency.c4=0.3");
    assert!(run(&out, &other, 2).status.success());
    assert!(dataset(&out, name) != a);
}

#[test]
fn what_the_carried_frequency_cannot_serve_is_refused_before_the_run() {
    for (file, set, says) in [
        (
            "channel-pdf-frequency.toml",
            "model.k_from=\"mixing-length\"",
            "needs model.k_from = \"particles\"",
        ),
        (
            "channel-pdf-frequency.toml",
            "model.mean=\"kernel\"",
            "needs model.mean = \"slab\"",
        ),
        (
            "channel-pdf-frequency.toml",
            "model.wall_function=\"stress\"",
            "needs model.wall_function = \"reflection\"",
        ),
        (
            "channel-pdf-frequency.toml",
            "integrator.scheme=\"weak2\"",
            "needs integrator.scheme = \"kick-drift-kick\"",
        ),
        (
            "channel-pdf-frequency.toml",
            "model.frequency.c3=1",
            "imply kappa = 0.2397",
        ),
        (
            "channel-pdf-frequency.toml",
            "model.frequency.c4=1.5",
            "model.frequency.c4",
        ),
        (
            "channel-pdf-frequency.toml",
            "model.frequency.c3=\"fast\"",
            "log-law",
        ),
        (
            "channel-pdf-frequency.toml",
            "model.frequency.c_omega1=2",
            "no log layer",
        ),
        (
            "channel-glm-pdf.toml",
            "model.frequency.c4=0.3",
            "only used by the carried frequency",
        ),
    ] {
        let o = bin()
            .arg("check")
            .arg(repo().join("ensembles").join(file))
            .args(["--set", set])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(says), "{set}: {err}");
    }
    // The published C3 with its own kappa is accepted.
    let o = bin()
        .arg("check")
        .arg(repo().join("ensembles/channel-pdf-frequency.toml"))
        .args([
            "--set",
            "model.frequency.c3=1",
            "--set",
            "model.kappa=0.2397",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The frequency's profile from the recorded sums is exact: for three members with random
/// heights, velocities and frequencies, the bin mean of `omega`, its variance about the
/// ensemble's bin mean `Omega` and the flux `<(v - V)(omega - Omega)>` (V the ensemble's
/// bin mean of v) from `record::member_sums` equal the same computed directly from the
/// particles, to rounding.
#[test]
fn the_frequencys_profile_sums_give_its_mean_variance_and_flux() {
    use langevin_sph::run::channel::profiles::Bins;
    use langevin_sph::run::glm::{profile, record};
    use rand::{RngExt, SeedableRng};
    let loaded = load("channel-pdf-frequency.toml", &[]);
    let p = loaded.resolved.channel().clone();
    let bins = Bins::new(&p);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
    let members: Vec<_> = (0..3)
        .map(|_| {
            let (sys, mut y) = p.build::<2>();
            let n = sys.n();
            for i in (0..n).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
                let yy = &mut y[2 * i + 1];
                *yy = (*yy + rng.random_range(-0.8..0.8) * bins.width).clamp(0.0, p.width);
                y[2 * n + 2 * i + 1] = rng.random_range(-0.07..0.07);
                y[sys.omega_index(i)] = rng.random_range(0.5..30.0);
            }
            (sys, y)
        })
        .collect();
    let frame: Vec<_> = members
        .iter()
        .map(|(s, y)| record::member_sums(&bins, s, y))
        .collect();
    let got = profile::profiles(&frame);
    // Direct: the ensemble's bin means, then each member's bin averages about them.
    let nb = bins.count;
    let mut ens = vec![(0.0, 0.0, 0.0); nb];
    let each = |sys: &langevin_sph::sph::SphSystem<2>, y: &[f64]| {
        let (pos, vel, _) = sys.unpack(y);
        (0..sys.n())
            .filter(|&i| sys.kind[i] == ParticleKind::Fluid)
            .map(|i| (bins.of(pos[i][1]), vel[i][1], sys.omega(y)[i]))
            .collect::<Vec<_>>()
    };
    for (sys, y) in &members {
        for (b, v, w) in each(sys, y) {
            ens[b].0 += v;
            ens[b].1 += w;
            ens[b].2 += 1.0;
        }
    }
    let mut checked = 0;
    for ((sys, y), prof) in members.iter().zip(&got) {
        let mut s = vec![(0.0, 0.0, 0.0, 0.0); nb];
        for (b, v, w) in each(sys, y) {
            let (vm, wm) = (ens[b].0 / ens[b].2, ens[b].1 / ens[b].2);
            s[b].0 += w;
            s[b].1 += (w - wm) * (w - wm);
            s[b].2 += (v - vm) * (w - wm);
            s[b].3 += 1.0;
        }
        for b in (0..nb).filter(|&b| s[b].3 > 0.0) {
            let n = s[b].3;
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            assert!(close(prof.omega[b], s[b].0 / n), "bin {b} mean");
            assert!(
                close(prof.omega_variance[b], s[b].1 / n),
                "bin {b} variance"
            );
            assert!(close(prof.omega_flux[b], s[b].2 / n), "bin {b} flux");
            checked += 1;
        }
    }
    assert!(checked >= nb);
    // The flux is really there to find (the test can fail): not zero everywhere.
    assert!(got[0].omega_flux.iter().any(|f| f.abs() > 1e-3));
}

/// The channel's C0 check with the carried frequency (issue 21, part 2, items 3 and 4):
/// with eq. 14's C0 from each particle's `P/eps`, k from the particles and `eps = k
/// <omega>` the closure's own, the Langevin terms remove exactly eps, `L = -eps`, at
/// every height: the homogeneous consistency (NOTES.md) in the flow. nx = 20, 8 members,
/// averaged over 1-2 s: every bin from 12.5 mm to 87.5 mm must have `|L + eps| < 4 SE`
/// (Student's t with 7 dof passes 4 SE with probability 0.995 a bin; measured over
/// 70-100 s at most 1.2 SE), and the same check with a fixed C0 (0.9333, eq. 14 at P = eps)
/// must fail it somewhere (the test can fail: `tests/glm_channel.rs` shows where LRR-IP
/// predicts it must).
///
/// With `model.conserve_momentum` the same check holds over 2-4 s: the conserving O step
/// takes the bins' means out of the streamwise component only, the one the slab mean
/// estimates. Before, it took them out of `v` and `w'` too, whose means are the model's
/// zero: nothing then damped a bin's mean `v` (the mean pressure's wave across the
/// channel) or `w'`, which held energy no term removed, and `L + eps` was +0.06 to +0.16
/// eps from the second bin to the centre (6.2 SE at 4 s, 8-10 SE at Re_tau = 2000).
#[test]
fn with_the_carried_frequency_eq_14_removes_eps_at_every_height() {
    let worst = |sets: &[&str]| -> f64 {
        let window: &[&str] = if sets.contains(&"model.conserve_momentum=true") {
            &["time.end=4", "output.average_from=2"]
        } else {
            &["time.end=2", "output.average_from=1"]
        };
        let mut all = window.to_vec();
        all.extend_from_slice(sets);
        let loaded = load("channel-pdf-frequency.toml", &all);
        let r = langevin_sph::run::glm::integrate(&loaded, false);
        assert!(
            r.failure.is_none(),
            "{:?}",
            r.failure.map(|f| f.0.to_string())
        );
        let st = langevin_sph::run::glm::statistics(&loaded, &r).unwrap();
        let e = &st.average.as_ref().unwrap().energy;
        (2..st.bins.count - 2)
            .map(|b| (e.langevin_excess.mean[b] / e.langevin_excess.se[b]).abs())
            .fold(0.0, f64::max)
    };
    let consistent = worst(&[]);
    assert!(
        consistent < 4.0,
        "eq. 14: |L + eps| reaches {consistent:.2} SE"
    );
    let fixed = worst(&["model.c0=0.9333333333", "model.c0_clip=false"]);
    assert!(fixed > 4.0, "a fixed C0 should break it: {fixed:.2} SE");
    let conserving = worst(&["model.conserve_momentum=true"]);
    assert!(
        conserving < 4.0,
        "conserving: |L + eps| reaches {conserving:.2} SE"
    );
}

/// Validation (docs/validation.md, "item 4"): the PDF channel with the carried frequency,
/// nx = 20, 8 members, to 100 s, averaged over 70-100 s, is statistically steady
/// (`|dU_b/dt|` below the 0.05 %/s; measured +0.013 %/s) and the C0 check closes in
/// every bin from 12.5 to 87.5 mm (`|L + eps| < 4 SE`; measured at most 1.2). About 8
/// minutes on 2 threads.
#[test]
#[ignore = "validation: 100 s of the PDF channel with the carried frequency, about 8 minutes"]
fn the_channel_with_the_carried_frequency_is_steady_and_removes_eps() {
    let loaded = load(
        "channel-pdf-frequency.toml",
        &[
            "time.end=100",
            "output.average_from=70",
            "time.output_every=0.25",
        ],
    );
    let r = langevin_sph::run::glm::integrate(&loaded, false);
    assert!(r.failure.is_none());
    let st = langevin_sph::run::glm::statistics(&loaded, &r).unwrap();
    let av = st.average.as_ref().unwrap();
    let outputs = &av.a.outputs;
    // dU_b/dt of the ensemble's bulk velocity over the window (least squares).
    let t: Vec<f64> = outputs.iter().map(|&o| r.time[o]).collect();
    let u: Vec<f64> = outputs
        .iter()
        .map(|&o| r.profiles[o].iter().map(|p| p.bulk).sum::<f64>() / r.profiles[o].len() as f64)
        .collect();
    let (tm, um) = (
        t.iter().sum::<f64>() / t.len() as f64,
        u.iter().sum::<f64>() / u.len() as f64,
    );
    let slope = t
        .iter()
        .zip(&u)
        .map(|(a, b)| (a - tm) * (b - um))
        .sum::<f64>()
        / t.iter().map(|a| (a - tm).powi(2)).sum::<f64>();
    let percent = 100.0 * slope / um;
    assert!(percent.abs() < 0.05, "dU_b/dt = {percent:.4} %/s");
    let e = &av.energy;
    for b in 2..st.bins.count - 2 {
        let z = e.langevin_excess.mean[b] / e.langevin_excess.se[b];
        assert!(z.abs() < 4.0, "bin {b}: (L + eps)/SE = {z:.2}");
    }
}

/// `model.frequency.mixing`: the C3 term relaxes each particle towards its bin's ensemble
/// mean (`"bin"`: so that the term sums to zero over every bin) or towards the
/// interpolated `<omega>` at its height (the code's default; the card
/// `models/lrr-ip-frequency.toml` says `"bin"`); the production term always uses the
/// interpolated one.
#[test]
fn the_frequencys_mixing_target_is_the_bin_mean_or_the_interpolated_mean() {
    for (sets, bin) in [
        (&["model.frequency.mixing=\"bin\""][..], true),
        (&[][..], true),
        (&["model.frequency.mixing=\"interpolated\""][..], false),
    ] {
        let loaded = load("channel-pdf-frequency.toml", sets);
        let p = loaded.resolved.channel().clone();
        let (mut sys, mut y) = p.build::<2>();
        let nb = 20;
        let omega: Vec<f64> = (0..nb).map(|b| 2.0 + b as f64).collect();
        let slab = SlabMean {
            bin_width: 0.1 / nb as f64,
            u: vec![0.0; nb],
            dudy: vec![10.0; nb],
            stress: vec![[[0.01, -0.003, 0.0], [-0.003, 0.005, 0.0], [0.0, 0.0, 0.005]]; nb],
            accel_y: vec![0.0; nb],
            log_wall: false,
            omega: omega.clone(),
        };
        sys.slab = Some(slab.clone());
        let n = sys.n();
        let fluid: Vec<usize> = (0..n)
            .filter(|&i| sys.kind[i] == ParticleKind::Fluid)
            .collect();
        for &i in &fluid {
            y[sys.omega_index(i)] = 3.0;
            // Off the bin centres (the lattice sits on them), within the bin.
            y[2 * i + 1] += 0.2 * slab.bin_width;
        }
        let heights: Vec<f64> = fluid.iter().map(|&i| y[2 * i + 1]).collect();
        let blocks = sys.ou_blocks(0.0, &y).unwrap().unwrap();
        assert_eq!(blocks.feller.process.len(), fluid.len());
        let mut off_centre = 0;
        for (k, h) in heights.iter().enumerate() {
            let pr = &blocks.feller.process[k];
            let want = if bin {
                slab.omega_bin(*h)
            } else {
                slab.omega_at(*h)
            };
            assert!(
                (pr.theta - want).abs() < 1e-12,
                "{sets:?}: theta {} want {want}",
                pr.theta
            );
            if (slab.omega_bin(*h) - slab.omega_at(*h)).abs() > 1e-6 {
                off_centre += 1;
            }
        }
        // The two targets differ for most particles (the test can fail).
        assert!(off_centre > fluid.len() / 2);
    }
}
