//! Turbulence closures as (drift, diffusion) of the fluctuation `u'` (eqs. 9, 12, 14):
//! `du'_i = (G_ij - dU_i/dx_j) u'_j dt + sqrt(C0 eps) dW_i`.
//! The eddy-viscosity model is the zero-noise limit: drift only (see [`eddy`]).

pub mod eddy;
pub mod frequency;
pub mod moments;
pub mod point;
pub mod variant;
pub mod wall;

pub use variant::Variant;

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

/// Strain rate `S_ij = (g_ij + g_ji)/2` of a square gradient, and `sqrt(2 S_ij S_ij)`.
pub fn strain_rate<const D: usize>(g: &[[f64; D]; D]) -> ([[f64; D]; D], f64) {
    let mut s = [[0.0; D]; D];
    let mut ss = 0.0;
    for i in 0..D {
        for j in 0..D {
            s[i][j] = 0.5 * (g[i][j] + g[j][i]);
            ss += s[i][j] * s[i][j];
        }
    }
    (s, (2.0 * ss).sqrt())
}

/// How C0 is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum C0Mode {
    Fixed(f64),
    /// The value that closes the energy budget: eq. 14 for LRR-IP, each variant's own
    /// ([`variant::GModel::consistent_c0`]).
    Consistent,
}

/// A Langevin closure: the G tensor of its variant ([`variant`]) and C0.
#[derive(Clone, Debug)]
pub struct Closure {
    pub variant: Variant,
    pub c0: C0Mode,
    pub c1: f64,
    pub c2: f64,
    pub c_mu: f64,
    /// User G in units of omega (a variant that [`variant::GModel::takes_g`]).
    pub g_user: Option<M3>,
}

impl Closure {
    /// The closure of `variant` with the constants a card gives, each default the
    /// variant's own (C1 1.8, C2 0.6, C0 2.1, C_mu 0.09 where a variant has none).
    pub fn with_defaults(
        variant: Variant,
        c0: Option<C0Mode>,
        c1: Option<f64>,
        c2: Option<f64>,
        c_mu: Option<f64>,
        g_user: Option<M3>,
    ) -> Self {
        let v = variant.langevin();
        Self {
            variant,
            c0: c0.unwrap_or_else(|| v.map_or(C0Mode::Fixed(2.1), |v| v.default_c0())),
            c1: c1.unwrap_or(v.map_or(1.8, |v| v.default_c1())),
            c2: c2.unwrap_or(v.map_or(0.6, |v| v.default_c2())),
            c_mu: c_mu.unwrap_or(0.09),
            g_user,
        }
    }

    /// The closure of G variant `v` with these constants (tests, references).
    pub fn of(v: &'static dyn variant::GModel, c0: C0Mode, c1: f64, c2: f64) -> Self {
        Self {
            variant: Variant::Langevin(v),
            c0,
            c1,
            c2,
            c_mu: 0.09,
            g_user: None,
        }
    }

    /// C0 for stresses `r` with mean-field `k` at production-to-dissipation ratio
    /// `p_over_eps`: the number, or the variant's consistent value (eq. 14 for LRR-IP;
    /// in general the value that closes `dk/dt = P - eps`,
    /// `C0 = -(2/3)(1 + tr(G R)/eps)`).
    pub fn c0_for(&self, r: &M3, k: f64, p_over_eps: f64) -> f64 {
        match (self.c0, self.variant.langevin()) {
            (C0Mode::Fixed(x), _) => x,
            (C0Mode::Consistent, Some(v)) => v.consistent_c0(self, r, k, p_over_eps),
            (C0Mode::Consistent, None) => f64::NAN,
        }
    }

    /// The G tensor at turbulence frequency `omega = eps/k` and mean gradient `grad_u`
    /// (`grad_u[i][j] = dU_i/dx_j`), given C0 and `P/eps` (zero for the zero-noise
    /// variants).
    pub fn g(&self, omega: f64, grad_u: &M3, c0: f64, p_over_eps: f64) -> M3 {
        match self.variant.langevin() {
            Some(v) => v.g(
                self,
                &variant::GAt {
                    omega,
                    grad_u,
                    c0,
                    p_over_eps,
                },
            ),
            None => [[0.0; 3]; 3],
        }
    }

    /// The drift matrix of the fluctuation, `A = G - grad U`.
    pub fn drift_matrix(&self, omega: f64, grad_u: &M3, c0: f64, p_over_eps: f64) -> M3 {
        let g = self.g(omega, grad_u, c0, p_over_eps);
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = g[i][j] - grad_u[i][j];
            }
        }
        a
    }

    /// The Reynolds stress of local equilibrium in a simple shear `dU/dy = dudy` with
    /// energy `k` (the variant's; isotropic without one).
    pub fn equilibrium_stress(&self, k: f64, dudy: f64) -> M3 {
        match self.variant.langevin() {
            Some(v) => v.equilibrium_stress(self, k, dudy),
            None => variant::isotropic(k),
        }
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
