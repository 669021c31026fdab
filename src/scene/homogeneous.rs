//! Homogeneous turbulence: particles carry only their fluctuation `u'` (3 components);
//! no positions, no neighbour search, no SPH arrays (docs/theory.md).
//! `du'_i = (G_ij - dU_i/dx_j) u'_j dt + sqrt(C0 eps) dW_i`.

use crate::closure::moments::MeanField;
use crate::closure::point::{PointClosure, PointFields};
use crate::closure::{mat_mul, production, transpose, Closure, M3};
use crate::config::{EnsembleSpec, NuTSource, SceneKind};
use crate::sde::{LinearPart, LinearStep, SdeSystem, Stage, StepError};

/// Resolved parameters.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Homogeneous {
    pub kind: &'static str,
    pub particles: usize,
    pub k: f64,
    pub omega: f64,
    pub shear_rate: f64,
    pub frozen: bool,
    /// `(Ceps1, Ceps2)` when eps follows its model equation.
    pub epsilon_equation: Option<(f64, f64)>,
    /// Where the eddy-viscosity model's `nu_T` comes from (`model.nu_t`).
    pub nu_t: NuTSource,
    /// Its mixing length for `nu_t = "mixing-length"` (m).
    pub mixing_length: f64,
}

impl Homogeneous {
    pub fn from_spec(spec: &EnsembleSpec) -> Self {
        let s = &spec.scene;
        let (kind, default_s) = match s.kind {
            SceneKind::FrozenOu => ("frozen-ou", 1.0),
            SceneKind::HomogeneousShear => ("homogeneous-shear", 1.0),
            _ => ("decaying-isotropic", 0.0),
        };
        Self {
            kind,
            particles: s.particles.unwrap_or(10_000),
            k: s.k.unwrap_or(1.0),
            omega: s.omega.unwrap_or(1.0),
            shear_rate: s.shear_rate.unwrap_or(default_s),
            frozen: s.kind == SceneKind::FrozenOu,
            epsilon_equation: (s.epsilon_equation == Some(true)).then(|| {
                (
                    spec.model.ceps1.unwrap_or(1.44),
                    spec.model.ceps2.unwrap_or(1.92),
                )
            }),
            nu_t: spec.model.nu_t.unwrap_or_default(),
            mixing_length: spec.model.mixing_length.unwrap_or(0.1),
        }
    }

    /// `dU/dy = S`: `grad_u[0][1] = S`.
    pub fn grad_u(&self) -> M3 {
        [[0.0, self.shear_rate, 0.0], [0.0; 3], [0.0; 3]]
    }

    pub fn mean_field(&self) -> MeanField {
        MeanField {
            omega: self.omega,
            frozen_k: self.frozen.then_some(self.k),
            grad_u: self.grad_u(),
            eps_equation: self.epsilon_equation,
        }
    }
}

/// The mean fields one member sees at a stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct MemberState {
    pub r: M3,
    pub k: f64,
    pub eps: f64,
    pub production: f64,
    pub c0: f64,
}

impl MemberState {
    /// As stored in `/per_member/state` and checkpoints: `r_ij` (9), k, eps, P, C0.
    pub fn pack(&self) -> [f64; 13] {
        let r = self.r;
        [
            r[0][0],
            r[0][1],
            r[0][2],
            r[1][0],
            r[1][1],
            r[1][2],
            r[2][0],
            r[2][1],
            r[2][2],
            self.k,
            self.eps,
            self.production,
            self.c0,
        ]
    }

    /// The inverse of [`MemberState::pack`] (`s` holds at least 13 values).
    pub fn unpack(s: &[f64]) -> Self {
        Self {
            r: std::array::from_fn(|a| std::array::from_fn(|b| s[3 * a + b])),
            k: s[9],
            eps: s[10],
            production: s[11],
            c0: s[12],
        }
    }
}

/// One ensemble member: N particles, mean fields from its own particles.
pub struct LangevinMember {
    pub closure: Closure,
    pub mf: MeanField,
    pub n: usize,
    pub state: MemberState,
    a: M3,
    step: StepState,
}

/// Where a member stands within a step. A step's first stage takes its mean fields from
/// the particles. A later stage (at `t_n + h`) takes them from the conditional mean of
/// the particles' stresses under the exact frozen-coefficient step,
/// `R* = E R_n E^T + Sigma` (`E = exp(A_n h)`, `Sigma` its noise covariance), not from the
/// predicted particles themselves: those carry this step's own normals, and a diffusion
/// that depends on them, used again with the same normals, is a Stratonovich-type
/// correlation that biases `<R>` by O(1/N) at any step size (measured: +4.5 % at N = 100).
/// `R*` depends on the first stage only, so each stage's noise is additive and the
/// schemes keep their weak orders.
///
/// With the eps equation, eps advances with the stages too: `deps/dt = -lambda eps`,
/// `lambda = (Ceps2 eps - Ceps1 P)/k`; the first stage freezes `lambda_0`, a second stage
/// sees `eps_n exp(-lambda_0 h)` and gives `lambda_1`, and the step ends with
/// `eps_n exp(-(lambda_0 + lambda_1) h / 2)` (or `lambda_0` alone for one-stage schemes):
/// exact for a frozen rate, second order otherwise, positive and stable for any step.
#[derive(Clone, Copy, Debug)]
struct StepState {
    /// Time of the last [`Stage::Start`].
    t_n: f64,
    /// Stresses, drift matrix and noise variance rate `C0 eps` of the first stage.
    r0: M3,
    a0: M3,
    q0: f64,
    /// eps at `t_n` (NaN until the first stage sets it to `omega k`).
    eps: f64,
    lambda0: f64,
    lambda1: Option<f64>,
}

impl LangevinMember {
    pub fn new(closure: Closure, mf: MeanField, n: usize) -> Self {
        Self {
            closure,
            mf,
            n,
            state: MemberState::default(),
            a: [[0.0; 3]; 3],
            step: StepState {
                t_n: 0.0,
                r0: [[0.0; 3]; 3],
                a0: [[0.0; 3]; 3],
                q0: 0.0,
                eps: f64::NAN,
                lambda0: 0.0,
                lambda1: None,
            },
        }
    }

    /// The eps that the member's eps equation carries from step to step (NaN before the
    /// first step, and unused without an eps equation): with `u'`, the random stream and
    /// the clock, all a checkpoint needs.
    pub fn carried_eps(&self) -> f64 {
        self.step.eps
    }

    pub fn set_carried_eps(&mut self, eps: f64) {
        self.step.eps = eps;
    }

    /// `R* = E R_n E^T + Sigma` over `h` from the first stage's coefficients.
    fn predicted_stress(&self, h: f64) -> M3 {
        let st = &self.step;
        if h == 0.0 {
            return st.r0;
        }
        let a: Vec<f64> = st.a0.iter().flatten().copied().collect();
        let mut q = vec![0.0; 9];
        for i in 0..3 {
            q[i * 3 + i] = st.q0;
        }
        let lin = LinearStep::new(3, &a, &q, h);
        let e: M3 = std::array::from_fn(|i| std::array::from_fn(|j| lin.e[i * 3 + j]));
        let er = mat_mul(&mat_mul(&e, &st.r0), &transpose(&e));
        std::array::from_fn(|i| std::array::from_fn(|j| er[i][j] + lin.sigma[i * 3 + j]))
    }

    /// `sqrt(C0 eps)` of the current stage.
    fn noise_amplitude(&self) -> f64 {
        (self.state.c0 * self.state.eps).sqrt()
    }

    /// eps at a stage from `k` and `P` (and, with the eps equation, its state).
    fn stage_eps(&mut self, first: bool, t: f64, k: f64, p: f64) -> f64 {
        if self.mf.eps_equation.is_none() {
            return self.mf.omega * k;
        }
        let st = &mut self.step;
        if st.eps.is_nan() {
            st.eps = self.mf.omega * k;
        }
        if first {
            st.lambda1 = None;
            st.lambda0 = self.mf.eps_decay_rate(k, st.eps, p);
            st.eps
        } else {
            let eps = st.eps * (-st.lambda0 * (t - st.t_n)).exp();
            st.lambda1 = Some(self.mf.eps_decay_rate(k, eps, p));
            eps
        }
    }

    /// `<u'_i u'_j>` over this member's particles.
    pub fn reynolds_stress(y: &[f64]) -> M3 {
        let mut r = [[0.0; 3]; 3];
        let n = (y.len() / 3) as f64;
        let (us, _) = y.as_chunks::<3>();
        for u in us {
            for i in 0..3 {
                for j in i..3 {
                    r[i][j] += u[i] * u[j];
                }
            }
        }
        for i in 0..3 {
            for j in i..3 {
                r[i][j] /= n;
                r[j][i] = r[i][j];
            }
        }
        r
    }
}

impl SdeSystem for LangevinMember {
    fn dim(&self) -> usize {
        3 * self.n
    }

    fn prepare(&mut self, t: f64, y: &[f64], stage: Stage) -> Result<(), StepError> {
        let (first, r) = match stage {
            Stage::Start => (true, Self::reynolds_stress(y)),
            Stage::Predicted { from } => (false, self.predicted_stress(t - from)),
        };
        let (k, _) = self.mf.k_eps(&r);
        let p = production(&r, &self.mf.grad_u);
        let eps = self.stage_eps(first, t, k, p);
        // The closure as a per-point term fed with this member's own mean fields.
        let term = self.closure.evaluate(&PointFields {
            grad_u: self.mf.grad_u,
            k,
            eps,
            omega: eps / k,
            reynolds_stress: Some(r),
            wall_distance: f64::INFINITY,
        });
        let c0 = term.c0;
        if c0.is_nan() || c0 < 0.0 {
            let hint = self
                .closure
                .variant
                .langevin()
                .map_or("", |v| v.negative_c0_hint());
            return Err(StepError::new(format!(
                "C0 = {c0:.4} < 0 at t = {t:.4e} (P/eps = {:.4}): the noise would be imaginary{hint}",
                p / eps
            )));
        }
        if !(k.is_finite() && k > 0.0) {
            return Err(StepError::new(format!(
                "k = {k} at t = {t:.4e}: the fluctuations blew up or vanished"
            )));
        }
        if !(eps.is_finite() && eps > 0.0) {
            return Err(StepError::new(format!(
                "eps = {eps} at t = {t:.4e}: the eps equation blew up or vanished"
            )));
        }
        self.state = MemberState {
            r,
            k,
            eps,
            production: p,
            c0,
        };
        self.a = term.drift_matrix;
        if first {
            self.step = StepState {
                t_n: t,
                r0: r,
                a0: self.a,
                q0: c0 * eps,
                ..self.step
            };
        }
        Ok(())
    }

    fn drift(&mut self, _t: f64, y: &[f64], out: &mut [f64]) {
        let a = self.a;
        let (ys, _) = y.as_chunks::<3>();
        let (os, _) = out.as_chunks_mut::<3>();
        for (u, o) in ys.iter().zip(os.iter_mut()) {
            *o = std::array::from_fn(|i| a[i][0] * u[0] + a[i][1] * u[1] + a[i][2] * u[2]);
        }
    }

    fn has_diffusion(&self) -> bool {
        true
    }

    fn diffusion(&mut self, _t: f64, _y: &[f64], b: &mut [f64]) {
        let s = self.noise_amplitude();
        b.iter_mut().for_each(|x| *x = s);
    }

    fn after_step(&mut self, t: f64, _y: &mut [f64]) -> Result<(), StepError> {
        let st = &mut self.step;
        if self.mf.eps_equation.is_some() {
            let lambda = st.lambda1.map_or(st.lambda0, |l1| 0.5 * (st.lambda0 + l1));
            st.eps *= (-lambda * (t - st.t_n)).exp();
        }
        Ok(())
    }

    fn linear_part(&mut self, _t: f64, y: &[f64]) -> Option<LinearPart> {
        let s = self.noise_amplitude();
        Some(LinearPart {
            shared_noise: Some(vec![s; 3]),
            ..LinearPart::uniform(3, y.len(), self.a.iter().flatten().copied().collect())
        })
    }
}
