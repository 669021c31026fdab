//! Weakly compressible SPH as an [`SdeSystem`] without diffusion.
//!
//! State layout (flat): positions `[N*D]`, velocities `[N*D]`, densities `[N]`. The drift
//! is an ordered list of [`Pass`]es: field passes (Tait pressure, eq. 4; with an eddy-
//! viscosity model the near-wall friction velocity, the velocity gradient of eq. 7 and the
//! per-particle `nu_T` of eq. 6), then one fused pair pass: continuity (eq. 3), pressure
//! force (eq. 1), viscous term (eq. 2/5 or Morris) with the per-particle viscosity
//! `nu + nu_T`, the wall model and the body force. A laminar system lists only the
//! pressure and pair passes. Dummy wall particles are fixed (zero drift).
//!
//! With the GLM on the particles ([`LangevinModel`]) the state carries, in a 2-D scene,
//! each particle's out-of-plane fluctuation `w'` after the densities; the field passes
//! add the mean fields (`<u>`, `<p>`, `grad <u>`, the Reynolds stress) and the closure's
//! coefficients, the pressure force uses `<p>`, the viscous term the molecular viscosity
//! (the Reynolds stress is carried by the particles' motion), and the exact
//! Ornstein–Uhlenbeck step of `u - <u>` with each particle's own G is the O of
//! kick–drift–kick.

use super::closure::ParticleClosure;
use super::neighbours::{Around, KeepAt, Kept, PairRecorder, Recording, Search, CHUNK};
use super::operators::*;
use super::{as_vectors, as_vectors_mut, CellList, Kernel, Tait, Wall};
use crate::choice::{MeanKind, ViscousForm};
use crate::closure::M3;
use crate::sde::{SdeSystem, Split, StepError};
use crate::sph::langevin::{EnsembleCloud, SlabMean};
use crate::sph::turbulence::{WallFunction, WallModel};
pub use fields::{Field, Fields};
use rayon::prelude::*;

// Each pass in its own file (the system owns the state layout and runs the pass list):
mod coefficients;
mod coupled_means;
mod eddy;
pub mod fields;
mod kernel_means;
mod pairs;
mod sde;
mod transport;
mod walls;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParticleKind {
    Fluid = 0,
    Wall = 1,
}

/// Physical and numerical parameters of an SPH system.
#[derive(Clone, Debug)]
pub struct SphParams<const D: usize> {
    pub kernel: Kernel,
    pub eos: Tait,
    pub nu: f64,
    pub viscous_form: ViscousForm,
    pub beta_max: f64,
    /// `eta / h` in the viscous denominators `r^2 + eta^2`.
    pub eta_over_h: f64,
    /// delta of the delta-SPH density diffusion (0: none).
    pub density_diffusion: f64,
    /// Whether a dummy wall particle mirrors a negative pressure, and so pulls a fluid
    /// particle in tension towards the wall. `false`: walls push but never pull, which
    /// keeps fast sliding layers off the wall (turbulent channel).
    pub wall_tension: bool,
    /// Distance `y_p` of the turbulent channel's reflection plane from each wall (m; 0:
    /// none): a fluid particle found below it after a step is mirrored back above it and
    /// its velocity towards the wall reflected ([`SphSystem::reflect`]). A quarter of the
    /// particle spacing, below the first fluid layer (at half a spacing): the lattice
    /// never reaches it; only a particle of a disordered flow does.
    pub reflect_at: f64,
    /// The bin height of the mean profile whose gradient the eddy viscosity reads
    /// (`model.eddy_gradient = "slab"`; None: each particle's own, eq. 7).
    pub eddy_slab: Option<f64>,
    /// The transport-velocity formulation (Adami, Hu & Adams 2013): `(p_t, tau)`, the
    /// background pressure that moves the particles and half the step (set by the runner
    /// from the resolved step; 0, no push, until then). The positions' drift of every
    /// scheme moves each fluid particle, and its continuity equation, with `u + tau a_t`,
    /// `a_t = -(2 p_t / rho_0^2) m sum_b grad W_ab` (`SphSystem::moving_rates`); the
    /// momentum equation has no background pressure (Adami's extra stress `rho u (u_t -
    /// u)` is left out).
    pub transport: Option<(f64, f64)>,
    pub body_force: [f64; D],
    /// Particle mass (uniform).
    pub mass: f64,
    /// Periodic directions: `Some(length)` from `lo`.
    pub period: [Option<f64>; D],
    pub lo: [f64; D],
    pub walls: Vec<Wall>,
}

/// One pass of the SPH drift, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// Neighbour search and the Tait pressure of every particle (eq. 4).
    DensityPressure,
    /// `u*` from the log law at each near-wall fluid particle's distance and velocity.
    WallFriction,
    /// The velocity gradient of eq. 7 at each fluid particle.
    VelocityGradient,
    /// The closure's eddy viscosity at each fluid particle (eq. 6).
    EddyViscosity,
    /// GLM: the mean fields at each fluid particle (eq. 16 over its neighbours, or the
    /// slab profile): `<u>`, `<p>`, `grad <u>` (eq. 7 of `<u>`) and the Reynolds stress
    /// (with the paper's boundary particles, the last two in [`Pass::WallMeans`]).
    MeanFields,
    /// GLM with the paper's boundary particles: their wall-function velocity (eq. 8)
    /// enters the kernel mean (eq. 16) of each fluid particle whose support reaches them
    /// and the gradient of `<u>` (eq. 7); the stress and `<p>` stay the fluid's.
    WallMeans,
    /// GLM: k, eps (eq. 17), C0 (eq. 14) and G (eq. 12) at each fluid particle.
    LangevinCoefficients,
    /// Continuity, pressure force, viscous term, wall model and body force (eqs. 1-5).
    PairForces,
}

impl Pass {
    /// The passes of a system, in order: a laminar one has no gradient and no nu_T.
    /// `wall` is the turbulent channel's wall treatment (None: laminar). Under the GLM
    /// with the paper's boundary particles, `u*` comes from the fluid's own kernel mean
    /// and the wall-function velocity it sets is then added to that mean.
    pub fn list(wall: Option<WallFunction>, langevin: bool) -> Vec<Pass> {
        let mut p = vec![Pass::DensityPressure];
        if langevin {
            p.extend([Pass::MeanFields, Pass::WallFriction]);
            if wall == Some(WallFunction::Paper) {
                p.push(Pass::WallMeans);
            }
            p.push(Pass::LangevinCoefficients);
        } else if wall.is_some() {
            p.extend([
                Pass::WallFriction,
                Pass::VelocityGradient,
                Pass::EddyViscosity,
            ]);
        }
        p.push(Pass::PairForces);
        p
    }

    /// What the pass reads and what it writes, by field (the state's `x`, `u`, `rho`,
    /// `w'`, and the fields earlier passes write), with the channel's wall treatment
    /// `wall` (None: laminar) and under the GLM (`langevin`) or not, as [`Pass::list`]
    /// takes them: the pass list's data flow, which `check` prints and a test checks
    /// (every field a pass reads is the state's or written by an earlier pass).
    pub fn io(
        self,
        wall: Option<WallFunction>,
        langevin: bool,
    ) -> (&'static [Field], &'static [Field]) {
        use Field::*;
        match (self, langevin) {
            (Pass::PairForces, _) if wall.is_none() => (&[Pairs, X, U, Rho, P], &[DuDt, DrhoDt]),
            (Pass::DensityPressure, _) => (&[X, Rho], &[Pairs, P]),
            (Pass::WallFriction, false) => (&[X, U], &[Wall, UStar, Tangent]),
            // Under the GLM the log law sees the particle's mean velocity.
            (Pass::WallFriction, true) => (&[X, MeanU], &[Wall, UStar, Tangent]),
            (Pass::VelocityGradient, _) => (&[Pairs, U, Rho, UStar, Tangent], &[GradU]),
            // (`x`, `u`: the mean profile's gradient, `model.eddy_gradient = "slab"`.)
            (Pass::EddyViscosity, _) => (&[X, U, GradU, Wall, UStar], &[NuT, DuDy]),
            // The kernel mean over the member's pairs, or the slab / the ensemble cloud
            // the runner set; `p` becomes `<p>`.
            (Pass::MeanFields, _) => (
                &[Pairs, X, U, WPrime, Rho, P],
                &[MeanU, P, GradMeanU, R, MeanOmega],
            ),
            (Pass::WallMeans, _) => (
                &[Pairs, U, WPrime, Rho, MeanU, Wall, UStar, Tangent],
                &[MeanU, GradMeanU, R],
            ),
            (Pass::LangevinCoefficients, _) => (
                &[GradMeanU, R, MeanOmega, Wall, UStar],
                &[GradMeanU, K, Eps, C0, G],
            ),
            // (`grad u`: `scene.viscous_form = "morris-corrected"` subtracts its linear part.)
            (Pass::PairForces, false) => (
                &[Pairs, X, U, Rho, P, NuT, GradU, Wall, UStar, Tangent],
                &[DuDt, DrhoDt],
            ),
            (Pass::PairForces, true) => (
                &[Pairs, X, U, Rho, P, Wall, UStar, Tangent],
                &[DuDt, DrhoDt],
            ),
        }
    }

    /// Every field the passes of `list` write, in order (with repeats).
    pub fn written(list: &[Pass], wall: Option<WallFunction>, langevin: bool) -> Vec<Field> {
        list.iter()
            .flat_map(|p| p.io(wall, langevin).1.iter().copied())
            .collect()
    }

    pub fn name(self) -> &'static str {
        match self {
            Pass::DensityPressure => "density-pressure",
            Pass::WallFriction => "wall-friction",
            Pass::VelocityGradient => "velocity-gradient",
            Pass::EddyViscosity => "eddy-viscosity",
            Pass::MeanFields => "mean-fields",
            Pass::WallMeans => "wall-means",
            Pass::LangevinCoefficients => "langevin-coefficients",
            Pass::PairForces => "pair-forces",
        }
    }
}

pub struct SphSystem<const D: usize> {
    pub p: SphParams<D>,
    pub kind: Vec<ParticleKind>,
    /// The drift's passes, in order.
    pub passes: Vec<Pass>,
    /// The one closure the particles carry (none, the eddy viscosity or the GLM).
    pub closure: ParticleClosure,
    /// The turbulent channel's wall treatment (None: laminar).
    pub wall_model: Option<WallModel>,
    /// The field store: every per-particle field the passes write ([`Fields`]; a
    /// particle is near-wall when its kernel support reaches its nearer wall,
    /// `fields.wall`).
    pub fields: Fields<D>,
    /// For a wall particle: index of its wall and its distance behind it.
    wall_of: Vec<(u8, f64)>,
    eta2: f64,
    cells: CellList<D>,
    /// Drift evaluations so far (neighbour-search builds).
    pub evaluations: u64,
    /// Fluid particles put back above the reflection plane so far ([`SphParams::reflect_at`]).
    pub reflections: u64,
    /// The slab mean profile across members, set by the runner before each step and
    /// between its stages (`model.mean = "slab"`).
    pub slab: Option<SlabMean>,
    /// Every member's fluid particles at the stage being evaluated, set by the runner
    /// (`model.mean = "ensemble-kernel"`).
    pub cloud: Option<std::sync::Arc<EnsembleCloud<D>>>,
    /// The cloud's mean pressure acceleration at each particle, set by the runner
    /// (`model.pressure = "cloud"`, [`Self::cloud_pressure`]); empty otherwise.
    pub mean_accel: Vec<[f64; D]>,
    /// State components after the densities: `w'` per particle (GLM in 2-D), else 0,
    /// then the carried turbulent frequency `omega` per particle (`model.epsilon =
    /// "frequency"`), else 0.
    extra: usize,
    omega_len: usize,
    /// The state whose field passes `linear_part` just ran, for the drift at the same
    /// state that follows it in a stage (the exponential scheme asks for both).
    /// (`fields_fresh`: until the next drift takes them; the buffer is kept.)
    fields_for: Vec<f64>,
    fields_fresh: bool,
    /// The O step's blocks, refilled each step ([`SdeSystem::ou_blocks`]).
    ou: crate::sde::split::OuBlocks,
    /// Where the O step's groups are the ensemble's ([`crate::sde::split::OuBlocks::shared`]):
    /// each group's mean drift rate over every member at the last step, which
    /// [`Self::langevin_drifts`] takes out (empty before the first such step).
    shared_drift: Vec<[f64; 3]>,
    /// A closure failure found in a field pass (C0 < 0), reported by the next
    /// `prepare` or `after_step`.
    pending: Option<String>,
    /// The fewest particles a parallel pass gives one task: 1 (rayon splits as it sees
    /// fit) when the system's passes are the run's parallelism, every particle (each pass
    /// one task, on its caller's thread) when the members run in parallel instead
    /// ([`SdeSystem::set_inner_parallel`]): one level of parallelism, never two.
    grain: usize,
}

/// Whether each particle is a fluid one: the particles whose pairs are kept.
fn fluid_flags(kind: &[ParticleKind]) -> Vec<bool> {
    kind.iter().map(|k| *k == ParticleKind::Fluid).collect()
}

/// The stop of a run whose fluid particle `i` (at `x`) is behind wall `w`.
fn left_through<const D: usize>(w: &Wall, i: usize, x: &[f64; D]) -> StepError {
    StepError::new(format!(
        "fluid particle {i} left the domain through the wall x[{}] = {} (position {x:?})",
        w.axis, w.position
    ))
}

/// What a pair's forces need of its two particles: `p / rho^2` of each, the densities
/// and the pair viscosity.
struct Pair {
    pa2: f64,
    pb2: f64,
    ra: f64,
    rb: f64,
    nu_ab: f64,
}

impl<const D: usize> SphSystem<D> {
    /// `positions` of all particles (fluid and wall), their kinds, the closure they carry
    /// and the channel's wall treatment (`None`: laminar; a closure needs one).
    pub fn new(
        p: SphParams<D>,
        positions: &[[f64; D]],
        kind: Vec<ParticleKind>,
        closure: ParticleClosure,
        wall_model: Option<WallModel>,
    ) -> Self {
        assert!(
            matches!(closure, ParticleClosure::Laminar) || wall_model.is_some(),
            "a turbulent closure needs the channel's wall treatment"
        );
        let langevin = closure.langevin();
        let wall_of = positions
            .iter()
            .zip(&kind)
            .map(|(x, k)| match k {
                ParticleKind::Fluid => (u8::MAX, 0.0),
                ParticleKind::Wall => {
                    // The wall it stands behind: the one it is on the wrong side of.
                    let (i, w) = p
                        .walls
                        .iter()
                        .enumerate()
                        .min_by(|a, b| {
                            a.1.distance(x)
                                .partial_cmp(&b.1.distance(x))
                                .expect("finite")
                        })
                        .expect("a wall particle needs a wall");
                    (i as u8, (-w.distance(x)).max(0.0))
                }
            })
            .collect();
        let h = p.kernel.h;
        let eta2 = p.eta_over_h * p.eta_over_h * h * h;
        let mut cells = CellList::new(p.kernel.support(), p.lo, p.period);
        let n = kind.len();
        // The slab's mean pressure leaves the pair pass as the only gather of a build (no
        // pair pressure, no continuity): nothing to keep.
        let slab_pressure = langevin.as_ref().is_some_and(|l| l.pressure.is_mean());
        if wall_model.is_some() && !slab_pressure {
            // Several passes gather at each fluid particle per build: one search serves
            // them all (a laminar system keeps its pairs once the splitting asks for
            // position rates, [`SdeSystem::position_rates`]).
            cells.keep_pairs(fluid_flags(&kind), p.kernel, KeepAt::Build);
            if langevin.is_some() {
                cells.keep_weights();
            }
        }
        let passes = Pass::list(
            wall_model.as_ref().map(|t| t.wall_function),
            langevin.is_some(),
        );
        let wall_function = wall_model.as_ref().map(|t| t.wall_function);
        let fields = Fields::for_writes(
            n,
            &Pass::written(&passes, wall_function, langevin.is_some()),
        );
        Self {
            p,
            kind,
            passes,
            wall_model,
            fields,
            wall_of,
            eta2,
            cells,
            evaluations: 0,
            reflections: 0,
            extra: if langevin.is_some() && D == 2 { n } else { 0 },
            omega_len: if langevin.is_some_and(|l| l.frequency.is_some()) {
                n
            } else {
                0
            },
            closure,
            slab: None,
            cloud: None,
            mean_accel: Vec::new(),
            fields_for: Vec::new(),
            fields_fresh: false,
            ou: Default::default(),
            shared_drift: Vec::new(),
            pending: None,
            grain: 1,
        }
    }

    pub fn n(&self) -> usize {
        self.kind.len()
    }

    /// What [`Pass::list`] and [`Pass::io`] take: the channel's wall treatment (None:
    /// laminar) and whether the particles carry the GLM.
    pub fn pass_context(&self) -> (Option<WallFunction>, bool) {
        (
            self.wall_model.as_ref().map(|t| t.wall_function),
            self.closure.langevin().is_some(),
        )
    }

    /// Pack positions, velocities and densities into a state vector (`w' = 0`).
    pub fn pack(&self, pos: &[[f64; D]], vel: &[[f64; D]], rho: &[f64]) -> Vec<f64> {
        let mut y = Vec::with_capacity(self.dim());
        y.extend(pos.iter().flatten());
        y.extend(vel.iter().flatten());
        y.extend_from_slice(rho);
        y.resize(self.dim(), 0.0);
        y
    }

    /// Split a state into positions, velocities and densities.
    pub fn unpack<'y>(&self, y: &'y [f64]) -> (&'y [[f64; D]], &'y [[f64; D]], &'y [f64]) {
        let n = self.n();
        let (x, rest) = y.split_at(n * D);
        let (u, rho) = rest.split_at(n * D);
        (as_vectors(x), as_vectors(u), &rho[..n])
    }

    /// The out-of-plane fluctuation `w'` of each particle (GLM in 2-D; empty otherwise).
    pub fn w_prime<'y>(&self, y: &'y [f64]) -> &'y [f64] {
        let at = self.n() * (2 * D + 1);
        &y[at..at + self.extra]
    }

    /// The index in the state of particle `i`'s `w'` (GLM in 2-D).
    pub fn w_index(&self, i: usize) -> usize {
        self.n() * (2 * D + 1) + i
    }

    /// The turbulent frequency `omega` each particle carries (`model.epsilon =
    /// "frequency"`; empty otherwise).
    pub fn omega<'y>(&self, y: &'y [f64]) -> &'y [f64] {
        let at = self.n() * (2 * D + 1) + self.extra;
        &y[at..at + self.omega_len]
    }

    /// The index in the state of particle `i`'s `omega`.
    pub fn omega_index(&self, i: usize) -> usize {
        self.n() * (2 * D + 1) + self.extra + i
    }

    /// The velocity of particle `i` as three components: `(u, v, w')` in 2-D.
    #[inline]
    pub fn velocity3(&self, vel: &[[f64; D]], w: &[f64], i: usize) -> [f64; 3] {
        std::array::from_fn(|c| {
            if c < D {
                vel[i][c]
            } else {
                w.get(i).copied().unwrap_or(0.0)
            }
        })
    }

    /// `u' = u - <u>` of particle `i` (three components), with the last mean fields.
    fn fluctuation(&self, vel: &[[f64; D]], w: &[f64], i: usize) -> [f64; 3] {
        let (u, mean) = (self.velocity3(vel, w, i), &self.fields.mean_u[i]);
        std::array::from_fn(|k| u[k] - mean[k])
    }

    /// The Langevin drift `G_a (u_a - <u>_a)` of every fluid particle at `y` (three
    /// components; zero for a wall particle and without the GLM), with the last mean fields
    /// and coefficients: a mean operator whose `<u>` is not the mean of the particles it
    /// acts on leaves its sum over the particles non-zero, a momentum source the
    /// shear-stress budget counts. With `model.conserve_momentum` each bin's mean is taken
    /// out of its particles' ([`Self::conserving_groups`]) in the components the mean
    /// estimates ([`Self::conserved_components`]): the sum is then zero in every bin.
    /// Where the mean is the ensemble's (slab, ensemble kernel) the bin's mean is the
    /// ensemble's, as the last O step took it out (its drift over the step over `dt`): the
    /// sum over every member is then zero to within the change over a step.
    pub fn langevin_drifts(&self, y: &[f64]) -> Vec<[f64; 3]> {
        let n = self.n();
        if self.closure.langevin().is_none() {
            return vec![[0.0; 3]; n];
        }
        let (pos, vel, _) = self.unpack(y);
        let w = self.w_prime(y);
        let mut d: Vec<[f64; 3]> = (0..n)
            .map(|a| match self.kind[a] {
                ParticleKind::Fluid => self.g_fluctuation(vel, w, a),
                ParticleKind::Wall => [0.0; 3],
            })
            .collect();
        if let Some((groups, of)) = self.conserving_groups() {
            let conserved = self.conserved_components();
            if self.shared_groups() && self.shared_drift.len() == groups {
                for a in (0..n).filter(|&a| self.kind[a] == ParticleKind::Fluid) {
                    let m = &self.shared_drift[of(pos[a][1])];
                    for k in (0..3).filter(|&k| conserved[k]) {
                        d[a][k] -= m[k];
                    }
                }
                return d;
            }
            let mut sum = vec![([0.0f64; 3], 0usize); groups];
            for a in (0..n).filter(|&a| self.kind[a] == ParticleKind::Fluid) {
                let s = &mut sum[of(pos[a][1])];
                for k in 0..3 {
                    s.0[k] += d[a][k];
                }
                s.1 += 1;
            }
            for a in (0..n).filter(|&a| self.kind[a] == ParticleKind::Fluid) {
                let (s, c) = sum[of(pos[a][1])];
                for k in (0..3).filter(|&k| conserved[k]) {
                    d[a][k] -= s[k] / c as f64;
                }
            }
        }
        d
    }

    /// The velocity components whose bin means a conserving drift takes out: those the
    /// mean estimates from the particles (the kernel means' `D`; the slab's streamwise
    /// `<u>` alone). A component whose mean is the model's zero (the slab's `<v>` and
    /// every 2-D `<w'>`) keeps the drift towards it: otherwise nothing damps a bin's
    /// mean `v` (the mean pressure's wave across the channel) or `w'`, which then hold
    /// energy no term removes (the C0 check's `L + eps` +0.1 eps).
    pub fn conserved_components(&self) -> [bool; 3] {
        let slab = self
            .closure
            .langevin()
            .is_some_and(|l| l.mean == MeanKind::Slab);
        std::array::from_fn(|c| if slab { c == 0 } else { c < D })
    }

    /// Whether the conserving groups are the ensemble's: the mean is a coupled one (the
    /// slab's, the ensemble kernel's), so a bin's momentum is every member's.
    pub fn shared_groups(&self) -> bool {
        self.closure
            .langevin()
            .is_some_and(|l| matches!(l.mean, MeanKind::Slab | MeanKind::EnsembleKernel))
    }

    /// With `model.conserve_momentum`: the number of slabs across the channel and the
    /// slab of a height (bins of [`LangevinModel::conserve_in`] from the lower wall).
    pub fn conserving_groups(&self) -> Option<(usize, impl Fn(f64) -> usize)> {
        let width = self.closure.langevin()?.conserve_in?;
        let (lo, hi) = self.wall_heights();
        let groups = (((hi - lo) / width).round() as usize).max(1);
        Some((groups, move |y: f64| {
            (((y - lo) / width).floor().max(0.0) as usize).min(groups - 1)
        }))
    }

    /// The lower and upper walls' heights (the walls normal to y).
    pub(super) fn wall_heights(&self) -> (f64, f64) {
        self.p
            .walls
            .iter()
            .filter(|w| w.axis == 1)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), w| {
                (l.min(w.position), h.max(w.position))
            })
    }

    /// `G_i (u_i - <u>_i)` of fluid particle `i` with the last coefficients.
    fn g_fluctuation(&self, vel: &[[f64; D]], w: &[f64], i: usize) -> [f64; 3] {
        let g = &self.fields.coef[i].g;
        let f = self.fluctuation(vel, w, i);
        std::array::from_fn(|k| (0..3).map(|j| g[k][j] * f[j]).sum())
    }

    /// Total viscosity `nu + nu_T` of particle `a` (`nu` where no pass writes `nu_T`:
    /// laminar, and the GLM, whose particles carry the turbulent stress themselves).
    #[inline]
    fn total_nu(&self, a: usize) -> f64 {
        match self.fields.nu_t.get(a) {
            None => self.p.nu,
            Some(nu_t) => self.p.nu + nu_t,
        }
    }

    /// The friction velocity of fluid particle `a` (0 away from the walls, where
    /// `fields.u_star` is NaN).
    #[inline]
    fn u_star(&self, a: usize) -> f64 {
        let us = self.fields.u_star[a];
        if us.is_nan() {
            0.0
        } else {
            us
        }
    }

    /// Whether fluid particle `a`'s kernel support reaches its nearer wall.
    #[inline]
    fn is_near_wall(&self, a: usize) -> bool {
        self.fields.wall[a].1 < self.p.kernel.support()
    }

    /// Run the field passes at state `y` (the pair pass aside): the per-particle fields
    /// of [`Self::fields`] are then those of `y`.
    pub fn field_passes(&mut self, y: &[f64]) {
        for k in 0..self.passes.len() {
            self.run_pass(self.passes[k], y);
        }
    }

    /// Run field pass `pass` at state `y` alone, on the store as the earlier passes left
    /// it ([`Pass::PairForces`] is [`Self::pair_rates`]'s): what `tests/pass_io.rs` runs
    /// to check that a pass reads only what [`Pass::io`] declares.
    pub fn run_pass(&mut self, pass: Pass, y: &[f64]) {
        let n = self.n();
        let (x, rest) = y.split_at(n * D);
        let (u, rho) = rest.split_at(n * D);
        let (pos, vel) = (as_vectors::<D>(x), as_vectors::<D>(u));
        let (rho, w) = rho.split_at(n);
        match pass {
            Pass::DensityPressure => {
                self.cells.build(pos);
                let eos = self.p.eos;
                self.fields
                    .p
                    .par_iter_mut()
                    .zip(rho)
                    .with_min_len(self.grain)
                    .for_each(|(p, &r)| *p = eos.pressure(r));
            }
            Pass::WallFriction => self.wall_friction(pos, vel),
            Pass::VelocityGradient => self.velocity_gradient(vel, rho),
            Pass::EddyViscosity => self.eddy_viscosity(pos, vel),
            Pass::MeanFields => match self.closure.langevin().map(|l| l.mean) {
                Some(MeanKind::Slab) => self.slab_means(pos, rho),
                Some(MeanKind::EnsembleKernel) => self.ensemble_means(pos, vel, rho, w),
                _ => self.kernel_means(vel, rho, w),
            },
            Pass::WallMeans => self.wall_means(vel, rho, w),
            Pass::LangevinCoefficients => self.langevin_coefficients(),
            Pass::PairForces => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pass_reads_the_state_or_what_an_earlier_pass_wrote() {
        let state = Field::STATE;
        for wall in [
            None,
            Some(WallFunction::Stress),
            Some(WallFunction::Paper),
            Some(WallFunction::Reflection),
        ] {
            for langevin in [false, true] {
                if langevin && wall.is_none() {
                    continue;
                }
                let mut written: Vec<Field> = state.to_vec();
                for pass in Pass::list(wall, langevin) {
                    let (reads, writes) = pass.io(wall, langevin);
                    for r in reads {
                        assert!(
                            written.contains(r),
                            "{} reads {} before any pass writes it ({wall:?}, GLM {langevin})",
                            pass.name(),
                            r.name()
                        );
                    }
                    written.extend(writes);
                }
            }
        }
    }
}

#[cfg(test)]
mod store_tests {
    use super::*;

    /// The store holds what the pass list writes, and nothing else: a laminar system the
    /// pressure alone, the eddy-viscosity channel no GLM fields, the GLM no `nu_T`.
    #[test]
    fn the_field_store_holds_what_the_passes_write() {
        let store = |wall: Option<WallFunction>, langevin: bool| {
            let written = Pass::written(&Pass::list(wall, langevin), wall, langevin);
            Fields::<2>::for_writes(10, &written)
        };
        let lam = store(None, false);
        assert_eq!(lam.p.len(), 10);
        assert_eq!(lam.bytes_per_particle(10), 8);
        let ev = store(Some(WallFunction::Stress), false);
        assert_eq!(
            (ev.nu_t.len(), ev.u_star.len(), ev.grad_u.len()),
            (10, 10, 10)
        );
        assert!(ev.mean_u.is_empty() && ev.coef.is_empty());
        let glm = store(Some(WallFunction::Reflection), true);
        assert_eq!(
            (glm.mean_u.len(), glm.coef.len(), glm.u_star.len()),
            (10, 10, 10)
        );
        assert!(glm.nu_t.is_empty() && glm.grad_u.is_empty());
        assert!(glm.u_star.iter().all(|u| u.is_nan()));
    }
}
