//! The eddy-viscosity (Boussinesq) model as the zero-noise limit: its state is k alone,
//! evolved by `dk/dt = nu_T S^2 - eps` through the same integrator with no diffusion
//! (with the eps equation, the state is `(k, eps)`: the standard k-eps model,
//! `deps/dt = (eps/k)(Ceps1 nu_T S^2 - Ceps2 eps)`); the Reynolds stress is
//! `-nu_T (grad U + grad U^T) + (2/3) k I`.

use super::point::{PointClosure, PointFields, PointTerm};
use super::M3;
use crate::choice::NuTSource;
use crate::sde::{LinearPart, SdeSystem};

#[derive(Clone, Debug)]
pub struct EddyViscosity {
    pub c_mu: f64,
    pub nu_t: NuTSource,
    pub mixing_length: f64,
    pub omega: f64,
    pub grad_u: M3,
    /// `(Ceps1, Ceps2)`: eps is a state variable with its model equation.
    pub eps_equation: Option<(f64, f64)>,
}

impl EddyViscosity {
    /// `sqrt(2 S_ij S_ij)`.
    pub fn strain(&self) -> f64 {
        super::point::strain_magnitude(&self.grad_u)
    }

    /// eps of state `y`: its own component, or `omega k`.
    pub fn eps(&self, y: &[f64]) -> f64 {
        if self.eps_equation.is_some() {
            y[1]
        } else {
            self.omega * y[0]
        }
    }

    /// `nu_T` at k and eps: the closure's per-point term ([`PointClosure`]) at this
    /// member's own mean fields, as a particle's would be.
    pub fn nu_t(&self, k: f64, eps: f64) -> f64 {
        self.evaluate(&PointFields {
            grad_u: self.grad_u,
            k,
            eps,
            omega: eps / k,
            reynolds_stress: None,
            wall_distance: f64::INFINITY,
        })
        .nu_t
    }

    /// Boussinesq Reynolds stress at k and eps.
    pub fn reynolds_stress(&self, k: f64, eps: f64) -> M3 {
        let nt = self.nu_t(k, eps);
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = -nt * (self.grad_u[i][j] + self.grad_u[j][i])
                    + if i == j { 2.0 / 3.0 * k } else { 0.0 };
            }
        }
        r
    }
}

impl PointClosure for EddyViscosity {
    /// The zero-noise closure: no drift matrix, no noise, `nu_T = C_mu k^2 / eps` or
    /// `L^2 sqrt(2 S_ij S_ij)` with the scene's mixing length.
    fn evaluate(&self, f: &PointFields) -> PointTerm {
        let nu_t = match self.nu_t {
            NuTSource::KEpsilon => self.c_mu * f.k * f.k / f.eps,
            NuTSource::MixingLength => {
                self.mixing_length * self.mixing_length * super::point::strain_magnitude(&f.grad_u)
            }
        };
        PointTerm {
            drift_matrix: [[0.0; 3]; 3],
            g: [[0.0; 3]; 3],
            c0: 0.0,
            noise_variance: 0.0,
            nu_t,
        }
    }
}

impl SdeSystem for EddyViscosity {
    fn dim(&self) -> usize {
        if self.eps_equation.is_some() {
            2
        } else {
            1
        }
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        let (k, eps) = (y[0], self.eps(y));
        let s = self.strain();
        let p = self.nu_t(k, eps) * s * s;
        a[0] = p - eps;
        if let Some((c1, c2)) = self.eps_equation {
            a[1] = eps / k * (c1 * p - c2 * eps);
        }
    }
    /// With omega fixed the k equation is linear: `dk/dt = (C_mu S^2/omega - omega) k` for
    /// `nu_T = C_mu k^2/eps`, `dk/dt = -omega k + L^2 S^3` (a constant remainder) for a
    /// mixing length. The k-eps pair is not.
    fn linear_part(&mut self, _t: f64, _y: &[f64]) -> Option<LinearPart> {
        let s = self.strain();
        match (self.nu_t, self.eps_equation) {
            (NuTSource::KEpsilon, None) => Some(LinearPart::uniform(
                1,
                1,
                vec![self.c_mu * s * s / self.omega - self.omega],
            )),
            (NuTSource::MixingLength, None) => Some(LinearPart {
                has_remainder: true,
                ..LinearPart::uniform(1, 1, vec![-self.omega])
            }),
            _ => None,
        }
    }
}
