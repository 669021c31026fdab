//! Ensemble statistics: means over all particles and members, standard errors across
//! members, and the energy-budget residual.

use super::HomogeneousRun;
use crate::closure::M3;
use crate::ensemble::{mean_se, mean_se_m3};
use crate::scene::homogeneous::MemberState;

/// Largest `|mean - reference| / SE` over the six components (where SE > 0).
pub fn max_z(mean: &M3, se: &M3, reference: &M3) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..3 {
        for j in i..3 {
            if se[i][j] > 0.0 {
                worst = worst.max((mean[i][j] - reference[i][j]).abs() / se[i][j]);
            }
        }
    }
    worst
}

fn frobenius(m: &M3) -> f64 {
    m.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

/// Ensemble statistics at the output times.
pub struct Stats {
    pub r: Vec<M3>,
    pub r_se: Vec<M3>,
    /// The members' mean-field k (held fixed in frozen-ou).
    pub k: Vec<(f64, f64)>,
    /// The particles' own energy `tr R / 2`.
    pub energy: Vec<(f64, f64)>,
    pub eps: Vec<(f64, f64)>,
    pub production: Vec<(f64, f64)>,
    pub c0: Vec<(f64, f64)>,
}

impl Stats {
    /// Largest `|mean - reference| / SE` over times and components.
    pub fn max_deviation_in_se(&self, reference: &[M3]) -> f64 {
        reference
            .iter()
            .zip(self.r.iter().zip(&self.r_se))
            .map(|(rf, (m, se))| max_z(m, se, rf))
            .fold(0.0, f64::max)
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
        let diff: M3 =
            std::array::from_fn(|i| std::array::from_fn(|j| self.r[t][i][j] - reference[i][j]));
        frobenius(&diff) / frobenius(reference)
    }

    /// `||SE|| / ||R_ref||` at output `t`: the part of [`Stats::relative_error`] the
    /// ensemble size explains.
    pub fn relative_stderr(&self, t: usize, reference: &M3) -> f64 {
        frobenius(&self.r_se[t]) / frobenius(reference)
    }
}

/// A time average of a stationary ensemble: each member's stresses averaged over the
/// outputs from `from_time` on, then mean and standard error across members. Members
/// are independent, so the SE accounts for the correlation between a member's outputs
/// without modelling it.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct TimeAverage {
    pub from_time: f64,
    pub outputs: usize,
    pub reynolds_stress: M3,
    pub stderr: M3,
}

impl HomogeneousRun {
    /// The time average over the outputs at or after `from_time` (`None` if there are none).
    pub fn time_average(&self, from_time: f64) -> Option<TimeAverage> {
        let first = self.times.iter().position(|&t| t >= from_time)?;
        let n = self.times.len() - first;
        let per_member: Vec<M3> = self
            .members
            .iter()
            .map(|m| {
                let mut a = [[0.0; 3]; 3];
                for s in &m.states[first..] {
                    for i in 0..3 {
                        for j in 0..3 {
                            a[i][j] += s.r[i][j] / n as f64;
                        }
                    }
                }
                a
            })
            .collect();
        let (reynolds_stress, stderr) = mean_se_m3(&per_member);
        Some(TimeAverage {
            from_time: self.times[first],
            outputs: n,
            reynolds_stress,
            stderr,
        })
    }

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
            energy: col(&|s| 0.5 * (s.r[0][0] + s.r[1][1] + s.r[2][2])),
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
