//! The 1-D steady mixing-length channel (section 2.2): the reference of the eddy-viscosity
//! SPH channel. Walls at `y = 0` and `2e`; in the lower half
//! `(nu + L_m^2 |U'|) U' = u*^2 (1 - y/e)`, `L_m = kappa min(y, cap e)` (eqs. 5-6), from
//! the paper's wall function at `delta = 50 nu/u*` (eq. 8) up to the centreline; below
//! `delta` the two-layer wall law. Solved by quadrature of the explicit root
//! `U' = 2 tau / (nu + sqrt(nu^2 + 4 L_m^2 tau))`.

use crate::closure::wall::{LogLaw, DELTA_PLUS};

/// A 1-D mixing-length channel at friction velocity `u_star`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MixingLengthChannel {
    /// Half height `e` (m).
    pub half: f64,
    pub nu: f64,
    pub u_star: f64,
    /// Mixing-length cap as a fraction of `e` (0.2 in the paper).
    pub cap: f64,
    pub law: LogLaw,
    /// A factor on the mixing length (1: eqs. 5-6; the GLM's implied closure has its own).
    pub length_scale: f64,
    /// `(y, U)` at the quadrature nodes from `delta` to `e`.
    #[serde(skip)]
    table: Vec<(f64, f64)>,
}

/// Quadrature intervals below and above the cap, and Simpson panels per interval.
const NODES: usize = 2000;
const PANELS: usize = 4;

fn simpson(a: f64, b: f64, n: usize, f: impl Fn(f64) -> f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

impl MixingLengthChannel {
    pub fn new(half: f64, nu: f64, u_star: f64, cap: f64, law: LogLaw) -> Self {
        Self::scaled(half, nu, u_star, cap, law, 1.0)
    }

    /// The same channel with `L_m` multiplied by `length_scale` (the wall function keeps
    /// the log law `law`).
    pub fn scaled(
        half: f64,
        nu: f64,
        u_star: f64,
        cap: f64,
        law: LogLaw,
        length_scale: f64,
    ) -> Self {
        let mut c = Self {
            half,
            nu,
            u_star,
            cap,
            law,
            length_scale,
            table: Vec::new(),
        };
        c.tabulate();
        c
    }

    /// Distance of the wall function's point, `delta = 50 nu / u*`.
    pub fn delta(&self) -> f64 {
        DELTA_PLUS * self.nu / self.u_star
    }

    /// `L_m` at distance `z` from the nearer wall.
    pub fn mixing_length(&self, z: f64) -> f64 {
        self.length_scale * self.law.kappa * z.min(self.cap * self.half)
    }

    /// `dU/dy` at distance `z` from the lower wall (lower half).
    pub fn gradient(&self, z: f64) -> f64 {
        let tau = self.u_star * self.u_star * (1.0 - z / self.half).max(0.0);
        let l = self.mixing_length(z);
        2.0 * tau / (self.nu + (self.nu * self.nu + 4.0 * l * l * tau).sqrt())
    }

    /// Eddy viscosity `L_m^2 |U'|` at distance `z` from the nearer wall.
    pub fn nu_t(&self, z: f64) -> f64 {
        let z = z.min(2.0 * self.half - z);
        let l = self.mixing_length(z);
        l * l * self.gradient(z)
    }

    /// `int_a^b U' dy`, in `ln y` below the cap's kink (where `U' ~ 1/y`), in `y` above.
    fn rise(&self, a: f64, b: f64) -> f64 {
        let kink = self.cap * self.half;
        let lo = simpson(a.ln(), b.min(kink).ln(), PANELS, |s| {
            let y = s.exp();
            y * self.gradient(y)
        });
        lo + simpson(a.max(kink), b, PANELS, |y| self.gradient(y))
    }

    /// Nodes geometric from `delta` to the kink, uniform from the kink to `e`.
    fn tabulate(&mut self) {
        let d = self.delta();
        let kink = (self.cap * self.half).max(d);
        let mut ys: Vec<f64> = (0..=NODES)
            .map(|i| d * (kink / d).powf(i as f64 / NODES as f64))
            .collect();
        ys.extend((1..=NODES).map(|i| kink + (self.half - kink) * i as f64 / NODES as f64));
        ys.retain(|&y| y <= self.half);
        if ys.is_empty() {
            // `delta` beyond the half height (Re_tau < 50): no log layer to tabulate;
            // `Poiseuille::check` refuses such a channel.
            ys.push(self.half);
        }
        let mut u = self.u_star * self.law.u_plus(DELTA_PLUS);
        let mut table = Vec::with_capacity(ys.len());
        table.push((ys[0], u));
        for w in ys.windows(2) {
            u += self.rise(w[0], w[1]);
            table.push((w[1], u));
        }
        self.table = table;
    }

    /// `U` at height `y` (0 to 2e).
    pub fn velocity(&self, y: f64) -> f64 {
        let z = y.min(2.0 * self.half - y).max(0.0);
        if z <= self.delta() || self.table.is_empty() {
            return self.u_star * self.law.wall_law(z * self.u_star / self.nu);
        }
        let i = self.table.partition_point(|p| p.0 <= z).max(1) - 1;
        let (y0, u0) = self.table[i];
        u0 + self.rise(y0, z)
    }

    /// Bulk velocity `(1/e) int_0^e U dy`: the wall law below `delta`, then the nodes
    /// (trapezoidal between nodes, corrected by the node's `U'`: Hermite, fourth order).
    pub fn bulk_velocity(&self) -> f64 {
        let d = self.delta().min(self.half);
        let wall = self.law.integral(d, self.u_star, self.nu);
        let mut core = 0.0;
        for w in self.table.windows(2) {
            let ((y0, u0), (y1, u1)) = (w[0], w[1]);
            let h = y1 - y0;
            let (g0, g1) = (self.gradient(y0), self.gradient(y1));
            core += 0.5 * h * (u0 + u1) + h * h / 12.0 * (g0 - g1);
        }
        (wall + core) / self.half
    }

    /// Bulk Reynolds number `e U_b / nu`.
    pub fn reynolds(&self) -> f64 {
        self.half * self.bulk_velocity() / self.nu
    }

    /// The channel with bulk Reynolds number `re`.
    pub fn at_reynolds(half: f64, nu: f64, cap: f64, law: LogLaw, re: f64) -> Self {
        let (mut lo, mut hi) = ((1e-12f64).ln(), (1e4f64).ln());
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if Self::new(half, nu, mid.exp(), cap, law).reynolds() < re {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Self::new(half, nu, (0.5 * (lo + hi)).exp(), cap, law)
    }

    /// `Re_tau = u* e / nu`.
    pub fn re_tau(&self) -> f64 {
        self.u_star * self.half / self.nu
    }

    /// The body force of the force balance `u*^2 = F e`.
    pub fn body_force(&self) -> f64 {
        self.u_star * self.u_star / self.half
    }
}

/// Least-squares slope of `U+` against `ln y+` over the points with `lo <= y+ <= hi`;
/// `None` with fewer than two.
pub fn log_slope(y_plus: &[f64], u_plus: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = y_plus
        .iter()
        .zip(u_plus)
        .filter(|(y, _)| **y >= lo && **y <= hi)
        .map(|(y, u)| (y.ln(), *u))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> MixingLengthChannel {
        MixingLengthChannel::at_reynolds(0.05, 1e-6, 0.2, LogLaw::default(), 64_000.0)
    }

    #[test]
    fn paper_case_has_re_tau_near_2800() {
        // docs/theory.md: the 1-D solution gives Re_tau of about 2800 at Re = 64,000.
        let c = paper();
        assert!((c.reynolds() - 64_000.0).abs() < 1e-6 * 64_000.0);
        // The bulk velocity against a plain fine midpoint rule of the profile.
        let n = 200_000;
        let h = c.half / n as f64;
        let mid: f64 = (0..n).map(|i| c.velocity((i as f64 + 0.5) * h) * h).sum();
        assert!((mid / c.half - c.bulk_velocity()).abs() < 1e-5 * c.bulk_velocity());
        assert!((c.re_tau() - 2800.0).abs() < 150.0, "{}", c.re_tau());
    }

    #[test]
    fn the_stress_balance_holds_and_the_profile_is_logarithmic_near_the_wall() {
        let c = paper();
        // (nu + nu_T) U' = u*^2 (1 - y/e) at a few heights.
        for &y in &[0.002, 0.008, 0.03, 0.049] {
            let g = c.gradient(y);
            let total = (c.nu + c.nu_t(y)) * g;
            let tau = c.u_star * c.u_star * (1.0 - y / c.half);
            assert!((total - tau).abs() < 1e-12 * c.u_star * c.u_star, "{y}");
        }
        // U(y2) - U(y1) against the analytic integral of 2 tau/(nu + sqrt(nu^2+4 L^2 tau))
        // by a fine midpoint rule (independent of the Simpson in ln y).
        let (y1, y2) = (0.001, 0.02);
        let n = 400_000;
        let h = (y2 - y1) / n as f64;
        let mid: f64 = (0..n)
            .map(|i| c.gradient(y1 + (i as f64 + 0.5) * h) * h)
            .sum();
        let got = c.velocity(y2) - c.velocity(y1);
        assert!((got - mid).abs() < 1e-8 * got, "{got} {mid}");
        // Close to the wall the slope in ln y+ tends to 1/kappa (stress ~ u*^2, nu small):
        // within the 1 - y/e and nu corrections.
        let yp = [150.0, 200.0, 250.0];
        let up: Vec<f64> = yp
            .iter()
            .map(|p| c.velocity(p * c.nu / c.u_star) / c.u_star)
            .collect();
        let s = log_slope(&yp, &up, 100.0, 300.0).unwrap();
        assert!(s < 1.0 / c.law.kappa && s > 0.93 / c.law.kappa, "{s}");
        // The profile is symmetric.
        assert!((c.velocity(0.01) - c.velocity(0.09)).abs() < 1e-12);
    }
}
