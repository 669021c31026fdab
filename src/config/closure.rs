//! The closure a card gives: the spec's model keys turned into [`Closure`] and the carried
//! frequency's [`Carried`] (the configuration knows the closures; the closures do not
//! know the configuration).

use super::{C0Spec, C3Spec, EpsFrom, MixingTarget, ModelSpec};
use crate::closure::frequency::{self, Carried};
use crate::closure::{C0Mode, Closure};

impl ModelSpec {
    /// The card's constants, each default the variant's own.
    pub fn closure(&self) -> Closure {
        let c0 = self.c0.map(|c| match c {
            C0Spec::Value(x) => C0Mode::Fixed(x),
            C0Spec::Word(_) => C0Mode::Consistent,
        });
        Closure::with_defaults(self.variant, c0, self.c1, self.c2, self.c_mu, self.g)
    }

    /// `model.kappa`, default 0.41.
    pub fn kappa(&self) -> f64 {
        self.kappa.unwrap_or(crate::closure::wall::KAPPA)
    }

    /// The frequency model of `model.frequency` (`epsilon = "frequency"`) with the log
    /// law it implies; `Err` (key, message) when its constants give no log layer.
    pub fn carried_frequency(&self) -> Result<Carried, (&'static str, String)> {
        let f = self.frequency.clone().unwrap_or_default();
        let c3 = match f.c3 {
            Some(C3Spec::Value(x)) => Some(x),
            _ => None,
        };
        frequency::carried(
            &self.closure(),
            [c3, f.c4, f.c_omega1, f.c_omega2],
            f.c3 == Some(C3Spec::LogLaw),
            self.kappa(),
            f.mixing == Some(MixingTarget::Bin),
        )
    }

    /// Whether the particles carry a turbulent frequency.
    pub fn carries_frequency(&self) -> bool {
        self.epsilon == Some(EpsFrom::Frequency)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::{variant, Variant};

    #[test]
    fn slm_is_lrr_ip_with_rotta_constant_and_consistent_for_any_c0() {
        // SLM: C2 = 0, C1 = 1 + 3/2 C0 makes G identical and eq. 14 hold.
        let c0 = 2.1;
        let base = ModelSpec {
            card: None,
            name: None,
            description: None,
            variant: Variant::from_name("slm").unwrap(),
            c0: Some(C0Spec::Value(c0)),
            c1: None,
            c2: None,
            c_mu: None,
            g: None,
            nu_t: None,
            mixing_length: None,
            kappa: None,
            mixing_length_cap: None,
            wall_function: None,
            ceps1: None,
            ceps2: None,
            k_from: None,
            mean: None,
            pressure: None,
            epsilon: None,
            c0_clip: None,
            conserve_momentum: None,
            leave_one_out: None,
            wall_mean: None,
            cloud_width: None,
            eddy_gradient: None,
            frequency: None,
        };
        let slm = base.closure();
        let lrr = (ModelSpec {
            variant: Variant::from_name("lrr-ip").unwrap(),
            c0: None,
            c1: Some(1.0 + 1.5 * c0),
            c2: Some(0.0),
            ..base
        })
        .closure();
        let gu = [[0.0, 1.0, 0.0], [0.0; 3], [0.0; 3]];
        let r = variant::isotropic(1.0);
        assert_eq!(
            slm.g(0.7, &gu, c0, 0.3),
            lrr.g(0.7, &gu, lrr.c0_for(&r, 1.0, 0.3), 0.3)
        );
        assert!((lrr.c0_for(&r, 1.0, 0.3) - c0).abs() < 1e-14);
    }
}
