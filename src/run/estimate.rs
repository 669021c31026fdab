//! How long a run will take, before it starts: steps and particle-steps from the resolved
//! configuration, and a cost per particle-step measured on this project's machine
//! (`summary.json`'s `particle_steps_per_second` of the reference runs, one thread).

use crate::config::MemberKind;
use crate::run::Loaded;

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
    let r = &loaded.resolved;
    let steps = crate::sde::march::step_count(&r.outputs, r.dt);
    let (particles, rate, basis) = match r.members {
        MemberKind::SphChannel | MemberKind::GlmParticles => {
            let p = r.channel();
            let (rate, basis) = match (&p.langevin, &p.turbulent) {
                (Some(lm), _) => match (lm.mean, lm.pressure) {
                    (_, crate::config::PressureKind::Cloud) => (
                        1.0e5,
                        "GLM with the cloud's mean pressure: 1.0e5 fluid particle-steps/s",
                    ),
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
                r.ensemble.members
            } else {
                1
            };
            (p.fluid_particles() * members, rate, basis)
        }
        MemberKind::LangevinParticles => {
            let sc = r.homogeneous();
            (
                sc.particles * r.ensemble.members,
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
