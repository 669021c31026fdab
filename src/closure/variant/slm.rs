//! The Simplified Langevin Model: `G = -(1/2 + 3/4 C0) omega I` (Pope 2000, eq. 12.26).
//! Its energy budget closes for any C0 (it is LRR-IP with `C2 = 0`, `C1 = 1 + 3/2 C0`).

use super::{isotropic, lrr_ip_equilibrium, GAt, GModel};
use crate::closure::{C0Mode, Closure, M3};

pub struct Slm;

impl GModel for Slm {
    fn name(&self) -> &'static str {
        "slm"
    }
    fn summary(&self) -> &'static str {
        "the simplified Langevin model, G = -(1/2 + 3/4 C0) omega I"
    }
    fn default_c0(&self) -> C0Mode {
        C0Mode::Fixed(2.1)
    }
    fn g(&self, _c: &Closure, at: &GAt) -> M3 {
        let mut g = [[0.0; 3]; 3];
        for (i, row) in g.iter_mut().enumerate() {
            row[i] = -(0.5 + 0.75 * at.c0) * at.omega;
        }
        g
    }
    fn consistent_c0(&self, c: &Closure, _r: &M3, _k: f64, _p_over_eps: f64) -> f64 {
        // Validated away (`refuse`); the fixed value is consistent.
        match c.c0 {
            C0Mode::Fixed(x) => x,
            C0Mode::Consistent => f64::NAN,
        }
    }
    fn equilibrium_stress(&self, c: &Closure, k: f64, dudy: f64) -> M3 {
        match c.c0 {
            C0Mode::Fixed(c0) => lrr_ip_equilibrium(1.0 + 1.5 * c0, 0.0, k, dudy),
            C0Mode::Consistent => isotropic(k),
        }
    }
    fn refuse(&self, c: &Closure) -> Option<(&'static str, String, &'static str)> {
        (c.c0 == C0Mode::Consistent).then(|| {
            (
                "model.c0",
                "\"consistent\"".to_string(),
                "a number for SLM (consistent for any C0)",
            )
        })
    }
    fn nothing_to_check(&self) -> Option<&'static str> {
        Some("SLM satisfies eq. 14 for any C0, so there is nothing to check")
    }
}
