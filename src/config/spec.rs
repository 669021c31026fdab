//! The typed ensemble spec. Every table rejects unknown keys.

pub use crate::choice::{EpsFrom, KFrom, MeanKind, NuTSource, PressureKind, ViscousForm};
use crate::choice::{KernelKind, PairViscosity, Scheme, WallFunction};
pub use crate::closure::Variant;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleSpec {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    pub scene: SceneSpec,
    pub model: ModelSpec,
    pub time: TimeSpec,
    #[serde(default)]
    pub integrator: IntegratorSpec,
    #[serde(default)]
    pub ensemble: EnsembleBlock,
    #[serde(default)]
    pub output: OutputSpec,
}

/// What an ensemble's members are, from the scene and the closure together.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemberKind {
    /// Homogeneous: particles' `u'` under a Langevin closure fed with the member's own
    /// averages, M seeded members.
    LangevinParticles,
    /// Homogeneous: the eddy-viscosity closure's `k` (and `eps`) ODE, one deterministic
    /// member (the zero-noise case).
    EddyViscosityOde,
    /// The SPH channel, laminar or with the mixing-length eddy viscosity: one
    /// deterministic member.
    SphChannel,
    /// The SPH channel with the GLM on its particles: M seeded members.
    GlmParticles,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneKind {
    /// Start-up plane Poiseuille flow between walls at y = 0 and y = width (Fig. 1).
    Poiseuille,
    /// Homogeneous turbulence with k, eps and grad U held fixed.
    FrozenOu,
    /// Homogeneous shear `U = S y`.
    HomogeneousShear,
    /// Homogeneous shear with S = 0.
    DecayingIsotropic,
}

impl SceneKind {
    pub fn is_homogeneous(self) -> bool {
        !matches!(self, SceneKind::Poiseuille)
    }
}

/// `[scene]`: which flow, and its geometry and fluid. Keys a kind does not use are refused.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub kind: SceneKind,
    // --- channel scenes ---
    /// 2 or 3.
    pub dimension: Option<usize>,
    /// Fluid particles across the channel; the whole layout scales with it.
    pub nx: Option<usize>,
    /// Channel width `2e` (m).
    pub width: Option<f64>,
    /// Periodic length along x (m).
    pub length: Option<f64>,
    /// Periodic depth along z in 3-D (m).
    pub depth: Option<f64>,
    /// Body force along x (m/s^2).
    pub body_force: Option<f64>,
    /// Reference density `rho_0` (kg/m^3).
    pub density: Option<f64>,
    /// Kinematic viscosity (m^2/s).
    pub viscosity: Option<f64>,
    /// Numerical speed of sound `c_0` (m/s); default 10 x the steady centreline velocity.
    pub sound_speed: Option<f64>,
    /// Smoothing length over particle spacing.
    pub h_over_dx: Option<f64>,
    pub kernel: Option<KernelKind>,
    /// `eta / h` in the viscous denominators `r^2 + eta^2` (Morris et al. use 0.1).
    pub eta_over_h: Option<f64>,
    /// Bulk Reynolds number `e U_b / nu` (half height); sets the body force through the
    /// steady solution (laminar `U_b = F e^2/(3 nu)`, turbulent the 1-D mixing-length
    /// channel). Give this or `body_force`.
    pub reynolds: Option<f64>,
    /// Initial velocity: `"rest"` (laminar default), `"1d-solution"` (turbulent default:
    /// the steady 1-D mixing-length profile) or `"parabolic"` (the paper's: a parabola
    /// with the bulk velocity of the steady solution).
    pub initial: Option<InitialProfile>,
    /// Background pressure as a fraction of `rho_0 c_0^2` (default 0 laminar, see
    /// docs/validation.md for the turbulent default).
    pub background_pressure: Option<f64>,
    /// The transport-velocity formulation (Adami, Hu & Adams 2013): the background
    /// pressure, as a fraction of `rho_0 c_0^2`, acts on the particles' transport velocity
    /// only (their positions and the continuity equation), not on their momentum, whose
    /// background pressure is then zero. Laminar and eddy-viscosity channels, every
    /// scheme (the push lasts half the step).
    pub transport_pressure: Option<f64>,
    /// delta of the delta-SPH density diffusion (Molteni & Colagrossi 2009); default 0
    /// laminar, 0.1 turbulent.
    pub density_diffusion: Option<f64>,
    /// How a pair's viscosity is formed from the two particles' `nu + nu_T`.
    pub pair_viscosity: Option<PairViscosity>,
    /// SPH form of the viscous term: `"morris"` (default) or `"monaghan"` (eq. 2).
    pub viscous_form: Option<ViscousForm>,
    /// Morris wall extrapolation limit `beta_max` (Morris et al. 1997 use 1.5; default
    /// none).
    pub wall_beta_max: Option<f64>,
    // --- homogeneous scenes ---
    /// Particles per member.
    pub particles: Option<usize>,
    /// Turbulent kinetic energy: frozen (frozen-ou) or initial (m^2/s^2).
    pub k: Option<f64>,
    /// Turbulence frequency `omega = eps / k` (1/s).
    pub omega: Option<f64>,
    /// Mean shear rate `S = dU/dy` (1/s).
    pub shear_rate: Option<f64>,
    /// Evolve eps by its model equation (Ceps1, Ceps2) instead of holding omega fixed.
    pub epsilon_equation: Option<bool>,
}

/// `scene.initial`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialProfile {
    Rest,
    #[serde(rename = "1d-solution")]
    Solution1d,
    Parabolic,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum C0Word {
    /// Eq. 14: `C0 = (2/3)(C1 - 1 + C2 P/eps)`.
    Consistent,
}

/// `model.c0`: a number or `"consistent"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum C0Spec {
    Value(f64),
    Word(C0Word),
}

impl<'de> Deserialize<'de> for C0Spec {
    /// A number or the word, with an error that lists both (an untagged enum's would name
    /// the type).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = C0Spec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number >= 0 or \"consistent\" (eq. 14)")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<C0Spec, E> {
                Ok(C0Spec::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<C0Spec, E> {
                Ok(C0Spec::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<C0Spec, E> {
                Ok(C0Spec::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<C0Spec, E> {
                match v {
                    "consistent" => Ok(C0Spec::Word(C0Word::Consistent)),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `[model]`: the turbulence-model card (constants and variant).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Path of the model card this table was filled from, relative to the ensemble file.
    pub card: Option<String>,
    pub name: Option<String>,
    pub description: Option<String>,
    pub variant: Variant,
    pub c0: Option<C0Spec>,
    pub c1: Option<f64>,
    pub c2: Option<f64>,
    pub c_mu: Option<f64>,
    /// User-given G tensor, in units of omega = eps/k (row-major 3 x 3).
    pub g: Option<[[f64; 3]; 3]>,
    pub nu_t: Option<NuTSource>,
    /// Mixing length (m), for `nu_t = "mixing-length"` in homogeneous scenes.
    pub mixing_length: Option<f64>,
    /// von Kármán's constant (channel: `L_m = kappa min(z, cap e)` and the log law).
    pub kappa: Option<f64>,
    /// The mixing-length cap as a fraction of the half height `e` (0.2 in the paper).
    pub mixing_length_cap: Option<f64>,
    /// Channel wall function: `"stress"` or `"paper"` (eq. 8).
    pub wall_function: Option<WallFunction>,
    pub ceps1: Option<f64>,
    pub ceps2: Option<f64>,
    /// (GLM channel) Where k comes from: `"mixing-length"` (eq. 17, the paper) or
    /// `"particles"` (half the trace of the particles' own Reynolds stress).
    pub k_from: Option<KFrom>,
    /// (GLM channel) Where eps comes from: `"mixing-length"` (eq. 17, the paper) or
    /// `"length-scale"` (`C_mu^(3/4) k^(3/2) / L_m` with the particles' k; needs
    /// `k_from = "particles"`).
    pub epsilon: Option<EpsFrom>,
    /// (GLM channel) The mean operator that gives `<u>`, `<p>`, `grad <u>` and the
    /// Reynolds stress at a particle: `"kernel"` (eq. 16, the paper) or `"slab"`.
    pub mean: Option<MeanKind>,
    /// (GLM channel) The pressure force: `"kernel"` (eq. 15 with the kernel-averaged
    /// `<p>`, the paper), `"cloud"` (the mean pressure by SPH over every member's
    /// particles, `crate::choice::PressureKind::Cloud`) or `"slab"` (the mean-field pressure of the slab, needs
    /// `mean = "slab"`).
    pub pressure: Option<PressureKind>,
    /// (GLM channel, with `c0 = "consistent"`) Clip eq. 14's C0 at zero where the
    /// estimated P/eps falls below `-(C1 - 1)/C2` (the noise does not exist there) instead
    /// of stopping the run; the clipped particles are counted per bin
    /// (`/profiles/c0_clipped`) and in `summary.json`. Default false: a negative C0 stops
    /// the run.
    pub c0_clip: Option<bool>,
    /// (GLM channel) Take each bin's mean of the Langevin drift `G (u - <u>)` out of
    /// every particle's in that bin (per member, the profile's bins of one particle
    /// spacing): the mean operator then leaves no momentum (issue 21's `f_L = 0`), as PDF
    /// methods correct their particles' drift. Default false (the paper's drift).
    pub conserve_momentum: Option<bool>,
    /// (GLM channel, kernel mean) `<u>` and `grad <u>` at a particle from the
    /// kernel-weighted linear fit over its neighbours without itself, and the Reynolds
    /// stress over the same neighbours about their own means: no own weight in its mean
    /// (eq. 16's is 0.25, 0.33 in the first row), and exact for a linear profile where the
    /// support is one-sided (the first row). Default false (eq. 16, Shepard-normalised,
    /// the particle itself included).
    pub leave_one_out: Option<bool>,
    /// (GLM channel, slab mean) The slab profile between a wall and its first bin centre:
    /// `"clamp"` (default: the first centre's values) or `"log-law"` (the log law through
    /// the two outer centres, `U_0 + (U_1 - U_0) ln(z/z_0)/ln 3`, its gradient `1/z`; a
    /// carried frequency's `<omega>` then follows the log layer's `omega_0 z_0 / z`).
    pub wall_mean: Option<WallMean>,
    /// (GLM channel, `pressure = "cloud"`) The cloud pressure's smoothing length over the
    /// SPH one, 1 to 4 (default 1): the kernel the mean density and its gradient are
    /// estimated with over every member's particles.
    pub cloud_width: Option<f64>,
    /// (eddy-viscosity channel) The gradient the mixing length's `nu_T` reads:
    /// `"particle"` (default: eq. 7 at each particle) or `"slab"` (the mean profile's:
    /// the member's particles' mean `u` in bins one spacing high across the channel, its
    /// central differences interpolated to the particle's height).
    pub eddy_gradient: Option<EddyGradient>,
    /// (GLM channel, `epsilon = "frequency"`) The turbulent frequency's constants
    /// ([`crate::closure::frequency::FrequencyModel`]); each default the published one.
    pub frequency: Option<FrequencySpec>,
}

/// `[model.frequency]`: the constants of the frequency the particles carry.
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FrequencySpec {
    /// A number, or `"log-law"`: the C3 with which the model implies `model.kappa`
    /// ([`crate::closure::frequency::FrequencyModel::c3_for_kappa`]). Default 1.
    pub c3: Option<C3Spec>,
    pub c4: Option<f64>,
    pub c_omega1: Option<f64>,
    pub c_omega2: Option<f64>,
    /// The mean the C3 term (the frequency's mixing and its noise) relaxes a particle
    /// towards: `"interpolated"` (default: the slab's `<omega>` at the particle's height)
    /// or `"bin"` (its bin's ensemble mean, so that the term sums to zero over every bin,
    /// as the model's mixing must).
    pub mixing: Option<MixingTarget>,
}

/// `model.frequency.mixing`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MixingTarget {
    #[default]
    Interpolated,
    Bin,
}

/// `model.frequency.c3`: a number or `"log-law"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum C3Spec {
    Value(f64),
    #[serde(serialize_with = "log_law_word")]
    LogLaw,
}

fn log_law_word<S: serde::Serializer>(s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str("log-law")
}

impl<'de> Deserialize<'de> for C3Spec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = C3Spec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number > 0 or \"log-law\" (the C3 that gives model.kappa)")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<C3Spec, E> {
                Ok(C3Spec::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<C3Spec, E> {
                Ok(C3Spec::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<C3Spec, E> {
                Ok(C3Spec::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<C3Spec, E> {
                match v {
                    "log-law" => Ok(C3Spec::LogLaw),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `model.eddy_gradient`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EddyGradient {
    /// Eq. 7's corrected gradient at each particle.
    #[default]
    Particle,
    /// The mean profile's gradient (bins one spacing high).
    Slab,
}

/// `model.wall_mean`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WallMean {
    /// The first bin centre's `U`, `dU/dy` and stress held down to the wall.
    #[default]
    Clamp,
    /// The log law through the two outer centres.
    LogLaw,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// End time (s).
    pub end: f64,
    /// Times at which the state is stored (s).
    pub output_times: Option<Vec<f64>>,
    /// Or: store every this many seconds.
    pub output_every: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    /// Default: the scene's own (`weak2` for SPH channels, `exponential` for
    /// homogeneous ensembles); see [`EnsembleSpec::scheme`].
    pub scheme: Option<Scheme>,
    /// Time step (s); default `cfl` times the scheme's stable step.
    pub dt: Option<f64>,
    /// The automatic step as a fraction (0 to 1] of the scheme's own stable step on the
    /// scene: for a channel the acoustic, viscous, body-force and density-diffusion limits
    /// as the scheme tolerates them (`Poiseuille::stable_step_limit`), so the same value
    /// serves every resolution; for a homogeneous ensemble `cfl / max(omega, |S|)`.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// The base step of every member's Wiener process (s), for runs with noise: `dt` must
    /// be `brownian_step / 2^L` (L = 0 to 20), and then runs at `dt` and `dt / 2` see
    /// increments that sum pairwise (a refinement study on one path; `sweep` sets it).
    /// Default: `dt` itself.
    pub brownian_step: Option<f64>,
}

fn default_cfl() -> f64 {
    0.25
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        Self {
            scheme: None,
            dt: None,
            cfl: default_cfl(),
            brownian_step: None,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleBlock {
    #[serde(default = "one")]
    pub members: usize,
    #[serde(default)]
    pub seed: u64,
    /// Index of the first member: a run holds members `first_member .. first_member +
    /// members`, each with its own stream, so an ensemble can be split across runs.
    #[serde(default)]
    pub first_member: usize,
    /// Members `0 .. store_members` of the whole ensemble keep their particle data in
    /// run.h5 (a run or shard stores those in its range; statistics use all members).
    #[serde(default = "one")]
    pub store_members: usize,
}

fn one() -> usize {
    1
}

impl Default for EnsembleBlock {
    fn default() -> Self {
        Self {
            members: 1,
            seed: 0,
            first_member: 0,
            store_members: 1,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write the PNG plots.
    #[serde(default = "yes")]
    pub plot: bool,
    /// Store particle positions and velocities (statistics are always stored).
    #[serde(default = "yes")]
    pub particles: bool,
    /// (channel) Profiles are averaged over the outputs at or after this time (s);
    /// default: the second half of the run.
    pub average_from: Option<f64>,
    /// Simulated time between checkpoints (`<out>.checkpoint.h5`, docs/output.md): taken
    /// at the first output time at or after each multiple. Also keeps the final state in
    /// the result, so that `resume` can extend a finished run.
    pub checkpoint_every: Option<f64>,
}

fn yes() -> bool {
    true
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            plot: true,
            particles: true,
            average_from: None,
            checkpoint_every: None,
        }
    }
}

impl EnsembleSpec {
    /// Why the exponential scheme cannot serve this system, if it cannot: it steps the
    /// linear part of the drift exactly, and these systems have none.
    pub fn no_linear_part(&self) -> Option<&'static str> {
        match self.scene.kind {
            SceneKind::Poiseuille if !self.glm_channel() => Some(
                "an SPH channel without the GLM has no linear part for the exponential step (its drift is all SPH forces)",
            ),
            SceneKind::Poiseuille => None,
            _ if self.model.variant == Variant::EddyViscosity
                && self.scene.epsilon_equation == Some(true) =>
            {
                Some("the k-eps eddy-viscosity model (k, eps) has no linear part for the exponential step")
            }
            _ => None,
        }
    }

    /// The scheme the run uses: the spec's, or the system's stable default:
    /// kick-drift-kick for every channel (laminar, eddy-viscosity, GLM; at Re = 10^6 it
    /// runs to t = 5 s with the reflection plane, docs/validation.md); exponential where
    /// it can serve the system; weak2 elsewhere.
    pub fn scheme(&self) -> Scheme {
        self.integrator.scheme.unwrap_or(match self.scene.kind {
            SceneKind::Poiseuille => Scheme::KickDriftKick,
            _ if self.no_linear_part().is_some() => Scheme::Weak2,
            _ => Scheme::Exponential,
        })
    }

    /// How many times the members' Wiener process is refined below its base step
    /// (`integrator.brownian_step`, validated to be `dt x 2^L`): `L`, 0 by default.
    pub fn noise_refine(&self) -> u32 {
        match (self.integrator.brownian_step, self.integrator.dt) {
            (Some(h), Some(dt)) => crate::choice::refinement(h, dt).unwrap_or(0),
            _ => 0,
        }
    }

    /// Which members the spec's scene and closure make, resolved once: every command
    /// (`run`, `check`, `resume`, `merge`, `slurm`) dispatches on it.
    pub fn members(&self) -> MemberKind {
        let eddy = self.model.variant == Variant::EddyViscosity;
        match self.scene.kind {
            SceneKind::Poiseuille if self.glm_channel() => MemberKind::GlmParticles,
            SceneKind::Poiseuille => MemberKind::SphChannel,
            _ if eddy => MemberKind::EddyViscosityOde,
            _ => MemberKind::LangevinParticles,
        }
    }

    /// Whether this is the GLM on SPH particles: a channel with a Langevin variant.
    pub fn glm_channel(&self) -> bool {
        self.scene.kind == SceneKind::Poiseuille && self.model.variant.is_langevin()
    }

    /// Why the kick–drift–kick splitting cannot serve this system, if it cannot: it needs
    /// particles with positions.
    pub fn no_positions(&self) -> Option<&'static str> {
        match self.scene.kind {
            SceneKind::Poiseuille => None,
            _ => Some(
                "a homogeneous member's particles carry velocities only, no positions to drift",
            ),
        }
    }
}

impl TimeSpec {
    /// Output times, sorted, from `output_times` or `output_every`; always ends at `end`
    /// only if listed.
    pub fn outputs(&self) -> Vec<f64> {
        if let Some(t) = &self.output_times {
            let mut t = t.clone();
            t.sort_by(|a, b| a.partial_cmp(b).expect("validated finite"));
            t.dedup();
            t
        } else if let Some(every) = self.output_every {
            let n = (self.end / every + 1e-9).floor() as usize;
            (1..=n).map(|i| i as f64 * every).collect()
        } else {
            vec![self.end]
        }
    }
}
