//! Systems stepped together (`sde::together`): a mean over the members computed at every
//! stage keeps each scheme's order for the coupled ensemble; a mean frozen over the step
//! (computed before it only) makes it first order. The members are oscillators coupled
//! through their mean position, `x'' = -(x - X) - X^3`, `X` the ensemble mean (nonlinear,
//! so that a lagged `X` is an O(dt) error).

use langevin_sph::sde::together::{self, Member, Parts};
use langevin_sph::sde::{
    BlockGroup, Integrator, LinearPart, Scheme, SdeSystem, Split, Stage, StepError,
};

/// One oscillator `(x, v)`; `mean` is the ensemble's mean position, set by the coupling.
struct Oscillator {
    mean: f64,
}

fn force(x: f64, mean: f64) -> f64 {
    -(x - mean) - mean * mean * mean
}

impl SdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        a[0] = y[1];
        a[1] = force(y[0], self.mean);
    }
    /// `[[0, 1], [-1, 0]]` and the remainder `X - X^3` on the velocity.
    fn linear_part(&mut self, _t: f64, _y: &[f64]) -> Option<LinearPart> {
        Some(LinearPart {
            groups: vec![BlockGroup {
                k: 2,
                start: 0,
                count: 1,
                a: vec![0.0, 1.0, -1.0, 0.0],
            }],
            has_remainder: true,
            shared_noise: None,
        })
    }
    fn split(&self) -> Option<Split> {
        Some(Split {
            positions: 0..1,
            velocities: 1..2,
        })
    }
}

/// A member: its integrator, system, state and (for a system with diffusion) Wiener
/// process.
struct Plain<S> {
    integ: Integrator,
    sys: S,
    y: Vec<f64>,
    noise: Option<langevin_sph::sde::Brownian>,
}

impl<S: SdeSystem + Send> Member for Plain<S> {
    type System = S;
    fn parts(&mut self) -> Parts<'_, S> {
        Parts {
            integ: &mut self.integ,
            sys: &mut self.sys,
            y: &mut self.y,
            noise: self.noise.as_mut(),
        }
    }
}

const M: usize = 5;

fn start(k: usize) -> [f64; 2] {
    [0.3 + 0.25 * k as f64, 0.1 * k as f64 - 0.2]
}

/// The members' mean position at the stage the coupling is asked for.
fn couple(members: &mut [Plain<Oscillator>]) {
    let mean = members
        .iter_mut()
        .map(|m| m.parts().view().1[0])
        .sum::<f64>()
        / M as f64;
    for m in members {
        m.sys.mean = mean;
    }
}

/// The members at `t_end` stepped together by `dt`; `every_stage: false` computes the
/// mean before each step only.
fn run(scheme: Scheme, dt: f64, t_end: f64, every_stage: bool) -> Vec<[f64; 2]> {
    let mut members: Vec<Plain<Oscillator>> = (0..M)
        .map(|k| Plain {
            integ: Integrator::new(scheme, 2),
            sys: Oscillator { mean: 0.0 },
            y: start(k).to_vec(),
            noise: None,
        })
        .collect();
    let steps = (t_end / dt).round() as usize;
    for n in 0..steps {
        together::step(&mut members, n as f64 * dt, dt, |ms, stage| {
            if every_stage || stage == Stage::Start {
                couple(ms)
            }
        })
        .unwrap();
    }
    members.iter().map(|m| [m.y[0], m.y[1]]).collect()
}

/// The whole ensemble as one ODE, `X` from its own state: what stepping together at
/// every stage must reproduce.
struct Whole;

impl SdeSystem for Whole {
    fn dim(&self) -> usize {
        2 * M
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        let mean = (0..M).map(|k| y[2 * k]).sum::<f64>() / M as f64;
        for k in 0..M {
            a[2 * k] = y[2 * k + 1];
            a[2 * k + 1] = force(y[2 * k], mean);
        }
    }
}

/// The exact solution to round-off: RK4 of the whole ensemble at a tiny step.
fn reference(t_end: f64) -> Vec<[f64; 2]> {
    let mut y: Vec<f64> = (0..M).flat_map(start).collect();
    let (n, mut sys) = (20_000, Whole);
    let h = t_end / n as f64;
    let mut k = vec![vec![0.0; 2 * M]; 4];
    for _ in 0..n {
        let mut tmp;
        sys.drift(0.0, &y, &mut k[0]);
        for s in 1..4 {
            let c = if s == 3 { h } else { 0.5 * h };
            tmp = y
                .iter()
                .zip(&k[s - 1])
                .map(|(a, b)| a + c * b)
                .collect::<Vec<_>>();
            let (_, rest) = k.split_at_mut(s);
            sys.drift(0.0, &tmp, &mut rest[0]);
        }
        for i in 0..2 * M {
            y[i] += h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        }
    }
    y.chunks(2).map(|c| [c[0], c[1]]).collect()
}

fn error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn stepping_together_is_heun_on_the_whole_ensemble_bit_for_bit() {
    let (dt, t_end) = (0.05, 1.0);
    let together = run(Scheme::Weak2, dt, t_end, true);
    let mut y: Vec<f64> = (0..M).flat_map(start).collect();
    let mut integ = Integrator::new(Scheme::Weak2, 2 * M);
    for n in 0..20 {
        integ
            .step(&mut Whole, n as f64 * dt, dt, &mut y, None)
            .unwrap();
    }
    let whole: Vec<[f64; 2]> = y.chunks(2).map(|c| [c[0], c[1]]).collect();
    assert_eq!(together, whole);
}

/// Errors at t = 2 for dt = 0.1, 0.05, 0.025: second order (ratio 4 per halving) with
/// the mean at every stage, first order (ratio 2) with it frozen over the step.
#[test]
fn a_mean_at_every_stage_keeps_second_order_and_a_frozen_one_does_not() {
    let t_end = 2.0;
    let exact = reference(t_end);
    for scheme in [Scheme::Weak2, Scheme::Exponential, Scheme::KickDriftKick] {
        let errors = |every: bool| -> Vec<f64> {
            [0.1, 0.05, 0.025]
                .iter()
                .map(|&dt| error(&run(scheme, dt, t_end, every), &exact))
                .collect()
        };
        let (sync, frozen) = (errors(true), errors(false));
        let ratio = |e: &[f64]| e[1] / e[2];
        println!(
            "{}: synchronised {sync:?} (ratio {:.2}), frozen {frozen:?} (ratio {:.2})",
            scheme.name(),
            ratio(&sync),
            ratio(&frozen)
        );
        assert!(
            (3.4..4.6).contains(&ratio(&sync)),
            "{}: {sync:?}",
            scheme.name()
        );
        assert!(
            (1.6..2.6).contains(&ratio(&frozen)),
            "{}: {frozen:?}",
            scheme.name()
        );
        assert!(frozen[2] > 5.0 * sync[2], "{}", scheme.name());
    }
}

/// A member whose evaluation is refused at the step's start or at its second stage.
struct Failing {
    at: Option<Stage>,
}

impl SdeSystem for Failing {
    fn dim(&self) -> usize {
        1
    }
    fn prepare(&mut self, t: f64, _y: &[f64], stage: Stage) -> Result<(), StepError> {
        if self.at == Some(stage) {
            return Err(StepError::new(format!("refused at t = {t}")));
        }
        Ok(())
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        a[0] = -y[0];
    }
}

/// The first failing member (by position) is reported, whatever the others do; the
/// failing members keep their state (the runner keeps every member's last good one), and
/// every begun step is dropped, so that the next step starts clean: a failure at the
/// start leaves the other members with begun steps, which would otherwise panic ("begun
/// and not finished") at the next.
#[test]
fn a_failing_member_is_named_and_every_begun_step_is_dropped() {
    let heun = 1.0 - 0.1 + 0.5 * 0.1 * 0.1; // Heun on y' = -y from 1
    for (stage, t) in [(Stage::Start, "0"), (Stage::Predicted { from: 0.0 }, "0.1")] {
        let mut members: Vec<Plain<Failing>> = [None, Some(stage), Some(stage), None]
            .into_iter()
            .map(|at| Plain {
                integ: Integrator::new(Scheme::Weak2, 1),
                sys: Failing { at },
                y: vec![1.0],
                noise: None,
            })
            .collect();
        let e = together::step(&mut members, 0.0, 0.1, |_, _| {}).unwrap_err();
        assert_eq!(e.0, 1, "{stage:?}");
        assert_eq!(e.1.message, format!("refused at t = {t}"));
        assert!(members[1..3].iter().all(|m| m.y == [1.0]), "{stage:?}");
        for m in members.iter_mut() {
            m.sys.at = None;
            m.y = vec![1.0];
        }
        together::step(&mut members, 0.0, 0.1, |_, _| {}).unwrap();
        assert!(members.iter().all(|m| m.y[0] == heun), "{stage:?}");
    }
}

/// Particles whose velocities relax under `du = -gamma u dt + sqrt(q) dW` about a mean of
/// zero (the ensemble's, as a coupled mean gives it), all in one conserving group: the O
/// step of `OuBlocks` with `shared` groups.
struct Relaxing {
    particles: usize,
    blocks: langevin_sph::sde::split::OuBlocks,
}

const GAMMA: f64 = 2.0;

impl Relaxing {
    /// With noise `sqrt(q) dW` on each velocity component.
    fn new(particles: usize, shared: bool, q: f64) -> Self {
        let n = 3 * particles;
        let blocks = langevin_sph::sde::split::OuBlocks {
            comps: (0..particles)
                .map(|i| [n + 3 * i, n + 3 * i + 1, n + 3 * i + 2])
                .collect(),
            mean: vec![[0.0; 3]; particles],
            g: vec![[[-GAMMA, 0.0, 0.0], [0.0, -GAMMA, 0.0], [0.0, 0.0, -GAMMA]]; particles],
            q: vec![q; particles],
            xi_at: (0..particles).map(|i| 3 * i).collect(),
            grain: 1,
            group: vec![0; particles],
            groups: 1,
            conserved: [true; 3],
            shared,
            feller: Default::default(),
        };
        Self { particles, blocks }
    }
}

impl SdeSystem for Relaxing {
    fn dim(&self) -> usize {
        6 * self.particles
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        let n = 3 * self.particles;
        a[..n].copy_from_slice(&y[n..]);
        a[n..].iter_mut().for_each(|v| *v = 0.0);
    }
    fn has_diffusion(&self) -> bool {
        true
    }
    fn noise_dim(&self) -> usize {
        3 * self.particles
    }
    fn kick_rates(&mut self, _t: f64, _y: &[f64], a: &mut [f64]) {
        a.iter_mut().for_each(|v| *v = 0.0);
    }
    fn split(&self) -> Option<Split> {
        let n = 3 * self.particles;
        Some(Split {
            positions: 0..n,
            velocities: n..2 * n,
        })
    }
    fn ou_blocks(
        &mut self,
        _t: f64,
        _y: &[f64],
    ) -> Result<Option<&langevin_sph::sde::split::OuBlocks>, StepError> {
        Ok(Some(&self.blocks))
    }
}

/// A member of `p` relaxing particles (noise `q`, groups `shared` or its own) whose
/// velocities all stand at `c`, stepped by kick–drift–kick with the Wiener process of `seed`.
fn relaxing(p: usize, q: f64, shared: bool, c: f64, seed: u64) -> Plain<Relaxing> {
    Plain {
        integ: Integrator::new(Scheme::KickDriftKick, 6 * p),
        sys: Relaxing::new(p, shared, q),
        y: [vec![0.0; 3 * p], vec![c; 3 * p]].concat(),
        noise: Some(langevin_sph::sde::Brownian::new(seed, 0)),
    }
}

/// Members of [`relaxing`] standing at `offsets`, member `k` with seed `k`.
fn ensemble(p: usize, q: f64, offsets: &[f64]) -> Vec<Plain<Relaxing>> {
    (0..offsets.len())
        .map(|k| relaxing(p, q, true, offsets[k], k as u64))
        .collect()
}

/// Where the conserving groups are the ensemble's (a coupled mean's bins), each bin's
/// drift is taken out over every member: a member whose particles all stand `c` off the
/// ensemble's mean relaxes as `c exp(-gamma dt)`, while the ensemble's momentum is kept.
/// Taken out of the member's own particles, as a member stepped alone does (and as every
/// member did before), the member's departure would not relax at all.
#[test]
fn shared_groups_conserve_the_ensembles_momentum_and_relax_each_members_departure() {
    let (p, dt) = (4, 0.1);
    let offsets = [2.0, -0.5, -1.5];
    let mut members = ensemble(p, 0.0, &offsets);
    together::step(&mut members, 0.0, dt, |_, _| {}).unwrap();
    let decay = (-GAMMA * dt).exp();
    let mut total = 0.0;
    for (m, &c) in members.iter().zip(&offsets) {
        for &u in &m.y[3 * p..] {
            assert!((u - c * decay).abs() < 1e-12, "{u} against {}", c * decay);
            total += u;
        }
    }
    assert!(total.abs() < 1e-12, "the ensemble's momentum: {total}");
    // A member stepped alone takes out its own group's mean: its momentum is kept.
    let mut alone = relaxing(p, 0.0, true, 2.0, 9);
    let parts = alone.parts();
    parts
        .integ
        .step(parts.sys, 0.0, dt, parts.y, parts.noise)
        .unwrap();
    assert!(alone.y[3 * p..].iter().all(|&u| (u - 2.0).abs() < 1e-12));
}

/// Each component's sum over the velocities `y[3p..]` of the members.
fn momentum(members: &[&[f64]], p: usize) -> [f64; 3] {
    std::array::from_fn(|c| {
        members
            .iter()
            .map(|y| (0..p).map(|i| y[3 * p + 3 * i + c]).sum::<f64>())
            .sum()
    })
}

/// A conserving O step takes each group's mean out of its noise as well as its drift: the
/// group's momentum is then unchanged by the Langevin step (over the ensemble where the
/// groups are shared, the member's own where it steps alone), and moves only by the mean
/// forces. Before, the noise was left alone and each group's mean random-walked with
/// nothing in the Langevin step to damp it (the drift's mean is taken out): in a 2-D
/// channel whose `w'` was grouped the ensemble's `w'` drifted to 0.5 u* in every bin.
#[test]
fn conserving_groups_keep_their_momentum_under_the_noise() {
    let (p, dt, steps) = (4, 0.1, 50);
    let offsets = [2.0, -0.5, -1.0];
    let mut members = ensemble(p, 1.0, &offsets);
    let before = momentum(&members.iter().map(|m| &m.y[..]).collect::<Vec<_>>(), p);
    let mut moved = 0.0f64;
    for s in 0..steps {
        together::step(&mut members, s as f64 * dt, dt, |_, _| {}).unwrap();
        let now = momentum(&members.iter().map(|m| &m.y[..]).collect::<Vec<_>>(), p);
        for c in 0..3 {
            assert!(
                (now[c] - before[c]).abs() < 1e-11,
                "step {s}, component {c}: the ensemble's momentum {} against {}",
                now[c],
                before[c]
            );
        }
        // Each member's own momentum does move: its departure relaxes and is driven.
        moved = moved.max((momentum(&[&members[0].y[..]], p)[0] - 4.0 * 2.0).abs());
    }
    assert!(moved > 0.1, "member 0's momentum moved by {moved} only");
    // A member stepped alone keeps its own.
    let mut alone = relaxing(p, 1.0, true, 2.0, 9);
    for s in 0..steps {
        let parts = alone.parts();
        parts
            .integ
            .step(parts.sys, s as f64 * dt, dt, parts.y, parts.noise)
            .unwrap();
        let now = momentum(&[&alone.y[..]], p);
        assert!(
            now.iter().all(|&m| (m - 4.0 * 2.0).abs() < 1e-11),
            "step {s}: {now:?}"
        );
    }
}

/// The conserving O step keeps the deviations from the group's mean distributed as an
/// unconstrained step's: with `du = -gamma u dt + sqrt(q) dW` the stationary variance of
/// each component is `q / (2 gamma)`, so that of a particle's deviation from the mean of
/// `N` is `(N - 1)/N q / (2 gamma)` (the exact step: no discretisation error). Measured
/// over 40,000 steps of 8 particles, its SE from 40 batch means; within 4 SE.
#[test]
fn conserving_groups_keep_the_stationary_variance_of_the_deviations() {
    let (p, dt, q) = (8, 0.1, 0.5);
    let mut m = relaxing(p, q, false, 0.0, 2026);
    let (batches, per) = (40, 1000);
    let burn = 200;
    let mut means = Vec::with_capacity(batches);
    for s in 0..burn + batches * per {
        let parts = m.parts();
        parts
            .integ
            .step(parts.sys, s as f64 * dt, dt, parts.y, parts.noise)
            .unwrap();
        if s < burn {
            continue;
        }
        if (s - burn) % per == 0 {
            means.push(0.0);
        }
        // Every component's mean square over the particles (their means are zero).
        let v = &m.y[3 * p..];
        *means.last_mut().unwrap() += v.iter().map(|x| x * x).sum::<f64>() / (3 * p * per) as f64;
    }
    let mean = means.iter().sum::<f64>() / batches as f64;
    let var = means.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (batches - 1) as f64;
    let se = (var / batches as f64).sqrt();
    let expected = (p as f64 - 1.0) / p as f64 * q / (2.0 * GAMMA);
    assert!(
        (mean - expected).abs() < 4.0 * se,
        "{mean} +- {se} against {expected} (unconstrained: {})",
        q / (2.0 * GAMMA)
    );
    assert!(se < 0.02 * expected, "SE {se} too large to tell (N - 1)/N");
}
