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
pub(super) fn integrate_eddy(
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
