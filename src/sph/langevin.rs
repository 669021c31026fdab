//! The Generalized Langevin Model on SPH particles (eqs. 9, 12, 14, 15, 17; the paper's
//! second attempt): each fluid particle carries its full velocity (in 2-D plus the
//! out-of-plane fluctuation `w'`), the SPH drift gives the pressure force of the
//! kernel-averaged `<p>` and the body force, and the closure gives the fluctuation's
//! drift `G (u - <u>)` and the noise `sqrt(C0 eps) dW` (the O step of kick–drift–kick).
//!
//! The mean fields at a particle come from a mean operator (`model.mean`): eq. 16 over the
//! member's own neighbours, or a slab profile across all members handed in by the runner
//! ([`SlabMean`]). k and eps come from the mixing length (eq. 17, docs/theory.md) or k
//! from the particles' own Reynolds stress.

use crate::closure::point::{strain_magnitude, MixingLength};
use crate::closure::{production, Closure, M3};
use crate::config::{KFrom, MeanKind};

/// The GLM acting on SPH particles.
#[derive(Clone, Debug)]
pub struct LangevinModel {
    pub closure: Closure,
    /// `L_m = kappa min(z, cap e)` of eq. 17.
    pub mixing: MixingLength,
    pub k_from: KFrom,
    pub mean: MeanKind,
    /// Distance `y_p` of the reflection plane from each wall (m): a quarter of the
    /// particle spacing, below the first fluid layer (at half a spacing).
    pub reflect_at: f64,
}

/// The closure's coefficients at one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coefficients {
    pub k: f64,
    pub eps: f64,
    pub c0: f64,
    /// The G tensor (eq. 12): the drift of `u - <u>`.
    pub g: M3,
}

impl LangevinModel {
    /// `(k, eps, C0, G)` at a particle with mean gradient `grad` (`[i][j] = d<u_i>/dx_j`),
    /// wall distance `z` and Reynolds stress `stress` (what the mean operator gives).
    /// Eq. 17: `nu_T = L_m^2 S`, `eps = nu_T S^2`, `k = sqrt(nu_T eps / C_mu)`
    /// (`S = sqrt(2 S_ij S_ij)`), so `eps / k = sqrt(C_mu) S`; or k from the stress.
    /// C0 by eq. 14 with `P = -<u'_i u'_j> d<u_i>/dx_j`; `Err` when it is negative.
    pub fn coefficients(&self, grad: &M3, z: f64, stress: &M3) -> Result<Coefficients, String> {
        let s = strain_magnitude(grad);
        let l = self.mixing.length(z);
        let nu_t = l * l * s;
        let eps = nu_t * s * s;
        let c_mu = self.closure.c_mu;
        let (k, omega) = match self.k_from {
            KFrom::MixingLength => (l * l * s * s / c_mu.sqrt(), c_mu.sqrt() * s),
            KFrom::Particles => {
                let k = 0.5 * (stress[0][0] + stress[1][1] + stress[2][2]);
                (k, if k > 0.0 { eps / k } else { 0.0 })
            }
        };
        let p = production(stress, grad);
        let p_over_eps = if eps > 0.0 { p / eps } else { 0.0 };
        let c0 = self
            .closure
            .c0_for(stress, k.max(f64::MIN_POSITIVE), p_over_eps);
        if c0.is_nan() || c0 < 0.0 {
            return Err(format!(
                "C0 = {c0:.4} < 0 (eq. 14 with P/eps = {p_over_eps:.3}: the noise does not exist)"
            ));
        }
        Ok(Coefficients {
            k,
            eps,
            c0,
            g: self.closure.g(omega, grad, c0),
        })
    }

    /// The Reynolds stress of local equilibrium (`P = eps`) in a simple shear
    /// `dU/dy = dudy` with kinetic energy `k`, for initial fluctuations: LRR-IP's
    /// (docs/theory.md; SLM is LRR-IP with `C2 = 0`, `C1 = 1 + 3/2 C0`), isotropic for a
    /// user G.
    pub fn equilibrium_stress(&self, k: f64, dudy: f64) -> M3 {
        use crate::config::Variant;
        let c = &self.closure;
        let (c1, c2) = match c.variant {
            Variant::LrrIp => (c.c1, c.c2),
            Variant::Slm => (1.0 + 1.5 * c.c0(1.0), 0.0),
            _ => {
                return [
                    [2.0 / 3.0 * k, 0.0, 0.0],
                    [0.0, 2.0 / 3.0 * k, 0.0],
                    [0.0, 0.0, 2.0 / 3.0 * k],
                ]
            }
        };
        let r = (1.0 - c2) / c1;
        let vv = 2.0 / 3.0 * (1.0 - r) * k;
        let uu = (2.0 / 3.0 + 4.0 / 3.0 * r) * k;
        let uv = -dudy.signum() * (r * vv * k).sqrt();
        [[uu, uv, 0.0], [uv, vv, 0.0], [0.0, 0.0, vv]]
    }

    /// k of eq. 17 in a simple shear `dU/dy` at wall distance `z`.
    pub fn k_mixing_length(&self, dudy: f64, z: f64) -> f64 {
        let l = self.mixing.length(z);
        l * l * dudy * dudy / self.closure.c_mu.sqrt()
    }
}

/// Per fluid particle: the mean fields and the closure's coefficients of the last
/// evaluation (what the next O step uses).
#[derive(Clone, Debug, Default)]
pub struct LangevinFields {
    /// `<u>` (three components; `<w> = 0` in a 2-D scene).
    pub mean_u: Vec<[f64; 3]>,
    /// `grad <u>`, embedded in 3 x 3.
    pub grad: Vec<M3>,
    /// The Reynolds stress the mean operator gives at the particle.
    pub stress: Vec<M3>,
    pub coef: Vec<Coefficients>,
}

impl LangevinFields {
    pub fn new(n: usize) -> Self {
        Self {
            mean_u: vec![[0.0; 3]; n],
            grad: vec![[[0.0; 3]; 3]; n],
            stress: vec![[[0.0; 3]; 3]; n],
            coef: vec![Coefficients::default(); n],
        }
    }
}

/// A mean profile across the channel (bins of equal width from `y = 0`), from all
/// members: `U(y)`, `dU/dy` and the Reynolds stress, interpolated linearly between bin
/// centres (held constant beyond the outer centres).
#[derive(Clone, Debug, Default)]
pub struct SlabMean {
    pub bin_width: f64,
    pub u: Vec<f64>,
    pub dudy: Vec<f64>,
    pub stress: Vec<M3>,
}

impl SlabMean {
    /// `(U, dU/dy, R)` at height `y`.
    pub fn at(&self, y: f64) -> (f64, f64, M3) {
        let nb = self.u.len();
        let x = (y / self.bin_width - 0.5).clamp(0.0, (nb - 1) as f64);
        let i = (x.floor() as usize).min(nb.saturating_sub(2));
        let f = x - i as f64;
        let j = (i + 1).min(nb - 1);
        let lerp = |a: f64, b: f64| a + f * (b - a);
        let r = std::array::from_fn(|p| {
            std::array::from_fn(|q| lerp(self.stress[i][p][q], self.stress[j][p][q]))
        });
        (
            lerp(self.u[i], self.u[j]),
            lerp(self.dudy[i], self.dudy[j]),
            r,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::{C0Mode, I3};
    use crate::config::Variant;

    fn lrr() -> LangevinModel {
        LangevinModel {
            closure: Closure {
                variant: Variant::LrrIp,
                c0: C0Mode::Consistent,
                c1: 1.8,
                c2: 0.6,
                c_mu: 0.09,
                g_user: None,
            },
            mixing: MixingLength {
                kappa: 0.41,
                cap: 0.01,
            },
            k_from: KFrom::MixingLength,
            mean: MeanKind::Kernel,
            reflect_at: 0.0,
        }
    }

    #[test]
    fn eq_17_in_the_log_layer_gives_k_u_star_squared_over_sqrt_c_mu() {
        // dU/dy = u*/(kappa z): k = u*^2/sqrt(C_mu), eps = u*^3/(kappa z).
        let m = lrr();
        let (us, z) = (0.05, 0.003);
        let g = [[0.0, us / (0.41 * z), 0.0], [0.0; 3], [0.0; 3]];
        let k = m.k_mixing_length(g[0][1], z);
        let r = m.equilibrium_stress(k, g[0][1]);
        let c = m.coefficients(&g, z, &r).unwrap();
        assert!((c.k - us * us / 0.3).abs() < 1e-12 * c.k, "{}", c.k);
        assert!((c.eps - us.powi(3) / (0.41 * z)).abs() < 1e-12 * c.eps);
        // LRR-IP's equilibrium stress has <u'v'>/k = -0.339 (effective C_mu 0.115), so
        // with eq. 17's C_mu = 0.09 it gives P/eps = 0.339/0.3, and eq. 14 follows it.
        let p_over_eps = production(&r, &g) / c.eps;
        let uv_k = -((0.4f64 / 1.8) * 2.0 / 3.0 * (1.0 - 0.4 / 1.8)).sqrt();
        assert!((p_over_eps + uv_k / 0.3).abs() < 1e-9, "{p_over_eps}");
        assert!(
            (c.c0 - 2.0 / 3.0 * (0.8 + 0.6 * p_over_eps)).abs() < 1e-12,
            "{}",
            c.c0
        );
        // G = -(1/2) C1 (eps/k) I + C2 grad U, with eps/k = sqrt(C_mu) S.
        let omega = 0.3 * g[0][1];
        assert!((c.g[1][1] + 0.9 * omega).abs() < 1e-12 * omega);
        assert!((c.g[0][1] - 0.6 * g[0][1]).abs() < 1e-12 * g[0][1]);
    }

    #[test]
    fn negative_c0_is_refused() {
        let m = lrr();
        let g = [[0.0, 10.0, 0.0], [0.0; 3], [0.0; 3]];
        // A stress that makes P strongly negative.
        let mut r = I3;
        r[0][1] = 50.0;
        r[1][0] = 50.0;
        assert!(m.coefficients(&g, 0.003, &r).unwrap_err().contains("C0"));
    }

    #[test]
    fn slab_interpolates_between_bin_centres() {
        let s = SlabMean {
            bin_width: 1.0,
            u: vec![1.0, 3.0, 5.0],
            dudy: vec![2.0, 2.0, 2.0],
            stress: vec![I3; 3],
        };
        assert_eq!(s.at(1.0).0, 2.0);
        assert_eq!(s.at(0.1).0, 1.0);
        assert_eq!(s.at(2.9).0, 5.0);
    }
}
