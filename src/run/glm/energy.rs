//! The fluctuation-energy budget of a GLM channel, per bin (issue 21's channel C0 check):
//! the trace of the Langevin model's second-moment equation in the flow,
//!
//! `dk/dt = P + L + T + W`,
//!
//! with `P = -<u'v'> dU/dy` the production, `L = <u' . G (u - <u>)> + 3/2 <C0 eps>` the
//! Langevin terms' rate of work on `u' = u - U` (measured on the particles), `T =
//! -d<v' k'>/dy` the turbulent transport (third moments) and `W` what is left: the SPH
//! forces' work on the fluctuations (pair pressure and viscosity, the wall) and what the
//! bins' estimates miss. The model is consistent where `L = -eps` (NOTES.md: eq. 14's C0
//! with the particles' own k and stress makes the trace `P - eps`; a fixed C0 gives
//! `(1 - C2) P - eps` with LRR-IP, and eq. 17's k in place of the particles' adds
//! `-C1 eps (k_particles / k - 1)`). Every term is a mean over the members' time-averaged
//! profiles with its SE across members; `dk/dt` is each member's least-squares slope of
//! its bin's k over the averaged outputs.

use super::diagnostics::line;
use super::profile::{gradient, MemberProfile};
use super::statistics::{across, Averages};
use super::GlmRun;
use crate::run::channel::profiles::Bins;

/// Per bin, the mean and SE across members of one term.
#[derive(Clone, Debug, Default)]
pub struct Term {
    pub mean: Vec<f64>,
    pub se: Vec<f64>,
}

/// The energy budget per bin (units m^2/s^3).
#[derive(Clone, Debug, Default)]
pub struct EnergyBudget {
    pub production: Term,
    /// `L`, the Langevin terms' work ([`MemberProfile::langevin_rate`]).
    pub langevin: Term,
    /// The noise's part of `L`, `3/2 <C0 eps>`.
    pub noise: Term,
    /// The closure's eps (what `-L` must equal).
    pub epsilon: Term,
    /// `L + eps`: zero where the closure is consistent.
    pub langevin_excess: Term,
    /// The turbulent energy flux `<v' k'>` (m^3/s^3), whose `-d/dy` is `transport`.
    pub flux: Term,
    pub transport: Term,
    pub dk_dt: Term,
    /// `dk/dt - (P + L + T)`: the SPH forces' work and what the estimates miss.
    pub residual: Term,
}

impl EnergyBudget {
    /// The terms by their `/profiles/average/energy/` names.
    pub fn terms(&self) -> [(&'static str, &Term); 9] {
        [
            ("production", &self.production),
            ("langevin", &self.langevin),
            ("noise", &self.noise),
            ("epsilon", &self.epsilon),
            ("langevin_plus_epsilon", &self.langevin_excess),
            ("flux", &self.flux),
            ("transport", &self.transport),
            ("dk_dt", &self.dk_dt),
            ("residual", &self.residual),
        ]
    }
}

/// Mean and SE across members of per-member profiles `x[m][b]`.
fn term(x: &[Vec<f64>], nb: usize) -> Term {
    let (mean, se) = (0..nb)
        .map(|b| crate::ensemble::mean_se(&x.iter().map(|v| v[b]).collect::<Vec<_>>()))
        .unzip();
    Term { mean, se }
}

/// The budget of the time average `a` of `r` (its members' averaged profiles, and their
/// per-output profiles for `dk/dt`).
pub fn budget(r: &GlmRun, bins: &Bins, a: &Averages) -> EnergyBudget {
    let nb = bins.count;
    // The mean profile the fluctuations are about: the ensemble's.
    let refs: Vec<&MemberProfile> = a.members.iter().collect();
    let (u, _) = across(&refs, nb, |p, b| p.u[b]);
    let dudy = gradient(&u, bins.width);
    let times: Vec<f64> = a.outputs.iter().map(|&k| r.time[k]).collect();
    let (mut pr, mut la, mut ep, mut ex, mut tr, mut dk, mut re) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    let (mut fl, mut no) = (vec![], vec![]);
    for (k, p) in a.members.iter().enumerate() {
        let production: Vec<f64> = (0..nb).map(|b| -p.stress[b][0][1] * dudy[b]).collect();
        let transport: Vec<f64> = gradient(&p.energy_flux, bins.width)
            .iter()
            .map(|g| -g)
            .collect();
        let rate: Vec<f64> = (0..nb)
            .map(|b| {
                let series: Vec<f64> = a.outputs.iter().map(|&o| r.profiles[o][k].k(b)).collect();
                line(&times, &series).2
            })
            .collect();
        let residual = (0..nb)
            .map(|b| rate[b] - production[b] - p.langevin_rate[b] - transport[b])
            .collect();
        ex.push((0..nb).map(|b| p.langevin_rate[b] + p.eps[b]).collect());
        la.push(p.langevin_rate.clone());
        ep.push(p.eps.clone());
        pr.push(production);
        tr.push(transport);
        fl.push(p.energy_flux.clone());
        no.push(p.noise_rate.clone());
        dk.push(rate);
        re.push(residual);
    }
    EnergyBudget {
        production: term(&pr, nb),
        langevin: term(&la, nb),
        noise: term(&no, nb),
        epsilon: term(&ep, nb),
        langevin_excess: term(&ex, nb),
        flux: term(&fl, nb),
        transport: term(&tr, nb),
        dk_dt: term(&dk, nb),
        residual: term(&re, nb),
    }
}

/// The consistency of the closure over the bins `range` (indices): the mean over them of
/// `-L / eps` (1 where consistent), its extremes, and the largest and rms of
/// `(L + eps) / SE` (Student's t with M - 1 degrees of freedom where consistent).
pub fn consistency(e: &EnergyBudget, range: &[usize]) -> serde_json::Value {
    let ratio: Vec<f64> = range
        .iter()
        .map(|&b| -e.langevin.mean[b] / e.epsilon.mean[b])
        .collect();
    let z: Vec<f64> = range
        .iter()
        .map(|&b| e.langevin_excess.mean[b] / e.langevin_excess.se[b])
        .filter(|z| z.is_finite())
        .collect();
    let n = ratio.len().max(1) as f64;
    serde_json::json!({
        "minus_langevin_over_epsilon": {
            "mean": ratio.iter().sum::<f64>() / n,
            "min": ratio.iter().copied().fold(f64::INFINITY, f64::min),
            "max": ratio.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        },
        "langevin_plus_epsilon_z": (!z.is_empty()).then(|| serde_json::json!({
            "max": z.iter().map(|v| v.abs()).fold(0.0, f64::max),
            "rms": (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt(),
        })),
        "bins": range.len(),
    })
}
