//! SPH operators, by the paper's equation numbers. Pair terms are `#[inline]` functions
//! used by the fused drift pass ([`super::system`]); whole-field operators gather over a
//! [`CellList`] and are used for diagnostics and by closures.

use super::neighbours::{Around, Search};
use super::{dot, CellList, Kernel};
use rayon::prelude::*;

/// Continuity (eq. 3), one pair: `m_b (u_a - u_b) . grad_a W_ab`, with
/// `grad_a W_ab = r_ab * f_ab` (`f = W'(r)/r`).
#[inline]
pub fn continuity_pair<const D: usize>(
    m_b: f64,
    u_ab: &[f64; D],
    r_ab: &[f64; D],
    f_ab: f64,
) -> f64 {
    m_b * dot(u_ab, r_ab) * f_ab
}

/// Pressure force (eq. 1), one pair: the coefficient of `r_ab` in
/// `-m_b (p_a/rho_a^2 + p_b/rho_b^2) grad_a W_ab`.
#[inline]
pub fn pressure_pair(m_b: f64, pa_over_rho2: f64, pb_over_rho2: f64, f_ab: f64) -> f64 {
    -m_b * (pa_over_rho2 + pb_over_rho2) * f_ab
}

/// Viscous term (eq. 2 with the `4(d+2)` factor of docs/theory.md), one pair: the coefficient
/// of `r_ab` in `-m_b Pi_ab grad_a W_ab`,
/// `Pi_ab = -4(d+2) nu/(rho_a+rho_b) (u_ab . r_ab)/(r_ab^2 + eta^2)`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn viscous_pair_monaghan<const D: usize>(
    m_b: f64,
    nu: f64,
    rho_a: f64,
    rho_b: f64,
    u_ab: &[f64; D],
    r_ab: &[f64; D],
    r2: f64,
    eta2: f64,
    f_ab: f64,
) -> f64 {
    let pi = -4.0 * (D as f64 + 2.0) * nu / (rho_a + rho_b) * dot(u_ab, r_ab) / (r2 + eta2);
    -m_b * pi * f_ab
}

/// Morris, Fox & Zhu (1997) viscous term, one pair: the coefficient of `u_ab` in
/// `m_b (mu_a + mu_b)/(rho_a rho_b) (r_ab . grad_a W)/(r_ab^2 + eta^2) u_ab`, `mu = rho nu`.
#[inline]
pub fn viscous_pair_morris(
    m_b: f64,
    nu: f64,
    rho_a: f64,
    rho_b: f64,
    r2: f64,
    eta2: f64,
    f_ab: f64,
) -> f64 {
    m_b * nu * (rho_a + rho_b) / (rho_a * rho_b) * r2 * f_ab / (r2 + eta2)
}

/// One particle's kernel mean (eq. 16) as it is summed: `sum_b V_b W_ab f_b` and the
/// weight `sum_b V_b W_ab` (`V_b = m_b / rho_b`). Every kernel mean in the code (the
/// operator [`kernel_average`], the GLM's `<u>`, `<p>` and Reynolds stress, a particle's own
/// weight) is this one sum; [`KernelSum::shepard`] is its Shepard-normalised value.
#[derive(Clone, Copy, Debug)]
pub struct KernelSum<const C: usize> {
    pub sum: [f64; C],
    pub weight: f64,
}

impl<const C: usize> Default for KernelSum<C> {
    fn default() -> Self {
        Self {
            sum: [0.0; C],
            weight: 0.0,
        }
    }
}

impl<const C: usize> KernelSum<C> {
    /// Neighbour `b` with weight `wt = V_b W_ab` and value `f_b`.
    #[inline]
    pub fn add(&mut self, wt: f64, f: &[f64; C]) {
        for c in 0..C {
            self.sum[c] += wt * f[c];
        }
        self.weight += wt;
    }

    /// `sum / weight`: the mean normalised by the kernel's own sum (Shepard).
    #[inline]
    pub fn shepard(&self) -> [f64; C] {
        self.sum.map(|v| v / self.weight)
    }
}

/// The kernel mean of the outer product `f_b f_b^T` (eq. 16 of a second moment: the
/// Reynolds stress of the fluctuations `f`), summed as [`KernelSum`].
#[derive(Clone, Copy, Debug, Default)]
pub struct KernelOuterSum {
    pub sum: [[f64; 3]; 3],
    pub weight: f64,
}

impl KernelOuterSum {
    /// Neighbour `b` with weight `wt = V_b W_ab` and fluctuation `f_b`.
    #[inline]
    pub fn add(&mut self, wt: f64, f: &[f64; 3]) {
        for i in 0..3 {
            for j in 0..3 {
                self.sum[i][j] += wt * f[i] * f[j];
            }
        }
        self.weight += wt;
    }

    /// `sum / weight`.
    #[inline]
    pub fn shepard(&self) -> [[f64; 3]; 3] {
        self.sum.map(|row| row.map(|v| v / self.weight))
    }
}

/// Kernel average (eq. 16): `<f>_a = sum_b (m_b / rho_b) f_b W_ab`, at every particle
/// ([`KernelSum`], not normalised).
pub fn kernel_average<const D: usize, const C: usize>(
    cells: &CellList<D>,
    kernel: &Kernel,
    pos: &[[f64; D]],
    volume: &[f64],
    f: &[[f64; C]],
) -> Vec<[f64; C]> {
    (0..pos.len())
        .into_par_iter()
        .map(|a| {
            let mut s = KernelSum::default();
            cells.for_each_neighbour_of(a, pos, |b, _, r2| {
                s.add(volume[b] * kernel.w(r2.sqrt()), &f[b]);
            });
            s.sum
        })
        .collect()
}

/// Velocity gradient (eq. 7): `(du_i/dx_j)_a = -(1/rho_a) sum_b m_b (u_a - u_b)_i dW/dx_j,a`.
/// Row-major `[i][j]` (`C` velocity components, `D` directions).
pub fn velocity_gradient<const D: usize, const C: usize>(
    cells: &CellList<D>,
    kernel: &Kernel,
    pos: &[[f64; D]],
    mass: &[f64],
    rho: &[f64],
    u: &[[f64; C]],
) -> Vec<[[f64; D]; C]> {
    (0..pos.len())
        .into_par_iter()
        .map(|a| {
            let around = Search {
                cells,
                p: &pos[a],
                kernel,
            };
            gradient_at(rho, a, &u[a], around, |b| Some((mass[b], u[b]))).g
        })
        .collect()
}

/// One particle's eq. 7 as it is summed: `g_ij = -(1/rho_a) sum_b m_b (u_a - u_b)_i
/// dW/dx_j` and the moment matrix `M_kj = -(1/rho_a) sum_b m_b r_k r_j f` (what eq. 7
/// multiplies the gradient of a linear field by). A pass that gathers several fields at a
/// particle adds its pairs to this beside its other sums, so every gradient in the code is
/// this one sum.
#[derive(Clone, Copy, Debug)]
pub struct GradientSum<const D: usize, const C: usize> {
    pub g: [[f64; D]; C],
    pub m: [[f64; D]; D],
}

impl<const D: usize, const C: usize> Default for GradientSum<D, C> {
    fn default() -> Self {
        Self {
            g: [[0.0; D]; C],
            m: [[0.0; D]; D],
        }
    }
}

impl<const D: usize, const C: usize> GradientSum<D, C> {
    /// The pair `(a, b)`: `u_ab = u_a - u_b`, `r_ab`, and `f = m_b W'(r)/(r rho_a)`.
    #[inline]
    pub fn add(&mut self, u_ab: &[f64; C], r: &[f64; D], f: f64) {
        for i in 0..C {
            let du = u_ab[i];
            for j in 0..D {
                self.g[i][j] -= du * r[j] * f;
            }
        }
        for k in 0..D {
            for j in 0..D {
                self.m[k][j] -= r[k] * r[j] * f;
            }
        }
    }

    /// The pair `b` of particle `a` (`u_a`, density `rho_a`) with mass `m_b`, velocity
    /// `u_b`, separation `r` and kernel gradient factor `f_ab = W'(r)/r`.
    #[inline]
    pub fn add_pair(
        &mut self,
        rho_a: f64,
        u_a: &[f64; C],
        m_b: f64,
        u_b: &[f64; C],
        r: &[f64; D],
        f_ab: f64,
    ) {
        let f = m_b * f_ab / rho_a;
        let du: [f64; C] = std::array::from_fn(|i| u_a[i] - u_b[i]);
        self.add(&du, r, f);
    }

    /// Eq. 7 corrected by the inverse of its moment matrix (Bonet & Lok 1999): exact for
    /// a linear field on any particle arrangement (sliding layers, truncated supports);
    /// the plain eq. 7 where `M` is singular.
    pub fn corrected(&self) -> [[f64; D]; C] {
        invert(&self.m).map_or(self.g, |inv| {
            std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..D).map(|k| self.g[i][k] * inv[k][j]).sum())
            })
        })
    }
}

/// Eq. 7 at particle `a` with velocity `u_a`, and its moment matrix ([`GradientSum`]).
/// `neighbour(b)` gives `(m_b, u_b)` as `a` sees it, or `None` to leave `b` out.
pub fn gradient_at<const D: usize, const C: usize>(
    rho: &[f64],
    a: usize,
    u_a: &[f64; C],
    around: impl Around<D>,
    neighbour: impl Fn(usize) -> Option<(f64, [f64; C])>,
) -> GradientSum<D, C> {
    let mut sum = GradientSum::default();
    around.each(|b, r, _, f| {
        if b == a {
            return;
        }
        if let Some((m_b, u_b)) = neighbour(b) {
            sum.add_pair(rho[a], u_a, m_b, &u_b, &r, f);
        }
    });
    sum
}

/// Eq. 7 corrected by the inverse of its moment matrix ([`GradientSum::corrected`]).
pub fn corrected_gradient_at<const D: usize, const C: usize>(
    rho: &[f64],
    a: usize,
    u_a: &[f64; C],
    around: impl Around<D>,
    neighbour: impl Fn(usize) -> Option<(f64, [f64; C])>,
) -> [[f64; D]; C] {
    gradient_at(rho, a, u_a, around, neighbour).corrected()
}

/// The inverse of a 2 x 2 or 3 x 3 matrix, `None` when (nearly) singular.
fn invert<const D: usize>(m: &[[f64; D]; D]) -> Option<[[f64; D]; D]> {
    let mut out = [[0.0; D]; D];
    match D {
        2 => {
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            if det.abs() < 1e-6 * (m[0][0] * m[1][1]).abs().max(1e-300) {
                return None;
            }
            out[0][0] = m[1][1] / det;
            out[0][1] = -m[0][1] / det;
            out[1][0] = -m[1][0] / det;
            out[1][1] = m[0][0] / det;
        }
        3 => {
            let c = |i: usize, j: usize| {
                let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
                let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
                m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1]
            };
            let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
            if det.abs() < 1e-9 * (m[0][0] * m[1][1] * m[2][2]).abs().max(1e-300) {
                return None;
            }
            for i in 0..3 {
                for j in 0..3 {
                    out[j][i] = c(i, j) / det;
                }
            }
        }
        _ => return None,
    }
    Some(out)
}

/// Strain rate `S_ij = (g_ij + g_ji)/2` of a square gradient, and `sqrt(2 S_ij S_ij)`
/// (the closures').
pub use crate::closure::strain_rate;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::KernelKind;

    /// A periodic square lattice of `n x n` particles of spacing 1/n in the unit square.
    fn lattice(n: usize, h_over_dx: f64) -> (CellList<2>, Kernel, Vec<[f64; 2]>, f64) {
        let dx = 1.0 / n as f64;
        let pos: Vec<[f64; 2]> = (0..n * n)
            .map(|k| [((k % n) as f64 + 0.5) * dx, ((k / n) as f64 + 0.5) * dx])
            .collect();
        let kernel = Kernel::new(KernelKind::WendlandC2, h_over_dx * dx, 2);
        let mut cells = CellList::new(kernel.support(), [0.0, 0.0], [Some(1.0), Some(1.0)]);
        cells.build(&pos);
        (cells, kernel, pos, dx)
    }

    #[test]
    fn kernel_average_of_a_constant_approaches_one_with_h() {
        // The lattice sum of W converges to the integral (1) as h/dx grows.
        let mut last = f64::INFINITY;
        for hdx in [1.2, 1.5, 2.0] {
            let (cells, kernel, pos, dx) = lattice(40, hdx);
            let vol = vec![dx * dx; pos.len()];
            let ones = vec![[1.0]; pos.len()];
            let avg = kernel_average(&cells, &kernel, &pos, &vol, &ones);
            let err = (avg[17][0] - 1.0).abs();
            assert!(err < 0.02 && err < last, "h/dx {hdx}: {}", avg[17][0]);
            last = err;
        }
    }

    #[test]
    fn velocity_gradient_of_a_linear_field_is_exact_up_to_the_lattice_moment() {
        // For u = G r, eq. 7 gives G M with M_kj = -sum_b V_b r_k r_j f: on a square
        // lattice M = m I with m -> 1 as h/dx grows (0.974 at h/dx = 1.3, 0.999 at 2).
        let (cells, kernel, pos, dx) = lattice(40, 2.0);
        let n = pos.len();
        let gm = [[0.3, -1.1], [0.7, 0.2]];
        // Periodic-compatible linear field: sample far from the seams.
        let u: Vec<[f64; 2]> = pos
            .iter()
            .map(|p| {
                [
                    gm[0][0] * p[0] + gm[0][1] * p[1],
                    gm[1][0] * p[0] + gm[1][1] * p[1],
                ]
            })
            .collect();
        let g = velocity_gradient(&cells, &kernel, &pos, &vec![dx * dx; n], &vec![1.0; n], &u);
        let a = 20 * 40 + 20;
        for i in 0..2 {
            for j in 0..2 {
                assert!((g[a][i][j] - gm[i][j]).abs() < 2e-3, "{:?}", g[a]);
            }
        }
        // The corrected gradient is exact on a sheared (sliding) arrangement too: shift
        // every other row by a third of the spacing.
        let mut shifted = pos.clone();
        for (k, p) in shifted.iter_mut().enumerate() {
            if (k / 40) % 2 == 1 {
                p[0] = (p[0] + dx / 3.0).rem_euclid(1.0);
            }
        }
        let mut cells2 = CellList::new(kernel.support(), [0.0, 0.0], [Some(1.0), Some(1.0)]);
        cells2.build(&shifted);
        let lin = |p: &[f64; 2]| {
            [
                gm[0][0] * p[0] + gm[0][1] * p[1],
                gm[1][0] * p[0] + gm[1][1] * p[1],
            ]
        };
        let us: Vec<[f64; 2]> = shifted.iter().map(lin).collect();
        let m = dx * dx;
        let around = || Search {
            cells: &cells2,
            p: &shifted[a],
            kernel: &kernel,
        };
        let ones = vec![1.0; n];
        let plain = gradient_at(&ones, a, &us[a], around(), |b| Some((m, us[b]))).g;
        let corr = corrected_gradient_at(&ones, a, &us[a], around(), |b| Some((m, us[b])));
        for i in 0..2 {
            for j in 0..2 {
                assert!((corr[i][j] - gm[i][j]).abs() < 1e-10, "{corr:?}");
            }
        }
        assert!(
            (plain[0][1] - gm[0][1]).abs() > 1e-4,
            "the plain form is not exact: {plain:?}"
        );
        let (s, mag) = strain_rate(&gm);
        assert!((s[0][1] - (-0.2)).abs() < 1e-15);
        let want = (2.0f64 * (0.09 + 0.04 + 2.0 * 0.04)).sqrt();
        assert!((mag - want).abs() < 1e-14);
    }
}
