//! SPH operators, by the paper's equation numbers. Pair terms are `#[inline]` functions
//! used by the fused drift pass ([`super::system`]); whole-field operators gather over a
//! [`CellList`] and are used for diagnostics and by closures.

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

/// Viscous term (eq. 2 with the `4(d+2)` factor of NOTES.md), one pair: the coefficient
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

/// Kernel average (eq. 16): `<f>_a = sum_b (m_b / rho_b) f_b W_ab`, at every particle.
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
            let mut s = [0.0; C];
            cells.for_each_neighbour(&pos[a], |b, _, r2| {
                let w = volume[b] * kernel.w(r2.sqrt());
                for c in 0..C {
                    s[c] += w * f[b][c];
                }
            });
            s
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
            let mut g = [[0.0; D]; C];
            cells.for_each_neighbour(&pos[a], |b, r, r2| {
                if b == a {
                    return;
                }
                let f = mass[b] * kernel.grad_factor(r2.sqrt()) / rho[a];
                for i in 0..C {
                    let du = u[a][i] - u[b][i];
                    for j in 0..D {
                        g[i][j] -= du * r[j] * f;
                    }
                }
            });
            g
        })
        .collect()
}

/// Strain rate `S_ij = (g_ij + g_ji)/2` of a square gradient, and `sqrt(2 S_ij S_ij)`.
pub fn strain_rate<const D: usize>(g: &[[f64; D]; D]) -> ([[f64; D]; D], f64) {
    let mut s = [[0.0; D]; D];
    let mut ss = 0.0;
    for i in 0..D {
        for j in 0..D {
            s[i][j] = 0.5 * (g[i][j] + g[j][i]);
            ss += s[i][j] * s[i][j];
        }
    }
    (s, (2.0 * ss).sqrt())
}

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
        let (s, mag) = strain_rate(&gm);
        assert!((s[0][1] - (-0.2)).abs() < 1e-15);
        let want = (2.0f64 * (0.09 + 0.04 + 2.0 * 0.04)).sqrt();
        assert!((mag - want).abs() < 1e-14);
    }
}
