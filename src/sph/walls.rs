//! Plane walls represented by fixed dummy particles (Morris, Fox & Zhu 1997).
//!
//! In the viscous term a dummy particle `B` takes the velocity extrapolated through the
//! wall from the fluid particle `a` it interacts with: `u_B = u_w - (d_B/d_a)(u_a - u_w)`,
//! so `u_a - u_B = beta (u_a - u_w)`, `beta = min(beta_max, 1 + d_B/d_a)`. In the pressure
//! term it mirrors `a`'s pressure and density (zero normal pressure gradient).

/// The plane `x[axis] = position`, fluid on the side `inward` (+1 or -1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    pub axis: usize,
    pub position: f64,
    pub inward: f64,
}

impl Wall {
    /// Signed distance into the fluid (positive on the fluid side).
    #[inline]
    pub fn distance<const D: usize>(&self, p: &[f64; D]) -> f64 {
        (p[self.axis] - self.position) * self.inward
    }

    /// Morris's `beta` for a fluid particle at `d_a` and a dummy at `d_b` (both >= 0).
    #[inline]
    pub fn beta(d_a: f64, d_b: f64, beta_max: f64) -> f64 {
        (1.0 + d_b / d_a.max(1e-300)).min(beta_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolation_is_linear_through_the_wall() {
        let w = Wall {
            axis: 1,
            position: 0.0,
            inward: 1.0,
        };
        assert_eq!(w.distance(&[0.3, 0.25]), 0.25);
        assert_eq!(w.distance(&[0.3, -0.75]), -0.75);
        // u(y) = g y: u_a - u_B = g (d_a + d_B) = beta u_a.
        let (g, da, db) = (2.0, 0.25, 0.75);
        let beta = Wall::beta(da, db, f64::INFINITY);
        assert!((beta * g * da - g * (da + db)).abs() < 1e-15);
        assert_eq!(Wall::beta(da, db, 1.5), 1.5);
    }
}
