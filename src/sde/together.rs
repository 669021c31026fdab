//! Systems stepped together, synchronised between the stages of each step: every
//! member's step is begun ([`Integrator::begin`]), what couples the members (a mean over
//! all of them: the GLM's slab or ensemble-kernel mean) is computed from every member's
//! state at the stage where the step evaluates the system again, and then every step is
//! finished. So a coupled mean is never older than the stage it serves, and Heun's or the
//! splitting's second order holds for the ensemble as a whole (test
//! `tests/sde_together.rs`), where a mean frozen over the step would make it first order.
//! Each member keeps its own Wiener process: its normals do not depend on what else runs.

use super::{Brownian, Integrator, SdeSystem, Stage, StepError};
use rayon::prelude::*;

/// One member's integrator, system, state and Wiener process.
pub struct Parts<'a, S> {
    pub integ: &'a mut Integrator,
    pub sys: &'a mut S,
    pub y: &'a mut [f64],
    pub noise: Option<&'a mut Brownian>,
}

impl<'a, S> Parts<'a, S> {
    /// The system and the state a coupling is computed from: the stage state while a
    /// step is begun, the member's state otherwise.
    pub fn view(self) -> (&'a S, &'a [f64]) {
        let integ: &'a Integrator = self.integ;
        let y: &'a [f64] = self.y;
        (self.sys, integ.stage_state().unwrap_or(y))
    }
}

/// A member of an ensemble stepped together.
pub trait Member: Send {
    type System: SdeSystem;
    fn parts(&mut self) -> Parts<'_, Self::System>;
}

/// One step of every member from `t` by `dt`, in parallel, with `couple(members,
/// stage)` called before the step (`Stage::Start`: the splitting's O step uses it even
/// where its first kick reuses the last rates) and between the stages
/// (`Stage::Predicted`, when the scheme has a second stage). The error is the first
/// failing member's (by position in `members`), whatever the thread count; after it the
/// members' steps are abandoned.
pub fn step<M: Member>(
    members: &mut [M],
    t: f64,
    dt: f64,
    mut couple: impl FnMut(&mut [M], Stage),
) -> Result<(), (usize, StepError)> {
    // One level of parallelism: the members when there are enough of them to keep every
    // thread busy, else each member's own passes, members one after another.
    let outer = members.len() >= rayon::current_num_threads();
    for m in members.iter_mut() {
        m.parts().sys.set_inner_parallel(!outer);
    }
    let grain = if outer { 1 } else { members.len().max(1) };
    couple(members, Stage::Start);
    let begun = first_error(members.par_iter_mut().with_min_len(grain).map(|m| {
        let p = m.parts();
        p.integ.defer_shared_groups(true);
        p.integ.begin(p.sys, t, dt, p.y, p.noise)
    }));
    if let Err(e) = begun {
        abandon(members);
        return Err(e);
    }
    // An O step whose groups are the ensemble's (the bins of a coupled mean, conserving
    // their momentum): each bin's drift sums over every member, in member order, then
    // every member's O step takes out the ensemble's mean.
    // (A deferred O step has at least one group, so an empty total means none.)
    let mut total = Vec::new();
    for m in members.iter_mut() {
        if let Some(s) = m.parts().integ.deferred_group_sums() {
            if !super::split::add_group_sums(&mut total, s) {
                abandon(members);
                return Err((
                    0,
                    StepError::new("the members' O steps have different numbers of groups"),
                ));
            }
        }
    }
    if !total.is_empty() {
        let resumed = first_error(members.par_iter_mut().with_min_len(grain).map(|m| {
            let p = m.parts();
            if p.integ.deferred_group_sums().is_none() {
                return Ok(());
            }
            p.integ.resume_shared(p.sys, p.y, &total)
        }));
        if let Err(e) = resumed {
            abandon(members);
            return Err(e);
        }
    }
    if members
        .iter_mut()
        .any(|m| m.parts().integ.stage_state().is_some())
    {
        couple(members, Stage::Predicted { from: t });
    }
    let finished = first_error(members.par_iter_mut().with_min_len(grain).map(|m| {
        let p = m.parts();
        p.integ.finish(p.sys, p.y)
    }));
    if finished.is_err() {
        abandon(members);
    }
    finished
}

fn first_error(
    results: impl IndexedParallelIterator<Item = Result<(), StepError>>,
) -> Result<(), (usize, StepError)> {
    let all: Vec<Result<(), StepError>> = results.collect();
    match all.into_iter().enumerate().find(|(_, r)| r.is_err()) {
        Some((k, Err(e))) => Err((k, e)),
        _ => Ok(()),
    }
}

fn abandon<M: Member>(members: &mut [M]) {
    for m in members {
        m.parts().integ.abandon();
    }
}
