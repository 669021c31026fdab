//! The GLM on SPH particles in the channel (issue 8): the particles' O step against the
//! stationary covariance of the Langevin equation (a Lyapunov equation), the same bits
//! for any thread count and for a member alone or among others, and the refusals.

mod common;

use common::{dataset, equal_bits as same_bits, load, repo};
use langevin_sph::closure::moments::lyapunov;
use langevin_sph::sde::SdeSystem;
use langevin_sph::sph::langevin::Coefficients;
use langevin_sph::sph::ParticleKind;
use rand::SeedableRng;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_langevin-sph"))
}

/// Every fluid particle of the paper's channel carries the same frozen LRR-IP G in shear;
/// repeated O steps (no SPH forces) must bring `(u', v', w')` to the covariance `R` of
/// `G R + R G^T + C0 eps I = 0`, for a step far below and one far above `1/omega`.
#[test]
fn particle_ou_steps_reach_the_lyapunov_covariance() {
    let loaded = load(
        "channel-glm.toml",
        &["model.c0=0.9333333333", "model.c0_clip=false"],
    );
    let p = loaded.resolved.channel().clone();
    let (mut sys, y0) = p.build::<2>();
    let lm = p.langevin.clone().unwrap();
    let (s, omega) = (40.0, 12.0);
    let grad = [[0.0, s, 0.0], [0.0; 3], [0.0; 3]];
    let (k, c0) = (0.01, 0.9333333333);
    let g = lm.closure.g(omega, &grad, c0, 0.0);
    let eps = omega * k;
    let q = [
        [c0 * eps, 0.0, 0.0],
        [0.0, c0 * eps, 0.0],
        [0.0, 0.0, c0 * eps],
    ];
    let want = lyapunov(&g, &q).unwrap();
    let n = sys.n();
    let fluid: Vec<usize> = (0..n)
        .filter(|&i| sys.kind[i] == ParticleKind::Fluid)
        .collect();
    for dt in [2e-3, 0.5] {
        let mut y = y0.clone();
        for &i in &fluid {
            sys.fields.mean_u[i] = [y[n * 2 + 2 * i], 0.0, 0.0];
            sys.fields.coef[i] = Coefficients { k, eps, c0, g };
        }
        let mut noise = langevin_sph::sde::Brownian::new(11, 0);
        let mut xi = Vec::new();
        // Relax for 10/omega, then sample every 3/omega: second moments decorrelate as
        // exp(-2 (C1/2) omega t) = 0.004 between samples, so they are independent.
        let relax = ((10.0 / omega) / dt).ceil() as usize;
        let every = ((3.0 / omega) / dt).ceil() as usize;
        let mut samples: Vec<[f64; 3]> = Vec::new();
        let mut new = langevin_sph::sde::split::OuScratch::default();
        for step in 0..relax + 20 * every {
            noise.next_into(sys.noise_dim(), &mut xi);
            let blocks = sys
                .ou_blocks(0.0, &y)
                .unwrap()
                .expect("the GLM's O step blocks");
            langevin_sph::sde::split::ou_step(blocks, dt, &mut y, &xi, &mut new).unwrap();
            if step >= relax && (step - relax).is_multiple_of(every) {
                let w = &y[y.len() - n..];
                for &i in &fluid {
                    let m = sys.fields.mean_u[i];
                    samples.push([y[n * 2 + 2 * i] - m[0], y[n * 2 + 2 * i + 1], w[i]]);
                }
            }
        }
        let ns = samples.len() as f64;
        for a in 0..3 {
            for b in 0..3 {
                let x: Vec<f64> = samples.iter().map(|v| v[a] * v[b]).collect();
                let mean = x.iter().sum::<f64>() / ns;
                let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (ns - 1.0);
                // Particles and samples are independent: the plain SE.
                let se = (var / ns).sqrt();
                assert!(
                    (mean - want[a][b]).abs() < 4.0 * se + 1e-12,
                    "dt = {dt}: R[{a}][{b}] = {mean:.5e}, Lyapunov {:.5e}, SE {se:.2e}",
                    want[a][b]
                );
            }
        }
        // The shear correlation is really there (the test can fail): LRR-IP's G alone,
        // without transport, makes <u'v'> positive.
        assert!(want[0][1] > 0.0);
    }
}

fn run(out: &std::path::Path, sets: &[&str], threads: usize) -> std::process::Output {
    let mut c = bin();
    c.arg("run")
        .arg(repo().join("ensembles/channel-glm.toml"))
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .arg("--threads")
        .arg(threads.to_string());
    for s in sets {
        c.arg("--set").arg(s);
    }
    c.output().unwrap()
}

#[test]
fn same_seed_same_bits_for_any_thread_count_and_member_alone() {
    let dir = tempfile::tempdir().unwrap();
    let short = [
        "time.end=0.004",
        "time.output_every=0.002",
        "model.c0=0.9333333333",
        "model.c0_clip=false",
        "ensemble.members=2",
        "ensemble.store_members=2",
        "output.plot=false",
    ];
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let three = dir.path().join("three");
    assert!(run(&one, &short, 1).status.success());
    assert!(run(&two, &short, 2).status.success());
    // On 1 and 2 threads the two members run in parallel, each on one thread; on 3 they
    // run one after another, each spreading its passes over the threads
    // (`sde::together::step`): one level of parallelism either way, the same bits.
    assert!(run(&three, &short, 3).status.success());
    for name in [
        "/members/0/velocity",
        "/members/1/velocity",
        "/members/1/w_prime",
        "/profiles/reynolds_stress",
    ] {
        let (a, b) = (dataset(&one, name), dataset(&two, name));
        assert!(same_bits(&a, &b), "{name} differs between 1 and 2 threads");
        let c = dataset(&three, name);
        assert!(same_bits(&a, &c), "{name} differs between 1 and 3 threads");
    }
    // Member 1 alone (kernel mean: members do not interact) has the same bits.
    let alone = dir.path().join("alone");
    let mut sets = short.to_vec();
    sets.extend(["ensemble.first_member=1", "ensemble.members=1"]);
    let o = run(&alone, &sets, 2);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (
        dataset(&two, "/members/1/velocity"),
        dataset(&alone, "/members/1/velocity"),
    );
    assert!(same_bits(&a, &b));
    // And the members differ from each other (their own streams).
    assert_ne!(dataset(&two, "/members/0/velocity"), a);
    // The coupled means step all members together: still the same bits on 1 and 2
    // threads, and a member's path differs from its kernel-mean path with the stress
    // wall function (with the coupled means it depends on the others).
    // The exponential scheme (a block per particle, its own G) too, and the paper's
    // boundary particles in the kernel mean.
    for (mean, extra) in [
        ("slab", &["model.mean=slab"][..]),
        ("ensemble-kernel", &["model.mean=ensemble-kernel"]),
        ("slab-pressure", &["model.mean=slab", "model.pressure=slab"]),
        (
            "slab-exponential",
            &["model.mean=slab", "integrator.scheme=exponential"],
        ),
        ("paper-walls", &["model.wall_function=paper"]),
    ] {
        let mut sets = short.to_vec();
        sets.extend(extra);
        let (p1, p2) = (
            dir.path().join(format!("{mean}1")),
            dir.path().join(format!("{mean}2")),
        );
        let o = run(&p1, &sets, 1);
        assert!(
            o.status.success(),
            "{mean}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(run(&p2, &sets, 2).status.success());
        for name in ["/members/1/velocity", "/profiles/reynolds_stress"] {
            let (a, b) = (dataset(&p1, name), dataset(&p2, name));
            assert!(
                same_bits(&a, &b),
                "{mean}: {name} differs between 1 and 2 threads"
            );
        }
        assert_ne!(
            dataset(&p1, "/members/1/velocity"),
            dataset(&two, "/members/1/velocity")
        );
    }
}

#[test]
fn a_negative_c0_stops_the_run_where_and_when_it_happens() {
    // The kernel mean's stress (some 8 effective neighbours) is too noisy for eq. 14 with
    // the particles' own production: without the clip the first step finds a particle
    // with P/eps < -4/3.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c0");
    let o = run(
        &out,
        &[
            "time.end=0.01",
            "time.output_every=0.005",
            "model.c0=consistent",
            "model.c0_clip=false",
            "output.plot=false",
        ],
        2,
    );
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("run stopped at step 1")
            && err.contains("fluid particle")
            && err.contains("C0 = -"),
        "{err}"
    );
    assert!(dataset(&out, "/last_good/velocity")
        .iter()
        .all(|v| v.is_finite()));
}

/// Every scheme serves the GLM (the exponential one with a block per particle); `check`
/// says which, with the step it will take.
#[test]
fn every_scheme_serves_the_glm_and_check_says_which() {
    // Forward Euler's SPH forces need a step below 0.125 of the acoustic one.
    for (scheme, cfl) in [
        ("kick-drift-kick", 0.5),
        ("exponential", 0.5),
        ("weak2", 0.5),
        ("euler-maruyama", 0.1),
    ] {
        let o = bin()
            .arg("check")
            .arg(repo().join("ensembles/channel-glm.toml"))
            .args(["--set", &format!("integrator.scheme={scheme}")])
            .args(["--set", &format!("integrator.cfl={cfl}")])
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{scheme}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let d = common::derived(&out);
        assert_eq!(d["scheme"], scheme, "{out}");
        assert!(
            d["dt"].as_f64().unwrap() <= d["dt_limit"].as_f64().unwrap(),
            "{out}"
        );
    }
}

#[test]
fn what_cannot_serve_the_glm_is_refused_before_the_run() {
    for (set, says) in [
        (
            "integrator.dt=0.01",
            "the stable step of scheme kick-drift-kick",
        ),
        ("model.nu_t=mixing-length", "not used by the GLM"),
        ("model.pressure=slab", "model.mean = \"slab\" too"),
        (
            "model.epsilon=length-scale",
            "unless model.k_from = \"particles\"",
        ),
    ] {
        let o = bin()
            .arg("check")
            .arg(repo().join("ensembles/channel-glm.toml"))
            .args(["--set", set])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(says), "{set}: {err}");
    }
    // The self-consistent options refuse what they cannot serve.
    for (sets, says) in [
        (
            &["model.leave_one_out=true", "model.mean=slab"][..],
            "use model.mean = \"kernel\"",
        ),
        (
            &["model.leave_one_out=true", "model.wall_function=paper"][..],
            "use \"stress\" or \"reflection\"",
        ),
        (
            &[
                "model.conserve_momentum=true",
                "integrator.scheme=exponential",
            ][..],
            "only its O step takes each bin's mean out",
        ),
        // Only the splitting's O step conserves the noise, and sums a bin's momentum over
        // the ensemble where the mean is the ensemble's.
        (
            &[
                "model.conserve_momentum=true",
                "model.mean=slab",
                "integrator.scheme=weak2",
            ][..],
            "use \"kick-drift-kick\"",
        ),
        (
            &[
                "model.conserve_momentum=true",
                "integrator.scheme=euler-maruyama",
            ][..],
            "the Langevin drift and noise",
        ),
        // The cloud's mean pressure couples the members and mirrors at the reflection.
        (
            &["model.pressure=cloud"][..],
            "set model.mean = \"slab\" or \"ensemble-kernel\"",
        ),
        (
            &["model.pressure=cloud", "model.mean=slab"][..],
            "set model.wall_function = \"reflection\"",
        ),
        (
            &[
                "model.pressure=cloud",
                "model.mean=slab",
                "model.wall_function=reflection",
                "model.cloud_width=5",
            ][..],
            "model.cloud_width=5: allowed 1 to 4",
        ),
        (
            &["model.cloud_width=2"][..],
            "set model.pressure = \"cloud\"",
        ),
    ] {
        let mut c = bin();
        c.arg("check")
            .arg(repo().join("ensembles/channel-glm.toml"));
        for s in sets {
            c.args(["--set", s]);
        }
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{sets:?}: {err}");
        assert!(err.contains(says), "{sets:?}: {err}");
    }
    // The paper's boundary particles enter the kernel mean: no other mean takes them.
    for mean in ["slab", "ensemble-kernel"] {
        let o = bin()
            .arg("check")
            .arg(repo().join("ensembles/channel-glm.toml"))
            .args(["--set", "model.wall_function=paper", "--set"])
            .arg(format!("model.mean={mean}"))
            .args(["--set", "ensemble.members=4"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{mean}: {err}");
        assert!(err.contains("use model.mean = \"kernel\""), "{mean}: {err}");
    }
    let o = bin()
        .arg("check")
        .arg(repo().join("ensembles/channel-glm.toml"))
        .args([
            "--set",
            "model.mean=ensemble-kernel",
            "--set",
            "ensemble.members=1",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(">= 2 for model.mean"));
    let o = bin()
        .arg("check")
        .arg(repo().join("ensembles/channel-mixing-length.toml"))
        .args(["--set", "model.wall_function=reflection"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("reflection"));
    let o = bin()
        .arg("check")
        .arg(repo().join("ensembles/channel-mixing-length.toml"))
        .args(["--set", "model.mean=slab"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = bin()
        .arg("check")
        .arg(repo().join("ensembles/channel-mixing-length.toml"))
        .args(["--set", "model.pressure=slab"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("model.pressure"));
}

/// A hard case: Re = 10^6 (u* 12 times the paper's, the first layer at y+ = 1740) on the
/// coarse lattice, 1,200 steps without blow-up, u* from the near-wall particles within
/// 5 % of sqrt(F e).
#[test]
fn the_glm_channel_holds_at_re_one_million() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hard");
    let o = run(
        &out,
        &[
            "scene.reynolds=1e6",
            "scene.nx=20",
            "time.end=0.02",
            "time.output_every=0.01",
            "output.average_from=0.01",
            "output.plot=false",
            "ensemble.members=2",
        ],
        2,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (lo, fb) = (
        s["u_star"]["lower"].as_f64().unwrap(),
        s["u_star"]["force_balance"].as_f64().unwrap(),
    );
    assert!((lo / fb - 1.0).abs() < 0.05, "u* {lo} against {fb}");
    assert!(s["steps"].as_u64().unwrap() > 1000);
}

/// The profile statistics come from per-member sums (what a shard keeps, so that shards
/// merge to the bits of one run); expanded, they must give the Reynolds stress of the
/// fluctuations about the ensemble's mean profile interpolated to each particle's height,
/// as computed particle by particle with `SlabMean::at`. Three members with jittered
/// positions (so particles fall on both sides of their bin centre and across bins) and
/// random velocities with a mean shear. The energy budget's terms too: the Langevin
/// drift's work on `u - U` plus the noise's `3/2 C0 eps`, and the flux `<v' |u'|^2>/2`
/// with `u' = (u - U, v - V, w)`, `V` the ensemble's bin mean of v
/// (random G, C0, eps and kernel means at each particle).
#[test]
fn profile_sums_give_the_reynolds_stress_about_the_interpolated_mean() {
    use langevin_sph::run::channel::profiles::Bins;
    use langevin_sph::run::glm::{profile, record};
    use langevin_sph::sph::langevin::SlabMean;
    use rand::RngExt;
    let loaded = load("channel-glm.toml", &["scene.nx=20"]);
    let p = loaded.resolved.channel().clone();
    let bins = Bins::new(&p);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    let members: Vec<_> = (0..3)
        .map(|_| {
            let (mut sys, mut y) = p.build::<2>();
            let n = sys.n();
            for i in 0..n {
                if sys.kind[i] != ParticleKind::Fluid {
                    continue;
                }
                let yy = &mut y[2 * i + 1];
                *yy = (*yy + rng.random_range(-0.8..0.8) * bins.width).clamp(0.0, p.width);
                let h = *yy;
                y[2 * n + 2 * i] = 1.0 + 5.0 * h + rng.random_range(-0.1..0.1);
                y[2 * n + 2 * i + 1] = rng.random_range(-0.07..0.07);
                let m = y.len() - n + i;
                y[m] = rng.random_range(-0.05..0.05);
                sys.fields.coef[i].k = rng.random_range(0.0..1.0);
                sys.fields.coef[i].eps = rng.random_range(0.0..1.0);
                sys.fields.coef[i].c0 = rng.random_range(0.0..3.0);
                sys.fields.coef[i].g =
                    std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-9.0..1.0)));
                sys.fields.mean_u[i] = [1.0 + 5.0 * h + rng.random_range(-0.05..0.05), 0.01, 0.0];
            }
            (sys, y)
        })
        .collect();
    let frame: Vec<_> = members
        .iter()
        .map(|(s, y)| record::member_sums(&bins, s, y))
        .collect();
    let got = profile::profiles(&frame);
    let mean = SlabMean {
        bin_width: bins.width,
        u: profile::ensemble_profile(&frame),
        dudy: vec![0.0; bins.count],
        stress: vec![[[0.0; 3]; 3]; bins.count],
        accel_y: Vec::new(),
        log_wall: false,
        omega: Vec::new(),
    };
    // The ensemble's bin mean of v, about which the energy flux is taken.
    let mut vbin = vec![(0.0f64, 0.0f64); bins.count];
    for (sys, y) in &members {
        let (pos, vel, _) = sys.unpack(y);
        for i in (0..sys.n()).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
            let v = &mut vbin[bins.of(pos[i][1])];
            v.0 += vel[i][1];
            v.1 += 1.0;
        }
    }
    let vm: Vec<f64> = vbin.iter().map(|(s, n)| s / n).collect();
    for ((sys, y), prof) in members.iter().zip(&got) {
        let (pos, vel, _) = sys.unpack(y);
        let w = sys.w_prime(y);
        let mut want = vec![([[0.0f64; 3]; 3], 0.0, 0usize); bins.count];
        let mut energy = vec![(0.0f64, 0.0f64); bins.count];
        let drifts = sys.langevin_drifts(y);
        for i in (0..sys.n()).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
            let u = sys.velocity3(vel, w, i);
            let f = [u[0] - mean.at(pos[i][1]).0, u[1], u[2]];
            let c = &sys.fields.coef[i];
            let e = &mut energy[bins.of(pos[i][1])];
            e.0 += (0..3).map(|a| f[a] * drifts[i][a]).sum::<f64>() + 1.5 * c.c0 * c.eps;
            let v = f[1] - vm[bins.of(pos[i][1])];
            e.1 += 0.5 * v * (f[0] * f[0] + v * v + f[2] * f[2]);
            let b = &mut want[bins.of(pos[i][1])];
            for a in 0..3 {
                for c in 0..3 {
                    b.0[a][c] += f[a] * f[c];
                }
            }
            b.1 += sys.fields.coef[i].k;
            b.2 += 1;
        }
        for (b, (r, k, n)) in want.iter().enumerate() {
            assert!(*n > 0);
            let n = *n as f64;
            assert!((prof.k_closure[b] - k / n).abs() < 1e-14, "bin {b}");
            // Rounding: u ~ 1.5 and G ~ 9 against u . d ~ 0.5; u^2 v ~ 0.16 against ~ 1e-4.
            let (l, q) = (energy[b].0 / n, energy[b].1 / n);
            let (lg, qg) = (prof.langevin_rate[b], prof.energy_flux[b]);
            assert!(
                (lg - l).abs() < 1e-11,
                "bin {b} Langevin rate: sums {lg:e}, direct {l:e}"
            );
            assert!(
                (qg - q).abs() < 1e-12,
                "bin {b} energy flux: sums {qg:e}, direct {q:e}"
            );
            assert!(
                l.abs() > 1e-3 && q.abs() > 1e-7,
                "bin {b}: a test of nothing ({l}, {q})"
            );
            for (a, row) in r.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    // Rounding of the expanded sums: u ~ 1.5, u' ~ 0.05.
                    let (x, z) = (prof.stress[b][a][c], v / n);
                    assert!(
                        (x - z).abs() < 1e-12,
                        "bin {b} R[{a}][{c}]: sums {x:e}, direct {z:e}"
                    );
                }
            }
        }
    }
}

/// The slab's mean pressure (`model.pressure = "slab"`) against a density uniform over the
/// fluid's extent `[y_p, 2e - y_p]`: the initial lattice (one row on each bin centre, a
/// uniform density over `[0, 2e]`) feels nothing inside, and near each wall, where its
/// first row over-fills the end node's catchment (`1 - y_p/dy` of an inner node's), it is
/// pushed into the fluid; a row moved half a bin up leaves its own centre half empty and
/// the next one half over-full, and the particles around them are pushed from the denser
/// side, with `c^2 d(rho/rho_0)/dy / (rho/rho_0)`.
#[test]
fn the_slab_pressure_is_zero_inside_the_lattice_and_pushes_from_dense_to_sparse() {
    use langevin_sph::run::channel::profiles::Bins;
    use langevin_sph::run::glm::coupling;
    let loaded = load(
        "channel-glm.toml",
        &["scene.nx=20", "model.mean=slab", "model.pressure=slab"],
    );
    let p = loaded.resolved.channel().clone();
    let bins = Bins::new(&p);
    let (sys, mut y) = p.build::<2>();
    let c = 0.5;
    // Zero to rounding (the lattice rows sit on the centres to ~1e-16 m).
    let tiny = 1e-10 * c * c / bins.width;
    let zero = coupling::slab_pressure_acceleration(&bins, &[(&sys, &y)], c);
    let nb = bins.count;
    let ends = |b: usize| b < 2 || b + 2 >= nb;
    assert!(
        zero.iter()
            .enumerate()
            .all(|(b, a)| ends(b) || a.abs() < tiny),
        "{zero:?}"
    );
    // The end node reads (1 - y_p/W)/(1 - y_p/dy) against the inner nodes' 1 - 2 y_p/W:
    // the lattice is denser than uniform there, and is pushed off both walls.
    let (w, y_p) = (bins.width, 0.25 * bins.width);
    let inner = 1.0 - 2.0 * y_p / p.width;
    let end = inner / (1.0 - y_p / w);
    let want0 = -c * c * (inner - end) / w / end;
    assert!(
        (zero[0] - want0).abs() < 1e-9 * want0,
        "{} against {want0}",
        zero[0]
    );
    assert!(zero[0] > 0.0 && zero[1] > 0.0 && zero[nb - 1] < 0.0 && zero[nb - 2] < 0.0);
    let row = 7;
    let centre = (row as f64 + 0.5) * bins.width;
    for i in 0..sys.n() {
        if sys.kind[i] == ParticleKind::Fluid && (y[2 * i + 1] - centre).abs() < 1e-9 {
            y[2 * i + 1] += 0.5 * bins.width;
        }
    }
    let a = coupling::slab_pressure_acceleration(&bins, &[(&sys, &y)], c);
    // Relative densities ... 1, 0.5 (row 7), 1.5 (row 8), 1 ... of the inner nodes'.
    let want = |b: usize, lo: f64, mid: f64, hi: f64| (b, -c * c * (hi - lo) / (2.0 * w) / mid);
    for (b, v) in [
        want(6, 1.0, 1.0, 0.5),
        want(7, 1.0, 0.5, 1.5),
        want(8, 0.5, 1.5, 1.0),
        want(9, 1.5, 1.0, 1.0),
    ] {
        assert!(
            (a[b] - v).abs() < 1e-6 * v.abs(),
            "bin {b}: {} against {v}",
            a[b]
        );
    }
    assert!(a[6] > 0.0 && a[7] < 0.0 && a[9] > 0.0);
    assert!(a
        .iter()
        .enumerate()
        .all(|(b, v)| (6..=9).contains(&b) || ends(b) || v.abs() < tiny));
}

/// Eq. 15 builds `-<u'v'>` only through the particles' motion across the mean gradient.
/// With the slab's mean pressure (no pressure between particles: the particles are
/// samples of the PDF, as in particle PDF methods) they keep the stress the Langevin
/// equation gives at the local mean gradient: the stationary covariance of their own G and
/// `C0 eps` (a Lyapunov equation, `r_12 k` with eq. 17's k), within 4 SE across members
/// of the time-averaged stress, pooled over the bins off the walls. With eq. 15's SPH
/// pressure the same run carries almost none (its measured defect, docs/validation.md).
/// 8 members, nx = 20, t = 0.05 to 0.1 s (about 20 of the log layer's 1/omega).
#[test]
fn with_the_slab_pressure_the_particles_carry_the_langevin_shear_stress() {
    let dir = tempfile::tempdir().unwrap();
    let ratio = |pressure: &str, scheme: &str| -> (f64, f64) {
        let out = dir.path().join(format!("{pressure}-{scheme}"));
        let p = format!("model.pressure={pressure}");
        let sch = format!("integrator.scheme={scheme}");
        let o = run(
            &out,
            &[
                "model.mean=slab",
                &p,
                &sch,
                // The Lyapunov covariance of a fixed C0: eq. 14's would follow the
                // particles' own P/eps, which is still developing at 0.1 s.
                "model.c0=0.9333333333",
                "model.c0_clip=false",
                "model.wall_function=reflection",
                "ensemble.members=8",
                "scene.nx=20",
                "time.end=0.1",
                "time.output_every=0.01",
                "output.average_from=0.05",
                "output.plot=false",
            ],
            2,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let y = dataset(&out, "/profiles/y");
        let uv = dataset(&out, "/profiles/average/shear_stress/turbulent");
        let se = dataset(&out, "/profiles/average/shear_stress/turbulent_stderr");
        let k = dataset(&out, "/profiles/average/k_closure");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let r12 = s["glm_implied_1d"]["stress_over_k"][0][1].as_f64().unwrap();
        let nb = y.len();
        let (mut t, mut e, mut v) = (0.0, 0.0, 0.0);
        for b in 1..nb - 1 {
            let sign = if y[b] < 0.05 { 1.0 } else { -1.0 };
            t += sign * uv[b];
            e += -r12 * k[b];
            v += se[b] * se[b];
        }
        (t / e, v.sqrt() / e)
    };
    // The splitting's O step and the exponential scheme's per-particle blocks (each
    // particle's velocity with its own G) are two exact steps of the same OU process.
    for scheme in ["kick-drift-kick", "exponential"] {
        let (r, se) = ratio("slab", scheme);
        eprintln!("slab pressure, {scheme}: -<u'v'> / (r_12 k) = {r:.3} +- {se:.3}");
        assert!(
            (r - 1.0).abs() < 4.0 * se,
            "slab pressure, {scheme}: -<u'v'> / (Lyapunov r_12 k) = {r:.3} +- {se:.3}"
        );
    }
    let (r, se) = ratio("kernel", "kick-drift-kick");
    eprintln!("SPH pressure: -<u'v'> / (r_12 k) = {r:.3} +- {se:.3}");
    assert!(r < 0.2, "SPH pressure: {r:.3} +- {se:.3}");
}

/// The mean momentum balance of each member, `dU_b/dt = F + <f_w> + <f_L>`: the body
/// force, the wall particles' pair forces (`wall_accel`) and the Langevin drift's net
/// momentum (`drift_accel`: the kernel mean of eq. 16 is not the mean of the particles it
/// acts on, so `sum G (u - <u>)` is not zero), each member's change of bulk velocity over
/// 0.5 s against the forces integrated over the same outputs, within 4 SE across the 8
/// members (the noise's random walk is the scatter), under the stress wall function and
/// under the paper's boundary particles (which also enter the kernel mean and turn its
/// push into a drag). Without the mean operator's momentum the balance is off by more
/// than 4 SE: the term is measured, not assumed.
#[test]
fn the_bulk_acceleration_is_the_body_force_and_what_the_wall_and_the_mean_take() {
    for wall in ["stress", "paper"] {
        let ((d, se), (d0, se0), fl) = momentum_balance(wall, &[]);
        eprintln!(
            "{wall}: dU_b/dt - (F + f_w + f_L) = {d:.5} +- {se:.5}; without f_L {d0:.5} +- {se0:.5}; f_L = {fl:.5}"
        );
        assert!(d.abs() < 4.0 * se, "{wall}: {d} +- {se}");
        assert!(d0.abs() > 4.0 * se0, "{wall}: {d0} +- {se0}");
    }
}

/// With `model.conserve_momentum` the Langevin drift sums to zero in every bin of every
/// member (its recorded force `f_L` is zero to rounding) and the flow feels none of it:
/// the bulk acceleration is the body force and the wall's pull within 4 SE of the 8
/// members, where the paper's drift (test above) pushes it by `f_L` = 0.6 F.
#[test]
fn a_momentum_conserving_drift_leaves_the_bulk_to_the_body_force_and_the_wall() {
    let ((d, se), (d0, se0), fl) = momentum_balance("stress", &["model.conserve_momentum=true"]);
    eprintln!("conserving: dU_b/dt - (F + f_w + f_L) = {d:.5} +- {se:.5}; without f_L {d0:.5} +- {se0:.5}; f_L = {fl:.3e}");
    assert!(fl.abs() < 1e-12, "f_L = {fl}");
    assert!(d0.abs() < 4.0 * se0, "{d0} +- {se0}");
}

/// The balance of [`the_bulk_acceleration_is_the_body_force_and_what_the_wall_and_the_mean_take`]
/// under wall treatment `wall`: the difference with and without the mean operator's
/// force (mean, SE across members) and that force.
#[allow(clippy::needless_range_loop, clippy::type_complexity)]
fn momentum_balance(wall: &str, extra: &[&str]) -> ((f64, f64), (f64, f64), f64) {
    use langevin_sph::run::glm::{profile::profiles, record::MemberSums};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("balance");
    let wall_set = format!("model.wall_function={wall}");
    let mut sets = vec![
        "ensemble.members=8",
        "scene.nx=20",
        "time.end=0.5",
        "time.output_every=0.05",
        "output.average_from=0.25",
        "output.plot=false",
        &wall_set,
    ];
    sets.extend(extra);
    let o = run(&out, &sets, 2);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = dataset(&out, "/profiles/time");
    let nb = dataset(&out, "/profiles/y").len();
    let raw = dataset(&out, "/per_member/sums");
    let (m, nt, len) = (8, t.len(), MemberSums::len(nb));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let fe = s["u_star"]["force_balance"].as_f64().unwrap().powi(2) / 0.05;
    let frames: Vec<Vec<MemberSums>> = (0..nt)
        .map(|i| {
            (0..m)
                .map(|k| MemberSums::from_flat(nb, &raw[(k * nt + i) * len..][..len]))
                .collect()
        })
        .collect();
    let prof: Vec<_> = frames.iter().map(|f| profiles(f)).collect();
    let span = t[nt - 1] - t[0];
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    // Trapezoidal time integral of a per-output value over the outputs.
    let integral = |x: &dyn Fn(usize) -> f64| -> f64 {
        (1..nt)
            .map(|i| 0.5 * (x(i) + x(i - 1)) * (t[i] - t[i - 1]))
            .sum::<f64>()
            / span
    };
    let (mut with, mut without, mut fls) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..m {
        let dub = (prof[nt - 1][k].bulk - prof[0][k].bulk) / span;
        let fw = integral(&|i| mean(&prof[i][k].wall_accel));
        let fl = integral(&|i| mean(&prof[i][k].drift_accel));
        with.push(dub - (fe + fw + fl));
        without.push(dub - (fe + fw));
        fls.push(fl);
    }
    (
        langevin_sph::ensemble::mean_se(&with),
        langevin_sph::ensemble::mean_se(&without),
        mean(&fls),
    )
}

/// Under the slab's mean pressure no SPH pressure acts and the density is frozen, so the
/// step comes from the model's own time scales (the mean pressure's fastest wave, the
/// Langevin frequency at the reflection plane, the reflection's travel), not from the SPH
/// sound speed: at the paper's resolution that is several times the acoustic step. With
/// eq. 15's SPH pressure the acoustic step stays.
#[test]
fn the_slab_pressure_step_comes_from_the_models_own_limits() {
    let loaded = load("channel-glm-pdf.toml", &[]);
    let p = loaded.resolved.channel().clone();
    let acoustic = p.h / p.sound_speed;
    let u_star = (p.body_force * 0.5 * p.width).sqrt();
    let y_p = 0.25 * p.dx;
    let wave = p.dx / (std::f64::consts::PI * 10.0 * u_star);
    let omega = 0.09f64.sqrt() * u_star / (0.41 * y_p);
    let reflection = y_p / (6.0 * 2f64.sqrt() * u_star);
    let want = wave.min(1.0 / omega).min(reflection);
    assert!(
        (p.base_step() - want).abs() < 1e-6 * want,
        "{} against {want}",
        p.base_step()
    );
    assert!(
        p.base_step() > 3.0 * acoustic,
        "{} against the acoustic {acoustic}",
        p.base_step()
    );
    let sph = load("channel-glm.toml", &[]).resolved.channel().clone();
    assert!(sph.base_step() <= sph.h / sph.sound_speed);
}

/// The kernel mean's own weight (eq. 16, Shepard-normalised): on the initial lattice of
/// the paper's channel (Wendland C2, h = 1.5 dx, 2-D) an interior particle's
/// `W(0) / sum_b W(r_ab)` is 0.246, not the "about 1/20" the code and docs said, and in
/// the first row, whose sum has no wall particles, 0.33. Computed here from the kernel's
/// closed form over the lattice, independently of the SPH system.
#[test]
fn the_kernel_means_own_weight_is_a_quarter() {
    let loaded = load("channel-glm.toml", &[]);
    let p = loaded.resolved.channel().clone();
    let (mut sys, y) = p.build::<2>();
    let w = sys.kernel_own_weight(&y);
    let h = p.h;
    let wendland = |r: f64| {
        let q = r / h;
        if q >= 2.0 {
            0.0
        } else {
            7.0 / (4.0 * std::f64::consts::PI * h * h) * (1.0 - q / 2.0).powi(4) * (2.0 * q + 1.0)
        }
    };
    // Lattice rows at (j + 1/2) dx, j = 0..nx; the row `row` of a particle at x = 0.
    let lattice = |row: usize| -> f64 {
        let yr = (row as f64 + 0.5) * p.dx;
        let mut s = 0.0;
        for j in 0..p.nx {
            for i in -6i32..=6 {
                let (dx, dy) = (i as f64 * p.dx, (j as f64 + 0.5) * p.dx - yr);
                s += p.dx * p.dx * wendland((dx * dx + dy * dy).sqrt());
            }
        }
        p.dx * p.dx * wendland(0.0) / s
    };
    let (interior, first) = (lattice(p.nx / 2), lattice(0));
    assert!((interior - 0.246).abs() < 0.002, "{interior}");
    assert!((first - 0.33).abs() < 0.01, "{first}");
    let n = sys.n();
    let (mut seen_first, mut seen_mid) = (0, 0);
    for i in 0..n {
        if sys.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let row = (y[2 * i + 1] / p.dx).floor() as usize;
        let want = match row {
            0 => Some(first),
            r if r == p.nx / 2 => Some(interior),
            _ => None,
        };
        if let Some(want) = want {
            assert!(
                (w[i] - want).abs() < 1e-9,
                "particle {i}: {} against {want}",
                w[i]
            );
            if row == 0 {
                seen_first += 1;
            } else {
                seen_mid += 1;
            }
        }
    }
    assert_eq!((seen_first, seen_mid), (p.nx, p.nx));
}

/// Every shipped GLM ensemble closes the energy budget of its own closure: at a particle
/// whose stress has `P/eps` = 2/3 (not the equilibrium 1), the trace of the exact moment
/// equations `dR/dt = A R + R A^T + C0 eps I` (`A = G - grad U`, the coefficients the
/// channel computes) is `dk/dt = P - eps` only with eq. 14's C0. The fixed C0 = 0.9333 the
/// ensembles had gives `(1 - C2)(P - eps)` = 0.4 of it.
#[test]
fn every_glm_ensemble_closes_its_closures_energy_budget() {
    let mut seen = 0;
    for entry in std::fs::read_dir(repo().join("ensembles")).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if !(name.starts_with("channel-glm") || name.starts_with("channel-pdf")) {
            continue;
        }
        seen += 1;
        let p = load(&name, &[]).resolved.channel().clone();
        let lm = p.langevin.clone().unwrap();
        let (s, z) = (40.0, 0.003);
        let grad = [[0.0, s, 0.0], [0.0; 3], [0.0; 3]];
        let k = lm.k_mixing_length(s, z);
        let r = [
            [k, -0.2 * k, 0.0],
            [-0.2 * k, 0.5 * k, 0.0],
            [0.0, 0.0, 0.5 * k],
        ];
        // A carried frequency's <omega> (eps = k <omega>, k = tr r / 2 = k) at the same
        // P/eps = 2/3; unused by eq. 17's eps.
        let c = lm.coefficients(&grad, z, &r, 0.3 * s).unwrap();
        let a: [[f64; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| c.g[i][j] - grad[i][j]));
        let dk: f64 = (0..3)
            .map(|i| (0..3).map(|j| 2.0 * a[i][j] * r[j][i]).sum::<f64>() + c.c0 * c.eps)
            .sum::<f64>()
            / 2.0;
        let prod = 0.2 * k * s;
        assert!(
            (prod / c.eps - 2.0 / 3.0).abs() < 1e-9,
            "{name}: P/eps {}",
            prod / c.eps
        );
        assert!(
            (dk - (prod - c.eps)).abs() < 1e-9 * c.eps,
            "{name}: dk/dt = {dk:.4e} against P - eps = {:.4e} (C0 = {})",
            prod - c.eps,
            c.c0
        );
    }
    assert_eq!(seen, 7);
}

/// `model.leave_one_out`: on the lattice with a linear profile `u = a + b y` and a
/// Gaussian fluctuation of one particle, the fit gives every fluid particle, the first row
/// included, the profile at its own height (exact: first-order consistent), its gradient,
/// and leaves the particle's own velocity out of its mean; eq. 16's mean is off in the
/// first row by the centroid's shift (0.36 dx into the fluid) and leans towards a
/// particle's own fluctuation by its own weight (0.25).
#[test]
fn the_leave_one_out_fit_is_exact_for_a_linear_profile_and_blind_to_the_particle_itself() {
    let profile = |y: f64| 0.7 + 30.0 * y;
    let means = |sets: &[&str], kick: Option<usize>| {
        let loaded = load("channel-glm.toml", sets);
        let p = loaded.resolved.channel().clone();
        let (mut sys, mut y) = p.build::<2>();
        let n = sys.n();
        for i in 0..n {
            y[2 * n + 2 * i] = profile(y[2 * i + 1]);
            y[2 * n + 2 * i + 1] = 0.0;
        }
        if let Some(k) = kick {
            y[2 * n + 2 * k] += 1.0;
        }
        sys.field_passes(&y);
        (p, sys, y)
    };
    let (p, sys, y) = means(&["model.leave_one_out=true"], None);
    let (_, paper, _) = means(&[], None);
    let n = sys.n();
    let (mut worst, mut first_paper) = (0.0f64, 0.0f64);
    for i in (0..n).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
        let yi = y[2 * i + 1];
        worst = worst.max((sys.fields.mean_u[i][0] - profile(yi)).abs());
        // (Near a wall the coefficients pass puts the log law's gradient in its place.)
        if sys.fields.wall[i].1 >= 2.0 * p.h {
            let g = sys.fields.grad_mean_u[i][0][1];
            assert!((g - 30.0).abs() < 1e-8, "{g}");
        }
        if yi < p.dx {
            first_paper = first_paper.max(paper.fields.mean_u[i][0] - profile(yi));
        }
    }
    assert!(
        worst < 1e-10,
        "leave-one-out off a linear profile by {worst}"
    );
    // Eq. 16 in the first row: the centroid's shift times the gradient.
    assert!(first_paper > 0.3 * p.dx * 30.0, "{first_paper}");
    // One particle's own kick: its leave-one-out mean does not see it, eq. 16's takes its
    // own weight of it.
    let k = (0..n)
        .find(|&i| sys.kind[i] == ParticleKind::Fluid && (y[2 * i + 1] - 0.05).abs() < p.dx)
        .unwrap();
    let (_, loo, yk) = means(&["model.leave_one_out=true"], Some(k));
    let (_, eq16, _) = means(&[], Some(k));
    let base = profile(yk[2 * k + 1]);
    assert!((loo.fields.mean_u[k][0] - base).abs() < 1e-10);
    let lean = eq16.fields.mean_u[k][0] - base;
    assert!((lean - 0.246).abs() < 0.01, "eq. 16 leans by {lean}");
}

/// The statistics of the PDF channel (slab mean and pressure) with k from the particles and
/// a fixed C0 = 0.9333 (eq. 14 at P = eps), nx = 20, 8 members, to `end`, averaged from
/// `from` (both as `--set` words).
fn pdf_channel_with_a_fixed_c0(end: &str, from: &str) -> langevin_sph::run::glm::Statistics {
    let loaded = load(
        "channel-glm-pdf.toml",
        &[
            "scene.nx=20",
            end,
            from,
            "ensemble.members=8",
            "model.k_from=\"particles\"",
            "model.c0=0.9333333333",
            "model.c0_clip=false",
        ],
    );
    let r = langevin_sph::run::glm::integrate(&loaded, false);
    assert!(r.failure.is_none());
    langevin_sph::run::glm::statistics(&loaded, &r).unwrap()
}

/// The channel's C0 check (issue 21, part 2, item 3): the Langevin terms' rate of work on
/// the fluctuation energy, measured on the particles, `L = <u' . G (u - <u>)> + 3/2 <C0
/// eps>`. With LRR-IP's G, `tr(G R) = -C1 eps k_p/k - C2 P` (k_p the particles' k, k the
/// closure's), so a fixed C0 = (2/3)(C1 - 1 + C2) (eq. 14 at P = eps) gives
/// `-L/eps = C1 k_p/k + C2 P/eps - (C1 - 1 + C2)`, and `-L/eps = 1` only where P = eps:
/// the homogeneous result (dk/dt = P - eps - C2 (P - eps)) in the flow. The PDF channel
/// (slab mean and pressure) with k from the particles, nx = 20, 8 members, averaged over
/// 1-2 s: in the log layer (7.5 to 22.5 mm from each wall) the measured ratio must lie
/// within 4 SE (of L across members; the prediction's own noise left out, which makes
/// the bound stricter) of the prediction, and in every bin where P/eps > 2 (at least
/// two) it must miss 1 by more than 4 SE (the same scale: a consistent closure passes
/// 4 SE of Student's t with 7 dof with probability 0.995 a bin).
#[test]
fn a_fixed_c0_breaks_the_channels_energy_budget_as_lrr_ip_predicts() {
    let st = pdf_channel_with_a_fixed_c0("time.end=2", "output.average_from=1");
    let av = st.average.as_ref().unwrap();
    let e = &av.energy;
    let k = &av.profiles.iter().find(|p| p.0 == "k").unwrap().1;
    let kc = &av.profiles.iter().find(|p| p.0 == "k_closure").unwrap().1;
    let (c1, c2) = (1.8, 0.6);
    let nb = st.bins.count;
    let mut misses = Vec::new();
    for b in (1..=4).chain(nb - 5..=nb - 2) {
        let eps = e.epsilon.mean[b];
        let ratio = -e.langevin.mean[b] / eps;
        let se = e.langevin.se[b] / eps;
        let p = e.production.mean[b] / eps;
        let want = c1 * k[b] / kc[b] + c2 * p - (c1 - 1.0 + c2);
        assert!(
            (ratio - want).abs() < 4.0 * se,
            "bin {b}: -L/eps {ratio:.3} against LRR-IP's {want:.3} (SE {se:.3}, P/eps {p:.2})"
        );
        if p > 2.0 {
            misses.push((ratio - 1.0) / se);
        }
    }
    assert!(
        misses.len() >= 2 && misses.iter().all(|z| *z > 4.0),
        "a fixed C0 should miss -L/eps = 1 where P/eps > 2: {misses:?} SE"
    );
}

/// The whole fluctuation-energy budget `dk/dt = P + L + T + W` closes (W = 0) away from the
/// walls when the Langevin terms are all that acts on the fluctuations: the PDF channel
/// with a fixed C0 and the particles' k, nx = 20, 8 members, averaged over 5-10 s
/// (`docs/validation.md`, "item 3"). Every bin from 12.5 mm to 87.5 mm: |residual| < 4 SE
/// (Student's t, 7 dof; measured at most 2.4); the rows next to the walls gain what the
/// reflection does to the fluctuations: > 4 SE, positive. With the flux taken about V = 0
/// (d67e39c) the centre bin's residual was 10 SE. About 30 s on 2 threads.
#[test]
#[ignore = "validation: 10 s of the PDF channel, about 30 s on 2 threads"]
fn with_a_fixed_c0_the_channels_energy_budget_closes_away_from_the_walls() {
    let st = pdf_channel_with_a_fixed_c0("time.end=10", "output.average_from=5");
    let e = &st.average.as_ref().unwrap().energy;
    let nb = st.bins.count;
    for b in 2..nb - 2 {
        let z = e.residual.mean[b] / e.residual.se[b];
        assert!(
            z.abs() < 4.0,
            "bin {b}: residual {:.2e}, {z:.1} SE",
            e.residual.mean[b]
        );
    }
    for b in [0, nb - 1] {
        let z = e.residual.mean[b] / e.residual.se[b];
        assert!(
            z > 4.0,
            "wall row {b}: residual {:.2e}, {z:.1} SE",
            e.residual.mean[b]
        );
    }
}

/// The cloud's mean pressure (`model.pressure = "cloud"`, `SphSystem::cloud_pressure`)
/// against exact fields: 16 members whose fluid particles together fill the fluid's extent
/// `[y_p, 2e - y_p]` on a lattice four times finer than one member's (each member a shifted
/// copy), with the density `rho ~ 1 + a (2 eta - 1)` across it (`eta` the height over the
/// extent, rows placed by the inverse of its distribution): a uniform density (a = 0)
/// feels no force at any height, the rows next to the reflection planes included (the
/// mirror images); with a = 0.1 every particle farther than the kernel's support from the
/// planes feels `-c^2 rho'/rho` along y (the difference form is exact for a linear field
/// with a full support, the finer lattice makes the sums near-exact) and nothing along x.
#[test]
fn the_cloud_pressure_is_zero_for_a_uniform_cloud_and_minus_c2_grad_rho_over_rho() {
    let loaded = load(
        "channel-glm-pdf.toml",
        &["scene.nx=20", "model.pressure=\"cloud\""],
    );
    let p = loaded.resolved.channel().clone();
    let (sys, y0) = p.build::<2>();
    let n = sys.n();
    let (dx, y_p) = (p.dx, p.reflection_plane());
    let extent = p.width - 2.0 * y_p;
    let c = p.mean_sound_speed();
    for a in [0.0, 0.1] {
        let eta = |s: f64| match a {
            0.0 => s,
            _ => (-(1.0 - a) + ((1.0 - a) * (1.0 - a) + 4.0 * a * s).sqrt()) / (2.0 * a),
        };
        let states: Vec<Vec<f64>> = (0..16)
            .map(|k| {
                let (kx, ky) = ((k % 4) as f64, (k / 4) as f64);
                let mut y = y0.clone();
                for i in (0..n).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
                    let (ix, iy) = ((y0[2 * i] / dx).floor(), (y0[2 * i + 1] / dx).floor());
                    y[2 * i] = (ix + (kx + 0.5) / 4.0) * dx;
                    let s = (iy + (ky + 0.5) / 4.0) / p.nx as f64;
                    y[2 * i + 1] = y_p + extent * eta(s);
                }
                y
            })
            .collect();
        let views: Vec<&[f64]> = states.iter().map(|s| &s[..]).collect();
        let acc = sys.cloud_pressure(&views, c);
        let scale = c * c * 0.2 / extent; // the a = 0.1 case's force
        let support = 2.0 * sys.p.kernel.h;
        let (mut worst_x, mut worst_y) = (0.0f64, 0.0f64);
        for (state, acc) in states.iter().zip(&acc) {
            for i in (0..n).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
                let y = state[2 * i + 1];
                let e = (y - y_p) / extent;
                let want = -c * c * (2.0 * a / extent) / (1.0 + a * (2.0 * e - 1.0));
                let inside = y - y_p > support && p.width - y_p - y > support;
                if a == 0.0 || inside {
                    worst_y = worst_y.max((acc[i][1] - want).abs() / scale);
                    worst_x = worst_x.max(acc[i][0].abs() / scale);
                }
            }
        }
        // Uniform: zero to rounding (measured 5e-14); the gradient to 2 % (measured 0.54 %:
        // the kernel's second-order smoothing of 1/rho).
        let tol = if a == 0.0 { 1e-9 } else { 0.02 };
        assert!(
            worst_y < tol && worst_x < tol,
            "a = {a}: {worst_y:.3e}, {worst_x:.3e}"
        );
    }
}

/// The cloud's mean pressure is summed in a fixed neighbour order over the whole
/// ensemble, between the members' steps: the same bits on 1, 2 and 3 threads.
#[test]
fn the_cloud_pressure_gives_the_same_bits_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "time.end=0.01",
        "time.output_every=0.005",
        "model.mean=\"slab\"",
        "model.pressure=\"cloud\"",
        "model.wall_function=\"reflection\"",
        "ensemble.members=2",
        "ensemble.store_members=2",
        "output.plot=false",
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
    for name in ["/members/0/velocity", "/members/1/position"] {
        let a = dataset(&outs[0], name);
        assert!(a.iter().any(|x| *x != 0.0));
        for other in &outs[1..] {
            let b = dataset(other, name);
            assert!(same_bits(&a, &b), "{name} differs in {}", other.display());
        }
    }
}
