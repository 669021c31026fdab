//! Exact moment equations of the Langevin model in homogeneous turbulence (docs/theory.md):
//! `dR/dt = A R + R A^T + C0 eps I`, `A = G - grad U`; their stationary solution (a
//! Lyapunov equation, solved with faer); and the LRR-IP transport equation (eq. 13).

use super::{mat_mul, production, transpose, Closure, M3};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// How the mean fields follow the stresses.
#[derive(Clone, Copy, Debug)]
pub struct MeanField {
    /// `omega = eps / k`: fixed, or the initial value with the eps equation.
    pub omega: f64,
    /// `Some(k)`: k (and eps = omega k) frozen; `None`: k = tr R / 2.
    pub frozen_k: Option<f64>,
    pub grad_u: M3,
    /// `Some((Ceps1, Ceps2))`: eps follows its model equation
    /// `deps/dt = (eps/k)(Ceps1 P - Ceps2 eps)` instead of `eps = omega k`.
    pub eps_equation: Option<(f64, f64)>,
}

impl MeanField {
    /// k from the stresses and eps with omega held fixed.
    pub fn k_eps(&self, r: &M3) -> (f64, f64) {
        let k = self.frozen_k.unwrap_or(0.5 * (r[0][0] + r[1][1] + r[2][2]));
        (k, self.omega * k)
    }

    /// The decay rate `lambda` of `deps/dt = -lambda eps`: `(Ceps2 eps - Ceps1 P)/k`
    /// (0 without the eps equation).
    pub fn eps_decay_rate(&self, k: f64, eps: f64, p: f64) -> f64 {
        self.eps_equation
            .map_or(0.0, |(c1, c2)| (c2 * eps - c1 * p) / k)
    }
}

/// `dR/dt` of the Langevin model at dissipation `eps` (`omega = eps/k`), and the C0 it used.
pub fn langevin_rhs_at(cl: &Closure, mf: &MeanField, r: &M3, eps: f64) -> (M3, f64) {
    let (k, _) = mf.k_eps(r);
    let p = production(r, &mf.grad_u);
    let c0 = cl.c0_for(r, k, p / eps);
    let a = cl.drift_matrix(eps / k, &mf.grad_u, c0, p / eps);
    let ar = mat_mul(&a, r);
    let mut d = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            d[i][j] = ar[i][j] + ar[j][i] + if i == j { c0 * eps } else { 0.0 };
        }
    }
    (d, c0)
}

/// `dR/dt` of the Langevin model with omega fixed, and the C0 it used.
pub fn langevin_rhs(cl: &Closure, mf: &MeanField, r: &M3) -> (M3, f64) {
    langevin_rhs_at(cl, mf, r, mf.k_eps(r).1)
}

/// The LRR-IP transport equation (eq. 13) at dissipation `eps`:
/// `dR/dt = -C1 omega (R - 2/3 k I) - C2 (P_ij - 2/3 P I) + P_ij - 2/3 eps I`.
pub fn lrr_ip_rhs_at(c1: f64, c2: f64, mf: &MeanField, r: &M3, eps: f64) -> M3 {
    let (k, _) = mf.k_eps(r);
    let omega = eps / k;
    let rg = mat_mul(r, &transpose(&mf.grad_u));
    let p = production(r, &mf.grad_u);
    let mut d = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let pij = -(rg[i][j] + rg[j][i]);
            let del = if i == j { 1.0 } else { 0.0 };
            d[i][j] = -c1 * omega * (r[i][j] - 2.0 / 3.0 * k * del)
                - c2 * (pij - 2.0 / 3.0 * p * del)
                + pij
                - 2.0 / 3.0 * eps * del;
        }
    }
    d
}

/// Eq. 13 with omega fixed.
pub fn lrr_ip_rhs(c1: f64, c2: f64, mf: &MeanField, r: &M3) -> M3 {
    lrr_ip_rhs_at(c1, c2, mf, r, mf.k_eps(r).1)
}

/// The mean-field state of a homogeneous scene: the stresses and eps.
pub type Moments = (M3, f64);

/// Moments `(R, eps)` at `times` from `(r0, omega k0)`: `dR/dt = stress_rhs(R, eps)`, and
/// eps from its model equation or `omega k`. Classical RK4 on the pair.
pub fn integrate_moments(
    mf: &MeanField,
    stress_rhs: impl Fn(&M3, f64) -> M3,
    r0: M3,
    times: &[f64],
    dt_max: f64,
) -> Vec<Moments> {
    let eps_of = |r: &M3, e: f64| {
        if mf.eps_equation.is_some() {
            e
        } else {
            mf.k_eps(r).1
        }
    };
    let f = |y: &Moments| -> Moments {
        let eps = eps_of(&y.0, y.1);
        let (k, _) = mf.k_eps(&y.0);
        let p = production(&y.0, &mf.grad_u);
        (stress_rhs(&y.0, eps), -mf.eps_decay_rate(k, eps, p) * eps)
    };
    let axpy = |a: &Moments, s: f64, b: &Moments| -> Moments {
        let mut c = *a;
        for i in 0..3 {
            for j in 0..3 {
                c.0[i][j] += s * b.0[i][j];
            }
        }
        c.1 += s * b.1;
        c
    };
    let mut out = Vec::with_capacity(times.len());
    let mut y: Moments = (r0, mf.k_eps(&r0).1);
    let mut t = 0.0f64;
    for &tt in times {
        while tt - t > 1e-12 * tt.max(1.0) {
            let h = dt_max.min(tt - t);
            let k1 = f(&y);
            let k2 = f(&axpy(&y, 0.5 * h, &k1));
            let k3 = f(&axpy(&y, 0.5 * h, &k2));
            let k4 = f(&axpy(&y, h, &k3));
            let sum = axpy(&axpy(&axpy(&k1, 2.0, &k2), 2.0, &k3), 1.0, &k4);
            y = axpy(&y, h / 6.0, &sum);
            t += h;
        }
        out.push((y.0, eps_of(&y.0, y.1)));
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

/// The stationary covariance of the frozen scene (Lyapunov equation) and its C0.
///
/// With a consistent C0 (LRR-IP, or a user G) the drift matrix does not depend on C0, so
/// the Lyapunov solution is linear in it, `R = C0 R_1`, and the consistent value
/// `C0 = f(R)` (affine in R) solves `C0 = f(0) + (f(R_1) - f(0)) C0` exactly. A G that
/// reads the stress (through `P/eps`) is that solve at a given `P/eps`, iterated to the
/// fixed point `P/eps = P(R)/eps`.
pub fn stationary(closure: &Closure, mf: &MeanField, k: f64) -> Result<(M3, f64), String> {
    let eps = mf.omega * k;
    if !closure.variant.langevin().is_some_and(|v| v.reads_stress()) {
        return stationary_at(closure, mf, k, 0.0);
    }
    let mut x = 1.0;
    for _ in 0..500 {
        let (r, c0) = stationary_at(closure, mf, k, x)?;
        let next = production(&r, &mf.grad_u) / eps;
        if (next - x).abs() <= 1e-13 * x.abs().max(1.0) {
            return Ok((r, c0));
        }
        x = 0.5 * (x + next);
    }
    Err(format!(
        "the stationary P/eps of this G has no fixed point at S/omega = {:.3} (500 iterations)",
        mf.grad_u[0][1] / mf.omega
    ))
}

/// [`stationary`] with G at `P/eps = p_over_eps`.
fn stationary_at(
    closure: &Closure,
    mf: &MeanField,
    k: f64,
    p_over_eps: f64,
) -> Result<(M3, f64), String> {
    let eps = mf.omega * k;
    let solve = |c0: f64| -> Result<M3, String> {
        let a = closure.drift_matrix(mf.omega, &mf.grad_u, c0, p_over_eps);
        let q = [
            [c0 * eps, 0.0, 0.0],
            [0.0, c0 * eps, 0.0],
            [0.0, 0.0, c0 * eps],
        ];
        lyapunov(&a, &q).ok_or_else(|| "the frozen drift has no stationary state".to_string())
    };
    let c0 = match closure.c0 {
        super::C0Mode::Fixed(x) => x,
        super::C0Mode::Consistent => {
            let f = |r: &M3| closure.c0_for(r, k, production(r, &mf.grad_u) / eps);
            let f0 = f(&[[0.0; 3]; 3]);
            let slope = f(&solve(1.0)?) - f0;
            if slope >= 1.0 {
                return Err(format!(
                    "the consistent C0 has no stationary value at S/omega = {:.3}: the production it \
                     feeds grows faster than it (slope {slope:.3} >= 1); lower scene.shear_rate \
                     or give model.c0 a number",
                    mf.grad_u[0][1] / mf.omega
                ));
            }
            f0 / (1.0 - slope)
        }
    };
    Ok((solve(c0)?, c0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::C0Mode;
    use crate::closure::Variant;

    fn lrr(c0: C0Mode) -> Closure {
        Closure {
            variant: Variant::from_name("lrr-ip").unwrap(),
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
            eps_equation: None,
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
        // The closed form of docs/theory.md (P = eps in simple shear, S/omega chosen so that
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
            eps_equation: None,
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
