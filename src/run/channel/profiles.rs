//! Profiles of a channel run (docs/output.md, `/profiles/*`): bins across the channel,
//! means over x (and members), the time average and the wall-unit diagnostics of the
//! turbulent channel (`u*`, Re, the error against the 1-D solution, the log-law slope).

use crate::scene::mixing_length::log_slope;
use crate::scene::poiseuille::Poiseuille;
use crate::sph::{ParticleKind, SphSystem};

/// One output's bin means.
#[derive(Clone, Debug)]
pub struct ProfileFrame {
    pub time: f64,
    pub u: Vec<f64>,
    /// The steady reference averaged over each bin's particles at their own heights.
    pub u_ref: Vec<f64>,
    pub nu_t: Vec<f64>,
    pub viscous: Vec<f64>,
    pub eddy: Vec<f64>,
    /// `viscous + eddy`.
    pub total: Vec<f64>,
    /// The model's stress on the mean profile (turbulent channel, else empty): `(nu +
    /// nu_T(dU/dy, z)) dU/dy` with `dU/dy` the bin means' difference in `ln z`
    /// ([`mean_profile_stress`]) and the closure's `nu_T` at the bin centre's wall
    /// distance: what the model asks the flow to carry, free of the particles' own
    /// gradient estimate (eq. 7 over its fluid neighbours, which reads the curved profile
    /// steep near a wall: `total` is 0.06-0.12 u*^2 high in the first five rows at nx = 40).
    pub mean_profile: Vec<f64>,
    /// The streamwise momentum flux the pair forces carry across the plane at each bin
    /// centre ([`SphSystem::pair_shear_flux`]; turbulent channel, else empty): what the
    /// particles exchange, of which `total` is each particle's own estimate. The mean of
    /// the fluxes across the bin's two edges (planes between particle rows).
    pub pair: Vec<f64>,
    /// The flux across the lower and the upper wall's plane (`y = 0`, `y = W`): the
    /// stress the wall pairs pass (NaN for a laminar channel).
    pub pair_wall: [f64; 2],
    /// The particles' motion about the bin mean, which no model asked for (turbulent
    /// channel, else empty): per bin the rms of `u' = u - <u>_b - (U(y) - <U>_b)` (the
    /// bin mean and the 1-D solution's shape `U` within the bin removed) and of
    /// `v' = v - <v>_b`, and the stress `-<u'v'>` it carries (issue 20: the spurious
    /// turbulent stress of the disordered state, against the modelled `nu_T dU/dy`).
    /// Zero on a lattice whose rows slide intact.
    pub particle_scale: [Vec<f64>; 3],
    /// The viscous operator's error on this output's particle arrangement (turbulent
    /// channel, else empty): per bin the mean of `(a_visc + F)/F`, `a_visc` the operator's
    /// streamwise acceleration with every particle carrying the 1-D solution's velocity at
    /// its height ([`SphSystem::viscous_acceleration_of`]; exactly `-F` for the steady
    /// profile): 0 for an exact operator.
    pub viscous_error: Vec<f64>,
    /// Mean friction velocity of the near-wall particles of the lower and upper wall.
    pub u_star: [f64; 2],
    /// Mean streamwise velocity of all fluid particles.
    pub bulk: f64,
}

/// Bins of width `dx` across `[0, W]`.
pub struct Bins {
    pub count: usize,
    pub width: f64,
}

impl Bins {
    pub fn new(scene: &Poiseuille) -> Self {
        Self {
            count: scene.nx,
            width: scene.width / scene.nx as f64,
        }
    }
    pub fn centres(&self) -> Vec<f64> {
        (0..self.count)
            .map(|b| (b as f64 + 0.5) * self.width)
            .collect()
    }
    pub fn of(&self, y: f64) -> usize {
        ((y / self.width).floor().max(0.0) as usize).min(self.count - 1)
    }
}

/// Bin means of the state `y` (the system's field passes must be those of `y`), with
/// `visc_accel` the viscous operator's acceleration at each particle on the 1-D solution
/// ([`SphSystem::viscous_acceleration_of`]; empty for a laminar channel).
pub fn sample<const D: usize>(
    scene: &Poiseuille,
    bins: &Bins,
    sys: &SphSystem<D>,
    y: &[f64],
    t: f64,
    visc_accel: &[f64],
) -> ProfileFrame {
    let (pos, vel, _) = sys.unpack(y);
    let nb = bins.count;
    let mut sums = vec![[0.0f64; 6]; nb];
    let mut us = [(0.0, 0usize); 2];
    let mut bulk = (0.0, 0usize);
    let turb = sys.wall_model.is_some();
    for i in 0..sys.n() {
        if sys.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let yi = pos[i][1];
        let b = bins.of(yi);
        let s = &mut sums[b];
        s[0] += vel[i][0];
        s[1] += scene.steady(yi);
        if turb {
            let (nt, g) = (sys.fields.nu_t[i], sys.fields.dudy[i]);
            s[2] += nt;
            s[3] += scene.viscosity * g;
            s[4] += nt * g;
            let u_star = sys.fields.u_star[i];
            if !u_star.is_nan() {
                let w = usize::from(yi > 0.5 * scene.width);
                us[w].0 += u_star;
                us[w].1 += 1;
            }
        }
        s[5] += 1.0;
        bulk.0 += vel[i][0];
        bulk.1 += 1;
    }
    let col = |k: usize| -> Vec<f64> {
        sums.iter()
            .map(|s| if s[5] > 0.0 { s[k] / s[5] } else { f64::NAN })
            .collect()
    };
    let (viscous, eddy) = (col(3), col(4));
    let viscous_error = if turb && !visc_accel.is_empty() {
        let f = scene.body_force;
        let mut m = vec![(0.0, 0usize); nb];
        for i in (0..sys.n()).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
            let b = bins.of(pos[i][1]);
            m[b].0 += (visc_accel[i] + f) / f;
            m[b].1 += 1;
        }
        m.iter()
            .map(|&(s, c)| if c > 0 { s / c as f64 } else { f64::NAN })
            .collect()
    } else {
        Vec::new()
    };
    let particle_scale = if turb {
        particle_scale(scene, bins, sys, y, &col(0), &col(1))
    } else {
        [Vec::new(), Vec::new(), Vec::new()]
    };
    // Across the bin edges (between the particle rows of the lattice), then each bin's
    // two edges averaged: exact for a stress linear in y.
    let edges: Vec<f64> = (0..=bins.count).map(|k| k as f64 * bins.width).collect();
    let (pair, pair_wall) = if turb {
        let e = sys.pair_shear_flux(y, &edges);
        (
            (0..bins.count).map(|b| 0.5 * (e[b] + e[b + 1])).collect(),
            [e[0], e[bins.count]],
        )
    } else {
        (Vec::new(), [f64::NAN; 2])
    };
    let mean_profile = if turb {
        mean_profile_stress(scene, bins, sys, &col(0))
    } else {
        Vec::new()
    };
    ProfileFrame {
        mean_profile,
        viscous_error,
        particle_scale,
        pair,
        pair_wall,
        time: t,
        u: col(0),
        u_ref: col(1),
        nu_t: col(2),
        total: viscous.iter().zip(&eddy).map(|(a, b)| a + b).collect(),
        viscous,
        eddy,
        u_star: us.map(|(s, n)| if n > 0 { s / n as f64 } else { f64::NAN }),
        bulk: bulk.0 / bulk.1.max(1) as f64,
    }
}

/// [`ProfileFrame::mean_profile`] of the bins' mean velocity `u`. The gradient is the
/// difference of `u` across the neighbour bins in `ln z` (`z` the distance to the nearer
/// wall, when the three bins lie on one side of the centreline): exact for the log law
/// (a central difference is 20 % high in the second row) and second order elsewhere;
/// central across the centreline; one-sided at the end bins.
fn mean_profile_stress<const D: usize>(
    scene: &Poiseuille,
    bins: &Bins,
    sys: &SphSystem<D>,
    u: &[f64],
) -> Vec<f64> {
    let nb = bins.count;
    let half = 0.5 * scene.width;
    let y = |b: usize| (b as f64 + 0.5) * bins.width;
    let z = |b: usize| y(b).min(scene.width - y(b));
    (0..nb)
        .map(|b| {
            let (l, r) = (b.saturating_sub(1), (b + 1).min(nb - 1));
            let one_side = (y(l) < half) == (y(r) < half);
            let g = if one_side {
                let dz_dy = if y(b) < half { 1.0 } else { -1.0 };
                (u[r] - u[l]) / (z(b) * (z(r) / z(l)).ln()) * dz_dy
            } else {
                (u[r] - u[l]) / (y(r) - y(l))
            };
            let nu_t = sys.closure.nu_t([[0.0, g, 0.0], [0.0; 3], [0.0; 3]], z(b));
            (scene.viscosity + nu_t) * g
        })
        .collect()
}

/// [`ProfileFrame::particle_scale`] of state `y` with the bins' mean velocity `u` and mean
/// 1-D solution `u_ref`.
fn particle_scale<const D: usize>(
    scene: &Poiseuille,
    bins: &Bins,
    sys: &SphSystem<D>,
    y: &[f64],
    u: &[f64],
    u_ref: &[f64],
) -> [Vec<f64>; 3] {
    let (pos, vel, _) = sys.unpack(y);
    let nb = bins.count;
    let fluid = || (0..sys.n()).filter(|&i| sys.kind[i] == ParticleKind::Fluid);
    // The bins' mean v, then the moments of the fluctuations about the means.
    let mut v_mean = vec![(0.0, 0usize); nb];
    for i in fluid() {
        let b = bins.of(pos[i][1]);
        v_mean[b].0 += vel[i][1];
        v_mean[b].1 += 1;
    }
    let mut m = vec![[0.0f64; 4]; nb];
    for i in fluid() {
        let yi = pos[i][1];
        let b = bins.of(yi);
        let du = vel[i][0] - u[b] - (scene.steady(yi) - u_ref[b]);
        let dv = vel[i][1] - v_mean[b].0 / v_mean[b].1 as f64;
        m[b][0] += du * du;
        m[b][1] += dv * dv;
        m[b][2] -= du * dv;
        m[b][3] += 1.0;
    }
    let col = |k: usize| -> Vec<f64> {
        m.iter()
            .map(|s| match (s[3] > 0.0, k) {
                (false, _) => f64::NAN,
                (true, 2) => s[2] / s[3],
                (true, _) => (s[k] / s[3]).sqrt(),
            })
            .collect()
    };
    [col(0), col(1), col(2)]
}

/// Mean and standard error over frames of one quantity, bin by bin
/// ([`crate::ensemble::mean_se`]); NaN where there are no frames (a run stopped before
/// its first output), and an SE of NaN for one frame.
pub fn mean_and_stderr(
    nb: usize,
    frames: &[&ProfileFrame],
    get: impl Fn(&ProfileFrame) -> &[f64],
) -> (Vec<f64>, Vec<f64>) {
    (0..nb)
        .map(|b| {
            let x: Vec<f64> = frames.iter().map(|f| get(f)[b]).collect();
            crate::ensemble::mean_se(&x)
        })
        .unzip()
}

/// Reads one profile quantity of a frame.
pub type Quantity = fn(&ProfileFrame) -> &[f64];

/// The profile quantities of a channel run, as named under `/profiles` (docs/output.md).
pub fn quantities(turbulent: bool) -> Vec<(&'static str, Quantity)> {
    let mut q: Vec<(&'static str, Quantity)> = vec![("u", |f| &f.u)];
    if turbulent {
        q.extend([
            ("nu_t", (|f| &f.nu_t) as Quantity),
            ("shear_stress/viscous", |f| &f.viscous),
            ("shear_stress/eddy", |f| &f.eddy),
            ("shear_stress/total", |f| &f.total),
            ("shear_stress/mean_profile", |f| &f.mean_profile),
            ("shear_stress/pair_flux", |f| &f.pair),
            ("particle_scale/u_rms", |f| &f.particle_scale[0]),
            ("particle_scale/v_rms", |f| &f.particle_scale[1]),
            ("particle_scale/minus_uv", |f| &f.particle_scale[2]),
            ("viscous_operator_error", |f| &f.viscous_error),
        ]);
    }
    q
}

/// The wall-unit diagnostics of a turbulent channel's averaged profile.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WallUnits {
    pub u_star_lower: f64,
    pub u_star_upper: f64,
    pub u_star_force_balance: f64,
    pub u_star_reference: f64,
    pub re_bulk: f64,
    pub re_bulk_target: f64,
    pub re_tau: f64,
    /// Relative L2 of the averaged profile against the 1-D solution over `y+ >= 100`,
    /// normalised by the 1-D centreline velocity.
    pub error_vs_1d: f64,
    /// Slope of U+ against ln y+ over `100 <= y+ <= 0.2 Re_tau` (lower half), and the
    /// 1-D solution's at the same bin centres.
    pub log_slope: Option<f64>,
    pub log_slope_1d: Option<f64>,
    pub log_slope_points: usize,
}

/// Relative L2 of bin means `u` against the reference's bin means over `y+ >= 100`,
/// normalised by the 1-D centreline velocity (NaN for a laminar scene).
pub fn error_vs_reference(scene: &Poiseuille, bins: &Bins, u: &[f64], u_ref: &[f64]) -> f64 {
    let Some(t) = scene.turbulent.as_ref() else {
        return f64::NAN;
    };
    let r = &t.reference;
    let (mut s2, mut cnt) = (0.0, 0usize);
    for (b, &y) in bins.centres().iter().enumerate() {
        let z = y.min(scene.width - y);
        if z * r.u_star / r.nu >= 100.0 {
            s2 += (u[b] - u_ref[b]).powi(2);
            cnt += 1;
        }
    }
    (s2 / cnt.max(1) as f64).sqrt() / t.u_centre
}

/// [`error_vs_reference`] of one output.
pub fn frame_error(scene: &Poiseuille, bins: &Bins, f: &ProfileFrame) -> f64 {
    error_vs_reference(scene, bins, &f.u, &f.u_ref)
}

/// Wall units of the averaged profile `u` (bin means) against the scene's reference.
pub fn wall_units(
    scene: &Poiseuille,
    bins: &Bins,
    avg: &[&ProfileFrame],
    u: &[f64],
    u_ref: &[f64],
) -> Option<WallUnits> {
    let t = scene.turbulent.as_ref()?;
    let r = &t.reference;
    let n = avg.len().max(1) as f64;
    let us_lo = avg.iter().map(|f| f.u_star[0]).sum::<f64>() / n;
    let us_hi = avg.iter().map(|f| f.u_star[1]).sum::<f64>() / n;
    let bulk = avg.iter().map(|f| f.bulk).sum::<f64>() / n;
    let u_star = 0.5 * (us_lo + us_hi);
    let half = 0.5 * scene.width;
    let centres = bins.centres();
    let error = error_vs_reference(scene, bins, u, u_ref);
    let hi = 0.2 * r.re_tau();
    let lower: Vec<usize> = (0..bins.count).filter(|&b| centres[b] < half).collect();
    let yp: Vec<f64> = lower.iter().map(|&b| centres[b] * us_lo / r.nu).collect();
    let up: Vec<f64> = lower.iter().map(|&b| u[b] / us_lo).collect();
    let yp1: Vec<f64> = lower
        .iter()
        .map(|&b| centres[b] * r.u_star / r.nu)
        .collect();
    let up1: Vec<f64> = lower
        .iter()
        .map(|&b| r.velocity(centres[b]) / r.u_star)
        .collect();
    let points = yp1.iter().filter(|y| **y >= 100.0 && **y <= hi).count();
    Some(WallUnits {
        u_star_lower: us_lo,
        u_star_upper: us_hi,
        u_star_force_balance: (scene.body_force * half).sqrt(),
        u_star_reference: r.u_star,
        re_bulk: bulk * half / scene.viscosity,
        re_bulk_target: scene.reynolds,
        re_tau: u_star * half / scene.viscosity,
        error_vs_1d: error,
        log_slope: log_slope(&yp, &up, 100.0, hi),
        log_slope_1d: log_slope(&yp1, &up1, 100.0, hi),
        log_slope_points: points,
    })
}
