//! How long a run will take, before it starts: steps and particle-steps from the resolved
//! configuration, and a cost per particle-step measured on this project's machine
//! (`summary.json`'s `particle_steps_per_second` of the reference runs, one thread).

use super::{channel, homogeneous};
use crate::config::{Loaded, MemberKind};

/// How long a run will take, estimated before it starts: its steps, its particle-steps
/// (summed over members) and a cost per particle-step measured on this project's 2-core
/// x86_64 machine on one thread (docs/validation.md; a faster machine or more threads
/// take less).
pub struct Estimate {
    pub steps: u64,
    pub particle_steps: f64,
    pub seconds: f64,
    pub basis: &'static str,
}

pub fn estimate(loaded: &Loaded) -> Option<Estimate> {
    let spec = &loaded.spec;
    let outputs = spec.time.outputs();
    let (steps, particles, rate, basis) = match spec.members() {
        MemberKind::SphChannel | MemberKind::GlmParticles => {
            let p = crate::scene::poiseuille::Poiseuille::from_spec(spec);
            let dt = channel::step_size(spec, &p);
            let steps = crate::sde::march::step_count(&outputs, dt);
            let (rate, basis) = match (&p.langevin, &p.turbulent) {
                (Some(lm), _) => match (lm.mean, lm.pressure) {
                    (_, crate::config::PressureKind::Slab) => (
                        2.5e5,
                        "GLM with the slab pressure: 2.5e5 fluid particle-steps/s",
                    ),
                    (crate::config::MeanKind::EnsembleKernel, _) => {
                        (1.0e5, "GLM, ensemble kernel: 1.0e5 fluid particle-steps/s")
                    }
                    _ => (
                        1.9e5,
                        "GLM with the SPH pressure: 1.9e5 fluid particle-steps/s",
                    ),
                },
                (None, Some(_)) => (
                    4.5e5,
                    "eddy-viscosity channel: 4.5e5 fluid particle-steps/s",
                ),
                (None, None) => (1.0e6, "laminar channel: 1.0e6 fluid particle-steps/s"),
            };
            let members = if p.langevin.is_some() {
                spec.ensemble.members
            } else {
                1
            };
            (steps, p.fluid_particles() * members, rate, basis)
        }
        MemberKind::LangevinParticles => {
            let sc = crate::scene::homogeneous::Homogeneous::from_spec(spec);
            let dt = homogeneous::default_dt(loaded, &sc);
            let steps = crate::sde::march::step_count(&outputs, dt);
            (
                steps,
                sc.particles * spec.ensemble.members,
                5.0e7,
                "homogeneous Langevin particles: 5e7 particle-steps/s",
            )
        }
        MemberKind::EddyViscosityOde => return None,
    };
    let particle_steps = steps as f64 * particles as f64;
    Some(Estimate {
        steps,
        particle_steps,
        seconds: particle_steps / rate,
        basis,
    })
}
