//! Plane Poiseuille flow: walls at `y = 0` and `y = W = 2e`, periodic in x (and z in
//! 3-D), driven by a body force `F` along x.
//! - Laminar (Fig. 1): from rest; reference the series of Morris, Fox & Zhu (1997, eq. 21).
//! - Turbulent with the mixing-length model (Fig. 2, eqs. 5-8): reference the 1-D steady
//!   mixing-length channel ([`MixingLengthChannel`]) with the same wall function and cap.

use crate::closure::point::MixingLength;
use crate::closure::wall::LogLaw;
use crate::config::{EnsembleSpec, InitialProfile, Variant, ViscousForm};
use crate::scene::mixing_length::MixingLengthChannel;
use crate::sde::Scheme;
use crate::sph::closure::ParticleClosure;
use crate::sph::langevin::LangevinModel;
use crate::sph::turbulence::{PairViscosity, WallFunction, WallModel};
use crate::sph::{Kernel, KernelKind, ParticleKind, SphParams, SphSystem, Tait, Wall};
use std::f64::consts::PI;

/// The turbulent part of a channel scene.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TurbulentChannel {
    /// The 1-D steady solution at the scene's Re (or body force).
    pub reference: MixingLengthChannel,
    pub wall_function: WallFunction,
    pub pair_viscosity: PairViscosity,
    /// Largest `nu_T` of the 1-D solution (m^2/s), for the viscous step limit.
    pub nu_t_max: f64,
    /// Centreline velocity of the 1-D solution (m/s).
    pub u_centre: f64,
    /// `y+` of the first fluid layer.
    pub first_layer_y_plus: f64,
}

/// Default background pressure of the turbulent channel, as a fraction of `rho_0 c_0^2`:
/// without it the sliding particle layers break up at t = 0.55 s (Re = 64,000, 40 x 40);
/// 0.02 keeps them but costs 1.9 % in the profile (docs/validation.md).
pub const DEFAULT_TURBULENT_BACKGROUND: f64 = 0.002;
/// Default delta-SPH coefficient of the turbulent channel.
pub const DEFAULT_TURBULENT_DENSITY_DIFFUSION: f64 = 0.1;

/// Smallest `y+` of the first fluid layer for the log law to hold there.
pub const MIN_FIRST_LAYER_Y_PLUS: f64 = 30.0;

/// Resolved parameters (defaults are the paper's case).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Poiseuille {
    pub dimension: usize,
    pub nx: usize,
    pub width: f64,
    pub length: f64,
    pub depth: f64,
    pub body_force: f64,
    pub density: f64,
    pub viscosity: f64,
    pub sound_speed: f64,
    pub h_over_dx: f64,
    pub kernel: KernelKind,
    pub viscous_form: ViscousForm,
    pub beta_max: f64,
    pub eta_over_h: f64,
    /// Particle spacing.
    pub dx: f64,
    pub h: f64,
    pub initial: InitialProfile,
    /// Bulk Reynolds number `e U_b / nu` of the steady solution.
    pub reynolds: f64,
    /// The Reynolds number the run aims at: the file's `scene.reynolds` where it gives one
    /// (the solved 1-D channel's is that to rounding), else the scene's.
    #[serde(skip)]
    pub reynolds_target: f64,
    pub turbulent: Option<TurbulentChannel>,
    /// Background pressure as a fraction of `rho_0 c_0^2`.
    pub background_pressure: f64,
    /// delta of the delta-SPH density diffusion.
    pub density_diffusion: f64,
    /// The eddy viscosity reads the mean profile's gradient (`model.eddy_gradient =
    /// "slab"`), not each particle's.
    pub eddy_slab: bool,
    /// The transport-velocity formulation's background pressure, a fraction of `rho_0
    /// c_0^2` (`scene.transport_pressure`; None: none).
    pub transport_pressure: Option<f64>,
    /// The GLM on the particles (`model.variant` slm, lrr-ip or user-g): the paper's
    /// second attempt (Fig. 3).
    #[serde(skip)]
    pub langevin: Option<LangevinModel>,
}

impl Poiseuille {
    pub fn from_spec(spec: &EnsembleSpec) -> Self {
        let s = &spec.scene;
        let m = &spec.model;
        let dimension = s.dimension.unwrap_or(2);
        let nx = s.nx.unwrap_or(40);
        let width = s.width.unwrap_or(0.1);
        let half = 0.5 * width;
        let length = s.length.unwrap_or(width);
        let dx = width / nx as f64;
        let h_over_dx = s.h_over_dx.unwrap_or(1.5);
        let h = h_over_dx * dx;
        let depth = s.depth.unwrap_or_else(|| (4.0 * h / dx).ceil() * dx);
        let viscosity = s.viscosity.unwrap_or(1e-6);
        let turbulent_model = m.variant != Variant::Laminar;
        let langevin = m.variant.is_langevin().then(|| LangevinModel {
            closure: m.closure(),
            mixing: MixingLength {
                kappa: m.kappa.unwrap_or(crate::closure::wall::KAPPA),
                cap: m.mixing_length_cap.unwrap_or(0.2) * half,
            },
            k_from: m.k_from.unwrap_or_default(),
            eps_from: m.epsilon.unwrap_or_default(),
            mean: m.mean.unwrap_or_default(),
            pressure: m.pressure.unwrap_or_default(),
            c0_clip: m.c0_clip.unwrap_or(false),
            // The channel profile's bins: one particle spacing.
            conserve_in: (m.conserve_momentum == Some(true)).then_some(dx),
            leave_one_out: m.leave_one_out.unwrap_or(false),
            log_wall: m.wall_mean == Some(crate::config::WallMean::LogLaw),
            cloud_width: m.cloud_width.unwrap_or(1.0),
            frequency: (m.epsilon == Some(crate::config::EpsFrom::Frequency))
                .then(|| m.carried_frequency())
                .and_then(Result::ok),
        });
        let (body_force, reynolds, turbulent) = if turbulent_model {
            let law = LogLaw::new(
                m.kappa.unwrap_or(crate::closure::wall::KAPPA),
                crate::closure::wall::B,
            );
            let cap = m.mixing_length_cap.unwrap_or(0.2);
            let reference = match (s.reynolds, s.body_force) {
                (_, Some(f)) => {
                    MixingLengthChannel::new(half, viscosity, (f.abs() * half).sqrt(), cap, law)
                }
                (re, None) => MixingLengthChannel::at_reynolds(
                    half,
                    viscosity,
                    cap,
                    law,
                    re.unwrap_or(64_000.0),
                ),
            };
            // The GLM's particles carry the turbulent stress themselves: no nu_T in the
            // viscous term.
            let nu_t_max = if langevin.is_some() {
                0.0
            } else {
                (1..=1000)
                    .map(|i| reference.nu_t(half * i as f64 / 1000.0))
                    .fold(0.0, f64::max)
            };
            let u_centre = reference.velocity(half);
            let re = reference.reynolds();
            let t = TurbulentChannel {
                wall_function: m.wall_function.unwrap_or_default(),
                pair_viscosity: s.pair_viscosity.unwrap_or_default(),
                nu_t_max,
                u_centre,
                first_layer_y_plus: 0.5 * dx * reference.u_star / viscosity,
                reference,
            };
            let f = s.body_force.unwrap_or_else(|| t.reference.body_force());
            (f, re, Some(t))
        } else {
            // Laminar: U_b = F e^2 / (3 nu), Re = e U_b / nu = F e^3 / (3 nu^2).
            let f = match (s.body_force, s.reynolds) {
                (Some(f), _) => f,
                (None, Some(re)) => 3.0 * viscosity * viscosity * re / half.powi(3),
                (None, None) => 2.4e-7,
            };
            (f, f * half.powi(3) / (3.0 * viscosity * viscosity), None)
        };
        // Morris et al. (1997): density variation delta = 1% needs
        // c^2 >= max(U^2, nu U / L, F L) / delta, with L the half width, U the largest
        // velocity and nu the largest total viscosity.
        let (u_max, nu_max) = match &turbulent {
            Some(t) => (t.u_centre, viscosity + t.nu_t_max),
            None => (
                body_force.abs() * width * width / (8.0 * viscosity),
                viscosity,
            ),
        };
        let c2 = (u_max * u_max)
            .max(nu_max * u_max / half)
            .max(body_force.abs() * half)
            / 0.01;
        let sound_speed = s.sound_speed.unwrap_or(c2.sqrt().max(1e-12));
        let initial = s.initial.unwrap_or(if turbulent.is_some() {
            InitialProfile::Solution1d
        } else {
            InitialProfile::Rest
        });
        Self {
            dimension,
            nx,
            width,
            length,
            depth,
            body_force,
            density: s.density.unwrap_or(1000.0),
            viscosity,
            sound_speed,
            h_over_dx,
            kernel: s.kernel.unwrap_or_default(),
            viscous_form: s.viscous_form.unwrap_or_default(),
            beta_max: s.wall_beta_max.unwrap_or(f64::INFINITY),
            eta_over_h: s.eta_over_h.unwrap_or(0.01),
            dx,
            h,
            initial,
            reynolds,
            reynolds_target: s.reynolds.unwrap_or(reynolds),
            background_pressure: s.background_pressure.unwrap_or(
                if turbulent.is_some() && s.transport_pressure.is_none() {
                    DEFAULT_TURBULENT_BACKGROUND
                } else {
                    0.0
                },
            ),
            density_diffusion: s.density_diffusion.unwrap_or(if turbulent.is_some() {
                DEFAULT_TURBULENT_DENSITY_DIFFUSION
            } else {
                0.0
            }),
            eddy_slab: m.eddy_gradient == Some(crate::config::EddyGradient::Slab),
            transport_pressure: s.transport_pressure,
            turbulent,
            langevin,
        }
    }

    /// Why this scene cannot be run, before any computation: a wall function whose first
    /// fluid layer lies below the log layer.
    pub fn check(&self) -> Result<(), (String, String, String)> {
        let Some(t) = &self.turbulent else {
            return Ok(());
        };
        let yp = t.first_layer_y_plus;
        let re_tau = t.reference.re_tau();
        if yp < MIN_FIRST_LAYER_Y_PLUS {
            let nx_max = (re_tau / MIN_FIRST_LAYER_Y_PLUS).floor() as usize;
            let delta_mm = t.reference.delta() * 1e3;
            if nx_max < 4 {
                return Err((
                    "scene.reynolds".into(),
                    format!("{:.4e} (Re_tau = {re_tau:.1})", self.reynolds),
                    format!(
                        "a flow turbulent enough for the wall function: Re_tau >= {} (a first layer at y+ >= {MIN_FIRST_LAYER_Y_PLUS} with scene.nx >= 4); raise scene.reynolds or scene.body_force",
                        4.0 * MIN_FIRST_LAYER_Y_PLUS
                    ),
                ));
            }
            return Err((
                "scene.nx".into(),
                format!("{} (first fluid layer at y+ = {yp:.1}, Re_tau = {re_tau:.0}, delta = 50 nu/u* = {delta_mm:.2} mm)", self.nx),
                format!(
                    "a first layer at y+ >= {MIN_FIRST_LAYER_Y_PLUS} for the wall function: scene.nx <= {nx_max} at this Re, or a higher scene.reynolds"
                ),
            ));
        }
        if 0.5 * self.dx >= t.reference.cap * t.reference.half {
            return Err((
                "scene.nx".into(),
                format!(
                    "{} (first fluid layer above the log layer, y = {:.4} m)",
                    self.nx,
                    0.5 * self.dx
                ),
                format!(
                    "a first layer below the mixing-length cap {} e: scene.nx > {}",
                    t.reference.cap,
                    (1.0 / t.reference.cap).ceil()
                ),
            ));
        }
        Ok(())
    }

    /// The wall treatment of the SPH system, if turbulent.
    pub fn wall_model(&self) -> Option<WallModel> {
        self.turbulent.as_ref().map(|t| WallModel {
            wall_function: t.wall_function,
            law: t.reference.law,
            pair_viscosity: t.pair_viscosity,
        })
    }

    /// The one closure the SPH particles carry: the GLM, the mixing length's eddy
    /// viscosity (eq. 6) or none.
    pub fn particle_closure(&self) -> ParticleClosure {
        match (&self.langevin, &self.turbulent) {
            (Some(l), _) => ParticleClosure::Langevin(Box::new(l.clone())),
            (None, Some(t)) => ParticleClosure::EddyViscosity(MixingLength {
                kappa: t.reference.law.kappa,
                cap: t.reference.cap * t.reference.half,
            }),
            (None, None) => ParticleClosure::Laminar,
        }
    }

    /// Largest total viscosity the run expects, for the step limit: `nu`, or `nu` plus
    /// twice the 1-D solution's largest `nu_T` (room for the transient from the parabola).
    pub fn nu_max(&self) -> f64 {
        self.viscosity + self.turbulent.as_ref().map_or(0.0, |t| 2.0 * t.nu_t_max)
    }

    /// The smallest of the acoustic `h/c0`, viscous `h^2/(2 nu_max)` and body-force
    /// `sqrt(h/F)` limits (Morris et al. 1997), with the largest expected viscosity, and
    /// the density diffusion's `0.25 h/(delta c0)`: delta-SPH is an explicit diffusion of
    /// the density with coefficient `delta h c0`: kick-drift-kick fails from `dt = 0.32
    /// h/(delta c0)` and Heun from 0.35, both run at 0.30 (measured at Re = 10^6, nx = 20,
    /// delta = 0.4-1.0; docs/validation.md). It binds from delta = 0.25 on.
    ///
    /// With the slab's mean pressure (`model.pressure = "slab"`) no SPH pressure acts and
    /// the density is frozen, so the acoustic and density-diffusion limits give way to
    /// the model's own ([`Self::mean_field_step`]).
    pub fn base_step(&self) -> f64 {
        if let Some(dt) = self.mean_field_step() {
            return self.viscous_and_force_limits(dt);
        }
        let h = self.h;
        let mut dt = h / self.sound_speed;
        if self.density_diffusion > 0.0 {
            dt = dt.min(0.25 * h / (self.density_diffusion * self.sound_speed));
        }
        self.viscous_and_force_limits(dt)
    }

    /// `dt` held below the viscous `h^2/(2 nu_max)` and body-force `sqrt(h/F)` limits.
    fn viscous_and_force_limits(&self, mut dt: f64) -> f64 {
        let h = self.h;
        dt = dt.min(0.5 * h * h / self.nu_max());
        if self.body_force != 0.0 {
            dt = dt.min((h / self.body_force.abs()).sqrt());
        }
        dt
    }

    /// The height of the turbulent channel's reflection plane above each wall: a quarter
    /// spacing ([`crate::sph::system::SphParams::reflect_at`]).
    pub fn reflection_plane(&self) -> f64 {
        0.25 * self.dx
    }

    /// The sound speed of the slab's mean pressure: `10 u*`, so that it holds the mean
    /// density uniform to `<v'v'>/c^2` (about 2 %, for `<v'v'>` up to `2 u*^2`).
    pub fn mean_sound_speed(&self) -> f64 {
        10.0 * (self.body_force.abs() * 0.5 * self.width).sqrt()
    }

    /// The base step of a GLM channel under the slab's mean pressure, from the model's
    /// own time scales (SPH acoustics do not enter it): the smallest of
    /// - the mean pressure's fastest wave, two bins long: `1/omega_p`,
    ///   `omega_p = pi c / dy` (`c` = [`Self::mean_sound_speed`], velocity Verlet is
    ///   stable to `omega_p dt = 2`);
    /// - the Langevin frequency at the reflection plane `y_p = dx/4`, `omega = sqrt(C_mu)
    ///   u*/(kappa y_p)` (eq. 17 in the log layer): `1/omega` (the O step is exact for any
    ///   step; this bounds the splitting of the drift across the mean gradient);
    /// - the reflection: a particle just above `y_p` must not pass the wall itself within
    ///   a step, `dt <= y_p / (6 sigma_v)` with `sigma_v^2 = 2 u*^2`, the bound on
    ///   `<v'v'>` the mean sound speed assumes (the log layer's is about 1.5-1.9 u*^2),
    ///   so that 6 standard deviations stay inside.
    ///
    /// None for every other channel.
    pub fn mean_field_step(&self) -> Option<f64> {
        let lm = self.langevin.as_ref()?;
        let t = self.turbulent.as_ref()?;
        if !lm.pressure.is_mean() {
            return None;
        }
        let u_star = t.reference.u_star;
        let y_p = self.reflection_plane();
        let wave = self.dx / (std::f64::consts::PI * self.mean_sound_speed());
        let omega = lm.closure.c_mu.sqrt() * u_star / (t.reference.law.kappa * y_p);
        let reflection = y_p / (6.0 * 2f64.sqrt() * u_star);
        Some(wave.min(1.0 / omega).min(reflection))
    }

    /// The largest `integrator.dt` accepted for `scheme`, measured on the laminar channel
    /// (docs/validation.md): Heun (`weak2`) is stable to 0.8 of [`Self::base_step`] (it
    /// fails at 1.0), forward Euler to 1/8 of it. Kick–drift–kick is stable to 1.0 of it
    /// acoustically (it fails at 1.4), but its region shrinks with viscous damping (the
    /// force at the step's end is taken at a predicted velocity): it also keeps below
    /// `C h^2 / nu_max`, with `C` = 0.11 for the Morris term (it fails at 0.125-0.14) and
    /// 0.028 for eq. 2, whose pair force along `r_ab` damps compression more strongly
    /// (it fails at 0.044 beside the acoustic limit).
    pub fn stable_step_limit(&self, scheme: Scheme) -> f64 {
        let base = self.base_step();
        match scheme {
            Scheme::EulerMaruyama => 0.125 * base,
            Scheme::KickDriftKick => {
                let c = match self.viscous_form {
                    ViscousForm::Morris | ViscousForm::MorrisCorrected => 0.11,
                    ViscousForm::Monaghan => 0.028,
                };
                base.min(c * self.h * self.h / self.nu_max())
            }
            Scheme::Weak2 | Scheme::Exponential => 0.8 * base,
        }
    }

    /// A frozen disordered frame (issue 20): each fluid particle of the 2-D state `y`
    /// moved off its lattice site by a uniform random displacement of up to `a dx` in x
    /// (periodic) and in y (kept half a spacing from the walls), from the stream of
    /// `seed`; the walls stay in place.
    pub fn jitter(&self, kind: &[ParticleKind], y: &mut [f64], a: f64, seed: u64) {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let margin = 0.5 * self.dx;
        for (i, _) in kind
            .iter()
            .enumerate()
            .filter(|(_, k)| **k == ParticleKind::Fluid)
        {
            let dx: f64 = rng.random_range(-1.0..1.0);
            let dy: f64 = rng.random_range(-1.0..1.0);
            y[2 * i] = (y[2 * i] + a * self.dx * dx).rem_euclid(self.length);
            y[2 * i + 1] = (y[2 * i + 1] + a * self.dx * dy).clamp(margin, self.width - margin);
        }
    }

    /// Whether height `y` lies in the region the operators' floor is measured in: beyond
    /// two kernel supports from either wall and, with `core_cut`, below 0.8 e from the
    /// nearer wall (the mixing length's cusp at the centreline).
    pub fn in_operator_region(&self, y: f64, core_cut: bool) -> bool {
        let near = 2.0 * Kernel::new(self.kernel, self.h, self.dimension).support();
        let z = y.min(self.width - y);
        z > near && (!core_cut || z < 0.8 * (0.5 * self.width))
    }

    /// The steady velocity at height `y` (the parabola, or the 1-D mixing-length profile).
    pub fn steady(&self, y: f64) -> f64 {
        match &self.turbulent {
            Some(t) => t.reference.velocity(y),
            None => self.body_force / (2.0 * self.viscosity) * y * (self.width - y),
        }
    }

    /// Bulk velocity of the steady solution.
    pub fn bulk_velocity(&self) -> f64 {
        self.reynolds * self.viscosity / (0.5 * self.width)
    }

    /// The initial velocity at height `y`.
    pub fn initial_velocity(&self, y: f64) -> f64 {
        match self.initial {
            InitialProfile::Rest => 0.0,
            InitialProfile::Solution1d => self.steady(y),
            InitialProfile::Parabolic => {
                let e = 0.5 * self.width;
                1.5 * self.bulk_velocity() * y * (self.width - y) / (e * e)
            }
        }
    }

    /// Steady centreline velocity `F W^2 / (8 nu)`.
    pub fn u_max(&self) -> f64 {
        self.body_force * self.width * self.width / (8.0 * self.viscosity)
    }

    /// Particles along a periodic direction of length `l` (at least one).
    fn count(&self, l: f64) -> usize {
        ((l / self.dx).round() as usize).max(1)
    }

    /// Fluid particles of the lattice [`Self::build`] lays out.
    pub fn fluid_particles(&self) -> usize {
        let depth = if self.dimension == 3 {
            self.count(self.depth)
        } else {
            1
        };
        self.nx * self.count(self.length) * depth
    }

    /// Dummy-wall layers: enough to fill the kernel support.
    pub fn wall_layers(&self) -> usize {
        (2.0 * self.h / self.dx).ceil() as usize
    }

    /// Build the SPH system and its initial state (fluid at rest, `rho = rho_0`).
    pub fn build<const D: usize>(&self) -> (SphSystem<D>, Vec<f64>) {
        assert_eq!(D, self.dimension);
        let nxl = self.count(self.length);
        let nzl = if D == 3 { self.count(self.depth) } else { 1 };
        let length = nxl as f64 * self.dx;
        let depth = nzl as f64 * self.dx;
        let layers = self.wall_layers();
        let mut pos = Vec::new();
        let mut kind = Vec::new();
        let rows: Vec<(f64, ParticleKind)> = (0..layers)
            .rev()
            .map(|j| (-(j as f64 + 0.5) * self.dx, ParticleKind::Wall))
            .chain((0..self.nx).map(|j| ((j as f64 + 0.5) * self.dx, ParticleKind::Fluid)))
            .chain(
                (0..layers).map(|j| (self.width + (j as f64 + 0.5) * self.dx, ParticleKind::Wall)),
            )
            .collect();
        for &(y, k) in &rows {
            for kz in 0..nzl {
                for ix in 0..nxl {
                    let mut p = [0.0; D];
                    p[0] = (ix as f64 + 0.5) * self.dx;
                    p[1] = y;
                    if D == 3 {
                        p[2] = (kz as f64 + 0.5) * self.dx;
                    }
                    pos.push(p);
                    kind.push(k);
                }
            }
        }
        let mut period = [None; D];
        period[0] = Some(length);
        if D == 3 {
            period[2] = Some(depth);
        }
        let mut body_force = [0.0; D];
        body_force[0] = self.body_force;
        let params = SphParams {
            kernel: Kernel::new(self.kernel, self.h, D),
            eos: Tait {
                background: self.background_pressure * self.density * self.sound_speed.powi(2),
                ..Tait::new(self.density, self.sound_speed)
            },
            nu: self.viscosity,
            viscous_form: self.viscous_form,
            beta_max: self.beta_max,
            eta_over_h: self.eta_over_h,
            density_diffusion: self.density_diffusion,
            // The laminar figures were measured with mirrored tension (docs/validation.md).
            wall_tension: self.turbulent.is_none(),
            reflect_at: if self.turbulent.is_some() {
                self.reflection_plane()
            } else {
                0.0
            },
            eddy_slab: self.eddy_slab.then_some(self.dx),
            // The step's half is set by the runner (`SphParams::transport`).
            transport: self
                .transport_pressure
                .map(|f| (f * self.density * self.sound_speed.powi(2), 0.0)),
            body_force,
            mass: self.density * self.dx.powi(D as i32),
            period,
            lo: [0.0; D],
            walls: vec![
                Wall {
                    axis: 1,
                    position: 0.0,
                    inward: 1.0,
                },
                Wall {
                    axis: 1,
                    position: self.width,
                    inward: -1.0,
                },
            ],
        };
        let n = pos.len();
        let vel: Vec<[f64; D]> = pos
            .iter()
            .zip(&kind)
            .map(|(x, k)| {
                let mut u = [0.0; D];
                if *k == ParticleKind::Fluid {
                    u[0] = self.initial_velocity(x[1]);
                }
                u
            })
            .collect();
        let sys = SphSystem::new(
            params,
            &pos,
            kind,
            self.particle_closure(),
            self.wall_model(),
        );
        let y = sys.pack(&pos, &vel, &vec![self.density; n]);
        (sys, y)
    }

    /// The exact start-up velocity (Morris et al. 1997, eq. 21) at height `y`, time `t`.
    pub fn reference(&self, y: f64, t: f64) -> f64 {
        morris_series(self.body_force, self.viscosity, self.width, y, t)
    }
}

/// `u(y, t) = F/(2 nu) y (W - y) - sum_n 4 F W^2 / (nu pi^3 (2n+1)^3)
///            sin(pi y (2n+1)/W) exp(-(2n+1)^2 pi^2 nu t / W^2)`.
pub fn morris_series(f: f64, nu: f64, w: f64, y: f64, t: f64) -> f64 {
    let steady = f / (2.0 * nu) * y * (w - y);
    let mut s = 0.0;
    for n in 0..100_000 {
        let k = (2 * n + 1) as f64;
        let decay = (-k * k * PI * PI * nu * t / (w * w)).exp();
        let term = 4.0 * f * w * w / (nu * PI.powi(3) * k.powi(3)) * (PI * y * k / w).sin() * decay;
        s += term;
        if decay < 1e-17 || (t == 0.0 && n > 20_000) {
            break;
        }
    }
    steady - s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_starts_at_rest_and_ends_parabolic() {
        let (f, nu, w) = (2.4e-7, 1e-6, 0.1);
        let umax = f * w * w / (8.0 * nu);
        for &y in &[0.01, 0.03, 0.05, 0.08] {
            assert!(morris_series(f, nu, w, y, 0.0).abs() < 1e-6 * umax);
            let steady = f / (2.0 * nu) * y * (w - y);
            assert!((morris_series(f, nu, w, y, 1e6) - steady).abs() < 1e-12 * umax);
        }
        // Decay of the slowest mode: centreline deficit at nu t / W^2 = 0.2.
        let t = 0.2 * w * w / nu;
        let deficit = umax - morris_series(f, nu, w, 0.05, t);
        let first = 4.0 * f * w * w / (nu * PI.powi(3)) * (-PI * PI * 0.2f64).exp();
        assert!((deficit - first).abs() < 1e-3 * first, "{deficit} {first}");
    }
}
