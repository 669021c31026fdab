//! The eddy-viscosity (Boussinesq) model as the zero-noise limit: its state is k alone,
//! evolved by `dk/dt = nu_T S^2 - eps` through the same integrator with no diffusion;
//! the Reynolds stress is `-nu_T (grad U + grad U^T) + (2/3) k I`.

use super::M3;
use crate::config::NuTSource;
use crate::sde::{LinearPart, SdeSystem};

#[derive(Clone, Debug)]
pub struct EddyViscosity {
    pub c_mu: f64,
    pub nu_t: NuTSource,
    pub mixing_length: f64,
    pub omega: f64,
    pub grad_u: M3,
}

impl EddyViscosity {
    /// `sqrt(2 S_ij S_ij)`.
    pub fn strain(&self) -> f64 {
        let mut ss = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let s = 0.5 * (self.grad_u[i][j] + self.grad_u[j][i]);
                ss += s * s;
            }
        }
        (2.0 * ss).sqrt()
    }

    pub fn nu_t(&self, k: f64) -> f64 {
        match self.nu_t {
            NuTSource::KEpsilon => self.c_mu * k / self.omega,
            NuTSource::MixingLength => self.mixing_length * self.mixing_length * self.strain(),
        }
    }

    /// Boussinesq Reynolds stress at k.
    pub fn reynolds_stress(&self, k: f64) -> M3 {
        let nt = self.nu_t(k);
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

impl SdeSystem for EddyViscosity {
    fn dim(&self) -> usize {
        1
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        let k = y[0];
        let s = self.strain();
        a[0] = self.nu_t(k) * s * s - self.omega * k;
    }
    fn linear_part(&mut self, _t: f64, _y: &[f64]) -> Option<LinearPart> {
        match self.nu_t {
            NuTSource::KEpsilon => {
                let s = self.strain();
                Some(LinearPart {
                    k: 1,
                    a: vec![self.c_mu * s * s / self.omega - self.omega],
                    has_remainder: false,
                    shared_noise: None,
                })
            }
            NuTSource::MixingLength => None,
        }
    }
}
