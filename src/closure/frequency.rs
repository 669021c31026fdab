//! A turbulent frequency carried by the particles (Jayesh & Pope 1995; Van Slooten,
//! Jayesh & Pope 1998; Pope 2000, section 12.5): each particle's `omega` obeys the
//! gamma-distribution model
//!
//! ```text
//! d omega = -C3 <omega> (omega - <omega>) dt - S_w <omega> omega dt
//!           + sqrt(2 C3 C4 <omega>^2 omega) dW,      S_w = C_w2 - C_w1 P/eps,
//! ```
//!
//! and the velocity model takes `eps = k <omega>` (in place of eq. 17's mixing length).
//! Van Slooten, Jayesh & Pope write `Omega = C_Omega <omega | omega >= <omega>>` (C_Omega =
//! 0.6893) where `<omega>` stands here outside the C3 term's mean; for the stationary gamma
//! distribution at `C4 = 0.25` the two are equal (0.99997), so this is their model in
//! homogeneous self-similar turbulence and a variant of it in the channel.
//! Its mean obeys `d<omega>/dt = -S_w <omega>^2` (the C3 term has zero mean), so that
//! `eps = k <omega>` follows the standard eps equation with `C_eps1 = 1 + C_w1`,
//! `C_eps2 = 1 + C_w2`; in homogeneous turbulence `omega / <omega>` relaxes to a gamma
//! distribution of variance `C4` at the rate `C3 <omega>`.
//!
//! The log law this model implies with a G variant ([`FrequencyModel::log_law`],
//! docs/theory.md "the turbulent frequency's log law"): in the log layer `P = eps`,
//! `-<u'v'> = u*^2 = sqrt(C_mu) k` (C_mu the variant's structural one, `(<u'v'>/k)^2` of
//! its local equilibrium: 0.115 for LRR-IP), `<omega> = a / y`, `a = sqrt(C_mu) u*/kappa`.
//! The mean frequency's balance `d<v'omega'>/dy = -S_w <omega>^2` with the flux from the
//! model's own `<v'omega'>` equation, `0 = -<v'v'> d<omega>/dy + (G_22 - (C3 + S_w)
//! <omega>) <v'omega'>` (exact but for the transport of the third moment
//! `<v'v'omega'>`, which vanishes for jointly Gaussian `v', omega'`), gives
//! `kappa^2 = C_mu^(3/2) D S_w / a_v`, `D = C3 + S_w - G_22/<omega>`,
//! `a_v = <v'v'>/k`.

use super::{Closure, M3};

/// The frequency model's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrequencyModel {
    /// The rate of relaxation of `omega` towards `<omega>`, in units of `<omega>`.
    pub c3: f64,
    /// The variance of `omega / <omega>` in homogeneous turbulence.
    pub c4: f64,
    /// Production's weight in `S_w` (`C_eps1 - 1`).
    pub c_omega1: f64,
    /// Dissipation's (`C_eps2 - 1`).
    pub c_omega2: f64,
}

impl Default for FrequencyModel {
    /// The published constants (Van Slooten, Jayesh & Pope 1998; Pope 2000, table 12.4):
    /// `C3 = 1`, `C4 = 0.25`, `C_w1 = 0.56`, `C_w2 = 0.9`.
    fn default() -> Self {
        Self {
            c3: 1.0,
            c4: 0.25,
            c_omega1: 0.56,
            c_omega2: 0.9,
        }
    }
}

/// The frequency model a GLM's particles carry, with the log law it implies with the
/// run's closure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Carried {
    pub model: FrequencyModel,
    pub log_law: LogLawPrediction,
    /// `model.frequency.mixing = "bin"`: the C3 term relaxes towards the particle's bin's
    /// ensemble mean (zero sum over every bin), not the interpolated `<omega>`.
    pub bin_mixing: bool,
}

/// The log layer a frequency model and a G variant imply (module doc).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LogLawPrediction {
    /// The variant's structural `C_mu = (<u'v'>/k)^2` at `P = eps`.
    pub c_mu: f64,
    /// `<v'v'>/k` at `P = eps`.
    pub vv_over_k: f64,
    /// `-G_22 / <omega>` at `P = eps`.
    pub g22: f64,
    /// `S_w` at `P = eps`: `C_w2 - C_w1`.
    pub s_omega: f64,
    /// von Kármán's constant the model implies, and its log-law slope `1/kappa`.
    pub kappa: f64,
    pub slope: f64,
}

impl FrequencyModel {
    /// `S_w = C_w2 - C_w1 P/eps`.
    pub fn s_omega(&self, p_over_eps: f64) -> f64 {
        self.c_omega2 - self.c_omega1 * p_over_eps
    }

    /// The step's process for one particle, `d omega = [kappa (theta - omega) - lambda
    /// omega] dt + sqrt(sigma2 omega) dW` ([`crate::sde::feller`]), at mean frequency
    /// `mean` and `S_w = s`: `(kappa, theta, sigma2, lambda) = (C3 <omega>, <omega>,
    /// 2 C3 C4 <omega>^2, S_w <omega>)`.
    pub fn process(&self, mean: f64, s: f64) -> crate::sde::feller::Feller {
        self.process_mixing(mean, mean, s)
    }

    /// [`Self::process`] with the C3 term (mixing and noise) at `mixing`'s mean and the
    /// production term at `mean`.
    pub fn process_mixing(&self, mixing: f64, mean: f64, s: f64) -> crate::sde::feller::Feller {
        crate::sde::feller::Feller {
            kappa: self.c3 * mixing,
            theta: mixing,
            sigma2: 2.0 * self.c3 * self.c4 * mixing * mixing,
            lambda: s * mean,
        }
    }

    /// The log law the model implies with closure `c` (module doc); `Err` when the
    /// variant has no stationary equilibrium or the constants give none (`S_w <= 0` or
    /// `D <= 0`).
    pub fn log_law(&self, c: &Closure) -> Result<LogLawPrediction, String> {
        let r: M3 = c.equilibrium_stress(1.0, 1.0);
        let (uv, vv) = (r[0][1], r[1][1]);
        let c_mu = uv * uv;
        // S/omega in the log layer: (u*/kappa y) / (sqrt(C_mu) u*/kappa y).
        let x = 1.0 / c_mu.sqrt();
        let grad = [[0.0, x, 0.0], [0.0; 3], [0.0; 3]];
        let c0 = c.c0_for(&r, 1.0, 1.0);
        let g22 = -c.g(1.0, &grad, c0, 1.0)[1][1];
        let s_omega = self.s_omega(1.0);
        let d = self.c3 + s_omega + g22;
        if !(c_mu > 0.0 && vv > 0.0 && s_omega > 0.0 && d > 0.0) {
            return Err(format!(
                "no log layer: C_mu = {c_mu:.4}, <v'v'>/k = {vv:.4}, S_w = C_w2 - C_w1 = {s_omega:.4}, C3 + S_w - G_22/omega = {d:.4} (all must be > 0)"
            ));
        }
        let kappa = (c_mu.powf(1.5) * d * s_omega / vv).sqrt();
        Ok(LogLawPrediction {
            c_mu,
            vv_over_k: vv,
            g22,
            s_omega,
            kappa,
            slope: 1.0 / kappa,
        })
    }

    /// The C3 with which these `C_w1`, `C_w2` and closure `c` imply von Kármán's
    /// `kappa` (the one constant homogeneous decay and shear do not fix: it sets only how
    /// fast `omega` forgets its past, not the means); `Err` when none is positive.
    pub fn c3_for_kappa(&self, c: &Closure, kappa: f64) -> Result<f64, String> {
        let at = self.log_law(c)?;
        let d = kappa * kappa * at.vv_over_k / (at.c_mu.powf(1.5) * at.s_omega);
        let c3 = d - at.s_omega - at.g22;
        if c3 > 0.0 {
            Ok(c3)
        } else {
            Err(format!(
                "kappa = {kappa} needs C3 = {c3:.4} <= 0 with these C_w1, C_w2"
            ))
        }
    }

    /// The flux `<v'omega'>` of frequency away from a wall at the reflection plane `y_p`
    /// that the log law needs: the mean balance integrated from the centre of a log layer
    /// `<omega> = sqrt(C_mu) u*/(kappa y)`, `int_y^inf S_w <omega>^2 = S_w C_mu u*^2 /
    /// (kappa^2 y_p)`.
    pub fn wall_flux(&self, at: &LogLawPrediction, u_star: f64, y_p: f64) -> f64 {
        at.s_omega * at.c_mu * u_star * u_star / (at.kappa * at.kappa * y_p)
    }

    /// The reflection of a particle's frequency at the plane `y_p` (after Dreeben & Pope
    /// 1997, who reflect the velocity so that the wall takes `u*^2`): a particle arriving
    /// with wall-normal fluctuation `v_in` (towards the wall, so negative) and frequency
    /// `omega` leaves with `omega + beta |v_in|`, `beta = 2 F / <v'^2>_p`: over the
    /// reflected particles `int_{v>0} v (beta v) f(v) dv = beta <v'^2>/2 = F`, the flux the
    /// log law needs ([`Self::wall_flux`]), whatever the frequency's distribution. `omega`
    /// stays positive.
    pub fn reflect(omega: f64, v_in: f64, flux: f64, vv: f64) -> f64 {
        omega + 2.0 * flux / vv * v_in.abs()
    }

    /// `Err` naming the first constant out of range: every constant positive, and `C4 <= 1`
    /// (Feller's `2 kappa theta >= sigma2`: the model's `omega` never reaches zero; the
    /// square-root step would stay positive up to 2, where the model itself would not).
    pub fn check(&self) -> Result<(), (&'static str, f64, &'static str)> {
        for (name, v) in [
            ("c3", self.c3),
            ("c_omega1", self.c_omega1),
            ("c_omega2", self.c_omega2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((name, v, "> 0"));
            }
        }
        if !(self.c4 > 0.0 && self.c4 <= 1.0) {
            return Err((
                "c4",
                self.c4,
                "0 < c4 <= 1 (above 1 the model's omega reaches zero: Feller's condition)",
            ));
        }
        Ok(())
    }
}

/// The frequency model with the constants a card gives (each the published one unless
/// given; `c3 = None` with `c3_log_law`: the C3 that gives `kappa`) and the log law it
/// implies for `closure`; `Err` (key, message) when the constants give no log layer.
pub fn carried(
    closure: &Closure,
    constants: [Option<f64>; 4],
    c3_log_law: bool,
    kappa: f64,
    bin_mixing: bool,
) -> Result<Carried, (&'static str, String)> {
    let d = FrequencyModel::default();
    let [c3, c4, c_omega1, c_omega2] = constants;
    let mut model = FrequencyModel {
        c3: c3.unwrap_or(d.c3),
        c4: c4.unwrap_or(d.c4),
        c_omega1: c_omega1.unwrap_or(d.c_omega1),
        c_omega2: c_omega2.unwrap_or(d.c_omega2),
    };
    if c3_log_law {
        model.c3 = model
            .c3_for_kappa(closure, kappa)
            .map_err(|e| ("model.frequency.c3", e))?;
    }
    let log_law = model.log_law(closure).map_err(|e| ("model.frequency", e))?;
    Ok(Carried {
        model,
        log_law,
        bin_mixing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::C0Mode;

    fn lrr_ip() -> Closure {
        let v = crate::closure::Variant::from_name("lrr-ip").unwrap();
        Closure::of(v.langevin().unwrap(), C0Mode::Consistent, 1.8, 0.6)
    }

    #[test]
    fn lrr_ips_log_law_follows_its_closed_form() {
        // LRR-IP at P = eps: r = (1 - C2)/C1, <v'v'>/k = 2/3 (1 - r), C_mu = r <v'v'>/k,
        // G_22 = -C1/2 omega.
        let (c1, c2) = (1.8f64, 0.6);
        let r = (1.0 - c2) / c1;
        let vv = 2.0 / 3.0 * (1.0 - r);
        let c_mu = r * vv;
        let m = FrequencyModel::default();
        let s = 0.9 - 0.56;
        let kappa = (c_mu.powf(1.5) * (1.0 + s + c1 / 2.0) * s / vv).sqrt();
        let at = m.log_law(&lrr_ip()).unwrap();
        assert!((at.c_mu - c_mu).abs() < 1e-12, "{at:?}");
        assert!((at.c_mu - 0.1152).abs() < 1e-4);
        assert!((at.vv_over_k - vv).abs() < 1e-12);
        assert!((at.g22 - 0.9).abs() < 1e-12);
        assert!((at.kappa - kappa).abs() < 1e-12);
        // The published constants give kappa = 0.240 (slope 4.17), not 0.41.
        assert!((at.kappa - 0.2397).abs() < 1e-3, "{}", at.kappa);
    }

    #[test]
    fn the_c3_for_a_kappa_gives_that_kappa() {
        let c = lrr_ip();
        let m = FrequencyModel::default();
        let c3 = m.c3_for_kappa(&c, 0.41).unwrap();
        assert!((c3 - 5.3143).abs() < 1e-3, "{c3}");
        let tuned = FrequencyModel { c3, ..m };
        assert!((tuned.log_law(&c).unwrap().kappa - 0.41).abs() < 1e-12);
        assert!(m.c3_for_kappa(&c, 0.1).is_err());
    }

    #[test]
    fn the_reflection_carries_the_flux_it_is_asked_for() {
        // Gaussian v' of variance vv: the particles leaving the plane (v > 0, the mirror
        // of those arriving) carry the excess beta v; their flux int_0^inf v (beta v)
        // f(v) dv, by the midpoint rule over 0 to 12 sigma, is F.
        let (vv, flux) = (0.7f64, 0.3);
        let (n, top) = (100_000, 12.0 * vv.sqrt());
        let h = top / n as f64;
        let f = |v: f64| (-v * v / (2.0 * vv)).exp() / (2.0 * std::f64::consts::PI * vv).sqrt();
        let carried: f64 = (0..n)
            .map(|i| {
                let v = (i as f64 + 0.5) * h;
                v * (FrequencyModel::reflect(1.0, -v, flux, vv) - 1.0) * f(v) * h
            })
            .sum();
        assert!((carried - flux).abs() < 1e-8, "{carried}");
    }

    #[test]
    fn constants_out_of_range_are_named() {
        let m = FrequencyModel::default();
        assert!(m.check().is_ok());
        assert_eq!(FrequencyModel { c4: 1.2, ..m }.check().unwrap_err().0, "c4");
        assert!(FrequencyModel { c4: 1.0, ..m }.check().is_ok());
        assert_eq!(FrequencyModel { c3: 0.0, ..m }.check().unwrap_err().0, "c3");
    }
}
