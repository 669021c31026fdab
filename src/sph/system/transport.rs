//! The transport-velocity formulation (Adami, Hu & Adams 2013; `scene.transport_pressure`):
//! the background pressure's push that moves the particles (their positions' drift and the
//! continuity equation, under every scheme), and never enters their momentum.

use super::*;

impl<const D: usize> SphSystem<D> {
    /// `dx/dt` and `drho/dt` (continuity and density diffusion) with the velocity the
    /// particles move with: the transport velocity under `scene.transport_pressure`, else
    /// their own. Kick-drift-kick's drift, and the positions' part of every other
    /// scheme's drift.
    pub(super) fn moving_rates(
        &self,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        rho: &[f64],
        ox: &mut [f64],
        orho: &mut [f64],
    ) {
        let transported = self
            .p
            .transport
            .map(|(pt, tau)| self.transport_velocity(pos, vel, pt, tau));
        let vel = transported.as_deref().unwrap_or(vel);
        as_vectors_mut::<D>(ox).copy_from_slice(vel);
        // With the slab's mean pressure no force reads the density: it stays rho_0.
        let frozen = self.mean_pressure();
        let (cells, kernel) = (&self.cells, &self.p.kernel);
        if cells.has_pairs() {
            self.density_pass(orho, vel, rho, frozen, |a| Kept { cells, a });
        } else {
            let around = |a| Search {
                cells,
                p: &pos[a],
                kernel,
            };
            self.density_pass(orho, vel, rho, frozen, around);
        }
    }

    /// The transport velocity of every particle, `u + tau a_t` with `a_t = -(2 p_t /
    /// rho_0^2) m sum_b grad W_ab` over every neighbour (fluid and wall) of a fluid
    /// particle: the background pressure's push towards a uniform arrangement (zero on
    /// the lattice), which moves the particles without entering their momentum.
    pub(super) fn transport_velocity(
        &self,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        pt: f64,
        tau: f64,
    ) -> Vec<[f64; D]> {
        let rho0 = self.p.eos.rho0;
        let c = -2.0 * pt / (rho0 * rho0) * self.p.mass * tau;
        let (cells, kernel) = (&self.cells, &self.p.kernel);
        (0..self.n())
            .into_par_iter()
            .with_min_len(self.grain)
            .map(|a| {
                let mut v = vel[a];
                if self.kind[a] != ParticleKind::Fluid {
                    return v;
                }
                let mut push = [0.0; D];
                let mut add = |b: usize, r: [f64; D], f: f64| {
                    if b != a {
                        for i in 0..D {
                            push[i] += f * r[i];
                        }
                    }
                };
                if cells.has_pairs() {
                    Kept { cells, a }.each(|b, r, _, f| add(b, r, f));
                } else {
                    Search {
                        cells,
                        p: &pos[a],
                        kernel,
                    }
                    .each(|b, r, _, f| add(b, r, f));
                }
                for i in 0..D {
                    v[i] += c * push[i];
                }
                v
            })
            .collect()
    }
}
