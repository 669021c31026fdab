//! The homogeneous driver: M seeded members of N particles in parallel (rayon), statistics
//! across members with standard errors, against the exact moment equations.

pub mod checkpoint;
pub mod eddy;
pub mod member;
mod output;
mod stats;

pub use output::{resume, run, write, STATE_LEN};
pub use stats::{Stats, TimeAverage};

use crate::closure::moments::{self, langevin_rhs_at, lrr_ip_rhs_at};
use crate::closure::Variant;
use crate::closure::{Closure, M3};
use crate::ensemble::member_streams;
use crate::error::RunFailure;
use crate::run::members::{Member, Members};
use crate::run::runner::Outcome;
use crate::run::Loaded;
use crate::scene::homogeneous::{Homogeneous, LangevinMember, MemberState};
use crate::sde::linear::euler_spectral_radius;
use crate::sde::Brownian;
use crate::sde::Scheme;
use anyhow::{bail, Result};
use rayon::prelude::*;
use serde_json::json;

/// One member's record at the output times.
pub struct MemberResult {
    pub states: Vec<MemberState>,
    pub velocities: Option<Vec<f64>>,
    /// Every particle's `u'` at the end (empty where not kept: a merged run, the
    /// eddy-viscosity model), for the pathwise error of a sweep.
    pub last: Vec<f64>,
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
    /// Member-steps (summed over the members) already taken when this process began (a
    /// resumed run): the speed counts only the later ones over `wall_seconds`, which is
    /// this process's.
    pub steps_resumed: u64,
    pub wall_seconds: f64,
    /// The threads it ran on (a merged run: the shards' largest).
    pub threads: usize,
}

pub fn describe(loaded: &Loaded) -> serde_json::Value {
    let cfg = &loaded.resolved;
    let (sc, dt) = (cfg.homogeneous(), cfg.dt);
    let steps = crate::sde::march::step_count(&cfg.outputs, dt);
    json!({"scene": sc, "dt": dt, "steps": steps, "scheme": cfg.scheme.name(),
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

/// Euler–Maruyama's known bias where it is large: its stationary covariance for the
/// initial drift `A` and noise `C0 eps I` solves `R = M R M^T + Q dt` (`M = I + A dt`),
/// not `A R + R A^T + Q = 0`; for an OU process of rate omega its variance is
/// `1/(1 - omega dt/2)` of the exact one. A warning when the traces differ by more than
/// 1 %; none for the other schemes (exact, or second order).
pub fn scheme_bias(loaded: &Loaded, setup: &Setup) -> Option<String> {
    if loaded.resolved.scheme != Scheme::EulerMaruyama {
        return None;
    }
    let (a, q, dt) = (setup.initial_drift, setup.initial_noise, setup.dt);
    let exact = moments::lyapunov(&a, &[[q, 0.0, 0.0], [0.0, q, 0.0], [0.0, 0.0, q]])?;
    let m: M3 = std::array::from_fn(|i| {
        std::array::from_fn(|j| f64::from(u8::from(i == j)) + a[i][j] * dt)
    });
    let mut r = [[0.0; 3]; 3];
    for _ in 0..1_000_000 {
        let mr = crate::closure::mat_mul(&m, &r);
        let mut next = crate::closure::mat_mul(&mr, &crate::closure::transpose(&m));
        for (i, row) in next.iter_mut().enumerate() {
            row[i] += q * dt;
        }
        let change = (0..3).map(|i| (next[i][i] - r[i][i]).abs()).sum::<f64>();
        r = next;
        if change <= 1e-13 * (r[0][0] + r[1][1] + r[2][2]).abs() {
            break;
        }
    }
    let tr = |x: &M3| x[0][0] + x[1][1] + x[2][2];
    let bias = tr(&r) / tr(&exact) - 1.0;
    (bias.abs() > 0.01).then(|| {
        format!(
            "warning: Euler–Maruyama at integrator.dt = {dt} biases the stationary variance of the initial drift by {:+.1} % (an OU process of rate omega: 1/(1 - omega dt/2)); integrator.scheme = \"exponential\" is exact for it",
            100.0 * bias
        )
    })
}

/// The stationary covariance of the frozen scene (Lyapunov equation) and its C0.
///
/// With a consistent C0 (LRR-IP, or a user G) the drift matrix does not depend on C0, so
/// the Lyapunov solution is linear in it, `R = C0 R_1`, and the consistent value
/// `C0 = f(R)` (affine in R) solves `C0 = f(0) + (f(R_1) - f(0)) C0` exactly. A G that
/// reads the stress (through `P/eps`) is that solve at a given `P/eps`, iterated to the
/// fixed point `P/eps = P(R)/eps`.
pub fn stationary(closure: &Closure, sc: &Homogeneous) -> Result<(M3, f64)> {
    moments::stationary(closure, &sc.mean_field(), sc.k).map_err(|e| anyhow::anyhow!(e))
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
    /// The drift matrix of `u'` and the noise intensity `C0 eps` at the isotropic start
    /// (what Euler–Maruyama's stability and bias are judged on).
    pub initial_drift: M3,
    pub initial_noise: f64,
}

/// The set-up of a Langevin ensemble (the eddy-viscosity variant has its own driver).
pub fn setup(loaded: &Loaded) -> Result<Setup> {
    let cfg = &loaded.resolved;
    let sc = cfg.homogeneous().clone();
    let mut closure = cfg.closure.clone();
    let times = cfg.outputs.clone();
    if sc.frozen && closure.variant != Variant::EddyViscosity {
        // Frozen means every coefficient: a consistent C0 is frozen at its stationary
        // value, the fixed point of C0 -> R (Lyapunov) -> P/eps -> C0 (eq. 14).
        let c0 = stationary_c0(&closure, &sc)?;
        closure.c0 = crate::closure::C0Mode::Fixed(c0);
    }
    let dt = cfg.dt;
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
    let initial_drift = closure.drift_matrix(
        mf.omega,
        &mf.grad_u,
        c0_init,
        crate::closure::production(&r0, &mf.grad_u) / eps0,
    );
    check_stability(cfg.scheme, &initial_drift, dt)?;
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
    let eddy_viscosity = eddy::exact(&eddy::model(&sc, &closure), &sc, &times);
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
        initial_drift,
        initial_noise: c0_init * eps0,
    })
}

impl Setup {
    /// The run of these members.
    pub fn with_members(
        self,
        members: Vec<MemberResult>,
        wall_seconds: f64,
        threads: usize,
    ) -> HomogeneousRun {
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
            steps_resumed: 0,
            wall_seconds,
            threads,
        }
    }
}

/// What a homogeneous run resumes: its members, or the eddy-viscosity model's ODE.
pub enum From {
    Members(checkpoint::HomogeneousState),
    Eddy(eddy::EddyState),
}

/// Where a homogeneous run keeps its checkpoints, and what it resumes from.
pub type Resumable<'a> = crate::run::Resumable<'a, From>;

/// Integrate every member (no output written).
pub fn integrate(loaded: &Loaded, progress: bool) -> Result<HomogeneousRun> {
    integrate_with(loaded, progress, Resumable::default())
}

/// Integrate every member in segments between checkpoints (members in parallel within a
/// segment): the segments end at output times, so they do not change a single step.
pub fn integrate_with(
    loaded: &Loaded,
    progress: bool,
    mut resume: Resumable,
) -> Result<HomogeneousRun> {
    let cfg = &loaded.resolved;
    if cfg.members == crate::config::MemberKind::EddyViscosityOde {
        let (sc, closure, dt) = (cfg.homogeneous().clone(), cfg.closure.clone(), cfg.dt);
        let from = match resume.from.take() {
            Some(From::Eddy(s)) => Some(s),
            Some(From::Members(_)) => {
                bail!("a checkpoint of Langevin members for the eddy-viscosity model")
            }
            None => None,
        };
        let times = cfg.outputs.clone();
        return eddy::integrate_eddy(loaded, sc, closure, times, dt, resume, from);
    }
    let setup = setup(loaded)?;
    let m = cfg.ensemble.members;
    let store = cfg.stored_members();
    let first = cfg.ensemble.first_member;
    let scene = &setup.scene;
    let members: Vec<Member<LangevinMember>> = member_streams(cfg.ensemble.seed, first, m)
        .into_par_iter()
        .enumerate()
        .map(|(i, rng)| {
            let noise = Brownian::member(cfg.ensemble.seed, first + i, cfg.noise_refine);
            let sys = LangevinMember::new(setup.closure.clone(), setup.mf, scene.particles);
            member::start(first + i, scene, sys, cfg.scheme, rng, noise).keeping_no_last_good()
        })
        .collect();
    let index: Vec<usize> = members.iter().map(|m| m.index).collect();
    let record = member::Recorder {
        records: member::Records {
            states: vec![Vec::new(); m],
            // The stored members are the first `store_members` of the whole ensemble, by
            // index, so that shards store what one run would.
            velocities: index.iter().map(|&i| (i < store).then(Vec::new)).collect(),
        },
        index,
        times: setup.times.clone(),
    };
    let mut run = Members::new(
        members,
        record,
        &setup.times,
        setup.dt,
        loaded,
        "homogeneous",
        progress,
    );
    match resume.from.take() {
        Some(From::Members(st)) => run.resume_from(st)?,
        Some(From::Eddy(_)) => {
            bail!("a checkpoint of the eddy-viscosity model for Langevin members")
        }
        None => {}
    }
    let driven = run.drive(&resume);
    match driven.outcome {
        Outcome::Finished | Outcome::Failed => {}
        Outcome::Interrupted(message) => bail!("{message}"),
        Outcome::CheckpointFailed(e) => return Err(e),
    }
    let failure = run.failure.take().map(|f| f.0);
    let member::Records { states, velocities } = run.record.records;
    let results = run
        .members
        .into_iter()
        .zip(states.into_iter().zip(velocities))
        .map(|(m, (states, velocities))| MemberResult {
            failure: failure.clone().filter(|f| f.member == m.index),
            last: m.y,
            states,
            velocities,
            steps: m.steps,
        })
        .collect();
    let mut run = setup.with_members(results, driven.wall_seconds, rayon::current_num_threads());
    run.steps_resumed = driven.member_steps_resumed;
    Ok(run)
}
