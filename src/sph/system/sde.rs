//! The system as the integrator sees it ([`SdeSystem`]): the state's dimension, the drift
//! (the field passes, then the pair pass), the GLM's noise and its O step's blocks, the
//! kick–drift–kick split, and the reflection after each step.

use super::*;

impl<const D: usize> SdeSystem for SphSystem<D> {
    fn dim(&self) -> usize {
        self.n() * (2 * D + 1) + self.extra + self.omega_len
    }

    fn set_inner_parallel(&mut self, on: bool) {
        self.grain = if on { 1 } else { self.n().max(1) };
        self.cells.set_grain(self.grain);
    }

    fn has_diffusion(&self) -> bool {
        self.closure.langevin().is_some()
    }

    fn prepare(&mut self, _t: f64, _y: &[f64], _stage: crate::sde::Stage) -> Result<(), StepError> {
        match self.pending.take() {
            Some(e) => Err(StepError::new(e)),
            None => Ok(()),
        }
    }

    /// Three increments per particle (`u`, `v`, and `w` or `w'`), in particle order, then
    /// with a carried frequency one per particle for its `omega`; the O step of a wall
    /// particle ignores its increments.
    fn noise_dim(&self) -> usize {
        3 * self.n() + self.omega_len
    }

    /// Increment `3i + c` drives particle `i`'s velocity component `c` (in 2-D, `c = 2`
    /// its `w'`), as in the O step; increment `3n + i` its `omega`.
    fn noise_component(&self, j: usize) -> usize {
        let n = self.n();
        if j >= 3 * n {
            return self.omega_index(j - 3 * n);
        }
        let (i, c) = (j / 3, j % 3);
        if c < D {
            n * D + i * D + c
        } else {
            n * (2 * D + 1) + i
        }
    }

    /// Each group's mean drift rate over the ensemble, which [`Self::langevin_drifts`]
    /// takes out where the groups are the ensemble's.
    fn shared_groups_taken(&mut self, total: &[crate::sde::split::GroupSum], dt: f64) {
        self.shared_drift.clear();
        self.shared_drift.extend(total.iter().map(|s| {
            let c = s.count.max(1) as f64 * dt;
            s.drift.map(|v| v / c)
        }));
    }

    /// The O step's blocks: each fluid particle's `u' = u - <u>` (with `w'` in 2-D) under
    /// its own `du' = G u' dt + sqrt(C0 eps) dW`, `<u>`, G, C0 and eps frozen at the last
    /// evaluation (the slab profile refreshed to this step's positions), driven by the
    /// particle's three increments `xi[3i..3i + 3]`; the integrator takes the exact step
    /// ([`crate::sde::split::ou_step`]).
    fn ou_blocks(
        &mut self,
        _t: f64,
        y: &[f64],
    ) -> Result<Option<&crate::sde::split::OuBlocks>, StepError> {
        if self.closure.langevin().is_none() {
            return Err(StepError::new("this SPH system has no Langevin model"));
        }
        let n = self.n();
        if self.closure.langevin().map(|l| l.mean) == Some(MeanKind::Slab) {
            self.slab_fields(as_vectors::<D>(&y[..n * D]));
            self.langevin_coefficients();
            if let Some(e) = self.pending.take() {
                return Err(StepError::new(e));
            }
        }
        // Refilled in place: the buffers keep their capacity from step to step.
        let mut b = std::mem::take(&mut self.ou);
        b.comps.clear();
        b.mean.clear();
        b.g.clear();
        b.q.clear();
        b.xi_at.clear();
        b.feller.clear();
        b.group.clear();
        b.groups = 0;
        b.shared = self.shared_groups();
        b.conserved = self.conserved_components();
        if let Some((groups, of)) = self.conserving_groups() {
            let pos = as_vectors::<D>(&y[..n * D]);
            b.groups = groups;
            b.group.extend(
                (0..n)
                    .filter(|&i| self.kind[i] == ParticleKind::Fluid)
                    .map(|i| of(pos[i][1]) as u32),
            );
        }
        let coef = &self.fields.coef;
        for i in (0..n).filter(|&i| self.kind[i] == ParticleKind::Fluid) {
            b.comps
                .push(std::array::from_fn(|c| self.noise_component(3 * i + c)));
            b.mean.push(self.fields.mean_u[i]);
            b.g.push(coef[i].g);
            b.q.push(coef[i].c0 * coef[i].eps);
            b.xi_at.push(3 * i);
        }
        if let Some(f) = self.closure.langevin().and_then(|l| l.frequency) {
            for i in (0..n).filter(|&i| self.kind[i] == ParticleKind::Fluid) {
                let c = &coef[i];
                let p =
                    crate::closure::production(&self.fields.stress[i], &self.fields.grad_mean_u[i]);
                let p_over_eps = if c.eps > 0.0 { p / c.eps } else { 0.0 };
                let mean = self.mean_omega(i);
                let mixing = match (f.bin_mixing, self.slab.as_ref()) {
                    (true, Some(slab)) => slab.omega_bin(y[i * D + 1]),
                    _ => mean,
                };
                b.feller.comps.push(self.omega_index(i));
                b.feller.process.push(f.model.process_mixing(
                    mixing,
                    mean,
                    f.model.s_omega(p_over_eps),
                ));
                b.feller.xi_at.push(3 * n + i);
            }
        }
        b.grain = self.grain;
        self.ou = b;
        Ok(Some(&self.ou))
    }

    /// The SPH forces and, with the GLM, the Langevin drift `G_a (u_a - <u>_a)` of each
    /// fluid particle (eq. 15) on its velocity and `w'`: the whole drift, for the schemes
    /// other than kick–drift–kick.
    fn drift(&mut self, t: f64, y: &[f64], a: &mut [f64]) {
        self.kick_rates(t, y, a);
        if self.p.transport.is_some() {
            // The positions and continuity move with the transport velocity, as in
            // kick-drift-kick's drift (the pair pass gave them the particles' own).
            let n = self.n();
            let (pos, vel, rho) = self.unpack(y);
            let (ax, rest) = a.split_at_mut(n * D);
            let orho = &mut rest[n * D..n * D + n];
            self.moving_rates(pos, vel, rho, ax, orho);
        }
        if self.closure.langevin().is_none() {
            return;
        }
        let n = self.n();
        let drifts = self.langevin_drifts(y);
        let (_, arest) = a.split_at_mut(n * D);
        let (au, arest) = arest.split_at_mut(n * D);
        let aw = &mut arest[n..];
        for (i, r) in drifts.into_iter().enumerate() {
            if self.kind[i] != ParticleKind::Fluid {
                continue;
            }
            for (k, rk) in r.into_iter().enumerate() {
                if k < D {
                    au[i * D + k] += rk;
                } else {
                    aw[i] += rk;
                }
            }
        }
    }

    /// The noise `sqrt(C0 eps)` of eq. 15 on each fluid particle's velocity and `w'`.
    fn diffusion(&mut self, _t: f64, _y: &[f64], b: &mut [f64]) {
        let n = self.n();
        b.iter_mut().for_each(|v| *v = 0.0);
        if self.closure.langevin().is_none() {
            return;
        }
        let w0 = n * (2 * D + 1);
        for i in 0..n {
            if self.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let c = &self.fields.coef[i];
            let s = (c.c0 * c.eps).max(0.0).sqrt();
            for k in 0..D {
                b[n * D + i * D + k] = s;
            }
            if D == 2 {
                b[w0 + i] = s;
            }
        }
    }

    /// With the GLM: each particle's velocity block (`D x D`) with its own G, and in 2-D
    /// its `w'` (`1 x 1`), the SPH forces, `-G <u>` and the positions the remainder; the
    /// exponential scheme steps each particle's fluctuation exactly. None without it.
    fn linear_part(&mut self, _t: f64, y: &[f64]) -> Option<crate::sde::LinearPart> {
        use crate::sde::{BlockGroup, LinearPart};
        self.closure.langevin()?;
        let n = self.n();
        self.field_passes(y);
        self.fields_for.clear();
        self.fields_for.extend_from_slice(y);
        self.fields_fresh = true;
        let fluid = |i: usize| self.kind[i] == ParticleKind::Fluid;
        let mut a = Vec::with_capacity(n * D * D);
        for i in 0..n {
            let g = &self.fields.coef[i].g;
            for k in 0..D {
                for j in 0..D {
                    a.push(if fluid(i) { g[k][j] } else { 0.0 });
                }
            }
        }
        let mut groups = vec![BlockGroup {
            k: D,
            start: n * D,
            count: n,
            a,
        }];
        if D == 2 {
            groups.push(BlockGroup {
                k: 1,
                start: n * (2 * D + 1),
                count: n,
                a: (0..n)
                    .map(|i| {
                        if fluid(i) {
                            self.fields.coef[i].g[2][2]
                        } else {
                            0.0
                        }
                    })
                    .collect(),
            });
        }
        Some(LinearPart {
            groups,
            has_remainder: true,
            shared_noise: None,
        })
    }

    /// The SPH forces: the velocity rates the splitting kicks with (its O step takes the
    /// Langevin drift and noise exactly).
    fn kick_rates(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        self.evaluations += 1;
        let fresh = std::mem::take(&mut self.fields_fresh) && self.fields_for == y;
        if !fresh {
            self.field_passes(y);
        }
        self.pair_rates(y, a);
    }

    /// Positions first, then velocities (dummy wall particles have zero velocity and
    /// zero rates, so they stay put under the splitting too).
    fn split(&self) -> Option<Split> {
        let n = self.n();
        Some(Split {
            positions: 0..n * D,
            velocities: n * D..2 * n * D,
        })
    }

    /// `dx/dt = u` and `drho/dt` (continuity and density diffusion) at `y`: the density is
    /// position-like in the splitting, so that the acoustic coupling of density and
    /// velocity is stepped as velocity Verlet (stable to `omega dt` near 2).
    fn position_rates(&mut self, _t: f64, y: &[f64], out: &mut [f64]) {
        let n = self.n();
        let (pos, vel, rho) = self.unpack(y);
        if !self.cells.keeps_pairs() && !self.mean_pressure() {
            // From the next build on, the pair pass and this one share one search.
            self.cells
                .keep_pairs(fluid_flags(&self.kind), self.p.kernel, KeepAt::FirstPass);
        }
        if !self.cells.is_built_at(pos) {
            self.cells.build(pos);
        }
        let (ox, rest) = out.split_at_mut(n * D);
        let (ou, orho) = rest.split_at_mut(n * D);
        let (orho, ow) = orho.split_at_mut(n);
        ow.iter_mut().for_each(|v| *v = 0.0);
        ou.iter_mut().for_each(|v| *v = 0.0);
        self.moving_rates(pos, vel, rho, ox, orho);
    }

    fn after_step(&mut self, _t: f64, y: &mut [f64]) -> Result<(), StepError> {
        if let Some(e) = self.pending.take() {
            return Err(StepError::new(e));
        }
        let n = self.n();
        self.reflect(y)?;
        let (x, rest) = y.split_at_mut(n * D);
        let pos = as_vectors_mut::<D>(x);
        for (i, xi) in pos.iter_mut().enumerate() {
            if self.kind[i] != ParticleKind::Fluid {
                continue;
            }
            for d in 0..D {
                if let Some(l) = self.p.period[d] {
                    xi[d] = self.p.lo[d] + (xi[d] - self.p.lo[d]).rem_euclid(l);
                }
            }
            if xi.iter().any(|v| !v.is_finite()) {
                return Err(StepError::new(format!(
                    "particle {i}: non-finite position {xi:?}"
                )));
            }
            for w in &self.p.walls {
                if w.distance(xi) <= 0.0 {
                    return Err(left_through(w, i, xi));
                }
            }
        }
        let (u, rho) = rest.split_at(n * D);
        let (rho, w) = rho.split_at(n);
        let (w, omega) = w.split_at(self.extra);
        let bad = |(i, v): (usize, &f64)| {
            self.kind[i] == ParticleKind::Fluid && !(v.is_finite() && *v > 0.0)
        };
        if let Some((i, _)) = omega.iter().enumerate().find(|&x| bad(x)) {
            return Err(StepError::new(format!(
                "particle {i}: turbulent frequency omega = {} (must be finite and > 0)",
                omega[i]
            )));
        }
        if let Some(i) = w.iter().position(|v| !v.is_finite()) {
            return Err(StepError::new(format!(
                "particle {i}: non-finite out-of-plane fluctuation w' = {}",
                w[i]
            )));
        }
        for (i, v) in as_vectors::<D>(u).iter().enumerate() {
            if v.iter().any(|c| !c.is_finite()) {
                return Err(StepError::new(format!(
                    "particle {i}: non-finite velocity {v:?}"
                )));
            }
        }
        for (i, r) in rho.iter().enumerate() {
            if !(r.is_finite() && *r > 0.0) {
                return Err(StepError::new(format!(
                    "particle {i}: density {r} (must be finite and > 0)"
                )));
            }
        }
        Ok(())
    }
}
