//! The exact step of a linear SDE with frozen coefficients,
//! `dy = (A y + c) dt + B dW` over `dt`:
//! `y(dt) = E y + Phi c + eta`, `E = exp(A dt)`, `Phi = int_0^dt exp(A s) ds`,
//! `eta ~ N(0, Sigma)`, `Sigma = int_0^dt exp(A s) B B^T exp(A^T s) ds`.
//!
//! All three are computed by scaling and squaring (Taylor series on `dt / 2^s`, then the
//! doubling rules `E(2t) = E E`, `Phi(2t) = Phi + E Phi`, `Sigma(2t) = Sigma + E Sigma E^T`),
//! which is accurate and overflow-free for any `dt`, stable or unstable `A`.

/// Row-major dense `n x n` product `c = a b`.
pub fn matmul(n: usize, a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..n {
                c[i * n + j] += aik * b[k * n + j];
            }
        }
    }
    c
}

/// `a^T`.
pub fn transpose(n: usize, a: &[f64]) -> Vec<f64> {
    let mut t = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            t[j * n + i] = a[i * n + j];
        }
    }
    t
}

fn identity(n: usize) -> Vec<f64> {
    let mut e = vec![0.0; n * n];
    for i in 0..n {
        e[i * n + i] = 1.0;
    }
    e
}

fn max_abs_row_sum(n: usize, a: &[f64]) -> f64 {
    (0..n)
        .map(|i| (0..n).map(|j| a[i * n + j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Lower Cholesky factor of a symmetric positive semi-definite matrix; pivots that are
/// zero to rounding give a zero column (a degenerate, not an invalid, covariance).
pub fn cholesky_psd(n: usize, s: &[f64]) -> Vec<f64> {
    let mut l = vec![0.0; n * n];
    cholesky_psd_into(n, s, &mut l);
    l
}

/// [`cholesky_psd`] written into `l` (`n x n`, zeroed by the caller), for the small
/// blocks that keep it on the stack.
fn cholesky_psd_into(n: usize, s: &[f64], l: &mut [f64]) {
    let scale = (0..n).map(|i| s[i * n + i].abs()).fold(0.0, f64::max);
    let tiny = 1e-14 * scale;
    for j in 0..n {
        let mut d = s[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if d <= tiny {
            continue;
        }
        let ljj = d.sqrt();
        l[j * n + j] = ljj;
        for i in j + 1..n {
            let mut v = s[i * n + j];
            for k in 0..j {
                v -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = v / ljj;
        }
    }
}

/// Spectral radius of Euler's amplification matrix `I + A dt` (`n x n`, row-major), from
/// `||(I + A dt)^(2^16)||^(2^-16)` by normalised repeated squaring. Euler–Maruyama on
/// `dy = A y dt + b dW` diverges when it is `>= 1`.
pub fn euler_spectral_radius(n: usize, a: &[f64], dt: f64) -> f64 {
    let mut m: Vec<f64> = a.iter().map(|v| v * dt).collect();
    for i in 0..n {
        m[i * n + i] += 1.0;
    }
    let mut log_scale = 0.0f64;
    for _ in 0..16 {
        m = matmul(n, &m, &m);
        let nrm = m.iter().fold(0.0f64, |x, v| x.max(v.abs()));
        if nrm == 0.0 {
            return 0.0;
        }
        m.iter_mut().for_each(|v| *v /= nrm);
        log_scale = 2.0 * log_scale + nrm.ln();
    }
    (log_scale / 65536.0).exp()
}

/// `exp(A dt)`, `Phi` and the Cholesky factor of `Sigma` for one block.
#[derive(Clone, Debug)]
pub struct LinearStep {
    pub k: usize,
    /// `exp(A dt)`, row-major.
    pub e: Vec<f64>,
    /// `int_0^dt exp(A s) ds`, row-major.
    pub phi: Vec<f64>,
    /// Noise covariance accumulated over the step, row-major.
    pub sigma: Vec<f64>,
    /// Lower Cholesky factor of `sigma`.
    pub chol: Vec<f64>,
}

impl LinearStep {
    /// The step for `A` (`k x k`), noise covariance rate `Q = B B^T` and step `dt`.
    pub fn new(k: usize, a: &[f64], q: &[f64], dt: f64) -> Self {
        assert_eq!(a.len(), k * k);
        assert_eq!(q.len(), k * k);
        let norm = max_abs_row_sum(k, a) * dt;
        let s = if norm > 0.25 {
            (norm / 0.25).log2().ceil() as i32
        } else {
            0
        };
        let tau = dt / 2f64.powi(s);
        let at: Vec<f64> = a.iter().map(|v| v * tau).collect();
        let a_tr = transpose(k, a);
        // Taylor series at tau: E = sum (A tau)^n / n!, Phi = tau sum (A tau)^n / (n+1)!,
        // Sigma = sum_n tau^(n+1)/(n+1)! L^n(Q), L(X) = A X + X A^T.
        let mut e = identity(k);
        let mut phi: Vec<f64> = identity(k).iter().map(|v| v * tau).collect();
        let mut sigma: Vec<f64> = q.iter().map(|v| v * tau).collect();
        let mut term = identity(k);
        let mut sterm = sigma.clone();
        for n in 1..30 {
            term = matmul(k, &term, &at).iter().map(|v| v / n as f64).collect();
            for (p, t) in e.iter_mut().zip(&term) {
                *p += t;
            }
            for (p, t) in phi.iter_mut().zip(&term) {
                *p += t * tau / (n + 1) as f64;
            }
            let l1 = matmul(k, a, &sterm);
            let l2 = matmul(k, &sterm, &a_tr);
            sterm = l1
                .iter()
                .zip(&l2)
                .map(|(x, y)| (x + y) * tau / (n + 1) as f64)
                .collect();
            for (p, t) in sigma.iter_mut().zip(&sterm) {
                *p += t;
            }
            let small = term.iter().all(|v| v.abs() < 1e-18)
                && sterm
                    .iter()
                    .zip(&sigma)
                    .all(|(t, s)| t.abs() <= 1e-18 * s.abs().max(1e-300));
            if small {
                break;
            }
        }
        for _ in 0..s {
            let ephi = matmul(k, &e, &phi);
            for (p, x) in phi.iter_mut().zip(&ephi) {
                *p += x;
            }
            let es = matmul(k, &e, &sigma);
            let ese = matmul(k, &es, &transpose(k, &e));
            for (p, x) in sigma.iter_mut().zip(&ese) {
                *p += x;
            }
            e = matmul(k, &e, &e);
        }
        // Symmetrise against rounding.
        for i in 0..k {
            for j in 0..i {
                let m = 0.5 * (sigma[i * k + j] + sigma[j * k + i]);
                sigma[i * k + j] = m;
                sigma[j * k + i] = m;
            }
        }
        let chol = cholesky_psd(k, &sigma);
        Self {
            k,
            e,
            phi,
            sigma,
            chol,
        }
    }
}

/// `exp(A dt)`, `Phi` (when asked for) and the Cholesky factor of `Sigma` for one small
/// block (`K` = 1 to 3), on the stack: [`LinearStep::new`]'s scaling and squaring with the
/// same operations in the same order (so the same bits), without its allocations. What
/// the exponential scheme calls once per SPH particle and stage.
pub struct SmallStep<const K: usize> {
    pub e: [[f64; K]; K],
    /// Zero unless asked for (`PHI`).
    pub phi: [[f64; K]; K],
    pub chol: [[f64; K]; K],
}

/// The step for `A` and noise covariance rate `Q` (`K x K`) over `dt`.
pub fn small_step<const K: usize, const PHI: bool>(
    a: &[[f64; K]; K],
    q: &[[f64; K]; K],
    dt: f64,
) -> SmallStep<K> {
    type M<const K: usize> = [[f64; K]; K];
    fn mul<const K: usize>(x: &M<K>, y: &M<K>) -> M<K> {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..K).map(|k| x[i][k] * y[k][j]).sum()))
    }
    fn tr<const K: usize>(x: &M<K>) -> M<K> {
        std::array::from_fn(|i| std::array::from_fn(|j| x[j][i]))
    }
    let norm = a
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
        * dt;
    let s = if norm > 0.25 {
        (norm / 0.25).log2().ceil() as i32
    } else {
        0
    };
    let tau = dt / 2f64.powi(s);
    let at: M<K> = a.map(|r| r.map(|v| v * tau));
    let at_tr = tr(a);
    let id: M<K> = std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
    let mut e = id;
    let mut phi: M<K> = if PHI {
        id.map(|r| r.map(|v| v * tau))
    } else {
        [[0.0; K]; K]
    };
    let mut sigma: M<K> = q.map(|r| r.map(|v| v * tau));
    let mut term = id;
    let mut sterm = sigma;
    for n in 1..30 {
        term = mul(&term, &at).map(|r| r.map(|v| v / n as f64));
        let (l1, l2) = (mul(a, &sterm), mul(&sterm, &at_tr));
        sterm = std::array::from_fn(|i| {
            std::array::from_fn(|j| (l1[i][j] + l2[i][j]) * tau / (n + 1) as f64)
        });
        let mut small = true;
        for i in 0..K {
            for j in 0..K {
                e[i][j] += term[i][j];
                if PHI {
                    phi[i][j] += term[i][j] * tau / (n + 1) as f64;
                }
                sigma[i][j] += sterm[i][j];
                small &= term[i][j].abs() < 1e-18
                    && sterm[i][j].abs() <= 1e-18 * sigma[i][j].abs().max(1e-300);
            }
        }
        if small {
            break;
        }
    }
    for _ in 0..s {
        if PHI {
            let ephi = mul(&e, &phi);
            for i in 0..K {
                for j in 0..K {
                    phi[i][j] += ephi[i][j];
                }
            }
        }
        let ese = mul(&mul(&e, &sigma), &tr(&e));
        for i in 0..K {
            for j in 0..K {
                sigma[i][j] += ese[i][j];
            }
        }
        e = mul(&e, &e);
    }
    let (mut flat, mut l) = ([0.0; 9], [0.0; 9]);
    for i in 0..K {
        for j in 0..K {
            flat[i * K + j] = 0.5 * (sigma[i][j] + sigma[j][i]);
        }
    }
    cholesky_psd_into(K, &flat[..K * K], &mut l[..K * K]);
    SmallStep {
        e,
        phi,
        chol: std::array::from_fn(|i| std::array::from_fn(|j| l[i * K + j])),
    }
}

/// The exact step of one particle's velocity fluctuation, `du' = A u' dt + sqrt(q) dW`
/// with frozen `A` (3 x 3) and isotropic noise rate `q`: `(exp(A dt), L)` with `L L^T` the
/// step's covariance: what the kick–drift–kick O step calls once per SPH particle and step.
pub fn ou_step3(a: &[[f64; 3]; 3], q: f64, dt: f64) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
    if a[0][2] == 0.0 && a[1][2] == 0.0 && a[2][0] == 0.0 && a[2][1] == 0.0 {
        // An in-plane block and the third component alone (every 2-D G: its mean
        // gradient has no third row or column): two small steps, as the exponential
        // scheme's 2 x 2 and 1 x 1 blocks, at less cost than one 3 x 3.
        let p = small_step::<2, false>(
            &[[a[0][0], a[0][1]], [a[1][0], a[1][1]]],
            &[[q, 0.0], [0.0, q]],
            dt,
        );
        let w = small_step::<1, false>(&[[a[2][2]]], &[[q]], dt);
        let lift = |m: [[f64; 2]; 2], z: f64| {
            [
                [m[0][0], m[0][1], 0.0],
                [m[1][0], m[1][1], 0.0],
                [0.0, 0.0, z],
            ]
        };
        return (lift(p.e, w.e[0][0]), lift(p.chol, w.chol[0][0]));
    }
    let q3 = [[q, 0.0, 0.0], [0.0, q, 0.0], [0.0, 0.0, q]];
    let st = small_step::<3, false>(a, &q3, dt);
    (st.e, st.chol)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ou_step3` against the general block step: an LRR-IP G in shear (block-diagonal:
    /// the 2 x 2 + 1 x 1 path) and a G with a third row and column (a 3-D mean gradient:
    /// the 3 x 3 path, the same bits), at a small and two large steps.
    #[test]
    fn particle_ou_step_matches_the_general_block_step() {
        let in_plane = [[-0.9, 0.36, 0.0], [0.0, -0.9, 0.0], [0.0, 0.0, -0.9]];
        let full = [[-0.9, 0.36, 0.05], [0.02, -0.9, 0.0], [0.1, 0.0, -0.7]];
        for (a, bits) in [(in_plane, false), (full, true)] {
            for dt in [1e-3, 0.7, 40.0] {
                let (e, l) = ou_step3(&a, 0.8, dt);
                let flat: Vec<f64> = a.iter().flatten().copied().collect();
                let q = [0.8, 0.0, 0.0, 0.0, 0.8, 0.0, 0.0, 0.0, 0.8];
                let st = LinearStep::new(3, &flat, &q, dt);
                for i in 0..3 {
                    for j in 0..3 {
                        let de = (e[i][j] - st.e[i * 3 + j]).abs();
                        assert!(if bits { de == 0.0 } else { de < 1e-14 }, "{dt}: E");
                        let llt: f64 = (0..3).map(|k| l[i][k] * l[j][k]).sum();
                        assert!((llt - st.sigma[i * 3 + j]).abs() < 1e-13, "{dt}: Sigma");
                    }
                }
            }
        }
    }

    #[test]
    fn the_small_step_has_the_bits_of_the_general_one() {
        fn check<const K: usize>(seed: u64) {
            let mut x = seed;
            let mut next = || {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let a: [[f64; K]; K] = std::array::from_fn(|_| std::array::from_fn(|_| 3.0 * next()));
            let d: [f64; K] = std::array::from_fn(|_| 0.1 + next().abs());
            let q: [[f64; K]; K] =
                std::array::from_fn(|i| std::array::from_fn(|j| if i == j { d[i] } else { 0.0 }));
            for dt in [1e-4, 0.3, 25.0] {
                let st = small_step::<K, true>(&a, &q, dt);
                let flat =
                    |m: &[[f64; K]; K]| -> Vec<f64> { m.iter().flatten().copied().collect() };
                let g = LinearStep::new(K, &flat(&a), &flat(&q), dt);
                assert_eq!(flat(&st.e), g.e, "E, K = {K}, dt = {dt}");
                assert_eq!(flat(&st.phi), g.phi, "Phi, K = {K}, dt = {dt}");
                assert_eq!(flat(&st.chol), g.chol, "L, K = {K}, dt = {dt}");
            }
        }
        for seed in 1..6 {
            check::<1>(seed);
            check::<2>(seed);
            check::<3>(seed);
        }
    }

    #[test]
    fn scalar_ou_is_exact_for_any_step() {
        for &(a, dt) in &[
            (-1.0, 0.01),
            (-1.0, 1.0),
            (-2.0, 10.0),
            (-1.0, 50.0),
            (0.5, 3.0),
        ] {
            let st = LinearStep::new(1, &[a], &[2.0], dt);
            let e = (a * dt).exp();
            assert!((st.e[0] - e).abs() <= 1e-14 * e.max(1.0), "{a} {dt}");
            let phi = (e - 1.0) / a;
            assert!((st.phi[0] - phi).abs() <= 1e-13 * phi.abs());
            let sig = 2.0 * ((2.0 * a * dt).exp() - 1.0) / (2.0 * a);
            assert!(
                (st.sigma[0] - sig).abs() <= 1e-13 * sig.abs(),
                "{} {}",
                st.sigma[0],
                sig
            );
        }
    }

    #[test]
    fn nilpotent_shear_block_matches_closed_form() {
        // A = [[-w, -S], [0, -w]]: exp(A t) = e^{-wt} [[1, -S t], [0, 1]].
        let (w, s, dt) = (0.7, 2.0, 3.0);
        let st = LinearStep::new(2, &[-w, -s, 0.0, -w], &[0.0; 4], dt);
        let f = (-w * dt).exp();
        let want = [f, -s * dt * f, 0.0, f];
        for (g, w) in st.e.iter().zip(&want) {
            assert!((g - w).abs() < 1e-14, "{:?}", st.e);
        }
    }

    #[test]
    fn euler_spectral_radius_of_known_matrices() {
        // Scalar: |1 - dt/T|.
        assert!((euler_spectral_radius(1, &[-1.0], 2.5) - 1.5).abs() < 1e-9);
        assert!((euler_spectral_radius(1, &[-1.0], 0.5) - 0.5).abs() < 1e-9);
        // A Jordan block keeps its eigenvalue: the polynomial growth washes out.
        let r = euler_spectral_radius(2, &[-1.0, 5.0, 0.0, -1.0], 0.5);
        assert!((r - 0.5).abs() < 1e-3, "{r}");
    }

    #[test]
    fn cholesky_reproduces_matrix() {
        let s = [4.0, 2.0, 0.4, 2.0, 3.0, 0.5, 0.4, 0.5, 1.0];
        let l = cholesky_psd(3, &s);
        let llt = matmul(3, &l, &transpose(3, &l));
        for (a, b) in llt.iter().zip(&s) {
            assert!((a - b).abs() < 1e-14);
        }
    }
}
