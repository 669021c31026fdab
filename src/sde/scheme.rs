//! Time-stepping schemes for [`SdeSystem`]s.

use super::{blocks, midpoint, rms, Brownian, LinearStep, SdeSystem, Stage, StepError};
pub use crate::choice::Scheme;

/// Advances a system with a scheme; owns the work buffers so that a step allocates nothing
/// (the exponential scheme's per-group matrices aside). A step is [`Integrator::begin`]
/// then [`Integrator::finish`] ([`Integrator::step`] takes both), so that coupled
/// systems can be synchronised at the stage between them (`sde::together`).
pub struct Integrator {
    pub scheme: Scheme,
    a0: Vec<f64>,
    a1: Vec<f64>,
    b0: Vec<f64>,
    b1: Vec<f64>,
    xi: Vec<f64>,
    /// The step's increments spread over the components (a system drawing fewer).
    scatter: Vec<f64>,
    ybar: Vec<f64>,
    kdk: super::split::KickDriftKick,
    pending: Option<Pending>,
}

/// A step [`Integrator::begin`] began: its time, length and what its second stage needs.
struct Pending {
    t: f64,
    dt: f64,
    stage2: Stage2,
}

impl Pending {
    fn new(t: f64, dt: f64, stage2: Stage2) -> Self {
        Self { t, dt, stage2 }
    }
}

/// What each scheme's second stage carries from its first (the rest is in the buffers).
enum Stage2 {
    Weak2 {
        noisy: bool,
    },
    Exponential {
        noisy: bool,
        lin: super::LinearPart,
        c0: Vec<f64>,
    },
    Blocks {
        noisy: bool,
        lin: super::LinearPart,
    },
    Split,
}

impl Integrator {
    pub fn new(scheme: Scheme, dim: usize) -> Self {
        Self {
            scheme,
            a0: vec![0.0; dim],
            a1: Vec::new(),
            b0: Vec::new(),
            b1: Vec::new(),
            xi: Vec::new(),
            scatter: Vec::new(),
            ybar: Vec::new(),
            kdk: Default::default(),
            pending: None,
        }
    }

    /// Kick–drift–kick's first-same-as-last cache: the state and its rates.
    pub fn split_cache(&self) -> (&[f64], &[f64]) {
        self.kdk.cache()
    }

    pub fn restore_split_cache(&mut self, cached_y: Vec<f64>, rates: Vec<f64>) {
        self.kdk.restore(cached_y, rates);
    }

    /// One step from `t` to `t + dt`, driven by the next increments of `noise`, which may
    /// be `None` only for systems without diffusion.
    pub fn step<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
        noise: Option<&mut Brownian>,
    ) -> Result<(), StepError> {
        self.begin(sys, t, dt, y, noise)?;
        self.finish(sys, y)
    }

    /// The first part of a step, up to the state at which the step evaluates the system
    /// a second time ([`Self::stage_state`]); [`Self::finish`] takes the rest, with the
    /// same `y`. Between the two, systems stepped together can compute what couples them
    /// from every member's stage state ([`super::together`]). A scheme without a second
    /// evaluation (Euler–Maruyama) completes the step here.
    ///
    /// A system with diffusion draws the step's increments here, once, whatever the scheme
    /// ([`Brownian`]): `sys.noise_dim()` unit normals, one per state component on the
    /// general and block paths, the system's own layout for the splitting's O step.
    pub fn begin<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
        noise: Option<&mut Brownian>,
    ) -> Result<(), StepError> {
        assert!(self.pending.is_none(), "a step was begun and not finished");
        let n = y.len();
        debug_assert_eq!(n, sys.dim());
        let noisy = sys.has_diffusion();
        match noise {
            Some(w) if noisy => w.next_into(sys.noise_dim(), &mut self.xi),
            None if noisy => {
                return Err(StepError::new(
                    "a system with diffusion needs a Wiener process (a member's noise)",
                ))
            }
            _ => {}
        }
        if self.scheme == Scheme::KickDriftKick {
            self.kdk
                .begin(sys, t, dt, y, noisy.then_some(&self.xi[..]))?;
            self.pending = Some(Pending::new(t, dt, Stage2::Split));
            return Ok(());
        }
        sys.prepare(t, y, Stage::Start)?;
        let lin = sys.linear_part(t, y);
        if let Some(lin) = lin.as_ref() {
            lin.check(n)?;
        }
        if noisy && self.xi.len() != n {
            // The system's own layout, spread over the components it drives.
            self.scatter.clear();
            self.scatter.resize(n, 0.0);
            for (j, x) in self.xi.iter().enumerate() {
                self.scatter[sys.noise_component(j)] = *x;
            }
            std::mem::swap(&mut self.xi, &mut self.scatter);
        }
        let lin = match lin {
            Some(lin) if blocks::eligible(&lin, n, noisy) => {
                let buf = blocks::Buffers {
                    xi: &mut self.xi,
                    ybar: &mut self.ybar,
                };
                if blocks::begin(self.scheme, dt, y, noisy, &lin, buf) {
                    return sys.after_step(t + dt, y);
                }
                self.pending = Some(Pending::new(t, dt, Stage2::Blocks { noisy, lin }));
                return Ok(());
            }
            other => other,
        };
        if noisy {
            self.b0.resize(n, 0.0);
            sys.diffusion(t, y, &mut self.b0);
        }
        let stage2 = match (self.scheme, lin) {
            (Scheme::Weak2, _) => {
                self.weak2_predict(sys, t, dt, y, noisy);
                Stage2::Weak2 { noisy }
            }
            (Scheme::Exponential, Some(lin)) => {
                let c0 = self.exponential_predict(sys, t, dt, y, noisy, &lin);
                Stage2::Exponential { noisy, lin, c0 }
            }
            (Scheme::Exponential, None) => {
                // No silent fallback to Euler–Maruyama: configurations are refused before
                // the run; this guards systems built by hand.
                return Err(StepError::new(
                    "the exponential scheme needs a linear part of the drift, and this system has none: use weak2 or euler-maruyama",
                ));
            }
            (Scheme::EulerMaruyama, _) => {
                self.euler_maruyama(sys, t, dt, y, noisy);
                return sys.after_step(t + dt, y);
            }
            (Scheme::KickDriftKick, _) => unreachable!("begun by the splitting above"),
        };
        self.pending = Some(Pending::new(t, dt, stage2));
        Ok(())
    }

    /// The state at which a begun step will evaluate the system again (`None`: no step
    /// is pending).
    pub fn stage_state(&self) -> Option<&[f64]> {
        let p = self.pending.as_ref()?;
        Some(match p.stage2 {
            Stage2::Split => self.kdk.stage_state(),
            _ => &self.ybar,
        })
    }

    /// Drops a begun step (after a member of systems stepped together failed).
    pub fn abandon(&mut self) {
        self.pending = None;
        self.kdk.abandon();
    }

    /// Whether kick–drift–kick's O step with groups shared by the ensemble
    /// ([`super::split::OuBlocks::shared`]) stops in [`Self::begin`] for the ensemble's
    /// group sums ([`Self::deferred_group_sums`], [`Self::resume_shared`]): what
    /// `sde::together` asks for. Off, a member takes out its own groups' means.
    pub fn defer_shared_groups(&mut self, on: bool) {
        self.kdk.defer_shared = on;
    }

    /// This member's group sums, where [`Self::begin`] stopped in its O step for the
    /// ensemble's.
    pub fn deferred_group_sums(&self) -> Option<&[super::split::GroupSum]> {
        self.kdk.deferred_sums()
    }

    /// The rest of [`Self::begin`] after a deferred O step, with the ensemble's group sums.
    pub fn resume_shared<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        y: &mut [f64],
        total: &[super::split::GroupSum],
    ) -> Result<(), StepError> {
        self.kdk.resume(sys, y, total)
    }

    /// The rest of the step [`Self::begin`] began (nothing if it completed there).
    pub fn finish<S: SdeSystem>(&mut self, sys: &mut S, y: &mut [f64]) -> Result<(), StepError> {
        let Some(Pending { t, dt, stage2 }) = self.pending.take() else {
            return Ok(());
        };
        match stage2 {
            Stage2::Split => return self.kdk.finish(sys, t, dt, y),
            Stage2::Blocks { noisy, lin } => {
                let buf = blocks::Buffers {
                    xi: &mut self.xi,
                    ybar: &mut self.ybar,
                };
                blocks::finish(self.scheme, sys, t, dt, y, noisy, &lin, buf)?;
            }
            Stage2::Weak2 { noisy } => self.weak2_correct(sys, t, dt, y, noisy)?,
            Stage2::Exponential { noisy, lin, c0 } => {
                self.exponential_correct(sys, t, dt, y, noisy, lin, c0)?
            }
        }
        sys.after_step(t + dt, y)
    }

    fn euler_maruyama<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
        noisy: bool,
    ) {
        sys.drift(t, y, &mut self.a0);
        if noisy {
            let sq = dt.sqrt();
            for ((yi, a), (b, x)) in y.iter_mut().zip(&self.a0).zip(self.b0.iter().zip(&self.xi)) {
                *yi += a * dt + b * sq * x;
            }
        } else {
            for (yi, ai) in y.iter_mut().zip(&self.a0) {
                *yi += ai * dt;
            }
        }
    }

    /// Heun's predictor: `ybar = y + a dt + b dW`.
    fn weak2_predict<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &[f64],
        noisy: bool,
    ) {
        let n = y.len();
        self.ybar.resize(n, 0.0);
        sys.drift(t, y, &mut self.a0);
        let sq = dt.sqrt();
        if noisy {
            for (((yb, &yi), &a), (&b, &x)) in self
                .ybar
                .iter_mut()
                .zip(y.iter())
                .zip(&self.a0)
                .zip(self.b0.iter().zip(&self.xi))
            {
                *yb = yi + a * dt + b * sq * x;
            }
        } else {
            for ((yb, &yi), &a) in self.ybar.iter_mut().zip(y.iter()).zip(&self.a0) {
                *yb = yi + a * dt;
            }
        }
    }

    /// Heun's corrector, from the predicted state.
    fn weak2_correct<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
        noisy: bool,
    ) -> Result<(), StepError> {
        let n = y.len();
        self.a1.resize(n, 0.0);
        let sq = dt.sqrt();
        sys.prepare(t + dt, &self.ybar, Stage::Predicted { from: t })?;
        sys.drift(t + dt, &self.ybar, &mut self.a1);
        let a = self.a0.iter().zip(&self.a1);
        if noisy {
            self.b1.resize(n, 0.0);
            sys.diffusion(t + dt, &self.ybar, &mut self.b1);
            // Trapezoidal noise intensity keeps weak order 2 for time-dependent b.
            let b = self.b0.iter().zip(&self.b1);
            for ((yi, (a0, a1)), ((b0, b1), x)) in y.iter_mut().zip(a).zip(b.zip(&self.xi)) {
                let b = (0.5 * (b0 * b0 + b1 * b1)).sqrt();
                *yi += 0.5 * (a0 + a1) * dt + b * sq * x;
            }
        } else {
            for (yi, (a0, a1)) in y.iter_mut().zip(a) {
                *yi += 0.5 * (a0 + a1) * dt;
            }
        }
        Ok(())
    }

    /// Exact step of the linear part with frozen coefficients, then (when the
    /// coefficients at the predicted state differ) the same step again with the
    /// coefficients averaged over the step and the same noise: the predictor–corrector of
    /// Code_Saturne's Lagrangian module, second order for slowly varying coefficients,
    /// exact when they are frozen, stable for any `dt` in the linear part. The remainder
    /// (and every component outside the blocks) is stepped with the trapezoidal rule, as
    /// in Heun's scheme. This is the predictor: `ybar`, and the remainder at the start
    /// (returned).
    fn exponential_predict<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &[f64],
        noisy: bool,
        lin: &super::LinearPart,
    ) -> Vec<f64> {
        let n = y.len();
        self.ybar.resize(n, 0.0);
        // Remainder c = a(y) - A y.
        let mut c0 = Vec::new();
        if lin.has_remainder {
            sys.drift(t, y, &mut self.a0);
            c0 = remainder(lin, y, &self.a0);
        }
        let c0r = lin.has_remainder.then_some(c0.as_slice());
        apply_linear(
            lin,
            None,
            dt,
            noisy.then_some(&self.b0[..]),
            c0r,
            &self.xi,
            y,
            &mut self.ybar,
        );
        c0
    }

    /// The exponential scheme's corrector, from the predicted state.
    #[allow(clippy::too_many_arguments)]
    fn exponential_correct<S: SdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        y: &mut [f64],
        noisy: bool,
        lin: super::LinearPart,
        c0: Vec<f64>,
    ) -> Result<(), StepError> {
        let n = y.len();
        sys.prepare(t + dt, &self.ybar, Stage::Predicted { from: t })?;
        let Some(lin1) = sys.linear_part(t + dt, &self.ybar) else {
            y.copy_from_slice(&self.ybar);
            return Ok(());
        };
        if !lin1.same_structure(&lin) {
            return Err(StepError::new(
                "the linear part changed its structure within a step",
            ));
        }
        if noisy {
            self.b1.resize(n, 0.0);
            sys.diffusion(t + dt, &self.ybar, &mut self.b1);
        }
        let same = lin1 == lin && !lin.has_remainder && (!noisy || self.b1 == self.b0);
        if same {
            y.copy_from_slice(&self.ybar);
            return Ok(());
        }
        let mut c_avg = Vec::new();
        if lin.has_remainder {
            self.a1.resize(n, 0.0);
            sys.drift(t + dt, &self.ybar, &mut self.a1);
            let c1 = remainder(&lin1, &self.ybar, &self.a1);
            c_avg = midpoint(&c0, &c1);
        }
        if noisy {
            self.b0 = rms(&self.b0, &self.b1);
        }
        // The predicted state is no longer needed: the corrector is written over it.
        let car = lin.has_remainder.then_some(c_avg.as_slice());
        apply_linear(
            &lin,
            Some(&lin1),
            dt,
            noisy.then_some(&self.b0[..]),
            car,
            &self.xi,
            y,
            &mut self.ybar,
        );
        y.copy_from_slice(&self.ybar);
        Ok(())
    }
}

/// One block's `E`, `Phi` and `L` (row-major, `k x k`): on the stack for blocks of 1 to 3
/// ([`super::linear::small_step`], the bits of [`LinearStep::new`]), else a [`LinearStep`].
enum BlockStep {
    Small {
        e: [f64; 9],
        phi: [f64; 9],
        chol: [f64; 9],
    },
    General(LinearStep),
}

impl BlockStep {
    fn new(k: usize, a: &[f64], q: &[f64], dt: f64) -> Self {
        fn small<const K: usize>(a: &[f64], q: &[f64], dt: f64) -> BlockStep {
            let m = |x: &[f64]| -> [[f64; K]; K] {
                std::array::from_fn(|i| std::array::from_fn(|j| x[i * K + j]))
            };
            let st = super::linear::small_step::<K, true>(&m(a), &m(q), dt);
            let flat = |x: [[f64; K]; K]| -> [f64; 9] {
                let mut f = [0.0; 9];
                for i in 0..K {
                    for j in 0..K {
                        f[i * K + j] = x[i][j];
                    }
                }
                f
            };
            BlockStep::Small {
                e: flat(st.e),
                phi: flat(st.phi),
                chol: flat(st.chol),
            }
        }
        match k {
            1 => small::<1>(a, q, dt),
            2 => small::<2>(a, q, dt),
            3 => small::<3>(a, q, dt),
            _ => BlockStep::General(LinearStep::new(k, a, q, dt)),
        }
    }

    /// `(E, Phi, L)`.
    fn parts(&self) -> (&[f64], &[f64], &[f64]) {
        match self {
            BlockStep::Small { e, phi, chol } => (e, phi, chol),
            BlockStep::General(st) => (&st.e, &st.phi, &st.chol),
        }
    }
}

/// `c = a - A y`, block by block (`c = a` outside the blocks).
fn remainder(lin: &super::LinearPart, y: &[f64], drift: &[f64]) -> Vec<f64> {
    let mut c = drift.to_vec();
    for g in &lin.groups {
        let k = g.k;
        for b in 0..g.count {
            let a = g.matrix(b);
            let r = g.start + b * k;
            for i in 0..k {
                let ay: f64 = (0..k).map(|j| a[i * k + j] * y[r + j]).sum();
                c[r + i] -= ay;
            }
        }
    }
    c
}

/// `out = E y + Phi c + L xi` block by block, `E`, `Phi`, `L` from [`LinearStep`] of the
/// block's matrix (the mean of `lin`'s and `lin1`'s when both are given), cached while
/// consecutive blocks share their matrix and noise amplitudes; outside the blocks
/// (`A = 0`) `out = y + c dt + b sqrt(dt) xi`.
#[allow(clippy::too_many_arguments)]
fn apply_linear(
    lin: &super::LinearPart,
    lin1: Option<&super::LinearPart>,
    dt: f64,
    b: Option<&[f64]>,
    c: Option<&[f64]>,
    xi: &[f64],
    y: &[f64],
    out: &mut [f64],
) {
    let sq = dt.sqrt();
    for i in 0..y.len() {
        out[i] = y[i] + c.map_or(0.0, |c| c[i] * dt) + b.map_or(0.0, |b| b[i] * sq * xi[i]);
    }
    for (gi, g) in lin.groups.iter().enumerate() {
        let k = g.k;
        let mut q = vec![0.0; k * k];
        let mut a_avg = vec![0.0; k * k];
        // The step of the last block, and the matrix and noise it belongs to (buffers
        // kept over the group).
        let (mut ca, mut cb) = (Vec::with_capacity(k * k), Vec::with_capacity(k));
        let mut cached: Option<BlockStep> = None;
        for blk in 0..g.count {
            let r = g.start + blk * k..g.start + (blk + 1) * k;
            let bblk = b.map_or(&[][..], |b| &b[r.clone()]);
            let a: &[f64] = match lin1 {
                Some(l1) => {
                    let (p, q1) = (g.matrix(blk), l1.groups[gi].matrix(blk));
                    for (m, (x, y)) in a_avg.iter_mut().zip(p.iter().zip(q1)) {
                        *m = 0.5 * (x + y);
                    }
                    &a_avg
                }
                None => g.matrix(blk),
            };
            if cached.is_none() || ca.as_slice() != a || cb.as_slice() != bblk {
                q.iter_mut().for_each(|v| *v = 0.0);
                for i in 0..bblk.len() {
                    q[i * k + i] = bblk[i] * bblk[i];
                }
                cached = Some(BlockStep::new(k, a, &q, dt));
                ca.clear();
                ca.extend_from_slice(a);
                cb.clear();
                cb.extend_from_slice(bblk);
            }
            let (se, sphi, schol) = cached.as_ref().expect("set above").parts();
            let yb = &y[r.clone()];
            for i in 0..k {
                let mut v = 0.0;
                for j in 0..k {
                    v += se[i * k + j] * yb[j];
                    if let Some(c) = c {
                        v += sphi[i * k + j] * c[r.start + j];
                    }
                    if b.is_some() {
                        v += schol[i * k + j] * xi[r.start + j];
                    }
                }
                out[r.start + i] = v;
            }
        }
    }
}
