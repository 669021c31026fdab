//! The integrator owns the noise (`sde::Brownian`): every scheme is driven by the same
//! increments, a run at dt/2 by increments that sum pairwise to those at dt, so the
//! pathwise (strong) error of each scheme can be measured on one path. Checked on pure
//! Brownian motion (where every scheme must return the path itself) and on the
//! Ornstein–Uhlenbeck process `dy = -y/T dt + b dW`, against its solution on the same path:
//! `y(t) = e^{-t/T} y0 + b int_0^t e^{-(t-s)/T} dW(s)`, the integral evaluated on the
//! path refined 2^6 times below the finest step tested (midpoint weights: its own
//! pathwise error is O(h), 1/64 of the finest step's).

mod common;
use common::Ou;
use langevin_sph::sde::{Brownian, Integrator, Scheme};

const SCHEMES: [Scheme; 3] = [Scheme::EulerMaruyama, Scheme::Weak2, Scheme::Exponential];

/// `n` OU paths from `y0` to `t_end` at `dt = base / 2^refine` with `scheme`.
fn solve(scheme: Scheme, ou: &mut Ou, y0: f64, t_end: f64, base: f64, refine: u32) -> Vec<f64> {
    let dt = base / (1u64 << refine) as f64;
    let steps = (t_end / dt).round() as usize;
    let mut y = vec![y0; ou.dim];
    let mut w = Brownian::new(2026, refine);
    let mut integ = Integrator::new(scheme, ou.dim);
    for k in 0..steps {
        integ
            .step(ou, k as f64 * dt, dt, &mut y, Some(&mut w))
            .unwrap();
    }
    y
}

/// The OU solution on the path of [`solve`]'s key, refined `refine` levels.
fn exact(ou: &Ou, y0: f64, t_end: f64, base: f64, refine: u32) -> Vec<f64> {
    let h = base / (1u64 << refine) as f64;
    let steps = (t_end / h).round() as usize;
    let mut w = Brownian::new(2026, refine);
    let mut xi = Vec::new();
    let mut y = vec![(-t_end / ou.t_relax).exp() * y0; ou.dim];
    for k in 0..steps {
        w.next_into(ou.dim, &mut xi);
        let weight = ou.b * (-(t_end - (k as f64 + 0.5) * h) / ou.t_relax).exp() * h.sqrt();
        for (yi, x) in y.iter_mut().zip(&xi) {
            *yi += weight * x;
        }
    }
    y
}

fn rms_difference(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn every_scheme_sees_the_same_increments_and_half_steps_sum_to_them() {
    // Zero drift, unit noise: each scheme's state is W(t) itself, at dt and at dt/2.
    let mut bm = Ou {
        t_relax: f64::INFINITY,
        b: 1.0,
        dim: 64,
        shared: true,
    };
    let (base, t_end) = (0.5, 4.0);
    let reference = solve(Scheme::EulerMaruyama, &mut bm, 0.0, t_end, base, 0);
    for scheme in SCHEMES {
        for refine in 0..3 {
            let y = solve(scheme, &mut bm, 0.0, t_end, base, refine);
            let d = rms_difference(&y, &reference);
            assert!(d < 1e-12, "{} at refine {refine}: {d}", scheme.name());
        }
    }
    // And it is a Brownian motion: Var W(4) = 4 within 4 standard errors.
    let v = reference.iter().map(|x| x * x).sum::<f64>() / 64.0;
    assert!((v - 4.0).abs() < 4.0 * 4.0 * (2.0 / 64.0f64).sqrt(), "{v}");
}

#[test]
fn strong_error_on_the_ornstein_uhlenbeck_process_is_first_order_for_every_scheme() {
    // Additive noise: Euler–Maruyama, Heun (weak2) and the exponential step (exact
    // covariance, driven by the step's increment) all converge pathwise at order 1.
    // 4000 paths: the rms error's relative SE is 1/sqrt(2 * 4000) = 1.1 %, so a slope
    // over a factor 8 in dt is measured to 0.01; the bound 0.12 allows the O(dt)
    // pre-asymptotic terms at dt/T = 1/8.
    let (t_relax, b, y0, t_end, base) = (1.0, 1.0, 1.0, 2.0, 0.25);
    let levels = [1u32, 2, 3, 4];
    for shared in [false, true] {
        let mut ou = Ou {
            t_relax,
            b,
            dim: 4000,
            shared,
        };
        let truth = exact(&ou, y0, t_end, base, 4 + 6);
        for scheme in SCHEMES {
            let err: Vec<f64> = levels
                .iter()
                .map(|&l| rms_difference(&solve(scheme, &mut ou, y0, t_end, base, l), &truth))
                .collect();
            let slope = (err[0] / err[3]).ln() / 8f64.ln();
            assert!(
                (slope - 1.0).abs() < 0.12,
                "{} (shared noise {shared}): strong errors {err:?}, order {slope}",
                scheme.name()
            );
            // Not the weak error in disguise: at dt/T = 1/16 the pathwise error is far
            // above the reference's own (O(h) with h = dt / 64).
            assert!(err[3] > 1e-3, "{}: {err:?}", scheme.name());
        }
    }
}
