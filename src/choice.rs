//! The words of every choice a run makes (`integrator.scheme`, `scene.kernel`,
//! `model.wall_function`, `scene.pair_viscosity`) and the rule of the Brownian base step:
//! a leaf module, so that the configuration names them without depending on `sde/` or
//! `sph/`, which attach their behaviour to the same types.

use serde::{Deserialize, Serialize};

/// A scheme, chosen per run (`integrator.scheme`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// `y += a dt + b dW`: weak order 1, strong order 1/2 (additive noise: 1).
    EulerMaruyama,
    /// Exact Ornstein–Uhlenbeck step of the linear part with frozen coefficients
    /// (matrix exponential and exact noise covariance); stable for any `dt`. When the
    /// coefficients at the predicted state differ, the step is repeated with them averaged
    /// over the step and the same normals (the caveat of `Weak2` applies). A
    /// system without a linear part is refused (no silent fallback).
    Exponential,
    /// Predictor–corrector (Kloeden & Platen 15.5.4 for additive noise): weak order 2.
    /// The second stage reuses the first stage's normals, so a diffusion that depends on
    /// the state is integrated in the Stratonovich sense: a system whose noise depends on
    /// the state only through mean fields should compute the second stage's mean fields
    /// from the first stage (as `scene::homogeneous::LangevinMember` does), which keeps
    /// each stage's noise additive.
    Weak2,
    /// Kick–drift–kick splitting for particle systems (`sde::split`): velocity Verlet,
    /// one evaluation of the rates per step (Heun takes two), with the system's exact
    /// Ornstein–Uhlenbeck step in the middle when it has diffusion (BAOAB). Refused by a
    /// system without positions and velocities.
    KickDriftKick,
}

impl Scheme {
    pub fn name(self) -> &'static str {
        match self {
            Scheme::EulerMaruyama => "euler-maruyama",
            Scheme::Exponential => "exponential",
            Scheme::Weak2 => "weak2",
            Scheme::KickDriftKick => "kick-drift-kick",
        }
    }
    /// Every scheme, for sweeps and for parsing.
    pub const ALL: [Scheme; 4] = [
        Scheme::EulerMaruyama,
        Scheme::Exponential,
        Scheme::Weak2,
        Scheme::KickDriftKick,
    ];
}

impl std::str::FromStr for Scheme {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Scheme::ALL
            .into_iter()
            .find(|x| x.name() == s)
            .ok_or_else(|| {
                format!("`{s}`: allowed euler-maruyama, exponential, weak2, kick-drift-kick")
            })
    }
}

/// Kernel family (`scene.kernel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    /// Wendland C2 (Wendland 1995; Dehnen & Aly 2012): `(1 - q/2)^4 (2q + 1)`.
    #[default]
    WendlandC2,
    /// Monaghan & Lattanzio (1985) cubic B-spline.
    CubicSpline,
}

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
    /// GLM only: the wall condition of particle PDF methods for a log-law boundary
    /// (Dreeben & Pope 1997): a particle crossing the plane `y_p` is reflected back with
    /// `v' -> -v'`, `u' -> u' + alpha v'`, `alpha = 2 u*^2 / <v'^2>_p`, which removes
    /// `u*^2` of streamwise momentum flux; the boundary pairs then carry pressure only.
    Reflection,
}

impl WallFunction {
    pub fn name(self) -> &'static str {
        match self {
            WallFunction::Stress => "stress",
            WallFunction::Paper => "paper",
            WallFunction::Reflection => "reflection",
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

/// The finest refinement accepted (`2^20` steps per base step).
pub const MAX_REFINE: u32 = 20;

/// `refine` such that `dt = base / 2^refine` (relative tolerance 1e-9), if there is one
/// up to [`MAX_REFINE`].
pub fn refinement(base: f64, dt: f64) -> Option<u32> {
    (0..=MAX_REFINE).find(|&l| ((base / (1u64 << l) as f64) / dt - 1.0).abs() < 1e-9)
}
