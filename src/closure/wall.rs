//! The log law and the wall functions of the turbulent channel (eq. 8).
//!
//! `U/u* = ln(y u*/nu)/kappa + B` above `y+ = Y_C` (where it meets the viscous law
//! `U+ = y+`), `U+ = y+` below: the two-layer wall law. The paper's wall function places
//! the boundary particles at `delta = 50 nu/u*` with the log-law velocity there and
//! `nu_T = kappa u* delta`.

/// von Kármán's constant.
pub const KAPPA: f64 = 0.41;
/// The log law's additive constant.
pub const B: f64 = 5.2;
/// `delta+` of the paper's wall function (eq. 8).
pub const DELTA_PLUS: f64 = 50.0;

/// Law of the wall with its constants.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LogLaw {
    pub kappa: f64,
    pub b: f64,
    /// [`LogLaw::crossover`], solved once.
    #[serde(skip)]
    y_c: f64,
}

impl Default for LogLaw {
    fn default() -> Self {
        Self::new(KAPPA, B)
    }
}

impl LogLaw {
    pub fn new(kappa: f64, b: f64) -> Self {
        let mut law = Self { kappa, b, y_c: 0.0 };
        let mut y = 11.0;
        for _ in 0..60 {
            // f(y) = y - ln(y)/kappa - B, f' = 1 - 1/(kappa y).
            let f = y - law.u_plus(y);
            y -= f / (1.0 - 1.0 / (kappa * y));
        }
        law.y_c = y;
        law
    }

    /// `U+ = ln(y+)/kappa + B`.
    pub fn u_plus(&self, y_plus: f64) -> f64 {
        y_plus.ln() / self.kappa + self.b
    }

    /// `y+` where the log law meets `U+ = y+` (about 11.0 for kappa = 0.41, B = 5.2).
    pub fn crossover(&self) -> f64 {
        self.y_c
    }

    /// Two-layer wall law: `U+(y+)`.
    pub fn wall_law(&self, y_plus: f64) -> f64 {
        if y_plus < self.crossover() {
            y_plus
        } else {
            self.u_plus(y_plus)
        }
    }

    /// The friction velocity for which the two-layer law gives speed `u` at distance `y`
    /// from the wall (`nu` the molecular viscosity); 0 for `u = 0`.
    pub fn friction_velocity(&self, u: f64, y: f64, nu: f64) -> f64 {
        let u = u.abs();
        if u == 0.0 {
            return 0.0;
        }
        let viscous = (nu * u / y).sqrt();
        let yc = self.crossover();
        if viscous * y / nu <= yc {
            return viscous;
        }
        // Newton on g(s) = s (ln(y s/nu)/kappa + B) - u, increasing and concave in s.
        let mut s = viscous.min(u / yc);
        for _ in 0..50 {
            let lp = (y * s / nu).ln() / self.kappa + self.b;
            let g = s * lp - u;
            let dg = lp + 1.0 / self.kappa;
            let next = s - g / dg;
            let next = if next <= 0.0 { 0.5 * s } else { next };
            if (next - s).abs() <= 1e-15 * s {
                return next;
            }
            s = next;
        }
        s
    }

    /// `int_0^y U dy` of the two-layer law at friction velocity `u_star` (m^2/s).
    pub fn integral(&self, y: f64, u_star: f64, nu: f64) -> f64 {
        let l = nu / u_star;
        let yc = self.crossover() * l;
        if y <= yc {
            return u_star * y * y / (2.0 * l);
        }
        let viscous = u_star * yc * yc / (2.0 * l);
        // int U* (ln(y/l)/kappa + B) dy = U* [y (ln(y/l) - 1)/kappa + B y].
        let f = |y: f64| u_star * (y * ((y / l).ln() - 1.0) / self.kappa + self.b * y);
        viscous + f(y) - f(yc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_velocity_inverts_the_wall_law() {
        let law = LogLaw::default();
        assert!((law.crossover() - 11.0).abs() < 0.1, "{}", law.crossover());
        let nu = 1e-6;
        for &(u_star, y) in &[
            (0.056, 1.25e-3),
            (0.056, 3.75e-3),
            (1e-3, 1e-3),
            (0.7, 1e-4),
        ] {
            let yp: f64 = y * u_star / nu;
            let u = u_star * law.wall_law(yp);
            let got = law.friction_velocity(u, y, nu);
            assert!((got - u_star).abs() < 1e-12 * u_star, "{u_star} {y}: {got}");
        }
        assert_eq!(law.friction_velocity(0.0, 1e-3, nu), 0.0);
    }

    #[test]
    fn integral_is_the_quadrature_of_the_wall_law() {
        let law = LogLaw::default();
        let (u_star, nu, y) = (0.05, 1e-6, 2e-3);
        let n = 200_000;
        let h = y / n as f64;
        let q: f64 = (0..n)
            .map(|i| u_star * law.wall_law((i as f64 + 0.5) * h * u_star / nu) * h)
            .sum();
        assert!((q - law.integral(y, u_star, nu)).abs() < 1e-7 * q);
    }
}
