//! The GLM's kernel means ([`Pass::MeanFields`] with `model.mean = "kernel"`, eq. 16, and
//! [`Pass::WallMeans`]): `<u>`, `<p>`, `grad <u>` (eq. 7) and the Reynolds stress at each
//! fluid particle over its own neighbours.

use super::*;
use crate::sph::langevin::LocalFitSum;

impl<const D: usize> SphSystem<D> {
    /// Pass [`Pass::MeanFields`] with the kernel mean (eq. 16, Shepard-normalised over the
    /// fluid neighbours including the particle itself): `<u>` and `<p>`, then the
    /// corrected eq. 7 of `<u>` and the kernel mean of `(u_b - <u>_b)(u_b - <u>_b)^T`.
    /// The particle's own weight in its mean ([`Self::kernel_own_weight`]: `W(0)` against
    /// the sum, 0.246 with Wendland C2 at `h = 1.5 dx` in 2-D, 0.33 in the first row,
    /// whose sum has no wall particles) damps its fluctuation about that mean by that
    /// fraction.
    pub(super) fn kernel_means(&mut self, vel: &[[f64; D]], rho: &[f64], w: &[f64]) {
        if self.closure.langevin().is_some_and(|l| l.leave_one_out) {
            return self.kernel_fits(vel, rho, w);
        }
        let this = &*self;
        let first: Vec<([f64; 3], f64)> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| match this.kind[a] {
                ParticleKind::Fluid => this.kernel_mean_at(vel, rho, a, false),
                ParticleKind::Wall => ([0.0; 3], this.fields.p[a]),
            })
            .collect();
        for (a, &(u, p)) in first.iter().enumerate() {
            if self.kind[a] == ParticleKind::Fluid {
                self.fields.p[a] = p;
            }
            self.fields.mean_u[a] = u;
        }
        // With the paper's boundary particles the means change near the walls first.
        if !self.passes.contains(&Pass::WallMeans) {
            self.kernel_closures(vel, rho, w, false);
        }
    }

    /// Pass [`Pass::WallMeans`]: the kernel mean `<u>` of each fluid particle whose
    /// support reaches a wall taken again with the boundary particles in it, each
    /// carrying the paper's wall-function velocity (eq. 8) for that particle's `u*` (from
    /// the fluid's own mean, [`Pass::WallFriction`]); then `grad <u>` (with the boundary
    /// particles among the neighbours) and the stress about the new means, which
    /// [`Pass::MeanFields`] left to this pass. The stress sums the fluid only: the
    /// boundary particles carry no fluctuation.
    pub(super) fn wall_means(&mut self, vel: &[[f64; D]], rho: &[f64], w: &[f64]) {
        let this = &*self;
        let near: Vec<Option<[f64; 3]>> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                (this.kind[a] == ParticleKind::Fluid && this.is_near_wall(a))
                    .then(|| this.kernel_mean_at(vel, rho, a, true).0)
            })
            .collect();
        for (a, u) in near.into_iter().enumerate() {
            if let Some(u) = u {
                self.fields.mean_u[a] = u;
            }
        }
        self.kernel_closures(vel, rho, w, true);
    }

    /// `grad <u>` and the stress of every fluid particle from the means in
    /// `fields.mean_u` ([`Self::kernel_closure_at`]).
    pub(super) fn kernel_closures(
        &mut self,
        vel: &[[f64; D]],
        rho: &[f64],
        w: &[f64],
        walls: bool,
    ) {
        let this = &*self;
        let mean = &self.fields.mean_u;
        let out: Vec<(M3, M3)> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| match this.kind[a] {
                ParticleKind::Fluid => this.kernel_closure_at(vel, rho, w, a, mean, walls),
                ParticleKind::Wall => ([[0.0; 3]; 3], [[0.0; 3]; 3]),
            })
            .collect();
        for (a, (g, r)) in out.into_iter().enumerate() {
            self.fields.grad_mean_u[a] = g;
            self.fields.stress[a] = r;
        }
    }

    /// Eq. 16 at fluid particle `a`: `<u>_a` (in-plane; `<w> = 0` in 2-D) and `<p>_a` over
    /// its fluid neighbours, and with `walls` its boundary particles in `<u>` with the
    /// paper's wall-function velocity.
    pub(super) fn kernel_mean_at(
        &self,
        vel: &[[f64; D]],
        rho: &[f64],
        a: usize,
        walls: bool,
    ) -> ([f64; 3], f64) {
        let m = self.p.mass;
        let wall_u = self
            .boundary_velocity(a, walls)
            .map(|uw| std::array::from_fn(|c| if c < D { uw[c] } else { 0.0 }));
        // `<u>` over the fluid (and the boundary particles when they are in it), `<p>`
        // over the fluid.
        let (mut u, mut p) = (KernelSum::<3>::default(), KernelSum::<1>::default());
        self.cells.kept_weighted_pairs_of(a, |b, _, _, wab| {
            let wt = m / rho[b] * wab;
            match (self.kind[b], wall_u) {
                (ParticleKind::Fluid, _) => {
                    u.add(wt, &self.velocity3(vel, &[], b));
                    p.add(wt, &[self.fields.p[b]]);
                }
                (ParticleKind::Wall, Some(uw)) => u.add(wt, &uw),
                (ParticleKind::Wall, None) => {}
            }
        });
        (u.shepard(), p.shepard()[0])
    }

    /// Each fluid particle's own weight in its kernel mean (eq. 16, Shepard-normalised as
    /// [`Self::kernel_mean_at`] normalises it, the paper's boundary particles counted when
    /// the run has them): `(m/rho_a) W(0)` over the sum of `(m/rho_b) W(r_ab)`. NaN for a
    /// wall particle. The mean `<u>_a` leans by this fraction towards the particle's own
    /// velocity, so G relaxes only `1 - w` of its deviation.
    pub fn kernel_own_weight(&mut self, y: &[f64]) -> Vec<f64> {
        let (pos, _, rho) = self.unpack(y);
        if !self.cells.is_built_at(pos) {
            self.cells.build(pos);
        }
        let walls = self.boundary_velocity_possible();
        let m = self.p.mass;
        (0..self.n())
            .map(|a| {
                if self.kind[a] != ParticleKind::Fluid {
                    return f64::NAN;
                }
                let mut sum = KernelSum::<0>::default();
                self.cells.for_each_neighbour_of(a, pos, |b, _, r2| {
                    if self.kind[b] == ParticleKind::Fluid || walls {
                        sum.add(m / rho[b] * self.p.kernel.w(r2.sqrt()), &[]);
                    }
                });
                m / rho[a] * self.p.kernel.w(0.0) / sum.weight
            })
            .collect()
    }

    /// At fluid particle `a`, from the neighbours' means `mean`: the corrected eq. 7 of
    /// `<u>` (with `walls`, the boundary particles among the neighbours with their
    /// wall-function velocity) and the kernel mean of `(u_b - <u>_b)(u_b - <u>_b)^T` over
    /// the fluid.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn kernel_closure_at(
        &self,
        vel: &[[f64; D]],
        rho: &[f64],
        w: &[f64],
        a: usize,
        mean: &[[f64; 3]],
        walls: bool,
    ) -> (M3, M3) {
        let m = self.p.mass;
        let wall_u = self.boundary_velocity(a, walls);
        let mean_d = |b: usize| -> [f64; D] { std::array::from_fn(|c| mean[b][c]) };
        let mean_a = mean_d(a);
        // One gather: eq. 7 of `<u>` and the stress sum, each in the neighbours' order.
        let mut grad = GradientSum::<D, D>::default();
        let mut stress = KernelOuterSum::default();
        self.cells.kept_weighted_pairs_of(a, |b, rab, fab, wab| {
            let fluid = self.kind[b] == ParticleKind::Fluid;
            if b != a {
                let u_b = match (fluid, wall_u) {
                    (true, _) => Some(mean_d(b)),
                    (false, uw) => uw,
                };
                if let Some(u_b) = u_b {
                    grad.add_pair(rho[a], &mean_a, m, &u_b, &rab, fab);
                }
            }
            if !fluid {
                return;
            }
            let ub = self.velocity3(vel, w, b);
            let f: [f64; 3] = std::array::from_fn(|c| ub[c] - mean[b][c]);
            stress.add(m / rho[b] * wab, &f);
        });
        let g = grad.corrected();
        let mut g3 = [[0.0; 3]; 3];
        for i in 0..D {
            for j in 0..D {
                g3[i][j] = g[i][j];
            }
        }
        (g3, stress.shepard())
    }

    /// Pass [`Pass::MeanFields`] with `model.leave_one_out`: `<p>` the kernel mean of
    /// eq. 16 (the SPH pressure force's, as without it); `<u>` and `grad <u>` from the
    /// linear fit over each particle's neighbours without itself
    /// ([`Self::kernel_fit_at`]); then the stress, the kernel mean over the neighbours
    /// without the particle of `(u_b - <u>_b)(u_b - <u>_b)^T` about their own fitted
    /// means. A particle whose neighbours do not determine its fit stops the run (at its
    /// next `prepare`).
    fn kernel_fits(&mut self, vel: &[[f64; D]], rho: &[f64], w: &[f64]) {
        let this = &*self;
        let out: Vec<Option<(f64, [f64; 3], M3)>> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| match this.kind[a] {
                ParticleKind::Fluid => this
                    .kernel_fit_at(vel, rho, w, a)
                    .map(|(u, g)| (this.kernel_pressure(rho, a), u, g)),
                ParticleKind::Wall => Some((this.fields.p[a], [0.0; 3], [[0.0; 3]; 3])),
            })
            .collect();
        for (a, r) in out.into_iter().enumerate() {
            let Some((p, u, g)) = r else {
                self.pending.get_or_insert(format!(
                    "fluid particle {a}: its neighbours (without itself) do not determine the leave-one-out fit"
                ));
                continue;
            };
            if self.kind[a] == ParticleKind::Fluid {
                self.fields.p[a] = p;
            }
            self.fields.mean_u[a] = u;
            self.fields.grad_mean_u[a] = g;
        }
        let this = &*self;
        let m = self.p.mass;
        let stress: Vec<M3> = (0..self.n())
            .into_par_iter()
            .with_min_len(this.grain)
            .map(|a| {
                let mut s = KernelOuterSum::default();
                if this.kind[a] == ParticleKind::Fluid {
                    this.cells.kept_weighted_pairs_of(a, |b, _, _, wab| {
                        if b != a && this.kind[b] == ParticleKind::Fluid {
                            let ub = this.velocity3(vel, w, b);
                            let mb = &this.fields.mean_u[b];
                            let f: [f64; 3] = std::array::from_fn(|c| ub[c] - mb[c]);
                            s.add(m / rho[b] * wab, &f);
                        }
                    });
                    return s.shepard();
                }
                [[0.0; 3]; 3]
            })
            .collect();
        self.fields.stress = stress;
    }

    /// `model.leave_one_out` at fluid particle `a`: `<u>_a` and `grad <u>_a` from the
    /// kernel-weighted (`m/rho_b W_ab`) linear fit of the velocity over its fluid
    /// neighbours without itself ([`LocalFitSum::fit_mean`], about its own velocity;
    /// `w'` about zero in 2-D): no own weight, and a linear profile is reproduced where the
    /// support is one-sided (the first row, whose eq. 16 centroid sits 0.36 dx into the
    /// fluid).
    pub(super) fn kernel_fit_at(
        &self,
        vel: &[[f64; D]],
        rho: &[f64],
        w: &[f64],
        a: usize,
    ) -> Option<([f64; 3], M3)> {
        let m = self.p.mass;
        let mut u_ref = self.velocity3(vel, w, a);
        if D == 2 {
            u_ref[2] = 0.0;
        }
        let mut sum = LocalFitSum::<D>::default();
        self.cells.kept_weighted_pairs_of(a, |b, rab, _, wab| {
            if b == a || self.kind[b] != ParticleKind::Fluid {
                return;
            }
            let ub = self.velocity3(vel, w, b);
            let du: [f64; 3] = std::array::from_fn(|c| ub[c] - u_ref[c]);
            sum.add(m / rho[b] * wab, &rab.map(|x| -x), &du);
        });
        sum.fit_mean(&u_ref)
    }

    /// `<p>_a`, the Shepard-normalised kernel mean (eq. 16) of the pressure over fluid
    /// particle `a`'s fluid neighbours: what the GLM's pressure force is built on.
    pub(super) fn kernel_pressure(&self, rho: &[f64], a: usize) -> f64 {
        let mut p = KernelSum::<1>::default();
        self.cells.kept_weighted_pairs_of(a, |b, _, _, wab| {
            if self.kind[b] == ParticleKind::Fluid {
                p.add(self.p.mass / rho[b] * wab, &[self.fields.p[b]]);
            }
        });
        p.shepard()[0]
    }
}
