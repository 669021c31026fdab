//! Start-up plane Poiseuille flow (Fig. 1): walls at `y = 0` and `y = W`, periodic in x
//! (and z in 3-D), fluid at rest driven by a body force `F` along x.
//! Reference: the series of Morris, Fox & Zhu (1997, eq. 21).

use crate::config::{EnsembleSpec, ViscousForm};
use crate::sph::{Kernel, KernelKind, ParticleKind, SphParams, SphSystem, Tait, Wall};
use std::f64::consts::PI;

/// Resolved parameters (defaults are the paper's case).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Poiseuille {
    pub dimension: usize,
    pub nx: usize,
    pub width: f64,
    pub length: f64,
    pub depth: f64,
    pub body_force: f64,
    pub density: f64,
    pub viscosity: f64,
    pub sound_speed: f64,
    pub h_over_dx: f64,
    pub kernel: KernelKind,
    pub viscous_form: ViscousForm,
    pub beta_max: f64,
    pub eta_over_h: f64,
    /// Particle spacing.
    pub dx: f64,
    pub h: f64,
}

impl Poiseuille {
    pub fn from_spec(spec: &EnsembleSpec) -> Self {
        let s = &spec.scene;
        let dimension = s.dimension.unwrap_or(2);
        let nx = s.nx.unwrap_or(40);
        let width = s.width.unwrap_or(0.1);
        let length = s.length.unwrap_or(width);
        let dx = width / nx as f64;
        let h_over_dx = s.h_over_dx.unwrap_or(1.5);
        let h = h_over_dx * dx;
        let depth = s.depth.unwrap_or_else(|| (4.0 * h / dx).ceil() * dx);
        let body_force = s.body_force.unwrap_or(2.4e-7);
        let viscosity = s.viscosity.unwrap_or(1e-6);
        let u_max = body_force.abs() * width * width / (8.0 * viscosity);
        // Morris et al. (1997): density variation delta = 1% needs
        // c^2 >= max(U^2, nu U / L, F L) / delta, with L the half width.
        let half = 0.5 * width;
        let c2 = (u_max * u_max)
            .max(viscosity * u_max / half)
            .max(body_force.abs() * half)
            / 0.01;
        let sound_speed = s.sound_speed.unwrap_or(c2.sqrt().max(1e-12));
        Self {
            dimension,
            nx,
            width,
            length,
            depth,
            body_force,
            density: s.density.unwrap_or(1000.0),
            viscosity,
            sound_speed,
            h_over_dx,
            kernel: s.kernel.unwrap_or_default(),
            viscous_form: spec.model.viscous_form,
            beta_max: spec.model.wall_beta_max.unwrap_or(f64::INFINITY),
            eta_over_h: s.eta_over_h.unwrap_or(0.01),
            dx,
            h,
        }
    }

    /// Steady centreline velocity `F W^2 / (8 nu)`.
    pub fn u_max(&self) -> f64 {
        self.body_force * self.width * self.width / (8.0 * self.viscosity)
    }

    /// Particles along a periodic direction of length `l` (at least one).
    fn count(&self, l: f64) -> usize {
        ((l / self.dx).round() as usize).max(1)
    }

    /// Dummy-wall layers: enough to fill the kernel support.
    pub fn wall_layers(&self) -> usize {
        (2.0 * self.h / self.dx).ceil() as usize
    }

    /// Build the SPH system and its initial state (fluid at rest, `rho = rho_0`).
    pub fn build<const D: usize>(&self) -> (SphSystem<D>, Vec<f64>) {
        assert_eq!(D, self.dimension);
        let nxl = self.count(self.length);
        let nzl = if D == 3 { self.count(self.depth) } else { 1 };
        let length = nxl as f64 * self.dx;
        let depth = nzl as f64 * self.dx;
        let layers = self.wall_layers();
        let mut pos = Vec::new();
        let mut kind = Vec::new();
        let rows: Vec<(f64, ParticleKind)> = (0..layers)
            .rev()
            .map(|j| (-(j as f64 + 0.5) * self.dx, ParticleKind::Wall))
            .chain((0..self.nx).map(|j| ((j as f64 + 0.5) * self.dx, ParticleKind::Fluid)))
            .chain(
                (0..layers).map(|j| (self.width + (j as f64 + 0.5) * self.dx, ParticleKind::Wall)),
            )
            .collect();
        for &(y, k) in &rows {
            for kz in 0..nzl {
                for ix in 0..nxl {
                    let mut p = [0.0; D];
                    p[0] = (ix as f64 + 0.5) * self.dx;
                    p[1] = y;
                    if D == 3 {
                        p[2] = (kz as f64 + 0.5) * self.dx;
                    }
                    pos.push(p);
                    kind.push(k);
                }
            }
        }
        let mut period = [None; D];
        period[0] = Some(length);
        if D == 3 {
            period[2] = Some(depth);
        }
        let mut body_force = [0.0; D];
        body_force[0] = self.body_force;
        let params = SphParams {
            kernel: Kernel::new(self.kernel, self.h, D),
            eos: Tait::new(self.density, self.sound_speed),
            nu: self.viscosity,
            viscous_form: self.viscous_form,
            beta_max: self.beta_max,
            eta_over_h: self.eta_over_h,
            body_force,
            mass: self.density * self.dx.powi(D as i32),
            period,
            lo: [0.0; D],
            walls: vec![
                Wall {
                    axis: 1,
                    position: 0.0,
                    inward: 1.0,
                },
                Wall {
                    axis: 1,
                    position: self.width,
                    inward: -1.0,
                },
            ],
        };
        let n = pos.len();
        let sys = SphSystem::new(params, &pos, kind);
        let y = sys.pack(&pos, &vec![[0.0; D]; n], &vec![self.density; n]);
        (sys, y)
    }

    /// The exact start-up velocity (Morris et al. 1997, eq. 21) at height `y`, time `t`.
    pub fn reference(&self, y: f64, t: f64) -> f64 {
        morris_series(self.body_force, self.viscosity, self.width, y, t)
    }
}

/// `u(y, t) = F/(2 nu) y (W - y) - sum_n 4 F W^2 / (nu pi^3 (2n+1)^3)
///            sin(pi y (2n+1)/W) exp(-(2n+1)^2 pi^2 nu t / W^2)`.
pub fn morris_series(f: f64, nu: f64, w: f64, y: f64, t: f64) -> f64 {
    let steady = f / (2.0 * nu) * y * (w - y);
    let mut s = 0.0;
    for n in 0..100_000 {
        let k = (2 * n + 1) as f64;
        let decay = (-k * k * PI * PI * nu * t / (w * w)).exp();
        let term = 4.0 * f * w * w / (nu * PI.powi(3) * k.powi(3)) * (PI * y * k / w).sin() * decay;
        s += term;
        if decay < 1e-17 || (t == 0.0 && n > 20_000) {
            break;
        }
    }
    steady - s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_starts_at_rest_and_ends_parabolic() {
        let (f, nu, w) = (2.4e-7, 1e-6, 0.1);
        let umax = f * w * w / (8.0 * nu);
        for &y in &[0.01, 0.03, 0.05, 0.08] {
            assert!(morris_series(f, nu, w, y, 0.0).abs() < 1e-6 * umax);
            let steady = f / (2.0 * nu) * y * (w - y);
            assert!((morris_series(f, nu, w, y, 1e6) - steady).abs() < 1e-12 * umax);
        }
        // Decay of the slowest mode: centreline deficit at nu t / W^2 = 0.2.
        let t = 0.2 * w * w / nu;
        let deficit = umax - morris_series(f, nu, w, 0.05, t);
        let first = 4.0 * f * w * w / (nu * PI.powi(3)) * (-PI * PI * 0.2f64).exp();
        assert!((deficit - first).abs() < 1e-3 * first, "{deficit} {first}");
    }
}
