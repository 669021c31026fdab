//! The slab mean of a coupled GLM ensemble (`model.mean = "slab"`): the profile across
//! the channel in bins along the homogeneous x, from every member's particles, that the
//! runner hands each member before each step and between its stages, and its
//! interpolation to a particle's height.

use crate::closure::M3;

/// A mean profile across the channel (bins of equal width from `y = 0`), from all
/// members: `U(y)`, `dU/dy` and the Reynolds stress, interpolated linearly between bin
/// centres (held constant beyond the outer centres).
#[derive(Clone, Debug, Default)]
pub struct SlabMean {
    pub bin_width: f64,
    pub u: Vec<f64>,
    pub dudy: Vec<f64>,
    pub stress: Vec<M3>,
    /// `-(1/rho) dP/dy` of the mean pressure at the centres (`model.pressure = "slab"`;
    /// empty otherwise).
    pub accel_y: Vec<f64>,
    /// `model.wall_mean = "log-law"`: between a wall and its first centre `U` follows the
    /// log law through the two outer centres, `U_0 + B ln(z/z_0)` with
    /// `B = (U_1 - U_0)/ln 3` (`z` from the wall, `z_0 = dy/2`, `z_1 = 3 z_0`), and
    /// `dU/dz = B/z`, instead of the first centre's values held.
    pub log_wall: bool,
    /// The mean turbulent frequency `<omega>` at the centres (`model.epsilon =
    /// "frequency"`; empty otherwise).
    pub omega: Vec<f64>,
}

impl SlabMean {
    /// The interpolation at height `y` over `nb` bins of width `bin_width`: the lower
    /// centre `i` and the weight `f` of centre `i + 1` (the value is `(1 - f) a_i + f a_{i+1}`).
    pub fn node(y: f64, bin_width: f64, nb: usize) -> (usize, f64) {
        let x = (y / bin_width - 0.5).clamp(0.0, (nb - 1) as f64);
        let i = (x.floor() as usize).min(nb.saturating_sub(2));
        (i, x - i as f64)
    }

    /// `values` at the centres of bins `bin_width` wide from `y = 0`, at height `y`:
    /// linear between the centres ([`Self::node`]), held beyond the outer ones.
    pub fn interpolate(values: &[f64], bin_width: f64, y: f64) -> f64 {
        let nb = values.len();
        let (i, f) = Self::node(y, bin_width, nb);
        let j = (i + 1).min(nb - 1);
        values[i] + f * (values[j] - values[i])
    }

    /// The mean pressure's acceleration `-(1/rho) dP/dy` at height `y`.
    pub fn accel_at(&self, y: f64) -> f64 {
        Self::interpolate(&self.accel_y, self.bin_width, y)
    }

    /// `<omega>` at height `y`: linear between the centres, held beyond the outer ones;
    /// with [`Self::log_wall`] the log layer's `omega_0 z_0 / z` between a wall and its
    /// first centre (`z` from the wall, `z_0 = dy/2`).
    pub fn omega_at(&self, y: f64) -> f64 {
        let nb = self.omega.len();
        if nb == 0 {
            return f64::NAN;
        }
        let z0 = 0.5 * self.bin_width;
        let top = nb as f64 * self.bin_width;
        if self.log_wall && (y < z0 || y > top - z0) {
            let (o, z) = if y < z0 { (0, y) } else { (nb - 1, top - y) };
            return self.omega[o] * z0 / z.max(1e-3 * z0);
        }
        Self::interpolate(&self.omega, self.bin_width, y)
    }

    /// The ensemble's bin mean of `omega` in the bin holding height `y`.
    pub fn omega_bin(&self, y: f64) -> f64 {
        let nb = self.omega.len();
        if nb == 0 {
            return f64::NAN;
        }
        self.omega[((y / self.bin_width).floor().max(0.0) as usize).min(nb - 1)]
    }

    /// `(U, dU/dy, R)` at height `y`.
    pub fn at(&self, y: f64) -> (f64, f64, M3) {
        let nb = self.u.len();
        let (i, f) = Self::node(y, self.bin_width, nb);
        let j = (i + 1).min(nb - 1);
        let lerp = |a: f64, b: f64| a + f * (b - a);
        let r = std::array::from_fn(|p| {
            std::array::from_fn(|q| lerp(self.stress[i][p][q], self.stress[j][p][q]))
        });
        let z0 = 0.5 * self.bin_width;
        if self.log_wall && nb >= 2 {
            // (outer centre, next centre, distance from the wall, sign of dz/dy)
            let top = nb as f64 * self.bin_width;
            let wall = if y < z0 {
                Some((0, 1, y, 1.0))
            } else if y > top - z0 {
                Some((nb - 1, nb - 2, top - y, -1.0))
            } else {
                None
            };
            if let Some((o, n, z, sign)) = wall {
                let z = z.max(1e-3 * z0);
                let b = (self.u[n] - self.u[o]) / 3f64.ln();
                return (self.u[o] + b * (z / z0).ln(), sign * b / z, r);
            }
        }
        (
            lerp(self.u[i], self.u[j]),
            lerp(self.dudy[i], self.dudy[j]),
            r,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::I3;

    #[test]
    fn slab_interpolates_between_bin_centres() {
        let s = SlabMean {
            bin_width: 1.0,
            u: vec![1.0, 3.0, 5.0],
            dudy: vec![2.0, 2.0, 2.0],
            stress: vec![I3; 3],
            accel_y: Vec::new(),
            log_wall: false,
            omega: Vec::new(),
        };
        assert_eq!(s.at(1.0).0, 2.0);
        assert_eq!(s.at(0.1).0, 1.0);
        assert_eq!(s.at(2.9).0, 5.0);
    }

    /// `<omega>`: linear between centres, held beyond them, or with `log_wall` the log
    /// layer's `1/z` below the outer centres (exact for `omega = a/z` there).
    #[test]
    fn slab_omega_interpolates_or_follows_the_log_layer_at_the_walls() {
        let dy = 0.01;
        let mut s = SlabMean {
            bin_width: dy,
            u: vec![0.0; 4],
            dudy: vec![0.0; 4],
            stress: vec![I3; 4],
            accel_y: Vec::new(),
            log_wall: false,
            omega: vec![8.0, 4.0, 4.0, 8.0],
        };
        assert_eq!(s.omega_at(0.01), 6.0);
        assert_eq!(s.omega_at(0.001), 8.0);
        s.log_wall = true;
        let a = 8.0 * 0.5 * dy;
        for z in [0.001, 0.004] {
            assert!((s.omega_at(z) - a / z).abs() < 1e-12);
            assert!((s.omega_at(0.04 - z) - a / z).abs() < 1e-9);
        }
        assert_eq!(s.omega_at(0.01), 6.0);
    }

    /// `log_wall`: below the first centre the profile is the log law through the two
    /// outer centres, exact for a log profile `U = A + B ln z`, with its gradient `B/z`
    /// (sign by wall); between the centres, interpolation as before.
    #[test]
    fn slab_follows_the_log_law_below_its_outer_centres() {
        let (a, b, dy) = (1.0, 0.3, 0.01);
        let law = |z: f64| a + b * z.ln();
        let nb = 6;
        let z = |i: usize| (i as f64 + 0.5) * dy;
        let u: Vec<f64> = (0..nb).map(|i| law(z(i).min(z(nb - 1 - i)))).collect();
        let s = SlabMean {
            bin_width: dy,
            dudy: vec![0.0; nb],
            u,
            stress: vec![I3; nb],
            accel_y: Vec::new(),
            log_wall: true,
            omega: Vec::new(),
        };
        for zq in [0.05 * dy, 0.2 * dy, 0.45 * dy] {
            let (ul, gl, _) = s.at(zq);
            assert!((ul - law(zq)).abs() < 1e-12, "{ul} {}", law(zq));
            assert!((gl - b / zq).abs() < 1e-9 * b / zq);
            let (uu, gu, _) = s.at(nb as f64 * dy - zq);
            assert!((uu - law(zq)).abs() < 1e-12);
            assert!((gu + b / zq).abs() < 1e-9 * b / zq);
        }
        // Clamped, the first centre's value.
        let clamp = SlabMean {
            log_wall: false,
            ..s.clone()
        };
        assert_eq!(clamp.at(0.2 * dy).0, law(z(0)));
    }
}
