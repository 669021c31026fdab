//! One member of a homogeneous Langevin ensemble as a resumable state: its particles'
//! `u'`, its Wiener process, its clock, the eps its eps equation carries, and its record at
//! the outputs so far. Advancing it to an output and writing it in a checkpoint are the
//! same data, so that a resumed member takes the same steps with the same normals.

use super::MemberResult;
use crate::closure::moments::MeanField;
use crate::closure::Closure;
use crate::error::RunFailure;
use crate::scene::homogeneous::{Homogeneous, LangevinMember, MemberState};
use crate::sde::{march, Brownian, Integrator, Scheme, SdeSystem, Stage};
use rand::RngExt;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// What every member of a run shares.
pub struct Context<'a> {
    pub closure: &'a Closure,
    pub mf: MeanField,
    pub scene: &'a Homogeneous,
    pub scheme: Scheme,
    pub dt: f64,
    pub times: &'a [f64],
}

#[derive(Clone, Debug)]
pub struct MemberRun {
    /// Index in the whole ensemble.
    pub index: usize,
    pub t: f64,
    pub step: u64,
    /// `u'` of every particle, `[N, 3]`.
    pub y: Vec<f64>,
    pub noise: Brownian,
    pub eps: f64,
    /// The record at the outputs reached (`states.len()` of them).
    pub states: Vec<MemberState>,
    /// Every particle's `u'` at the outputs reached, for a stored member.
    pub velocities: Option<Vec<f64>>,
    pub failure: Option<RunFailure>,
}

impl MemberRun {
    /// Member `index` at t = 0: isotropic Gaussian `u'` with variance `2k/3`, drawn from
    /// its own stream `rng`; `noise` drives its steps.
    pub fn start(
        index: usize,
        scene: &Homogeneous,
        mut rng: Xoshiro256PlusPlus,
        noise: Brownian,
        store: bool,
    ) -> Self {
        let sd = (2.0 / 3.0 * scene.k).sqrt();
        let y = (0..3 * scene.particles)
            .map(|_| sd * rng.sample::<f64, _>(StandardNormal))
            .collect();
        Self {
            index,
            t: 0.0,
            step: 0,
            y,
            noise,
            eps: f64::NAN,
            states: Vec::new(),
            velocities: store.then(Vec::new),
            failure: None,
        }
    }

    /// Whether the member reached output `n` (of `1..=T`) or stopped for good.
    pub fn reached(&self, n: usize) -> bool {
        self.states.len() >= n || self.failure.is_some()
    }

    /// Advance through the outputs until `n` of them are recorded. A SIGINT or SIGTERM
    /// stops it at the start of a step, with its state intact (`interrupt::requested`
    /// tells); a blow-up sets `failure`.
    pub fn advance(&mut self, ctx: &Context, n: usize) {
        let mut sys = LangevinMember::new(ctx.closure.clone(), ctx.mf, ctx.scene.particles);
        sys.set_carried_eps(self.eps);
        let mut integ = Integrator::new(ctx.scheme, self.y.len());
        let (mut t, mut step) = (self.t, self.step);
        let idx = self.index;
        while !self.reached(n) {
            let t_out = ctx.times[self.states.len()];
            let (y, noise) = (&mut self.y, &mut self.noise);
            let marched = march(&mut t, t_out, ctx.dt, |t, h| {
                if crate::run::interrupt::requested().is_some() {
                    return Err(None);
                }
                integ
                    .step(&mut sys, t, h, y, Some(&mut *noise))
                    .map_err(|e| {
                        Some(RunFailure {
                            step: step + 1,
                            time: t + h,
                            member: idx,
                            message: e.message,
                        })
                    })?;
                step += 1;
                Ok(())
            });
            match marched {
                Ok(_) => {}
                Err(None) => break,
                Err(Some(f)) => {
                    self.failure = Some(f);
                    break;
                }
            }
            if let Err(e) = sys.prepare(t, &self.y, Stage::Start) {
                self.failure = Some(RunFailure {
                    step,
                    time: t,
                    member: idx,
                    message: e.message,
                });
                break;
            }
            self.states.push(sys.state);
            if let Some(v) = self.velocities.as_mut() {
                v.extend_from_slice(&self.y);
            }
        }
        self.t = t;
        self.step = step;
        self.eps = sys.carried_eps();
    }

    pub fn result(self) -> MemberResult {
        MemberResult {
            last: self.y,
            states: self.states,
            velocities: self.velocities,
            steps: self.step,
            failure: self.failure,
        }
    }
}
