//! Weakly compressible SPH as an [`SdeSystem`] without diffusion.
//!
//! State layout (flat): positions `[N*D]`, velocities `[N*D]`, densities `[N]`. The drift
//! is one fused gather pass per evaluation: continuity (eq. 3), Tait pressure (eq. 4),
//! pressure force (eq. 1), viscous term (eq. 2 or Morris) and body force. Dummy wall
//! particles are fixed (zero drift).

use super::operators::*;
use super::{as_vectors, as_vectors_mut, CellList, Kernel, Tait, Wall};
use crate::config::ViscousForm;
use crate::sde::{SdeSystem, StepError};
use rayon::prelude::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParticleKind {
    Fluid = 0,
    Wall = 1,
}

/// Physical and numerical parameters of an SPH system.
#[derive(Clone, Debug)]
pub struct SphParams<const D: usize> {
    pub kernel: Kernel,
    pub eos: Tait,
    pub nu: f64,
    pub viscous_form: ViscousForm,
    pub beta_max: f64,
    /// `eta / h` in the viscous denominators `r^2 + eta^2`.
    pub eta_over_h: f64,
    pub body_force: [f64; D],
    /// Particle mass (uniform).
    pub mass: f64,
    /// Periodic directions: `Some(length)` from `lo`.
    pub period: [Option<f64>; D],
    pub lo: [f64; D],
    pub walls: Vec<Wall>,
}

pub struct SphSystem<const D: usize> {
    pub p: SphParams<D>,
    pub kind: Vec<ParticleKind>,
    /// For a wall particle: index of its wall and its distance behind it.
    wall_of: Vec<(u8, f64)>,
    eta2: f64,
    cells: CellList<D>,
    pressure: Vec<f64>,
    /// Drift evaluations so far (neighbour-search builds).
    pub evaluations: u64,
}

impl<const D: usize> SphSystem<D> {
    /// `positions` of all particles (fluid and wall), their kinds.
    pub fn new(p: SphParams<D>, positions: &[[f64; D]], kind: Vec<ParticleKind>) -> Self {
        let wall_of = positions
            .iter()
            .zip(&kind)
            .map(|(x, k)| match k {
                ParticleKind::Fluid => (u8::MAX, 0.0),
                ParticleKind::Wall => {
                    // The wall it stands behind: the one it is on the wrong side of.
                    let (i, w) = p
                        .walls
                        .iter()
                        .enumerate()
                        .min_by(|a, b| {
                            a.1.distance(x)
                                .partial_cmp(&b.1.distance(x))
                                .expect("finite")
                        })
                        .expect("a wall particle needs a wall");
                    (i as u8, (-w.distance(x)).max(0.0))
                }
            })
            .collect();
        let h = p.kernel.h;
        let eta2 = p.eta_over_h * p.eta_over_h * h * h;
        let cells = CellList::new(p.kernel.support(), p.lo, p.period);
        let n = kind.len();
        Self {
            p,
            kind,
            wall_of,
            eta2,
            cells,
            pressure: vec![0.0; n],
            evaluations: 0,
        }
    }

    pub fn n(&self) -> usize {
        self.kind.len()
    }

    /// Pack positions, velocities and densities into a state vector.
    pub fn pack(&self, pos: &[[f64; D]], vel: &[[f64; D]], rho: &[f64]) -> Vec<f64> {
        let mut y = Vec::with_capacity(self.dim());
        y.extend(pos.iter().flatten());
        y.extend(vel.iter().flatten());
        y.extend_from_slice(rho);
        y
    }

    /// Split a state into positions, velocities and densities.
    pub fn unpack<'y>(&self, y: &'y [f64]) -> (&'y [[f64; D]], &'y [[f64; D]], &'y [f64]) {
        let n = self.n();
        let (x, rest) = y.split_at(n * D);
        let (u, rho) = rest.split_at(n * D);
        (as_vectors(x), as_vectors(u), rho)
    }

    /// Time-step limits (Morris et al. 1997): sound `h/c0`, viscous `h^2/nu`, force
    /// `sqrt(h/|F|)`; the step is `cfl` times the smallest (the viscous one halved).
    pub fn stable_dt(&self, cfl: f64) -> f64 {
        let h = self.p.kernel.h;
        let f = self.p.body_force.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut dt = h / self.p.eos.c0;
        dt = dt.min(0.5 * h * h / self.p.nu);
        if f > 0.0 {
            dt = dt.min((h / f).sqrt());
        }
        cfl * dt
    }

    /// Rates of change `(du/dt, drho/dt)` of fluid particle `a`.
    #[inline]
    fn rates(&self, a: usize, pos: &[[f64; D]], vel: &[[f64; D]], rho: &[f64]) -> ([f64; D], f64) {
        let p = &self.p;
        let m = p.mass;
        let (xa, ua, ra) = (&pos[a], &vel[a], rho[a]);
        let pa2 = self.pressure[a] / (ra * ra);
        let mut acc = p.body_force;
        let mut drho = 0.0;
        self.cells.for_each_neighbour(xa, |b, r, r2| {
            if b == a {
                return;
            }
            let f = p.kernel.grad_factor(r2.sqrt());
            let (rb, pb2, u_cont, u_visc) = match self.kind[b] {
                ParticleKind::Fluid => {
                    let mut du = [0.0; D];
                    for i in 0..D {
                        du[i] = ua[i] - vel[b][i];
                    }
                    (rho[b], self.pressure[b] / (rho[b] * rho[b]), du, du)
                }
                ParticleKind::Wall => {
                    let (w, d_b) = self.wall_of[b];
                    let d_a = p.walls[w as usize].distance(xa);
                    let beta = Wall::beta(d_a, d_b, p.beta_max);
                    let mut uv = [0.0; D];
                    for i in 0..D {
                        uv[i] = beta * ua[i];
                    }
                    (ra, pa2, *ua, uv)
                }
            };
            drho += continuity_pair(m, &u_cont, &r, f);
            let mut cr = pressure_pair(m, pa2, pb2, f);
            match p.viscous_form {
                ViscousForm::Monaghan => {
                    cr += viscous_pair_monaghan(m, p.nu, ra, rb, &u_visc, &r, r2, self.eta2, f);
                }
                ViscousForm::Morris => {
                    let cu = viscous_pair_morris(m, p.nu, ra, rb, r2, self.eta2, f);
                    for i in 0..D {
                        acc[i] += cu * u_visc[i];
                    }
                }
            }
            for i in 0..D {
                acc[i] += cr * r[i];
            }
        });
        (acc, drho)
    }
}

impl<const D: usize> SdeSystem for SphSystem<D> {
    fn dim(&self) -> usize {
        self.n() * (2 * D + 1)
    }

    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        self.evaluations += 1;
        let n = self.n();
        {
            let (pos, _, rho) = self.unpack(y);
            self.cells.build(pos);
            let eos = self.p.eos;
            self.pressure
                .par_iter_mut()
                .zip(rho)
                .for_each(|(p, &r)| *p = eos.pressure(r));
        }
        let (pos, vel, rho) = self.unpack(y);
        let (ax, rest) = a.split_at_mut(n * D);
        let (au, arho) = rest.split_at_mut(n * D);
        // dx/dt = u for fluid; walls are fixed.
        ax.copy_from_slice(&y[n * D..2 * n * D]);
        let this = &*self;
        as_vectors_mut::<D>(ax)
            .par_iter_mut()
            .zip(&this.kind)
            .filter(|(_, k)| **k == ParticleKind::Wall)
            .for_each(|(v, _)| *v = [0.0; D]);
        as_vectors_mut::<D>(au)
            .par_iter_mut()
            .zip(arho.par_iter_mut())
            .enumerate()
            .for_each(|(i, (acc, dr))| match this.kind[i] {
                ParticleKind::Fluid => {
                    let (a, d) = this.rates(i, pos, vel, rho);
                    *acc = a;
                    *dr = d;
                }
                ParticleKind::Wall => {
                    *acc = [0.0; D];
                    *dr = 0.0;
                }
            });
    }

    fn after_step(&mut self, _t: f64, y: &mut [f64]) -> Result<(), StepError> {
        let n = self.n();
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
                    return Err(StepError::new(format!(
                        "fluid particle {i} left the domain through the wall x[{}] = {} (position {xi:?})",
                        w.axis, w.position
                    )));
                }
            }
        }
        let (u, rho) = rest.split_at(n * D);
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
