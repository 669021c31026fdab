//! One member of a homogeneous Langevin ensemble: its particles' `u'`, its Wiener process
//! and the eps its eps equation carries (a [`Member`] of the one driver), started from an
//! isotropic Gaussian; and what the ensemble records at each output (every member's mean
//! fields, the stored members' particles).

use crate::io::h5::{Dataset, RunFile};
use crate::run::members::{self, Member};
use crate::scene::homogeneous::{Homogeneous, LangevinMember, MemberState};
use crate::sde::{Brownian, SdeSystem, Stage};
use rand::RngExt;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

impl crate::sde::Carries for LangevinMember {
    /// The eps its eps equation carries (NaN before the first step).
    fn carried(&self) -> Vec<f64> {
        vec![self.carried_eps()]
    }
    fn restore_carried(&mut self, v: &[f64]) -> Result<(), String> {
        match v {
            [eps] => {
                self.set_carried_eps(*eps);
                Ok(())
            }
            _ => Err(format!("{} carried values, not 1 (eps)", v.len())),
        }
    }
}

/// Member `index` at t = 0: isotropic Gaussian `u'` with variance `2k/3`, drawn from its
/// own stream `rng`; `noise` drives its steps, `sys` is its system.
pub fn start(
    index: usize,
    scene: &Homogeneous,
    sys: LangevinMember,
    scheme: crate::sde::Scheme,
    mut rng: Xoshiro256PlusPlus,
    noise: Brownian,
) -> Member<LangevinMember> {
    let sd = (2.0 / 3.0 * scene.k).sqrt();
    let y = (0..3 * scene.particles)
        .map(|_| sd * rng.sample::<f64, _>(StandardNormal))
        .collect();
    Member::new(index, sys, scheme, y, Some(noise))
}

/// What a homogeneous ensemble records at its outputs.
#[derive(Clone, Debug, Default)]
pub struct Records {
    /// Per member, its mean fields at the outputs reached.
    pub states: Vec<Vec<MemberState>>,
    /// Per member, every particle's `u'` at the outputs reached, for a stored member.
    pub velocities: Vec<Option<Vec<f64>>>,
}

/// The recorder of a homogeneous ensemble: `records` and the members' indices.
pub struct Recorder {
    pub records: Records,
    pub index: Vec<usize>,
    pub times: Vec<f64>,
}

impl members::Record<LangevinMember> for Recorder {
    type Saved = Records;
    /// The member's mean fields, and its particles' `u'` if it is stored.
    type Item = (MemberState, Option<Vec<f64>>);

    fn recorded(&self, k: usize) -> usize {
        self.records.states[k].len()
    }

    fn observe(
        &self,
        t: f64,
        k: usize,
        m: &mut Member<LangevinMember>,
    ) -> Result<Self::Item, String> {
        // The mean fields of the state at `t`, not of the last stage.
        m.sys
            .prepare(t, &m.y, Stage::Start)
            .map_err(|e| e.message)?;
        let stored = self.records.velocities[k].is_some();
        Ok((m.sys.state, stored.then(|| m.y.clone())))
    }

    fn keep(&mut self, k: usize, _t: f64, (state, velocity): Self::Item) {
        self.records.states[k].push(state);
        if let (Some(v), Some(u)) = (self.records.velocities[k].as_mut(), velocity) {
            v.extend(u);
        }
    }

    fn push(&self, f: &mut RunFile) {
        // The members may stand at different outputs (an interrupted segment): every
        // member's records, NaN beyond its own count.
        let nt = (0..self.records.states.len())
            .map(|k| self.recorded(k))
            .max()
            .unwrap_or(0);
        members::push_times(f, &self.times[..nt]);
        let m = self.records.states.len();
        let len = super::STATE_LEN;
        let mut states = vec![f64::NAN; m * nt * len];
        for (i, s) in self.records.states.iter().enumerate() {
            for (t, st) in s.iter().enumerate() {
                states[(i * nt + t) * len..(i * nt + t + 1) * len].copy_from_slice(&st.pack());
            }
        }
        f.push(Dataset::f64("/homogeneous/state", vec![m, nt, len], states));
        f.push(Dataset::u64(
            "/homogeneous/outputs",
            vec![m],
            self.records.states.iter().map(|s| s.len() as u64).collect(),
        ));
        for (v, index) in self.records.velocities.iter().zip(&self.index) {
            if let Some(v) = v {
                f.push(Dataset::f64(
                    format!("/homogeneous/stored/{index}/velocity"),
                    vec![v.len()],
                    v.clone(),
                ));
            }
        }
    }

    fn restore(&mut self, saved: Records) {
        self.records = saved;
    }
}
