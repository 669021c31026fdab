//! The Brownian increments every scheme is driven by, owned by the integrator.
//!
//! A member's Wiener process is built on a grid of *base* steps `H`; a run steps with
//! `dt = H / 2^L` (`L = refine`, `integrator.brownian_step`). The increments of base
//! step `m` are drawn from their own stream (keyed by the member's key and `m`), first the
//! whole step's (`sqrt(H) z`, one normal per component), then refined by Brownian bridges
//! level by level (Lévy's construction: an interval's increment `D` splits into
//! `D/2 + sqrt(h/4) eta` and `D/2 - sqrt(h/4) eta`). So:
//! - every scheme sees the same increments for a given key, `H` and `dt`: the normals do
//!   not depend on which scheme, stage or path (general, block, splitting) uses them;
//! - a run at `dt/2` sees increments that sum pairwise to those at `dt` (to rounding):
//!   the pathwise (strong) error of a scheme is measured on one path;
//! - a resumed run needs only the key and the step count, not a generator's state.

use rand::SeedableRng;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

pub use crate::choice::{refinement, MAX_REFINE};

/// One member's Wiener process: unit normals `xi` per step, `dW = sqrt(dt) xi`.
#[derive(Clone, Debug)]
pub struct Brownian {
    key: u64,
    refine: u32,
    /// Steps drawn so far.
    step: u64,
    /// The base step whose refined increments `fine` holds, and those increments (in
    /// units of `sqrt(H)`): `2^refine` sub-steps of `dim` components.
    cached: Option<u64>,
    dim: usize,
    fine: Vec<f64>,
    scratch: Vec<f64>,
}

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Brownian {
    /// The process with key `key`, stepped at `H / 2^refine`.
    pub fn new(key: u64, refine: u32) -> Self {
        assert!(refine <= MAX_REFINE, "refine {refine} > {MAX_REFINE}");
        Self {
            key,
            refine,
            step: 0,
            cached: None,
            dim: 0,
            fine: Vec::new(),
            scratch: Vec::new(),
        }
    }

    /// Member `member` of an ensemble seeded `seed`: a key of its own, independent of the
    /// stream that draws the member's initial state ([`crate::ensemble::member_stream`]).
    pub fn member(seed: u64, member: usize, refine: u32) -> Self {
        Self::new(
            mix(mix(seed ^ 0x6272_6f77_6e69_616e) ^ member as u64),
            refine,
        )
    }

    pub fn key(&self) -> u64 {
        self.key
    }

    pub fn refine(&self) -> u32 {
        self.refine
    }

    /// Steps drawn so far (a checkpoint keeps it).
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Continue after `steps` steps (a resumed run).
    pub fn resume_at(&mut self, steps: u64) {
        self.step = steps;
        self.cached = None;
    }

    /// What a checkpoint keeps: key, refinement, steps drawn.
    pub fn state(&self) -> [u64; 3] {
        [self.key, self.refine as u64, self.step]
    }

    /// The process a checkpoint kept ([`Self::state`]).
    pub fn from_state(s: [u64; 3]) -> Result<Self, String> {
        let refine = u32::try_from(s[1])
            .ok()
            .filter(|r| *r <= MAX_REFINE)
            .ok_or_else(|| format!("refinement {} outside 0..={MAX_REFINE}", s[1]))?;
        let mut b = Self::new(s[0], refine);
        b.resume_at(s[2]);
        Ok(b)
    }

    /// The unit normals of the next step, `dim` of them, into `xi`: component `i`'s
    /// increment over the step is `sqrt(dt) xi[i]`.
    pub fn next_into(&mut self, dim: usize, xi: &mut Vec<f64>) {
        xi.resize(dim, 0.0);
        let per = 1u64 << self.refine;
        let (base, sub) = (self.step / per, (self.step % per) as usize);
        self.step += 1;
        let mut g = Xoshiro256PlusPlus::seed_from_u64(mix(self.key ^ mix(base)));
        if self.refine == 0 {
            for x in xi.iter_mut() {
                *x = g.sample(StandardNormal);
            }
            return;
        }
        if self.cached != Some(base) || self.dim != dim {
            self.bridge(&mut g, dim);
            self.cached = Some(base);
        }
        // Sub-step increments are in units of sqrt(H); a unit normal of the sub-step
        // (length H / 2^L) is the increment times 2^(L/2).
        let scale = (per as f64).sqrt();
        for (x, d) in xi.iter_mut().zip(&self.fine[sub * dim..(sub + 1) * dim]) {
            *x = d * scale;
        }
    }

    /// The base step's increments refined `refine` times by Brownian bridges, in units of
    /// `sqrt(H)`: level `l` holds `2^l` intervals of length `2^-l`.
    fn bridge<R: Rng + ?Sized>(&mut self, g: &mut R, dim: usize) {
        let total = dim << self.refine;
        self.dim = dim;
        self.fine.resize(total, 0.0);
        self.scratch.resize(total, 0.0);
        let next = &mut self.scratch;
        for x in self.fine[..dim].iter_mut() {
            *x = g.sample(StandardNormal);
        }
        for level in 1..=self.refine {
            let parents = 1usize << (level - 1);
            // Half the variance of a child interval of length 2^-level: h/4 with h the
            // parent's length 2^-(level-1).
            let sd = (0.25 / parents as f64).sqrt();
            for p in 0..parents {
                for c in 0..dim {
                    let d = self.fine[p * dim + c];
                    let eta: f64 = g.sample(StandardNormal);
                    next[2 * p * dim + c] = 0.5 * d + sd * eta;
                    next[(2 * p + 1) * dim + c] = 0.5 * d - sd * eta;
                }
            }
            self.fine[..2 * parents * dim].copy_from_slice(&next[..2 * parents * dim]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(key: u64, refine: u32, steps: usize, dim: usize) -> Vec<Vec<f64>> {
        let mut b = Brownian::new(key, refine);
        let dt = 1.0 / (1u64 << refine) as f64;
        (0..steps)
            .map(|_| {
                let mut xi = Vec::new();
                b.next_into(dim, &mut xi);
                xi.iter().map(|x| x * dt.sqrt()).collect()
            })
            .collect()
    }

    #[test]
    fn half_steps_sum_pairwise_to_the_whole_steps() {
        for l in 0..4 {
            let coarse = path(42, l, 8, 3);
            let fine = path(42, l + 1, 16, 3);
            for (k, c) in coarse.iter().enumerate() {
                for i in 0..3 {
                    let s = fine[2 * k][i] + fine[2 * k + 1][i];
                    assert!(
                        (s - c[i]).abs() < 1e-14,
                        "level {l} step {k}: {s} vs {}",
                        c[i]
                    );
                }
            }
        }
    }

    #[test]
    fn increments_are_independent_unit_normals_at_every_level() {
        // Mean 0, variance dt, no correlation between neighbouring sub-steps: bounds of
        // 5 standard errors of 2^16 samples.
        for l in [0, 3] {
            let n = 1 << 16;
            let dim = 2;
            let mut b = Brownian::new(7, l);
            let mut xi = Vec::new();
            let (mut s, mut s2, mut lag) = (0.0, 0.0, 0.0);
            let mut prev = 0.0;
            for _ in 0..n / dim {
                b.next_into(dim, &mut xi);
                for &x in &xi {
                    s += x;
                    s2 += x * x;
                    lag += x * prev;
                    prev = x;
                }
            }
            let nf = n as f64;
            let se = (1.0 / nf).sqrt();
            assert!((s / nf).abs() < 5.0 * se, "mean {}", s / nf);
            assert!(
                (s2 / nf - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(),
                "var {}",
                s2 / nf
            );
            assert!((lag / nf).abs() < 5.0 * se, "lag {}", lag / nf);
        }
    }

    #[test]
    fn a_resumed_process_continues_the_same_path() {
        let whole = path(3, 2, 10, 4);
        let mut b = Brownian::new(3, 2);
        b.resume_at(5);
        let mut xi = Vec::new();
        b.next_into(4, &mut xi);
        let dt: f64 = 0.25;
        for (a, w) in xi.iter().zip(&whole[5]) {
            assert_eq!((a * dt.sqrt()).to_bits(), w.to_bits());
        }
    }

    #[test]
    fn members_and_seeds_have_their_own_paths() {
        let a = Brownian::member(1, 0, 0).key();
        assert_ne!(a, Brownian::member(1, 1, 0).key());
        assert_ne!(a, Brownian::member(2, 0, 0).key());
    }

    #[test]
    fn refinement_finds_dyadic_steps_only() {
        assert_eq!(refinement(0.8, 0.1), Some(3));
        assert_eq!(refinement(0.8, 0.8), Some(0));
        assert_eq!(refinement(0.8, 0.3), None);
    }
}
