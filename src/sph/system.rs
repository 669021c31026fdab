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
use super::langevin::{EnsembleCloud, LangevinFields, SlabMean};
use super::neighbours::{Around, KeepAt, Kept, PairRecorder, Recording, Search, CHUNK};
use super::operators::*;
use super::turbulence::{TurbulenceFields, WallFunction, WallModel};
use super::{as_vectors, as_vectors_mut, CellList, Kernel, Tait, Wall};
use crate::closure::M3;
use crate::config::{MeanKind, ViscousForm};
use crate::sde::{SdeSystem, Split, StepError};
use rayon::prelude::*;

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
    /// The per-particle eddy viscosity and wall fields (empty in a laminar run).
    pub fields: TurbulenceFields,
    /// Per fluid particle: its nearer wall and the distance to it (empty in a laminar
    /// run). A particle is near-wall when its kernel support reaches that wall.
    wall: Vec<(u8, f64)>,
    /// Unit vector along the tangential velocity of near-wall particles.
    tangent: Vec<[f64; D]>,
    /// The velocity gradient of each fluid particle (eq. 7, corrected).
    grad: Vec<[[f64; D]; D]>,
    /// For a wall particle: index of its wall and its distance behind it.
    wall_of: Vec<(u8, f64)>,
    eta2: f64,
    cells: CellList<D>,
    pressure: Vec<f64>,
    /// Drift evaluations so far (neighbour-search builds).
    pub evaluations: u64,
    /// Fluid particles put back above the reflection plane so far ([`SphParams::reflect_at`]).
    pub reflections: u64,
    /// The GLM's per-particle fields (empty without it).
    pub lfields: LangevinFields,
    /// The slab mean profile across members, set by the runner before each step and
    /// between its stages (`model.mean = "slab"`).
    pub slab: Option<SlabMean>,
    /// Every member's fluid particles at the stage being evaluated, set by the runner
    /// (`model.mean = "ensemble-kernel"`).
    pub cloud: Option<std::sync::Arc<EnsembleCloud<D>>>,
    /// State components after the densities: `w'` per particle (GLM in 2-D), else 0.
    extra: usize,
    /// The state whose field passes `linear_part` just ran, for the drift at the same
    /// state that follows it in a stage (the exponential scheme asks for both).
    /// (`fields_fresh`: until the next drift takes them; the buffer is kept.)
    fields_for: Vec<f64>,
    fields_fresh: bool,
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
        let slab_pressure = langevin
            .as_ref()
            .is_some_and(|l| l.pressure == crate::config::PressureKind::Slab);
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
        let mut fields = TurbulenceFields::default();
        let (mut wall, mut tangent, mut grad) = (Vec::new(), Vec::new(), Vec::new());
        if wall_model.is_some() {
            fields = TurbulenceFields {
                nu_t: vec![0.0; n],
                dudy: vec![0.0; n],
                u_star: vec![f64::NAN; n],
            };
            wall = vec![(0, f64::INFINITY); n];
            tangent = vec![[0.0; D]; n];
            grad = vec![[[0.0; D]; D]; n];
        }
        Self {
            p,
            kind,
            passes,
            wall_model,
            fields,
            wall,
            tangent,
            grad,
            wall_of,
            eta2,
            cells,
            pressure: vec![0.0; n],
            evaluations: 0,
            reflections: 0,
            extra: if langevin.is_some() && D == 2 { n } else { 0 },
            lfields: if langevin.is_some() {
                LangevinFields::new(n)
            } else {
                LangevinFields::default()
            },
            closure,
            slab: None,
            cloud: None,
            fields_for: Vec::new(),
            fields_fresh: false,
            pending: None,
            grain: 1,
        }
    }

    pub fn n(&self) -> usize {
        self.kind.len()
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
        &y[y.len() - self.extra..]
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
        let (u, mean) = (self.velocity3(vel, w, i), &self.lfields.mean_u[i]);
        std::array::from_fn(|k| u[k] - mean[k])
    }

    /// The Langevin drift `G_a (u_a - <u>_a)` of fluid particle `a` at `y` (three
    /// components), with the last mean fields and coefficients (zero without the GLM): a
    /// mean operator whose `<u>` is not the mean of the particles it acts on leaves its
    /// sum over the particles non-zero, a momentum source the shear-stress budget counts.
    pub fn langevin_drift(&self, a: usize, y: &[f64]) -> [f64; 3] {
        if self.closure.langevin().is_none() || self.kind[a] != ParticleKind::Fluid {
            return [0.0; 3];
        }
        let (_, vel, _) = self.unpack(y);
        self.g_fluctuation(vel, self.w_prime(y), a)
    }

    /// `G_i (u_i - <u>_i)` of fluid particle `i` with the last coefficients.
    fn g_fluctuation(&self, vel: &[[f64; D]], w: &[f64], i: usize) -> [f64; 3] {
        let g = &self.lfields.coef[i].g;
        let f = self.fluctuation(vel, w, i);
        std::array::from_fn(|k| (0..3).map(|j| g[k][j] * f[j]).sum())
    }

    /// Total viscosity `nu + nu_T` of particle `a`.
    #[inline]
    fn total_nu(&self, a: usize) -> f64 {
        match self.wall_model {
            None => self.p.nu,
            Some(_) => self.p.nu + self.fields.nu_t[a],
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
        self.wall[a].1 < self.p.kernel.support()
    }

    /// The velocity a boundary particle shows fluid particle `a` under the paper's wall
    /// function, and its total viscosity.
    #[inline]
    fn paper_boundary(&self, tm: &WallModel, a: usize) -> ([f64; D], f64) {
        let (speed, nu_t) = tm.paper_boundary(self.u_star(a), self.p.nu);
        let t = &self.tangent[a];
        (std::array::from_fn(|i| speed * t[i]), self.p.nu + nu_t)
    }

    /// Rates of change `(du/dt, drho/dt)` of fluid particle `a`. `TURB` says whether the
    /// system has an eddy-viscosity model: monomorphised, so that the laminar pair loop
    /// carries none of its branches.
    #[inline]
    fn rates<const TURB: bool>(
        &self,
        a: usize,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        rho: &[f64],
        around: impl Around<D>,
    ) -> ([f64; D], f64) {
        let p = &self.p;
        let ra = rho[a];
        let pa2 = self.pressure[a] / (ra * ra);
        let turb = if TURB { self.wall_model.as_ref() } else { None };
        let nu_a = if TURB { self.total_nu(a) } else { p.nu };
        let mut acc = p.body_force;
        let mut drho = 0.0;
        around.each(|b, r, r2, f| {
            if b == a {
                return;
            }
            let (pair, u_cont, u_visc) = self.pair_with(a, b, pa2, nu_a, (pos, vel, rho), turb);
            drho += self.density_pair(ra, pair.rb, &u_cont, &r, f);
            self.pair_acceleration(&mut acc, &pair, &u_visc, &r, r2, f);
        });
        (acc, drho)
    }

    /// [`Self::rates`] of particle `a` (zero for a wall particle).
    #[inline]
    fn particle_rates(
        &self,
        turbulent: bool,
        a: usize,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        rho: &[f64],
        around: impl Around<D>,
    ) -> ([f64; D], f64) {
        match (self.kind[a], turbulent) {
            (ParticleKind::Wall, _) => ([0.0; D], 0.0),
            (_, true) => self.rates::<true>(a, pos, vel, rho, around),
            (_, false) => self.rates::<false>(a, pos, vel, rho, around),
        }
    }

    /// The pair pass over every particle with the pairs `around(a)` visits (kept or
    /// searched): `au`, `arho` get each particle's [`Self::rates`].
    fn pair_pass<A: Around<D>>(
        &self,
        au: &mut [f64],
        arho: &mut [f64],
        (pos, vel, rho): (&[[f64; D]], &[[f64; D]], &[f64]),
        around: impl Fn(usize) -> A + Sync,
    ) {
        let turbulent = self.wall_model.is_some();
        as_vectors_mut::<D>(au)
            .par_iter_mut()
            .zip(arho.par_iter_mut())
            .with_min_len(self.grain)
            .enumerate()
            .for_each(|(i, (acc, dr))| {
                (*acc, *dr) = self.particle_rates(turbulent, i, pos, vel, rho, around(i))
            });
    }

    /// [`Self::pair_pass`] as the first pass after a build that keeps pairs at its first
    /// pass ([`KeepAt::FirstPass`]): it records them as it searches, chunk by chunk.
    fn recording_pair_pass(
        &self,
        au: &mut [f64],
        arho: &mut [f64],
        (pos, vel, rho): (&[[f64; D]], &[[f64; D]], &[f64]),
        rec: &mut PairRecorder,
    ) {
        let turbulent = self.wall_model.is_some();
        let (cells, kernel) = (&self.cells, &self.p.kernel);
        as_vectors_mut::<D>(au)
            .par_chunks_mut(CHUNK)
            .zip(arho.par_chunks_mut(CHUNK))
            .zip(rec.chunks_mut().par_iter_mut())
            .with_min_len(self.grain.div_ceil(CHUNK))
            .enumerate()
            .for_each(|(c, ((acc, dr), chunk))| {
                for j in 0..acc.len() {
                    let a = c * CHUNK + j;
                    if self.kind[a] == ParticleKind::Wall {
                        chunk.skip();
                        (acc[j], dr[j]) = ([0.0; D], 0.0);
                        continue;
                    }
                    let around = Recording {
                        chunk: &mut *chunk,
                        cells,
                        a,
                        kernel,
                    };
                    (acc[j], dr[j]) = self.particle_rates(turbulent, a, pos, vel, rho, around);
                }
            });
    }

    /// `drho/dt` of every fluid particle ([`Self::density_rate`], zero with `frozen`
    /// densities and for wall particles) with the pairs `around(a)` visits.
    fn density_pass<A: Around<D>>(
        &self,
        orho: &mut [f64],
        vel: &[[f64; D]],
        rho: &[f64],
        frozen: bool,
        around: impl Fn(usize) -> A + Sync,
    ) {
        orho.par_iter_mut()
            .with_min_len(self.grain)
            .enumerate()
            .for_each(|(i, d)| {
                *d = if !frozen && self.kind[i] == ParticleKind::Fluid {
                    self.density_rate(i, vel, rho, around(i))
                } else {
                    0.0
                };
            });
    }

    /// What fluid particle `a` (`p_a / rho_a^2 = pa2`, total viscosity `nu_a`) pairs with
    /// in particle `b`: the [`Pair`], the velocity difference continuity acts on and the
    /// one the viscous term acts on (a wall particle's from [`Self::wall_pair`]). The one
    /// place [`Self::rates`] and the diagnostics form a pair.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn pair_with(
        &self,
        a: usize,
        b: usize,
        pa2: f64,
        nu_a: f64,
        (pos, vel, rho): (&[[f64; D]], &[[f64; D]], &[f64]),
        turb: Option<&WallModel>,
    ) -> (Pair, [f64; D], [f64; D]) {
        let (xa, ua, ra) = (&pos[a], &vel[a], rho[a]);
        let (rb, pb2, u_cont, u_visc, nu_ab) = match self.kind[b] {
            ParticleKind::Fluid => {
                let mut du = [0.0; D];
                for i in 0..D {
                    du[i] = ua[i] - vel[b][i];
                }
                let nu_ab = match turb {
                    None => self.p.nu,
                    Some(tm) => tm.pair_viscosity.mean(nu_a, self.total_nu(b)),
                };
                (rho[b], self.pressure[b] / (rho[b] * rho[b]), du, du, nu_ab)
            }
            ParticleKind::Wall => {
                let (uv, nu_ab, pb2) = self.wall_pair(a, xa, ua, pa2, nu_a, b, turb);
                (ra, pb2, *ua, uv, nu_ab)
            }
        };
        (
            Pair {
                pa2,
                pb2,
                ra,
                rb,
                nu_ab,
            },
            u_cont,
            u_visc,
        )
    }

    /// One pair's pressure (eq. 4) and viscous term (eq. 2 or Morris's) added to `acc`,
    /// the viscous one acting on the velocity difference `u_visc`.
    #[inline]
    fn pair_acceleration(
        &self,
        acc: &mut [f64; D],
        q: &Pair,
        u_visc: &[f64; D],
        r: &[f64; D],
        r2: f64,
        f: f64,
    ) {
        let m = self.p.mass;
        let mut cr = pressure_pair(m, q.pa2, q.pb2, f);
        match self.p.viscous_form {
            ViscousForm::Monaghan => {
                cr += viscous_pair_monaghan(m, q.nu_ab, q.ra, q.rb, u_visc, r, r2, self.eta2, f);
            }
            ViscousForm::Morris => {
                let cu = viscous_pair_morris(m, q.nu_ab, q.ra, q.rb, r2, self.eta2, f);
                for i in 0..D {
                    acc[i] += cu * u_visc[i];
                }
            }
        }
        for i in 0..D {
            acc[i] += cr * r[i];
        }
    }

    /// What fluid particle `a` (at `xa`, velocity `ua`, `p_a / rho_a^2 = pa2`, total
    /// viscosity `nu_a`) sees of wall particle `b`: the velocity difference its viscous
    /// term acts on, the pair viscosity, and `p_b / rho_b^2` (the wall treatments of
    /// eq. 8, the stress wall function and the reflection; Morris's extrapolation for
    /// the laminar channel).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn wall_pair(
        &self,
        a: usize,
        xa: &[f64; D],
        ua: &[f64; D],
        pa2: f64,
        nu_a: f64,
        b: usize,
        turb: Option<&WallModel>,
    ) -> ([f64; D], f64, f64) {
        let p = &self.p;
        let (w, d_b) = self.wall_of[b];
        let d_a = p.walls[w as usize].distance(xa);
        let (uv, nu_ab) = match turb.map(|t| (t, t.wall_function)) {
            None => {
                let beta = Wall::beta(d_a, d_b, p.beta_max);
                (std::array::from_fn(|i| beta * ua[i]), p.nu)
            }
            Some((_, WallFunction::Stress)) => {
                // The velocity difference that makes this pair's viscous
                // force carry the wall stress u*^2 across d_a + d_b.
                let us = self.u_star(a);
                let g = us * us / nu_a * (d_a + d_b);
                let t = &self.tangent[a];
                (std::array::from_fn(|i| g * t[i]), nu_a)
            }
            // Pressure only: the reflection at y_p carries the wall stress.
            Some((_, WallFunction::Reflection)) => ([0.0; D], nu_a),
            Some((tm, WallFunction::Paper)) => {
                let (ub, nu_b) = self.paper_boundary(tm, a);
                let du = std::array::from_fn(|i| ua[i] - ub[i]);
                (du, tm.pair_viscosity.mean(nu_a, nu_b))
            }
        };
        let pb2 = if p.wall_tension { pa2 } else { pa2.max(0.0) };
        (uv, nu_ab, pb2)
    }

    /// The acceleration of fluid particle `a` by its wall particles alone (their pressure
    /// and viscous pairs of [`Self::rates`]), at `y` with the fields of the last
    /// evaluation: the momentum the wall takes from the fluid inside its kernel support,
    /// which the GLM's shear-stress budget counts (docs/output.md).
    pub fn wall_acceleration(&self, a: usize, y: &[f64]) -> [f64; D] {
        if !self.cells.is_built() {
            return [0.0; D]; // before the first evaluation
        }
        let p = &self.p;
        let (pos, vel, rho) = self.unpack(y);
        let (xa, ua, ra) = (&pos[a], &vel[a], rho[a]);
        let pa2 = self.pressure[a] / (ra * ra);
        let (turb, nu_a) = (self.wall_model.as_ref(), self.total_nu(a));
        let mut acc = [0.0; D];
        // The walls stand still, so the cells of the last evaluation hold them where
        // they are.
        self.cells.for_each_neighbour(xa, |b, r, r2| {
            if self.kind[b] != ParticleKind::Wall {
                return;
            }
            let f = p.kernel.grad_factor(r2.sqrt());
            let (uv, nu_ab, pb2) = self.wall_pair(a, xa, ua, pa2, nu_a, b, turb);
            let pair = Pair {
                pa2,
                pb2,
                ra,
                rb: ra,
                nu_ab,
            };
            self.pair_acceleration(&mut acc, &pair, &uv, &r, r2, f);
        });
        acc
    }

    /// The streamwise momentum flux the particles' pair forces carry across each plane
    /// `y = planes[k]`, per unit mass and area (a kinematic shear stress, m^2/s^2): for
    /// every pair with one particle below the plane and one above, the x-force on the
    /// lower one from the upper (pressure and viscous term of [`Self::rates`], the wall
    /// pairs' as the wall treatment sets them: the stress wall function's pairs carry
    /// `u*^2`), over `rho_0` and the plane's area (the periodic length, times the depth
    /// in 3-D). In a steady channel it is `u*^2 (1 - y/e)` whatever the particles'
    /// arrangement: the momentum the particles exchange, where `(nu + nu_T) du/dy` of
    /// each particle is only an estimate of it. Uses the fields of the last evaluation.
    pub fn pair_shear_flux(&self, y: &[f64], planes: &[f64]) -> Vec<f64> {
        let mut flux = vec![0.0; planes.len()];
        if !self.cells.is_built() {
            return flux;
        }
        let p = &self.p;
        let (pos, vel, rho) = self.unpack(y);
        let turb = self.wall_model.as_ref();
        let area: f64 = (0..D)
            .filter(|&d| d != 1)
            .map(|d| p.period[d].unwrap_or(1.0))
            .product();
        let scale = p.mass / (p.eos.rho0 * area);
        for a in 0..self.n() {
            if self.kind[a] != ParticleKind::Fluid {
                continue;
            }
            let (xa, ra) = (&pos[a], rho[a]);
            let pa2 = self.pressure[a] / (ra * ra);
            let nu_a = self.total_nu(a);
            self.cells.for_each_neighbour(xa, |b, r, r2| {
                if b == a {
                    return;
                }
                let yb = xa[1] - r[1];
                let fluid = self.kind[b] == ParticleKind::Fluid;
                // A fluid pair is counted once, from its lower particle.
                if fluid && yb <= xa[1] {
                    return;
                }
                let (lo, hi) = if yb > xa[1] { (xa[1], yb) } else { (yb, xa[1]) };
                if !planes.iter().any(|&q| lo < q && q < hi) {
                    return;
                }
                let f = p.kernel.grad_factor(r2.sqrt());
                let (pair, _, u_visc) = self.pair_with(a, b, pa2, nu_a, (pos, vel, rho), turb);
                let mut acc = [0.0; D];
                self.pair_acceleration(&mut acc, &pair, &u_visc, &r, r2, f);
                // The force on the lower particle from the upper: `a`'s own when `a` is
                // below, the reaction on the wall particle when the wall is below.
                let sign = if yb > xa[1] { 1.0 } else { -1.0 };
                for (k, &q) in planes.iter().enumerate() {
                    if lo < q && q < hi {
                        flux[k] += sign * scale * acc[0];
                    }
                }
            });
        }
        flux
    }

    /// One pair's share of `drho_a/dt`: continuity (eq. 3) with the velocity difference
    /// `du` (a wall particle stands at rest and at `rho_a`), and the delta-SPH density
    /// diffusion `2 delta h c0 V_b (rho_a - rho_b) f` (Molteni & Colagrossi 2009).
    #[inline]
    fn density_pair(&self, ra: f64, rb: f64, du: &[f64; D], r: &[f64; D], f: f64) -> f64 {
        let p = &self.p;
        let mut d = continuity_pair(p.mass, du, r, f);
        if p.density_diffusion > 0.0 {
            d += 2.0 * p.density_diffusion * p.kernel.h * p.eos.c0 * p.mass / rb * (ra - rb) * f;
        }
        d
    }

    /// `drho/dt` of fluid particle `a` alone (the density pairs of [`Self::rates`]), for
    /// the position-like half of the kick–drift–kick splitting.
    #[inline]
    fn density_rate(&self, a: usize, vel: &[[f64; D]], rho: &[f64], around: impl Around<D>) -> f64 {
        let (ua, ra) = (&vel[a], rho[a]);
        let pair = |b: usize, r: &[f64; D], f: f64| match self.kind[b] {
            ParticleKind::Fluid => {
                let du = std::array::from_fn(|i| ua[i] - vel[b][i]);
                self.density_pair(ra, rho[b], &du, r, f)
            }
            ParticleKind::Wall => self.density_pair(ra, ra, ua, r, f),
        };
        let mut drho = 0.0;
        around.each(|b, r, _, f| {
            if b != a {
                drho += pair(b, &r, f);
            }
        });
        drho
    }

    /// Pass [`Pass::WallFriction`]: each fluid particle's nearer wall, and `u*` and the
    /// flow direction of those whose kernel support reaches it.
    fn wall_friction(&mut self, pos: &[[f64; D]], vel: &[[f64; D]]) {
        let Some(tm) = self.wall_model.as_ref() else {
            return;
        };
        let (nu, law, support) = (self.p.nu, tm.law, self.p.kernel.support());
        let walls = &self.p.walls;
        let kind = &self.kind;
        // Under the GLM the log law sees the particle's mean velocity, not its own.
        let mean_u = self.closure.langevin().map(|_| &self.lfields.mean_u);
        self.wall
            .par_iter_mut()
            .zip(self.fields.u_star.par_iter_mut())
            .zip(self.tangent.par_iter_mut())
            .with_min_len(self.grain)
            .enumerate()
            .for_each(|(i, ((wall, us), t))| {
                *us = f64::NAN;
                if kind[i] != ParticleKind::Fluid {
                    return;
                }
                *wall = walls
                    .iter()
                    .enumerate()
                    .map(|(k, w)| (k as u8, w.distance(&pos[i])))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or((0, f64::INFINITY));
                if wall.1 >= support {
                    return;
                }
                let mut ut = match mean_u {
                    Some(m) => std::array::from_fn(|c| m[i][c]),
                    None => vel[i],
                };
                ut[walls[wall.0 as usize].axis] = 0.0;
                let speed = ut.iter().map(|c| c * c).sum::<f64>().sqrt();
                *t = if speed > 0.0 {
                    std::array::from_fn(|k| ut[k] / speed)
                } else {
                    [0.0; D]
                };
                *us = law.friction_velocity(speed, wall.1, nu);
            });
    }

    /// Pass [`Pass::VelocityGradient`]: the corrected eq. 7 at each fluid particle, over
    /// its fluid neighbours and, under the paper's wall function, the boundary particles
    /// with their wall-function velocity.
    fn velocity_gradient(&mut self, vel: &[[f64; D]], rho: &[f64]) {
        let Some(tm) = self.wall_model.as_ref() else {
            return;
        };
        let this = &*self;
        let m = self.p.mass;
        let grad: Vec<[[f64; D]; D]> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                if this.kind[a] != ParticleKind::Fluid {
                    return [[0.0; D]; D];
                }
                let around = Kept {
                    cells: &this.cells,
                    a,
                };
                corrected_gradient_at(rho, a, &vel[a], around, |b| {
                    match (this.kind[b], tm.wall_function) {
                        (ParticleKind::Fluid, _) => Some((m, vel[b])),
                        // The stress wall function takes near-wall nu_T from the log law.
                        (ParticleKind::Wall, WallFunction::Stress | WallFunction::Reflection) => {
                            None
                        }
                        (ParticleKind::Wall, WallFunction::Paper) => {
                            Some((m, this.paper_boundary(tm, a).0))
                        }
                    }
                })
            })
            .collect();
        self.grad = grad;
    }

    /// Pass [`Pass::EddyViscosity`]: the closure's `nu_T` at each fluid particle from its
    /// gradient and wall distance; under the stress wall function, near-wall particles
    /// take the log-law gradient `u*/(kappa z)` instead.
    fn eddy_viscosity(&mut self) {
        let Some(tm) = self.wall_model.as_ref() else {
            return;
        };
        let this = &*self;
        let out: Vec<(f64, f64)> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                if this.kind[a] != ParticleKind::Fluid {
                    return (0.0, 0.0);
                }
                let (w, z) = this.wall[a];
                if tm.wall_function == WallFunction::Stress && this.is_near_wall(a) {
                    // dU/dy seen from the lower wall is positive, from the upper negative.
                    let (us, sign) = (this.u_star(a), this.p.walls[w as usize].inward);
                    let g = tm.log_law_gradient(us, z);
                    let nu_t = this.closure.nu_t([[0.0, g, 0.0], [0.0; 3], [0.0; 3]], z);
                    return (nu_t, sign * us / (tm.law.kappa * z));
                }
                let g = &this.grad[a];
                let g3 = std::array::from_fn(|i| {
                    std::array::from_fn(|j| if i < D && j < D { g[i][j] } else { 0.0 })
                });
                (this.closure.nu_t(g3, z), g[0][1])
            })
            .collect();
        for (i, (nt, g)) in out.into_iter().enumerate() {
            self.fields.nu_t[i] = nt;
            self.fields.dudy[i] = g;
        }
    }

    /// Values per particle of [`Self::carried`].
    pub const fn carried_len() -> usize {
        3 + 9 + 9 + 3 + 9 + 1 + D + 2
    }

    /// What a GLM system carries from its last evaluation into the next step (the O step
    /// and the reflection use it before any new evaluation): per particle `<u>`,
    /// `grad <u>`, the stress, k, eps, C0, G, u*, the flow tangent and the nearer wall
    /// with its distance. A checkpoint keeps it, so that a resumed run steps exactly as
    /// an uninterrupted one.
    pub fn carried(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.n() * Self::carried_len());
        for i in 0..self.n() {
            let c = &self.lfields.coef[i];
            v.extend(self.lfields.mean_u[i]);
            v.extend(self.lfields.grad[i].iter().flatten());
            v.extend(self.lfields.stress[i].iter().flatten());
            v.extend([c.k, c.eps, c.c0]);
            v.extend(c.g.iter().flatten());
            v.push(self.fields.u_star[i]);
            v.extend(self.tangent[i]);
            v.extend([f64::from(self.wall[i].0), self.wall[i].1]);
        }
        v
    }

    /// Restore [`Self::carried`]; `Err` when its length does not fit this system.
    pub fn restore_carried(&mut self, v: &[f64]) -> Result<(), String> {
        let len = Self::carried_len();
        if v.len() != self.n() * len {
            return Err(format!(
                "{} carried values for {} particles of {len}",
                v.len(),
                self.n()
            ));
        }
        let m3 =
            |s: &[f64]| -> M3 { std::array::from_fn(|i| std::array::from_fn(|j| s[3 * i + j])) };
        for (i, s) in v.chunks_exact(len).enumerate() {
            self.lfields.mean_u[i] = [s[0], s[1], s[2]];
            self.lfields.grad[i] = m3(&s[3..12]);
            self.lfields.stress[i] = m3(&s[12..21]);
            let c = &mut self.lfields.coef[i];
            (c.k, c.eps, c.c0) = (s[21], s[22], s[23]);
            c.g = m3(&s[24..33]);
            self.fields.u_star[i] = s[33];
            self.tangent[i] = std::array::from_fn(|k| s[34 + k]);
            self.wall[i] = (s[34 + D] as u8, s[35 + D]);
        }
        Ok(())
    }

    /// Pass [`Pass::MeanFields`] with the kernel mean (eq. 16, Shepard-normalised over the
    /// fluid neighbours including the particle itself): `<u>` and `<p>`, then the
    /// corrected eq. 7 of `<u>` and the kernel mean of `(u_b - <u>_b)(u_b - <u>_b)^T`.
    /// The particle's own weight in its mean ([`Self::kernel_own_weight`]: `W(0)` against
    /// the sum, 0.246 with Wendland C2 at `h = 1.5 dx` in 2-D, 0.33 in the first row,
    /// whose sum has no wall particles) damps its fluctuation about that mean by that
    /// fraction.
    fn kernel_means(&mut self, vel: &[[f64; D]], rho: &[f64], w: &[f64]) {
        let this = &*self;
        let first: Vec<([f64; 3], f64)> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| match this.kind[a] {
                ParticleKind::Fluid => this.kernel_mean_at(vel, rho, a, false),
                ParticleKind::Wall => ([0.0; 3], this.pressure[a]),
            })
            .collect();
        for (a, &(u, p)) in first.iter().enumerate() {
            if self.kind[a] == ParticleKind::Fluid {
                self.pressure[a] = p;
            }
            self.lfields.mean_u[a] = u;
        }
        // With the paper's boundary particles the means change near the walls first.
        if !self.passes.contains(&Pass::WallMeans) {
            self.kernel_closures(vel, rho, w, false);
        }
    }

    /// Pass [`Pass::WallMeans`]: the kernel mean `<u>` of each fluid particle whose
    /// support reaches a wall taken again with the boundary particles in it, each
    /// carrying the paper's wall-function velocity (eq. 8) for that particle's `u*` (from
    /// the fluid's own mean, [`Pass::WallFriction`]); then `grad <u>` (with the boundary
    /// particles among the neighbours) and the stress about the new means, which
    /// [`Pass::MeanFields`] left to this pass. The stress sums the fluid only: the
    /// boundary particles carry no fluctuation.
    fn wall_means(&mut self, vel: &[[f64; D]], rho: &[f64], w: &[f64]) {
        let this = &*self;
        let near: Vec<Option<[f64; 3]>> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                (this.kind[a] == ParticleKind::Fluid && this.is_near_wall(a))
                    .then(|| this.kernel_mean_at(vel, rho, a, true).0)
            })
            .collect();
        for (a, u) in near.into_iter().enumerate() {
            if let Some(u) = u {
                self.lfields.mean_u[a] = u;
            }
        }
        self.kernel_closures(vel, rho, w, true);
    }

    /// `grad <u>` and the stress of every fluid particle from the means in
    /// `lfields.mean_u` ([`Self::kernel_closure_at`]).
    fn kernel_closures(&mut self, vel: &[[f64; D]], rho: &[f64], w: &[f64], walls: bool) {
        let this = &*self;
        let mean = &self.lfields.mean_u;
        let out: Vec<(M3, M3)> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| match this.kind[a] {
                ParticleKind::Fluid => this.kernel_closure_at(vel, rho, w, a, mean, walls),
                ParticleKind::Wall => ([[0.0; 3]; 3], [[0.0; 3]; 3]),
            })
            .collect();
        for (a, (g, r)) in out.into_iter().enumerate() {
            self.lfields.grad[a] = g;
            self.lfields.stress[a] = r;
        }
    }

    /// Eq. 16 at fluid particle `a`: `<u>_a` (in-plane; `<w> = 0` in 2-D) and `<p>_a` over
    /// its fluid neighbours, and with `walls` its boundary particles in `<u>` with the
    /// paper's wall-function velocity.
    fn kernel_mean_at(
        &self,
        vel: &[[f64; D]],
        rho: &[f64],
        a: usize,
        walls: bool,
    ) -> ([f64; 3], f64) {
        let m = self.p.mass;
        let wall_u = self.boundary_velocity(a, walls);
        let (mut su, mut sp, mut sw, mut swu) = ([0.0; 3], 0.0, 0.0, 0.0);
        self.cells.kept_weighted_pairs_of(a, |b, _, _, wab| {
            let wt = m / rho[b] * wab;
            match (self.kind[b], wall_u) {
                (ParticleKind::Fluid, _) => {
                    let ub = self.velocity3(vel, &[], b);
                    for c in 0..3 {
                        su[c] += wt * ub[c];
                    }
                    sp += wt * self.pressure[b];
                    sw += wt;
                    swu += wt;
                }
                (ParticleKind::Wall, Some(uw)) => {
                    for c in 0..D {
                        su[c] += wt * uw[c];
                    }
                    swu += wt;
                }
                (ParticleKind::Wall, None) => {}
            }
        });
        (su.map(|v| v / swu), sp / sw)
    }

    /// Each fluid particle's own weight in its kernel mean (eq. 16, Shepard-normalised as
    /// [`Self::kernel_mean_at`] normalises it, the paper's boundary particles counted when
    /// the run has them): `(m/rho_a) W(0)` over the sum of `(m/rho_b) W(r_ab)`. NaN for a
    /// wall particle. The mean `<u>_a` leans by this fraction towards the particle's own
    /// velocity, so G relaxes only `1 - w` of its deviation.
    pub fn kernel_own_weight(&mut self, y: &[f64]) -> Vec<f64> {
        let (pos, _, rho) = self.unpack(y);
        if !self.cells.is_built_at(pos) {
            self.cells.build(pos);
        }
        let walls = self.boundary_velocity_possible();
        let m = self.p.mass;
        (0..self.n())
            .map(|a| {
                if self.kind[a] != ParticleKind::Fluid {
                    return f64::NAN;
                }
                let mut sum = 0.0;
                self.cells.for_each_neighbour_of(a, pos, |b, _, r2| {
                    if self.kind[b] == ParticleKind::Fluid || walls {
                        sum += m / rho[b] * self.p.kernel.w(r2.sqrt());
                    }
                });
                m / rho[a] * self.p.kernel.w(0.0) / sum
            })
            .collect()
    }

    /// Whether the paper's boundary particles enter the kernel mean.
    fn boundary_velocity_possible(&self) -> bool {
        self.wall_model
            .as_ref()
            .is_some_and(|tm| tm.wall_function == WallFunction::Paper)
    }

    /// The velocity the paper's boundary particles show fluid particle `a` when `walls`
    /// and the run has them (eq. 8), else None.
    fn boundary_velocity(&self, a: usize, walls: bool) -> Option<[f64; D]> {
        let tm = self.wall_model.as_ref()?;
        (walls && self.boundary_velocity_possible()).then(|| self.paper_boundary(tm, a).0)
    }

    /// At fluid particle `a`, from the neighbours' means `mean`: the corrected eq. 7 of
    /// `<u>` (with `walls`, the boundary particles among the neighbours with their
    /// wall-function velocity) and the kernel mean of `(u_b - <u>_b)(u_b - <u>_b)^T` over
    /// the fluid.
    #[allow(clippy::too_many_arguments)]
    fn kernel_closure_at(
        &self,
        vel: &[[f64; D]],
        rho: &[f64],
        w: &[f64],
        a: usize,
        mean: &[[f64; 3]],
        walls: bool,
    ) -> (M3, M3) {
        let m = self.p.mass;
        let wall_u = self.boundary_velocity(a, walls);
        let mean_d = |b: usize| -> [f64; D] { std::array::from_fn(|c| mean[b][c]) };
        let mean_a = mean_d(a);
        // One gather: eq. 7 of `<u>` and the stress sum, each in the neighbours' order.
        let mut grad = GradientSum::<D, D>::default();
        let (mut r, mut sw) = ([[0.0; 3]; 3], 0.0);
        self.cells.kept_weighted_pairs_of(a, |b, rab, fab, wab| {
            let fluid = self.kind[b] == ParticleKind::Fluid;
            if b != a {
                let u_b = match (fluid, wall_u) {
                    (true, _) => Some(mean_d(b)),
                    (false, uw) => uw,
                };
                if let Some(u_b) = u_b {
                    grad.add_pair(rho[a], &mean_a, m, &u_b, &rab, fab);
                }
            }
            if !fluid {
                return;
            }
            let wt = m / rho[b] * wab;
            let ub = self.velocity3(vel, w, b);
            let f: [f64; 3] = std::array::from_fn(|c| ub[c] - mean[b][c]);
            for i in 0..3 {
                for j in 0..3 {
                    r[i][j] += wt * f[i] * f[j];
                }
            }
            sw += wt;
        });
        let g = grad.corrected();
        let mut g3 = [[0.0; 3]; 3];
        for i in 0..D {
            for j in 0..D {
                g3[i][j] = g[i][j];
            }
        }
        (g3, r.map(|row| row.map(|v| v / sw)))
    }

    /// `<p>_a`, the Shepard-normalised kernel mean (eq. 16) of the pressure over fluid
    /// particle `a`'s fluid neighbours: what the GLM's pressure force is built on.
    fn kernel_pressure(&self, rho: &[f64], a: usize) -> f64 {
        let (mut sp, mut sw) = (0.0, 0.0);
        self.cells.kept_weighted_pairs_of(a, |b, _, _, wab| {
            if self.kind[b] == ParticleKind::Fluid {
                let wt = self.p.mass / rho[b] * wab;
                sp += wt * self.pressure[b];
                sw += wt;
            }
        });
        sp / sw
    }

    /// Pass [`Pass::MeanFields`] with the slab profile the runner set: `<u>`, `d<u>/dy`
    /// and the stress at each particle's height; `<p>` is still the kernel mean (a slab
    /// pressure has no gradient along x and would leave the particles without the
    /// SPH pressure that keeps them apart).
    fn slab_means(&mut self, pos: &[[f64; D]], rho: &[f64]) {
        assert!(
            self.slab.is_some(),
            "the runner sets the slab mean before a step"
        );
        if self.slab_pressure() {
            // No pressure between particles: the mean pressure acts in `drift`.
            self.pressure.iter_mut().for_each(|p| *p = 0.0);
        } else {
            let this = &*self;
            let pressure: Vec<f64> = (0..self.n())
                .into_par_iter()
                .with_min_len(this.grain)
                .map(|a| match this.kind[a] {
                    ParticleKind::Fluid => this.kernel_pressure(rho, a),
                    ParticleKind::Wall => this.pressure[a],
                })
                .collect();
            self.pressure = pressure;
        }
        self.slab_fields(pos);
    }

    /// Whether the pressure force is the slab's mean pressure (`model.pressure = "slab"`).
    fn slab_pressure(&self) -> bool {
        self.closure.langevin().map(|l| l.pressure) == Some(crate::config::PressureKind::Slab)
    }

    /// Pass [`Pass::MeanFields`] with the ensemble kernel: `<p>` the member's own kernel
    /// mean, `<u>`, `grad <u>` and the stress from the least-squares fit over every
    /// member's neighbours ([`EnsembleCloud::fit`]) at the stage being evaluated.
    fn ensemble_means(&mut self, pos: &[[f64; D]], vel: &[[f64; D]], rho: &[f64], w: &[f64]) {
        let cloud = self
            .cloud
            .clone()
            .expect("the runner sets the ensemble cloud before a step");
        let this = &*self;
        let fluid = |b: usize| this.kind[b] == ParticleKind::Fluid;
        let out: Vec<Result<(f64, super::langevin::LocalFit), String>> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                let empty = super::langevin::LocalFit {
                    mean: [0.0; 3],
                    grad: [[0.0; 3]; 3],
                    stress: [[0.0; 3]; 3],
                };
                if !fluid(a) {
                    return Ok((this.pressure[a], empty));
                }
                let p = this.kernel_pressure(rho, a);
                let mut u_ref = this.velocity3(vel, w, a);
                if D == 2 {
                    u_ref[2] = 0.0;
                }
                cloud
                    .fit(&this.p.kernel, &pos[a], &u_ref)
                    .map(|f| (p, f))
                    .ok_or_else(|| {
                        format!(
                            "fluid particle {a} at {:?}: the ensemble kernel's neighbours do not determine the local fit",
                            pos[a]
                        )
                    })
            })
            .collect();
        for (a, r) in out.into_iter().enumerate() {
            match r {
                Ok((p, f)) => {
                    if self.kind[a] == ParticleKind::Fluid {
                        self.pressure[a] = p;
                    }
                    self.lfields.mean_u[a] = f.mean;
                    self.lfields.grad[a] = f.grad;
                    self.lfields.stress[a] = f.stress;
                }
                Err(e) => {
                    self.pending.get_or_insert(e);
                }
            }
        }
    }

    /// Every member's fluid particles, for [`Self::cloud`]: positions, three-component
    /// velocities and volumes of each member state in `members`, in order.
    pub fn ensemble_cloud(&self, members: &[&[f64]]) -> EnsembleCloud<D> {
        let mut cells = CellList::new(self.p.kernel.support(), self.p.lo, self.p.period);
        let (mut pos, mut vel, mut volume) = (Vec::new(), Vec::new(), Vec::new());
        for y in members {
            let (x, u, rho) = self.unpack(y);
            let w = self.w_prime(y);
            for i in 0..self.n() {
                if self.kind[i] == ParticleKind::Fluid {
                    pos.push(x[i]);
                    vel.push(self.velocity3(u, w, i));
                    volume.push(self.p.mass / rho[i]);
                }
            }
        }
        cells.build(&pos);
        EnsembleCloud { cells, vel, volume }
    }

    /// The slab mean's `<u>`, `d<u>/dy` and stress at each fluid particle's height (what
    /// the O step also refreshes, the runner having set this step's profile).
    fn slab_fields(&mut self, pos: &[[f64; D]]) {
        let Some(slab) = self.slab.as_ref() else {
            return;
        };
        for a in 0..self.kind.len() {
            if self.kind[a] == ParticleKind::Fluid {
                let (u, dudy, r) = slab.at(pos[a][1]);
                self.lfields.mean_u[a] = [u, 0.0, 0.0];
                self.lfields.grad[a] = [[0.0, dudy, 0.0], [0.0; 3], [0.0; 3]];
                self.lfields.stress[a] = r;
            }
        }
    }

    /// Pass [`Pass::LangevinCoefficients`]: k, eps, C0 and G at each fluid particle; near
    /// a wall the gradient is the log law's `u*/(kappa z)` (as for the eddy viscosity
    /// under the stress wall function), except with the paper's boundary particles, which
    /// enter eq. 7 themselves ([`Pass::WallMeans`]). A negative C0 is kept for the next `prepare` or
    /// `after_step` to report.
    fn langevin_coefficients(&mut self) {
        let (Some(lm), Some(tm)) = (self.closure.langevin(), self.wall_model.as_ref()) else {
            return;
        };
        let this = &*self;
        let out: Vec<Result<(M3, super::langevin::Coefficients), String>> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                if this.kind[a] != ParticleKind::Fluid {
                    return Ok(([[0.0; 3]; 3], Default::default()));
                }
                let (w, z) = this.wall[a];
                let mut g = this.lfields.grad[a];
                // The paper's boundary particles enter eq. 7 themselves.
                if this.is_near_wall(a) && tm.wall_function != WallFunction::Paper {
                    let (us, sign) = (this.u_star(a), this.p.walls[w as usize].inward);
                    g = [[0.0; 3]; 3];
                    g[0][1] = sign * us / (tm.law.kappa * z);
                }
                lm.coefficients(&g, z, &this.lfields.stress[a])
                    .map(|c| (g, c))
                    .map_err(|e| format!("fluid particle {a} at y = {:.4e} m: {e}", z))
            })
            .collect();
        for (a, r) in out.into_iter().enumerate() {
            match r {
                Ok((g, c)) => {
                    self.lfields.grad[a] = g;
                    self.lfields.coef[a] = c;
                }
                Err(e) => {
                    self.pending.get_or_insert(e);
                }
            }
        }
    }

    /// Turbulent channels: the fluid particles below the plane `y_p` of their nearer wall
    /// ([`SphParams::reflect_at`]) are put back above it (mirrored), and those moving
    /// towards the wall reflected; one that crossed the wall itself within the step stops
    /// the run. The eddy-viscosity channel reflects the velocity specularly (its mean
    /// has no wall-normal part); its particles reach the plane only once their layers
    /// have broken up (docs/validation.md). The GLM reflects the fluctuation: with the
    /// stress and the paper's wall functions specularly (`v' -> -v'`), with
    /// [`WallFunction::Reflection`] by
    /// [`super::turbulence::reflect`] with `alpha = 2 u*^2 / <v'^2>_p` (u* from the log law
    /// at the particle's mean velocity, `<v'^2>` the mean operator's). Kick–drift–kick's
    /// cached forces stay those of the unreflected positions for the (few) particles moved.
    fn reflect(&mut self, y: &mut [f64]) -> Result<(), StepError> {
        let Some(tm) = self.wall_model.as_ref() else {
            return Ok(());
        };
        let y_p = self.p.reflect_at;
        if y_p <= 0.0 {
            return Ok(());
        }
        let glm = self.closure.langevin().is_some();
        let n = self.n();
        let (x, rest) = y.split_at_mut(n * D);
        let pos = as_vectors_mut::<D>(x);
        let vel = as_vectors_mut::<D>(&mut rest[..n * D]);
        for i in 0..n {
            if self.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let Some((w, d)) = self
                .p
                .walls
                .iter()
                .map(|w| (w, w.distance(&pos[i])))
                .min_by(|a, b| a.1.total_cmp(&b.1))
            else {
                continue;
            };
            if d >= y_p {
                continue;
            }
            if d <= 0.0 {
                // Through the wall within one step: a blow-up, not a reflection.
                return Err(left_through(w, i, &pos[i]));
            }
            pos[i][w.axis] += w.inward * 2.0 * (y_p - d);
            self.reflections += 1;
            // The eddy-viscosity channel's mean flow has no wall-normal velocity.
            let mean_n = if glm {
                self.lfields.mean_u[i][w.axis.min(2)]
            } else {
                0.0
            };
            let v_in = w.inward * (vel[i][w.axis] - mean_n);
            if v_in >= 0.0 {
                continue;
            }
            let alpha = match tm.wall_function {
                WallFunction::Reflection => {
                    let us = self.fields.u_star[i];
                    let vv = self.lfields.stress[i][w.axis.min(2)][w.axis.min(2)];
                    if vv.is_nan() || vv <= 0.0 || us.is_nan() {
                        return Err(StepError::new(format!(
                            "fluid particle {i} crossed the reflection plane y_p = {y_p:.3e} m with <v'^2>_p = {vv:.3e} and u* = {us:.3e}: the reflection coefficient 2 u*^2/<v'^2>_p is undefined"
                        )));
                    }
                    2.0 * us * us / vv
                }
                _ => 0.0,
            };
            let t = self.tangent[i];
            let (_, v_out) = super::turbulence::reflect(0.0, v_in, alpha);
            vel[i][w.axis] = mean_n + w.inward * v_out;
            for k in 0..D {
                if k != w.axis {
                    vel[i][k] += alpha * v_in * t[k];
                }
            }
        }
        Ok(())
    }

    /// Run the field passes at state `y` (the pair pass aside): the per-particle fields
    /// of [`Self::fields`] are then those of `y`.
    pub fn field_passes(&mut self, y: &[f64]) {
        let n = self.n();
        let (x, rest) = y.split_at(n * D);
        let (u, rho) = rest.split_at(n * D);
        let (pos, vel) = (as_vectors::<D>(x), as_vectors::<D>(u));
        let (rho, w) = rho.split_at(n);
        for k in 0..self.passes.len() {
            match self.passes[k] {
                Pass::DensityPressure => {
                    self.cells.build(pos);
                    let eos = self.p.eos;
                    self.pressure
                        .par_iter_mut()
                        .zip(rho)
                        .with_min_len(self.grain)
                        .for_each(|(p, &r)| *p = eos.pressure(r));
                }
                Pass::WallFriction => self.wall_friction(pos, vel),
                Pass::VelocityGradient => self.velocity_gradient(vel, rho),
                Pass::EddyViscosity => self.eddy_viscosity(),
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
}

impl<const D: usize> SdeSystem for SphSystem<D> {
    fn dim(&self) -> usize {
        self.n() * (2 * D + 1) + self.extra
    }

    fn set_inner_parallel(&mut self, on: bool) {
        self.grain = if on { 1 } else { self.n().max(1) };
        self.cells.set_grain(self.grain);
    }

    fn has_diffusion(&self) -> bool {
        self.closure.langevin().is_some()
    }

    fn prepare(&mut self, _t: f64, _y: &[f64], _stage: crate::sde::Stage) -> Result<(), StepError> {
        match self.pending.take() {
            Some(e) => Err(StepError::new(e)),
            None => Ok(()),
        }
    }

    /// Three increments per particle (`u`, `v`, and `w` or `w'`), in particle order; the
    /// O step of a wall particle ignores its three.
    fn noise_dim(&self) -> usize {
        3 * self.n()
    }

    /// Increment `3i + c` drives particle `i`'s velocity component `c` (in 2-D, `c = 2`
    /// its `w'`), as in the O step.
    fn noise_component(&self, j: usize) -> usize {
        let (n, i, c) = (self.n(), j / 3, j % 3);
        if c < D {
            n * D + i * D + c
        } else {
            n * (2 * D + 1) + i
        }
    }

    /// The O step's blocks: each fluid particle's `u' = u - <u>` (with `w'` in 2-D) under
    /// its own `du' = G u' dt + sqrt(C0 eps) dW`, `<u>`, G, C0 and eps frozen at the last
    /// evaluation (the slab profile refreshed to this step's positions), driven by the
    /// particle's three increments `xi[3i..3i + 3]`; the integrator takes the exact step
    /// ([`crate::sde::split::ou_step`]).
    fn ou_blocks(
        &mut self,
        _t: f64,
        y: &[f64],
    ) -> Result<Option<crate::sde::split::OuBlocks>, StepError> {
        if self.closure.langevin().is_none() {
            return Err(StepError::new("this SPH system has no Langevin model"));
        }
        let n = self.n();
        if self.closure.langevin().map(|l| l.mean) == Some(MeanKind::Slab) {
            let pos: Vec<[f64; D]> = as_vectors::<D>(&y[..n * D]).to_vec();
            self.slab_fields(&pos);
            self.langevin_coefficients();
            if let Some(e) = self.pending.take() {
                return Err(StepError::new(e));
            }
        }
        let fluid: Vec<usize> = (0..n)
            .filter(|&i| self.kind[i] == ParticleKind::Fluid)
            .collect();
        let coef = &self.lfields.coef;
        Ok(Some(crate::sde::split::OuBlocks {
            comps: fluid
                .iter()
                .map(|&i| std::array::from_fn(|c| self.noise_component(3 * i + c)))
                .collect(),
            mean: fluid.iter().map(|&i| self.lfields.mean_u[i]).collect(),
            g: fluid.iter().map(|&i| coef[i].g).collect(),
            q: fluid.iter().map(|&i| coef[i].c0 * coef[i].eps).collect(),
            xi_at: fluid.iter().map(|&i| 3 * i).collect(),
            grain: self.grain,
        }))
    }

    /// The SPH forces and, with the GLM, the Langevin drift `G_a (u_a - <u>_a)` of each
    /// fluid particle (eq. 15) on its velocity and `w'`: the whole drift, for the schemes
    /// other than kick–drift–kick.
    fn drift(&mut self, t: f64, y: &[f64], a: &mut [f64]) {
        self.kick_rates(t, y, a);
        if self.closure.langevin().is_none() {
            return;
        }
        let n = self.n();
        let (_, rest) = y.split_at(n * D);
        let (u, rest) = rest.split_at(n * D);
        let (uv, wv) = (as_vectors::<D>(u), &rest[n..]);
        let (_, arest) = a.split_at_mut(n * D);
        let (au, arest) = arest.split_at_mut(n * D);
        let aw = &mut arest[n..];
        for i in 0..n {
            if self.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let r = self.g_fluctuation(uv, wv, i);
            for (k, rk) in r.into_iter().enumerate() {
                if k < D {
                    au[i * D + k] += rk;
                } else {
                    aw[i] += rk;
                }
            }
        }
    }

    /// The noise `sqrt(C0 eps)` of eq. 15 on each fluid particle's velocity and `w'`.
    fn diffusion(&mut self, _t: f64, _y: &[f64], b: &mut [f64]) {
        let n = self.n();
        b.iter_mut().for_each(|v| *v = 0.0);
        if self.closure.langevin().is_none() {
            return;
        }
        let w0 = n * (2 * D + 1);
        for i in 0..n {
            if self.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let c = &self.lfields.coef[i];
            let s = (c.c0 * c.eps).max(0.0).sqrt();
            for k in 0..D {
                b[n * D + i * D + k] = s;
            }
            if D == 2 {
                b[w0 + i] = s;
            }
        }
    }

    /// With the GLM: each particle's velocity block (`D x D`) with its own G, and in 2-D
    /// its `w'` (`1 x 1`), the SPH forces, `-G <u>` and the positions the remainder; the
    /// exponential scheme steps each particle's fluctuation exactly. None without it.
    fn linear_part(&mut self, _t: f64, y: &[f64]) -> Option<crate::sde::LinearPart> {
        use crate::sde::{BlockGroup, LinearPart};
        self.closure.langevin()?;
        let n = self.n();
        self.field_passes(y);
        self.fields_for.clear();
        self.fields_for.extend_from_slice(y);
        self.fields_fresh = true;
        let fluid = |i: usize| self.kind[i] == ParticleKind::Fluid;
        let mut a = Vec::with_capacity(n * D * D);
        for i in 0..n {
            let g = &self.lfields.coef[i].g;
            for k in 0..D {
                for j in 0..D {
                    a.push(if fluid(i) { g[k][j] } else { 0.0 });
                }
            }
        }
        let mut groups = vec![BlockGroup {
            k: D,
            start: n * D,
            count: n,
            a,
        }];
        if D == 2 {
            groups.push(BlockGroup {
                k: 1,
                start: n * (2 * D + 1),
                count: n,
                a: (0..n)
                    .map(|i| {
                        if fluid(i) {
                            self.lfields.coef[i].g[2][2]
                        } else {
                            0.0
                        }
                    })
                    .collect(),
            });
        }
        Some(LinearPart {
            groups,
            has_remainder: true,
            shared_noise: None,
        })
    }

    /// The SPH forces: the velocity rates the splitting kicks with (its O step takes the
    /// Langevin drift and noise exactly).
    fn kick_rates(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        self.evaluations += 1;
        let n = self.n();
        let fresh = std::mem::take(&mut self.fields_fresh) && self.fields_for == y;
        if !fresh {
            self.field_passes(y);
        }
        let (pos, vel, rho) = self.unpack(y);
        let (ax, rest) = a.split_at_mut(n * D);
        let (au, arho) = rest.split_at_mut(n * D);
        // w' changes only in the O step.
        let (arho, aw) = arho.split_at_mut(n);
        aw.iter_mut().for_each(|v| *v = 0.0);
        // dx/dt = u for fluid; walls are fixed.
        ax.copy_from_slice(&y[n * D..2 * n * D]);
        let mut recorder = self.cells.recorder();
        let this = &*self;
        as_vectors_mut::<D>(ax)
            .par_iter_mut()
            .zip(&this.kind)
            .with_min_len(this.grain)
            .filter(|(_, k)| **k == ParticleKind::Wall)
            .for_each(|(v, _)| *v = [0.0; D]);
        let (cells, kernel, state) = (&this.cells, &this.p.kernel, (pos, vel, rho));
        match recorder.as_mut() {
            Some(rec) => this.recording_pair_pass(au, arho, state, rec),
            None if cells.has_pairs() => this.pair_pass(au, arho, state, |a| Kept { cells, a }),
            None => this.pair_pass(au, arho, state, |a| Search {
                cells,
                p: &pos[a],
                kernel,
            }),
        }
        if let Some(rec) = recorder {
            self.cells.recorded(rec);
        }
        if self.slab_pressure() {
            // The particles are samples of the flow's PDF, not fluid volumes: their SPH
            // density would only wander (continuity of random velocities), and no force
            // reads it; each keeps rho_0, and the mean pressure of the slab acts instead.
            let slab = self.slab.as_ref().expect("the runner sets the slab mean");
            for (i, acc) in as_vectors_mut::<D>(au).iter_mut().enumerate() {
                if self.kind[i] == ParticleKind::Fluid {
                    acc[1] += slab.accel_at(pos[i][1]);
                    arho[i] = 0.0;
                }
            }
        }
    }

    /// Positions first, then velocities (dummy wall particles have zero velocity and
    /// zero rates, so they stay put under the splitting too).
    fn split(&self) -> Option<Split> {
        let n = self.n();
        Some(Split {
            positions: 0..n * D,
            velocities: n * D..2 * n * D,
        })
    }

    /// `dx/dt = u` and `drho/dt` (continuity and density diffusion) at `y`: the density is
    /// position-like in the splitting, so that the acoustic coupling of density and
    /// velocity is stepped as velocity Verlet (stable to `omega dt` near 2).
    fn position_rates(&mut self, _t: f64, y: &[f64], out: &mut [f64]) {
        let n = self.n();
        let (pos, vel, rho) = self.unpack(y);
        if !self.cells.keeps_pairs() && !self.slab_pressure() {
            // From the next build on, the pair pass and this one share one search.
            self.cells
                .keep_pairs(fluid_flags(&self.kind), self.p.kernel, KeepAt::FirstPass);
        }
        if !self.cells.is_built_at(pos) {
            self.cells.build(pos);
        }
        let (ox, rest) = out.split_at_mut(n * D);
        let (ou, orho) = rest.split_at_mut(n * D);
        let (orho, ow) = orho.split_at_mut(n);
        ow.iter_mut().for_each(|v| *v = 0.0);
        ox.copy_from_slice(&y[n * D..2 * n * D]);
        ou.iter_mut().for_each(|v| *v = 0.0);
        let this = &*self;
        // With the slab's mean pressure no force reads the density: it stays rho_0.
        let frozen = self.slab_pressure();
        let (cells, kernel) = (&this.cells, &this.p.kernel);
        if cells.has_pairs() {
            this.density_pass(orho, vel, rho, frozen, |a| Kept { cells, a });
        } else {
            let around = |a| Search {
                cells,
                p: &pos[a],
                kernel,
            };
            this.density_pass(orho, vel, rho, frozen, around);
        }
    }

    fn after_step(&mut self, _t: f64, y: &mut [f64]) -> Result<(), StepError> {
        if let Some(e) = self.pending.take() {
            return Err(StepError::new(e));
        }
        let n = self.n();
        self.reflect(y)?;
        let (x, rest) = y.split_at_mut(n * D);
        let pos = as_vectors_mut::<D>(x);
        for (i, xi) in pos.iter_mut().enumerate() {
            if self.kind[i] != ParticleKind::Fluid {
                continue;
            }
            for d in 0..D {
                if let Some(l) = self.p.period[d] {
                    xi[d] = self.p.lo[d] + (xi[d] - self.p.lo[d]).rem_euclid(l);
                }
            }
            if xi.iter().any(|v| !v.is_finite()) {
                return Err(StepError::new(format!(
                    "particle {i}: non-finite position {xi:?}"
                )));
            }
            for w in &self.p.walls {
                if w.distance(xi) <= 0.0 {
                    return Err(left_through(w, i, xi));
                }
            }
        }
        let (u, rho) = rest.split_at(n * D);
        let (rho, w) = rho.split_at(n);
        if let Some(i) = w.iter().position(|v| !v.is_finite()) {
            return Err(StepError::new(format!(
                "particle {i}: non-finite out-of-plane fluctuation w' = {}",
                w[i]
            )));
        }
        for (i, v) in as_vectors::<D>(u).iter().enumerate() {
            if v.iter().any(|c| !c.is_finite()) {
                return Err(StepError::new(format!(
                    "particle {i}: non-finite velocity {v:?}"
                )));
            }
        }
        for (i, r) in rho.iter().enumerate() {
            if !(r.is_finite() && *r > 0.0) {
                return Err(StepError::new(format!(
                    "particle {i}: density {r} (must be finite and > 0)"
                )));
            }
        }
        Ok(())
    }
}
