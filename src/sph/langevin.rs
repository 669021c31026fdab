//! The Generalized Langevin Model on SPH particles (eqs. 9, 12, 14, 15, 17; the paper's
//! second attempt): each fluid particle carries its full velocity (in 2-D plus the
//! out-of-plane fluctuation `w'`), the SPH drift gives the pressure force of the
//! kernel-averaged `<p>` and the body force, and the closure gives the fluctuation's
//! drift `G (u - <u>)` and the noise `sqrt(C0 eps) dW` (the O step of kick–drift–kick).
//!
//! The mean fields at a particle come from a mean operator (`model.mean`): eq. 16 over the
//! member's own neighbours, or a slab profile across all members handed in by the runner
//! ([`SlabMean`]). k and eps come from the mixing length (eq. 17, docs/theory.md) or k
//! from the particles' own Reynolds stress.

pub use super::slab_mean::SlabMean;
use crate::choice::{EpsFrom, KFrom, MeanKind, PressureKind};
use crate::closure::point::{strain_magnitude, MixingLength, PointClosure, PointFields};
use crate::closure::{production, Closure, M3};

/// The GLM acting on SPH particles.
#[derive(Clone, Debug)]
pub struct LangevinModel {
    pub closure: Closure,
    /// `L_m = kappa min(z, cap e)` of eq. 17.
    pub mixing: MixingLength,
    pub k_from: KFrom,
    pub eps_from: EpsFrom,
    pub mean: MeanKind,
    pub pressure: PressureKind,
    /// `model.c0_clip`: eq. 14's C0 clipped at zero instead of stopping the run.
    pub c0_clip: bool,
    /// `model.conserve_momentum`: the width of the slabs (bins from `y = 0`) over which
    /// each member's Langevin drift is made to sum to zero; `None`: the paper's drift.
    pub conserve_in: Option<f64>,
    /// `model.leave_one_out`: the mean fields from the linear fit over a particle's
    /// neighbours without itself ([`LocalFitSum`]) instead of eq. 16.
    pub leave_one_out: bool,
    /// `model.wall_mean = "log-law"` ([`SlabMean::log_wall`]).
    pub log_wall: bool,
    /// The cloud pressure's smoothing length over the SPH one (`model.cloud_width`).
    pub cloud_width: f64,
    /// `model.epsilon = "frequency"`: the frequency model the particles carry and the log
    /// law it implies with this closure.
    pub frequency: Option<crate::closure::frequency::Carried>,
}

/// The closure's coefficients at one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coefficients {
    pub k: f64,
    pub eps: f64,
    pub c0: f64,
    /// The G tensor (eq. 12): the drift of `u - <u>`.
    pub g: M3,
}

impl LangevinModel {
    /// `(k, eps, C0, G)` at a particle with mean gradient `grad` (`[i][j] = d<u_i>/dx_j`),
    /// wall distance `z` and Reynolds stress `stress` (what the mean operator gives).
    /// Eq. 17: `nu_T = L_m^2 S`, `eps = nu_T S^2`, `k = sqrt(nu_T eps / C_mu)`
    /// (`S = sqrt(2 S_ij S_ij)`), so `eps / k = sqrt(C_mu) S`; or k from the stress.
    /// With the carried frequency (`model.epsilon = "frequency"`) `eps = k <omega>`,
    /// `mean_omega` the mean operator's `<omega>` at the particle (unused otherwise).
    /// C0 by eq. 14 with `P = -<u'_i u'_j> d<u_i>/dx_j`; `Err` when it is negative.
    pub fn coefficients(
        &self,
        grad: &M3,
        z: f64,
        stress: &M3,
        mean_omega: f64,
    ) -> Result<Coefficients, String> {
        let s = strain_magnitude(grad);
        let l = self.mixing.length(z);
        let nu_t = l * l * s;
        let c_mu = self.closure.c_mu;
        let (k, eps, omega) = match (self.k_from, self.eps_from) {
            (KFrom::MixingLength, _) => {
                (l * l * s * s / c_mu.sqrt(), nu_t * s * s, c_mu.sqrt() * s)
            }
            (KFrom::Particles, e) => {
                let k = 0.5 * (stress[0][0] + stress[1][1] + stress[2][2]);
                let eps = match e {
                    EpsFrom::MixingLength => nu_t * s * s,
                    EpsFrom::LengthScale => c_mu.powf(0.75) * k.max(0.0).powf(1.5) / l,
                    EpsFrom::Frequency => k * mean_omega,
                };
                (k, eps, if k > 0.0 { eps / k } else { 0.0 })
            }
        };
        // The closure's per-point term at the particle's mean fields.
        let term = self.closure.evaluate(&PointFields {
            grad_u: *grad,
            k,
            eps,
            omega,
            reynolds_stress: Some(*stress),
            wall_distance: z,
        });
        let (mut c0, mut g) = (term.c0, term.g);
        if self.c0_clip && c0 < 0.0 {
            c0 = 0.0;
            g = self
                .closure
                .g(omega, grad, c0, self.p_over_eps(grad, eps, stress));
        }
        if c0.is_nan() || c0 < 0.0 {
            return Err(format!(
                "C0 = {c0:.4} < 0 (eq. 14 with P/eps = {:.3}: the noise does not exist)",
                self.p_over_eps(grad, eps, stress)
            ));
        }
        Ok(Coefficients { k, eps, c0, g })
    }

    /// `P/eps` at a particle, as its per-point term forms it.
    fn p_over_eps(&self, grad: &M3, eps: f64, stress: &M3) -> f64 {
        let p = production(stress, grad);
        if eps > 0.0 {
            p / eps
        } else {
            0.0
        }
    }

    /// The Reynolds stress of local equilibrium (`P = eps`) in a simple shear
    /// `dU/dy = dudy` with kinetic energy `k`, for initial fluctuations: the variant's own
    /// ([`crate::closure::variant::GModel::equilibrium_stress`]).
    pub fn equilibrium_stress(&self, k: f64, dudy: f64) -> M3 {
        self.closure.equilibrium_stress(k, dudy)
    }

    /// k of eq. 17 in a simple shear `dU/dy` at wall distance `z`.
    pub fn k_mixing_length(&self, dudy: f64, z: f64) -> f64 {
        let l = self.mixing.length(z);
        l * l * dudy * dudy / self.closure.c_mu.sqrt()
    }
}

/// Every member's fluid particles in one cell list, for the ensemble-kernel mean: their
/// positions, velocities (three components, `w'` in 2-D) and volumes `m/rho`, as they were
/// at the start of the step.
pub struct EnsembleCloud<const D: usize> {
    pub cells: super::CellList<D>,
    pub vel: Vec<[f64; 3]>,
    pub volume: Vec<f64>,
}

/// What the ensemble-kernel fit gives at a point: `<u>`, `grad <u>` (3 x 3, the in-plane
/// part filled) and the residual stress.
pub struct LocalFit {
    pub mean: [f64; 3],
    pub grad: M3,
    pub stress: M3,
}

impl LocalFit {
    /// Zero mean, gradient and stress (a wall particle's).
    pub fn zero() -> Self {
        Self {
            mean: [0.0; 3],
            grad: [[0.0; 3]; 3],
            stress: [[0.0; 3]; 3],
        }
    }
}

impl<const D: usize> EnsembleCloud<D> {
    /// The kernel-weighted least-squares fit of `u = c + G (x_b - p)` over the cloud's
    /// neighbours of `p` ([`LocalFitSum`]).
    pub fn fit(&self, kernel: &super::Kernel, p: &[f64; D], u_ref: &[f64; 3]) -> Option<LocalFit> {
        let mut sum = LocalFitSum::<D>::default();
        self.cells.for_each_neighbour(p, |b, r, r2| {
            let w = self.volume[b] * kernel.w(r2.sqrt());
            if w <= 0.0 {
                return;
            }
            // r = p - x_b, so x_b - p = -r.
            let du: [f64; 3] = std::array::from_fn(|c| self.vel[b][c] - u_ref[c]);
            sum.add(w, &r.map(|x| -x), &du);
        });
        sum.fit(u_ref)
    }
}

/// The sums of a kernel-weighted least-squares fit of `u = c + G (x_b - p)` about a point
/// `p` (`G` only over the in-plane directions; `w'` about zero in 2-D): the ensemble
/// kernel's over every member's neighbours, the leave-one-out kernel mean's over a
/// particle's own neighbours without itself (`model.leave_one_out`). Linear fields are
/// reproduced exactly (first-order consistent), wherever `p` sits in its neighbours.
#[derive(Default)]
pub struct LocalFitSum<const D: usize> {
    /// Normal equations: rows/cols (1, dx_0 .. dx_{D-1}).
    a: [[f64; 4]; 4],
    rhs: [[f64; 4]; 3],
    uu: [[f64; 3]; 3],
    s0: f64,
    s00: f64,
}

impl<const D: usize> LocalFitSum<D> {
    /// A neighbour with weight `w` at `dx = x_b - p` whose velocity is `u_ref + du`.
    #[inline]
    pub fn add(&mut self, w: f64, dx: &[f64; D], du: &[f64; 3]) {
        let n = D + 1;
        let mut phi = [1.0, 0.0, 0.0, 0.0];
        phi[1..=D].copy_from_slice(dx);
        for i in 0..n {
            for j in 0..n {
                self.a[i][j] += w * phi[i] * phi[j];
            }
            for c in 0..3 {
                self.rhs[c][i] += w * du[c] * phi[i];
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                self.uu[i][j] += w * du[i] * du[j];
            }
        }
        self.s0 += w;
        self.s00 += w * w;
    }

    /// The fit's value and gradient at `p` alone (`<u>`, `grad <u>`; no residual
    /// stress, so no count of neighbours beyond what determines the line): `None` when
    /// the neighbours do not determine it (fewer than `D + 1` in general position).
    pub fn fit_mean(&self, u_ref: &[f64; 3]) -> Option<([f64; 3], M3)> {
        let coef = solve(D + 1, &self.a, &self.rhs)?;
        let fitted = if D == 2 { 2 } else { 3 };
        let mut mean = [0.0; 3];
        let mut grad = [[0.0; 3]; 3];
        for c in 0..fitted {
            mean[c] = u_ref[c] + coef[c][0];
            for d in 0..D {
                grad[c][d] = coef[c][d + 1];
            }
        }
        Some((mean, grad))
    }

    /// The fit at `p`: `<u>`, `grad <u>` and the weighted residual covariance scaled by
    /// `n_eff/(n_eff - (D + 1))`, `n_eff = (sum w)^2 / sum w^2` (the bias of residuals
    /// about a fitted line), except
    /// `<w'w'>` in 2-D, which is about its known zero mean. `None`
    /// when the neighbours do not determine the fit.
    pub fn fit(&self, u_ref: &[f64; 3]) -> Option<LocalFit> {
        let n = D + 1;
        let (a, rhs, uu, s0, s00) = (&self.a, &self.rhs, &self.uu, self.s0, self.s00);
        let coef = solve(n, a, rhs)?;
        // In 2-D the out-of-plane w' has mean 0 by symmetry: fit nothing for it.
        let fitted = if D == 2 { 2 } else { 3 };
        let mut mean = [0.0; 3];
        let mut grad = [[0.0; 3]; 3];
        let mut stress = [[0.0; 3]; 3];
        for c in 0..3 {
            if c < fitted {
                mean[c] = u_ref[c] + coef[c][0];
                for d in 0..D {
                    grad[c][d] = coef[c][d + 1];
                }
            }
        }
        // Residual sum of squares: sum w e e^T = UU - coef . rhs^T for a fitted
        // component (the residuals are orthogonal to the regressors); a component not
        // fitted (w' in 2-D, `u_ref` 0 for it) is its own residual.
        let dot = |c: usize, d: usize| (0..n).map(|k| coef[c][k] * rhs[d][k]).sum::<f64>();
        for i in 0..3 {
            for j in 0..3 {
                let v = uu[i][j]
                    - if i < fitted {
                        dot(i, j)
                    } else if j < fitted {
                        dot(j, i)
                    } else {
                        0.0
                    };
                stress[i][j] = v / s0;
            }
        }
        let n_eff = s0 * s0 / s00;
        if n_eff <= n as f64 + 1.0 {
            return None;
        }
        // Residuals about a fitted line are short of the variance by about
        // (D + 1)/n_eff; a product with a fitted component carries that bias, the
        // unfitted w' about its known zero mean none.
        let scale = n_eff / (n_eff - n as f64);
        for i in 0..3 {
            for j in 0..3 {
                if i < fitted || j < fitted {
                    stress[i][j] *= scale;
                }
            }
        }
        Some(LocalFit { mean, grad, stress })
    }
}

/// Solve the `n x n` system `a x = rhs[c]` for three right-hand sides (Gaussian
/// elimination with partial pivoting); `None` when nearly singular.
fn solve(n: usize, a: &[[f64; 4]; 4], rhs: &[[f64; 4]; 3]) -> Option<[[f64; 4]; 3]> {
    let mut m = *a;
    let mut b = *rhs;
    let scale = (0..n).map(|i| m[i][i].abs()).fold(0.0, f64::max);
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[piv][col].abs() <= 1e-12 * scale {
            return None;
        }
        m.swap(col, piv);
        for c in 0..3 {
            b[c].swap(col, piv);
        }
        for row in col + 1..n {
            let f = m[row][col] / m[col][col];
            for k in col..n {
                m[row][k] -= f * m[col][k];
            }
            for c in 0..3 {
                b[c][row] -= f * b[c][col];
            }
        }
    }
    let mut x = [[0.0; 4]; 3];
    for c in 0..3 {
        for i in (0..n).rev() {
            let mut v = b[c][i];
            for k in i + 1..n {
                v -= m[i][k] * x[c][k];
            }
            x[c][i] = v / m[i][i];
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::Variant;
    use crate::closure::{C0Mode, I3};

    fn lrr() -> LangevinModel {
        LangevinModel {
            closure: Closure {
                variant: Variant::from_name("lrr-ip").unwrap(),
                c0: C0Mode::Consistent,
                c1: 1.8,
                c2: 0.6,
                c_mu: 0.09,
                g_user: None,
            },
            mixing: MixingLength {
                kappa: 0.41,
                cap: 0.01,
            },
            k_from: KFrom::MixingLength,
            eps_from: EpsFrom::MixingLength,
            mean: MeanKind::Kernel,
            pressure: PressureKind::Kernel,
            c0_clip: false,
            conserve_in: None,
            leave_one_out: false,
            log_wall: false,
            cloud_width: 1.0,
            frequency: None,
        }
    }

    #[test]
    fn eq_17_in_the_log_layer_gives_k_u_star_squared_over_sqrt_c_mu() {
        // dU/dy = u*/(kappa z): k = u*^2/sqrt(C_mu), eps = u*^3/(kappa z).
        let m = lrr();
        let (us, z) = (0.05, 0.003);
        let g = [[0.0, us / (0.41 * z), 0.0], [0.0; 3], [0.0; 3]];
        let k = m.k_mixing_length(g[0][1], z);
        let r = m.equilibrium_stress(k, g[0][1]);
        let c = m.coefficients(&g, z, &r, f64::NAN).unwrap();
        assert!((c.k - us * us / 0.3).abs() < 1e-12 * c.k, "{}", c.k);
        assert!((c.eps - us.powi(3) / (0.41 * z)).abs() < 1e-12 * c.eps);
        // LRR-IP's equilibrium stress has <u'v'>/k = -0.339 (effective C_mu 0.115), so
        // with eq. 17's C_mu = 0.09 it gives P/eps = 0.339/0.3, and eq. 14 follows it.
        let p_over_eps = production(&r, &g) / c.eps;
        let uv_k = -((0.4f64 / 1.8) * 2.0 / 3.0 * (1.0 - 0.4 / 1.8)).sqrt();
        assert!((p_over_eps + uv_k / 0.3).abs() < 1e-9, "{p_over_eps}");
        assert!(
            (c.c0 - 2.0 / 3.0 * (0.8 + 0.6 * p_over_eps)).abs() < 1e-12,
            "{}",
            c.c0
        );
        // G = -(1/2) C1 (eps/k) I + C2 grad U, with eps/k = sqrt(C_mu) S.
        let omega = 0.3 * g[0][1];
        assert!((c.g[1][1] + 0.9 * omega).abs() < 1e-12 * omega);
        assert!((c.g[0][1] - 0.6 * g[0][1]).abs() < 1e-12 * g[0][1]);
    }

    #[test]
    fn the_length_scale_eps_is_c_mu_three_quarters_k_three_halves_over_l() {
        // k from the stress; eps = C_mu^(3/4) k^(3/2) / L_m, finite where S = 0 (the
        // centreline, L_m capped), and G's relaxation rate eps/k with it.
        let m = LangevinModel {
            k_from: KFrom::Particles,
            eps_from: EpsFrom::LengthScale,
            ..lrr()
        };
        let r = [[0.02, -0.004, 0.0], [-0.004, 0.01, 0.0], [0.0, 0.0, 0.012]];
        let k = 0.021;
        for (dudy, z) in [(30.0, 0.003), (0.0, 0.05)] {
            let g = [[0.0, dudy, 0.0], [0.0; 3], [0.0; 3]];
            let c = m.coefficients(&g, z, &r, f64::NAN).unwrap();
            let l = m.mixing.length(z);
            let eps = 0.09f64.powf(0.75) * k * k.sqrt() / l;
            assert!((c.k - k).abs() < 1e-15, "{}", c.k);
            assert!((c.eps - eps).abs() < 1e-12 * eps, "{} against {eps}", c.eps);
            assert!((c.g[1][1] + 0.9 * eps / k).abs() < 1e-12 * eps / k);
        }
    }

    #[test]
    fn negative_c0_is_refused() {
        let m = lrr();
        let g = [[0.0, 10.0, 0.0], [0.0; 3], [0.0; 3]];
        // A stress that makes P strongly negative.
        let mut r = I3;
        r[0][1] = 50.0;
        r[1][0] = 50.0;
        assert!(m
            .coefficients(&g, 0.003, &r, f64::NAN)
            .unwrap_err()
            .contains("C0"));
        // Asked for, the clip sets C0 to zero (no noise) and keeps G.
        let clipped = LangevinModel {
            c0_clip: true,
            ..lrr()
        };
        let c = clipped.coefficients(&g, 0.003, &r, f64::NAN).unwrap();
        assert_eq!(c.c0, 0.0);
        let want = m.closure.g(0.3 * 10.0, &g, 0.0, 0.0);
        for i in 0..3 {
            for j in 0..3 {
                assert!((c.g[i][j] - want[i][j]).abs() < 1e-12, "{:?}", c.g);
            }
        }
    }

    #[test]
    fn ensemble_fit_is_exact_for_a_linear_field_and_unbiased_for_its_noise() {
        use crate::sph::{CellList, Kernel, KernelKind};
        use rand::{RngExt, SeedableRng};
        // A lattice of 8 members' particles (jittered), u = 1 + 30 y, v = 0, plus
        // Gaussian noise of variance 0.01 on u, 0.004 on v, 0.002 on w.
        let dx = 0.0025;
        let kernel = Kernel::new(KernelKind::WendlandC2, 1.5 * dx, 2);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let (mut pos, mut vel) = (Vec::new(), Vec::new());
        for _m in 0..8 {
            for i in 0..60 {
                for j in 0..60 {
                    let jx: f64 = rng.random::<f64>() - 0.5;
                    let jy: f64 = rng.random::<f64>() - 0.5;
                    let p = [
                        (i as f64 + 0.5 + 0.3 * jx) * dx,
                        (j as f64 + 0.5 + 0.3 * jy) * dx,
                    ];
                    let n: [f64; 3] =
                        std::array::from_fn(|_| rng.sample(rand_distr::StandardNormal));
                    vel.push([1.0 + 30.0 * p[1] + 0.1 * n[0], 0.063 * n[1], 0.0447 * n[2]]);
                    pos.push(p);
                }
            }
        }
        let mut cells = CellList::new(
            kernel.support(),
            [0.0; 2],
            [Some(60.0 * dx), Some(60.0 * dx)],
        );
        cells.build(&pos);
        let exact: Vec<[f64; 3]> = pos.iter().map(|p| [1.0 + 30.0 * p[1], 0.0, 0.0]).collect();
        let cloud = EnsembleCloud {
            cells,
            vel: exact.clone(),
            volume: vec![dx * dx; pos.len()],
        };
        // Away from the periodic seam in y (u jumps there): exact mean and gradient.
        let p = [0.025, 0.025];
        let f = cloud.fit(&kernel, &p, &[0.3, 0.1, 0.0]).unwrap();
        assert!(
            (f.mean[0] - (1.0 + 30.0 * 0.025)).abs() < 1e-12,
            "{:?}",
            f.mean
        );
        assert!((f.grad[0][1] - 30.0).abs() < 1e-9 && f.grad[0][0].abs() < 1e-9);
        assert!(
            f.stress.iter().flatten().all(|v| v.abs() < 1e-12),
            "{:?}",
            f.stress
        );
        // With the noise: the residual stress estimates the noise covariance. Average over
        // points 6 dx apart (twice the support: no particle in two fits, so the points
        // are independent and their SE is the plain one).
        let noisy = EnsembleCloud {
            vel: vel.clone(),
            ..cloud
        };
        let (mut sum, mut sum2, mut npts) = ([0.0f64; 3], [0.0f64; 3], 0.0);
        for i in 0..10 {
            // Rows 1 to 8: clear of the seam in y, where the linear u jumps.
            for j in 1..9 {
                let p = [(6.0 * i as f64 + 3.5) * dx, (6.0 * j as f64 + 3.5) * dx];
                let f = noisy.fit(&kernel, &p, &[1.0, 0.0, 0.0]).unwrap();
                for c in 0..3 {
                    sum[c] += f.stress[c][c];
                    sum2[c] += f.stress[c][c].powi(2);
                }
                npts += 1.0;
            }
        }
        for (c, want) in [0.01, 0.063f64.powi(2), 0.0447f64.powi(2)]
            .iter()
            .enumerate()
        {
            let mean = sum[c] / npts;
            let se = ((sum2[c] / npts - mean * mean) / (npts - 1.0)).sqrt();
            assert!(
                (mean - want).abs() < 4.0 * se,
                "component {c}: {mean} against {want} (SE {se})"
            );
        }
    }
}
