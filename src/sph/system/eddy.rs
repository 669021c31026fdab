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
    pub(super) fn eddy_viscosity(&mut self) {
        let Some(tm) = self.wall_model.as_ref() else {
            return;
        };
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
}
