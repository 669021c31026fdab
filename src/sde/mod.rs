//! The generic SDE integrator: `dy = a(t, y) dt + b(t, y) dW`.
//!
//! A [`SdeSystem`] supplies the drift `a`, an optional additive diffusion `b` (diagonal:
//! one independent Wiener increment per component) and, for the exponential scheme, the
//! linear part of its drift. A [`Scheme`] advances it. Schemes know nothing of SPH or of
//! turbulence closures; systems know nothing of schemes.

mod blocks;
pub mod feller;
pub mod linear;
pub mod march;
pub mod noise;
pub mod scheme;
pub mod split;
pub mod together;

pub use linear::LinearStep;
pub use march::march;
pub use noise::Brownian;
pub use scheme::{Integrator, Scheme};
pub use split::Split;

/// The linear part of a drift, `a(y) = A y + c(y)`, with `A` block-diagonal: groups of
/// consecutive `k x k` blocks over ranges of components, each block with its own matrix
/// or one matrix for the whole group (an ensemble of particles sharing their mean
/// fields). `A` is zero on the components outside every group: their drift is all
/// remainder. So the exponential scheme steps each SPH particle's velocity fluctuation
/// with its own G, and the positions and SPH forces beside it as a remainder.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearPart {
    /// Not overlapping, in increasing `start`.
    pub groups: Vec<BlockGroup>,
    /// `false` when the drift is exactly `A y` (no remainder to evaluate).
    pub has_remainder: bool,
    /// The diagonal diffusion amplitudes of one block (`k` values) when every block has
    /// the same ones, as in an ensemble of particles sharing their mean fields. With one
    /// shared matrix over the whole state and no remainder this selects the fused block
    /// path of the exponential scheme, which never calls `diffusion`. The structure
    /// (the groups' ranges and matrix counts, `has_remainder`, `shared_noise` present or
    /// not) must be the same at every stage.
    pub shared_noise: Option<Vec<f64>>,
}

/// `count` blocks of `k` components from component `start`.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockGroup {
    pub k: usize,
    pub start: usize,
    pub count: usize,
    /// Row-major: `k * k` values (one matrix for every block) or `count * k * k` (one
    /// per block).
    pub a: Vec<f64>,
}

impl BlockGroup {
    /// The matrix of block `b`.
    pub fn matrix(&self, b: usize) -> &[f64] {
        let kk = self.k * self.k;
        if self.a.len() == kk {
            &self.a
        } else {
            &self.a[b * kk..(b + 1) * kk]
        }
    }

    /// The components the group covers.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.start..self.start + self.count * self.k
    }
}

impl LinearPart {
    /// One `k x k` matrix `a` (row-major) on every block of `k` components of a state of
    /// `n` components, drift exactly `A y`, noise not declared shared.
    pub fn uniform(k: usize, n: usize, a: Vec<f64>) -> Self {
        assert_eq!(
            n % k,
            0,
            "state length must be a multiple of the block size"
        );
        assert_eq!(a.len(), k * k);
        Self {
            groups: vec![BlockGroup {
                k,
                start: 0,
                count: n / k,
                a,
            }],
            has_remainder: false,
            shared_noise: None,
        }
    }

    /// `(k, A)` when one matrix acts on every block of the whole state of `n` components.
    pub(crate) fn uniform_matrix(&self, n: usize) -> Option<(usize, &[f64])> {
        match self.groups.as_slice() {
            [g] if g.start == 0 && g.count * g.k == n && g.a.len() == g.k * g.k => {
                Some((g.k, &g.a))
            }
            _ => None,
        }
    }

    /// Whether `other` has this structure (ranges, block sizes, matrix counts, remainder
    /// and shared noise declared or not), as the corrector needs.
    pub fn same_structure(&self, other: &Self) -> bool {
        self.has_remainder == other.has_remainder
            && self.shared_noise.is_some() == other.shared_noise.is_some()
            && self.groups.len() == other.groups.len()
            && self.groups.iter().zip(&other.groups).all(|(a, b)| {
                (a.k, a.start, a.count, a.a.len()) == (b.k, b.start, b.count, b.a.len())
            })
    }

    /// Checks the groups against a state of `n` components: in order, not overlapping,
    /// inside the state, matrix counts 1 or `count`.
    pub fn check(&self, n: usize) -> Result<(), StepError> {
        let mut end = 0;
        for g in &self.groups {
            let kk = g.k * g.k;
            if g.k == 0 || g.start < end || g.range().end > n {
                return Err(StepError::new(format!(
                    "the linear part's blocks {:?} overlap or leave the state of {n} components",
                    g.range()
                )));
            }
            if g.a.len() != kk && g.a.len() != g.count * kk {
                return Err(StepError::new(format!(
                    "the linear part's group at {} holds {} values: 1 or {} matrices of {kk}",
                    g.start,
                    g.a.len(),
                    g.count
                )));
            }
            end = g.range().end;
        }
        Ok(())
    }
}

/// Why a step could not be taken; the run stops with this diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct StepError {
    /// What went wrong, naming the particle or quantity.
    pub message: String,
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl StepError {
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// Which stage of a step a [`SdeSystem::prepare`] call belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// The state at the start of a step, or at an output time.
    Start,
    /// A predicted state within the step that started at `from` (the last `Start`).
    Predicted { from: f64 },
}

/// A stochastic (or, without diffusion, ordinary) differential system.
pub trait SdeSystem {
    /// Number of state components.
    fn dim(&self) -> usize;

    /// Called once per stage, before `drift`, `diffusion` and `linear_part` are asked for
    /// at `(t, y)`: the place to compute mean fields (k, P, C0) and to refuse a bad state.
    fn prepare(&mut self, _t: f64, _y: &[f64], _stage: Stage) -> Result<(), StepError> {
        Ok(())
    }

    /// The drift `a(t, y)`, written into `a` (length `dim`).
    fn drift(&mut self, t: f64, y: &[f64], a: &mut [f64]);

    /// Whether the system may spread its own work over threads (default: it does not
    /// parallelise, or decides alone). A driver that runs members in parallel turns it off,
    /// so that there is one level of parallelism ([`together::step`]).
    fn set_inner_parallel(&mut self, _on: bool) {}

    /// `false` makes the system an ODE: no random numbers are drawn at all.
    fn has_diffusion(&self) -> bool {
        false
    }

    /// How many Wiener increments a step draws ([`Brownian`]): one per state component
    /// (the default; the general and block paths need it), or, for a system stepped by the
    /// splitting, as many as its O step uses, in the layout it reads them.
    fn noise_dim(&self) -> usize {
        self.dim()
    }

    /// The state component increment `j` drives on the general and block paths, for a
    /// system that draws fewer than `dim` increments ([`Self::noise_dim`]): so that the
    /// splitting's O step and the other schemes see the same increments. Default: `j`.
    fn noise_component(&self, j: usize) -> usize {
        j
    }

    /// The velocity rates the kick–drift–kick splitting kicks with: the drift less what
    /// its O step ([`Self::ornstein_uhlenbeck`]) takes exactly. The default, the whole
    /// drift, serves every system without an O step.
    fn kick_rates(&mut self, t: f64, y: &[f64], a: &mut [f64]) {
        self.drift(t, y, a)
    }

    /// Additive diagonal diffusion amplitudes `b_i` (length `dim`). Every component has
    /// its increment drawn, so that the normals do not depend on the state; one whose
    /// amplitude is zero ignores it (a step's stages share the first stage's normals).
    fn diffusion(&mut self, _t: f64, _y: &[f64], _b: &mut [f64]) {}

    /// The linear part of the drift, used by the exponential scheme.
    fn linear_part(&mut self, _t: f64, _y: &[f64]) -> Option<LinearPart> {
        None
    }

    /// Where a particle system keeps its positions and velocities, for the
    /// kick–drift–kick splitting ([`Scheme::KickDriftKick`]); `None`: not a particle system.
    fn split(&self) -> Option<Split> {
        None
    }

    /// The rates of the position-like components for the drift ("A") of the splitting,
    /// at `y`: every component outside [`Split::velocities`]. The default covers a system
    /// whose only such components are positions (`dx/dt = u`); a system with others (SPH
    /// density) computes them here. Velocity components of `out` are ignored.
    fn position_rates(&mut self, _t: f64, y: &[f64], out: &mut [f64]) {
        let s = self
            .split()
            .expect("position_rates is asked of particle systems only");
        assert_eq!(
            s.positions.len() + s.velocities.len(),
            y.len(),
            "a system with components other than positions and velocities defines position_rates"
        );
        out[s.positions.clone()].copy_from_slice(&y[s.velocities.clone()]);
    }

    /// The blocks of the splitting's O step at `y` (the coefficients of the last
    /// evaluation, refreshed where the system keeps a mean that moves with the positions):
    /// the integrator takes the exact Ornstein–Uhlenbeck step of each ([`split::ou_step`]).
    /// `None`: the system takes its O step itself ([`Self::ornstein_uhlenbeck`]). The
    /// system keeps the blocks (refilled in place each step: no allocation).
    fn ou_blocks(&mut self, _t: f64, _y: &[f64]) -> Result<Option<&split::OuBlocks>, StepError> {
        Ok(None)
    }

    /// The ensemble's group sums a shared O step took out over `dt`
    /// ([`split::OuBlocks::shared`]), for a system that records its drift as conserved.
    fn shared_groups_taken(&mut self, _total: &[split::GroupSum], _dt: f64) {}

    /// The exact Ornstein–Uhlenbeck step of the velocity fluctuation over `dt` (the "O"
    /// of the BAOAB splitting), from the step's unit normals `xi` ([`Self::noise_dim`] of
    /// them, drawn by the integrator), for a system without [`Self::ou_blocks`]; only a
    /// system with diffusion that is stepped by [`Scheme::KickDriftKick`] is asked for it.
    fn ornstein_uhlenbeck(
        &mut self,
        _t: f64,
        _dt: f64,
        _y: &mut [f64],
        _xi: &[f64],
    ) -> Result<(), StepError> {
        Err(StepError::new(
            "this system has diffusion but no Ornstein–Uhlenbeck step for kick-drift-kick",
        ))
    }

    /// Called after each step with the new state (periodic wrap, blow-up checks).
    fn after_step(&mut self, _t: f64, _y: &mut [f64]) -> Result<(), StepError> {
        Ok(())
    }
}

/// `(a + b) / 2` elementwise: coefficients averaged over a step.
pub(crate) fn midpoint(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(p, q)| 0.5 * (p + q)).collect()
}

/// `sqrt((a^2 + b^2) / 2)` elementwise: the trapezoidal noise intensity of a step, which
/// keeps weak order 2 when the amplitude changes over the step.
pub(crate) fn rms(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter()
        .zip(b)
        .map(|(p, q)| (0.5 * (p * p + q * q)).sqrt())
        .collect()
}

/// What a member's system carries beyond its state from one step into the next, and the
/// counters it keeps: a checkpoint holds both, so that a resumed member steps exactly as
/// an uninterrupted one and reports the same counts.
/// The defaults carry nothing.
pub trait Carries {
    fn carried(&self) -> Vec<f64> {
        Vec::new()
    }
    fn restore_carried(&mut self, v: &[f64]) -> Result<(), String> {
        match v.len() {
            0 => Ok(()),
            n => Err(format!("{n} carried values for a system that carries none")),
        }
    }
    fn counters(&self) -> [u64; 2] {
        [0, 0]
    }
    fn restore_counters(&mut self, _counters: [u64; 2]) {}
}
