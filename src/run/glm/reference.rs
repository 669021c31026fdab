//! The one-point closure the GLM implies, with the same k and eps (eq. 17), solved in 1-D
//! (issue 8, item 6). Frozen at one height, the particles' fluctuation obeys the
//! homogeneous-shear Langevin equation `du' = (G - grad U) u' dt + sqrt(C0 eps) dW` with
//! `omega = eps/k = sqrt(C_mu) S` (eq. 17); its stationary covariance (a Lyapunov
//! equation, faer) is `R = k r` with `r` fixed by the constants alone. So the closure's
//! shear stress is `-<u'v'> = c k = (c / sqrt(C_mu)) L_m^2 S^2`, `c = -r_12`: a mixing
//! length scaled by `sqrt(c / sqrt(C_mu))`. That is what the particles would carry if their
//! motion transported the fluctuation as the homogeneous equation's `-grad U u'` term does.

use crate::closure::{Closure, M3};
use crate::config::{EpsFrom, KFrom};
use crate::scene::mixing_length::MixingLengthChannel;
use anyhow::Result;

/// The implied closure: `r = R / k` and the mixing-length scale.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Implied {
    pub stress_over_k: M3,
    pub c0: f64,
    /// `S/omega` at which the stress is stationary.
    pub s_over_omega: f64,
    pub length_scale: f64,
}

/// The implied closure for k from eq. 17 (`S/omega = 1/sqrt(C_mu)`) or from the particles
/// themselves (`model.k_from = "particles"`: `S/omega = x` such that the stationary
/// `tr R / 2 = k`, found by bisection). With `k = eps/omega = x L_m^2 S^2` the shear stress
/// is `-r_12 x L_m^2 S^2`: the mixing-length factor is `sqrt(-r_12 x)`. With the
/// length-scale eps (`omega = C_mu^(3/4) k^(1/2) / L_m = S / x`) `k = L_m^2 S^2 / (x^2
/// C_mu^(3/2))` and the factor is `sqrt(-r_12 / (x^2 C_mu^(3/2)))`.
///
/// With the carried frequency (`eps_from = Frequency`) there is no frozen-shear closure:
/// the model's log layer ([`crate::closure::frequency::FrequencyModel::log_law`]) has the
/// local equilibrium's stress, `S/omega = 1/sqrt(C_mu)` (the structural `C_mu`) and von
/// Kármán's constant the run's `model.kappa` (validation holds the two equal), so the
/// implied 1-D channel is the mixing-length one at that kappa (factor 1): its log layer is
/// the prediction, its cap the mixing length's (the frequency model predicts no cap).
pub fn implied(closure: &Closure, k_from: KFrom, eps_from: EpsFrom) -> Result<Implied> {
    if eps_from == EpsFrom::Frequency {
        let r = closure.equilibrium_stress(1.0, 1.0);
        let c_mu = r[0][1] * r[0][1];
        return Ok(Implied {
            stress_over_k: r,
            c0: closure.c0_for(&r, 1.0, 1.0),
            s_over_omega: 1.0 / c_mu.sqrt(),
            length_scale: 1.0,
        });
    }
    let at = |x: f64| -> Result<(M3, f64)> {
        // Frozen shear S = 1 at omega = 1/x, k = 1.
        let mf = crate::closure::moments::MeanField {
            omega: 1.0 / x,
            frozen_k: Some(1.0),
            grad_u: [[0.0, 1.0, 0.0], [0.0; 3], [0.0; 3]],
            eps_equation: None,
        };
        crate::closure::moments::stationary(closure, &mf, 1.0).map_err(|e| anyhow::anyhow!(e))
    };
    let x = match k_from {
        KFrom::MixingLength => 1.0 / closure.c_mu.sqrt(),
        KFrom::Particles => {
            let excess = |x: f64| -> Result<f64> {
                let (r, _) = at(x)?;
                Ok(0.5 * (r[0][0] + r[1][1] + r[2][2]) - 1.0)
            };
            let (mut lo, mut hi) = (1e-3, 1e3);
            // With the consistent C0 the stationary state exists only below the shear
            // where the production it feeds outgrows it (LRR-IP: `S/omega = 4.5`, where
            // eq. 14's C0 diverges): the search stays below that edge.
            if at(hi).is_err() && at(lo).is_ok() {
                let (mut ok, mut bad) = (lo, hi);
                for _ in 0..200 {
                    let mid = (ok * bad).sqrt();
                    if at(mid).is_ok() {
                        ok = mid;
                    } else {
                        bad = mid;
                    }
                }
                hi = ok;
            }
            if excess(lo)? > 0.0 || excess(hi)? < 0.0 {
                anyhow::bail!(
                    "the closure has no self-consistent k in shear (tr R/2 = k for no S/omega in [1e-3, 1e3])"
                );
            }
            for _ in 0..200 {
                let mid = (lo * hi).sqrt();
                if excess(mid)? > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            (lo * hi).sqrt()
        }
    };
    let (r, c0) = at(x)?;
    let stress_over_l2s2 = match (k_from, eps_from) {
        (KFrom::Particles, EpsFrom::LengthScale) => -r[0][1] / (x * x * closure.c_mu.powf(1.5)),
        _ => -r[0][1] * x,
    };
    Ok(Implied {
        stress_over_k: r,
        c0,
        s_over_omega: x,
        length_scale: stress_over_l2s2.max(0.0).sqrt(),
    })
}

/// The 1-D channel of the implied closure at the scene's friction velocity.
pub fn channel(reference: &MixingLengthChannel, imp: &Implied) -> MixingLengthChannel {
    MixingLengthChannel::scaled(
        reference.half,
        reference.nu,
        reference.u_star,
        reference.cap,
        reference.law,
        imp.length_scale,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::C0Mode;
    use crate::closure::Variant;

    #[test]
    fn lrr_ip_in_frozen_shear_matches_its_closed_form() {
        // A = -a I - b e_x e_y (a = C1 omega/2, b = (1 - C2) S), q = C0 eps: the
        // stationary <v'v'> = <w'w'> = q/(2a), <u'v'> = -b q/(4 a^2),
        // <u'u'> = q/(2a) + b^2 q/(4 a^3), with S/omega = 1/sqrt(C_mu).
        let fixed = Closure {
            variant: Variant::from_name("lrr-ip").unwrap(),
            c0: C0Mode::Fixed(2.0 / 3.0 * 1.4),
            c1: 1.8,
            c2: 0.6,
            c_mu: 0.09,
            g_user: None,
        };
        let imp = implied(&fixed, KFrom::MixingLength, EpsFrom::MixingLength).unwrap();
        let (omega, s): (f64, f64) = (0.3, 1.0);
        let (a, b, q) = (0.9 * omega, 0.4 * s, 2.0 / 3.0 * 1.4 * omega);
        let r = imp.stress_over_k;
        let want = [
            (r[1][1], q / (2.0 * a)),
            (r[2][2], q / (2.0 * a)),
            (r[0][1], -b * q / (4.0 * a * a)),
            (r[0][0], q / (2.0 * a) + b * b * q / (4.0 * a.powi(3))),
        ];
        for (got, w) in want {
            assert!((got - w).abs() < 1e-9, "{got} against {w}");
        }
        assert!((imp.length_scale - (-r[0][1] / 0.3).sqrt()).abs() < 1e-12);
        // Consistent: C0 is eq. 14 at the solution's own P/eps.
        let cons = implied(
            &Closure {
                c0: C0Mode::Consistent,
                ..fixed.clone()
            },
            KFrom::MixingLength,
            EpsFrom::MixingLength,
        )
        .unwrap();
        let p_over_eps = -cons.stress_over_k[0][1] * s / omega;
        assert!((cons.c0 - 2.0 / 3.0 * (0.8 + 0.6 * p_over_eps)).abs() < 1e-9);
        // k from the particles with C0 at P = eps: the self-consistent state has P = eps,
        // so the implied closure is the mixing length itself (docs/theory.md).
        let own = implied(&fixed, KFrom::Particles, EpsFrom::MixingLength).unwrap();
        let r = own.stress_over_k;
        assert!((0.5 * (r[0][0] + r[1][1] + r[2][2]) - 1.0).abs() < 1e-9);
        assert!(
            (own.length_scale - 1.0).abs() < 1e-6,
            "{}",
            own.length_scale
        );
        // The closed form: tr R/2 = 1 at x^2 = (2 - 3 C0/C1) C1^3 / (2 (1 - C2)^2 C0).
        let x2 = (2.0 - 3.0 * 0.9333333333333333 / 1.8) * 1.8f64.powi(3)
            / (2.0 * 0.16 * 0.9333333333333333);
        assert!(
            (own.s_over_omega - x2.sqrt()).abs() < 1e-6,
            "{}",
            own.s_over_omega
        );
        // The consistent C0 (eq. 14) with k from the particles: the stationary k has
        // P = eps, so C0 is the value at P = eps and the state that of the fixed C0
        // (before, the search bracketed S/omega up to 10^3, beyond the edge at 4.5 where
        // no consistent stationary state exists, and failed).
        let consistent = Closure {
            c0: C0Mode::Consistent,
            ..fixed.clone()
        };
        for eps_from in [EpsFrom::MixingLength, EpsFrom::LengthScale] {
            let c = implied(&consistent, KFrom::Particles, eps_from).unwrap();
            let f = implied(&fixed, KFrom::Particles, eps_from).unwrap();
            assert!((c.c0 - 0.9333333333333333).abs() < 1e-6, "{}", c.c0);
            assert!((c.s_over_omega - f.s_over_omega).abs() < 1e-6);
            assert!((c.length_scale - f.length_scale).abs() < 1e-6);
        }
        // With eq. 17's k (`S/omega = 1/sqrt(C_mu)`) and the consistent C0 the stationary
        // state has P/eps = (1 - C2) x^2 C0 / C1^2 with C0 = eq. 14 at that P/eps:
        // C0 = (2/3)(C1 - 1) / (1 - (2/3) C2 (1 - C2) x^2 / C1^2) = 1.1818, P/eps = 1.621,
        // and the mixing-length factor sqrt(P/eps) = 1.273 (docs/theory.md).
        let b = 0.4 / 0.09 / 1.8f64.powi(2);
        let c0 = 2.0 / 3.0 * 0.8 / (1.0 - 2.0 / 3.0 * 0.6 * b);
        let c = implied(&consistent, KFrom::MixingLength, EpsFrom::MixingLength).unwrap();
        assert!((c.c0 - c0).abs() < 1e-9, "{} against {c0}", c.c0);
        assert!(((b * c0) - 1.621).abs() < 1e-3);
        assert!((c.length_scale - (b * c0).sqrt()).abs() < 1e-9);
        assert!((c.length_scale - 1.273).abs() < 1e-3, "{}", c.length_scale);
        // With the length-scale eps the same x, and `-<u'v'> = -r_12 k` with
        // `k = L^2 S^2 / (x^2 C_mu^(3/2))`, `-r_12 = (1 - C2) C0 x / C1^2`.
        let ls = implied(&fixed, KFrom::Particles, EpsFrom::LengthScale).unwrap();
        let x = x2.sqrt();
        let want = (0.4 * 0.9333333333333333 / (1.8f64.powi(2) * x * 0.09f64.powf(1.5))).sqrt();
        assert!((ls.s_over_omega - x).abs() < 1e-6);
        assert!(
            (ls.length_scale - want).abs() < 1e-6,
            "{} against {want}",
            ls.length_scale
        );
    }
}
