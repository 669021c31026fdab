//! LRR-IP through the G tensor (eq. 12): `G = -(1/2) C1 omega I + C2 grad U`, with the
//! consistent `C0 = (2/3)(C1 - 1 + C2 P/eps)` of eq. 14 (Pope 1994). Its moment equations
//! are the LRR-IP Reynolds-stress model (eq. 13).

use super::{GAt, GModel};
use crate::closure::{C0Mode, Closure, M3};

pub struct LrrIp;

/// `-(1/2) C1 omega I + C2 grad U`.
pub fn lrr_ip_g(c1: f64, c2: f64, at: &GAt) -> M3 {
    let mut g = [[0.0; 3]; 3];
    for (i, row) in g.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = c2 * at.grad_u[i][j];
        }
        row[i] -= 0.5 * c1 * at.omega;
    }
    g
}

/// The Reynolds stress of LRR-IP's local equilibrium (`P = eps`) in a simple shear
/// `dU/dy = dudy` with energy `k` (docs/theory.md): with `r = (1 - C2)/C1`,
/// `<v'v'> = <w'w'> = (2/3)(1 - r) k`, `<u'u'> = (2/3 + 4/3 r) k`,
/// `<u'v'> = -sign(dudy) sqrt(r <v'v'> k)`.
pub fn lrr_ip_equilibrium(c1: f64, c2: f64, k: f64, dudy: f64) -> M3 {
    let r = (1.0 - c2) / c1;
    let vv = 2.0 / 3.0 * (1.0 - r) * k;
    let uu = (2.0 / 3.0 + 4.0 / 3.0 * r) * k;
    let uv = -dudy.signum() * (r * vv * k).sqrt();
    [[uu, uv, 0.0], [uv, vv, 0.0], [0.0, 0.0, vv]]
}

impl GModel for LrrIp {
    fn name(&self) -> &'static str {
        "lrr-ip"
    }
    fn summary(&self) -> &'static str {
        "LRR-IP through C1, C2 (eq. 12) with eq. 14's consistent C0"
    }
    fn default_c0(&self) -> C0Mode {
        C0Mode::Consistent
    }
    fn g(&self, c: &Closure, at: &GAt) -> M3 {
        lrr_ip_g(c.c1, c.c2, at)
    }
    fn consistent_c0(&self, c: &Closure, _r: &M3, _k: f64, p_over_eps: f64) -> f64 {
        2.0 / 3.0 * (c.c1 - 1.0 + c.c2 * p_over_eps)
    }
    fn equilibrium_stress(&self, c: &Closure, k: f64, dudy: f64) -> M3 {
        lrr_ip_equilibrium(c.c1, c.c2, k, dudy)
    }
    fn negative_c0_hint(&self) -> &'static str {
        "; LRR-IP needs P/eps >= -(C1 - 1)/C2"
    }
}
