//! The GLM's means coupled across members ([`Pass::MeanFields`] with `model.mean =
//! "slab"` or `"ensemble-kernel"`): the slab profile the runner sets, and every member's
//! particles in one cell list.

use super::*;

impl<const D: usize> SphSystem<D> {
    /// Pass [`Pass::MeanFields`] with the slab profile the runner set: `<u>`, `d<u>/dy`
    /// and the stress at each particle's height; `<p>` is still the kernel mean (a slab
    /// pressure has no gradient along x and would leave the particles without the
    /// SPH pressure that keeps them apart).
    pub(super) fn slab_means(&mut self, pos: &[[f64; D]], rho: &[f64]) {
        assert!(
            self.slab.is_some(),
            "the runner sets the slab mean before a step"
        );
        if self.slab_pressure() {
            // No pressure between particles: the mean pressure acts in `drift`.
            self.fields.p.iter_mut().for_each(|p| *p = 0.0);
        } else {
            let this = &*self;
            let pressure: Vec<f64> = (0..self.n())
                .into_par_iter()
                .with_min_len(this.grain)
                .map(|a| match this.kind[a] {
                    ParticleKind::Fluid => this.kernel_pressure(rho, a),
                    ParticleKind::Wall => this.fields.p[a],
                })
                .collect();
            self.fields.p = pressure;
        }
        self.slab_fields(pos);
    }

    /// Whether the pressure force is the slab's mean pressure (`model.pressure = "slab"`).
    pub(super) fn slab_pressure(&self) -> bool {
        self.closure.langevin().map(|l| l.pressure) == Some(crate::choice::PressureKind::Slab)
    }

    /// Pass [`Pass::MeanFields`] with the ensemble kernel: `<p>` the member's own kernel
    /// mean, `<u>`, `grad <u>` and the stress from the least-squares fit over every
    /// member's neighbours ([`EnsembleCloud::fit`]) at the stage being evaluated.
    pub(super) fn ensemble_means(
        &mut self,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        rho: &[f64],
        w: &[f64],
    ) {
        let cloud = self
            .cloud
            .clone()
            .expect("the runner sets the ensemble cloud before a step");
        let this = &*self;
        let fluid = |b: usize| this.kind[b] == ParticleKind::Fluid;
        let out: Vec<Result<(f64, crate::sph::langevin::LocalFit), String>> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                let empty = crate::sph::langevin::LocalFit::zero();
                if !fluid(a) {
                    return Ok((this.fields.p[a], empty));
                }
                let p = this.kernel_pressure(rho, a);
                let mut u_ref = this.velocity3(vel, w, a);
                if D == 2 {
                    u_ref[2] = 0.0;
                }
                cloud
                    .fit(&this.p.kernel, &pos[a], &u_ref)
                    .map(|f| (p, f))
                    .ok_or_else(|| {
                        format!(
                            "fluid particle {a} at {:?}: the ensemble kernel's neighbours do not determine the local fit",
                            pos[a]
                        )
                    })
            })
            .collect();
        for (a, r) in out.into_iter().enumerate() {
            match r {
                Ok((p, f)) => {
                    if self.kind[a] == ParticleKind::Fluid {
                        self.fields.p[a] = p;
                    }
                    self.fields.mean_u[a] = f.mean;
                    self.fields.grad_mean_u[a] = f.grad;
                    self.fields.stress[a] = f.stress;
                }
                Err(e) => {
                    self.pending.get_or_insert(e);
                }
            }
        }
    }

    /// Every member's fluid particles, for [`Self::cloud`]: positions, three-component
    /// velocities and volumes of each member state in `members`, in order.
    pub fn ensemble_cloud(&self, members: &[&[f64]]) -> EnsembleCloud<D> {
        let mut cells = CellList::new(self.p.kernel.support(), self.p.lo, self.p.period);
        let (mut pos, mut vel, mut volume) = (Vec::new(), Vec::new(), Vec::new());
        for y in members {
            let (x, u, rho) = self.unpack(y);
            let w = self.w_prime(y);
            for i in 0..self.n() {
                if self.kind[i] == ParticleKind::Fluid {
                    pos.push(x[i]);
                    vel.push(self.velocity3(u, w, i));
                    volume.push(self.p.mass / rho[i]);
                }
            }
        }
        cells.build(&pos);
        EnsembleCloud { cells, vel, volume }
    }

    /// The slab mean's `<u>`, `d<u>/dy` and stress at each fluid particle's height (what
    /// the O step also refreshes, the runner having set this step's profile).
    pub(super) fn slab_fields(&mut self, pos: &[[f64; D]]) {
        let Some(slab) = self.slab.as_ref() else {
            return;
        };
        for a in 0..self.kind.len() {
            if self.kind[a] == ParticleKind::Fluid {
                let (u, dudy, r) = slab.at(pos[a][1]);
                self.fields.mean_u[a] = [u, 0.0, 0.0];
                self.fields.grad_mean_u[a] = [[0.0, dudy, 0.0], [0.0; 3], [0.0; 3]];
                self.fields.stress[a] = r;
            }
        }
    }
}
