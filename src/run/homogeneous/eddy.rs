//! The eddy-viscosity model in a homogeneous scene: k (or k and eps) through the same
//! integrator, without diffusion, against its closed form or RK4.

use super::{HomogeneousRun, MemberResult};
use crate::closure::eddy::EddyViscosity;
use crate::closure::Closure;
use crate::config::Loaded;
use crate::scene::homogeneous::{Homogeneous, MemberState};
use crate::sde::{march, Integrator, SdeSystem};
use anyhow::Result;
use std::time::Instant;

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
) -> Result<HomogeneousRun> {
    let spec = &loaded.spec;
    let mut ev = model(loaded, &sc, &closure);
    let mut y = vec![sc.k, sc.omega * sc.k];
    y.truncate(ev.dim());
    let mut integ = Integrator::new(spec.scheme(), y.len());
    let start = Instant::now();
    let (mut t, mut steps) = (0.0f64, 0u64);
    let mut states = Vec::new();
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
        states.push(state(&ev, &sc, &y));
    }
    let ex = exact(&ev, &sc, &times);
    let (reference, reference_eps) = ex.iter().map(|m| (m.r, m.eps)).unzip();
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
        eddy_viscosity: ex,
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
