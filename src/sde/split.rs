//! The kick–drift–kick splitting for particle systems (velocity Verlet; "BAOAB" when the
//! system has an Ornstein–Uhlenbeck part, Leimkuhler & Matthews 2013):
//!
//! ```text
//! B  u_half = u_n + dt/2 a_n                      a_n: the rates of the last step's end
//! A  q += dt/2 q'(q_n, u_half)                     q: positions and every other
//! O  exact OU step of the velocity over dt           non-velocity component (SPH density)
//! A  q += dt/2 q'(q_n, u_half')                    (O only for a system with diffusion)
//! B  u_{n+1} = u_half' + dt/2 a(q_{n+1}, u*)       u* = u_half' + dt/2 a_n
//! ```
//!
//! The velocity rates (forces) are evaluated once per step, at the end, and serve as the
//! next step's first kick; the position-like rates are asked for at the start positions
//! (for SPH, the continuity sum over the neighbours already found). Density is
//! position-like, not kicked: kicking it like a velocity makes the acoustic coupling of
//! density and velocity a lagged explicit scheme that is unstable for undamped waves at
//! any step (see `docs/validation.md`). A force that depends on velocity (viscosity) is
//! evaluated at the predicted `u*`, O(dt^2) from `u_{n+1}`, which keeps the step second
//! order. The two A half-steps are taken as one with the mean of the two half-step
//! velocities (the same positions; the position-like rates are linear in velocity for
//! SPH continuity). The O step is handed the state with the start positions: its
//! coefficients are the system's (mean fields of the last evaluation), frozen over the
//! step, so where the positions stand does not enter it.

use super::{SdeSystem, Stage, StepError};
use rayon::prelude::*;
use std::ops::Range;

/// The O step of a particle system as blocks of three components: block `b` moves the
/// components `comps[b]` about `mean[b]` under `dx = g[b] (x - mean[b]) dt + sqrt(q[b]) dW`,
/// driven by the step's increments `xi[xi_at[b] .. xi_at[b] + 3]` (an SPH particle's `u`,
/// `v` and `w` or `w'`, with its own G and `C0 eps`).
#[derive(Clone, Debug, Default)]
pub struct OuBlocks {
    pub comps: Vec<[usize; 3]>,
    pub mean: Vec<[f64; 3]>,
    pub g: Vec<[[f64; 3]; 3]>,
    pub q: Vec<f64>,
    pub xi_at: Vec<usize>,
    /// The fewest blocks one parallel task takes (1: rayon's choice; every block: the
    /// caller's thread, when members run in parallel).
    pub grain: usize,
    /// Groups of blocks whose O step conserves their momentum: with `groups > 0`, block `k`
    /// belongs to group `group[k]`, and both parts of its step, the drift part
    /// `(exp(G dt) - I)(x - m)` and the noise part `L xi`, lose the group's mean of each, so
    /// that the step leaves each group's sum of `x` unchanged and only the mean forces
    /// move it. The noise's too: otherwise each group's mean random-walks with nothing in
    /// the step to damp it. The deviations from the group's mean keep the distribution of
    /// an unconstrained step's. Only the components of `conserved` are grouped; the
    /// others take the plain step. `groups = 0` (and `group` empty): no groups.
    pub group: Vec<u32>,
    pub groups: usize,
    /// The components whose group means the step takes out (with `groups > 0`): those
    /// whose mean `m` is estimated from the blocks themselves. A component whose mean is
    /// known (a channel's wall-normal and spanwise means, zero) keeps its drift towards
    /// it, which damps a group's departure from it.
    pub conserved: [bool; 3],
    /// The groups are shared by every member stepped together (the bins of a mean over the
    /// ensemble): the mean taken out is the group's over every member, which
    /// `sde::together` sums between the O step's two halves ([`KickDriftKick::resume`]).
    /// Stepped alone, a member takes out its own.
    pub shared: bool,
    /// Square-root processes stepped with the blocks (a particle's turbulent frequency).
    pub feller: FellerSteps,
}

/// Positive components stepped as square-root processes in the O step
/// ([`super::feller::Feller::step`]): component `comps[k]` under `process[k]`, driven by
/// the increment `xi[xi_at[k]]`.
#[derive(Clone, Debug, Default)]
pub struct FellerSteps {
    pub comps: Vec<usize>,
    pub process: Vec<super::feller::Feller>,
    pub xi_at: Vec<usize>,
}

impl FellerSteps {
    pub fn clear(&mut self) {
        self.comps.clear();
        self.process.clear();
        self.xi_at.clear();
    }

    /// Each process's step (in order: the same bits on any thread count).
    fn step(&self, dt: f64, y: &mut [f64], xi: &[f64]) -> Result<(), StepError> {
        let n = self.comps.len();
        if self.process.len() != n || self.xi_at.len() != n {
            return Err(StepError::new(
                "the O step's square-root processes disagree in length",
            ));
        }
        for k in 0..n {
            let (c, j) = (self.comps[k], self.xi_at[k]);
            if c >= y.len() || j >= xi.len() {
                return Err(StepError::new(format!(
                    "the O step's square-root process {k} leaves the state or the step's increments"
                )));
            }
            y[c] = self.process[k]
                .step(y[c], dt, xi[j])
                .map_err(|e| StepError::new(format!("state component {c}: {e}")))?;
        }
        Ok(())
    }
}

/// The exact step of every block over `dt` with the coefficients frozen:
/// `x = m + exp(G dt) (x - m) + L xi`, `L L^T` the step's covariance
/// ([`super::linear::ou_step3`]); blocks in parallel (each its own, so the same bits on any
/// thread count).
/// `scratch`: the caller's buffers.
pub fn ou_step(
    b: &OuBlocks,
    dt: f64,
    y: &mut [f64],
    xi: &[f64],
    scratch: &mut OuScratch,
) -> Result<(), StepError> {
    check_blocks(b, y, xi)?;
    b.feller.step(dt, y, xi)?;
    let OuScratch { new, parts, sums } = scratch;
    if b.groups > 0 {
        conserving_parts(b, dt, y, xi, parts, sums)?;
        apply_parts(b.conserved, &b.comps, &b.group, parts, sums, y);
        return Ok(());
    }
    let nb = b.comps.len();
    let y0: &[f64] = y;
    new.clear();
    new.par_extend(
        (0..nb)
            .into_par_iter()
            .with_min_len(b.grain.max(1))
            .map(|k| {
                let (mean, f, e, l, x) = block(b, k, y0, dt, xi);
                std::array::from_fn(|i| {
                    mean[i] + (0..3).map(|j| e[i][j] * f[j] + l[i][j] * x[j]).sum::<f64>()
                })
            }),
    );
    for (c, v) in b.comps.iter().zip(new.iter()) {
        for j in 0..3 {
            y[c[j]] = v[j];
        }
    }
    Ok(())
}

/// Block `k` at the state `y0`: its mean `m`, its fluctuation `x - m`, its exact step's
/// `exp(G dt)` and `L` ([`super::linear::ou_step3`]) and its three increments.
type Block<'a> = ([f64; 3], [f64; 3], [[f64; 3]; 3], [[f64; 3]; 3], &'a [f64]);

fn block<'a>(b: &OuBlocks, k: usize, y0: &[f64], dt: f64, xi: &'a [f64]) -> Block<'a> {
    let (mean, c) = (b.mean[k], &b.comps[k]);
    let f: [f64; 3] = std::array::from_fn(|j| y0[c[j]] - mean[j]);
    let (e, l) = super::linear::ou_step3(&b.g[k], b.q[k], dt);
    (mean, f, e, l, &xi[b.xi_at[k]..b.xi_at[k] + 3])
}

/// The blocks agree in length and stay inside the state and the step's increments.
fn check_blocks(b: &OuBlocks, y: &[f64], xi: &[f64]) -> Result<(), StepError> {
    let nb = b.comps.len();
    if [b.mean.len(), b.g.len(), b.q.len(), b.xi_at.len()]
        .iter()
        .any(|&l| l != nb)
    {
        return Err(StepError::new("the O step's blocks disagree in length"));
    }
    if let Some(k) =
        (0..nb).find(|&k| b.xi_at[k] + 3 > xi.len() || b.comps[k].iter().any(|&c| c >= y.len()))
    {
        return Err(StepError::new(format!(
            "the O step's block {k} leaves the state or the step's increments"
        )));
    }
    Ok(())
}

/// A group's sums of the O step's drift parts and of its noise parts, and its count of
/// blocks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GroupSum {
    pub drift: [f64; 3],
    pub noise: [f64; 3],
    pub count: usize,
}

impl GroupSum {
    fn add(&mut self, drift: &[f64; 3], noise: &[f64; 3], count: usize) {
        for i in 0..3 {
            self.drift[i] += drift[i];
            self.noise[i] += noise[i];
        }
        self.count += count;
    }
}

/// The O step's buffers, kept between steps (no allocation once they have grown): the
/// blocks' new values, and with groups each block's parts and each group's sums.
#[derive(Clone, Debug, Default)]
pub struct OuScratch {
    new: Vec<[f64; 3]>,
    parts: Vec<([f64; 3], [f64; 3])>,
    sums: Vec<GroupSum>,
}

/// The O step with groups ([`OuBlocks::group`]), its first half: each block's drift part
/// `(exp(G dt) - I)(x - m)` and noise part `L xi` computed apart (`parts`), and each
/// group's sums of them, in block order (`sums`: the same bits on any thread count).
fn conserving_parts(
    b: &OuBlocks,
    dt: f64,
    y: &[f64],
    xi: &[f64],
    parts: &mut Vec<([f64; 3], [f64; 3])>,
    sums: &mut Vec<GroupSum>,
) -> Result<(), StepError> {
    let nb = b.comps.len();
    if b.group.len() != nb || b.group.iter().any(|&g| g as usize >= b.groups) {
        return Err(StepError::new(
            "the O step's groups disagree with its blocks",
        ));
    }
    if !b.conserved.contains(&true) {
        return Err(StepError::new(
            "the O step has groups but conserves no component (OuBlocks::conserved)",
        ));
    }
    parts.clear();
    parts.par_extend(
        (0..nb)
            .into_par_iter()
            .with_min_len(b.grain.max(1))
            .map(|k| {
                let (_, f, e, l, x) = block(b, k, y, dt, xi);
                let drift =
                    std::array::from_fn(|i| (0..3).map(|j| e[i][j] * f[j]).sum::<f64>() - f[i]);
                let noise = std::array::from_fn(|i| (0..3).map(|j| l[i][j] * x[j]).sum::<f64>());
                (drift, noise)
            }),
    );
    sums.clear();
    sums.resize(b.groups, GroupSum::default());
    for (k, (d, e)) in parts.iter().enumerate() {
        sums[b.group[k] as usize].add(d, e, 1);
    }
    Ok(())
}

/// The O step with groups, its second half: every block moves by its drift part and its
/// noise part, each less its group's mean (`sums`: the member's own, or the ensemble's).
fn apply_parts(
    conserved: [bool; 3],
    comps: &[[usize; 3]],
    group: &[u32],
    parts: &[([f64; 3], [f64; 3])],
    sums: &[GroupSum],
    y: &mut [f64],
) {
    for (k, (d, e)) in parts.iter().enumerate() {
        let GroupSum {
            drift: sd,
            noise: se,
            count: n,
        } = sums[group[k] as usize];
        let c = &comps[k];
        for i in 0..3 {
            y[c[i]] += if conserved[i] {
                (d[i] - sd[i] / n as f64) + (e[i] - se[i] / n as f64)
            } else {
                d[i] + e[i]
            };
        }
    }
}

/// Adds one member's group sums `s` to the ensemble's `total` (empty: the first member),
/// in member order when called so (the same bits on any thread count); `false` where the
/// member has another number of groups.
pub fn add_group_sums(total: &mut Vec<GroupSum>, s: &[GroupSum]) -> bool {
    if total.is_empty() {
        total.resize(s.len(), GroupSum::default());
    }
    if total.len() != s.len() {
        return false;
    }
    for (a, b) in total.iter_mut().zip(s) {
        a.add(&b.drift, &b.noise, b.count);
    }
    true
}

/// Where a particle system keeps its positions and velocities: component
/// `positions.start + i` moves with velocity component `velocities.start + i`. Every
/// component outside `velocities` (positions, SPH density, ...) drifts with its
/// [`SdeSystem::position_rates`]; only the velocities are kicked.
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    pub positions: Range<usize>,
    pub velocities: Range<usize>,
}

/// The work buffers of the splitting, and the rates of the last step's end.
#[derive(Default)]
pub(super) struct KickDriftKick {
    /// The state the cached rates belong to (bitwise), and those rates.
    cached_y: Vec<f64>,
    rates: Vec<f64>,
    predicted: Vec<f64>,
    next: Vec<f64>,
    /// The O step's buffers ([`ou_step`]; a deferred step's parts and this member's sums).
    ou: OuScratch,
    /// The velocity components of the step under way.
    velocities: Range<usize>,
    /// Whether an O step with shared groups ([`OuBlocks::shared`]) waits for the
    /// ensemble's group sums ([`Self::resume`]); set by `sde::together`.
    pub(super) defer_shared: bool,
    /// A deferred O step: its time and step, and its blocks' components, groups and
    /// conserved components (its parts and sums wait in `ou`).
    deferred: Option<(f64, f64)>,
    o_comps: Vec<[usize; 3]>,
    o_group: Vec<u32>,
    o_conserved: [bool; 3],
}

impl KickDriftKick {
    /// The state the cached rates belong to, and those rates (empty before a step): what a
    /// checkpoint keeps so that a resumed run evaluates the forces exactly as often.
    pub(super) fn cache(&self) -> (&[f64], &[f64]) {
        (&self.cached_y, &self.rates)
    }

    pub(super) fn restore(&mut self, cached_y: Vec<f64>, rates: Vec<f64>) {
        self.cached_y = cached_y;
        self.rates = rates;
    }

    /// The first part of a step: the first kick, the O step and the drift. The state at
    /// which the step's rates are then evaluated is [`Self::stage_state`]; `y` holds the
    /// drifted state until [`Self::finish`].
    /// `xi`: the step's unit normals (the system's [`SdeSystem::noise_dim`]), for a
    /// system with diffusion.
    pub(super) fn begin<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
        xi: Option<&[f64]>,
    ) -> Result<(), StepError> {
        let Some(split) = sys.split() else {
            return Err(StepError::new(
                "kick-drift-kick needs a particle system (positions and velocities); this system has none: use exponential, weak2 or euler-maruyama",
            ));
        };
        let n = y.len();
        assert_eq!(split.positions.len(), split.velocities.len());
        // First kick's rates: the last step's, if it ended at this very state.
        if self.evaluates_at_start(y) {
            self.rates.resize(n, 0.0);
            sys.prepare(t, y, Stage::Start)?;
            sys.kick_rates(t, y, &mut self.rates);
        }
        let h = 0.5 * dt;
        let vel = split.velocities.clone();
        // B: half kick of the velocities.
        for (yi, a) in y[vel.clone()].iter_mut().zip(&self.rates[vel.clone()]) {
            *yi += h * a;
        }
        // The state whose position-like rates drift the step: start positions, the
        // velocity of the step.
        self.predicted.clear();
        self.predicted.extend_from_slice(y);
        self.velocities = vel;
        // `Integrator::begin` has refused a noisy system without a Wiener process.
        let Some(xi) = xi.filter(|_| sys.has_diffusion()) else {
            return self.after_o(sys, t, dt, y, false);
        };
        match sys.ou_blocks(t, y)? {
            Some(b) if self.defer_shared && b.shared && b.groups > 0 => {
                // The first half; `sde::together` sums the groups over the ensemble.
                check_blocks(b, y, xi)?;
                b.feller.step(dt, y, xi)?;
                conserving_parts(b, dt, y, xi, &mut self.ou.parts, &mut self.ou.sums)?;
                self.o_comps.clone_from(&b.comps);
                self.o_group.clone_from(&b.group);
                self.o_conserved = b.conserved;
                self.deferred = Some((t, dt));
                return Ok(());
            }
            Some(b) => ou_step(b, dt, y, xi, &mut self.ou)?,
            None => sys.ornstein_uhlenbeck(t, dt, y, xi)?,
        }
        self.after_o(sys, t, dt, y, true)
    }

    /// This member's group sums of a deferred O step ([`Self::defer_shared`]).
    pub(super) fn deferred_sums(&self) -> Option<&[GroupSum]> {
        self.deferred.map(|_| &self.ou.sums[..])
    }

    /// The deferred O step's second half with the ensemble's group sums `total`, then the
    /// rest of [`Self::begin`].
    pub(super) fn resume<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        y: &mut [f64],
        total: &[GroupSum],
    ) -> Result<(), StepError> {
        let Some((t, dt)) = self.deferred.take() else {
            return Err(StepError::new("no O step waits for the ensemble's sums"));
        };
        if total.len() != self.ou.sums.len() {
            return Err(StepError::new(format!(
                "the ensemble's O step has {} groups, this member's {}",
                total.len(),
                self.ou.sums.len()
            )));
        }
        apply_parts(
            self.o_conserved,
            &self.o_comps,
            &self.o_group,
            &self.ou.parts,
            total,
            y,
        );
        sys.shared_groups_taken(total, dt);
        self.after_o(sys, t, dt, y, true)
    }

    /// Drops a deferred O step (a member of the ensemble failed).
    pub(super) fn abandon(&mut self) {
        self.deferred = None;
    }

    /// [`Self::begin`] after its O step (`noisy`: it took one): the drift and the state the
    /// step's rates are evaluated at.
    fn after_o<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
        noisy: bool,
    ) -> Result<(), StepError> {
        let n = y.len();
        let h = 0.5 * dt;
        let vel = self.velocities.clone();
        if noisy {
            for (m, v) in self.predicted[vel.clone()].iter_mut().zip(&y[vel.clone()]) {
                *m = 0.5 * (*m + v);
            }
        }
        self.next.resize(n, 0.0);
        sys.position_rates(t, &self.predicted, &mut self.next);
        // A: drift every non-velocity component.
        for (i, (yi, q)) in y.iter_mut().zip(&self.next).enumerate() {
            if !vel.contains(&i) {
                *yi += dt * q;
            }
        }
        // The state at which the next rates are evaluated: new positions and densities,
        // predicted velocities.
        self.predicted.copy_from_slice(y);
        for (p, a) in self.predicted[vel.clone()]
            .iter_mut()
            .zip(&self.rates[vel.clone()])
        {
            *p += h * a;
        }
        Ok(())
    }

    /// Whether a step from `y` starts with an evaluation of the rates (none when the
    /// last step ended at this very state).
    pub(super) fn evaluates_at_start(&self, y: &[f64]) -> bool {
        self.cached_y.as_slice() != y
    }

    /// The state at which a begun step evaluates its rates.
    pub(super) fn stage_state(&self) -> &[f64] {
        &self.predicted
    }

    /// The rest of the step [`Self::begin`] began (`y` as it left it): the rates at the
    /// stage state and the second kick.
    pub(super) fn finish<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
    ) -> Result<(), StepError> {
        let vel = self.velocities.clone();
        sys.prepare(t + dt, &self.predicted, Stage::Predicted { from: t })?;
        sys.kick_rates(t + dt, &self.predicted, &mut self.next);
        // B: the second half kick.
        for (yi, a) in y[vel.clone()].iter_mut().zip(&self.next[vel.clone()]) {
            *yi += 0.5 * dt * a;
        }
        std::mem::swap(&mut self.rates, &mut self.next);
        sys.after_step(t + dt, y)?;
        self.cached_y.clear();
        self.cached_y.extend_from_slice(y);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Six blocks in two groups, each with its own G and noise: grouped, no group's mean
    /// velocity changes (drift and noise parts each sum to zero over it), and each block's
    /// deviation from its group's mean is the ungrouped step's.
    #[test]
    fn grouped_blocks_conserve_each_groups_momentum_with_and_without_noise() {
        let nb = 6;
        let mut b = OuBlocks {
            comps: (0..nb).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect(),
            mean: (0..nb).map(|k| [0.1 * k as f64, -0.2, 0.0]).collect(),
            g: (0..nb)
                .map(|k| {
                    let s = 1.0 + k as f64;
                    [[-s, 0.3, 0.0], [0.1, -2.0 * s, 0.0], [0.0, 0.0, -s]]
                })
                .collect(),
            q: (0..nb).map(|k| 0.5 + 0.1 * k as f64).collect(),
            feller: Default::default(),
            xi_at: (0..nb).map(|k| 3 * k).collect(),
            grain: 1,
            group: vec![0, 1, 0, 1, 1, 0],
            groups: 2,
            conserved: [true; 3],
            shared: false,
        };
        let y0: Vec<f64> = (0..3 * nb).map(|i| ((i * 7) % 5) as f64 - 2.0).collect();
        let xi: Vec<f64> = (0..3 * nb)
            .map(|i| ((i * 3) % 7) as f64 / 3.0 - 1.0)
            .collect();
        let group_mean = |y: &[f64], g: u32| -> [f64; 3] {
            let ks: Vec<usize> = (0..nb).filter(|&k| b.group[k] == g).collect();
            std::array::from_fn(|c| ks.iter().map(|&k| y[3 * k + c]).sum::<f64>() / ks.len() as f64)
        };
        let dt = 0.3;
        let mut new = OuScratch::default();
        // With and without noise the groups' means do not move.
        for x in [vec![0.0; 3 * nb], xi.clone()] {
            let mut y = y0.clone();
            ou_step(&b, dt, &mut y, &x, &mut new).unwrap();
            for g in 0..2 {
                let (a, z) = (group_mean(&y0, g), group_mean(&y, g));
                for c in 0..3 {
                    assert!((a[c] - z[c]).abs() < 1e-14, "group {g}: {a:?} -> {z:?}");
                }
            }
        }
        // Grouped minus ungrouped is the group's mean of the step (drift and noise), the
        // same for every block of a group: the deviations from it are the ungrouped step's.
        let mut grouped = y0.clone();
        ou_step(&b, dt, &mut grouped, &xi, &mut new).unwrap();
        let (group, groups) = (std::mem::take(&mut b.group), b.groups);
        b.groups = 0;
        let mut plain = y0.clone();
        ou_step(&b, dt, &mut plain, &xi, &mut new).unwrap();
        for g in 0..groups as u32 {
            let ks: Vec<usize> = (0..nb).filter(|&k| group[k] == g).collect();
            for c in 0..3 {
                let shift = |k: usize| grouped[3 * k + c] - plain[3 * k + c];
                for &k in &ks {
                    assert!((shift(k) - shift(ks[0])).abs() < 1e-14);
                }
            }
        }
        // And the grouped step did move the blocks (the groups' drift is not zero).
        assert!(grouped
            .iter()
            .zip(&plain)
            .any(|(a, b)| (a - b).abs() > 1e-3));
        // A component left out of `conserved` takes the plain step (to rounding: the grouped
        // path adds its parts to `x`); the others are grouped.
        b.group = group;
        b.groups = groups;
        b.conserved = [true, false, true];
        let mut partly = y0.clone();
        ou_step(&b, dt, &mut partly, &xi, &mut new).unwrap();
        for k in 0..nb {
            assert!(
                (partly[3 * k + 1] - plain[3 * k + 1]).abs() < 1e-14,
                "block {k}"
            );
            for c in [0, 2] {
                assert!((partly[3 * k + c] - grouped[3 * k + c]).abs() < 1e-15);
            }
        }
    }
}
