//! A user-given constant G in units of omega (`model.g`): `G = g omega`. Its consistent
//! C0 closes the energy budget for any g: `C0 = -(2/3)(1 + tr(g R)/k)` (the trace of the
//! moment equations).

use super::{isotropic, GAt, GModel};
use crate::closure::{C0Mode, Closure, M3};

pub struct UserG;

impl GModel for UserG {
    fn name(&self) -> &'static str {
        "user-g"
    }
    fn summary(&self) -> &'static str {
        "a user-given G = g omega (model.g)"
    }
    fn default_c0(&self) -> C0Mode {
        C0Mode::Fixed(2.1)
    }
    fn g(&self, c: &Closure, at: &GAt) -> M3 {
        let gu = c.g_user.expect("validated: user-g has model.g");
        std::array::from_fn(|i| std::array::from_fn(|j| gu[i][j] * at.omega))
    }
    fn consistent_c0(&self, c: &Closure, r: &M3, k: f64, _p_over_eps: f64) -> f64 {
        let g = c.g_user.expect("validated: user-g has model.g");
        super::budget_c0(&g, r, k)
    }
    fn equilibrium_stress(&self, _c: &Closure, k: f64, _dudy: f64) -> M3 {
        isotropic(k)
    }
    fn takes_g(&self) -> bool {
        true
    }
}
