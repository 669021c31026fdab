//! SSG's return to isotropy with LRR-IP's rapid part: `G = -(1/2)(C1 + C1* P/eps) omega I
//! + C2 grad U`. Its moment equations are the Reynolds-stress model whose slow
//! pressure-strain is the linear part of Speziale, Sarkar & Gatski's (1991),
//! `-(C1 eps + C1* P) b` with SSG's `3.4 / 2 = 1.7` and `1.8 / 2 = 0.9` in this code's
//! `C1 omega (R - 2/3 k I)` form, and whose rapid part is IP's `C2 (P_ij - 2/3 P I)`.
//! The return to isotropy quickens where production exceeds dissipation. C0 closes the
//! budget as eq. 14 does with C1's production-dependent value:
//! `C0 = (2/3)(C1 + C1* P/eps - 1 + C2 P/eps)`. G reads the stress (through `P/eps`).

use super::lrr_ip::{lrr_ip_equilibrium, lrr_ip_g};
use super::{GAt, GModel};
use crate::closure::{C0Mode, Closure, M3};

/// SSG's `C1*` in this code's form (1.8 / 2).
pub const C1_STAR: f64 = 0.9;

pub struct SsgIp;

impl SsgIp {
    /// The return-to-isotropy coefficient at `P/eps`.
    fn c1(c: &Closure, p_over_eps: f64) -> f64 {
        c.c1 + C1_STAR * p_over_eps
    }
}

impl GModel for SsgIp {
    fn name(&self) -> &'static str {
        "ssg-ip"
    }
    fn summary(&self) -> &'static str {
        "SSG's return to isotropy (C1 + C1* P/eps, C1* = 0.9) with IP's rapid part C2"
    }
    fn default_c1(&self) -> f64 {
        1.7
    }
    fn default_c0(&self) -> C0Mode {
        C0Mode::Consistent
    }
    fn g(&self, c: &Closure, at: &GAt) -> M3 {
        lrr_ip_g(Self::c1(c, at.p_over_eps), c.c2, at)
    }
    fn consistent_c0(&self, c: &Closure, _r: &M3, _k: f64, p_over_eps: f64) -> f64 {
        2.0 / 3.0 * (Self::c1(c, p_over_eps) - 1.0 + c.c2 * p_over_eps)
    }
    fn equilibrium_stress(&self, c: &Closure, k: f64, dudy: f64) -> M3 {
        lrr_ip_equilibrium(Self::c1(c, 1.0), c.c2, k, dudy)
    }
    fn reads_stress(&self) -> bool {
        true
    }
    fn negative_c0_hint(&self) -> &'static str {
        "; SSG-IP needs P/eps >= -(C1 - 1)/(C1* + C2)"
    }
}
