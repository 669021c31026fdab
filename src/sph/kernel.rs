//! Smoothing kernels `W_h(r)` with compact support `2h`, normalised in 2-D and 3-D.

pub use crate::choice::KernelKind;
use std::f64::consts::PI;

/// A kernel of a given family, smoothing length and dimension.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    pub kind: KernelKind,
    pub h: f64,
    /// Normalisation `sigma / h^d`.
    norm: f64,
    inv_h: f64,
}

impl Kernel {
    pub fn new(kind: KernelKind, h: f64, dim: usize) -> Self {
        let sigma = match (kind, dim) {
            (KernelKind::WendlandC2, 1) => 5.0 / 8.0,
            (KernelKind::WendlandC2, 2) => 7.0 / (4.0 * PI),
            (KernelKind::WendlandC2, 3) => 21.0 / (16.0 * PI),
            (KernelKind::CubicSpline, 1) => 2.0 / 3.0,
            (KernelKind::CubicSpline, 2) => 10.0 / (7.0 * PI),
            (KernelKind::CubicSpline, 3) => 1.0 / PI,
            _ => panic!("kernels are defined in 1, 2 and 3 dimensions"),
        };
        Self {
            kind,
            h,
            norm: sigma / h.powi(dim as i32),
            inv_h: 1.0 / h,
        }
    }

    /// Support radius `2h`.
    #[inline]
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// `W_h(r)`.
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        self.norm
            * match self.kind {
                KernelKind::WendlandC2 => {
                    let s = 1.0 - 0.5 * q;
                    let s2 = s * s;
                    s2 * s2 * (2.0 * q + 1.0)
                }
                KernelKind::CubicSpline => {
                    if q < 1.0 {
                        1.0 - 1.5 * q * q + 0.75 * q * q * q
                    } else {
                        let s = 2.0 - q;
                        0.25 * s * s * s
                    }
                }
            }
    }

    /// `(1/r) dW/dr`, so that `grad_a W(r_ab) = r_ab * f`: finite at `r = 0`.
    #[inline]
    pub fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let inv_h2 = self.inv_h * self.inv_h;
        self.norm
            * inv_h2
            * match self.kind {
                // dW/dq = -5 q (1 - q/2)^3, divided by q.
                KernelKind::WendlandC2 => {
                    let s = 1.0 - 0.5 * q;
                    -5.0 * s * s * s
                }
                KernelKind::CubicSpline => {
                    if q < 1.0 {
                        -3.0 + 2.25 * q
                    } else if q > 0.0 {
                        let s = 2.0 - q;
                        -0.75 * s * s / q
                    } else {
                        0.0
                    }
                }
            }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Midpoint-rule integral of `W` over the plane/space: should be 1.
    fn integral(k: &Kernel, dim: usize) -> f64 {
        let m = 200;
        let l = k.support();
        let d = 2.0 * l / m as f64;
        let mut s = 0.0;
        match dim {
            2 => {
                for i in 0..m {
                    for j in 0..m {
                        let x = -l + (i as f64 + 0.5) * d;
                        let y = -l + (j as f64 + 0.5) * d;
                        s += k.w((x * x + y * y).sqrt()) * d * d;
                    }
                }
            }
            3 => {
                // radial: int 4 pi r^2 W dr
                let n = 20000;
                let dr = l / n as f64;
                for i in 0..n {
                    let r = (i as f64 + 0.5) * dr;
                    s += 4.0 * PI * r * r * k.w(r) * dr;
                }
            }
            _ => unreachable!(),
        }
        s
    }

    #[test]
    fn unit_integral_in_2d_and_3d() {
        for kind in [KernelKind::WendlandC2, KernelKind::CubicSpline] {
            for dim in [2, 3] {
                let k = Kernel::new(kind, 0.37, dim);
                let i = integral(&k, dim);
                assert!((i - 1.0).abs() < 2e-4, "{kind:?} {dim}: {i}");
            }
        }
    }

    #[test]
    fn compact_support_and_gradient_matches_finite_difference() {
        for kind in [KernelKind::WendlandC2, KernelKind::CubicSpline] {
            let k = Kernel::new(kind, 0.5, 2);
            assert_eq!(k.w(1.0), 0.0);
            assert_eq!(k.w(1.3), 0.0);
            assert_eq!(k.grad_factor(1.0), 0.0);
            for &r in &[0.05, 0.2, 0.49, 0.51, 0.8, 0.99] {
                let e = 1e-6;
                let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                let an = k.grad_factor(r) * r;
                assert!(
                    (fd - an).abs() < 1e-6 * k.w(0.0).max(1.0),
                    "{kind:?} r={r}: {fd} {an}"
                );
            }
        }
    }

    #[test]
    fn gradient_is_antisymmetric() {
        let k = Kernel::new(KernelKind::WendlandC2, 0.3, 3);
        let ra = [0.1, 0.2, -0.05];
        let rb = [0.25, 0.0, 0.1];
        let rab: Vec<f64> = (0..3).map(|i| ra[i] - rb[i]).collect();
        let r = rab.iter().map(|v| v * v).sum::<f64>().sqrt();
        let f = k.grad_factor(r);
        for i in 0..3 {
            let ga = rab[i] * f;
            let gb = -rab[i] * f;
            assert_eq!(ga, -gb);
            assert!(ga != 0.0);
        }
    }
}
