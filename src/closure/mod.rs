//! Turbulence closures as (drift, diffusion) of the fluctuation `u'` (eqs. 9, 12, 14):
//! `du'_i = (G_ij - dU_i/dx_j) u'_j dt + sqrt(C0 eps) dW_i`.
//! The eddy-viscosity model is the zero-noise limit: drift only (see [`eddy`]).

pub mod eddy;
pub mod moments;
pub mod point;
pub mod wall;

use crate::config::{C0Spec, ModelSpec, Variant};

/// A 3 x 3 matrix, row-major `[i][j]`.
pub type M3 = [[f64; 3]; 3];

pub const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

pub fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

pub fn transpose(a: &M3) -> M3 {
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[j][i] = a[i][j];
        }
    }
    t
}

/// How C0 is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum C0Mode {
    Fixed(f64),
    /// Eq. 14: `C0 = (2/3)(C1 - 1 + C2 P/eps)`.
    Consistent,
}

/// A Langevin closure: the G tensor and C0.
#[derive(Clone, Debug)]
pub struct Closure {
    pub variant: Variant,
    pub c0: C0Mode,
    pub c1: f64,
    pub c2: f64,
    pub c_mu: f64,
    /// User G in units of omega (variant user-g).
    pub g_user: Option<M3>,
}

impl Closure {
    pub fn from_spec(m: &ModelSpec) -> Self {
        let c0 = match m.c0 {
            Some(C0Spec::Value(x)) => C0Mode::Fixed(x),
            Some(C0Spec::Word(_)) => C0Mode::Consistent,
            None => match m.variant {
                Variant::LrrIp => C0Mode::Consistent,
                _ => C0Mode::Fixed(2.1),
            },
        };
        Self {
            variant: m.variant,
            c0,
            c1: m.c1.unwrap_or(1.8),
            c2: m.c2.unwrap_or(0.6),
            c_mu: m.c_mu.unwrap_or(0.09),
            g_user: m.g,
        }
    }

    /// C0 at production-to-dissipation ratio `p_over_eps`: the number, or eq. 14
    /// (LRR-IP's consistent value). See [`Closure::c0_for`] for any G.
    pub fn c0(&self, p_over_eps: f64) -> f64 {
        match self.c0 {
            C0Mode::Fixed(x) => x,
            C0Mode::Consistent => 2.0 / 3.0 * (self.c1 - 1.0 + self.c2 * p_over_eps),
        }
    }

    /// C0 for stresses `r` with mean-field `k`: the number, or the value that closes the
    /// energy budget `dk/dt = P - eps`. The trace of the moment equations gives
    /// `C0 = -(2/3)(1 + tr(G R)/eps)`: eq. 14 for LRR-IP, and for a user G (`G = g omega`)
    /// `-(2/3)(1 + tr(g R)/k)`.
    pub fn c0_for(&self, r: &M3, k: f64, p_over_eps: f64) -> f64 {
        match (self.c0, self.variant, self.g_user) {
            (C0Mode::Consistent, Variant::UserG, Some(g)) => {
                let tr: f64 = (0..3)
                    .map(|i| (0..3).map(|j| g[i][j] * r[j][i]).sum::<f64>())
                    .sum();
                -2.0 / 3.0 * (1.0 + tr / k)
            }
            _ => self.c0(p_over_eps),
        }
    }

    /// The G tensor at turbulence frequency `omega = eps/k` and mean gradient `grad_u`
    /// (`grad_u[i][j] = dU_i/dx_j`), given C0 (used by SLM).
    pub fn g(&self, omega: f64, grad_u: &M3, c0: f64) -> M3 {
        let mut g = [[0.0; 3]; 3];
        match self.variant {
            Variant::Slm => {
                for i in 0..3 {
                    g[i][i] = -(0.5 + 0.75 * c0) * omega;
                }
            }
            Variant::LrrIp => {
                for i in 0..3 {
                    for j in 0..3 {
                        g[i][j] = self.c2 * grad_u[i][j];
                    }
                    g[i][i] -= 0.5 * self.c1 * omega;
                }
            }
            Variant::UserG => {
                let gu = self.g_user.expect("validated: user-g has model.g");
                for i in 0..3 {
                    for j in 0..3 {
                        g[i][j] = gu[i][j] * omega;
                    }
                }
            }
            Variant::Laminar | Variant::EddyViscosity => {}
        }
        g
    }

    /// The drift matrix of the fluctuation, `A = G - grad U`.
    pub fn drift_matrix(&self, omega: f64, grad_u: &M3, c0: f64) -> M3 {
        let g = self.g(omega, grad_u, c0);
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = g[i][j] - grad_u[i][j];
            }
        }
        a
    }
}

/// Production `P = -<u'_i u'_j> dU_i/dx_j` (half the trace of `P_ij`).
pub fn production(r: &M3, grad_u: &M3) -> f64 {
    let mut p = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            p -= r[i][j] * grad_u[i][j];
        }
    }
    p
}

/// Anisotropy `b_ij = <u'_i u'_j>/(2k) - delta_ij/3`.
pub fn anisotropy(r: &M3) -> M3 {
    let k = 0.5 * (r[0][0] + r[1][1] + r[2][2]);
    let mut b = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            b[i][j] = r[i][j] / (2.0 * k) - if i == j { 1.0 / 3.0 } else { 0.0 };
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slm_is_lrr_ip_with_rotta_constant_and_consistent_for_any_c0() {
        // SLM: C2 = 0, C1 = 1 + 3/2 C0 makes G identical and eq. 14 hold.
        let c0 = 2.1;
        let base = ModelSpec {
            card: None,
            name: None,
            description: None,
            variant: Variant::Slm,
            c0: Some(C0Spec::Value(c0)),
            c1: None,
            c2: None,
            c_mu: None,
            g: None,
            nu_t: None,
            mixing_length: None,
            kappa: None,
            mixing_length_cap: None,
            wall_function: None,
            ceps1: None,
            ceps2: None,
            k_from: None,
            mean: None,
            pressure: None,
            epsilon: None,
            c0_clip: None,
        };
        let slm = Closure::from_spec(&base);
        let lrr = Closure::from_spec(&ModelSpec {
            variant: Variant::LrrIp,
            c0: None,
            c1: Some(1.0 + 1.5 * c0),
            c2: Some(0.0),
            ..base
        });
        let gu = [[0.0, 1.0, 0.0], [0.0; 3], [0.0; 3]];
        assert_eq!(slm.g(0.7, &gu, c0), lrr.g(0.7, &gu, lrr.c0(0.3)));
        assert!((lrr.c0(0.3) - c0).abs() < 1e-14);
    }
}
