//! The shear-stress budget of a GLM channel's mean profile per bin: the viscous, turbulent,
//! wall and mean-operator stresses against the force balance `u*^2 (1 - y/e)`.

use super::profile::{self, MemberProfile};
use super::statistics::across;
use crate::run::channel::profiles::Bins;

/// The shear-stress budget of the members' mean profile, per bin: the viscous stress
/// `nu dU/dy`, the wall's share and the mean operator's ([`force_stress`] of the
/// wall particles' force and of the Langevin drift's net momentum), and the total with
/// the turbulent `-<u'v'>`.
pub struct Budget {
    pub(super) viscous: Vec<f64>,
    pub(super) wall: Vec<f64>,
    pub(super) mean_operator: Vec<f64>,
    pub(super) total: Vec<f64>,
}

impl Budget {
    /// The parts' `/profiles/shear_stress/` names, in the order of [`Budget::parts`] (the
    /// turbulent one is a profile of its own).
    pub const NAMES: [&'static str; 4] = ["viscous", "wall", "mean_operator", "total"];

    pub fn parts(&self) -> [&Vec<f64>; 4] {
        [&self.viscous, &self.wall, &self.mean_operator, &self.total]
    }
}

pub(super) fn shear_budget(members: &[&MemberProfile], bins: &Bins, nu: f64) -> Budget {
    let (u, _) = across(members, bins.count, |p, b| p.u[b]);
    let (uv, _) = across(members, bins.count, |p, b| -p.stress[b][0][1]);
    let (fw, _) = across(members, bins.count, |p, b| p.wall_accel[b]);
    let viscous: Vec<f64> = profile::gradient(&u, bins.width)
        .iter()
        .map(|g| nu * g)
        .collect();
    let (fl, _) = across(members, bins.count, |p, b| p.drift_accel[b]);
    let wall = force_stress(&fw, bins.width);
    let mean_operator = force_stress(&fl, bins.width);
    let total = (0..bins.count)
        .map(|b| viscous[b] + uv[b] + wall[b] + mean_operator[b])
        .collect();
    Budget {
        viscous,
        wall,
        mean_operator,
        total,
    }
}

/// The shear stress a streamwise force per unit mass `f` (`accel`, constant over each of
/// the bins of `width` that tile `0..2e`) takes out of the fluid, at each bin centre:
/// `int_e^y f dy'`. The steady mean momentum balance `0 = F + d tau/dy + f`, integrated
/// from the centreline (where the stress `tau` vanishes), gives
/// `tau + int_e^y f = u*^2 (1 - y/e)` with `u*^2 = F e`: the term that closes the budget
/// where the wall acts inside the fluid (its particles' pair forces, `f_w`) or the mean
/// operator leaves momentum (`f_L`); zero where there is no such force.
pub fn force_stress(accel: &[f64], width: f64) -> Vec<f64> {
    let nb = accel.len();
    let e = 0.5 * nb as f64;
    (0..nb)
        .map(|b| {
            let y = b as f64 + 0.5;
            let (lo, hi, sign) = if y < e { (y, e, -1.0) } else { (e, y, 1.0) };
            let covered: f64 = accel
                .iter()
                .enumerate()
                .map(|(k, f)| {
                    let overlap = (hi.min(k as f64 + 1.0) - lo.max(k as f64)).max(0.0);
                    f * overlap
                })
                .sum();
            sign * covered * width
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drag `c` in the two bins next to each wall (of 8, width 0.5): the stress it
    /// takes is `int_e^y c dy'`, zero beyond its reach, `-1.5 c w` and `-0.5 c w` at the
    /// lower centres (sign reversed at the upper ones); a force in the centre bins counts
    /// from the centreline out.
    #[test]
    fn the_stress_of_a_force_is_its_integral_from_the_centreline() {
        let (c, w) = (-2.0, 0.5);
        let f = [c, c, 0.0, 0.0, 0.0, 0.0, c, c];
        let s = force_stress(&f, w);
        let want = [
            -1.5 * c * w,
            -0.5 * c * w,
            0.0,
            0.0,
            0.0,
            0.0,
            0.5 * c * w,
            1.5 * c * w,
        ];
        for (a, b) in s.iter().zip(&want) {
            assert!((a - b).abs() < 1e-15, "{s:?}");
        }
        let s = force_stress(&[0.0, 0.0, 1.0, 1.0, 0.0, 0.0], 1.0);
        assert_eq!(s, vec![-1.0, -1.0, -0.5, 0.5, 1.0, 1.0]);
    }
}
