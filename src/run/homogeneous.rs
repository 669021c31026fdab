//! The homogeneous driver: M seeded members of N particles in parallel (rayon), statistics
//! across members with standard errors, against the exact moment equations.

use super::RunOptions;
use crate::closure::eddy::EddyViscosity;
use crate::closure::moments::{self, langevin_rhs_at, lrr_ip_rhs_at};
use crate::closure::{anisotropy, Closure, M3};
use crate::config::{Loaded, Variant};
use crate::ensemble::{mean_se, mean_se_m3, member_streams};
use crate::error::RunFailure;
use crate::io::plot::{plot, Figure, Series};
use crate::io::{Dataset, RunFile};
use crate::scene::homogeneous::{Homogeneous, LangevinMember, MemberState};
use crate::sde::linear::euler_spectral_radius;
use crate::sde::{march, Integrator, Scheme, SdeSystem};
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
    /// The LRR-IP transport equation (eq. 13).
    pub lrr_ip: Vec<M3>,
    pub steps: u64,
    pub dt: f64,
    pub wall_seconds: f64,
}

/// Ensemble statistics at the output times.
pub struct Stats {
    pub r: Vec<M3>,
    pub r_se: Vec<M3>,
    pub k: Vec<(f64, f64)>,
    pub eps: Vec<(f64, f64)>,
    pub production: Vec<(f64, f64)>,
    pub c0: Vec<(f64, f64)>,
}

impl Stats {
    /// Largest `|mean - reference| / SE` over times and components.
    pub fn max_deviation_in_se(&self, reference: &[M3]) -> f64 {
        let mut worst = 0.0f64;
        for (t, rf) in reference.iter().enumerate().take(self.r.len()) {
            for i in 0..3 {
                for j in i..3 {
                    let se = self.r_se[t][i][j];
                    if se > 0.0 {
                        worst = worst.max((self.r[t][i][j] - rf[i][j]).abs() / se);
                    }
                }
            }
        }
        worst
    }

    /// Largest `|mean eps - reference| / SE` over the outputs (NaN where eps has no
    /// spread: frozen, or omega fixed with a frozen k).
    pub fn eps_deviation_in_se(&self, reference: &[f64]) -> f64 {
        self.eps
            .iter()
            .zip(reference)
            .filter(|((_, se), _)| *se > 0.0)
            .map(|((m, se), r)| (m - r).abs() / se)
            .fold(f64::NAN, f64::max)
    }

    /// `||R - R_ref|| / ||R_ref||` (Frobenius) at output `t`.
    pub fn relative_error(&self, t: usize, reference: &M3) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..3 {
            for j in 0..3 {
                num += (self.r[t][i][j] - reference[i][j]).powi(2);
                den += reference[i][j].powi(2);
            }
        }
        (num / den).sqrt()
    }
}

impl HomogeneousRun {
    pub fn stats(&self) -> Stats {
        let nt = self.times.len();
        let col = |f: &dyn Fn(&MemberState) -> f64| -> Vec<(f64, f64)> {
            (0..nt)
                .map(|t| {
                    mean_se(
                        &self
                            .members
                            .iter()
                            .map(|m| f(&m.states[t]))
                            .collect::<Vec<_>>(),
                    )
                })
                .collect()
        };
        let (r, r_se) = (0..nt)
            .map(|t| {
                mean_se_m3(
                    &self
                        .members
                        .iter()
                        .map(|m| m.states[t].r)
                        .collect::<Vec<_>>(),
                )
            })
            .unzip();
        Stats {
            r,
            r_se,
            k: col(&|s| s.k),
            eps: col(&|s| s.eps),
            production: col(&|s| s.production),
            c0: col(&|s| s.c0),
        }
    }

    /// Energy-budget residual `(dk/dt - (P - eps))/eps` on each output interval, mean and SE
    /// across members (k differenced between outputs, P - eps by the trapezoidal rule).
    pub fn energy_residual(&self) -> Vec<(f64, f64, f64)> {
        let mut out = Vec::new();
        for w in 0..self.times.len().saturating_sub(1) {
            let (ta, tb) = (self.times[w], self.times[w + 1]);
            let res: Vec<f64> = self
                .members
                .iter()
                .map(|m| {
                    let (a, b) = (&m.states[w], &m.states[w + 1]);
                    let dk = (b.k - a.k) / (tb - ta);
                    let pe = 0.5 * ((a.production - a.eps) + (b.production - b.eps));
                    (dk - pe) / (0.5 * (a.eps + b.eps))
                })
                .collect();
            let (m, se) = mean_se(&res);
            out.push((0.5 * (ta + tb), m, se));
        }
        out
    }
}

/// The default step: `cfl / max(omega, |S|)`.
fn default_dt(loaded: &Loaded, sc: &Homogeneous) -> f64 {
    loaded
        .spec
        .integrator
        .dt
        .unwrap_or(loaded.spec.integrator.cfl / sc.omega.max(sc.shear_rate.abs()))
}

pub fn describe(loaded: &Loaded) -> serde_json::Value {
    let sc = Homogeneous::from_spec(&loaded.spec);
    let dt = default_dt(loaded, &sc);
    json!({"scene": sc, "dt": dt, "steps": (loaded.spec.time.end / dt).ceil(),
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
pub fn stationary(closure: &Closure, sc: &Homogeneous) -> Result<(M3, f64)> {
    let mf = sc.mean_field();
    let eps = sc.omega * sc.k;
    let mut c0 = closure.c0(0.0);
    for _ in 0..500 {
        let a = closure.drift_matrix(sc.omega, &mf.grad_u, c0);
        let q = [
            [c0 * eps, 0.0, 0.0],
            [0.0, c0 * eps, 0.0],
            [0.0, 0.0, c0 * eps],
        ];
        let r = moments::lyapunov(&a, &q)
            .ok_or_else(|| anyhow::anyhow!("the frozen drift has no stationary state"))?;
        let c_new = closure.c0(crate::closure::production(&r, &mf.grad_u) / eps);
        if (c_new - c0).abs() < 1e-15 {
            return Ok((r, c0));
        }
        c0 = c_new;
    }
    bail!("C0 fixed point did not converge")
}

fn stationary_c0(closure: &Closure, sc: &Homogeneous) -> Result<f64> {
    let (_, c0) = stationary(closure, sc)?;
    if c0 < 0.0 {
        bail!("the stationary consistent C0 = {c0:.4} < 0 for this shear rate and omega");
    }
    Ok(c0)
}

/// Integrate every member (no output written).
pub fn integrate(loaded: &Loaded, progress: bool) -> Result<HomogeneousRun> {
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
    if closure.variant == Variant::EddyViscosity {
        return integrate_eddy(loaded, sc, closure, times, dt);
    }
    let r0 = {
        let k = sc.k;
        [
            [2.0 / 3.0 * k, 0.0, 0.0],
            [0.0, 2.0 / 3.0 * k, 0.0],
            [0.0, 0.0, 2.0 / 3.0 * k],
        ]
    };
    let c0_init = closure.c0(crate::closure::production(&r0, &mf.grad_u) / mf.k_eps(&r0).1);
    check_stability(
        spec.integrator.scheme,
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
            let r = run_member(
                &closure,
                mf,
                &sc,
                spec.integrator.scheme,
                dt,
                &times,
                idx,
                i < store,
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
    let steps = members.iter().map(|m| m.steps).max().unwrap_or(0);
    Ok(HomogeneousRun {
        scene: sc,
        closure,
        times,
        members,
        reference,
        reference_eps,
        lrr_ip,
        steps,
        dt,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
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
        let failure = sys.prepare(t, &y).err().map(|e| RunFailure {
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

/// The eddy-viscosity model: k alone, through the same integrator without diffusion.
fn integrate_eddy(
    loaded: &Loaded,
    sc: Homogeneous,
    closure: Closure,
    times: Vec<f64>,
    dt: f64,
) -> Result<HomogeneousRun> {
    let spec = &loaded.spec;
    let mut ev = EddyViscosity {
        c_mu: closure.c_mu,
        nu_t: spec.model.nu_t.unwrap_or_default(),
        mixing_length: spec.model.mixing_length.unwrap_or(0.1),
        omega: sc.omega,
        grad_u: sc.grad_u(),
        eps_equation: sc.epsilon_equation,
    };
    let mut y = vec![sc.k, sc.omega * sc.k];
    y.truncate(ev.dim());
    let mut integ = Integrator::new(spec.integrator.scheme, y.len());
    let start = Instant::now();
    let (mut t, mut steps) = (0.0f64, 0u64);
    let mut states = Vec::new();
    let s = ev.strain();
    let state = |ev: &EddyViscosity, y: &[f64]| {
        let (k, eps) = if sc.frozen {
            (sc.k, sc.omega * sc.k)
        } else {
            (y[0], ev.eps(y))
        };
        MemberState {
            r: ev.reynolds_stress(k, eps),
            k,
            eps,
            production: ev.nu_t(k, eps) * s * s,
            c0: 0.0,
        }
    };
    for &tt in &times {
        steps += march(&mut t, tt, dt, |t, h| {
            integ.step(
                &mut ev,
                t,
                h,
                &mut y,
                None::<&mut rand_xoshiro::Xoshiro256PlusPlus>,
            )
        })
        .map_err(|e| anyhow::anyhow!("{e}"))?;
        states.push(state(&ev, &y));
    }
    // Reference: with omega fixed and nu_T = C_mu k^2/eps, k(t) = k0 exp((C_mu S^2/omega -
    // omega) t); with the eps equation, RK4 of the k-eps pair at 1/100 of the time scale.
    let rate = closure.c_mu * sc.shear_rate * sc.shear_rate / sc.omega - sc.omega;
    let (reference, reference_eps) = if sc.epsilon_equation.is_some() && !sc.frozen {
        let mut ev = ev.clone();
        let mut yr = vec![sc.k, sc.omega * sc.k];
        let mut tr = 0.0;
        let h = 0.01 / sc.omega.max(sc.shear_rate.abs());
        times
            .iter()
            .map(|&tt| {
                march::<()>(&mut tr, tt, h, |_, h| {
                    rk4(&mut ev, &mut yr, h);
                    Ok(())
                })
                .expect("infallible");
                let st = state(&ev, &yr);
                (st.r, st.eps)
            })
            .unzip()
    } else {
        times
            .iter()
            .map(|&t| {
                let k = if sc.frozen {
                    sc.k
                } else {
                    sc.k * (rate * t).exp()
                };
                (ev.reynolds_stress(k, sc.omega * k), sc.omega * k)
            })
            .unzip()
    };
    Ok(HomogeneousRun {
        lrr_ip: Vec::new(),
        scene: sc,
        closure,
        members: vec![MemberResult {
            states,
            velocities: None,
            steps,
            failure: None,
        }],
        reference,
        reference_eps,
        times,
        steps,
        dt,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

/// One classical RK4 step of an ODE system.
fn rk4(sys: &mut impl SdeSystem, y: &mut [f64], h: f64) {
    let n = y.len();
    let mut k = vec![vec![0.0; n]; 4];
    let mut yt = y.to_vec();
    for stage in 0..4 {
        if stage > 0 {
            let c = if stage == 3 { 1.0 } else { 0.5 };
            for i in 0..n {
                yt[i] = y[i] + c * h * k[stage - 1][i];
            }
        }
        sys.drift(0.0, &yt, &mut k[stage]);
    }
    for i in 0..n {
        y[i] += h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
    }
}

fn flat(v: &[M3]) -> Vec<f64> {
    v.iter().flat_map(|m| m.iter().flatten().copied()).collect()
}

/// Run, then write `run.h5`, `summary.json` and `reynolds_stress.png`.
pub fn run(loaded: &Loaded, opts: &RunOptions) -> Result<serde_json::Value> {
    let r = integrate(loaded, opts.progress)?;
    let failure = r.members.iter().find_map(|m| m.failure.clone());
    // Keep what every member completed: the output times all members reached.
    let nt = r.members.iter().map(|m| m.states.len()).min().unwrap_or(0);
    if let Some(f) = &failure {
        eprintln!("{f} (statistics are written for the {nt} output times all members reached)");
    }
    let r = HomogeneousRun {
        times: r.times[..nt].to_vec(),
        reference: r.reference[..nt.min(r.reference.len())].to_vec(),
        reference_eps: r.reference_eps[..nt.min(r.reference_eps.len())].to_vec(),
        lrr_ip: r.lrr_ip[..nt.min(r.lrr_ip.len())].to_vec(),
        members: r
            .members
            .into_iter()
            .map(|mut m| {
                m.states.truncate(nt);
                m
            })
            .collect(),
        ..r
    };
    let s = r.stats();
    std::fs::create_dir_all(&opts.out)?;
    let mut file = RunFile::new(&loaded.resolved, r.scene.kind, loaded.spec.ensemble.seed);
    let n = r.scene.particles;
    file.push(Dataset::u8("/particles/kind", vec![n], vec![0; n]));
    let first = loaded.spec.ensemble.first_member;
    for (i, mem) in r.members.iter().enumerate() {
        let m = first + i;
        if let Some(v) = &mem.velocities {
            let t = v.len() / (3 * n);
            file.push(Dataset::f64(
                format!("/members/{m}/time"),
                vec![t],
                r.times[..t].to_vec(),
            ));
            file.push(Dataset::f64(
                format!("/members/{m}/velocity"),
                vec![t, n, 3],
                v.clone(),
            ));
        }
    }
    file.push(Dataset::f64("/stats/time", vec![nt], r.times.clone()));
    file.push(Dataset::f64(
        "/stats/reynolds_stress",
        vec![nt, 3, 3],
        flat(&s.r),
    ));
    file.push(Dataset::f64(
        "/stats/reynolds_stress_stderr",
        vec![nt, 3, 3],
        flat(&s.r_se),
    ));
    for (name, v) in [
        ("k", &s.k),
        ("epsilon", &s.eps),
        ("production", &s.production),
        ("c0", &s.c0),
    ] {
        file.push(Dataset::f64(
            format!("/stats/{name}"),
            vec![nt],
            v.iter().map(|x| x.0).collect(),
        ));
        file.push(Dataset::f64(
            format!("/stats/{name}_stderr"),
            vec![nt],
            v.iter().map(|x| x.1).collect(),
        ));
    }
    file.push(Dataset::f64(
        "/reference/reynolds_stress",
        vec![nt, 3, 3],
        flat(&r.reference),
    ));
    file.push(Dataset::f64(
        "/reference/epsilon",
        vec![nt],
        r.reference_eps.clone(),
    ));
    if !r.lrr_ip.is_empty() {
        file.push(Dataset::f64(
            "/reference/lrr_ip_reynolds_stress",
            vec![nt, 3, 3],
            flat(&r.lrr_ip),
        ));
    }
    file.write(&opts.out.join("run.h5"))?;
    let summary = summarize(loaded, &r, &s, failure.as_ref());
    crate::io::atomic::write_json(&opts.out.join("summary.json"), &summary)?;
    if loaded.spec.output.plot && nt > 1 {
        plot_stresses(&r, &s, &opts.out.join("reynolds_stress.png"))?;
    }
    if let Some(f) = failure {
        return Err(f.into());
    }
    Ok(summary)
}

fn summarize(
    loaded: &Loaded,
    r: &HomogeneousRun,
    s: &Stats,
    failure: Option<&RunFailure>,
) -> serde_json::Value {
    let nt = r.times.len();
    let m = r.members.len();
    let last = nt.saturating_sub(1);
    let (rl, kl, el) = (
        s.r.get(last).copied().unwrap_or_default(),
        s.k.get(last).map_or(0.0, |x| x.0),
        s.eps.get(last).map_or(0.0, |x| x.0),
    );
    let shear = r.scene.shear_rate;
    let c_mu = r.closure.c_mu;
    let nu_t = c_mu * kl * kl / el;
    let rel = if nt > 0 {
        s.relative_error(last, &r.reference[last])
    } else {
        f64::NAN
    };
    let ps = (m * r.scene.particles) as f64 * r.steps as f64 / r.wall_seconds.max(1e-12);
    json!({
        "status": if failure.is_some() { "failed" } else { "ok" },
        "failure": failure.map(|f| f.to_string()),
        "scene": r.scene.kind,
        "variant": format!("{:?}", r.closure.variant),
        "members": m,
        "particles": r.scene.particles,
        "steps": r.steps,
        "dt": r.dt,
        "omega_dt": r.scene.omega * r.dt,
        "scheme": loaded.spec.integrator.scheme.name(),
        "wall_seconds": r.wall_seconds,
        "threads": rayon::current_num_threads(),
        "particle_steps_per_second": ps,
        "max_deviation_from_reference_in_se": if m > 1 { s.max_deviation_in_se(&r.reference) } else { f64::NAN },
        "max_deviation_from_lrr_ip_in_se": if m > 1 && !r.lrr_ip.is_empty() { s.max_deviation_in_se(&r.lrr_ip) } else { f64::NAN },
        "relative_error_at_end": rel,
        "epsilon_equation": r.scene.epsilon_equation.map(|(c1, c2)| json!({"ceps1": c1, "ceps2": c2})),
        "max_deviation_of_epsilon_in_se": if m > 1 { s.eps_deviation_in_se(&r.reference_eps) } else { f64::NAN },
        "stationary_lyapunov": if r.scene.frozen { stationary(&r.closure, &r.scene).ok().map(|x| x.0) } else { None },
        "final": {
            "time": r.times.get(last),
            "reynolds_stress": rl,
            "reference": r.reference.get(last),
            "k": kl,
            "epsilon": el,
            "anisotropy": if kl > 0.0 { Some(anisotropy(&rl)) } else { None },
            "minus_uv": -rl[0][1],
            "nu_t_S": nu_t * shear,
            "effective_c_mu": if shear != 0.0 { -rl[0][1] * el / (kl * kl * shear) } else { f64::NAN },
        },
    })
}

fn plot_stresses(r: &HomogeneousRun, s: &Stats, path: &std::path::Path) -> Result<()> {
    let comps = [
        (0, 0, "<u'u'>"),
        (1, 1, "<v'v'>"),
        (2, 2, "<w'w'>"),
        (0, 1, "<u'v'>"),
    ];
    let component = |v: &[M3], i: usize, j: usize| -> Vec<(f64, f64)> {
        r.times.iter().zip(v).map(|(&t, m)| (t, m[i][j])).collect()
    };
    let mut series = Vec::new();
    for (c, &(i, j, name)) in comps.iter().enumerate() {
        let mut sim = Series::line(format!("{name} ensemble"), component(&s.r, i, j), c);
        sim.band = r
            .times
            .iter()
            .zip(s.r.iter().zip(&s.r_se))
            .map(|(&t, (m, e))| (t, m[i][j] - 3.0 * e[i][j], m[i][j] + 3.0 * e[i][j]))
            .collect();
        series.push(sim);
        series.push(Series::markers(
            format!("{name} moment equations"),
            component(&r.reference, i, j),
            c,
        ));
    }
    plot(
        path,
        &Figure {
            title: "Reynolds stresses: ensemble mean (band: 3 standard errors) and exact moments",
            x_label: "time t (s)",
            y_label: "Reynolds stress (m^2/s^2)",
            log_x: false,
            log_y: false,
        },
        &series,
    )
}
