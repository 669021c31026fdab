//! Cell-linked lists (cells of side at least the kernel support), periodic directions by
//! minimum image. Queries gather per particle in a fixed order, so parallel sums are the
//! same bit for bit whatever the thread count.
//!
//! A list can also keep every particle's neighbours as its build found them
//! ([`CellList::keep_pairs`]): one search per build, then each further pass over the same
//! positions reads the pairs back ([`CellList::for_each_neighbour_of`]) in the search's
//! own order and with its own arithmetic, so the sums keep their bits. A pair costs 4
//! bytes (its neighbour's slot in the sorted positions and its periodic image), not the
//! separation and kernel values, which are recomputed from the sorted positions.

use rayon::prelude::*;

/// Particles per chunk of the kept pairs (chunks are filled in parallel).
const CHUNK: usize = 256;
/// Bits of a kept pair's code that hold its periodic image (2 per direction).
const IMAGE_BITS: u32 = 6;

/// One chunk of particles' kept pairs: `code[start[i]..start[i + 1]]` are the pairs of the
/// chunk's `i`-th particle.
#[derive(Clone, Debug, Default)]
struct PairChunk {
    start: Vec<u32>,
    code: Vec<u32>,
}

/// Geometry of the search: the box, which directions are periodic, the search radius.
#[derive(Clone, Debug)]
pub struct CellList<const D: usize> {
    radius: f64,
    /// `Some(L)` for a periodic direction of length `L` starting at `lo`.
    period: [Option<f64>; D],
    lo: [f64; D],
    side: [f64; D],
    ncell: [usize; D],
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    /// Positions in cell order, wrapped into the periodic box.
    spos: Vec<[f64; D]>,
    /// Every periodic direction has at least three cells: images by per-cell shifts.
    fast_images: bool,
    /// Whose pairs each build keeps (empty: none).
    keep: Vec<bool>,
    /// Where each particle stands in `sorted` (kept with the pairs).
    slot_of: Vec<u32>,
    chunks: Vec<PairChunk>,
    /// The kept pairs belong to the last build.
    kept: bool,
}

impl<const D: usize> CellList<D> {
    /// `lo` and `period` describe periodic directions (`period[i] = Some(L)`: positions are
    /// taken modulo `L` from `lo[i]`); other directions adapt to the particles' extent.
    pub fn new(radius: f64, lo: [f64; D], period: [Option<f64>; D]) -> Self {
        Self {
            radius,
            period,
            lo,
            side: [radius; D],
            ncell: [1; D],
            cell_start: Vec::new(),
            sorted: Vec::new(),
            spos: Vec::new(),
            fast_images: false,
            keep: Vec::new(),
            slot_of: Vec::new(),
            chunks: Vec::new(),
            kept: false,
        }
    }

    /// From the next build on, keep the pairs of every particle `i` with `of[i]` (the
    /// points later passes gather at); the others are searched again when asked.
    pub fn keep_pairs(&mut self, of: Vec<bool>) {
        self.keep = of;
        self.kept = false;
    }

    /// Whether builds keep pairs.
    pub fn keeps_pairs(&self) -> bool {
        !self.keep.is_empty()
    }

    /// Bytes the kept pairs take.
    pub fn pair_bytes(&self) -> usize {
        self.chunks
            .iter()
            .map(|c| 4 * (c.start.capacity() + c.code.capacity()))
            .sum::<usize>()
            + 4 * self.slot_of.capacity()
    }

    /// `p` wrapped into the periodic box.
    #[inline]
    fn wrap(&self, p: &[f64; D]) -> [f64; D] {
        let mut q = *p;
        for d in 0..D {
            if let Some(l) = self.period[d] {
                q[d] = self.lo[d] + (q[d] - self.lo[d]).rem_euclid(l);
            }
        }
        q
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Sort the particles into cells: O(N) counting sort.
    pub fn build(&mut self, pos: &[[f64; D]]) {
        for d in 0..D {
            match self.period[d] {
                Some(l) => {
                    let n = ((l / self.radius).floor() as usize).max(1);
                    self.ncell[d] = n;
                    self.side[d] = l / n as f64;
                }
                None => {
                    let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
                    for p in pos {
                        mn = mn.min(p[d]);
                        mx = mx.max(p[d]);
                    }
                    if !mn.is_finite() {
                        mn = 0.0;
                        mx = 0.0;
                    }
                    self.lo[d] = mn;
                    self.side[d] = self.radius;
                    self.ncell[d] = ((mx - mn) / self.radius).floor() as usize + 1;
                }
            }
        }
        let total: usize = self.ncell.iter().product();
        self.cell_start.clear();
        self.cell_start.resize(total + 1, 0);
        let cells: Vec<u32> = pos.iter().map(|p| self.cell_index(p) as u32).collect();
        for &c in &cells {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..total {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        let mut fill = self.cell_start.clone();
        self.sorted.clear();
        self.sorted.resize(pos.len(), 0);
        self.spos.clear();
        self.spos.resize(pos.len(), [0.0; D]);
        for (i, &c) in cells.iter().enumerate() {
            let slot = &mut fill[c as usize];
            self.sorted[*slot as usize] = i as u32;
            self.spos[*slot as usize] = self.wrap(&pos[i]);
            *slot += 1;
        }
        self.fast_images = (0..D).all(|d| self.period[d].is_none() || self.ncell[d] >= 3);
        self.kept = false;
        if !self.keep.is_empty() {
            self.record_pairs();
        }
    }

    /// Search once at every kept particle and store its pairs.
    fn record_pairs(&mut self) {
        let n = self.sorted.len();
        assert!(
            self.keep.len() == n,
            "kept pairs: {} flags for {n} particles",
            self.keep.len()
        );
        assert!(
            n < 1 << (32 - IMAGE_BITS),
            "kept pairs: at most 2^26 particles"
        );
        self.slot_of.clear();
        self.slot_of.resize(n, 0);
        for (k, &i) in self.sorted.iter().enumerate() {
            self.slot_of[i as usize] = k as u32;
        }
        self.chunks
            .resize_with(n.div_ceil(CHUNK), PairChunk::default);
        let mut chunks = std::mem::take(&mut self.chunks);
        let this = &*self;
        chunks.par_iter_mut().enumerate().for_each(|(c, ch)| {
            ch.start.clear();
            ch.code.clear();
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                ch.start.push(ch.code.len() as u32);
                if this.keep[i] {
                    let p = this.spos[this.slot_of[i] as usize];
                    this.visit(&p, |k, image, _, _| {
                        ch.code.push(((k as u32) << IMAGE_BITS) | image)
                    });
                }
            }
            ch.start.push(ch.code.len() as u32);
        });
        self.chunks = chunks;
        self.kept = true;
    }

    /// `f(b, r_ab, |r_ab|^2)` for every neighbour `b` of particle `a` (itself included) at
    /// the positions `pos` of the last build, in [`Self::for_each_neighbour`]'s order and
    /// with its bits: from the kept pairs when the build kept `a`'s, else by a search at
    /// `pos[a]`.
    #[inline]
    pub fn for_each_neighbour_of(
        &self,
        a: usize,
        pos: &[[f64; D]],
        mut f: impl FnMut(usize, [f64; D], f64),
    ) {
        if !(self.kept && self.keep[a]) {
            return self.for_each_neighbour(&pos[a], f);
        }
        let ch = &self.chunks[a / CHUNK];
        let i = a % CHUNK;
        let p = &self.spos[self.slot_of[a] as usize];
        debug_assert!(self.wrap(&pos[a]) == *p, "kept pairs of other positions");
        for &code in &ch.code[ch.start[i] as usize..ch.start[i + 1] as usize] {
            let k = (code >> IMAGE_BITS) as usize;
            let q = &self.spos[k];
            let mut r = [0.0; D];
            if self.fast_images {
                for d in 0..D {
                    let shift = match (code >> (2 * d)) & 3 {
                        1 => -self.period[d].unwrap_or(0.0),
                        2 => self.period[d].unwrap_or(0.0),
                        _ => 0.0,
                    };
                    r[d] = p[d] - (q[d] + shift);
                }
            } else {
                r = self.separation(p, q);
            }
            let mut r2 = 0.0;
            for d in 0..D {
                r2 += r[d] * r[d];
            }
            f(self.sorted[k] as usize, r, r2);
        }
    }

    /// Whether the list has been built at all.
    pub fn is_built(&self) -> bool {
        !self.cell_start.is_empty()
    }

    /// Whether the last [`build`](Self::build) was at these positions (up to the periodic
    /// wrap), so that a query on them needs no new build.
    pub fn is_built_at(&self, pos: &[[f64; D]]) -> bool {
        self.spos.len() == pos.len()
            && self
                .sorted
                .iter()
                .zip(&self.spos)
                .all(|(&i, sp)| self.wrap(&pos[i as usize]) == *sp)
    }

    fn cell_coords(&self, p: &[f64; D]) -> [usize; D] {
        let mut c = [0usize; D];
        for d in 0..D {
            let x = p[d] - self.lo[d];
            let x = match self.period[d] {
                Some(l) => x.rem_euclid(l),
                None => x,
            };
            c[d] = ((x / self.side[d]).floor().max(0.0) as usize).min(self.ncell[d] - 1);
        }
        c
    }

    fn cell_index(&self, p: &[f64; D]) -> usize {
        let c = self.cell_coords(p);
        let mut idx = 0;
        for d in (0..D).rev() {
            idx = idx * self.ncell[d] + c[d];
        }
        idx
    }

    /// Separation `r_a - r_b` by minimum image in the periodic directions.
    #[inline]
    pub fn separation(&self, a: &[f64; D], b: &[f64; D]) -> [f64; D] {
        let mut r = [0.0; D];
        for d in 0..D {
            let mut x = a[d] - b[d];
            if let Some(l) = self.period[d] {
                x -= l * (x / l).round();
            }
            r[d] = x;
        }
        r
    }

    /// Call `f(b, r_ab, |r_ab|^2)` for every particle `b` (itself included) within the
    /// radius of the point `p`, in a fixed order (the positions are those of the last
    /// [`build`](Self::build)).
    #[inline]
    pub fn for_each_neighbour(&self, p: &[f64; D], mut f: impl FnMut(usize, [f64; D], f64)) {
        let p = self.wrap(p);
        self.visit(&p, |k, _, r, r2| f(self.sorted[k] as usize, r, r2));
    }

    /// The search at the wrapped point `p`: `f(slot, image, r, r2)` for every sorted slot
    /// within the radius, `image` the periodic image as 2 bits per direction (0: none, 1:
    /// `-L`, 2: `+L`).
    #[inline]
    fn visit(&self, p: &[f64; D], mut f: impl FnMut(usize, u32, [f64; D], f64)) {
        let c = self.cell_coords(p);
        let r2max = self.radius * self.radius;
        let noff = 3usize.pow(D as u32);
        'offsets: for o in 0..noff {
            let mut code = o;
            let mut idx = 0usize;
            let mut cc = [0usize; D];
            // Where the images of this cell's particles stand, relative to p's box.
            let mut shift = [0.0; D];
            let mut image = 0u32;
            for d in 0..D {
                let off = (code % 3) as isize - 1;
                code /= 3;
                let n = self.ncell[d] as isize;
                let mut x = c[d] as isize + off;
                if let Some(l) = self.period[d] {
                    if n < 3 && off != 0 && (n == 1 || off == 1) {
                        // Too few cells to hold three distinct neighbours: skip duplicates.
                        continue 'offsets;
                    }
                    if x < 0 {
                        shift[d] = -l;
                        image |= 1 << (2 * d);
                    } else if x >= n {
                        shift[d] = l;
                        image |= 2 << (2 * d);
                    }
                    x = x.rem_euclid(n);
                } else if x < 0 || x >= n {
                    continue 'offsets;
                }
                cc[d] = x as usize;
            }
            for d in (0..D).rev() {
                idx = idx * self.ncell[d] + cc[d];
            }
            let (s, e) = (
                self.cell_start[idx] as usize,
                self.cell_start[idx + 1] as usize,
            );
            for k in s..e {
                let q = &self.spos[k];
                let mut r = [0.0; D];
                if self.fast_images {
                    for d in 0..D {
                        r[d] = p[d] - (q[d] + shift[d]);
                    }
                } else {
                    r = self.separation(p, q);
                }
                let mut r2 = 0.0;
                for d in 0..D {
                    r2 += r[d] * r[d];
                }
                if r2 < r2max {
                    f(k, image, r, r2);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn brute<const D: usize>(cl: &CellList<D>, pos: &[[f64; D]], a: usize) -> Vec<usize> {
        let r2max = cl.radius() * cl.radius();
        let mut v: Vec<usize> = (0..pos.len())
            .filter(|&b| {
                cl.separation(&pos[a], &pos[b])
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
                    < r2max
            })
            .collect();
        v.sort();
        v
    }

    fn check<const D: usize>(period: [Option<f64>; D], radius: f64, n: usize, seed: u64) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let pos: Vec<[f64; D]> = (0..n)
            .map(|_| {
                let mut p = [0.0; D];
                for d in 0..D {
                    p[d] = rng.random_range(0.0..1.0) * period[d].unwrap_or(0.7);
                }
                p
            })
            .collect();
        let mut cl = CellList::new(radius, [0.0; D], period);
        cl.build(&pos);
        for a in 0..n {
            let mut got = Vec::new();
            cl.for_each_neighbour(&pos[a], |b, _, _| got.push(b));
            got.sort();
            assert_eq!(got, brute(&cl, &pos, a), "particle {a}");
        }
    }

    #[test]
    fn matches_brute_force_2d_periodic_x() {
        check::<2>([Some(1.0), None], 0.13, 600, 1);
    }

    #[test]
    fn matches_brute_force_3d_fully_periodic() {
        check::<3>([Some(1.0), Some(0.8), Some(1.2)], 0.21, 800, 2);
    }

    /// The kept pairs give what the search gives, bit for bit and in its order, for the
    /// kept particles; the others are searched.
    fn kept_pairs_match_the_search<const D: usize>(period: [Option<f64>; D], radius: f64) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let n = 700;
        let pos: Vec<[f64; D]> = (0..n)
            .map(|_| {
                std::array::from_fn(|d| rng.random_range(-0.1..1.1) * period[d].unwrap_or(0.7))
            })
            .collect();
        let mut cl = CellList::new(radius, [0.0; D], period);
        cl.keep_pairs((0..n).map(|i| i % 5 != 0).collect());
        cl.build(&pos);
        assert!(cl.pair_bytes() > 0);
        for a in 0..n {
            let (mut got, mut want) = (Vec::new(), Vec::new());
            cl.for_each_neighbour_of(a, &pos, |b, r, r2| got.push((b, r, r2)));
            cl.for_each_neighbour(&pos[a], |b, r, r2| want.push((b, r, r2)));
            assert!(!want.is_empty());
            assert_eq!(got, want, "particle {a}");
        }
    }

    #[test]
    fn kept_pairs_match_the_search_in_2d_and_3d() {
        kept_pairs_match_the_search::<2>([Some(1.0), None], 0.13);
        kept_pairs_match_the_search::<3>([Some(1.0), Some(0.8), Some(1.2)], 0.21);
        // Few cells across a period: images by minimum image, not by shifts.
        kept_pairs_match_the_search::<2>([Some(1.0), Some(0.5)], 0.4);
    }

    #[test]
    fn matches_brute_force_with_few_periodic_cells() {
        // Two and one cells across the period: images must not be counted twice.
        check::<2>([Some(1.0), Some(0.5)], 0.4, 300, 3);
        check::<2>([Some(1.0), None], 0.6, 200, 4);
    }
}
