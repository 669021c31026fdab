//! Pass [`Pass::PairForces`] and the continuity equation: each fluid particle's rates
//! from its pairs (eqs. 1-5: the pressure force, the viscous term with `nu + nu_T`, the wall
//! pairs, the body force; eq. 3 with the delta-SPH diffusion), and the pair flux across planes.

use super::*;

impl<const D: usize> SphSystem<D> {
    /// Pass [`Pass::PairForces`] at `y` on the field store as the field passes left it:
    /// the rates of every state component (the mean pressure's included).
    pub fn pair_rates(&mut self, y: &[f64], a: &mut [f64]) {
        let n = self.n();
        let (pos, vel, rho) = self.unpack(y);
        let (ax, rest) = a.split_at_mut(n * D);
        let (au, arho) = rest.split_at_mut(n * D);
        // w' changes only in the O step.
        let (arho, aw) = arho.split_at_mut(n);
        aw.iter_mut().for_each(|v| *v = 0.0);
        // dx/dt = u for fluid; walls are fixed.
        ax.copy_from_slice(&y[n * D..2 * n * D]);
        let mut recorder = self.cells.recorder();
        let this = &*self;
        as_vectors_mut::<D>(ax)
            .par_iter_mut()
            .zip(&this.kind)
            .with_min_len(this.grain)
            .filter(|(_, k)| **k == ParticleKind::Wall)
            .for_each(|(v, _)| *v = [0.0; D]);
        let (cells, kernel, state) = (&this.cells, &this.p.kernel, (pos, vel, rho));
        match recorder.as_mut() {
            Some(rec) => this.recording_pair_pass(au, arho, state, rec),
            None if cells.has_pairs() => this.pair_pass(au, arho, state, |a| Kept { cells, a }),
            None => this.pair_pass(au, arho, state, |a| Search {
                cells,
                p: &pos[a],
                kernel,
            }),
        }
        if let Some(rec) = recorder {
            self.cells.recorded(rec);
        }
        if self.mean_pressure() {
            // The particles are samples of the flow's PDF, not fluid volumes: their SPH
            // density would only wander (continuity of random velocities), and no force
            // reads it; each keeps rho_0, and the mean pressure (slab or cloud) acts instead.
            let cloud = self.closure.langevin().map(|l| l.pressure)
                == Some(crate::choice::PressureKind::Cloud);
            let slab = match cloud {
                true => {
                    assert_eq!(
                        self.mean_accel.len(),
                        self.n(),
                        "the runner sets the cloud's pressure"
                    );
                    None
                }
                false => Some(self.slab.as_ref().expect("the runner sets the slab mean")),
            };
            for (i, acc) in as_vectors_mut::<D>(au).iter_mut().enumerate() {
                if self.kind[i] != ParticleKind::Fluid {
                    continue;
                }
                match slab {
                    Some(slab) => acc[1] += slab.accel_at(pos[i][1]),
                    None => {
                        for (a, b) in acc.iter_mut().zip(&self.mean_accel[i]) {
                            *a += b;
                        }
                    }
                }
                arho[i] = 0.0;
            }
        }
    }

    /// Rates of change `(du/dt, drho/dt)` of fluid particle `a`. `TURB` says whether the
    /// system has an eddy-viscosity model: monomorphised, so that the laminar pair loop
    /// carries none of its branches.
    #[inline]
    pub(super) fn rates<const TURB: bool>(
        &self,
        a: usize,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        rho: &[f64],
        around: impl Around<D>,
    ) -> ([f64; D], f64) {
        let p = &self.p;
        let ra = rho[a];
        let pa2 = self.fields.p[a] / (ra * ra);
        let turb = if TURB { self.wall_model.as_ref() } else { None };
        let nu_a = if TURB { self.total_nu(a) } else { p.nu };
        let mut acc = p.body_force;
        let mut drho = 0.0;
        around.each(|b, r, r2, f| {
            if b == a {
                return;
            }
            let (pair, u_cont, u_visc) = self.pair_with(a, b, pa2, nu_a, (pos, vel, rho), turb, &r);
            drho += self.density_pair(ra, pair.rb, &u_cont, &r, f);
            self.pair_acceleration(&mut acc, &pair, &u_visc, &r, r2, f);
        });
        (acc, drho)
    }

    /// [`Self::rates`] of particle `a` (zero for a wall particle).
    #[inline]
    pub(super) fn particle_rates(
        &self,
        turbulent: bool,
        a: usize,
        pos: &[[f64; D]],
        vel: &[[f64; D]],
        rho: &[f64],
        around: impl Around<D>,
    ) -> ([f64; D], f64) {
        match (self.kind[a], turbulent) {
            (ParticleKind::Wall, _) => ([0.0; D], 0.0),
            (_, true) => self.rates::<true>(a, pos, vel, rho, around),
            (_, false) => self.rates::<false>(a, pos, vel, rho, around),
        }
    }

    /// The pair pass over every particle with the pairs `around(a)` visits (kept or
    /// searched): `au`, `arho` get each particle's [`Self::rates`].
    pub(super) fn pair_pass<A: Around<D>>(
        &self,
        au: &mut [f64],
        arho: &mut [f64],
        (pos, vel, rho): (&[[f64; D]], &[[f64; D]], &[f64]),
        around: impl Fn(usize) -> A + Sync,
    ) {
        let turbulent = self.wall_model.is_some();
        as_vectors_mut::<D>(au)
            .par_iter_mut()
            .zip(arho.par_iter_mut())
            .with_min_len(self.grain)
            .enumerate()
            .for_each(|(i, (acc, dr))| {
                (*acc, *dr) = self.particle_rates(turbulent, i, pos, vel, rho, around(i))
            });
    }

    /// The viscous operator's streamwise acceleration at each fluid particle (NaN for a
    /// wall particle) when the particles at the positions and densities of `y` carry the
    /// velocity `(u_exact(y_i), 0, ..)`: eq. 2/5 or Morris's term with each particle's
    /// `nu + nu_T` from the field passes on that state, and the wall treatment's pairs; no
    /// pressure, no body force. For a steady profile `U` whose stress balances the body
    /// force `F`, the exact value is `-F` everywhere: the operator's error on the
    /// particles' arrangement (issue 20). The system's fields are then those of the
    /// substituted state: run [`Self::field_passes`] on `y` again before stepping on.
    pub fn viscous_acceleration_of(&mut self, y: &[f64], u_exact: impl Fn(f64) -> f64) -> Vec<f64> {
        let n = self.n();
        let mut ye = y.to_vec();
        for i in 0..n {
            for c in 0..D {
                ye[n * D + i * D + c] = match (self.kind[i], c) {
                    (ParticleKind::Fluid, 0) => u_exact(y[i * D + 1]),
                    _ => 0.0,
                };
            }
        }
        self.field_passes(&ye);
        self.fields.p.iter_mut().for_each(|p| *p = 0.0);
        let (pos, vel, rho) = self.unpack(&ye);
        let turbulent = self.wall_model.is_some();
        let (cells, kernel) = (&self.cells, &self.p.kernel);
        (0..n)
            .into_par_iter()
            .with_min_len(self.grain)
            .map(|a| {
                if self.kind[a] != ParticleKind::Fluid {
                    return f64::NAN;
                }
                let acc = if cells.has_pairs() {
                    self.particle_rates(turbulent, a, pos, vel, rho, Kept { cells, a })
                        .0
                } else {
                    let around = Search {
                        cells,
                        p: &pos[a],
                        kernel,
                    };
                    self.particle_rates(turbulent, a, pos, vel, rho, around).0
                };
                acc[0] - self.p.body_force[0]
            })
            .collect()
    }

    /// [`Self::pair_pass`] as the first pass after a build that keeps pairs at its first
    /// pass ([`KeepAt::FirstPass`]): it records them as it searches, chunk by chunk.
    pub(super) fn recording_pair_pass(
        &self,
        au: &mut [f64],
        arho: &mut [f64],
        (pos, vel, rho): (&[[f64; D]], &[[f64; D]], &[f64]),
        rec: &mut PairRecorder,
    ) {
        let turbulent = self.wall_model.is_some();
        let (cells, kernel) = (&self.cells, &self.p.kernel);
        as_vectors_mut::<D>(au)
            .par_chunks_mut(CHUNK)
            .zip(arho.par_chunks_mut(CHUNK))
            .zip(rec.chunks_mut().par_iter_mut())
            .with_min_len(self.grain.div_ceil(CHUNK))
            .enumerate()
            .for_each(|(c, ((acc, dr), chunk))| {
                for j in 0..acc.len() {
                    let a = c * CHUNK + j;
                    if self.kind[a] == ParticleKind::Wall {
                        chunk.skip();
                        (acc[j], dr[j]) = ([0.0; D], 0.0);
                        continue;
                    }
                    let around = Recording {
                        chunk: &mut *chunk,
                        cells,
                        a,
                        kernel,
                    };
                    (acc[j], dr[j]) = self.particle_rates(turbulent, a, pos, vel, rho, around);
                }
            });
    }

    /// `drho/dt` of every fluid particle ([`Self::density_rate`], zero with `frozen`
    /// densities and for wall particles) with the pairs `around(a)` visits.
    pub(super) fn density_pass<A: Around<D>>(
        &self,
        orho: &mut [f64],
        vel: &[[f64; D]],
        rho: &[f64],
        frozen: bool,
        around: impl Fn(usize) -> A + Sync,
    ) {
        orho.par_iter_mut()
            .with_min_len(self.grain)
            .enumerate()
            .for_each(|(i, d)| {
                *d = if !frozen && self.kind[i] == ParticleKind::Fluid {
                    self.density_rate(i, vel, rho, around(i))
                } else {
                    0.0
                };
            });
    }

    /// What fluid particle `a` (`p_a / rho_a^2 = pa2`, total viscosity `nu_a`) pairs with
    /// in particle `b`: the [`Pair`], the velocity difference continuity acts on and the
    /// one the viscous term acts on (a wall particle's from [`Self::wall_pair`]). The one
    /// place [`Self::rates`] and the diagnostics form a pair.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn pair_with(
        &self,
        a: usize,
        b: usize,
        pa2: f64,
        nu_a: f64,
        (pos, vel, rho): (&[[f64; D]], &[[f64; D]], &[f64]),
        turb: Option<&WallModel>,
        r: &[f64; D],
    ) -> (Pair, [f64; D], [f64; D]) {
        let (xa, ua, ra) = (&pos[a], &vel[a], rho[a]);
        let (rb, pb2, u_cont, u_visc, nu_ab) = match self.kind[b] {
            ParticleKind::Fluid => {
                let mut du = [0.0; D];
                for i in 0..D {
                    du[i] = ua[i] - vel[b][i];
                }
                let nu_ab = match turb {
                    None => self.p.nu,
                    Some(tm) => tm.pair_viscosity.mean(nu_a, self.total_nu(b)),
                };
                (rho[b], self.fields.p[b] / (rho[b] * rho[b]), du, du, nu_ab)
            }
            ParticleKind::Wall => {
                let (uv, nu_ab, pb2) = self.wall_pair(a, xa, ua, pa2, nu_a, b, turb);
                (ra, pb2, *ua, uv, nu_ab)
            }
        };
        let mut u_visc = u_visc;
        if self.p.viscous_form == ViscousForm::MorrisCorrected {
            // `nu_ab (u_a - u_b) - nu_a grad u_a . r` over every neighbour, the wall's
            // dummies too (so that on the lattice, whose first moment vanishes over the
            // whole support, the corrections cancel): the linear part leaves the
            // particle's own viscosity only, and `(nu_ab - nu_a)` still acts on it and
            // gives `grad nu . grad u` (the log layer's two terms cancel to `-F`: both
            // must stay).
            let g = &self.fields.grad_u[a];
            let w = nu_a / nu_ab;
            for i in 0..D {
                u_visc[i] -= w * (0..D).map(|j| g[i][j] * r[j]).sum::<f64>();
            }
        }
        (
            Pair {
                pa2,
                pb2,
                ra,
                rb,
                nu_ab,
            },
            u_cont,
            u_visc,
        )
    }

    /// One pair's pressure (eq. 4) and viscous term (eq. 2 or Morris's) added to `acc`,
    /// the viscous one acting on the velocity difference `u_visc`.
    #[inline]
    pub(super) fn pair_acceleration(
        &self,
        acc: &mut [f64; D],
        q: &Pair,
        u_visc: &[f64; D],
        r: &[f64; D],
        r2: f64,
        f: f64,
    ) {
        let m = self.p.mass;
        let mut cr = pressure_pair(m, q.pa2, q.pb2, f);
        match self.p.viscous_form {
            ViscousForm::Monaghan => {
                cr += viscous_pair_monaghan(m, q.nu_ab, q.ra, q.rb, u_visc, r, r2, self.eta2, f);
            }
            ViscousForm::Morris | ViscousForm::MorrisCorrected => {
                let cu = viscous_pair_morris(m, q.nu_ab, q.ra, q.rb, r2, self.eta2, f);
                for i in 0..D {
                    acc[i] += cu * u_visc[i];
                }
            }
        }
        for i in 0..D {
            acc[i] += cr * r[i];
        }
    }

    /// The streamwise momentum flux the particles' pair forces carry across each plane
    /// `y = planes[k]`, per unit mass and area (a kinematic shear stress, m^2/s^2): for
    /// every pair with one particle below the plane and one above, the x-force on the
    /// lower one from the upper (pressure and viscous term of [`Self::rates`], the wall
    /// pairs' as the wall treatment sets them: the stress wall function's pairs carry
    /// `u*^2`), over `rho_0` and the plane's area (the periodic length, times the depth
    /// in 3-D). In a steady channel it is `u*^2 (1 - y/e)` whatever the particles'
    /// arrangement: the momentum the particles exchange, where `(nu + nu_T) du/dy` of
    /// each particle is only an estimate of it. Uses the fields of the last evaluation.
    pub fn pair_shear_flux(&self, y: &[f64], planes: &[f64]) -> Vec<f64> {
        let mut flux = vec![0.0; planes.len()];
        if !self.cells.is_built() {
            return flux;
        }
        let p = &self.p;
        let (pos, vel, rho) = self.unpack(y);
        let turb = self.wall_model.as_ref();
        let area: f64 = (0..D)
            .filter(|&d| d != 1)
            .map(|d| p.period[d].unwrap_or(1.0))
            .product();
        let scale = p.mass / (p.eos.rho0 * area);
        for a in 0..self.n() {
            if self.kind[a] != ParticleKind::Fluid {
                continue;
            }
            let (xa, ra) = (&pos[a], rho[a]);
            let pa2 = self.fields.p[a] / (ra * ra);
            let nu_a = self.total_nu(a);
            self.cells.for_each_neighbour(xa, |b, r, r2| {
                if b == a {
                    return;
                }
                let yb = xa[1] - r[1];
                let fluid = self.kind[b] == ParticleKind::Fluid;
                // A fluid pair is counted once, from its lower particle.
                if fluid && yb <= xa[1] {
                    return;
                }
                let (lo, hi) = if yb > xa[1] { (xa[1], yb) } else { (yb, xa[1]) };
                if !planes.iter().any(|&q| lo < q && q < hi) {
                    return;
                }
                let f = p.kernel.grad_factor(r2.sqrt());
                let (pair, _, u_visc) = self.pair_with(a, b, pa2, nu_a, (pos, vel, rho), turb, &r);
                let mut acc = [0.0; D];
                self.pair_acceleration(&mut acc, &pair, &u_visc, &r, r2, f);
                // The force on the lower particle from the upper: `a`'s own when `a` is
                // below, the reaction on the wall particle when the wall is below.
                let sign = if yb > xa[1] { 1.0 } else { -1.0 };
                for (k, &q) in planes.iter().enumerate() {
                    if lo < q && q < hi {
                        flux[k] += sign * scale * acc[0];
                    }
                }
            });
        }
        flux
    }

    /// One pair's share of `drho_a/dt`: continuity (eq. 3) with the velocity difference
    /// `du` (a wall particle stands at rest and at `rho_a`), and the delta-SPH density
    /// diffusion `2 delta h c0 V_b (rho_a - rho_b) f` (Molteni & Colagrossi 2009).
    #[inline]
    pub(super) fn density_pair(
        &self,
        ra: f64,
        rb: f64,
        du: &[f64; D],
        r: &[f64; D],
        f: f64,
    ) -> f64 {
        let p = &self.p;
        let mut d = continuity_pair(p.mass, du, r, f);
        if p.density_diffusion > 0.0 {
            d += 2.0 * p.density_diffusion * p.kernel.h * p.eos.c0 * p.mass / rb * (ra - rb) * f;
        }
        d
    }

    /// `drho/dt` of fluid particle `a` alone (the density pairs of [`Self::rates`]), for
    /// the position-like half of the kick–drift–kick splitting.
    #[inline]
    pub(super) fn density_rate(
        &self,
        a: usize,
        vel: &[[f64; D]],
        rho: &[f64],
        around: impl Around<D>,
    ) -> f64 {
        let (ua, ra) = (&vel[a], rho[a]);
        let pair = |b: usize, r: &[f64; D], f: f64| match self.kind[b] {
            ParticleKind::Fluid => {
                let du = std::array::from_fn(|i| ua[i] - vel[b][i]);
                self.density_pair(ra, rho[b], &du, r, f)
            }
            ParticleKind::Wall => self.density_pair(ra, ra, ua, r, f),
        };
        let mut drho = 0.0;
        around.each(|b, r, _, f| {
            if b != a {
                drho += pair(b, &r, f);
            }
        });
        drho
    }
}
