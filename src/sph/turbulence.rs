//! The eddy-viscosity passes of the SPH drift (section 2): the friction velocity at the
//! near-wall particles, the velocity gradient (eq. 7), the per-particle eddy viscosity
//! from a [`PointClosure`] (eq. 6), and the wall function (eq. 8) in one of two forms.

use crate::closure::point::{MixingLength, PointClosure, PointFields};
use crate::closure::wall::{LogLaw, DELTA_PLUS};
use serde::{Deserialize, Serialize};

/// How the walls pass the shear stress to the fluid in a turbulent channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WallFunction {
    /// A stress wall function (after Ferrand et al. 2013): each near-wall fluid particle
    /// takes `u*` from the log law at its own distance and velocity; its pairs with the
    /// boundary particles carry the wall shear stress `u*^2` in place of their viscous
    /// force, and its eddy viscosity is the mixing length's with the log-law gradient
    /// `u*/(kappa z)`.
    #[default]
    Stress,
    /// The paper's eq. 8 read literally: boundary particles stand for the flow at
    /// `delta = 50 nu/u*` and carry the log-law velocity there and `nu_T = kappa u* delta`
    /// in the viscous term and in eq. 7; `u*` from the log law at the interacting fluid
    /// particle.
    Paper,
}

impl WallFunction {
    pub fn name(self) -> &'static str {
        match self {
            WallFunction::Stress => "stress",
            WallFunction::Paper => "paper",
        }
    }
}

/// How a pair's viscosity is formed from the two particles' total viscosities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PairViscosity {
    /// `(nu_a + nu_b)/2`, the paper's eq. 5.
    Arithmetic,
    /// `(nu_b - nu_a)/ln(nu_b/nu_a)`: the exact conductance of a constant stress through a
    /// linearly varying viscosity, as in the log layer (`nu_T = kappa u* z`), where the
    /// arithmetic mean overstates the flux between the first two layers by 10 %. The
    /// default: it brings the log-layer slope from 5.6 % to 4 % of the 1-D solution's.
    #[default]
    Logarithmic,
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

/// The eddy-viscosity model acting on SPH particles.
#[derive(Clone, Debug)]
pub struct EddyViscosityModel {
    pub closure: MixingLength,
    pub wall_function: WallFunction,
    pub law: LogLaw,
    pub pair_viscosity: PairViscosity,
}

impl EddyViscosityModel {
    /// Eddy viscosity at a particle from its velocity gradient (2-D or 3-D, embedded in
    /// 3 x 3) and its distance to the nearer wall.
    pub fn nu_t(&self, grad_u: [[f64; 3]; 3], wall_distance: f64) -> f64 {
        self.closure
            .evaluate(&PointFields {
                grad_u,
                wall_distance,
                ..Default::default()
            })
            .nu_t
    }

    /// Eddy viscosity with the log-law gradient `u*/(kappa z)` (a simple shear).
    pub fn nu_t_log_law(&self, u_star: f64, z: f64) -> f64 {
        let g = u_star / (self.law.kappa * z);
        self.nu_t([[0.0, g, 0.0], [0.0; 3], [0.0; 3]], z)
    }

    /// The paper's boundary particle for friction velocity `u_star`: its speed along the
    /// flow and its eddy viscosity (eq. 8).
    pub fn paper_boundary(&self, u_star: f64, nu: f64) -> (f64, f64) {
        let delta_nu_t = self.law.kappa * DELTA_PLUS * nu;
        (u_star * self.law.u_plus(DELTA_PLUS), delta_nu_t)
    }
}

/// Per-particle fields of the eddy-viscosity passes (fluid particles; 0 for walls).
#[derive(Clone, Debug, Default)]
pub struct TurbulenceFields {
    /// Eddy viscosity (m^2/s).
    pub nu_t: Vec<f64>,
    /// `d<u_x>/dy` the model used (the SPH gradient, or the log law at near-wall
    /// particles with the stress wall function).
    pub dudy: Vec<f64>,
    /// Friction velocity of near-wall particles (NaN elsewhere).
    pub u_star: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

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
