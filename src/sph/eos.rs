//! Tait equation of state (eq. 4): `p = rho_0 c_0^2 / gamma ((rho/rho_0)^gamma - 1)`,
//! plus an optional constant background pressure `p_b`: it exerts no force on a uniform
//! lattice, but keeps the pressure positive, so that a particle sliding along a wall is
//! pushed off its mirrored dummies rather than drawn into them (tensile instability).

#[derive(Clone, Copy, Debug)]
pub struct Tait {
    pub rho0: f64,
    pub c0: f64,
    pub gamma: i32,
    pub background: f64,
}

impl Tait {
    pub fn new(rho0: f64, c0: f64) -> Self {
        Self {
            rho0,
            c0,
            gamma: 7,
            background: 0.0,
        }
    }

    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        let b = self.rho0 * self.c0 * self.c0 / self.gamma as f64;
        b * ((rho / self.rho0).powi(self.gamma) - 1.0) + self.background
    }

    /// Local sound speed `sqrt(dp/drho)`.
    pub fn sound_speed(&self, rho: f64) -> f64 {
        self.c0 * (rho / self.rho0).powf(0.5 * (self.gamma as f64 - 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_at_reference_and_linear_slope_c0_squared() {
        let e = Tait::new(1000.0, 3.0);
        assert_eq!(e.pressure(1000.0), 0.0);
        let d = 1e-6;
        let slope = (e.pressure(1000.0 + d) - e.pressure(1000.0 - d)) / (2.0 * d);
        assert!((slope - 9.0).abs() < 1e-5, "{slope}");
        assert!((e.sound_speed(1000.0) - 3.0).abs() < 1e-15);
    }
}
