//! The eddy-viscosity model in a homogeneous scene: k (or k and eps) through the same
//! integrator, without diffusion, against its closed form or RK4. Checkpointed like
//! every scene: the clock, the step count, `[k]` or `[k, eps]` and the outputs reached
//! (attribute `driver = "eddy"`).

use super::{HomogeneousRun, MemberResult};
use crate::closure::eddy::EddyViscosity;
use crate::closure::Closure;
use crate::io::h5::{read_all, Dataset, RunFile};
use crate::run::members::{self, Member, Members, Snapshot};
use crate::run::Loaded;
use crate::scene::homogeneous::{Homogeneous, MemberState};
use crate::sde::{march, SdeSystem};
use anyhow::{bail, Result};

/// The eddy-viscosity ODE between two steps: its one member and the model's mean fields
/// at the outputs reached.
pub type EddyState = Snapshot<Vec<MemberState>>;

/// Push the records (`states`) into a checkpoint.
fn push(f: &mut RunFile, loaded: &Loaded, states: &[MemberState]) {
    f.string_attrs.push(("driver".into(), "eddy".into()));
    members::push_times(f, &loaded.resolved.outputs[..states.len()]);
    f.push(Dataset::f64(
        "/eddy/states",
        vec![states.len(), super::STATE_LEN],
        states.iter().flat_map(|m| m.pack()).collect(),
    ));
}

/// The state of an eddy-viscosity checkpoint (`driver = "eddy"`).
pub fn read_checkpoint(f: &hdf5::File, shown: &str) -> Result<EddyState> {
    let members = members::checkpoint::read(f, shown, false)?;
    let states = read_all::<f64>(f, "eddy/states", shown)?;
    if !states.len().is_multiple_of(super::STATE_LEN) {
        bail!("{shown}: eddy/states is not [T, {}]", super::STATE_LEN);
    }
    Ok(Snapshot {
        members,
        record: states
            .chunks_exact(super::STATE_LEN)
            .map(MemberState::unpack)
            .collect(),
    })
}

impl crate::sde::Carries for EddyViscosity {}

/// The eddy-viscosity model: k alone, through the same integrator without diffusion.
/// The scene's eddy-viscosity model: the closure's C_mu, the model card's nu_T source.
pub(super) fn model(sc: &Homogeneous, closure: &Closure) -> EddyViscosity {
    EddyViscosity {
        c_mu: closure.c_mu,
        nu_t: sc.nu_t,
        mixing_length: sc.mixing_length,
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
    let ev = model(&sc, &closure);
    let mut y = vec![sc.k, sc.omega * sc.k];
    y.truncate(ev.dim());
    let member = Member::new(0, ev, loaded.resolved.scheme, y, None);
    let record = Recorder {
        sc: &sc,
        loaded,
        states: Vec::new(),
    };
    let mut run = Members::new(
        vec![member],
        record,
        &times,
        dt,
        loaded,
        "homogeneous",
        false,
    );
    if let Some(st) = from {
        run.resume_from(st)?;
    }
    let driven = run.drive(&how);
    if let Some((f, _, _)) = run.failure {
        bail!("{f}");
    }
    let steps = run.steps();
    let states = run.record.states;
    let ev = run.members.swap_remove(0).sys;
    let ex = exact(&ev, &sc, &times);
    let (reference, reference_eps) = ex.iter().map(|m| (m.r, m.eps)).unzip();
    Ok(HomogeneousRun {
        lrr_ip: Vec::new(),
        scene: sc,
        closure,
        members: vec![MemberResult {
            last: Vec::new(),
            states,
            velocities: None,
            steps,
            failure: None,
        }],
        reference,
        reference_eps,
        eddy_viscosity: ex,
        times,
        steps,
        dt,
        steps_resumed: driven.steps_resumed,
        wall_seconds: driven.wall_seconds,
        threads: rayon::current_num_threads(),
    })
}

/// What the eddy-viscosity ODE records at each output: the model's mean fields.
struct Recorder<'a> {
    sc: &'a Homogeneous,
    loaded: &'a Loaded,
    states: Vec<MemberState>,
}

impl members::Record<EddyViscosity> for Recorder<'_> {
    type Saved = Vec<MemberState>;
    type Item = MemberState;

    fn recorded(&self, _k: usize) -> usize {
        self.states.len()
    }

    fn observe(
        &self,
        _t: f64,
        _k: usize,
        m: &mut Member<EddyViscosity>,
    ) -> Result<MemberState, String> {
        Ok(state(&m.sys, self.sc, &m.y))
    }

    fn keep(&mut self, _k: usize, _t: f64, item: MemberState) {
        self.states.push(item);
    }

    fn push(&self, f: &mut RunFile) {
        push(f, self.loaded, &self.states);
    }

    fn restore(&mut self, saved: Vec<MemberState>) {
        self.states = saved;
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
