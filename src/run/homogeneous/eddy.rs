//! The eddy-viscosity model in a homogeneous scene: k (or k and eps) through the same
//! integrator, without diffusion, against its closed form or RK4. Checkpointed like
//! every scene: the clock, the step count, `[k]` or `[k, eps]` and the outputs reached
//! (attribute `driver = "eddy"`).

use super::{HomogeneousRun, MemberResult};
use crate::closure::eddy::EddyViscosity;
use crate::closure::Closure;
use crate::config::Loaded;
use crate::io::h5::{read_all, Dataset, RunFile};
use crate::run::runner::{Ensemble, Outcome, Stop};
use crate::scene::homogeneous::{Homogeneous, MemberState};
use crate::sde::{march, Integrator, SdeSystem};
use anyhow::{bail, Result};
use std::path::Path;
use std::time::Instant;

/// The eddy-viscosity ODE between two steps: what its checkpoint holds.
#[derive(Clone, Debug, Default)]
pub struct EddyState {
    pub t: f64,
    pub steps: u64,
    pub y: Vec<f64>,
    /// The model's mean fields at the outputs reached.
    pub states: Vec<MemberState>,
}

/// Write `s` to the checkpoint `path` (atomically).
pub fn write_checkpoint(path: &Path, loaded: &Loaded, s: &EddyState) -> Result<()> {
    let mut f = RunFile::new(&loaded.resolved, "homogeneous", loaded.spec.ensemble.seed);
    f.string_attrs
        .push(("kind".into(), super::checkpoint::KIND.into()));
    f.string_attrs.push(("driver".into(), "eddy".into()));
    let times = loaded.spec.time.outputs()[..s.states.len()].to_vec();
    f.push(Dataset::f64("/times", vec![times.len()], times));
    f.push(Dataset::f64("/eddy/t", vec![1], vec![s.t]));
    f.push(Dataset::u64("/eddy/steps", vec![1], vec![s.steps]));
    f.push(Dataset::f64("/eddy/y", vec![s.y.len()], s.y.clone()));
    f.push(Dataset::f64(
        "/eddy/states",
        vec![s.states.len(), super::STATE_LEN],
        s.states.iter().flat_map(|m| m.pack()).collect(),
    ));
    f.write_checkpoint(path)
}

/// The state of an eddy-viscosity checkpoint (`driver = "eddy"`).
pub fn read_checkpoint(f: &hdf5::File, shown: &str) -> Result<EddyState> {
    let f64s = |p: &str| read_all::<f64>(f, p, shown);
    let states = f64s("eddy/states")?;
    if !states.len().is_multiple_of(super::STATE_LEN) {
        bail!("{shown}: eddy/states is not [T, {}]", super::STATE_LEN);
    }
    Ok(EddyState {
        t: f64s("eddy/t")?[0],
        steps: read_all::<u64>(f, "eddy/steps", shown)?[0],
        y: f64s("eddy/y")?,
        states: states
            .chunks_exact(super::STATE_LEN)
            .map(MemberState::unpack)
            .collect(),
    })
}

/// The eddy-viscosity model: k alone, through the same integrator without diffusion.
/// The scene's eddy-viscosity model: the closure's C_mu, the model card's nu_T source.
pub(super) fn model(loaded: &Loaded, sc: &Homogeneous, closure: &Closure) -> EddyViscosity {
    let spec = &loaded.spec;
    EddyViscosity {
        c_mu: closure.c_mu,
        nu_t: spec.model.nu_t.unwrap_or_default(),
        mixing_length: spec.model.mixing_length.unwrap_or(0.1),
        omega: sc.omega,
        grad_u: sc.grad_u(),
        eps_equation: sc.epsilon_equation,
    }
}

/// The model's mean fields for state `y` (`[k]` or `[k, eps]`; k held when frozen).
fn state(ev: &EddyViscosity, sc: &Homogeneous, y: &[f64]) -> MemberState {
    let (k, eps) = if sc.frozen {
        (sc.k, sc.omega * sc.k)
    } else {
        (y[0], ev.eps(y))
    };
    let s = ev.strain();
    MemberState {
        r: ev.reynolds_stress(k, eps),
        k,
        eps,
        production: ev.nu_t(k, eps) * s * s,
        c0: 0.0,
    }
}

/// The model's solution at `times` from `k0` (and `eps0 = omega k0`): RK4 at 1/100 of the
/// shortest time scale (for nu_T = C_mu k^2/eps with omega fixed it is the closed form
/// `k0 exp((C_mu S^2/omega - omega) t)` to 1e-10).
pub(super) fn exact(ev: &EddyViscosity, sc: &Homogeneous, times: &[f64]) -> Vec<MemberState> {
    let mut ev = ev.clone();
    let mut y = vec![sc.k, sc.omega * sc.k];
    y.truncate(ev.dim());
    let mut t = 0.0;
    let h = 0.01 / sc.omega.max(sc.shear_rate.abs());
    times
        .iter()
        .map(|&tt| {
            if !sc.frozen {
                march::<()>(&mut t, tt, h, |_, h| {
                    rk4(&mut ev, &mut y, h);
                    Ok(())
                })
                .expect("infallible");
            }
            state(&ev, sc, &y)
        })
        .collect()
}

pub(super) fn integrate_eddy(
    loaded: &Loaded,
    sc: Homogeneous,
    closure: Closure,
    times: Vec<f64>,
    dt: f64,
    how: super::Resumable,
    from: Option<EddyState>,
) -> Result<HomogeneousRun> {
    let spec = &loaded.spec;
    let every = spec.output.checkpoint_every;
    let ev = model(loaded, &sc, &closure);
    let st = from.unwrap_or_else(|| {
        let mut y = vec![sc.k, sc.omega * sc.k];
        y.truncate(ev.dim());
        EddyState {
            y,
            ..Default::default()
        }
    });
    let steps_resumed = st.steps;
    let integ = Integrator::new(spec.scheme(), st.y.len());
    let start = Instant::now();
    let mut run = EddyRun {
        ev,
        integ,
        st,
        sc: &sc,
        times: &times,
        dt,
        loaded,
        failure: None,
    };
    match crate::run::runner::drive(&mut run, &times, every, &how) {
        Outcome::Finished => {}
        Outcome::Failed => bail!("{}", run.failure.unwrap_or_default()),
        Outcome::Interrupted(message) => bail!("{message}"),
        Outcome::CheckpointFailed(e) => return Err(e),
    }
    let EddyRun { ev, st, .. } = run;
    let ex = exact(&ev, &sc, &times);
    let (reference, reference_eps) = ex.iter().map(|m| (m.r, m.eps)).unzip();
    Ok(HomogeneousRun {
        lrr_ip: Vec::new(),
        scene: sc,
        closure,
        members: vec![MemberResult {
            last: Vec::new(),
            states: st.states,
            velocities: None,
            steps: st.steps,
            failure: None,
        }],
        reference,
        reference_eps,
        eddy_viscosity: ex,
        times,
        steps: st.steps,
        dt,
        steps_resumed,
        wall_seconds: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    })
}

/// The eddy-viscosity model's ODE as the runner drives it: one deterministic member
/// (the zero-noise closure), its state `[k]` or `[k, eps]`.
struct EddyRun<'a> {
    ev: EddyViscosity,
    integ: Integrator,
    st: EddyState,
    sc: &'a Homogeneous,
    times: &'a [f64],
    dt: f64,
    loaded: &'a Loaded,
    failure: Option<String>,
}

impl Ensemble for EddyRun<'_> {
    fn recorded(&self) -> usize {
        self.st.states.len()
    }

    fn advance(&mut self, n: usize) -> std::result::Result<(), Stop> {
        while self.st.states.len() < n {
            let tt = self.times[self.st.states.len()];
            let EddyState { t, y, steps, .. } = &mut self.st;
            let (ev, integ) = (&mut self.ev, &mut self.integ);
            let marched = march::<Stop>(t, tt, self.dt, |t, h| {
                crate::run::runner::check()?;
                if let Err(e) = integ.step(ev, t, h, y, None) {
                    self.failure = Some(format!("step {}, t = {}: {e}", *steps + 1, t + h));
                    return Err(Stop::Failed);
                }
                // Counted here, so that a segment stopped midway keeps its steps.
                *steps += 1;
                Ok(())
            });
            marched?;
            self.st.states.push(state(&self.ev, self.sc, &self.st.y));
        }
        Ok(())
    }

    fn checkpoint(&self, path: &std::path::Path) -> Result<()> {
        write_checkpoint(path, self.loaded, &self.st)
    }

    fn clock(&self) -> String {
        format!("t = {} s", crate::io::plot::short(self.st.t))
    }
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
