//! Exact moment equations of the Langevin model in homogeneous turbulence (NOTES.md):
//! `dR/dt = A R + R A^T + C0 eps I`, `A = G - grad U`; their stationary solution (a
//! Lyapunov equation, solved with faer); and the LRR-IP transport equation (eq. 13).

use super::{mat_mul, production, transpose, Closure, M3};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// How the mean fields follow the stresses.
#[derive(Clone, Copy, Debug)]
pub struct MeanField {
    /// `omega = eps / k`.
    pub omega: f64,
    /// `Some(k)`: k (and eps = omega k) frozen; `None`: k = tr R / 2.
    pub frozen_k: Option<f64>,
    pub grad_u: M3,
}

impl MeanField {
    pub fn k_eps(&self, r: &M3) -> (f64, f64) {
        let k = self.frozen_k.unwrap_or(0.5 * (r[0][0] + r[1][1] + r[2][2]));
        (k, self.omega * k)
    }
}

/// `dR/dt` of the Langevin model, and the C0 it used.
pub fn langevin_rhs(cl: &Closure, mf: &MeanField, r: &M3) -> (M3, f64) {
    let (_, eps) = mf.k_eps(r);
    let p = production(r, &mf.grad_u);
    let c0 = cl.c0(p / eps);
    let a = cl.drift_matrix(mf.omega, &mf.grad_u, c0);
    let ar = mat_mul(&a, r);
    let mut d = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            d[i][j] = ar[i][j] + ar[j][i] + if i == j { c0 * eps } else { 0.0 };
        }
    }
    (d, c0)
}

/// The LRR-IP transport equation (eq. 13):
/// `dR/dt = -C1 omega (R - 2/3 k I) - C2 (P_ij - 2/3 P I) + P_ij - 2/3 eps I`.
pub fn lrr_ip_rhs(c1: f64, c2: f64, mf: &MeanField, r: &M3) -> M3 {
    let (k, eps) = mf.k_eps(r);
    let rg = mat_mul(r, &transpose(&mf.grad_u));
    let p = production(r, &mf.grad_u);
    let mut d = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let pij = -(rg[i][j] + rg[j][i]);
            let del = if i == j { 1.0 } else { 0.0 };
            d[i][j] = -c1 * mf.omega * (r[i][j] - 2.0 / 3.0 * k * del)
                - c2 * (pij - 2.0 / 3.0 * p * del)
                + pij
                - 2.0 / 3.0 * eps * del;
        }
    }
    d
}

/// Classical RK4 of `dR/dt = f(R)` from `r0` over `[0, t]`, sampled at `times`.
pub fn integrate(f: impl Fn(&M3) -> M3, r0: M3, times: &[f64], dt_max: f64) -> Vec<M3> {
    let mut out = Vec::with_capacity(times.len());
    let (mut r, mut t) = (r0, 0.0f64);
    let axpy = |a: &M3, s: f64, b: &M3| {
        let mut c = *a;
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += s * b[i][j];
            }
        }
        c
    };
    for &tt in times {
        while tt - t > 1e-12 * tt.max(1.0) {
            let h = dt_max.min(tt - t);
            let k1 = f(&r);
            let k2 = f(&axpy(&r, 0.5 * h, &k1));
            let k3 = f(&axpy(&r, 0.5 * h, &k2));
            let k4 = f(&axpy(&r, h, &k3));
            for i in 0..3 {
                for j in 0..3 {
                    r[i][j] += h / 6.0 * (k1[i][j] + 2.0 * k2[i][j] + 2.0 * k3[i][j] + k4[i][j]);
                }
            }
            t += h;
        }
        out.push(r);
    }
    out
}

/// Stationary covariance: `A R + R A^T + Q = 0`, as the 9 x 9 system
/// `(I (x) A + A (x) I) vec R = -vec Q`, solved by LU (faer). `None` if singular.
pub fn lyapunov(a: &M3, q: &M3) -> Option<M3> {
    let m = Mat::<f64>::from_fn(9, 9, |row, col| {
        let (i, j) = (row / 3, row % 3);
        let (k, l) = (col / 3, col % 3);
        // (A R)_ij = A_ik R_kj (l == j); (R A^T)_ij = R_il A_jl (k == i)
        let mut v = 0.0;
        if l == j {
            v += a[i][k];
        }
        if k == i {
            v += a[j][l];
        }
        v
    });
    let b = Mat::<f64>::from_fn(9, 1, |row, _| -q[row / 3][row % 3]);
    let x = m.partial_piv_lu().solve(&b);
    let mut r = [[0.0; 3]; 3];
    for row in 0..9 {
        let v = x[(row, 0)];
        if !v.is_finite() {
            return None;
        }
        r[row / 3][row % 3] = v;
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::C0Mode;
    use crate::config::Variant;

    fn lrr(c0: C0Mode) -> Closure {
        Closure {
            variant: Variant::LrrIp,
            c0,
            c1: 1.8,
            c2: 0.6,
            c_mu: 0.09,
            g_user: None,
        }
    }

    #[test]
    fn lyapunov_of_isotropic_relaxation() {
        // A = -w I: R = Q / (2 w).
        let w = 1.7;
        let a = [[-w, 0.0, 0.0], [0.0, -w, 0.0], [0.0, 0.0, -w]];
        let q = [[2.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 3.0]];
        let r = lyapunov(&a, &q).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!((r[i][j] - q[i][j] / (2.0 * w)).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn consistent_c0_makes_the_langevin_moments_equal_lrr_ip() {
        let mf = MeanField {
            omega: 0.3,
            frozen_k: None,
            grad_u: [[0.0, 1.0, 0.0], [0.0; 3], [0.0; 3]],
        };
        let r = [[0.9, -0.3, 0.0], [-0.3, 0.5, 0.0], [0.0, 0.0, 0.55]];
        let (d, _) = langevin_rhs(&lrr(C0Mode::Consistent), &mf, &r);
        let e = lrr_ip_rhs(1.8, 0.6, &mf, &r);
        for i in 0..3 {
            for j in 0..3 {
                assert!((d[i][j] - e[i][j]).abs() < 1e-14, "{d:?} {e:?}");
            }
        }
        // With C0 fixed at 2.1 the trace differs from 2 (P - eps).
        let (d, _) = langevin_rhs(&lrr(C0Mode::Fixed(2.1)), &mf, &r);
        let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
        let p = production(&r, &mf.grad_u);
        let dk = 0.5 * (d[0][0] + d[1][1] + d[2][2]);
        assert!((dk - (p - mf.omega * k)).abs() > 0.01);
        // exactly (3/2 C0 + 1 - C1) eps - C2 P
        let eps = mf.omega * k;
        let want = (1.5 * 2.1 + 1.0 - 1.8) * eps - 0.6 * p;
        assert!((dk - (p - eps) - want).abs() < 1e-14);
    }

    #[test]
    fn lrr_ip_equilibrium_matches_the_closed_form() {
        // The closed form of NOTES.md (P = eps in simple shear, S/omega chosen so that
        // P/eps = 1) is a fixed point of eq. 13.
        let (c1, c2) = (1.8, 0.6);
        let a: f64 = (1.0 - c2) / c1;
        let vv = 2.0 / 3.0 * (1.0 - a);
        let uu = 2.0 / 3.0 + 4.0 / 3.0 * a;
        let uv: f64 = -(a * vv).sqrt();
        // P/eps = -uv/k * S/omega = 1 => S/omega = 1/|uv/k|.
        let s_over_w = 1.0 / uv.abs();
        let mf = MeanField {
            omega: 1.0,
            frozen_k: Some(1.0),
            grad_u: [[0.0, s_over_w, 0.0], [0.0; 3], [0.0; 3]],
        };
        let r = [[uu, uv, 0.0], [uv, vv, 0.0], [0.0, 0.0, vv]];
        let d = lrr_ip_rhs(c1, c2, &mf, &r);
        for row in d {
            for v in row {
                assert!(v.abs() < 1e-12, "{d:?}");
            }
        }
        assert!(
            (uu - 0.963).abs() < 1e-3 && (vv - 0.519).abs() < 1e-3 && (uv + 0.339).abs() < 1e-3
        );
    }
}
