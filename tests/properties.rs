#![allow(clippy::needless_range_loop)]
//! Property tests (proptest): identities that must hold for any admissible input, not just
//! the cases the other tests pick.
//! - the exact linear step is a semigroup: `E(t+s) = E(t) E(s)`,
//!   `Phi(t+s) = Phi(t) + E(t) Phi(s)`, `Sigma(t+s) = Sigma(t) + E(t) Sigma(s) E(t)^T`;
//! - its noise covariance is positive semi-definite: its Cholesky factor reproduces it;
//! - for a stable drift, `Sigma(infinity)` (scaling and squaring) equals the Lyapunov
//!   solution (faer LU of the Kronecker system): two independent methods;
//! - eq. 14: with the consistent C0 the Langevin moment equations equal LRR-IP (eq. 13)
//!   for any stresses and mean gradient; SLM closes `dk/dt = P - eps` for any C0, and a
//!   user G closes it with its consistent C0 `-(2/3)(1 + tr(G R)/eps)`; every variant of
//!   the table (a new one too) closes it with its consistent C0; SSG-IP's moments are the
//!   LRR-IP model with the return-to-isotropy coefficient `C1 + C1* P/eps`.

use langevin_sph::closure::moments::{langevin_rhs, lrr_ip_rhs, lyapunov, MeanField};
use langevin_sph::closure::{production, C0Mode, Closure, M3};
use langevin_sph::config::Variant;
use langevin_sph::sde::linear::{matmul, transpose};
use langevin_sph::sde::LinearStep;
use proptest::prelude::*;

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let scale = a.iter().chain(b).fold(1e-300f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * scale)
}

fn matrix() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-2.0f64..2.0, 9)
}

fn rates() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0f64..3.0, 3)
}

fn diag(b2: &[f64]) -> Vec<f64> {
    let mut q = vec![0.0; 9];
    for i in 0..3 {
        q[i * 3 + i] = b2[i];
    }
    q
}

/// Symmetric positive definite 3 x 3 from a random factor: `L L^T + 0.1 I`.
fn spd() -> impl Strategy<Value = M3> {
    matrix().prop_map(|l| {
        let llt = matmul(3, &l, &transpose(3, &l));
        std::array::from_fn(|i| {
            std::array::from_fn(|j| llt[i * 3 + j] + if i == j { 0.1 } else { 0.0 })
        })
    })
}

fn v(name: &str) -> Variant {
    Variant::from_name(name).unwrap()
}

fn lrr(c0: C0Mode, variant: Variant) -> Closure {
    Closure {
        variant,
        c0,
        c1: 1.8,
        c2: 0.6,
        c_mu: 0.09,
        g_user: None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn linear_step_is_a_semigroup(a in matrix(), b2 in rates(), t in 0.01f64..2.0, s in 0.01f64..2.0) {
        let q = diag(&b2);
        let (st, ss, sts) = (
            LinearStep::new(3, &a, &q, t),
            LinearStep::new(3, &a, &q, s),
            LinearStep::new(3, &a, &q, t + s),
        );
        prop_assert!(close(&sts.e, &matmul(3, &st.e, &ss.e), 1e-10));
        let phi: Vec<f64> = st.phi.iter().zip(matmul(3, &st.e, &ss.phi)).map(|(x, y)| x + y).collect();
        prop_assert!(close(&sts.phi, &phi, 1e-10));
        let ese = matmul(3, &matmul(3, &st.e, &ss.sigma), &transpose(3, &st.e));
        let sigma: Vec<f64> = st.sigma.iter().zip(ese).map(|(x, y)| x + y).collect();
        prop_assert!(close(&sts.sigma, &sigma, 1e-10));
    }

    #[test]
    fn noise_covariance_is_psd_and_factored(a in matrix(), b2 in rates(), t in 0.001f64..20.0) {
        // Sigma is symmetrised by construction; an indefinite one would lose the pivots
        // `cholesky_psd` skips and fail to be reproduced.
        let st = LinearStep::new(3, &a, &diag(&b2), t);
        let llt = matmul(3, &st.chol, &transpose(3, &st.chol));
        prop_assert!(close(&llt, &st.sigma, 1e-10), "{:?} vs {:?}", llt, st.sigma);
    }

    #[test]
    fn stationary_linear_step_equals_the_lyapunov_solution(m in matrix(), b2 in rates()) {
        // Shift M so that every eigenvalue has real part <= -0.5: A is Hurwitz.
        let rho = (0..3).map(|i| (0..3).map(|j| m[i * 3 + j].abs()).sum::<f64>()).fold(0.0, f64::max);
        let mut a = m.clone();
        for i in 0..3 {
            a[i * 3 + i] -= rho + 0.5;
        }
        let q = diag(&b2);
        let st = LinearStep::new(3, &a, &q, 80.0);
        let a3: M3 = std::array::from_fn(|i| std::array::from_fn(|j| a[i * 3 + j]));
        let q3: M3 = std::array::from_fn(|i| std::array::from_fn(|j| q[i * 3 + j]));
        let r = lyapunov(&a3, &q3).unwrap();
        let r: Vec<f64> = r.iter().flatten().copied().collect();
        prop_assert!(close(&st.sigma, &r, 1e-9), "{:?} vs {:?}", st.sigma, r);
    }

    #[test]
    fn consistent_c0_langevin_moments_are_lrr_ip(r in spd(), g in matrix(), omega in 0.05f64..3.0) {
        let grad_u: M3 = std::array::from_fn(|i| std::array::from_fn(|j| 0.3 * g[i * 3 + j]));
        let mf = MeanField { omega, frozen_k: None, grad_u, eps_equation: None };
        let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
        let cl = lrr(C0Mode::Consistent, v("lrr-ip"));
        // only where the consistent C0 is admissible (>= 0)
        prop_assume!(cl.c0_for(&r, k, production(&r, &grad_u) / (omega * k)) >= 0.0);
        let (d, _) = langevin_rhs(&cl, &mf, &r);
        let e = lrr_ip_rhs(1.8, 0.6, &mf, &r);
        let d: Vec<f64> = d.iter().flatten().copied().collect();
        let e: Vec<f64> = e.iter().flatten().copied().collect();
        prop_assert!(close(&d, &e, 1e-12), "{:?} vs {:?}", d, e);
    }

    #[test]
    fn slm_closes_the_energy_budget_for_any_c0(r in spd(), g in matrix(), omega in 0.05f64..3.0, c0 in 0.0f64..6.0) {
        let grad_u: M3 = std::array::from_fn(|i| std::array::from_fn(|j| 0.3 * g[i * 3 + j]));
        let mf = MeanField { omega, frozen_k: None, grad_u, eps_equation: None };
        let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
        let (d, _) = langevin_rhs(&lrr(C0Mode::Fixed(c0), v("slm")), &mf, &r);
        let dk = 0.5 * (d[0][0] + d[1][1] + d[2][2]);
        let budget = production(&r, &grad_u) - omega * k;
        prop_assert!((dk - budget).abs() <= 1e-12 * (dk.abs() + budget.abs() + omega * k));
    }

    #[test]
    fn user_g_consistent_c0_closes_the_energy_budget(r in spd(), g in matrix(), gu in matrix(), omega in 0.05f64..3.0) {
        let grad_u: M3 = std::array::from_fn(|i| std::array::from_fn(|j| 0.3 * g[i * 3 + j]));
        let mf = MeanField { omega, frozen_k: None, grad_u, eps_equation: None };
        let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
        let mut cl = lrr(C0Mode::Consistent, v("user-g"));
        cl.g_user = Some(std::array::from_fn(|i| std::array::from_fn(|j| gu[i * 3 + j])));
        let (d, c0) = langevin_rhs(&cl, &mf, &r);
        let dk = 0.5 * (d[0][0] + d[1][1] + d[2][2]);
        let budget = production(&r, &grad_u) - omega * k;
        let scale = dk.abs() + budget.abs() + omega * k * (1.0 + c0.abs());
        prop_assert!((dk - budget).abs() <= 1e-12 * scale, "{} vs {}", dk, budget);
    }

    #[test]
    fn every_variants_consistent_c0_closes_the_energy_budget(r in spd(), g in matrix(), gu in matrix(), omega in 0.05f64..3.0) {
        let grad_u: M3 = std::array::from_fn(|i| std::array::from_fn(|j| 0.3 * g[i * 3 + j]));
        let mf = MeanField { omega, frozen_k: None, grad_u, eps_equation: None };
        let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
        for variant in langevin_sph::closure::variant::ALL {
            // A variant that refuses "consistent" (SLM) is consistent for its fixed C0.
            let c0 = match variant.refuse(&card(variant.name(), true).closure()) {
                Some(_) => C0Mode::Fixed(2.1),
                None => C0Mode::Consistent,
            };
            let mut cl = Closure::of(*variant, c0, variant.default_c1(), variant.default_c2());
            if variant.takes_g() {
                cl.g_user = Some(std::array::from_fn(|i| std::array::from_fn(|j| gu[i * 3 + j])));
            }
            let (d, c0) = langevin_rhs(&cl, &mf, &r);
            let dk = 0.5 * (d[0][0] + d[1][1] + d[2][2]);
            let budget = production(&r, &grad_u) - omega * k;
            let scale = dk.abs() + budget.abs() + omega * k * (1.0 + c0.abs());
            prop_assert!((dk - budget).abs() <= 1e-12 * scale, "{}: {} vs {}", variant.name(), dk, budget);
        }
    }

    #[test]
    fn ssg_ip_moments_are_lrr_ip_with_a_production_dependent_c1(r in spd(), g in matrix(), omega in 0.05f64..3.0) {
        let grad_u: M3 = std::array::from_fn(|i| std::array::from_fn(|j| 0.3 * g[i * 3 + j]));
        let mf = MeanField { omega, frozen_k: None, grad_u, eps_equation: None };
        let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
        let cl = Closure::of(v("ssg-ip").langevin().unwrap(), C0Mode::Consistent, 1.7, 0.6);
        let p_over_eps = production(&r, &grad_u) / (omega * k);
        prop_assume!(cl.c0_for(&r, k, p_over_eps) >= 0.0);
        let (d, _) = langevin_rhs(&cl, &mf, &r);
        let e = lrr_ip_rhs(1.7 + 0.9 * p_over_eps, 0.6, &mf, &r);
        let d: Vec<f64> = d.iter().flatten().copied().collect();
        let e: Vec<f64> = e.iter().flatten().copied().collect();
        prop_assert!(close(&d, &e, 1e-12), "{:?} vs {:?}", d, e);
    }
}

/// A card of variant `name`, with `c0 = "consistent"` when `consistent`.
fn card(name: &str, consistent: bool) -> langevin_sph::config::ModelSpec {
    let text = format!(
        "variant = \"{name}\"\n{}",
        if consistent {
            "c0 = \"consistent\""
        } else {
            ""
        }
    );
    toml::from_str(&text).unwrap()
}

/// The stationary state of a frozen shear for a G that reads the stress (SSG-IP) is a
/// fixed point in P/eps (`run::homogeneous::stationary`): the covariance it returns must
/// solve the stationary moment equations `A R + R A^T + C0 eps I = 0` with A and the
/// consistent C0 taken at its own P/eps, and differ from LRR-IP's.
#[test]
fn a_stress_reading_gs_stationary_state_solves_its_own_moment_equations() {
    use langevin_sph::closure::moments::langevin_rhs;
    use langevin_sph::run::homogeneous::stationary;
    use langevin_sph::scene::homogeneous::Homogeneous;
    let sc = Homogeneous {
        kind: "frozen-ou",
        particles: 1,
        k: 1.0,
        omega: 1.0,
        shear_rate: 2.5,
        frozen: true,
        epsilon_equation: None,
        nu_t: Default::default(),
        mixing_length: 0.1,
    };
    let ssg = Closure::of(
        v("ssg-ip").langevin().unwrap(),
        C0Mode::Consistent,
        1.7,
        0.6,
    );
    let (r, c0) = stationary(&ssg, &sc).unwrap();
    let mf = sc.mean_field();
    let (d, c0_at_r) = langevin_rhs(&ssg, &mf, &r);
    let worst = d.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(worst < 1e-10 * sc.omega * sc.k, "dR/dt = {d:?}");
    assert!((c0 - c0_at_r).abs() < 1e-10, "{c0} against {c0_at_r}");
    let lrr = Closure::of(
        v("lrr-ip").langevin().unwrap(),
        C0Mode::Consistent,
        1.8,
        0.6,
    );
    let (r_lrr, _) = stationary(&lrr, &sc).unwrap();
    assert!(
        (r[0][1] - r_lrr[0][1]).abs() > 0.01,
        "{:?} against {:?}",
        r,
        r_lrr
    );
}
