//! The members of a scene and the one driver that steps them. A [`Member`] is a system,
//! its integrator, its state, its clock and its Wiener process (none where the system
//! has no noise). [`Members`] advances a scene's members output by output: with a
//! coupling (the GLM's slab or ensemble-kernel mean) step by step together, the coupling
//! computed from every member before each step and between its stages
//! ([`crate::sde::together`]); without one (nothing to couple) each member marches to the
//! output on its own, in parallel, with no barrier per step (the GLM channel steps
//! together always: its record reads what a checkpoint does not keep). Every scene goes
//! through it:
//! the homogeneous Langevin members, the homogeneous eddy-viscosity ODE (one member, no
//! noise), the laminar and eddy-viscosity channels (one member, no noise) and the GLM
//! channel. It owns the clocks, the last good state, the failure, the progress, the
//! interrupt check and the checkpoint ([`checkpoint`], one format for every scene's
//! members); what a scene records at its outputs is its [`Record`], and the statistics
//! are computed from that afterwards.

pub mod checkpoint;

pub use checkpoint::MemberState;

use super::runner::{Outcome, Stop};
use crate::error::RunFailure;
use crate::io::h5::{Dataset, RunFile};
use crate::run::Loaded;
use crate::sde::{march, Brownian, Carries, Integrator, Scheme, SdeSystem};
use anyhow::{bail, Result};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// One member: its system, integrator, state, clock, Wiener process and last good state.
pub struct Member<S> {
    /// Index in the whole ensemble.
    pub index: usize,
    pub sys: S,
    pub integ: Integrator,
    pub y: Vec<f64>,
    pub noise: Option<Brownian>,
    /// The time and the count of the last whole step.
    pub t: f64,
    pub steps: u64,
    /// The state before the step being taken (what a failure keeps); empty for a member
    /// that keeps none ([`Self::keeping_no_last_good`]).
    pub last_good: Vec<f64>,
}

/// Why a member stopped before the output it marched to.
enum Halt {
    Interrupted(i32),
    /// A step failed: the member's last good state is the one before it.
    Failed(RunFailure),
    /// The record refused the member's state: that state is its last good one.
    Refused(RunFailure),
}

impl Halt {
    fn failure(&self) -> Option<&RunFailure> {
        match self {
            Halt::Failed(f) | Halt::Refused(f) => Some(f),
            Halt::Interrupted(_) => None,
        }
    }

    /// Whether this halt is the one to report rather than `other`: a failure before an
    /// interruption, an earlier failure (by step) before a later one.
    fn comes_before(&self, other: &Halt) -> bool {
        match (self.failure(), other.failure()) {
            (Some(a), Some(b)) => a.step < b.step,
            (Some(_), None) => true,
            (None, _) => false,
        }
    }
}

impl<S: SdeSystem + Carries> Member<S> {
    pub fn new(index: usize, sys: S, scheme: Scheme, y: Vec<f64>, noise: Option<Brownian>) -> Self {
        Self {
            index,
            integ: Integrator::new(scheme, sys.dim()),
            last_good: y.clone(),
            sys,
            y,
            noise,
            t: 0.0,
            steps: 0,
        }
    }

    /// A member whose failure keeps the state it failed in instead of the one before the
    /// step: for members whose scene writes no last good state (the homogeneous ones), so
    /// that a step does not copy the state (a tenth of a homogeneous step's time).
    pub fn keeping_no_last_good(mut self) -> Self {
        self.last_good = Vec::new();
        self
    }

    /// Keep the state before a step, if this member keeps one.
    fn keep_last_good(&mut self) {
        if !self.last_good.is_empty() {
            self.last_good.copy_from_slice(&self.y);
        }
    }

    /// The member's state, for a checkpoint.
    pub fn state(&self) -> MemberState {
        let (cached_y, rates) = self.integ.split_cache();
        MemberState {
            index: self.index,
            t: self.t,
            steps: self.steps,
            y: self.y.clone(),
            noise: self.noise.clone(),
            cached_y: cached_y.to_vec(),
            rates: rates.to_vec(),
            carried: self.sys.carried(),
            counters: self.sys.counters(),
        }
    }

    /// Continue from a checkpoint's state of the same member.
    pub fn restore(&mut self, s: MemberState) -> Result<()> {
        if s.index != self.index {
            bail!("a checkpoint of member {}, not {}", s.index, self.index);
        }
        if s.y.len() != self.y.len() {
            bail!(
                "member {}: a state of {} values for a system of {}",
                s.index,
                s.y.len(),
                self.y.len()
            );
        }
        if s.noise.is_some() != self.noise.is_some() {
            bail!(
                "member {}: the checkpoint's noise does not match the scene's",
                s.index
            );
        }
        self.sys
            .restore_carried(&s.carried)
            .map_err(|e| anyhow::anyhow!("member {}: {e}", s.index))?;
        self.sys.restore_counters(s.counters);
        self.y = s.y;
        if !self.last_good.is_empty() {
            self.last_good.clone_from(&self.y);
        }
        self.noise = s.noise;
        (self.t, self.steps) = (s.t, s.steps);
        if !s.cached_y.is_empty() {
            self.integ.restore_split_cache(s.cached_y, s.rates);
        }
        Ok(())
    }

    /// The failure `message` of this member where it stands.
    fn failure_here(&self, message: String) -> RunFailure {
        RunFailure {
            step: self.steps,
            time: self.t,
            member: self.index,
            message,
        }
    }

    /// Its record refused this member's state.
    fn refused(&self, message: String) -> Halt {
        Halt::Refused(self.failure_here(message))
    }

    /// March this member alone to `t_out` by steps of at most `dt` (nothing couples it to
    /// the others), calling `tick` after each step.
    fn march_to(&mut self, t_out: f64, dt: f64, tick: &(dyn Fn(f64) + Sync)) -> Result<(), Halt> {
        let mut t = self.t;
        let marched = march::<Halt>(&mut t, t_out, dt, |t, h| {
            if let Some(signal) = super::interrupt::requested() {
                return Err(Halt::Interrupted(signal));
            }
            self.keep_last_good();
            if let Err(e) = self
                .integ
                .step(&mut self.sys, t, h, &mut self.y, self.noise.as_mut())
            {
                return Err(Halt::Failed(RunFailure {
                    step: self.steps + 1,
                    time: t + h,
                    member: self.index,
                    message: e.message,
                }));
            }
            self.steps += 1;
            self.t = t + h;
            tick(t + h);
            Ok(())
        });
        self.t = t;
        marched.map(|_| ())
    }
}

impl<S: SdeSystem + Send> crate::sde::together::Member for Member<S> {
    type System = S;
    fn parts(&mut self) -> crate::sde::together::Parts<'_, S> {
        crate::sde::together::Parts {
            integ: &mut self.integ,
            sys: &mut self.sys,
            y: &mut self.y,
            noise: self.noise.as_mut(),
        }
    }
}

/// What a scene records at its outputs, member by member: a member's record at an output
/// is taken from it alone ([`Self::observe`], in parallel), then kept ([`Self::keep`]),
/// so that a member with nothing coupling it to the others can march through every output
/// of a segment on its own.
pub trait Record<S>: Sync {
    /// What a checkpoint keeps of the records (and gives back on resume).
    type Saved;
    /// One member's record at one output.
    type Item: Send;
    /// Outputs recorded of the member at position `k`.
    fn recorded(&self, k: usize) -> usize;
    /// The record at `t` of member `m`, at position `k`; `Err` when its system refuses the
    /// state (a negative C0, a non-finite stress).
    fn observe(&self, t: f64, k: usize, m: &mut Member<S>) -> Result<Self::Item, String>;
    /// Keep the next record of the member at position `k` (members in order at each output
    /// when they are stepped together).
    fn keep(&mut self, k: usize, t: f64, item: Self::Item);
    /// The records, into a checkpoint (the scene's own group and `/times`).
    fn push(&self, f: &mut RunFile);
    /// Continue from a checkpoint's records.
    fn restore(&mut self, saved: Self::Saved);
}

/// A checkpoint's content: every member's state and what the scene recorded.
pub struct Snapshot<R> {
    pub members: Vec<MemberState>,
    pub record: R,
}

/// How [`Members::drive`] ended, and what this process did: the steps already taken when
/// it began (a resumed run's; the first member's, and every member's together) and its
/// wall time, which the speed counts against the steps taken since.
pub struct Driven {
    pub outcome: Outcome,
    pub steps_resumed: u64,
    pub member_steps_resumed: u64,
    pub wall_seconds: f64,
}

/// What couples the members: called with every member at the stage being computed.
pub type Coupling<'a, S> = &'a (dyn Fn(&mut [Member<S>]) + Sync);

/// A scene's members driven through its outputs.
pub struct Members<'a, S, R> {
    pub members: Vec<Member<S>>,
    pub record: R,
    /// The first failure (or the interruption), the failing member's last good state and
    /// its time.
    pub failure: Option<(RunFailure, Vec<f64>, f64)>,
    couple: Option<Coupling<'a, S>>,
    /// Step every member together (a coupling, or a record that needs it).
    together: bool,
    outputs: &'a [f64],
    dt: f64,
    loaded: &'a Loaded,
    /// The scene's name in the checkpoint.
    scene: &'static str,
    pb: super::progress::Progress,
    /// Member-steps taken (the progress bar's position).
    done: AtomicU64,
}

impl<'a, S: SdeSystem + Carries + Send, R: Record<S>> Members<'a, S, R> {
    /// `members` (all at t = 0) to be stepped by `dt` through `outputs`, recording `record`.
    pub fn new(
        members: Vec<Member<S>>,
        record: R,
        outputs: &'a [f64],
        dt: f64,
        loaded: &'a Loaded,
        scene: &'static str,
        progress: bool,
    ) -> Self {
        let total = march::step_count(outputs, dt).saturating_mul(members.len() as u64);
        let pb = super::progress::bar(total, progress, "member-step");
        Self {
            members,
            record,
            failure: None,
            couple: None,
            together: false,
            outputs,
            dt,
            loaded,
            scene,
            pb,
            done: AtomicU64::new(0),
        }
    }

    /// Couple the members by `couple`: they are stepped together, `couple` called before
    /// each step and between its stages.
    pub fn coupled(mut self, couple: Coupling<'a, S>) -> Self {
        self.couple = Some(couple);
        self.together = true;
        self
    }

    /// Step the members together even with nothing to couple: for a scene whose record
    /// reads what a checkpoint does not keep, so that an interruption stops every member
    /// at the same step (never one at an output time before its record).
    pub fn together(mut self) -> Self {
        self.together = true;
        self
    }

    /// The first member's step count (every member's, unless the run was interrupted).
    pub fn steps(&self) -> u64 {
        self.members.first().map_or(0, |m| m.steps)
    }

    /// Member-steps taken by every member together.
    pub fn member_steps(&self) -> u64 {
        self.members.iter().map(|m| m.steps).sum()
    }

    /// Continue from a checkpoint: its members' states (the same members, in order) and
    /// its records.
    pub fn resume_from(&mut self, s: Snapshot<R::Saved>) -> Result<()> {
        if s.members.len() != self.members.len() {
            bail!(
                "a checkpoint of {} members for {}",
                s.members.len(),
                self.members.len()
            );
        }
        if self.together {
            let (t, steps) = s.members.first().map_or((0.0, 0), |m| (m.t, m.steps));
            if s.members.iter().any(|m| m.t != t || m.steps != steps) {
                bail!("a checkpoint of members stepped together at different times");
            }
        }
        for (m, st) in self.members.iter_mut().zip(s.members) {
            m.restore(st)?;
        }
        self.record.restore(s.record);
        let done = self.member_steps();
        self.done.store(done, Ordering::Relaxed);
        self.pb.set_position(done);
        Ok(())
    }

    /// Drive the members through the outputs, with checkpoints where `how` says; an
    /// interruption or a failed checkpoint is kept as the failure, with the first
    /// member's state.
    pub fn drive<X>(&mut self, how: &super::Resumable<X>) -> Driven {
        let (steps_resumed, member_steps_resumed) = (self.steps(), self.member_steps());
        let start = std::time::Instant::now();
        let outcome = self.drive_outputs(how);
        Driven {
            outcome,
            steps_resumed,
            member_steps_resumed,
            wall_seconds: start.elapsed().as_secs_f64(),
        }
    }

    fn drive_outputs<X>(&mut self, how: &super::Resumable<X>) -> Outcome {
        let every = self.loaded.resolved.checkpoint_every;
        let outputs = self.outputs;
        let outcome = super::runner::drive(self, outputs, every, how);
        self.pb.finish_and_clear();
        let message = match &outcome {
            Outcome::Finished | Outcome::Failed => return outcome,
            Outcome::Interrupted(message) => message.clone(),
            Outcome::CheckpointFailed(e) => format!("{e:#}"),
        };
        let m = &self.members[0];
        self.failure = Some((m.failure_here(message), m.y.clone(), m.t));
        outcome
    }

    /// One step of every member, together, to at most `t_out`.
    fn step_together(&mut self, t_out: f64) -> Result<(), Halt> {
        let t = self.members[0].t;
        let dt = self.dt.min(t_out - t);
        super::runner::check().map_err(|s| match s {
            Stop::Interrupted(s) => Halt::Interrupted(s),
            Stop::Failed => unreachable!("check only interrupts"),
        })?;
        for m in self.members.iter_mut() {
            m.keep_last_good();
        }
        let couple = self.couple;
        let stepped = crate::sde::together::step(&mut self.members, t, dt, |members, _| {
            if let Some(c) = couple {
                c(members)
            }
        });
        // The step is counted for every member, taken or failed (the failing member's
        // step number is that of its failure).
        let next = if t_out - (t + dt) < 1e-9 * self.dt {
            t_out
        } else {
            t + dt
        };
        if let Err((k, err)) = stepped {
            let m = &self.members[k];
            return Err(Halt::Failed(RunFailure {
                step: m.steps + 1,
                time: t + dt,
                member: m.index,
                message: err.message,
            }));
        }
        for m in self.members.iter_mut() {
            m.steps += 1;
            m.t = next;
        }
        tick(&self.done, &self.pb, self.members.len() as u64, next);
        Ok(())
    }

    /// Every member through the outputs until `n` are recorded: together step by step
    /// (coupled, or a record that needs it), each output recorded from every member; else
    /// each member on its own through its outputs, in parallel (members over the threads
    /// when there are enough of them, else each member's own passes), with no barrier
    /// between outputs. The earliest failure (by step, then by position) is returned, else
    /// an interruption.
    fn advance_to(&mut self, n: usize) -> Result<(), Halt> {
        if self.together {
            while self.recorded_all() < n {
                let t_out = self.outputs[self.recorded_all()];
                while t_out - self.members[0].t > 1e-9 * self.dt {
                    self.step_together(t_out)?;
                }
                let record = &self.record;
                let items: Vec<Result<R::Item, String>> = self
                    .members
                    .par_iter_mut()
                    .enumerate()
                    .map(|(k, m)| record.observe(t_out, k, m))
                    .collect();
                let mut kept = Vec::with_capacity(items.len());
                for (k, item) in items.into_iter().enumerate() {
                    match item {
                        Ok(item) => kept.push(item),
                        Err(message) => return Err(self.members[k].refused(message)),
                    }
                }
                for (k, item) in kept.into_iter().enumerate() {
                    self.record.keep(k, t_out, item);
                }
            }
            return Ok(());
        }
        let outer = self.members.len() >= rayon::current_num_threads();
        for m in self.members.iter_mut() {
            m.sys.set_inner_parallel(!outer);
        }
        let grain = if outer { 1 } else { self.members.len().max(1) };
        let (dt, outputs) = (self.dt, self.outputs);
        let (done, pb, record) = (&self.done, &self.pb, &self.record);
        let tick = |t: f64| tick(done, pb, 1, t);
        let marched: Vec<Marched<R::Item>> = self
            .members
            .par_iter_mut()
            .enumerate()
            .with_min_len(grain)
            .map(|(k, m)| {
                let mut items = Vec::new();
                for &t_out in &outputs[record.recorded(k)..n] {
                    if let Err(h) = m.march_to(t_out, dt, &tick) {
                        return (items, Err(h));
                    }
                    match record.observe(t_out, k, m) {
                        Ok(item) => items.push(item),
                        Err(message) => return (items, Err(m.refused(message))),
                    }
                }
                (items, Ok(()))
            })
            .collect();
        let mut first: Option<Halt> = None;
        for (k, (items, halt)) in marched.into_iter().enumerate() {
            let from = self.record.recorded(k);
            for (j, item) in items.into_iter().enumerate() {
                self.record.keep(k, outputs[from + j], item);
            }
            let Err(h) = halt else { continue };
            first = match first {
                Some(a) if !h.comes_before(&a) => Some(a),
                _ => Some(h),
            };
        }
        first.map_or(Ok(()), Err)
    }

    /// Keep failure `f` with its member's last good state: a state its record refused is
    /// itself good; a failed step keeps the state before it (or, for a member that keeps
    /// none, the one it failed in).
    fn stop_at(&mut self, f: RunFailure, refused: bool) -> Stop {
        let m = self
            .members
            .iter()
            .find(|m| m.index == f.member)
            .expect("a failing member");
        let kept = if refused || m.last_good.is_empty() {
            &m.y
        } else {
            &m.last_good
        };
        self.failure = Some((f, kept.clone(), m.t));
        Stop::Failed
    }

    /// Outputs recorded of every member.
    fn recorded_all(&self) -> usize {
        (0..self.members.len())
            .map(|k| self.record.recorded(k))
            .min()
            .unwrap_or(0)
    }
}

/// A member's records through a segment, and how its march ended.
type Marched<I> = (Vec<I>, Result<(), Halt>);

/// Count `n` member-steps (the last reaching `t`) on the progress bar, which moves about
/// every 64 of them.
fn tick(done: &AtomicU64, pb: &super::progress::Progress, n: u64, t: f64) {
    let d = done.fetch_add(n, Ordering::Relaxed) + n;
    if d % 64 < n {
        pb.set_message(format!("t = {t:.3} s"));
        pb.set_position(d);
    }
}

impl<S: SdeSystem + Carries + Send, R: Record<S>> super::runner::Ensemble for Members<'_, S, R> {
    fn recorded(&self) -> usize {
        self.recorded_all()
    }

    fn advance(&mut self, n: usize) -> Result<(), Stop> {
        match self.advance_to(n) {
            Ok(()) => Ok(()),
            Err(Halt::Interrupted(signal)) => Err(Stop::Interrupted(signal)),
            Err(Halt::Failed(f)) => Err(self.stop_at(f, false)),
            Err(Halt::Refused(f)) => Err(self.stop_at(f, true)),
        }
    }

    fn checkpoint(&self, path: &std::path::Path) -> anyhow::Result<()> {
        let states: Vec<MemberState> = self.members.iter().map(Member::state).collect();
        checkpoint::write(path, self.loaded, self.scene, &states, |f| {
            self.record.push(f)
        })
    }

    fn clock(&self) -> String {
        let short = crate::io::plot::short;
        let (lo, hi) = self
            .members
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), m| {
                (lo.min(m.t), hi.max(m.t))
            });
        if lo == hi {
            format!("t = {} s", short(lo))
        } else {
            format!("members at t = {} to {} s", short(lo), short(hi))
        }
    }
}

/// The output times recorded, as a checkpoint's `/times`.
pub fn push_times(f: &mut RunFile, times: &[f64]) {
    f.push(Dataset::f64("/times", vec![times.len()], times.to_vec()));
}
