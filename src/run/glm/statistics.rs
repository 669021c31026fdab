//! The statistics of a GLM run (or of its merged shards), pure functions of what the
//! members recorded (their profile sums at the outputs, [`super::profile`]): per output
//! the means and SEs across members and the shear-stress budget; the time average with
//! its wall units, log-law slope, budget, mean-profile fluctuation and particle
//! dispersion; the closure the GLM implies in 1-D. Computed once, in [`statistics`];
//! the summary, the plots and `run.h5` read them and compute nothing.

use super::profile::{self, MemberProfile};
use super::reference::{self, Implied};
use super::GlmRun;
use crate::run::channel::profiles::Bins;
use crate::run::Loaded;
use crate::scene::mixing_length::MixingLengthChannel;
use anyhow::Result;
use serde_json::json;

/// Per bin: the mean and SE across members of each scalar of [`scalars`], by name.
pub type Scalars = Vec<(&'static str, Vec<f64>, Vec<f64>)>;

/// The statistics of a GLM run (or of its merged shards).
pub struct Statistics {
    pub bins: Bins,
    /// Per output (`[T, nb]` each): every scalar's mean and SE across members.
    pub profiles: Scalars,
    /// Per output, the Reynolds stress's mean and SE across members, `[T, nb, 3, 3]`.
    pub stress: (Vec<f64>, Vec<f64>),
    /// Per output, the shear-stress budget of the members' mean profile.
    pub budgets: Vec<Budget>,
    /// The closure the GLM implies in 1-D, and its channel.
    pub implied: Implied,
    pub glm_1d: MixingLengthChannel,
    /// The time average, when any output is in its range.
    pub average: Option<Averaged>,
}

/// The time-averaged statistics.
pub struct Averaged {
    pub a: Averages,
    /// Every scalar's mean and SE across members, `[nb]` each.
    pub profiles: Scalars,
    /// The Reynolds stress's mean and SE across members, `[nb, 3, 3]`.
    pub stress: (Vec<f64>, Vec<f64>),
    /// The wall-unit diagnostics and the shear-stress budget.
    pub s: Summary,
    /// The implied 1-D solution's log-law slope over the same range.
    pub implied_slope: Option<f64>,
    /// The mean profile's fluctuation about its time average ([`mean_profile_rms`]).
    pub mean_profile_rms: serde_json::Value,
    /// The stored members' lateral dispersion ([`dispersion`]).
    pub dispersion: serde_json::Value,
    /// The fraction of particles whose C0 was clipped at zero (`model.c0_clip`).
    pub c0_clipped_fraction: f64,
    /// The profile's error against the implied 1-D solution (as `Summary::error_vs_1d`).
    pub error_vs_implied: f64,
    /// The fluctuation-energy budget per bin ([`super::energy`]).
    pub energy: super::energy::EnergyBudget,
    /// Its consistency check over the bins with `y+ >= 100` ([`super::energy::consistency`]).
    pub energy_consistency: serde_json::Value,
}

/// The mean and SE across `frames` of every scalar of [`scalars`], per bin.
fn scalars_across(frames: &[&MemberProfile], nb: usize) -> Scalars {
    scalars()
        .into_iter()
        .map(|(name, get)| {
            let (mean, se) = across(frames, nb, get);
            (name, mean, se)
        })
        .collect()
}

/// The Reynolds stress's mean and SE across `frames`, `[nb, 3, 3]`.
fn stress_across(frames: &[&MemberProfile], nb: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut mean, mut se) = (vec![0.0; nb * 9], vec![0.0; nb * 9]);
    for b in 0..nb {
        for c in 0..9 {
            let x: Vec<f64> = frames.iter().map(|p| p.stress[b][c / 3][c % 3]).collect();
            let (a, s) = crate::ensemble::mean_se(&x);
            mean[b * 9 + c] = a;
            se[b * 9 + c] = s;
        }
    }
    (mean, se)
}

/// The statistics of `r`: pure functions of its recorded profiles.
pub fn statistics(loaded: &Loaded, r: &GlmRun) -> Result<Statistics> {
    let bins = Bins::new(&r.scene);
    let nb = bins.count;
    let nu = r.scene.viscosity;
    let mut profiles: Scalars = scalars()
        .into_iter()
        .map(|(name, _)| (name, Vec::new(), Vec::new()))
        .collect();
    let (mut rs, mut rs_se) = (Vec::new(), Vec::new());
    let mut budgets = Vec::new();
    for f in &r.profiles {
        let refs: Vec<&MemberProfile> = f.iter().collect();
        for (k, (_, mean, se)) in scalars_across(&refs, nb).into_iter().enumerate() {
            profiles[k].1.extend(mean);
            profiles[k].2.extend(se);
        }
        let (a, b) = stress_across(&refs, nb);
        rs.extend(a);
        rs_se.extend(b);
        budgets.push(shear_budget(&refs, &bins, nu));
    }
    let lm = r.scene.langevin.as_ref().expect("GLM");
    let implied = reference::implied(&lm.closure, lm.k_from, lm.eps_from)?;
    let turbulent = r.scene.turbulent.as_ref().expect("a turbulent scene");
    let glm_1d = reference::channel(&turbulent.reference, &implied);
    let average = averages(r, loaded).map(|a| {
        let refs: Vec<&MemberProfile> = a.members.iter().collect();
        let profiles = scalars_across(&refs, nb);
        let stress = stress_across(&refs, nb);
        let s = summarise(r, &bins, &a);
        let implied_slope = slope_1d(&glm_1d, &bins, &turbulent.reference);
        let u_1d: Vec<f64> = bins.centres().iter().map(|&y| glm_1d.velocity(y)).collect();
        let error_vs_implied =
            crate::run::channel::profiles::error_vs_reference(&r.scene, &bins, &s.u, &u_1d);
        let cells = a.members.iter().map(|p| p.c0_clipped.len()).sum::<usize>();
        let c0_clipped_fraction =
            a.members.iter().flat_map(|p| &p.c0_clipped).sum::<f64>() / cells.max(1) as f64;
        let energy = super::energy::budget(r, &bins, &a);
        let (half, nu) = (0.5 * r.scene.width, r.scene.viscosity);
        let us = (r.scene.body_force * half).sqrt();
        let outer: Vec<usize> = (0..nb)
            .filter(|&b| {
                let y = bins.centres()[b];
                y.min(r.scene.width - y) * us / nu >= 100.0
            })
            .collect();
        let energy_consistency = super::energy::consistency(&energy, &outer);
        Averaged {
            energy,
            energy_consistency,
            error_vs_implied,
            c0_clipped_fraction,
            mean_profile_rms: mean_profile_rms(r, &bins, &a),
            dispersion: dispersion(r, &bins, &a),
            a,
            profiles,
            stress,
            s,
            implied_slope,
        }
    });
    Ok(Statistics {
        bins,
        profiles,
        stress: (rs, rs_se),
        budgets,
        implied,
        glm_1d,
        average,
    })
}

/// Averaged quantities of a finished run, for the summary, the file and the plots.
pub struct Averages {
    pub from: f64,
    pub to: f64,
    /// Indices of the averaged outputs.
    pub outputs: Vec<usize>,
    /// Per member, time-averaged.
    pub members: Vec<MemberProfile>,
}

pub fn averages(r: &GlmRun, loaded: &Loaded) -> Option<Averages> {
    let cfg = &loaded.resolved;
    let idx: Vec<usize> = (0..r.time.len())
        .filter(|&k| r.time[k] >= cfg.average_from - 1e-9 * cfg.end)
        .collect();
    let idx = if idx.is_empty() {
        r.time.len().checked_sub(1).into_iter().collect()
    } else {
        idx
    };
    let frames: Vec<&Vec<MemberProfile>> = idx.iter().map(|&k| &r.profiles[k]).collect();
    if frames.is_empty() {
        return None;
    }
    Some(Averages {
        from: r.time[idx[0]],
        to: r.time[*idx.last().expect("non-empty")],
        members: profile::time_average(&frames),
        outputs: idx,
    })
}

/// How much the instantaneous mean profile fluctuates about its time average, over the
/// averaged outputs and the bins with `y+ >= 100`, in units of `u* = sqrt(F e)`: a single
/// member's bin means (what one realisation's mean operator sees) and the ensemble's;
/// `_detrended` about each bin's least-squares line in time instead (a flow that is still
/// accelerating would otherwise count its drift as fluctuation).
pub fn mean_profile_rms(r: &GlmRun, bins: &Bins, a: &Averages) -> serde_json::Value {
    let nb = bins.count;
    let half = 0.5 * r.scene.width;
    let us = (r.scene.body_force * half).sqrt();
    let nu = r.scene.viscosity;
    let centres = bins.centres();
    let outer: Vec<usize> = (0..nb)
        .filter(|&b| centres[b].min(r.scene.width - centres[b]) * us / nu >= 100.0)
        .collect();
    let frames: Vec<&Vec<MemberProfile>> = a.outputs.iter().map(|&k| &r.profiles[k]).collect();
    let times: Vec<f64> = a.outputs.iter().map(|&k| r.time[k]).collect();
    // Per bin: the ensemble's and each member's series over the averaged outputs.
    let m = a.members.len();
    let (mut s, mut n) = ([0.0f64; 4], [0usize; 4]);
    for &b in &outer {
        let ens: Vec<f64> = frames
            .iter()
            .map(|f| f.iter().map(|p| p.u[b]).sum::<f64>() / m as f64)
            .collect();
        let mut add = |k: usize, x: &[f64]| {
            let (about_mean, about_line) = residuals(&times, x);
            s[k] += about_mean;
            s[k + 1] += about_line;
            n[k] += x.len();
            n[k + 1] += x.len();
        };
        add(2, &ens);
        for k in 0..m {
            let x: Vec<f64> = frames.iter().map(|f| f[k].u[b]).collect();
            add(0, &x);
        }
    }
    let rms = |k: usize| (s[k] / n[k].max(1) as f64).sqrt() / us;
    json!({
        "member": rms(0),
        "member_detrended": rms(1),
        "ensemble": rms(2),
        "ensemble_detrended": rms(3),
        "members": m,
        "outputs": frames.len(),
    })
}

/// Sums of squared residuals of `x(t)` about its mean and about its least-squares line
/// (the flow's drift removed).
fn residuals(t: &[f64], x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (tm, xm) = (t.iter().sum::<f64>() / n, x.iter().sum::<f64>() / n);
    let stt: f64 = t.iter().map(|v| (v - tm).powi(2)).sum();
    let stx: f64 = t.iter().zip(x).map(|(a, b)| (a - tm) * (b - xm)).sum();
    let slope = if stt > 0.0 { stx / stt } else { 0.0 };
    let about_mean = x.iter().map(|v| (v - xm).powi(2)).sum();
    let about_line = t
        .iter()
        .zip(x)
        .map(|(a, b)| (b - xm - slope * (a - tm)).powi(2))
        .sum();
    (about_mean, about_line)
}

/// Lateral dispersion of the stored members' particles that start the averaging window
/// at `0.2 e < z < 0.8 e`: `<(y_end - y_start)^2> / (2 T)`, against the diffusivity the
/// Langevin equation gives free particles, `<v'v'> T_L` with `T_L = -1/G_22` (averaged
/// over those bins): how far SPH lets the particles carry their fluctuations.
pub fn dispersion(r: &GlmRun, bins: &Bins, a: &Averages) -> serde_json::Value {
    let Some((_, pos, _, _)) = r.stored.first() else {
        return json!(null);
    };
    let (Some(&i0), Some(&i1)) = (a.outputs.first(), a.outputs.last()) else {
        return json!(null);
    };
    if i1 <= i0 {
        return json!(null);
    }
    let (n, d) = (r.kind.len(), r.scene.dimension);
    let half = 0.5 * r.scene.width;
    let in_band = |y: f64| {
        let z = y.min(r.scene.width - y);
        z > 0.2 * half && z < 0.8 * half
    };
    let (mut s, mut cnt) = (0.0, 0usize);
    for i in (0..n).filter(|&i| r.kind[i] == 0) {
        let (y0, y1) = (pos[(i0 * n + i) * d + 1], pos[(i1 * n + i) * d + 1]);
        if in_band(y0) {
            s += (y1 - y0).powi(2);
            cnt += 1;
        }
    }
    let span = r.time[i1] - r.time[i0];
    let measured = s / cnt.max(1) as f64 / (2.0 * span);
    let lm = r.scene.langevin.as_ref().expect("GLM");
    let refs: Vec<&MemberProfile> = a.members.iter().collect();
    let nb = bins.count;
    let (vv, _) = across(&refs, nb, |p, b| p.stress[b][1][1]);
    let (k, _) = across(&refs, nb, |p, b| p.k_closure[b]);
    let (eps, _) = across(&refs, nb, |p, b| p.eps[b]);
    let (c0, _) = across(&refs, nb, |p, b| p.c0[b]);
    let (u, _) = across(&refs, nb, |p, b| p.u[b]);
    let (uv, _) = across(&refs, nb, |p, b| p.stress[b][0][1]);
    let band: Vec<usize> = (0..nb).filter(|&b| in_band(bins.centres()[b])).collect();
    let free = band
        .iter()
        .map(|&b| {
            let omega = eps[b] / k[b];
            // P/eps of the mean profile (a G that reads the stress needs it).
            let (lo, hi) = (b.saturating_sub(1), (b + 1).min(nb - 1));
            let dudy = (u[hi] - u[lo]) / (bins.width * (hi - lo).max(1) as f64);
            let g = lm
                .closure
                .g(omega, &[[0.0; 3]; 3], c0[b], -uv[b] * dudy / eps[b]);
            vv[b] * (-1.0 / g[1][1])
        })
        .sum::<f64>()
        / band.len().max(1) as f64;
    json!({
        "measured": measured,
        "free_langevin": free,
        "ratio": measured / free,
        "particles": cnt,
        "seconds": span,
    })
}

/// The shear-stress budget of the members' mean profile, per bin: the viscous stress
/// `nu dU/dy`, the wall's share and the mean operator's ([`force_stress`] of the
/// wall particles' force and of the Langevin drift's net momentum), and the total with
/// the turbulent `-<u'v'>`.
pub struct Budget {
    viscous: Vec<f64>,
    wall: Vec<f64>,
    mean_operator: Vec<f64>,
    total: Vec<f64>,
}

impl Budget {
    /// The parts' `/profiles/shear_stress/` names, in the order of [`Budget::parts`] (the
    /// turbulent one is a profile of its own).
    pub const NAMES: [&'static str; 4] = ["viscous", "wall", "mean_operator", "total"];

    pub fn parts(&self) -> [&Vec<f64>; 4] {
        [&self.viscous, &self.wall, &self.mean_operator, &self.total]
    }
}

fn shear_budget(members: &[&MemberProfile], bins: &Bins, nu: f64) -> Budget {
    let (u, _) = across(members, bins.count, |p, b| p.u[b]);
    let (uv, _) = across(members, bins.count, |p, b| -p.stress[b][0][1]);
    let (fw, _) = across(members, bins.count, |p, b| p.wall_accel[b]);
    let viscous: Vec<f64> = profile::gradient(&u, bins.width)
        .iter()
        .map(|g| nu * g)
        .collect();
    let (fl, _) = across(members, bins.count, |p, b| p.drift_accel[b]);
    let wall = force_stress(&fw, bins.width);
    let mean_operator = force_stress(&fl, bins.width);
    let total = (0..bins.count)
        .map(|b| viscous[b] + uv[b] + wall[b] + mean_operator[b])
        .collect();
    Budget {
        viscous,
        wall,
        mean_operator,
        total,
    }
}

/// The wall-unit diagnostics and the shear-stress budget of the averaged profiles.
pub struct Summary {
    pub u: Vec<f64>,
    pub u_se: Vec<f64>,
    pub viscous: Vec<f64>,
    pub turbulent: Vec<f64>,
    /// The wall's share ([`force_stress`]), in `total`.
    pub wall: Vec<f64>,
    /// The mean operator's share (the Langevin drift's net momentum), in `total`.
    pub mean_operator: Vec<f64>,
    pub total: Vec<f64>,
    pub u_star: [f64; 2],
    pub u_star_force_balance: f64,
    pub re_bulk: f64,
    pub re_tau: f64,
    pub error_vs_1d: f64,
    pub log_slope: Option<f64>,
    /// The fit's range of y+ (the bins' y+ in the run's wall units).
    pub log_range: [f64; 2],
    /// The SE across members of the slope (each member's averaged profile, the same y+).
    pub log_slope_se: Option<f64>,
    pub log_slope_1d: Option<f64>,
    /// Mean over the lower-half bins with `y+ >= 100` of `-<u'v'> / (u*^2 (1 - y/e))`.
    pub turbulent_share: f64,
    /// Largest `|total - u*^2 (1 - y/e)| / u*^2` over the bins with `y+ >= 100`, with
    /// `u* = sqrt(F e)`.
    pub budget_error: f64,
    /// Over the bins with `0.1 e < y < 1.9 e`: the largest and the rms of
    /// `(total - u*^2 (1 - y/e)) / SE`, the SE of `-<u'v'>` across members (`None` for
    /// one member).
    pub budget_z: Option<[f64; 2]>,
}

pub fn summarise(r: &GlmRun, bins: &Bins, a: &Averages) -> Summary {
    let nb = bins.count;
    let refs: Vec<&MemberProfile> = a.members.iter().collect();
    let (u, u_se) = across(&refs, nb, |p, b| p.u[b]);
    let (turbulent, _) = across(&refs, nb, |p, b| -p.stress[b][0][1]);
    let nu = r.scene.viscosity;
    let Budget {
        viscous,
        wall,
        mean_operator,
        total,
    } = shear_budget(&refs, bins, nu);
    let mm = a.members.len().max(1) as f64;
    let u_star = [0, 1].map(|w| a.members.iter().map(|p| p.u_star[w]).sum::<f64>() / mm);
    let bulk = a.members.iter().map(|p| p.bulk).sum::<f64>() / mm;
    let half = 0.5 * r.scene.width;
    let fb = (r.scene.body_force * half).sqrt();
    let t = r.scene.turbulent.as_ref().expect("turbulent");
    let rf = &t.reference;
    let centres = bins.centres();
    let u_ref: Vec<f64> = centres.iter().map(|&y| rf.velocity(y)).collect();
    let error_vs_1d = crate::run::channel::profiles::error_vs_reference(&r.scene, bins, &u, &u_ref);
    let us = 0.5 * (u_star[0] + u_star[1]);
    let re_tau = us * half / nu;
    let lower: Vec<usize> = (0..nb).filter(|&b| centres[b] < half).collect();
    let yp: Vec<f64> = lower.iter().map(|&b| centres[b] * u_star[0] / nu).collect();
    let up: Vec<f64> = lower.iter().map(|&b| u[b] / u_star[0]).collect();
    // 100 <= y+ <= 0.2 Re_tau in the run's own wall units (y <= 0.2 e), as the 1-D
    // solutions' slopes are taken in theirs.
    let hi = 0.2 * u_star[0] * half / nu;
    let outer: Vec<usize> = (0..nb)
        .filter(|&b| centres[b].min(r.scene.width - centres[b]) * fb / nu >= 100.0)
        .collect();
    let share = outer
        .iter()
        .filter(|&&b| centres[b] < half)
        .map(|&b| turbulent[b] / (fb * fb * (1.0 - centres[b] / half)))
        .collect::<Vec<_>>();
    // The SE of the total across members (each member's own budget; their mean is `total`).
    let per_member: Vec<Vec<f64>> = refs
        .iter()
        .map(|p| shear_budget(&[*p], bins, nu).total)
        .collect();
    let total_se: Vec<f64> = (0..nb)
        .map(|b| crate::ensemble::mean_se(&per_member.iter().map(|t| t[b]).collect::<Vec<_>>()).1)
        .collect();
    let z: Vec<f64> = (0..nb)
        .filter(|&b| centres[b] > 0.1 * half && centres[b] < 1.9 * half)
        .map(|b| (total[b] - fb * fb * (1.0 - centres[b] / half)) / total_se[b])
        .collect();
    Summary {
        budget_z: (!z.is_empty() && z.iter().all(|v| v.is_finite())).then(|| {
            [
                z.iter().map(|v| v.abs()).fold(0.0, f64::max),
                (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt(),
            ]
        }),
        turbulent_share: share.iter().sum::<f64>() / share.len().max(1) as f64,
        budget_error: outer
            .iter()
            .map(|&b| (total[b] - fb * fb * (1.0 - centres[b] / half)).abs() / (fb * fb))
            .fold(0.0, f64::max),
        u,
        u_se,
        viscous,
        turbulent,
        wall,
        mean_operator,
        total,
        u_star,
        u_star_force_balance: fb,
        re_bulk: bulk * half / nu,
        re_tau,
        error_vs_1d,
        log_slope: crate::scene::mixing_length::log_slope(&yp, &up, 100.0, hi),
        log_range: [100.0, hi],
        log_slope_se: {
            let per: Option<Vec<f64>> = a
                .members
                .iter()
                .map(|p| {
                    let up: Vec<f64> = lower.iter().map(|&b| p.u[b] / u_star[0]).collect();
                    crate::scene::mixing_length::log_slope(&yp, &up, 100.0, hi)
                })
                .collect();
            per.filter(|v| v.len() > 1)
                .map(|v| crate::ensemble::mean_se(&v).1)
        },
        log_slope_1d: slope_1d(rf, bins, rf),
    }
}

/// The log-law slope of the 1-D solution `sol` at the lower half's bin centres, in the wall
/// units of the reference `rf`, over `100 <= y+ <= 0.2 Re_tau`.
fn slope_1d(
    sol: &crate::scene::mixing_length::MixingLengthChannel,
    bins: &Bins,
    rf: &crate::scene::mixing_length::MixingLengthChannel,
) -> Option<f64> {
    let (yp, up): (Vec<f64>, Vec<f64>) = bins
        .centres()
        .into_iter()
        .filter(|&y| y < rf.half)
        .map(|y| (y * rf.u_star / rf.nu, sol.velocity(y) / rf.u_star))
        .unzip();
    crate::scene::mixing_length::log_slope(&yp, &up, 100.0, 0.2 * rf.re_tau())
}

/// The shear stress a streamwise force per unit mass `f` (`accel`, constant over each of
/// the bins of `width` that tile `0..2e`) takes out of the fluid, at each bin centre:
/// `int_e^y f dy'`. The steady mean momentum balance `0 = F + d tau/dy + f`, integrated
/// from the centreline (where the stress `tau` vanishes), gives
/// `tau + int_e^y f = u*^2 (1 - y/e)` with `u*^2 = F e`: the term that closes the budget
/// where the wall acts inside the fluid (its particles' pair forces, `f_w`) or the mean
/// operator leaves momentum (`f_L`); zero where there is no such force.
pub fn force_stress(accel: &[f64], width: f64) -> Vec<f64> {
    let nb = accel.len();
    let e = 0.5 * nb as f64;
    (0..nb)
        .map(|b| {
            let y = b as f64 + 0.5;
            let (lo, hi, sign) = if y < e { (y, e, -1.0) } else { (e, y, 1.0) };
            let covered: f64 = accel
                .iter()
                .enumerate()
                .map(|(k, f)| {
                    let overlap = (hi.min(k as f64 + 1.0) - lo.max(k as f64)).max(0.0);
                    f * overlap
                })
                .sum();
            sign * covered * width
        })
        .collect()
}

/// The quantities of a profile, by their `/profiles/` names; the stress is stored whole.
pub type Get = fn(&MemberProfile, usize) -> f64;

pub fn scalars() -> Vec<(&'static str, Get)> {
    vec![
        ("u", |p, b| p.u[b]),
        ("k", |p, b| {
            0.5 * (p.stress[b][0][0] + p.stress[b][1][1] + p.stress[b][2][2])
        }),
        ("k_closure", |p, b| p.k_closure[b]),
        ("epsilon", |p, b| p.eps[b]),
        ("c0", |p, b| p.c0[b]),
        ("c0_clipped", |p, b| p.c0_clipped[b]),
        ("shear_stress/turbulent", |p, b| -p.stress[b][0][1]),
    ]
}

/// Mean and SE across members of `get` per bin (SE NaN for one member).
pub fn across(
    members: &[&MemberProfile],
    nb: usize,
    get: impl Fn(&MemberProfile, usize) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    (0..nb)
        .map(|b| {
            let x: Vec<f64> = members.iter().map(|p| get(p, b)).collect();
            crate::ensemble::mean_se(&x)
        })
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drag `c` in the two bins next to each wall (of 8, width 0.5): the stress it
    /// takes is `int_e^y c dy'`, zero beyond its reach, `-1.5 c w` and `-0.5 c w` at the
    /// lower centres (sign reversed at the upper ones); a force in the centre bins counts
    /// from the centreline out.
    #[test]
    fn the_stress_of_a_force_is_its_integral_from_the_centreline() {
        let (c, w) = (-2.0, 0.5);
        let f = [c, c, 0.0, 0.0, 0.0, 0.0, c, c];
        let s = force_stress(&f, w);
        let want = [
            -1.5 * c * w,
            -0.5 * c * w,
            0.0,
            0.0,
            0.0,
            0.0,
            0.5 * c * w,
            1.5 * c * w,
        ];
        for (a, b) in s.iter().zip(&want) {
            assert!((a - b).abs() < 1e-15, "{s:?}");
        }
        let s = force_stress(&[0.0, 0.0, 1.0, 1.0, 0.0, 0.0], 1.0);
        assert_eq!(s, vec![-1.0, -1.0, -0.5, 0.5, 1.0, 1.0]);
    }

    #[test]
    fn detrending_removes_a_drift_and_keeps_a_fluctuation() {
        let t: Vec<f64> = (0..11).map(|i| 0.5 + 0.05 * i as f64).collect();
        let line: Vec<f64> = t.iter().map(|t| 1.3 + 0.026 * t).collect();
        let (about_mean, about_line) = residuals(&t, &line);
        assert!(about_line < 1e-28 && about_mean > 1e-5);
        // An alternating +-a about the line: both see it, the detrended exactly.
        let wiggle: Vec<f64> = line
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 2 == 0 { 0.01 } else { -0.01 })
            .collect();
        let (_, about_line) = residuals(&t, &wiggle);
        assert!((about_line / 11.0 - 1e-4).abs() < 2e-6, "{about_line}");
    }
}
