//! A closure as a per-point term: from the local mean fields at a particle (or an
//! ensemble member) it returns what the integrator needs, `(A, C0 eps, nu_T)`: the linear
//! drift matrix acting on the fluctuation, the noise variance rate and an eddy viscosity.
//! The Langevin variants give `(G - grad U, C0 eps, 0)` (eqs. 9, 12, 14); the
//! mixing-length model gives `(0, 0, L_m^2 sqrt(2 S_ij S_ij))` (eq. 6): the zero-noise
//! case of the same interface.

use super::{production, Closure, M3};

/// The local mean fields a closure may use.
#[derive(Clone, Copy, Debug, Default)]
pub struct PointFields {
    /// `grad_u[i][j] = d<u_i>/dx_j`.
    pub grad_u: M3,
    pub k: f64,
    pub eps: f64,
    /// The turbulence frequency `omega = eps / k`, as the point's model forms it (eq. 17:
    /// `sqrt(C_mu) S`).
    pub omega: f64,
    /// `<u'_i u'_j>` where the point carries one.
    pub reynolds_stress: Option<M3>,
    /// Distance to the nearer wall (infinite in homogeneous flow).
    pub wall_distance: f64,
}

/// What a closure returns at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointTerm {
    /// Drift matrix of the fluctuation, `du' = A u' dt + ...`.
    pub drift_matrix: M3,
    /// The G tensor in it (`A = G - grad U`; zero for closures without noise).
    pub g: M3,
    /// C0 used (0 for closures without noise).
    pub c0: f64,
    /// Noise variance rate `C0 eps`: `du' = ... + sqrt(C0 eps) dW`.
    pub noise_variance: f64,
    /// Eddy viscosity (m^2/s).
    pub nu_t: f64,
}

/// A turbulence closure evaluated point by point.
pub trait PointClosure: Send + Sync {
    fn evaluate(&self, f: &PointFields) -> PointTerm;
}

/// `sqrt(2 S_ij S_ij)` of a velocity gradient, `S = (grad U + grad U^T)/2`.
pub fn strain_magnitude(g: &M3) -> f64 {
    super::strain_rate(g).1
}

/// Prandtl's mixing length (eqs. 5-6): `L_m = kappa min(z, cap e)`,
/// `nu_T = L_m^2 sqrt(2 S_ij S_ij)`.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct MixingLength {
    pub kappa: f64,
    /// `cap e` (m): the largest mixing length divided by kappa.
    pub cap: f64,
}

impl MixingLength {
    pub fn length(&self, z: f64) -> f64 {
        self.kappa * z.min(self.cap)
    }
}

impl PointClosure for MixingLength {
    fn evaluate(&self, f: &PointFields) -> PointTerm {
        let l = self.length(f.wall_distance);
        PointTerm {
            drift_matrix: [[0.0; 3]; 3],
            g: [[0.0; 3]; 3],
            c0: 0.0,
            noise_variance: 0.0,
            nu_t: l * l * strain_magnitude(&f.grad_u),
        }
    }
}

impl PointClosure for Closure {
    /// `A = G - grad U` and `C0 eps` with C0 from the point's own stresses (eq. 14 when
    /// consistent): what a homogeneous member or a particle feeds its fluctuation.
    fn evaluate(&self, f: &PointFields) -> PointTerm {
        // Without a stress of its own the point is taken isotropic (no production).
        let r = f
            .reynolds_stress
            .unwrap_or_else(|| super::variant::isotropic(f.k));
        let p = production(&r, &f.grad_u);
        let p_over_eps = if f.eps > 0.0 { p / f.eps } else { 0.0 };
        let c0 = self.c0_for(&r, f.k.max(f64::MIN_POSITIVE), p_over_eps);
        let g = self.g(f.omega, &f.grad_u, c0, p_over_eps);
        PointTerm {
            drift_matrix: std::array::from_fn(|i| {
                std::array::from_fn(|j| g[i][j] - f.grad_u[i][j])
            }),
            g,
            c0,
            noise_variance: c0 * f.eps,
            nu_t: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixing_length_in_simple_shear_is_l_squared_s() {
        let ml = MixingLength {
            kappa: 0.41,
            cap: 0.01,
        };
        let s = 7.0;
        let f = PointFields {
            grad_u: [[0.0, s, 0.0], [0.0; 3], [0.0; 3]],
            wall_distance: 0.004,
            ..Default::default()
        };
        let t = ml.evaluate(&f);
        let l: f64 = 0.41 * 0.004;
        assert!((t.nu_t - l * l * s).abs() < 1e-18);
        assert_eq!((t.noise_variance, t.drift_matrix), (0.0, [[0.0; 3]; 3]));
        // Capped above 0.2 e.
        let far = ml.evaluate(&PointFields {
            wall_distance: 0.03,
            ..f
        });
        assert!((far.nu_t - (0.41f64 * 0.01).powi(2) * s).abs() < 1e-18);
    }
}
