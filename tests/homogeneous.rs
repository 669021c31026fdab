#![allow(clippy::needless_range_loop)]
//! Homogeneous Langevin ensembles against the exact moment equations (docs/theory.md) and the
//! Lyapunov solution. Bounds are in standard errors estimated across members: 3 SE for a
//! handful of comparisons, 4 SE for the maximum over all outputs and components (about
//! 200 comparisons: P(|z| > 4) * 200 ~ 1 %).

mod common;
use langevin_sph::run::homogeneous::{integrate, stationary, HomogeneousRun};

fn run(file: &str, sets: &[&str]) -> anyhow::Result<HomogeneousRun> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = langevin_sph::run::load(&common::repo().join("ensembles").join(file), &sets)?;
    integrate(&loaded, false)
}

fn z_final(r: &HomogeneousRun, reference: &[[f64; 3]; 3]) -> f64 {
    let s = r.stats();
    let (m, se) = (s.r.last().unwrap(), s.r_se.last().unwrap());
    let mut worst = 0.0f64;
    for i in 0..3 {
        for j in i..3 {
            worst = worst.max((m[i][j] - reference[i][j]).abs() / se[i][j]);
        }
    }
    worst
}

#[test]
fn homogeneous_shear_lrr_ip_consistent_follows_the_moment_equations() {
    let r = run(
        "homogeneous-shear.toml",
        &["ensemble.members=32", "scene.particles=4000"],
    )
    .unwrap();
    let stats = r.stats();
    let worst = stats.max_deviation_in_se(&r.reference);
    eprintln!("max deviation {worst:.2} SE over {} outputs", r.times.len());
    assert!(worst < 4.0, "{worst}");
    assert!(z_final(&r, r.reference.last().unwrap()) < 3.0);
    // Consistent C0: the moments are those of LRR-IP (eq. 13) and the budget closes.
    assert!(stats.max_deviation_in_se(&r.lrr_ip) < 4.0);
    let res = r.energy_residual();
    let late: Vec<_> = res.iter().filter(|x| x.0 > 5.0).collect();
    for (t, m, se) in &late {
        assert!((m / se).abs() < 4.0, "t = {t}: residual {m} +- {se}");
    }
}

#[test]
fn fixed_c0_leaves_an_energy_residual_of_the_predicted_size() {
    // With C0 fixed, trace of the moment equations: (dk/dt - (P - eps))/eps
    //   = 3/2 C0 + 1 - C1 - C2 P/eps  (= 2.35 - 0.6 P/eps for C0 = 2.1).
    let r = run(
        "homogeneous-shear.toml",
        &[
            "ensemble.members=32",
            "scene.particles=4000",
            "model.c0=2.1",
        ],
    )
    .unwrap();
    let s = r.stats();
    for (w, (t, m, se)) in r.energy_residual().iter().enumerate() {
        let pe = 0.5 * (s.production[w].0 / s.eps[w].0 + s.production[w + 1].0 / s.eps[w + 1].0);
        let theory = 1.5 * 2.1 + 1.0 - 1.8 - 0.6 * pe;
        assert!(m / se > 50.0, "t = {t}: {m} +- {se} not clearly non-zero");
        assert!(
            (m - theory).abs() < 0.03 * theory,
            "t = {t}: {m} vs {theory}"
        );
    }
}

#[test]
fn frozen_ou_exponential_reaches_the_lyapunov_covariance_from_omega_dt_0_01_to_10() {
    for (sets, want) in [
        (&[][..], 5.0),
        (
            &["integrator.dt=10", "time.end=50", "time.output_every=10"][..],
            10.0,
        ),
        (
            &[
                "integrator.dt=0.01",
                "time.end=20",
                "time.output_every=20",
                "ensemble.members=16",
                "scene.particles=4000",
            ][..],
            0.01,
        ),
    ] {
        let r = run("frozen-ou.toml", sets).unwrap();
        assert!((r.scene.omega * r.dt - want).abs() < 1e-12);
        let (lyap, _) = stationary(&r.closure, &r.scene).unwrap();
        let z = z_final(&r, &lyap);
        eprintln!("frozen-ou, omega dt = {want}: {z:.2} SE from the Lyapunov solution");
        assert!(z < 3.0, "omega dt = {want}: {z}");
    }
}

type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn add(a: &M3, b: &M3, fb: f64) -> M3 {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] + fb * b[i][j]))
}

const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Stationary covariance of the recursion `u+ = M u + N sqrt(q) xi`:
/// `R = sum_n M^n (q N N^T) M^nT` (the discrete Lyapunov equation `R = M R M^T + q N N^T`).
fn discrete_stationary(m: &M3, n: &M3, q: f64) -> M3 {
    let mut r = [[0.0; 3]; 3];
    let mut p = *n;
    for _ in 0..5000 {
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] += q * (0..3).map(|k| p[i][k] * p[j][k]).sum::<f64>();
            }
        }
        p = mul(m, &p);
    }
    r
}

#[test]
fn scheme_bias_on_frozen_ou_matches_the_discrete_lyapunov_equation() {
    // On du = A u dt + b dW each scheme is a linear recursion u+ = M u + N b sqrt(dt) xi:
    //   Euler–Maruyama  M = I + A dt,               N = I
    //   weak2 (Heun)    M = I + A dt + (A dt)^2/2,  N = I + A dt/2
    // whose stationary covariance has a bias of order dt (EM) or dt^2 (weak2) against the
    // exact A R + R A^T + b^2 I = 0. The ensemble must match its own scheme's prediction
    // and be clearly away from the exact one: the measured weak orders 1 and 2 at steady state.
    for (scheme, dt) in [("euler-maruyama", 0.1), ("weak2", 0.5)] {
        let r = run(
            "frozen-ou.toml",
            &[
                &format!("integrator.scheme=\"{scheme}\""),
                &format!("integrator.dt={dt}"),
                "time.end=30",
                "time.output_every=30",
            ],
        )
        .unwrap();
        let (lyap, c0) = stationary(&r.closure, &r.scene).unwrap();
        let a = r
            .closure
            .drift_matrix(r.scene.omega, &r.scene.grad_u(), c0, 0.0);
        let adt = add(&[[0.0; 3]; 3], &a, r.dt);
        let (m, n) = if scheme == "weak2" {
            (
                add(&add(&I3, &adt, 1.0), &mul(&adt, &adt), 0.5),
                add(&I3, &adt, 0.5),
            )
        } else {
            (add(&I3, &adt, 1.0), I3)
        };
        let q = c0 * r.scene.omega * r.scene.k * r.dt;
        let z_scheme = z_final(&r, &discrete_stationary(&m, &n, q));
        let z_exact = z_final(&r, &lyap);
        eprintln!(
            "{scheme} at omega dt = {}: {z_scheme:.2} SE from its discrete theory, {z_exact:.1} SE from the exact covariance",
            r.scene.omega * r.dt
        );
        assert!(z_scheme < 3.0, "{scheme}: {z_scheme}");
        assert!(z_exact > 10.0, "{scheme}: {z_exact}");
    }
}

#[test]
fn weak_orders_on_homogeneous_shear() {
    // LRR-IP, consistent C0, 10^7 particles (100 x 10^5), S t = 8: relative error of R at
    // the end against the exact moment equations, halving dt. The statistical part of the
    // error is ||SE||/||R|| ~ 0.001, so only steps whose bias is well above it resolve an
    // order: a pair is judged when its order is known to +- 0.25 (one SE); 0.15 of slack
    // for the pre-asymptotic range plus 3 SE.
    for (scheme, dts, want) in [
        ("euler-maruyama", [1.0, 0.5, 0.25], 1.0),
        ("exponential", [2.0, 1.0, 0.5], 2.0),
        ("weak2", [2.0, 1.0, 0.5], 2.0),
    ] {
        let errors: Vec<(f64, f64)> = dts
            .iter()
            .map(|dt| {
                let r = run(
                    "homogeneous-shear.toml",
                    &[
                        &format!("integrator.scheme=\"{scheme}\""),
                        &format!("integrator.dt={dt}"),
                        "ensemble.members=100",
                        "scene.particles=100000",
                        "time.end=8",
                        "time.output_every=8",
                    ],
                )
                .unwrap();
                let s = r.stats();
                let last = r.times.len() - 1;
                (
                    s.relative_error(last, &r.reference[last]),
                    s.relative_stderr(last, &r.reference[last]),
                )
            })
            .collect();
        let orders: Vec<(f64, f64)> = errors
            .windows(2)
            .map(|w| {
                let p = (w[0].0 / w[1].0).log2();
                let s = ((w[0].1 / w[0].0).powi(2) + (w[1].1 / w[1].0).powi(2)).sqrt()
                    / std::f64::consts::LN_2;
                (p, s)
            })
            .collect();
        eprintln!("{scheme}: dt {dts:?}, errors (rel, stat) {errors:?}, orders {orders:?}");
        let judged: Vec<_> = orders.iter().filter(|o| o.1 < 0.25).collect();
        assert!(!judged.is_empty(), "{scheme}: no pair resolves an order");
        for (p, s) in judged {
            assert!(
                (p - want).abs() < 0.15 + 3.0 * s,
                "{scheme}: order {p} +- {s}, want {want}"
            );
        }
    }
}

#[test]
fn euler_maruyama_beyond_its_limit_is_refused_up_front() {
    let e = run(
        "frozen-ou.toml",
        &["integrator.scheme=\"euler-maruyama\"", "integrator.dt=5"],
    )
    .err()
    .unwrap();
    let msg = e.to_string();
    assert!(
        msg.contains("Euler–Maruyama diverges") && msg.contains("allowed dt <"),
        "{msg}"
    );
}

#[test]
fn exponential_scheme_is_stable_at_omega_dt_10() {
    let r = run(
        "homogeneous-shear.toml",
        &[
            "ensemble.members=8",
            "scene.particles=2000",
            "integrator.dt=10",
            "scene.omega=1.0",
            "time.end=40",
            "time.output_every=10",
        ],
    )
    .unwrap();
    assert!(r.members.iter().all(|m| m.failure.is_none()));
    let s = r.stats();
    assert!(s.k.iter().all(|k| k.0.is_finite() && k.0 > 0.0));
}

#[test]
fn same_bits_for_one_and_two_threads_and_for_a_member_among_others() {
    let go = |threads: usize, members: &str| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            run(
                "homogeneous-shear.toml",
                &[members, "scene.particles=500", "time.end=2"],
            )
            .unwrap()
        })
    };
    let bits = |r: &HomogeneousRun, m: usize| -> Vec<u64> {
        r.members[m]
            .states
            .iter()
            .flat_map(|s| {
                s.r.iter()
                    .flatten()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (a, b) = (go(1, "ensemble.members=6"), go(2, "ensemble.members=6"));
    for m in 0..6 {
        assert_eq!(bits(&a, m), bits(&b, m));
    }
    let s1 = a.stats();
    let s2 = b.stats();
    assert_eq!(format!("{:?}", s1.r), format!("{:?}", s2.r));
    let c = go(2, "ensemble.members=3");
    assert_eq!(bits(&a, 2), bits(&c, 2));
    // Member 999 run alone (`ensemble.first_member`) and among 1000 (of which member 55's
    // sampled P/eps gives C0 < 0 at its first step: the others run on, each on its own).
    let small = |sets: &[&str]| {
        let mut s = vec!["scene.particles=20", "time.end=1"];
        s.extend_from_slice(sets);
        run("homogeneous-shear.toml", &s).unwrap()
    };
    let many = small(&["ensemble.members=1000"]);
    let alone = small(&["ensemble.members=1", "ensemble.first_member=999"]);
    assert_eq!(bits(&many, 999), bits(&alone, 0));
    assert_ne!(bits(&many, 998), bits(&alone, 0));
}

#[test]
fn eddy_viscosity_is_the_zero_noise_limit_with_boussinesq_stresses() {
    // nu_T = C_mu k^2/eps with omega fixed: dk/dt = (C_mu S^2/omega - omega) k, so
    // k = k0 exp(0.25 t) at S = 1, omega = 0.2.
    let r = run(
        "homogeneous-shear.toml",
        // `--set model.card` chooses the card: the variant comes from it.
        &[
            "model.card=\"../models/eddy-viscosity.toml\"",
            "ensemble.members=1",
            "scene.omega=0.2",
        ],
    );
    let r = r.unwrap();
    let s = r.stats();
    for (t, m) in r.times.iter().zip(&s.r) {
        let k = 0.5 * (m[0][0] + m[1][1] + m[2][2]);
        // exponential scheme: exact for the linear k equation
        let want = (0.25 * t).exp();
        assert!((k - want).abs() < 1e-12 * want, "t = {t}: {k} vs {want}");
        let nu_t = 0.09 * k / r.scene.omega;
        assert!((-m[0][1] - nu_t * r.scene.shear_rate).abs() < 1e-12 * k);
        assert!((m[1][1] - 2.0 / 3.0 * k).abs() < 1e-12 * k);
    }
    // Laid beside a Langevin run of the same scene: the run carries this model's k.
    let lrr = run(
        "homogeneous-shear.toml",
        &[
            "ensemble.members=2",
            "scene.particles=100",
            "scene.omega=0.2",
        ],
    )
    .unwrap();
    for (a, b) in lrr.eddy_viscosity.iter().zip(&s.k) {
        assert!((a.k - b.0).abs() < 1e-9 * b.0);
    }
}

/// Hides the shared noise of a member, so that the exponential scheme takes its general
/// path (per-component diffusion arrays) instead of the fused block path.
struct General(langevin_sph::scene::homogeneous::LangevinMember);

impl langevin_sph::sde::SdeSystem for General {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn prepare(
        &mut self,
        t: f64,
        y: &[f64],
        stage: langevin_sph::sde::Stage,
    ) -> Result<(), langevin_sph::sde::StepError> {
        self.0.prepare(t, y, stage)
    }
    fn drift(&mut self, t: f64, y: &[f64], a: &mut [f64]) {
        self.0.drift(t, y, a)
    }
    fn has_diffusion(&self) -> bool {
        true
    }
    fn diffusion(&mut self, t: f64, y: &[f64], b: &mut [f64]) {
        self.0.diffusion(t, y, b)
    }
    fn after_step(&mut self, t: f64, y: &mut [f64]) -> Result<(), langevin_sph::sde::StepError> {
        self.0.after_step(t, y)
    }
    fn linear_part(&mut self, t: f64, y: &[f64]) -> Option<langevin_sph::sde::LinearPart> {
        self.0.linear_part(t, y).map(|mut l| {
            l.shared_noise = None;
            l
        })
    }
}

#[test]
fn fused_block_path_equals_the_general_path_for_every_scheme() {
    use langevin_sph::closure::moments::MeanField;
    use langevin_sph::closure::{C0Mode, Closure};
    use langevin_sph::config::Variant;
    use langevin_sph::scene::homogeneous::LangevinMember;
    use langevin_sph::sde::{Integrator, Scheme, SdeSystem};
    let closure = Closure {
        variant: Variant::from_name("lrr-ip").unwrap(),
        c0: C0Mode::Consistent,
        c1: 1.8,
        c2: 0.6,
        c_mu: 0.09,
        g_user: None,
    };
    let n = 1000;
    let y0: Vec<f64> = (0..3 * n)
        .map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0)
        .collect();
    fn go(scheme: Scheme, sys: &mut impl SdeSystem, y0: &[f64]) -> Vec<f64> {
        let mut y = y0.to_vec();
        let mut integ = Integrator::new(scheme, y.len());
        let mut rng = langevin_sph::sde::Brownian::new(9, 0);
        for s in 0..20 {
            integ
                .step(sys, s as f64 * 0.25, 0.25, &mut y, Some(&mut rng))
                .unwrap();
        }
        y
    }
    // Strong shear at a large step: the second stage (averaged A and noise) matters; with
    // and without the eps equation (whose state advances with the stages).
    for eps_equation in [None, Some((1.44, 1.92))] {
        let mf = MeanField {
            omega: 0.3,
            frozen_k: None,
            grad_u: [[0.0, 1.0, 0.0], [0.0; 3], [0.0; 3]],
            eps_equation,
        };
        // Kick-drift-kick is for particles with positions (refused here, tested in
        // tests/sde_split.rs).
        for scheme in Scheme::ALL
            .into_iter()
            .filter(|s| *s != Scheme::KickDriftKick)
        {
            let mut fused = LangevinMember::new(closure.clone(), mf, n);
            let mut general = General(LangevinMember::new(closure.clone(), mf, n));
            let a = go(scheme, &mut fused, &y0);
            let b = go(scheme, &mut general, &y0);
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = a
                .iter()
                .zip(&b)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            // Same normals, same matrices: the paths differ by summation order only.
            assert!(
                diff <= 1e-12 * scale,
                "{scheme:?}, {eps_equation:?}: max difference {diff} (scale {scale})"
            );
            let (e1, e2) = (fused.state.eps, general.0.state.eps);
            assert!(e1 > 0.0 && (e1 - e2).abs() <= 1e-12 * e1, "{e1} {e2}");
        }
    }
}

/// Decaying isotropic turbulence with the eps equation has a closed form (P = 0):
/// `omega = omega0 / (1 + (Ceps2 - 1) omega0 t)`, `k = k0 (1 + (Ceps2 - 1) omega0 t)^(-1/(Ceps2 - 1))`.
fn decay_closed_form(t: f64) -> (f64, f64) {
    let (k0, w0, c2) = (1.0, 1.0, 1.92);
    let x = 1.0 + (c2 - 1.0) * w0 * t;
    let k = k0 * x.powf(-1.0 / (c2 - 1.0));
    (k, k * w0 / x)
}

#[test]
fn eps_equation_decaying_isotropic_matches_the_closed_form() {
    let r = run(
        "decaying-isotropic.toml",
        &[
            "scene.epsilon_equation=true",
            "ensemble.members=32",
            "scene.particles=4000",
        ],
    )
    .unwrap();
    let s = r.stats();
    let mut worst = (0.0f64, 0.0f64);
    for (w, &t) in r.times.iter().enumerate() {
        let (k, eps) = decay_closed_form(t);
        // The reference (RK4 of the moment and eps equations) is the closed form.
        assert!((r.reference_eps[w] - eps).abs() < 1e-8 * eps, "t = {t}");
        worst.0 = worst.0.max((s.k[w].0 - k).abs() / s.k[w].1);
        worst.1 = worst.1.max((s.eps[w].0 - eps).abs() / s.eps[w].1);
    }
    eprintln!(
        "decay with the eps equation: k within {:.2} SE, eps within {:.2} SE of the closed form over {} outputs",
        worst.0,
        worst.1,
        r.times.len()
    );
    assert!(worst.0 < 4.0 && worst.1 < 4.0, "{worst:?}");
    // and it is not the fixed-omega decay k0 exp(-omega0 t), 0.0067 at t = 5 (0.156 here)
    let (k5, se5) = *s.k.last().unwrap();
    assert!((k5 - (-5.0f64).exp()).abs() > 20.0 * se5, "{k5} +- {se5}");
}

#[test]
fn eps_equation_homogeneous_shear_follows_the_moments_to_the_k_eps_equilibrium() {
    // The eps equation is stationary in omega when P/eps = (Ceps2 - 1)/(Ceps1 - 1) = 2.09.
    let r = run(
        "homogeneous-shear.toml",
        &[
            "scene.epsilon_equation=true",
            "ensemble.members=32",
            "scene.particles=4000",
            "time.end=60",
            "time.output_every=2",
        ],
    )
    .unwrap();
    let s = r.stats();
    let dev = s.max_deviation_in_se(&r.reference);
    let dev_eps = s.eps_deviation_in_se(&r.reference_eps);
    let last = r.times.len() - 1;
    let rf = r.reference[last];
    let p_eps_ref = -rf[0][1] * r.scene.shear_rate / r.reference_eps[last];
    let p_eps = s.production[last].0 / s.eps[last].0;
    eprintln!(
        "shear with the eps equation: R within {dev:.2} SE, eps within {dev_eps:.2} SE; \
         P/eps at S t = 60: {p_eps:.4} (ensemble), {p_eps_ref:.4} (moments), 2.0909 (theory)"
    );
    // `dev` is the largest |t| of 31 outputs x 6 components, each t with 31 degrees of
    // freedom (32 members): a family-wise false alarm of 1e-3 (Bonferroni) is 5.48. (A 4-SE
    // bound alarms for one seed in ten: seeds 1 to 10 gave 1.99 to 4.73, median 3.2, and
    // 256 members 3.63 and 2.61 for seeds 2 and 3: no bias growing with the ensemble.)
    // eps is one component: 4 SE.
    assert!(dev < 5.48 && dev_eps < 4.0, "{dev} {dev_eps}");
    assert!((p_eps_ref - 0.92 / 0.44).abs() < 0.01 * 2.09, "{p_eps_ref}");
    assert!((p_eps - 0.92 / 0.44).abs() < 0.02 * 2.09, "{p_eps}");
}

#[test]
fn k_eps_model_is_the_zero_noise_limit_with_its_own_equilibrium() {
    // k-eps in homogeneous shear: P/eps -> (Ceps2 - 1)/(Ceps1 - 1) and, from
    // P = C_mu k^2 S^2 / eps, S k/eps -> sqrt(2.0909/0.09) = 4.820.
    let r = run(
        "homogeneous-shear.toml",
        &[
            "model.card=\"../models/eddy-viscosity.toml\"",
            "ensemble.members=1",
            "scene.epsilon_equation=true",
            "integrator.scheme=\"weak2\"",
            "integrator.dt=0.01",
            "time.end=80",
            "time.output_every=2",
        ],
    )
    .unwrap();
    let s = r.stats();
    // weak2 (Heun) at S dt = 0.01 against RK4 at 0.01/omega: second order, ~1e-4 relative.
    for (w, t) in r.times.iter().enumerate() {
        let (k, kr) = (
            s.k[w].0,
            0.5 * (0..3).map(|i| r.reference[w][i][i]).sum::<f64>(),
        );
        assert!((k - kr).abs() < 1e-3 * kr, "t = {t}: k {k} vs {kr}");
        assert!((s.eps[w].0 - r.reference_eps[w]).abs() < 1e-3 * r.reference_eps[w]);
    }
    let last = r.times.len() - 1;
    let (k, eps) = (s.k[last].0, s.eps[last].0);
    let ske = r.scene.shear_rate * k / eps;
    let want = (0.92f64 / 0.44 / 0.09).sqrt();
    eprintln!(
        "k-eps at S t = 80: S k/eps = {ske:.4} (theory {want:.4}), P/eps = {:.4}",
        s.production[last].0 / eps
    );
    assert!((ske - want).abs() < 0.01 * want, "{ske}");
}

#[test]
fn lrr_ip_local_equilibrium_has_the_closed_form_stresses_and_c_mu_0_115() {
    // docs/theory.md: in simple shear at P = eps, LRR-IP gives <v'v'>/k = <w'w'>/k =
    // (2/3)(1 - (1 - C2)/C1), <u'u'>/k = 2/3 + (4/3)(1 - C2)/C1,
    // (<u'v'>/k)^2 = ((1 - C2)/C1) <v'v'>/k. P = eps holds when -<u'v'>/k S/omega = 1: choose
    // S/omega so, and the ensemble settles there with k stationary.
    let (c1, c2, omega) = (1.8f64, 0.6, 0.3);
    let a = (1.0 - c2) / c1;
    let vv = 2.0 / 3.0 * (1.0 - a);
    let uu = 2.0 / 3.0 + 4.0 / 3.0 * a;
    let uv = -(a * vv).sqrt();
    let s = omega / -uv;
    let r = run(
        "homogeneous-shear.toml",
        &[
            &format!("scene.shear_rate={s}"),
            "ensemble.members=32",
            "scene.particles=4000",
            "time.end=60",
            "time.output_every=10",
        ],
    )
    .unwrap();
    let st = r.stats();
    let last = r.times.len() - 1;
    let (m, k) = (st.r[last], st.k[last].0);
    let want = [[uu, 0.0, 0.0], [0.0, vv, 0.0], [0.0, 0.0, vv]];
    let mut worst = 0.0f64;
    for i in 0..3 {
        for j in i..3 {
            let w = if (i, j) == (0, 1) { uv } else { want[i][j] };
            // R/k member by member: mean and standard error across members.
            let ratios: Vec<f64> = r
                .members
                .iter()
                .map(|mm| mm.states[last].r[i][j] / mm.states[last].k)
                .collect();
            let n = ratios.len() as f64;
            let mean = ratios.iter().sum::<f64>() / n;
            let var = ratios.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            worst = worst.max((mean - w).abs() / (var / n).sqrt());
        }
    }
    let c_mu_eff = -m[0][1] * st.eps[last].0 / (k * k * s);
    eprintln!(
        "LRR-IP at P = eps (S/omega = {:.4}): R/k within {worst:.2} SE of the closed form \
         ({uu:.3}, {vv:.3}, {vv:.3}, {uv:.3}); P/eps = {:.4}; effective C_mu = {c_mu_eff:.4} (closed form {:.4})",
        s / omega,
        st.production[last].0 / st.eps[last].0,
        uv * uv
    );
    // Six comparisons at 3 SE; the mean over a member's 4000 particles has an O(1/N) bias
    // (k from the same particles), far below the SE here.
    assert!(worst < 3.0, "{worst}");
    assert!((c_mu_eff - uv * uv).abs() < 0.02 * uv * uv, "{c_mu_eff}");
    assert!(
        (c_mu_eff - 0.09).abs() > 0.02,
        "not the eddy-viscosity 0.09"
    );
}

#[test]
fn user_g_reproduces_lrr_ip_with_the_same_g_and_its_consistent_c0() {
    // models/user-g.toml is G = -0.9 omega I: LRR-IP with C1 = 1.8, C2 = 0. With the same
    // seed the two runs draw the same normals; only the rounding of G and C0 differs.
    let sets = ["ensemble.members=4", "scene.particles=500", "time.end=5"];
    let mut user = sets.to_vec();
    user.push("model.card=\"../models/user-g.toml\"");
    let mut lrr = sets.to_vec();
    lrr.push("model.c2=0");
    let (a, b) = (
        run("homogeneous-shear.toml", &user).unwrap().stats(),
        run("homogeneous-shear.toml", &lrr).unwrap().stats(),
    );
    for (x, y) in a.r.iter().zip(&b.r) {
        for i in 0..3 {
            for j in 0..3 {
                assert!((x[i][j] - y[i][j]).abs() < 1e-9 * x[0][0], "{x:?} vs {y:?}");
            }
        }
    }
    // eq. 14 with C2 = 0: C0 = (2/3)(C1 - 1) = 0.5333 at every step
    assert!(
        a.c0.iter().all(|c| (c.0 - 0.8 * 2.0 / 3.0).abs() < 1e-12),
        "{:?}",
        a.c0
    );
}

#[test]
fn ssg_ip_card_follows_its_moment_equations_and_is_not_lrr_ip() {
    // models/ssg-ip.toml (closure/variant/ssg_ip.rs): G reads P/eps of each member's own
    // stress. Its exact moment equations are LRR-IP's with C1 -> C1 + 0.9 P/eps (a
    // property test, tests/properties.rs); the particles must follow them in shear, and
    // the stresses must differ from LRR-IP's by many SE (the variant is not a copy).
    let sets = [
        "model.card=\"../models/ssg-ip.toml\"",
        "ensemble.members=8",
        "scene.particles=2000",
        "time.end=6",
        "time.output_every=1",
    ];
    let r = run("homogeneous-shear.toml", &sets).unwrap();
    assert_eq!(r.closure.variant.name(), "ssg-ip");
    let st = r.stats();
    let dev = st.max_deviation_in_se(&r.reference);
    let lrr = run("homogeneous-shear.toml", &sets[1..]).unwrap();
    let apart = st.max_deviation_in_se(&lrr.reference);
    eprintln!(
        "ssg-ip: max deviation {dev:.2} SE from its moment equations, {apart:.1} SE from LRR-IP's"
    );
    // Six components at six outputs: 4 SE; the mean field from 2000 particles a member
    // biases P/eps by O(1/N), far below the SE.
    assert!(dev < 4.0, "{dev}");
    assert!(apart > 10.0, "{apart}");
}

#[test]
fn small_members_are_unbiased_with_their_own_mean_fields() {
    // With LRR-IP and omega fixed, the noise variance C0 eps = (2/3)((C1 - 1) eps + C2 P)
    // is linear in a member's own stresses, so the exact N-particle dynamics keeps <R> on
    // the moment equations for any N. A second stage whose mean fields came from the
    // predicted particles (this step's own normals) would bias it by O(1/N) at any dt:
    // +5 % at N = 100 before it was removed. N = 50 here, 2000 members.
    for scheme in ["exponential", "weak2"] {
        let r = run(
            "homogeneous-shear.toml",
            &[
                &format!("integrator.scheme=\"{scheme}\""),
                "scene.particles=50",
                "ensemble.members=2000",
                "integrator.dt=0.1",
                "time.output_every=2",
            ],
        )
        .unwrap();
        let dev = r.stats().max_deviation_in_se(&r.reference);
        eprintln!("{scheme}, N = 50 per member: max deviation {dev:.2} SE over 10 outputs");
        assert!(dev < 4.0, "{scheme}: {dev}");
    }
}

#[test]
fn mixing_length_eddy_viscosity_relaxes_to_its_closed_form() {
    // nu_T = L^2 S (eq. 6 in simple shear): dk/dt = L^2 S^3 - omega k, so
    // k(t) = k_inf + (k0 - k_inf) exp(-omega t), k_inf = L^2 S^3 / omega.
    let r = run(
        "homogeneous-shear.toml",
        &[
            "model.card=\"../models/eddy-viscosity.toml\"",
            "model.nu_t=\"mixing-length\"",
            "model.mixing_length=0.2",
            "ensemble.members=1",
            "integrator.dt=2.5",
            "time.output_every=2.5",
        ],
    )
    .unwrap();
    let (l, s, w, k0) = (0.2f64, r.scene.shear_rate, r.scene.omega, r.scene.k);
    let k_inf = l * l * s.powi(3) / w;
    let st = r.stats();
    for (t, k) in r.times.iter().zip(&st.k) {
        let want = k_inf + (k0 - k_inf) * (-w * t).exp();
        // exponential scheme with the constant remainder: exact at omega dt = 0.75
        assert!(
            (k.0 - want).abs() < 1e-12 * k0,
            "t = {t}: {} vs {want}",
            k.0
        );
    }
    let last = r.times.len() - 1;
    // Boussinesq: -<u'v'> = nu_T S = L^2 S^2
    assert!((-st.r[last][0][1] - l * l * s * s).abs() < 1e-12);
}

#[test]
fn frozen_consistent_c0_is_the_exact_fixed_point_or_a_clear_refusal() {
    // At S/omega = 1 the stationary R and its C0 satisfy eq. 14 and the Lyapunov equation.
    let r = run(
        "frozen-ou.toml",
        &["ensemble.members=2", "scene.particles=10", "time.end=5"],
    )
    .unwrap();
    let mut consistent = r.closure.clone();
    consistent.c0 = langevin_sph::closure::C0Mode::Consistent;
    let (lyap, c0) = stationary(&consistent, &r.scene).unwrap();
    let p_eps =
        langevin_sph::closure::production(&lyap, &r.scene.grad_u()) / (r.scene.omega * r.scene.k);
    assert!(
        (c0 - 2.0 / 3.0 * (0.8 + 0.6 * p_eps)).abs() < 1e-12,
        "{c0} {p_eps}"
    );
    // At S/omega = 5 the consistent C0 feeds a production that outgrows it: no stationary state.
    let e = run("frozen-ou.toml", &["scene.shear_rate=5"])
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("no stationary value") && e.contains("S/omega = 5.000"),
        "{e}"
    );
}

#[test]
fn time_averaged_stationary_covariance_is_tighter_and_on_the_lyapunov_solution() {
    // frozen-ou: outputs every 5 relaxation-time units, stationary from t = 5 on. Each
    // member's average over 10 outputs, then SE across members: about sqrt(10) tighter than
    // one output when the outputs decorrelate, and still on the Lyapunov solution.
    let r = run(
        "frozen-ou.toml",
        &["ensemble.members=64", "scene.particles=4000"],
    )
    .unwrap();
    let (lyap, _) = stationary(&r.closure, &r.scene).unwrap();
    let avg = r.time_average(5.0).unwrap();
    assert_eq!(avg.outputs, 10);
    let s = r.stats();
    // One output's SE, averaged over the 10 outputs (each estimate scatters by ~9 % with
    // 64 members); the time average's should be ~1/sqrt(10) = 0.32 of it.
    let single: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| s.r_se[1..].iter().map(|x| x[i][j]).sum::<f64>() / 10.0)
    });
    let mut worst = 0.0f64;
    for i in 0..3 {
        for j in i..3 {
            worst = worst.max((avg.reynolds_stress[i][j] - lyap[i][j]).abs() / avg.stderr[i][j]);
            let ratio = avg.stderr[i][j] / single[i][j];
            eprintln!("({i},{j}): SE ratio {ratio:.2}");
            assert!(ratio < 0.5, "({i},{j}): SE ratio {ratio:.2}");
        }
    }
    eprintln!(
        "time average over {} outputs: {worst:.2} SE from the Lyapunov solution; SE(u'u') {:.2e} against {:.2e} at one output",
        avg.outputs, avg.stderr[0][0], single[0][0]
    );
    // The largest |t| of 6 components, each with 63 degrees of freedom (64 members): a
    // family-wise false alarm of 1e-3 (Bonferroni) is 4.0. (With 16 members and a 3-SE
    // bound, one seed in twenty would alarm.)
    assert!(worst < 4.0, "{worst}");
}

#[test]
fn set_model_variant_switches_closure_with_its_defaults() {
    use langevin_sph::closure::C0Mode;
    let small = ["ensemble.members=2", "scene.particles=50", "time.end=1"];
    // The ensemble's card is LRR-IP with the consistent C0; asking for SLM drops the card.
    let mut s = small.to_vec();
    s.push("model.variant=\"slm\"");
    let r = run("homogeneous-shear.toml", &s).unwrap();
    assert_eq!(r.closure.variant.name(), "slm");
    assert_eq!(r.closure.c0, C0Mode::Fixed(2.1));
    // The card's own variant keeps the card.
    let mut s = small.to_vec();
    s.push("model.variant=\"lrr-ip\"");
    let r = run("homogeneous-shear.toml", &s).unwrap();
    assert_eq!(r.closure.c0, C0Mode::Consistent);
}
