//! The words of every choice the integrator and the SPH make (`integrator.scheme`,
//! `scene.kernel`, `scene.viscous_form`, `scene.pair_viscosity`, `model.wall_function`,
//! the GLM's `model.mean`, `model.pressure`, `model.k_from`, `model.epsilon`, the eddy
//! viscosity's `model.nu_t`) and the rule of the Brownian base step: a leaf module, so that
//! the configuration names them without depending on `sde/` or `sph/`, and `sde/` and
//! `sph/` take them without depending on the configuration.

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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousForm {
    /// Eq. 2: `Pi_ab = -4(d+2) nu/(rho_a+rho_b) (u_ab . r_ab)/(r_ab^2 + eta^2)`.
    Monaghan,
    /// Morris, Fox & Zhu (1997) eq. 8: `nu (rho_a+rho_b)/(rho_a rho_b) (r_ab . grad W)/(r_ab^2+eta^2) u_ab`;
    /// the default (docs/validation.md: eq. 2's lattice viscosity is 11 % low).
    #[default]
    Morris,
    /// Morris's term on the velocity difference less its linear part, `u_a - u_b -
    /// grad u_a . r_ab` with eq. 7's corrected gradient (the eddy-viscosity channel's):
    /// zero for a linear field on any arrangement of the particles, so the first moment
    /// of a disordered neighbourhood no longer acts on the mean shear (Fatehi & Manzari
    /// 2011's first-order consistency; a particle's correction is its own, so the pairs
    /// no longer conserve momentum exactly). Issue 20.
    MorrisCorrected,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NuTSource {
    /// `nu_T = C_mu k^2 / eps`.
    #[default]
    KEpsilon,
    /// `nu_T = L_m^2 sqrt(2 S_ij S_ij)` (eq. 6).
    MixingLength,
}

/// `model.pressure`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PressureKind {
    /// Eq. 15: the SPH pressure force of the kernel-averaged `<p>` of the member's own
    /// particles (it keeps each member's particles apart, as in any SPH run).
    #[default]
    Kernel,
    /// The mean pressure of particle PDF methods: the members' fluid-particle count per
    /// bin gives the mean density, the equation of state its pressure, and every particle
    /// feels `-(1/rho) dP/dy` at its height; no pressure acts between particles.
    Slab,
    /// The general-flow form of the slab pressure: the mean density is the kernel sum
    /// over every member's fluid particles (mirrored at the reflection planes) over the
    /// members' count, its pressure `c^2 rho`, and each particle feels the SPH gradient
    /// `-(1/rho) grad P` of that field over the cloud; no pressure acts between a member's
    /// own particles but through the ensemble's mean.
    Cloud,
}

impl PressureKind {
    pub fn name(self) -> &'static str {
        match self {
            PressureKind::Kernel => "kernel",
            PressureKind::Slab => "slab",
            PressureKind::Cloud => "cloud",
        }
    }

    /// A mean-field pressure (slab or cloud): no pair pressure, no continuity equation.
    pub fn is_mean(self) -> bool {
        matches!(self, PressureKind::Slab | PressureKind::Cloud)
    }
}

/// `model.k_from`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum KFrom {
    /// Eq. 17 with docs/theory.md's correction: `nu_T = L_m^2 sqrt(2 S_ij S_ij)`,
    /// `eps = nu_T 2 S_ij S_ij`, `k = sqrt(nu_T eps / C_mu)`.
    #[default]
    MixingLength,
    /// `k = <u'_i u'_i>/2` from the particles (the mean operator's), eps still eq. 17.
    Particles,
}

impl KFrom {
    pub fn name(self) -> &'static str {
        match self {
            KFrom::MixingLength => "mixing-length",
            KFrom::Particles => "particles",
        }
    }
}

/// `model.epsilon`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EpsFrom {
    /// Eq. 17: `eps = nu_T 2 S_ij S_ij = L_m^2 S^3`, whatever k is.
    #[default]
    MixingLength,
    /// `eps = C_mu^(3/4) k^(3/2) / L_m` (the k-L relation: `nu_T = C_mu k^2 / eps =
    /// C_mu^(1/4) k^(1/2) L_m`), with k from the particles: dissipation tied to the
    /// particles' own energy, finite where the mean shear vanishes.
    LengthScale,
    /// `eps = k <omega>` with the turbulent frequency each particle carries
    /// (the closure's frequency model, `closure/frequency.rs`) and k from the particles.
    Frequency,
}

impl EpsFrom {
    pub fn name(self) -> &'static str {
        match self {
            EpsFrom::MixingLength => "mixing-length",
            EpsFrom::LengthScale => "length-scale",
            EpsFrom::Frequency => "frequency",
        }
    }
}

/// `model.mean`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MeanKind {
    /// Eq. 16 over the member's own neighbours (Shepard-normalised): the paper's "kind of
    /// LES filter".
    #[default]
    Kernel,
    /// Bins along the homogeneous direction x across all members, interpolated to each
    /// particle's height: the usual mean of particle PDF methods in statistically 1-D flow.
    Slab,
    /// The kernel over the neighbours of all members at once (the members share the
    /// domain; each keeps its own SPH density and pressure), linearly corrected: a
    /// kernel-weighted least-squares fit `<u> + grad<u> (x_b - x_a)` whose residuals give
    /// the Reynolds stress. The paper's "better Reynolds average".
    EnsembleKernel,
}

impl MeanKind {
    pub fn name(self) -> &'static str {
        match self {
            MeanKind::Kernel => "kernel",
            MeanKind::Slab => "slab",
            MeanKind::EnsembleKernel => "ensemble-kernel",
        }
    }
}
