//! The Langevin G-tensor variants (eq. 12 and beyond), one file each: its G, the C0 that
//! closes its energy budget, its default constants, its initial equilibrium and what it
//! refuses. [`ALL`] is the table `model.variant` is read from; a new variant is a new file
//! here, a line in [`ALL`] and a model card in `models/` (docs/guide.md, "A new G
//! variant"). Nothing outside `closure/` names a variant.

mod lrr_ip;
mod slm;
mod ssg_ip;
mod user_g;

pub use lrr_ip::lrr_ip_equilibrium;

use super::{C0Mode, Closure, M3};
use crate::config::ModelSpec;

/// What G is evaluated at, at one particle or member.
#[derive(Clone, Copy, Debug)]
pub struct GAt<'a> {
    /// The turbulence frequency `omega = eps / k`.
    pub omega: f64,
    /// `grad_u[i][j] = d<u_i>/dx_j`.
    pub grad_u: &'a M3,
    /// The C0 in use (SLM's G depends on it).
    pub c0: f64,
    /// `P / eps` at the point (a variant whose G reads the stress, [`GModel::reads_stress`]).
    pub p_over_eps: f64,
}

/// One G-tensor variant.
pub trait GModel: Send + Sync {
    /// The word of `model.variant`.
    fn name(&self) -> &'static str;
    /// One line: what the variant is (the configuration reference lists it).
    fn summary(&self) -> &'static str;
    /// `C1` when the card gives none.
    fn default_c1(&self) -> f64 {
        1.8
    }
    /// `C2` when the card gives none.
    fn default_c2(&self) -> f64 {
        0.6
    }
    /// `C0` when the card gives none.
    fn default_c0(&self) -> C0Mode;
    /// The G tensor.
    fn g(&self, c: &Closure, at: &GAt) -> M3;
    /// The C0 that closes the energy budget `dk/dt = P - eps` (`model.c0 = "consistent"`)
    /// for stresses `r` with mean-field `k`: `-(2/3)(1 + tr(G R)/eps)` in general.
    fn consistent_c0(&self, c: &Closure, r: &M3, k: f64, p_over_eps: f64) -> f64;
    /// The Reynolds stress of local equilibrium (`P = eps`) in a simple shear
    /// `dU/dy = dudy` with kinetic energy `k`: the particles' initial fluctuations.
    fn equilibrium_stress(&self, c: &Closure, k: f64, dudy: f64) -> M3;
    /// Whether G depends on the stress (through `P/eps`): then a frozen scene cannot
    /// freeze it and the stationary state is a fixed point, not one Lyapunov solve.
    fn reads_stress(&self) -> bool {
        false
    }
    /// Whether the variant takes `model.g` (and needs it).
    fn takes_g(&self) -> bool {
        false
    }
    /// What the variant refuses of a card: `(key, allowed)`.
    fn refuse(&self, _m: &ModelSpec) -> Option<(&'static str, String, &'static str)> {
        None
    }
    /// Why `c0-check` has nothing to check, if it has nothing.
    fn nothing_to_check(&self) -> Option<&'static str> {
        None
    }
    /// Where eq. 14's C0 turns negative, said when it does.
    fn negative_c0_hint(&self) -> &'static str {
        ""
    }
}

/// Every variant `model.variant` can name, besides `laminar` and `eddy-viscosity`.
pub static ALL: &[&dyn GModel] = &[&slm::Slm, &lrr_ip::LrrIp, &user_g::UserG, &ssg_ip::SsgIp];

/// The variant called `name`.
pub fn by_name(name: &str) -> Option<&'static dyn GModel> {
    ALL.iter().copied().find(|v| v.name() == name)
}

/// Isotropic stress `(2/3) k I`.
pub fn isotropic(k: f64) -> M3 {
    let d = 2.0 / 3.0 * k;
    [[d, 0.0, 0.0], [0.0, d, 0.0], [0.0, 0.0, d]]
}

/// `-(2/3)(1 + tr(G R)/eps)`: the C0 that makes the trace of the moment equations
/// `dk/dt = P - eps` for a G that does not depend on C0.
pub fn budget_c0(g: &M3, r: &M3, eps: f64) -> f64 {
    let tr: f64 = (0..3)
        .map(|i| (0..3).map(|j| g[i][j] * r[j][i]).sum::<f64>())
        .sum();
    -2.0 / 3.0 * (1.0 + tr / eps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_distinct_and_not_the_zero_noise_words() {
        let mut names: Vec<_> = ALL.iter().map(|v| v.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ALL.len());
        assert!(!names.contains(&"laminar") && !names.contains(&"eddy-viscosity"));
        for v in ALL {
            assert!(std::ptr::eq(
                by_name(v.name()).unwrap() as *const dyn GModel as *const u8,
                *v as *const dyn GModel as *const u8
            ));
        }
    }
}
