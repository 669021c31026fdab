//! The one ensemble runner of every scene: the members are advanced output by output in
//! segments that end at the checkpoints (`output.checkpoint_every`, and the last output),
//! so that checkpoints never change a step. A SIGINT or SIGTERM stops the members between
//! two steps; the runner then writes their whole state into the checkpoint and says how
//! to resume. A member that fails stops the run with the scene's diagnostic and its last
//! good state. The statistics are a separate step, on what the members recorded.
//!
//! Every scene's members are one [`Ensemble`], [`crate::run::members::Members`]: the
//! homogeneous Langevin members, the homogeneous eddy-viscosity model (one deterministic
//! member: the zero-noise closure), the laminar and eddy-viscosity channels (one member,
//! no noise) and the GLM channel (M members, stepped together where their mean couples
//! them). The trait is the seam between the segments and checkpoints here and the
//! stepping there.

use super::interrupt;
use std::path::Path;

/// Why [`Ensemble::advance`] stopped before it recorded the outputs asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// A member failed: the ensemble keeps the diagnostic and the last good state.
    Failed,
    /// A SIGINT or SIGTERM between two steps: every member's state is whole.
    Interrupted(i32),
}

/// A scene's members as the runner drives them.
pub trait Ensemble {
    /// Outputs recorded so far (those of a resumed run at the start).
    fn recorded(&self) -> usize;

    /// Advance every member until `n` outputs are recorded, or stop early.
    fn advance(&mut self, n: usize) -> Result<(), Stop>;

    /// Write the present state (members, streams, clock, records) into `path`.
    fn checkpoint(&self, path: &Path) -> anyhow::Result<()>;

    /// Where the members' clocks stand, for the messages (`"t = 0.2 s"`).
    fn clock(&self) -> String;
}

/// How a run ended.
#[derive(Debug)]
pub enum Outcome {
    /// Every output recorded.
    Finished,
    /// A member failed ([`Stop::Failed`]).
    Failed,
    /// Interrupted: the message says by what, where the state is and how to resume.
    Interrupted(String),
    /// A checkpoint could not be written.
    CheckpointFailed(anyhow::Error),
}

/// Drive `e` through `outputs`: checkpoints at `every` (simulated time) into
/// `how.checkpoint`, the final state into `how.final_checkpoint` when `every` is set.
pub fn drive<E: Ensemble, S>(
    e: &mut E,
    outputs: &[f64],
    every: Option<f64>,
    how: &super::Resumable<S>,
) -> Outcome {
    for n in super::checkpoint_stops(outputs, every) {
        if e.recorded() >= n {
            continue; // a resumed run's checkpoints already taken
        }
        match e.advance(n) {
            Ok(()) => {}
            Err(Stop::Failed) => return Outcome::Failed,
            Err(Stop::Interrupted(signal)) => {
                return Outcome::Interrupted(interrupted(e, how.checkpoint, signal))
            }
        }
        if let Some(path) = how.at_stop(n, outputs.len(), every) {
            if let Err(err) = e.checkpoint(path) {
                return Outcome::CheckpointFailed(err);
            }
        }
    }
    Outcome::Finished
}

/// The message of a run stopped by `signal`, after writing its checkpoint.
fn interrupted<E: Ensemble>(e: &E, checkpoint: Option<&Path>, signal: i32) -> String {
    let head = format!("interrupted by {} ({})", interrupt::name(signal), e.clock());
    match checkpoint.map(|p| (p, e.checkpoint(p))) {
        Some((p, Ok(()))) => format!(
            "{head}; every member's state is in {}: `langevin-sph resume {}` continues the run",
            p.display(),
            crate::io::outdir::checkpoint_target(p).display()
        ),
        Some((p, Err(err))) => format!(
            "{head}; the checkpoint {} could not be written: {err:#}",
            p.display()
        ),
        None => head,
    }
}

/// A step loop's look at the flag: `Err(Stop::Interrupted)` once a stop was asked for.
pub fn check() -> Result<(), Stop> {
    match interrupt::requested() {
        None => Ok(()),
        Some(s) => Err(Stop::Interrupted(s)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A counter that records an output per call and fails or is interrupted on demand.
    struct Counter {
        recorded: usize,
        fail_at: Option<usize>,
    }

    impl Ensemble for Counter {
        fn recorded(&self) -> usize {
            self.recorded
        }
        fn advance(&mut self, n: usize) -> Result<(), Stop> {
            while self.recorded < n {
                if Some(self.recorded + 1) == self.fail_at {
                    return Err(Stop::Failed);
                }
                self.recorded += 1;
            }
            Ok(())
        }
        fn checkpoint(&self, _path: &Path) -> anyhow::Result<()> {
            Ok(())
        }
        fn clock(&self) -> String {
            format!("output {}", self.recorded)
        }
    }

    #[test]
    fn segments_end_at_the_checkpoints_and_a_resumed_run_skips_what_it_has() {
        let times = [1.0, 2.0, 3.0, 4.0];
        let how = crate::run::Resumable::<()>::default();
        let mut c = Counter {
            recorded: 0,
            fail_at: None,
        };
        assert!(matches!(
            drive(&mut c, &times, Some(2.0), &how),
            Outcome::Finished
        ));
        assert_eq!(c.recorded, 4);
        // Resumed at 3 outputs: only the last segment runs.
        c.recorded = 3;
        assert!(matches!(
            drive(&mut c, &times, None, &how),
            Outcome::Finished
        ));
        assert_eq!(c.recorded, 4);
        // A failure stops the run where it happened.
        let mut f = Counter {
            recorded: 0,
            fail_at: Some(3),
        };
        assert!(matches!(
            drive(&mut f, &times, Some(1.0), &how),
            Outcome::Failed
        ));
        assert_eq!(f.recorded, 2);
    }
}
