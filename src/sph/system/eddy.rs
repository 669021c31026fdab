//! The eddy-viscosity passes: the velocity gradient of eq. 7 ([`Pass::VelocityGradient`])
//! and the closure's `nu_T` at each fluid particle ([`Pass::EddyViscosity`], eq. 6).

use super::*;

impl<const D: usize> SphSystem<D> {
    /// Pass [`Pass::VelocityGradient`]: the corrected eq. 7 at each fluid particle, over
    /// its fluid neighbours and, under the paper's wall function, the boundary particles
    /// with their wall-function velocity.
    pub(super) fn velocity_gradient(&mut self, vel: &[[f64; D]], rho: &[f64]) {
        let Some(tm) = self.wall_model.as_ref() else {
            return;
        };
        let this = &*self;
        let m = self.p.mass;
        let grad: Vec<[[f64; D]; D]> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                if this.kind[a] != ParticleKind::Fluid {
                    return [[0.0; D]; D];
                }
                let around = Kept {
                    cells: &this.cells,
                    a,
                };
                corrected_gradient_at(rho, a, &vel[a], around, |b| {
                    match (this.kind[b], tm.wall_function) {
                        (ParticleKind::Fluid, _) => Some((m, vel[b])),
                        // The stress wall function takes near-wall nu_T from the log law.
                        (ParticleKind::Wall, WallFunction::Stress | WallFunction::Reflection) => {
                            None
                        }
                        (ParticleKind::Wall, WallFunction::Paper) => {
                            Some((m, this.paper_boundary(tm, a).0))
                        }
                    }
                })
            })
            .collect();
        self.fields.grad_u = grad;
    }

    /// Pass [`Pass::EddyViscosity`]: the closure's `nu_T` at each fluid particle from its
    /// gradient and wall distance; under the stress wall function, near-wall particles
    /// take the log-law gradient `u*/(kappa z)` instead.
    pub(super) fn eddy_viscosity(&mut self, pos: &[[f64; D]], vel: &[[f64; D]]) {
        let Some(tm) = self.wall_model.as_ref() else {
            return;
        };
        let slab = self
            .p
            .eddy_slab
            .map(|dy| self.mean_profile_gradient(pos, vel, dy));
        let this = &*self;
        let out: Vec<(f64, f64)> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                if this.kind[a] != ParticleKind::Fluid {
                    return (0.0, 0.0);
                }
                let (w, z) = this.fields.wall[a];
                if tm.wall_function == WallFunction::Stress && this.is_near_wall(a) {
                    // dU/dy seen from the lower wall is positive, from the upper negative.
                    let (us, sign) = (this.u_star(a), this.p.walls[w as usize].inward);
                    let g = tm.log_law_gradient(us, z);
                    let nu_t = this.closure.nu_t([[0.0, g, 0.0], [0.0; 3], [0.0; 3]], z);
                    return (nu_t, sign * us / (tm.law.kappa * z));
                }
                if let Some((lo, dy, g)) = slab.as_ref() {
                    // The mean profile's dU/dy, linear between the bin centres.
                    let dudy = SlabMean::interpolate(g, *dy, pos[a][1] - lo);
                    let nu_t = this.closure.nu_t([[0.0, dudy, 0.0], [0.0; 3], [0.0; 3]], z);
                    return (nu_t, dudy);
                }
                let g = &this.fields.grad_u[a];
                let g3 = std::array::from_fn(|i| {
                    std::array::from_fn(|j| if i < D && j < D { g[i][j] } else { 0.0 })
                });
                (this.closure.nu_t(g3, z), g[0][1])
            })
            .collect();
        for (i, (nt, g)) in out.into_iter().enumerate() {
            self.fields.nu_t[i] = nt;
            self.fields.dudy[i] = g;
        }
    }

    /// The mean profile across the channel: the fluid particles' mean `u_x` in bins `dy`
    /// high from the lower wall, and its gradient at the bin centres (central
    /// differences, one-sided at the two end bins): `(lower wall, dy, dU/dy per bin)`.
    fn mean_profile_gradient(
        &self,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        dy: f64,
    ) -> (f64, f64, Vec<f64>) {
        let (lo, hi) = self.wall_heights();
        let nb = (((hi - lo) / dy).round() as usize).max(2);
        let mut sum = vec![(0.0f64, 0usize); nb];
        for (x, u) in pos
            .iter()
            .zip(vel)
            .zip(&self.kind)
            .filter(|(_, k)| **k == ParticleKind::Fluid)
            .map(|(xu, _)| xu)
        {
            let b = (((x[1] - lo) / dy).floor().max(0.0) as usize).min(nb - 1);
            sum[b].0 += u[0];
            sum[b].1 += 1;
        }
        let u: Vec<f64> = sum.iter().map(|(s, c)| s / (*c).max(1) as f64).collect();
        let g = (0..nb)
            .map(|b| {
                let (l, r) = (b.saturating_sub(1), (b + 1).min(nb - 1));
                (u[r] - u[l]) / ((r - l) as f64 * dy)
            })
            .collect();
        (lo, dy, g)
    }
}
