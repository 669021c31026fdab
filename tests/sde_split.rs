//! The kick–drift–kick splitting against theory on the (Langevin) harmonic oscillator
//! `dx = v dt`, `dv = -omega^2 x dt - gamma v dt + sqrt(2 gamma kT) dW`:
//! - without noise, with a velocity-dependent force (damping), second order: the error at
//!   a fixed time falls by 4 when dt halves;
//! - with the exact Ornstein–Uhlenbeck step in the middle (BAOAB), the stationary position
//!   variance is `kT / omega^2` exactly at any stable step (Leimkuhler & Matthews 2013),
//!   and the velocity variance is the splitting's own, from the discrete Lyapunov equation
//!   `S = M S M^T + N N^T` of its linear map; bounds are 4 standard errors of the sample.

mod common;
use common::mean_var;
use langevin_sph::sde::{Brownian, Integrator, Scheme, SdeSystem, Split, StepError};

/// `n` independent oscillators: positions `[0, n)`, velocities `[n, 2n)`. Without noise
/// the damping is part of the force; with noise it is the O step's.
struct Oscillator {
    n: usize,
    omega: f64,
    gamma: f64,
    kt: f64,
}

impl SdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2 * self.n
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        let n = self.n;
        let damping = if self.kt > 0.0 { 0.0 } else { self.gamma };
        for i in 0..n {
            a[i] = y[n + i];
            a[n + i] = -self.omega * self.omega * y[i] - damping * y[n + i];
        }
    }
    fn has_diffusion(&self) -> bool {
        self.kt > 0.0
    }
    fn split(&self) -> Option<Split> {
        Some(Split {
            positions: 0..self.n,
            velocities: self.n..2 * self.n,
        })
    }
    fn noise_dim(&self) -> usize {
        self.n
    }
    fn ornstein_uhlenbeck(
        &mut self,
        _t: f64,
        dt: f64,
        y: &mut [f64],
        xi: &[f64],
    ) -> Result<(), StepError> {
        let c = (-self.gamma * dt).exp();
        let s = (self.kt * (1.0 - c * c)).sqrt();
        for (v, xi) in y[self.n..].iter_mut().zip(xi) {
            *v = c * *v + s * xi;
        }
        Ok(())
    }
}

fn run(sys: &mut Oscillator, scheme: Scheme, y: &mut [f64], dt: f64, steps: usize, seed: u64) {
    let mut rng = Brownian::new(seed, 0);
    let mut integ = Integrator::new(scheme, y.len());
    for k in 0..steps {
        integ
            .step(sys, k as f64 * dt, dt, y, Some(&mut rng))
            .unwrap();
    }
}

#[test]
fn damped_oscillator_is_second_order() {
    // x'' = -x - 0.5 x', x(0) = 1, v(0) = 0: x(t) = e^{-t/4} (cos wt + sin(wt) / (4w)).
    let w = (1.0f64 - 1.0 / 16.0).sqrt();
    let exact = |t: f64| (-t / 4.0).exp() * ((w * t).cos() + (w * t).sin() / (4.0 * w));
    let error = |dt: f64| {
        let mut sys = Oscillator {
            n: 1,
            omega: 1.0,
            gamma: 0.5,
            kt: 0.0,
        };
        let mut y = vec![1.0, 0.0];
        run(
            &mut sys,
            Scheme::KickDriftKick,
            &mut y,
            dt,
            (4.0 / dt) as usize,
            0,
        );
        (y[0] - exact(4.0)).abs()
    };
    let e: Vec<f64> = [0.1, 0.05, 0.025].into_iter().map(error).collect();
    for k in 0..2 {
        let ratio = e[k] / e[k + 1];
        assert!((3.6..4.4).contains(&ratio), "errors {e:?}: ratio {ratio}");
    }
}

/// The stationary covariance of the BAOAB map for one oscillator at step `dt`.
fn lyapunov(omega: f64, gamma: f64, kt: f64, dt: f64) -> [[f64; 2]; 2] {
    let (h, c) = (0.5 * dt, (-gamma * dt).exp());
    let s = (kt * (1.0 - c * c)).sqrt();
    // One step from (x, v) with normal xi, as in sde::split.
    let step = |x: f64, v: f64, xi: f64| {
        let vh = v - h * omega * omega * x;
        let vo = c * vh + s * xi;
        let x1 = x + dt * 0.5 * (vh + vo);
        [x1, vo - h * omega * omega * x1]
    };
    let (m0, m1, nn) = (
        step(1.0, 0.0, 0.0),
        step(0.0, 1.0, 0.0),
        step(0.0, 0.0, 1.0),
    );
    let m = [[m0[0], m1[0]], [m0[1], m1[1]]];
    let mut sig = [[0.0; 2]; 2];
    for _ in 0..20_000 {
        let mut next = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                next[i][j] = nn[i] * nn[j];
                for k in 0..2 {
                    for l in 0..2 {
                        next[i][j] += m[i][k] * sig[k][l] * m[j][l];
                    }
                }
            }
        }
        sig = next;
    }
    sig
}

#[test]
fn baoab_samples_the_exact_position_variance_at_a_large_step() {
    let (omega, gamma, kt, n) = (1.0, 1.0, 1.0, 40_000);
    for dt in [0.5, 1.0, 1.5] {
        let mut sys = Oscillator {
            n,
            omega,
            gamma,
            kt,
        };
        let mut y = vec![0.0; 2 * n];
        run(
            &mut sys,
            Scheme::KickDriftKick,
            &mut y,
            dt,
            (40.0 / dt) as usize,
            11,
        );
        let (vx, vv) = (mean_var(&y[..n]).1, mean_var(&y[n..]).1);
        let se = |v: f64| v * (2.0 / (n as f64 - 1.0)).sqrt();
        let sig = lyapunov(omega, gamma, kt, dt);
        // Exact in position, whatever dt: the Lyapunov solution says so too.
        assert!((sig[0][0] - kt / (omega * omega)).abs() < 1e-9, "{sig:?}");
        assert!((vx - kt).abs() < 4.0 * se(kt), "dt = {dt}: <x^2> = {vx}");
        assert!(
            (vv - sig[1][1]).abs() < 4.0 * se(sig[1][1]),
            "dt = {dt}: <v^2> = {vv} against {}",
            sig[1][1]
        );
        // The velocity bias is real at these steps: the test could fail on kT.
        if dt >= 1.0 {
            assert!((sig[1][1] - kt).abs() > 10.0 * se(kt), "{sig:?}");
        }
    }
}

#[test]
fn kick_drift_kick_refuses_a_system_without_positions() {
    let mut sys = common::Ou {
        t_relax: 1.0,
        b: 0.0,
        dim: 4,
        shared: false,
    };
    let mut y = vec![1.0; 4];
    let mut integ = Integrator::new(Scheme::KickDriftKick, 4);
    let err = integ.step(&mut sys, 0.0, 0.1, &mut y, None).unwrap_err();
    assert!(err.message.contains("needs a particle system"), "{err}");
}
