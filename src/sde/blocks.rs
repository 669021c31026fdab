//! The block path of every scheme: a system whose drift is one `k x k` matrix `A` acting
//! on every block of `k` components of the whole state, with the same diagonal noise for every block
//! ([`LinearPart::shared_noise`]), as an ensemble member's particles sharing their mean
//! fields. Each stage is then one small matrix set-up and one fused pass over the state
//! that draws the normals and applies it: the same schemes as the general path
//! (`scheme.rs`), in fewer passes over memory.

use super::{midpoint, rms, LinearPart, LinearStep, Scheme, SdeSystem, Stage, StepError};

/// Whether a linear part qualifies: one matrix on every block of the state of `n`
/// components, blocks of 1 to 3 components (unrolled kernels), no remainder, and the noise
/// (if any) shared. Anything else takes the general path.
pub(super) fn eligible(lin: &LinearPart, n: usize, noisy: bool) -> bool {
    lin.uniform_matrix(n)
        .is_some_and(|(k, _)| (1..=3).contains(&k))
        && !lin.has_remainder
        && (!noisy || lin.shared_noise.is_some())
}

/// The integrator's work buffers the block path uses.
pub(super) struct Buffers<'a> {
    pub xi: &'a mut Vec<f64>,
    pub ybar: &'a mut Vec<f64>,
}

/// The first stage of `scheme` from the linear part `lin` at `(t, y)` (already
/// prepared): the predicted state in `buf.ybar`, from the step's normals in `buf.xi`
/// (drawn by the integrator when `noisy`). `true`: the step is complete
/// (Euler–Maruyama), `y` updated.
pub(super) fn begin(
    scheme: Scheme,
    dt: f64,
    y: &mut [f64],
    noisy: bool,
    lin: &LinearPart,
    buf: Buffers,
) -> bool {
    let n = y.len();
    let (k, a0) = lin
        .uniform_matrix(n)
        .expect("eligible() admits one matrix over the whole state");
    buf.ybar.resize(n, 0.0);
    let b0 = noisy.then_some(lin.shared_noise.as_deref()).flatten();
    let sq = dt.sqrt();
    // First stage: ybar = E0 y + L0 xi, drawing xi.
    let (e0, l0) = match scheme {
        Scheme::Exponential => {
            let st = LinearStep::new(k, a0, &diagonal_rate(k, b0), dt);
            (st.e, st.chol)
        }
        // Euler–Maruyama and the weak2 predictor: E0 = I + A dt, L0 = diag(b) sqrt(dt).
        _ => (identity_plus(k, a0, dt), diagonal(k, b0, sq)),
    };
    predict(k, &e0, noisy.then_some(&l0[..]), buf.xi, y, buf.ybar);
    if scheme == Scheme::EulerMaruyama {
        y.copy_from_slice(buf.ybar);
        return true;
    }
    false
}

/// The second stage of the step [`begin`] began, from the predicted state in `buf.ybar`.
#[allow(clippy::too_many_arguments)]
pub(super) fn finish<S: SdeSystem>(
    scheme: Scheme,
    sys: &mut S,
    t: f64,
    dt: f64,
    y: &mut [f64],
    noisy: bool,
    lin: &LinearPart,
    buf: Buffers,
) -> Result<(), StepError> {
    let n = y.len();
    let (k, a0) = lin.uniform_matrix(n).expect("checked by begin");
    let b0 = noisy.then(|| lin.shared_noise.clone()).flatten();
    let sq = dt.sqrt();
    sys.prepare(t + dt, buf.ybar, Stage::Predicted { from: t })?;
    let lin1 = sys
        .linear_part(t + dt, buf.ybar)
        .filter(|l| l.same_structure(lin) && eligible(l, n, noisy))
        .ok_or_else(|| StepError::new("the linear part changed its structure within a step"))?;
    let (_, a1) = lin1.uniform_matrix(n).expect("checked above");
    let b1 = noisy.then(|| lin1.shared_noise.clone()).flatten();
    // Trapezoidal noise intensity, as in the general path.
    let b_avg: Option<Vec<f64>> = b0.as_ref().zip(b1.as_ref()).map(|(b0, b1)| rms(b0, b1));
    match scheme {
        Scheme::Exponential => {
            if a1 == a0 && b1 == b0 {
                y.copy_from_slice(buf.ybar);
                return Ok(());
            }
            // Corrector: the exact step with A and the noise averaged over the step.
            let a_avg = midpoint(a0, a1);
            let st = LinearStep::new(k, &a_avg, &diagonal_rate(k, b_avg.as_deref()), dt);
            let l = noisy.then_some(&st.chol[..]);
            update(k, &st.e, None, l, buf.ybar, buf.xi, y);
        }
        _ => {
            // Heun: y + (A0 y + A1 ybar) dt/2 + b_avg sqrt(dt) xi.
            let e = identity_plus(k, a0, 0.5 * dt);
            let q: Vec<f64> = a1.iter().map(|v| 0.5 * dt * v).collect();
            let l = diagonal(k, b_avg.as_deref(), sq);
            update(
                k,
                &e,
                Some(&q),
                noisy.then_some(&l[..]),
                buf.ybar,
                buf.xi,
                y,
            );
        }
    }
    Ok(())
}

/// `Q = diag(b^2)`, `k x k` (zero without noise).
fn diagonal_rate(k: usize, b: Option<&[f64]>) -> Vec<f64> {
    let sq: Option<Vec<f64>> = b.map(|b| b.iter().map(|x| x * x).collect());
    diagonal(k, sq.as_deref(), 1.0)
}

/// `diag(b) s`, `k x k` (zero without `b`).
fn diagonal(k: usize, b: Option<&[f64]>, s: f64) -> Vec<f64> {
    let mut m = vec![0.0; k * k];
    if let Some(b) = b {
        for i in 0..k {
            m[i * k + i] = b[i] * s;
        }
    }
    m
}

/// `I + A s`.
fn identity_plus(k: usize, a: &[f64], s: f64) -> Vec<f64> {
    let mut m: Vec<f64> = a.iter().map(|v| v * s).collect();
    for i in 0..k {
        m[i * k + i] += 1.0;
    }
    m
}

/// `k x k` row-major slice as a fixed-size matrix.
fn fixed<const K: usize>(m: &[f64]) -> [[f64; K]; K] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[i * K + j]))
}

/// `out = E y + L xi` block by block (`L xi` when `l` is given).
fn predict(k: usize, e: &[f64], l: Option<&[f64]>, xi: &[f64], y: &[f64], out: &mut [f64]) {
    match k {
        1 => predict_fixed::<1>(e, l, xi, y, out),
        2 => predict_fixed::<2>(e, l, xi, y, out),
        3 => predict_fixed::<3>(e, l, xi, y, out),
        _ => unreachable!("eligible() admits blocks of 1 to 3"),
    }
}

/// `y = E y + Q z + L xi` in place, block by block.
fn update(
    k: usize,
    e: &[f64],
    q: Option<&[f64]>,
    l: Option<&[f64]>,
    z: &[f64],
    xi: &[f64],
    y: &mut [f64],
) {
    match k {
        1 => update_fixed::<1>(e, q, l, z, xi, y),
        2 => update_fixed::<2>(e, q, l, z, xi, y),
        3 => update_fixed::<3>(e, q, l, z, xi, y),
        _ => unreachable!("eligible() admits blocks of 1 to 3"),
    }
}

/// Fixed block size, so that the block products unroll.
fn predict_fixed<const K: usize>(
    e: &[f64],
    l: Option<&[f64]>,
    xi: &[f64],
    y: &[f64],
    out: &mut [f64],
) {
    let e = fixed::<K>(e);
    let (yb, _) = y.as_chunks::<K>();
    let (ob, _) = out.as_chunks_mut::<K>();
    match l {
        Some(l) => {
            let l = fixed::<K>(l);
            let (xb, _) = xi.as_chunks::<K>();
            for ((u, o), x) in yb.iter().zip(ob.iter_mut()).zip(xb.iter()) {
                *o = std::array::from_fn(|i| (0..K).map(|j| e[i][j] * u[j] + l[i][j] * x[j]).sum());
            }
        }
        None => {
            for (u, o) in yb.iter().zip(ob.iter_mut()) {
                *o = std::array::from_fn(|i| (0..K).map(|j| e[i][j] * u[j]).sum());
            }
        }
    }
}

fn update_fixed<const K: usize>(
    e: &[f64],
    q: Option<&[f64]>,
    l: Option<&[f64]>,
    z: &[f64],
    xi: &[f64],
    y: &mut [f64],
) {
    let e = fixed::<K>(e);
    let (yb, _) = y.as_chunks_mut::<K>();
    let (zb, _) = z.as_chunks::<K>();
    let (xb, _) = xi.as_chunks::<K>();
    match (q.map(fixed::<K>), l.map(fixed::<K>)) {
        (Some(q), Some(l)) => {
            for ((u, z), x) in yb.iter_mut().zip(zb).zip(xb) {
                *u = std::array::from_fn(|i| {
                    (0..K)
                        .map(|j| e[i][j] * u[j] + q[i][j] * z[j] + l[i][j] * x[j])
                        .sum()
                });
            }
        }
        (Some(q), None) => {
            for (u, z) in yb.iter_mut().zip(zb) {
                *u = std::array::from_fn(|i| (0..K).map(|j| e[i][j] * u[j] + q[i][j] * z[j]).sum());
            }
        }
        (None, Some(l)) => {
            for (u, x) in yb.iter_mut().zip(xb) {
                *u = std::array::from_fn(|i| (0..K).map(|j| e[i][j] * u[j] + l[i][j] * x[j]).sum());
            }
        }
        (None, None) => {
            for u in yb.iter_mut() {
                *u = std::array::from_fn(|i| (0..K).map(|j| e[i][j] * u[j]).sum());
            }
        }
    }
}
