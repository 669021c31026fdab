//! The homogeneous driver: M seeded members of N particles in parallel (rayon), statistics
//! across members with standard errors, against the exact moment equations.

mod eddy;
mod output;
mod stats;

pub use output::{run, write, STATE_LEN};
pub use stats::{Stats, TimeAverage};

use crate::closure::moments::{self, langevin_rhs_at, lrr_ip_rhs_at};
use crate::closure::{Closure, M3};
use crate::config::{Loaded, Variant};
use crate::ensemble::member_streams;
use crate::error::RunFailure;
use crate::scene::homogeneous::{Homogeneous, LangevinMember, MemberState};
use crate::sde::linear::euler_spectral_radius;
use crate::sde::{march, Integrator, Scheme, SdeSystem, Stage};
use anyhow::{bail, Result};
use rand::Rng;
use rand::RngExt;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde_json::json;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// One member's record at the output times.
pub struct MemberResult {
    pub states: Vec<MemberState>,
    pub velocities: Option<Vec<f64>>,
    /// Steps taken (the same for every member that did not fail).
    pub steps: u64,
    pub failure: Option<RunFailure>,
}

pub struct HomogeneousRun {
    pub scene: Homogeneous,
    pub closure: Closure,
    pub times: Vec<f64>,
    pub members: Vec<MemberResult>,
    /// Exact moment equations of the Langevin model.
    pub reference: Vec<M3>,
    /// eps of the exact moment equations (with its model equation, or omega k).
    pub reference_eps: Vec<f64>,
    /// The eddy-viscosity model of the same scene from the same initial k (Boussinesq
    /// stresses, C_mu of the closure), to lay beside the Langevin run.
    pub eddy_viscosity: Vec<MemberState>,
    /// The LRR-IP transport equation (eq. 13).
    pub lrr_ip: Vec<M3>,
    pub steps: u64,
    pub dt: f64,
    pub wall_seconds: f64,
}

/// The default step: `cfl / max(omega, |S|)`.
pub(crate) fn default_dt(loaded: &Loaded, sc: &Homogeneous) -> f64 {
    loaded
        .spec
        .integrator
        .dt
        .unwrap_or(loaded.spec.integrator.cfl / sc.omega.max(sc.shear_rate.abs()))
}

pub fn describe(loaded: &Loaded) -> serde_json::Value {
    let sc = Homogeneous::from_spec(&loaded.spec);
    let dt = default_dt(loaded, &sc);
    let steps = crate::sde::march::step_count(&loaded.spec.time.outputs(), dt);
    json!({"scene": sc, "dt": dt, "steps": steps, "scheme": loaded.spec.scheme().name(),
           "omega_dt": sc.omega * dt, "shear_dt": sc.shear_rate * dt})
}

/// Refuse Euler–Maruyama up front where it diverges: `rho(I + A dt) >= 1`.
fn check_stability(scheme: Scheme, a: &M3, dt: f64) -> Result<()> {
    if scheme != Scheme::EulerMaruyama {
        return Ok(());
    }
    let a: Vec<f64> = a.iter().flatten().copied().collect();
    let rho = euler_spectral_radius(3, &a, dt);
    if rho >= 1.0 {
        // Largest stable step by bisection.
        let (mut lo, mut hi) = (0.0, dt);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if euler_spectral_radius(3, &a, mid) < 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        bail!(
            "integrator.dt = {dt}: Euler–Maruyama diverges for this drift (spectral radius of I + A dt = {rho:.4} >= 1); \
             allowed dt < {lo:.4e}, or integrator.scheme = \"exponential\" (stable for any dt)"
        );
    }
    Ok(())
}

/// The stationary covariance of the frozen scene (Lyapunov equation) and its C0.
///
/// With a consistent C0 (LRR-IP, or a user G) the drift matrix does not depend on C0, so
/// the Lyapunov solution is linear in it, `R = C0 R_1`, and the consistent value
/// `C0 = f(R)` (affine in R) solves `C0 = f(0) + (f(R_1) - f(0)) C0` exactly.
pub fn stationary(closure: &Closure, sc: &Homogeneous) -> Result<(M3, f64)> {
    let mf = sc.mean_field();
    let eps = sc.omega * sc.k;
    let solve = |c0: f64| -> Result<M3> {
        let a = closure.drift_matrix(sc.omega, &mf.grad_u, c0);
        let q = [
            [c0 * eps, 0.0, 0.0],
            [0.0, c0 * eps, 0.0],
            [0.0, 0.0, c0 * eps],
        ];
        moments::lyapunov(&a, &q)
            .ok_or_else(|| anyhow::anyhow!("the frozen drift has no stationary state"))
    };
    let c0 = match closure.c0 {
        crate::closure::C0Mode::Fixed(x) => x,
        crate::closure::C0Mode::Consistent => {
            let f =
                |r: &M3| closure.c0_for(r, sc.k, crate::closure::production(r, &mf.grad_u) / eps);
            let f0 = f(&[[0.0; 3]; 3]);
            let slope = f(&solve(1.0)?) - f0;
            if slope >= 1.0 {
                bail!(
                    "the consistent C0 has no stationary value at S/omega = {:.3}: the production it \
                     feeds grows faster than it (slope {slope:.3} >= 1); lower scene.shear_rate \
                     or give model.c0 a number",
                    sc.shear_rate / sc.omega
                );
            }
            f0 / (1.0 - slope)
        }
    };
    Ok((solve(c0)?, c0))
}

fn stationary_c0(closure: &Closure, sc: &Homogeneous) -> Result<f64> {
    let (_, c0) = stationary(closure, sc)?;
    if c0 < 0.0 {
        bail!("the stationary consistent C0 = {c0:.4} < 0 for this shear rate and omega");
    }
    Ok(c0)
}

/// Everything a homogeneous run computes before its members: the scene, the closure
/// (a consistent C0 frozen at its fixed point in frozen-ou), the step and the references.
/// `integrate` and `merge` share it, so a merged result is built from the same references.
pub struct Setup {
    pub scene: Homogeneous,
    pub closure: Closure,
    pub times: Vec<f64>,
    pub mf: moments::MeanField,
    pub dt: f64,
    pub reference: Vec<M3>,
    pub reference_eps: Vec<f64>,
    pub eddy_viscosity: Vec<MemberState>,
    pub lrr_ip: Vec<M3>,
}

/// The set-up of a Langevin ensemble (the eddy-viscosity variant has its own driver).
pub fn setup(loaded: &Loaded) -> Result<Setup> {
    let spec = &loaded.spec;
    let sc = Homogeneous::from_spec(spec);
    let mut closure = Closure::from_spec(&spec.model);
    let times = spec.time.outputs();
    if sc.frozen && closure.variant != Variant::EddyViscosity {
        // Frozen means every coefficient: a consistent C0 is frozen at its stationary
        // value, the fixed point of C0 -> R (Lyapunov) -> P/eps -> C0 (eq. 14).
        let c0 = stationary_c0(&closure, &sc)?;
        closure.c0 = crate::closure::C0Mode::Fixed(c0);
    }
    let dt = default_dt(loaded, &sc);
    let mf = sc.mean_field();
    let r0 = {
        let k = sc.k;
        [
            [2.0 / 3.0 * k, 0.0, 0.0],
            [0.0, 2.0 / 3.0 * k, 0.0],
            [0.0, 0.0, 2.0 / 3.0 * k],
        ]
    };
    let (k0, eps0) = mf.k_eps(&r0);
    let c0_init = closure.c0_for(&r0, k0, crate::closure::production(&r0, &mf.grad_u) / eps0);
    check_stability(
        spec.scheme(),
        &closure.drift_matrix(mf.omega, &mf.grad_u, c0_init),
        dt,
    )?;
    let ref_dt = 0.01 / sc.omega.max(sc.shear_rate.abs());
    let exact = moments::integrate_moments(
        &mf,
        |r, eps| langevin_rhs_at(&closure, &mf, r, eps).0,
        r0,
        &times,
        ref_dt,
    );
    let (reference, reference_eps) = exact.into_iter().unzip();
    let lrr_ip = moments::integrate_moments(
        &mf,
        |r, eps| lrr_ip_rhs_at(closure.c1, closure.c2, &mf, r, eps),
        r0,
        &times,
        ref_dt,
    )
    .into_iter()
    .map(|m| m.0)
    .collect();
    let eddy_viscosity = eddy::exact(&eddy::model(loaded, &sc, &closure), &sc, &times);
    Ok(Setup {
        scene: sc,
        closure,
        times,
        mf,
        dt,
        reference,
        reference_eps,
        eddy_viscosity,
        lrr_ip,
    })
}

impl Setup {
    /// The run of these members.
    pub fn with_members(self, members: Vec<MemberResult>, wall_seconds: f64) -> HomogeneousRun {
        let steps = members.iter().map(|m| m.steps).max().unwrap_or(0);
        HomogeneousRun {
            scene: self.scene,
            closure: self.closure,
            times: self.times,
            members,
            reference: self.reference,
            reference_eps: self.reference_eps,
            eddy_viscosity: self.eddy_viscosity,
            lrr_ip: self.lrr_ip,
            steps,
            dt: self.dt,
            wall_seconds,
        }
    }
}

/// Integrate every member (no output written).
pub fn integrate(loaded: &Loaded, progress: bool) -> Result<HomogeneousRun> {
    let spec = &loaded.spec;
    if spec.model.variant == Variant::EddyViscosity {
        let sc = Homogeneous::from_spec(spec);
        let closure = Closure::from_spec(&spec.model);
        let dt = default_dt(loaded, &sc);
        return eddy::integrate_eddy(loaded, sc, closure, spec.time.outputs(), dt);
    }
    let setup = setup(loaded)?;
    let (closure, mf, sc, dt, times) = (
        &setup.closure,
        setup.mf,
        &setup.scene,
        setup.dt,
        &setup.times,
    );
    let m = spec.ensemble.members;
    let pb = super::progress::bar(m as u64, progress);
    let done = AtomicU64::new(0);
    let store = if spec.output.particles {
        spec.ensemble.store_members
    } else {
        0
    };
    let start = Instant::now();
    let first = spec.ensemble.first_member;
    let members: Vec<MemberResult> = member_streams(spec.ensemble.seed, first, m)
        .into_par_iter()
        .enumerate()
        .map(|(i, mut rng)| {
            let idx = first + i;
            // The stored members are the first `store_members` of the whole ensemble, by
            // index, so that shards store what one run would.
            let r = run_member(
                closure,
                mf,
                sc,
                spec.scheme(),
                dt,
                times,
                idx,
                idx < store,
                &mut rng,
            );
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d.is_multiple_of(8) {
                pb.set_position(d);
            }
            r
        })
        .collect();
    pb.finish_and_clear();
    Ok(setup.with_members(members, start.elapsed().as_secs_f64()))
}

#[allow(clippy::too_many_arguments)]
fn run_member<R: Rng>(
    closure: &Closure,
    mf: moments::MeanField,
    sc: &Homogeneous,
    scheme: Scheme,
    dt: f64,
    times: &[f64],
    idx: usize,
    store: bool,
    rng: &mut R,
) -> MemberResult {
    let mut sys = LangevinMember::new(closure.clone(), mf, sc.particles);
    let sd = (2.0 / 3.0 * sc.k).sqrt();
    let mut y: Vec<f64> = (0..3 * sc.particles)
        .map(|_| sd * rng.sample::<f64, _>(StandardNormal))
        .collect();
    let mut integ = Integrator::new(scheme, y.len());
    let mut states = Vec::with_capacity(times.len());
    let mut vel = store.then(Vec::new);
    let (mut t, mut step) = (0.0f64, 0u64);
    for &tt in times {
        let marched = march(&mut t, tt, dt, |t, h| {
            crate::run::interrupt::check().map_err(|message| RunFailure {
                step,
                time: t,
                member: idx,
                message,
            })?;
            step += 1;
            integ
                .step(&mut sys, t, h, &mut y, Some(&mut *rng))
                .map_err(|e| RunFailure {
                    step,
                    time: t + h,
                    member: idx,
                    message: e.message,
                })
        });
        if let Err(f) = marched {
            return MemberResult {
                states,
                velocities: vel,
                steps: step - 1,
                failure: Some(f),
            };
        }
        let failure = sys.prepare(t, &y, Stage::Start).err().map(|e| RunFailure {
            step,
            time: t,
            member: idx,
            message: e.message,
        });
        if failure.is_some() {
            return MemberResult {
                states,
                velocities: vel,
                steps: step,
                failure,
            };
        }
        states.push(sys.state);
        if let Some(v) = vel.as_mut() {
            v.extend_from_slice(&y);
        }
    }
    MemberResult {
        states,
        velocities: vel,
        steps: step,
        failure: None,
    }
}
