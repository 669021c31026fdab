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
    /// What the variant refuses of the closure a card gives: `(key, value, allowed)`.
    fn refuse(&self, _c: &Closure) -> Option<(&'static str, String, &'static str)> {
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

/// `model.variant`: no model, the eddy-viscosity model (the zero-noise case) or one of
/// the Langevin G variants of [`ALL`].
#[derive(Clone, Copy)]
pub enum Variant {
    /// No turbulence model: molecular viscosity only, no noise.
    Laminar,
    /// Boussinesq eddy viscosity: the zero-noise limit.
    EddyViscosity,
    /// A Langevin closure with this G (SLM, LRR-IP, a user G, ...).
    Langevin(&'static dyn GModel),
}

impl Variant {
    /// The name as the TOML spells it.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Laminar => "laminar",
            Variant::EddyViscosity => "eddy-viscosity",
            Variant::Langevin(v) => v.name(),
        }
    }

    /// The variant a card names, if any does.
    pub fn from_name(name: &str) -> Option<Variant> {
        match name {
            "laminar" => Some(Variant::Laminar),
            "eddy-viscosity" => Some(Variant::EddyViscosity),
            _ => by_name(name).map(Variant::Langevin),
        }
    }

    /// Every name `model.variant` takes, quoted, comma-separated.
    pub fn allowed() -> String {
        std::iter::once("laminar")
            .chain(ALL.iter().map(|v| v.name()))
            .chain(std::iter::once("eddy-viscosity"))
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The G variant, when this is a Langevin closure.
    pub fn langevin(self) -> Option<&'static dyn GModel> {
        match self {
            Variant::Langevin(v) => Some(v),
            _ => None,
        }
    }

    pub fn is_langevin(self) -> bool {
        matches!(self, Variant::Langevin(_))
    }
}

impl PartialEq for Variant {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Variant {}

impl std::fmt::Debug for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{:?}", self.name())
    }
}

impl serde::Serialize for Variant {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Variant {
    /// One of the names, with an error that lists them all.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = <String as serde::Deserialize>::deserialize(d)?;
        Variant::from_name(&name).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown variant `{name}`, expected one of {}",
                Variant::allowed()
            ))
        })
    }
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
