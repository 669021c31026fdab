//! The turbulent channel's wall treatment (section 2): the wall function (eq. 8, the
//! stress wall function or the reflection of particle PDF methods), its log law and the
//! pair viscosity.

pub use crate::choice::{PairViscosity, WallFunction};
use crate::closure::wall::{LogLaw, DELTA_PLUS};

/// The reflection of one particle's fluctuation at the plane `y_p` (Dreeben & Pope 1997):
/// `v_in` the wall-normal fluctuation towards the wall (in the wall's inward frame, so
/// negative), returns `(u' + alpha v_in, -v_in)` with `alpha = 2 u*^2 / <v'^2>_p`. For a
/// joint Gaussian `(u', v')` with stress `<u'v'> = -u*^2`, the outgoing particles carry
/// the same Gaussian (a test reflects samples and compares the moments), and the flux of
/// streamwise momentum into the wall is `u*^2`.
pub fn reflect(u: f64, v_in: f64, alpha: f64) -> (f64, f64) {
    (u + alpha * v_in, -v_in)
}

impl PairViscosity {
    #[inline]
    pub fn mean(self, a: f64, b: f64) -> f64 {
        match self {
            PairViscosity::Arithmetic => 0.5 * (a + b),
            PairViscosity::Logarithmic => {
                let r = b / a;
                if (r - 1.0).abs() < 1e-6 {
                    // Series of (r - 1)/ln r about r = 1.
                    let x = r - 1.0;
                    a * (1.0 + x / 2.0 - x * x / 12.0)
                } else {
                    (b - a) / r.ln()
                }
            }
        }
    }
}

/// The channel's wall treatment: how the walls pass the shear stress to the fluid (the
/// wall function, its log law, and how a pair's viscosity is formed). The closure the
/// particles carry is [`super::closure::ParticleClosure`].
#[derive(Clone, Debug)]
pub struct WallModel {
    pub wall_function: WallFunction,
    pub law: LogLaw,
    pub pair_viscosity: PairViscosity,
}

impl WallModel {
    /// The paper's boundary particle for friction velocity `u_star`: its speed along the
    /// flow and its eddy viscosity (eq. 8).
    pub fn paper_boundary(&self, u_star: f64, nu: f64) -> (f64, f64) {
        let delta_nu_t = self.law.kappa * DELTA_PLUS * nu;
        (u_star * self.law.u_plus(DELTA_PLUS), delta_nu_t)
    }

    /// The log-law gradient `u*/(kappa z)` at distance `z` (a simple shear).
    pub fn log_law_gradient(&self, u_star: f64, z: f64) -> f64 {
        u_star / (self.law.kappa * z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_keeps_the_log_layer_gaussian_and_removes_u_star_squared() {
        // (u', v') Gaussian with <u'u'> = a, <v'v'> = b, <u'v'> = -us2. The particles that
        // cross towards the wall have v' < 0; after reflection (u' + alpha v', -v') those
        // leaving must carry the same joint distribution as the ones that would leave
        // (v' > 0) in the undisturbed flow. Compare the moments of the half-spaces.
        use rand::{RngExt, SeedableRng};
        let (a, b, us2): (f64, f64, f64) = (4.0, 1.2, 1.0);
        let alpha = 2.0 * us2 / b;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let n = 400_000;
        let (mut out, mut want) = ([0.0f64; 4], [0.0f64; 4]);
        let mut flux = 0.0;
        for _ in 0..n {
            let (x, y): (f64, f64) = (
                rng.sample(rand_distr::StandardNormal),
                rng.sample(rand_distr::StandardNormal),
            );
            // Components with the covariance [[b, -us2], [-us2, a]] of (v', u').
            let v = b.sqrt() * x;
            let u = -us2 / b * v + (a - us2 * us2 / b).sqrt() * y;
            // Weight by |v| (the crossing rate of a flux through the plane).
            if v < 0.0 {
                let (u2, v2) = reflect(u, v, alpha);
                let w = -v;
                out[0] += w * u2;
                out[1] += w * u2 * u2;
                out[2] += w * u2 * v2;
                out[3] += w * v2 * v2;
                // Streamwise momentum removed per unit time: the flux of u through the
                // plane, in minus out.
                flux += w * (u - u2);
            } else {
                let w = v;
                want[0] += w * u;
                want[1] += w * u * u;
                want[2] += w * u * v;
                want[3] += w * v * v;
            }
        }
        let norm = |m: [f64; 4]| m.map(|v| v / n as f64);
        let (o, w) = (norm(out), norm(want));
        for k in 0..4 {
            // Sampling error of these weighted moments is about 1 % at this n.
            assert!(
                (o[k] - w[k]).abs() < 0.02 * w[1].abs().max(1.0),
                "moment {k}: {} against {}",
                o[k],
                w[k]
            );
        }
        // Flux: <|v| alpha |v|> over v < 0 per particle = alpha <v'^2>/2 = u*^2.
        let f = flux / n as f64;
        assert!((f - us2).abs() < 0.01 * us2, "flux {f}");
    }

    #[test]
    fn logarithmic_mean_is_exact_for_the_log_layer() {
        // nu = kappa u* z, U = (u*/kappa) ln z: the pair flux nu_ab (U_b - U_a)/(z_b - z_a)
        // equals u*^2 for any two heights.
        let (k, us) = (0.41, 0.05);
        for &(za, zb) in &[(0.5, 1.5), (0.5, 2.5), (1.5, 2.5), (1.0, 1.0 + 1e-9)] {
            let m = PairViscosity::Logarithmic.mean(k * us * za, k * us * zb);
            let du = us / k * (zb / za).ln();
            let flux = m * du / (zb - za);
            assert!((flux - us * us).abs() < 1e-9 * us * us, "{za} {zb}: {flux}");
        }
        // The arithmetic mean overstates the first pair's flux ln 3 = 1.0986 times.
        let a = PairViscosity::Arithmetic.mean(0.5, 1.5);
        let l = PairViscosity::Logarithmic.mean(0.5, 1.5);
        assert!((a / l - 3f64.ln()).abs() < 1e-12);
    }
}
