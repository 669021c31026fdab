#![allow(clippy::needless_range_loop)]
//! The SDE schemes on the Ornstein–Uhlenbeck process `dy = -y/T dt + b dW`, whose
//! moments are known: stationary variance `b^2 T / 2`; Euler–Maruyama's is exactly
//! `b^2 T / (2 - dt/T)` and it diverges for `dt > 2T` (docs/theory.md). Bounds are a few standard
//! errors of the sample itself.

mod common;
use common::{mean_var, Ou};
use langevin_sph::sde::{Brownian, Integrator, Scheme};

/// Variance after `steps` steps from y = 0, over `n` independent paths.
fn variance(
    scheme: Scheme,
    t_relax: f64,
    b: f64,
    dt: f64,
    steps: usize,
    n: usize,
    seed: u64,
) -> f64 {
    let mut sys = Ou {
        t_relax,
        b,
        dim: n,
        shared: false,
    };
    let mut y = vec![0.0; n];
    let mut rng = Brownian::new(seed, 0);
    let mut integ = Integrator::new(scheme, n);
    for k in 0..steps {
        integ
            .step(&mut sys, k as f64 * dt, dt, &mut y, Some(&mut rng))
            .unwrap();
    }
    mean_var(&y).1
}

/// Standard error of a sample variance of `n` Gaussian values.
fn se(v: f64, n: usize) -> f64 {
    v * (2.0 / (n as f64 - 1.0)).sqrt()
}

#[test]
fn euler_maruyama_stationary_variance_is_b2t_over_2_minus_dt_over_t() {
    let (t, b, n) = (1.0, 1.3, 200_000);
    for &dt in &[0.1, 0.5, 1.0, 1.5] {
        let v = variance(Scheme::EulerMaruyama, t, b, dt, (40.0 / dt) as usize, n, 7);
        let theory = b * b * t / (2.0 - dt / t);
        assert!(
            (v - theory).abs() < 4.0 * se(theory, n),
            "dt/T = {dt}: {v} vs {theory}"
        );
        // and it is distinguishable from the exact value b^2 T / 2 beyond dt/T = 0.1
        if dt >= 0.5 {
            assert!((v - b * b * t / 2.0).abs() > 10.0 * se(theory, n));
        }
    }
}

#[test]
fn euler_maruyama_diverges_beyond_two_relaxation_times() {
    let mut sys = Ou {
        t_relax: 1.0,
        b: 0.0,
        dim: 1,
        shared: false,
    };
    let mut y = vec![1.0];
    let mut integ = Integrator::new(Scheme::EulerMaruyama, 1);
    for k in 0..50 {
        integ.step(&mut sys, k as f64, 2.5, &mut y, None).unwrap();
    }
    // |1 - dt/T|^50 = 1.5^50
    assert!((y[0].abs() - 1.5f64.powi(50)).abs() < 1e-6 * 1.5f64.powi(50));
}

#[test]
fn exponential_step_is_exact_for_any_dt() {
    let (t, b, n) = (1.0, 0.8, 200_000);
    let exact = b * b * t / 2.0;
    for &dt in &[0.01, 1.0, 5.0, 50.0] {
        let steps = ((20.0 / dt) as usize).max(3);
        let v = variance(Scheme::Exponential, t, b, dt, steps, n, 11);
        assert!(
            (v - exact).abs() < 4.0 * se(exact, n),
            "dt/T = {dt}: {v} vs {exact}"
        );
    }
    // Transient: from y = 0 the variance at t is b^2 T/2 (1 - exp(-2t/T)), one step or many.
    let v1 = variance(Scheme::Exponential, t, b, 0.3, 1, n, 12);
    let th = exact * (1.0 - (-0.6f64).exp());
    assert!((v1 - th).abs() < 4.0 * se(th, n), "{v1} {th}");
}

/// Weak errors of `E[y^2](t = 2)` from y = 0 (T = 1) at dt = 0.4, 0.2, 0.1, with the
/// standard error of each estimate.
fn weak_errors(scheme: Scheme, n: usize) -> Vec<(f64, f64)> {
    let (t, b) = (1.0, 1.0);
    let exact = b * b * t / 2.0 * (1.0 - (-4.0f64 / t).exp());
    [0.4, 0.2, 0.1]
        .iter()
        .map(|&dt| {
            let v = variance(scheme, t, b, dt, (2.0 / dt).round() as usize, n, 5);
            (v - exact, se(exact, n))
        })
        .collect()
}

/// Observed order between consecutive steps, and its standard error.
fn orders(e: &[(f64, f64)]) -> Vec<(f64, f64)> {
    e.windows(2)
        .map(|w| {
            let p = (w[0].0 / w[1].0).abs().log2();
            let s = ((w[0].1 / w[0].0).powi(2) + (w[1].1 / w[1].0).powi(2)).sqrt()
                / std::f64::consts::LN_2;
            (p, s)
        })
        .collect()
}

#[test]
fn measured_weak_orders_are_one_and_two() {
    // 0.15 of slack for the pre-asymptotic range, plus 3 standard errors of the estimate.
    for (scheme, n, want) in [
        (Scheme::EulerMaruyama, 2_000_000, 1.0),
        (Scheme::Weak2, 10_000_000, 2.0),
    ] {
        let e = weak_errors(scheme, n);
        eprintln!("{scheme:?}: errors {e:?}, orders {:?}", orders(&e));
        for (p, s) in orders(&e) {
            assert!(
                (p - want).abs() < 0.15 + 3.0 * s,
                "{scheme:?}: order {p} +- {s} ({e:?})"
            );
        }
    }
}
