//! Cell-linked lists (cells of side at least the kernel support), periodic directions by
//! minimum image. Queries gather per particle in a fixed order, so parallel sums are the
//! same bit for bit whatever the thread count.
//!
//! A list can also keep every particle's neighbours as its build found them
//! ([`CellList::keep_pairs`]): one search per build, then each further pass over the same
//! positions reads the pairs back ([`CellList::for_each_neighbour_of`], [`Kept`]) in the
//! search's own order and with its own arithmetic,
//! so the sums keep their bits. A pair costs 12 bytes: its neighbour's slot in the sorted
//! positions with its periodic image (4), from which the separation is recomputed, and the
//! kernel's gradient factor `F = W'(r)/r` (8), which the pair forces and the density rate
//! both read.

use rayon::prelude::*;

/// Particles per chunk of the kept pairs (chunks are filled in parallel; a
/// [`PairRecorder`]'s chunk `c` holds particles `c * CHUNK ..`).
pub const CHUNK: usize = 256;
/// Bits of a kept pair's code that hold its periodic image (2 per direction).
const IMAGE_BITS: u32 = 6;

#[cold]
#[inline(never)]
fn not_kept(a: usize) -> ! {
    panic!("the pairs of particle {a} are not kept for this build")
}

/// When a list that keeps pairs records them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeepAt {
    /// In the build: several passes gather at each particle (eddy viscosity, GLM).
    Build,
    /// In the first pass after the build, as it searches ([`CellList::recorder`]): the
    /// pair pass of a laminar splitting, whose only other gather is the density rate.
    FirstPass,
}

/// One chunk of particles' kept pairs: `code[start[i]..start[i + 1]]` (and the same range
/// of `grad`) are the pairs of the chunk's `i`-th particle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairChunk {
    start: Vec<u32>,
    code: Vec<u32>,
    grad: Vec<f64>,
    /// The kernel `W(r)` of each pair, where the list keeps weights too.
    weight: Vec<f64>,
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
    /// The kernel whose gradient factor the kept pairs hold.
    kernel: Option<super::Kernel>,
    keep_at: KeepAt,
    /// The kept pairs hold `W(r)` too ([`Self::keep_weights`]).
    weights: bool,
    /// Where each particle stands in `sorted` (kept with the pairs).
    slot_of: Vec<u32>,
    /// Each particle's cell at the last build (what the counting sort sorted by).
    cell_of: Vec<u32>,
    chunks: Vec<PairChunk>,
    /// The kept pairs belong to the last build.
    kept: bool,
    /// The shift of each periodic image code, per direction: `[0, -L, L]`.
    images: [[f64; 4]; D],
    /// The fewest particles one task of the parallel recording takes (see
    /// `SphSystem`'s `grain`).
    grain: usize,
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
            kernel: None,
            keep_at: KeepAt::Build,
            weights: false,
            slot_of: Vec::new(),
            cell_of: Vec::new(),
            chunks: Vec::new(),
            kept: false,
            images: std::array::from_fn(|d| {
                let l = period[d].unwrap_or(0.0);
                [0.0, -l, l, 0.0]
            }),
            grain: 1,
        }
    }

    /// The fewest particles one task of the parallel recording takes (1: rayon's choice;
    /// every particle: on the caller's thread).
    pub fn set_grain(&mut self, grain: usize) {
        self.grain = grain.max(1);
    }

    /// From the next build on, keep the pairs of every particle `i` with `of[i]` (the
    /// points later passes gather at), with `kernel`'s gradient factor; the others are
    /// searched again when asked.
    pub fn keep_pairs(&mut self, of: Vec<bool>, kernel: super::Kernel, at: KeepAt) {
        self.keep = of;
        self.kernel = Some(kernel);
        self.keep_at = at;
        self.kept = false;
    }

    /// Where pairs are kept at the first pass and this build's are not yet: the chunks the
    /// pass fills as it searches ([`PairChunk::record`], the chunk of particles
    /// `c * CHUNK ..` in order), to be handed back with [`Self::recorded`].
    pub fn recorder(&mut self) -> Option<PairRecorder> {
        if self.keep.is_empty() || self.kept || self.keep_at != KeepAt::FirstPass {
            return None;
        }
        self.prepare_slots();
        let mut chunks = std::mem::take(&mut self.chunks);
        for ch in &mut chunks {
            ch.clear();
        }
        Some(PairRecorder { chunks })
    }

    /// The chunks a first pass filled: the pairs are kept from now until the next build.
    pub fn recorded(&mut self, rec: PairRecorder) {
        self.chunks = rec.chunks;
        self.kept = true;
    }

    /// The kept pairs hold each pair's kernel value `W(r)` too (8 bytes more a pair), for
    /// the kernel means of the GLM (eq. 16), which would otherwise evaluate it again in
    /// each pass.
    pub fn keep_weights(&mut self) {
        self.weights = true;
        self.kept = false;
    }

    /// `f(b, r_ab, F_ab, W_ab)` over the kept pairs of particle `a`, which must be kept
    /// with their weights ([`Self::keep_weights`]).
    #[inline(always)]
    pub fn kept_weighted_pairs_of(&self, a: usize, mut f: impl FnMut(usize, [f64; D], f64, f64)) {
        assert!(self.weights, "the kept pairs hold no weights");
        let ch = &self.chunks[a / CHUNK];
        let start = ch.start[a % CHUNK] as usize;
        let mut k = start;
        self.kept_pairs_of(a, |b, r, _, grad| {
            f(b, r, grad, ch.weight[k]);
            k += 1;
        });
    }

    /// Whether builds keep pairs.
    pub fn keeps_pairs(&self) -> bool {
        !self.keep.is_empty()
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

    /// Sort the particles into cells: O(N) counting sort. Where the kept pairs of the last
    /// build are current but for a few particles that moved within their cells (a wall's
    /// reflection after a step), only the chunks whose pairs can have changed are
    /// searched again ([`Self::update_moved`]): the same pairs, bit for bit, as a full build.
    pub fn build(&mut self, pos: &[[f64; D]]) {
        if self.update_moved(pos) {
            return;
        }
        for d in 0..D {
            match self.period[d] {
                Some(l) => {
                    let n = ((l / self.radius).floor() as usize).max(1);
                    self.ncell[d] = n;
                    self.side[d] = l / n as f64;
                }
                None => {
                    (self.lo[d], self.ncell[d]) = self.bounded_extent(pos, d);
                    self.side[d] = self.radius;
                }
            }
        }
        let total: usize = self.ncell.iter().product();
        self.cell_start.clear();
        self.cell_start.resize(total + 1, 0);
        let mut cells = std::mem::take(&mut self.cell_of);
        cells.clear();
        cells.extend(pos.iter().map(|p| self.cell_index(p) as u32));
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
        self.cell_of = cells;
        self.fast_images = (0..D).all(|d| self.period[d].is_none() || self.ncell[d] >= 3);
        self.kept = false;
        if !self.keep.is_empty() && self.keep_at == KeepAt::Build {
            self.record_pairs();
        }
    }

    /// The build at `pos` when it can reuse the last one's: pairs kept at the build
    /// ([`KeepAt::Build`]) and current, the same extent in every bounded direction, every
    /// particle in its former cell (so the counting sort's order is the former one) and
    /// at most one in 64 moved. The moved particles' sorted positions are replaced and
    /// every chunk holding a moved particle, or a particle within the radius of a moved
    /// one's former or new position, is recorded again: a pair changes only where one of
    /// its particles moved, and a chunk's record reads nothing else. `false` (nothing
    /// changed) where a full build is needed.
    fn update_moved(&mut self, pos: &[[f64; D]]) -> bool {
        if !(self.kept && self.keep_at == KeepAt::Build && self.spos.len() == pos.len()) {
            return false;
        }
        // A step that moved every particle stops at the 65th of 64: no allocation.
        let (limit, mut count) = (pos.len() / 64, 0);
        for (k, &i) in self.sorted.iter().enumerate() {
            if self.wrap(&pos[i as usize]) != self.spos[k] {
                count += 1;
                if count > limit
                    || self.cell_index(&pos[i as usize]) as u32 != self.cell_of[i as usize]
                {
                    return false;
                }
            }
        }
        if count == 0 {
            return true;
        }
        if (0..D).any(|d| {
            self.period[d].is_none() && self.bounded_extent(pos, d) != (self.lo[d], self.ncell[d])
        }) {
            return false;
        }
        let moved: Vec<(usize, [f64; D])> = (0..self.sorted.len())
            .filter_map(|k| {
                let w = self.wrap(&pos[self.sorted[k] as usize]);
                (w != self.spos[k]).then_some((k, w))
            })
            .collect();
        let mut stale = vec![false; self.chunks.len()];
        for &(k, w) in &moved {
            let old = std::mem::replace(&mut self.spos[k], w);
            stale[self.sorted[k] as usize / CHUNK] = true;
            for p in [old, w] {
                // Every slot near either position, the moved ones' new positions counted.
                self.visit(&p, |j, _, _, _| {
                    stale[self.sorted[j] as usize / CHUNK] = true
                });
            }
        }
        let mut chunks = std::mem::take(&mut self.chunks);
        for (c, ch) in chunks.iter_mut().enumerate().filter(|(c, _)| stale[*c]) {
            self.record_chunk(c, ch);
        }
        self.chunks = chunks;
        true
    }

    /// Where a bounded direction `d` starts (the lowest particle) and its number of cells
    /// of side `radius`.
    fn bounded_extent(&self, pos: &[[f64; D]], d: usize) -> (f64, usize) {
        let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in pos {
            mn = mn.min(p[d]);
            mx = mx.max(p[d]);
        }
        if !mn.is_finite() {
            mn = 0.0;
            mx = 0.0;
        }
        (mn, ((mx - mn) / self.radius).floor() as usize + 1)
    }

    /// Search at every kept particle of chunk `c` (particles `c * CHUNK ..`) and store its
    /// pairs in `ch`.
    fn record_chunk(&self, c: usize, ch: &mut PairChunk) {
        let kernel = self.kernel.expect("kept pairs have a kernel");
        ch.clear();
        for i in c * CHUNK..((c + 1) * CHUNK).min(self.sorted.len()) {
            if self.keep[i] {
                ch.record(self, i, &kernel, |_, _, _, _| {});
            } else {
                ch.skip();
            }
        }
    }

    /// `slot_of` for the kept pairs, and as many chunks as they need.
    fn prepare_slots(&mut self) {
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
    }

    /// Search once at every kept particle and store its pairs.
    fn record_pairs(&mut self) {
        self.prepare_slots();
        let mut chunks = std::mem::take(&mut self.chunks);
        let this = &*self;
        let grain = self.grain.div_ceil(CHUNK);
        chunks
            .par_iter_mut()
            .with_min_len(grain)
            .enumerate()
            .for_each(|(c, ch)| this.record_chunk(c, ch));
        self.chunks = chunks;
        self.kept = true;
    }

    /// `f(b, r_ab, |r_ab|^2)` for every neighbour `b` of particle `a` (itself included) at
    /// the positions `pos` of the last build, in [`Self::for_each_neighbour`]'s order and
    /// with its bits: from the kept pairs when the build kept `a`'s, else by a search at
    /// `pos[a]`.
    #[inline(always)]
    pub fn for_each_neighbour_of(
        &self,
        a: usize,
        pos: &[[f64; D]],
        mut f: impl FnMut(usize, [f64; D], f64),
    ) {
        if !self.has_pairs_of(a) {
            return self.search_neighbours(&pos[a], &mut f);
        }
        debug_assert!(
            self.wrap(&pos[a]) == self.spos[self.slot_of[a] as usize],
            "kept pairs of other positions"
        );
        self.kept_pairs_of(a, |b, r, r2, _| f(b, r, r2));
    }

    /// The search where no pairs are kept, out of line: a pass's closure is then inlined
    /// once, into the loop over kept pairs.
    #[cold]
    #[inline(never)]
    fn search_neighbours(&self, p: &[f64; D], f: &mut dyn FnMut(usize, [f64; D], f64)) {
        self.for_each_neighbour(p, f);
    }

    /// Whether the last build's pairs are kept (of the particles [`Self::keep_pairs`] named).
    #[inline]
    pub fn has_pairs(&self) -> bool {
        self.kept
    }

    /// Whether the last build's pairs of particle `a` are kept.
    #[inline]
    pub fn has_pairs_of(&self, a: usize) -> bool {
        self.kept && self.keep[a]
    }

    /// `f(b, r_ab, |r_ab|^2, F_ab)` over the kept pairs of particle `a` (at the positions
    /// of the last build), which must be kept ([`Self::has_pairs_of`]). A hot pass calls
    /// this (through [`Kept`]) rather than [`Self::for_each_neighbour_of`], whose search
    /// fallback is a second call of `f`: with one, its body is inlined into the loop.
    #[inline(always)]
    pub fn kept_pairs_of(&self, a: usize, mut f: impl FnMut(usize, [f64; D], f64, f64)) {
        if !self.has_pairs_of(a) {
            not_kept(a);
        }
        let ch = &self.chunks[a / CHUNK];
        let i = a % CHUNK;
        let p = &self.spos[self.slot_of[a] as usize];
        let range = ch.start[i] as usize..ch.start[i + 1] as usize;
        for (&code, &grad) in ch.code[range.clone()].iter().zip(&ch.grad[range]) {
            let k = (code >> IMAGE_BITS) as usize;
            let shift = std::array::from_fn(|d| self.images[d][((code >> (2 * d)) & 3) as usize]);
            let (r, r2) = self.offset(p, &self.spos[k], &shift);
            f(self.sorted[k] as usize, r, r2, grad);
        }
    }

    /// `r = p - q` for the image of `q` shifted by `shift` (by minimum image where a
    /// periodic direction has too few cells for shifts), and `|r|^2`: the one place the
    /// search and the kept pairs form a separation, so both give the same bits.
    #[inline(always)]
    fn offset(&self, p: &[f64; D], q: &[f64; D], shift: &[f64; D]) -> ([f64; D], f64) {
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
        (r, r2)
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
    #[inline(always)]
    pub fn for_each_neighbour(&self, p: &[f64; D], mut f: impl FnMut(usize, [f64; D], f64)) {
        let p = self.wrap(p);
        self.visit(&p, |k, _, r, r2| f(self.sorted[k] as usize, r, r2));
    }

    /// The search at the wrapped point `p`: `f(slot, image, r, r2)` for every sorted slot
    /// within the radius, `image` the periodic image as 2 bits per direction (0: none, 1:
    /// `-L`, 2: `+L`).
    #[inline(always)]
    fn visit(&self, p: &[f64; D], mut f: impl FnMut(usize, u32, [f64; D], f64)) {
        let c = self.cell_coords(p);
        let r2max = self.radius * self.radius;
        let noff = 3usize.pow(D as u32);
        'offsets: for o in 0..noff {
            let mut code = o;
            let mut idx = 0usize;
            let mut cc = [0usize; D];
            // Where the images of this cell's particles stand, relative to p's box
            // (`images[d][code]`, the code kept with a pair).
            let mut image = 0u32;
            for d in 0..D {
                let off = (code % 3) as isize - 1;
                code /= 3;
                let n = self.ncell[d] as isize;
                let mut x = c[d] as isize + off;
                if self.period[d].is_some() {
                    if n < 3 && off != 0 && (n == 1 || off == 1) {
                        // Too few cells to hold three distinct neighbours: skip duplicates.
                        continue 'offsets;
                    }
                    if x < 0 {
                        image |= 1 << (2 * d);
                    } else if x >= n {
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
            let shift = std::array::from_fn(|d| self.images[d][((image >> (2 * d)) & 3) as usize]);
            for k in s..e {
                let (r, r2) = self.offset(p, &self.spos[k], &shift);
                if r2 < r2max {
                    f(k, image, r, r2);
                }
            }
        }
    }
}

/// The chunks of pairs a first pass fills ([`CellList::recorder`]).
pub struct PairRecorder {
    chunks: Vec<PairChunk>,
}

impl PairRecorder {
    /// The chunks, each with its index `c` (particles `c * CHUNK ..`).
    pub fn chunks_mut(&mut self) -> &mut [PairChunk] {
        &mut self.chunks
    }
}

/// The pairs of one particle as a pass visits them: `each(f)` calls `f(b, r_ab,
/// |r_ab|^2, F_ab)` for every neighbour `b` (itself included), in the search's order.
pub trait Around<const D: usize> {
    fn each(self, f: impl FnMut(usize, [f64; D], f64, f64));
}

/// Particle `a`'s kept pairs ([`CellList::kept_pairs_of`]).
pub struct Kept<'c, const D: usize> {
    pub cells: &'c CellList<D>,
    pub a: usize,
}

impl<const D: usize> Around<D> for Kept<'_, D> {
    #[inline(always)]
    fn each(self, f: impl FnMut(usize, [f64; D], f64, f64)) {
        self.cells.kept_pairs_of(self.a, f)
    }
}

/// The pairs of the point `p` by a search of the last build, with `kernel`'s `F`.
pub struct Search<'c, const D: usize> {
    pub cells: &'c CellList<D>,
    pub p: &'c [f64; D],
    pub kernel: &'c super::Kernel,
}

impl<const D: usize> Around<D> for Search<'_, D> {
    #[inline(always)]
    fn each(self, mut f: impl FnMut(usize, [f64; D], f64, f64)) {
        let kernel = self.kernel;
        self.cells.for_each_neighbour(self.p, |b, r, r2| {
            f(b, r, r2, kernel.grad_factor(r2.sqrt()))
        })
    }
}

/// Particle `a`'s pairs by a search that a first pass records ([`PairChunk::record`]).
pub struct Recording<'c, const D: usize> {
    pub chunk: &'c mut PairChunk,
    pub cells: &'c CellList<D>,
    pub a: usize,
    pub kernel: &'c super::Kernel,
}

impl<const D: usize> Around<D> for Recording<'_, D> {
    #[inline(always)]
    fn each(self, f: impl FnMut(usize, [f64; D], f64, f64)) {
        self.chunk.record(self.cells, self.a, self.kernel, f)
    }
}

impl PairChunk {
    /// The chunk's next particle has no pairs kept (a pass that does not gather there).
    pub fn skip(&mut self) {
        self.start.push(self.code.len() as u32);
    }

    fn clear(&mut self) {
        self.start.clear();
        self.code.clear();
        self.grad.clear();
        self.weight.clear();
        self.start.push(0);
    }

    /// The search at particle `a` (the chunk's next one, in order) with `f(b, r, r2, F)` on
    /// every neighbour, keeping its pairs when the list keeps `a`'s.
    #[inline(always)]
    pub fn record<const D: usize>(
        &mut self,
        cells: &CellList<D>,
        a: usize,
        kernel: &super::Kernel,
        mut f: impl FnMut(usize, [f64; D], f64, f64),
    ) {
        debug_assert_eq!(self.start.len() - 1, a % CHUNK, "particles out of order");
        let keep = cells.keep[a];
        let weights = cells.weights;
        let p = cells.spos[cells.slot_of[a] as usize];
        cells.visit(&p, |k, image, r, r2| {
            let dist = r2.sqrt();
            let g = kernel.grad_factor(dist);
            if keep {
                self.code.push(((k as u32) << IMAGE_BITS) | image);
                self.grad.push(g);
                if weights {
                    self.weight.push(kernel.w(dist));
                }
            }
            f(cells.sorted[k] as usize, r, r2, g);
        });
        self.start.push(self.code.len() as u32);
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
        let kernel = crate::sph::Kernel::new(crate::sph::KernelKind::WendlandC2, radius / 2.0, D);
        let keep: Vec<bool> = (0..n).map(|i| i % 5 != 0).collect();
        for at in [KeepAt::Build, KeepAt::FirstPass] {
            let mut cl = CellList::new(radius, [0.0; D], period);
            cl.keep_pairs(keep.clone(), kernel, at);
            cl.keep_weights();
            cl.build(&pos);
            // A first pass records as it searches, and sees what the search sees.
            if let Some(mut rec) = cl.recorder() {
                assert_eq!(at, KeepAt::FirstPass);
                for (c, chunk) in rec.chunks_mut().iter_mut().enumerate() {
                    for a in c * CHUNK..((c + 1) * CHUNK).min(n) {
                        let mut got = Vec::new();
                        chunk.record(&cl, a, &kernel, |b, r, r2, f| got.push((b, r, r2, f)));
                        let mut want = Vec::new();
                        cl.for_each_neighbour(&pos[a], |b, r, r2| {
                            want.push((b, r, r2, kernel.grad_factor(r2.sqrt())))
                        });
                        assert_eq!(got, want, "first pass, particle {a}");
                    }
                }
                cl.recorded(rec);
            }
            assert!(cl.has_pairs() && cl.recorder().is_none());
            for a in 0..n {
                assert_eq!(cl.has_pairs_of(a), keep[a]);
                let (mut got, mut want, mut pairs) = (Vec::new(), Vec::new(), Vec::new());
                cl.for_each_neighbour_of(a, &pos, |b, r, r2| got.push((b, r, r2)));
                cl.for_each_neighbour(&pos[a], |b, r, r2| {
                    want.push((b, r, r2));
                    pairs.push((b, r, r2, kernel.grad_factor(r2.sqrt())));
                });
                assert!(!want.is_empty());
                assert_eq!(got, want, "{at:?}, particle {a}");
                let mut got = Vec::new();
                let p = &pos[a];
                Search {
                    cells: &cl,
                    p,
                    kernel: &kernel,
                }
                .each(|b, r, r2, f| got.push((b, r, r2, f)));
                assert_eq!(got, pairs, "{at:?}, particle {a}");
                if keep[a] {
                    let mut got = Vec::new();
                    Kept { cells: &cl, a }.each(|b, r, r2, f| got.push((b, r, r2, f)));
                    assert_eq!(got, pairs, "{at:?}, particle {a}");
                    let mut got = Vec::new();
                    cl.kept_weighted_pairs_of(a, |b, r, f, w| got.push((b, r, f, w)));
                    let want: Vec<_> = pairs
                        .iter()
                        .map(|&(b, r, r2, f)| (b, r, f, kernel.w(r2.sqrt())))
                        .collect();
                    assert_eq!(got, want, "{at:?}, particle {a}");
                }
            }
            // A new build at other positions forgets the old pairs.
            let moved: Vec<[f64; D]> = pos.iter().map(|p| p.map(|x| x * 0.99)).collect();
            cl.build(&moved);
            assert_eq!(cl.has_pairs(), at == KeepAt::Build);
        }
    }

    /// A build after a few particles moved within their cells (as a wall's reflection
    /// moves them) keeps what a full build would: the same sorted positions and the same
    /// kept pairs, bit for bit; a particle that changes cell makes it a full build.
    fn a_few_moved_particles_give_the_full_builds_pairs<const D: usize>(
        period: [Option<f64>; D],
        radius: f64,
    ) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let n = 900;
        let pos: Vec<[f64; D]> = (0..n)
            .map(|_| std::array::from_fn(|d| rng.random_range(0.0..1.0) * period[d].unwrap_or(0.7)))
            .collect();
        let kernel = crate::sph::Kernel::new(crate::sph::KernelKind::WendlandC2, radius / 2.0, D);
        let keep: Vec<bool> = (0..n).map(|i| i % 7 != 0).collect();
        let mut cl = CellList::new(radius, [0.0; D], period);
        cl.keep_pairs(keep.clone(), kernel, KeepAt::Build);
        cl.keep_weights();
        cl.build(&pos);
        let mut moved = pos.clone();
        for step in 0..4 {
            // Small moves of a few particles (one of them, in the last round, across a
            // periodic boundary or out of its cell).
            for _ in 0..5 {
                let i = rng.random_range(0..n);
                for d in 0..D {
                    moved[i][d] += rng.random_range(-1e-4..1e-4);
                }
            }
            if step == 3 {
                moved[3][0] += 0.5 * radius;
            }
            cl.build(&moved);
            let mut full = CellList::new(radius, [0.0; D], period);
            full.keep_pairs(keep.clone(), kernel, KeepAt::Build);
            full.keep_weights();
            full.build(&moved);
            assert_eq!(cl.sorted, full.sorted, "step {step}");
            assert_eq!(cl.spos, full.spos, "step {step}");
            assert_eq!(cl.chunks, full.chunks, "step {step}");
            assert!(cl.has_pairs() && cl.is_built_at(&moved));
        }
    }

    #[test]
    fn a_few_moved_particles_give_the_full_builds_pairs_in_2d_and_3d() {
        a_few_moved_particles_give_the_full_builds_pairs::<2>([Some(1.0), None], 0.13);
        a_few_moved_particles_give_the_full_builds_pairs::<3>([Some(1.0), Some(0.8), None], 0.21);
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
