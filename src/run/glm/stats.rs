//! Profiles of a GLM channel ensemble (docs/output.md): per output and member, bin means
//! over x of the velocity, the Reynolds stress (fluctuations about the ensemble's mean
//! profile interpolated to each particle's own height), the closure's k, eps and C0, and
//! the near-wall friction velocity; then means and standard errors across members.

use crate::closure::M3;
use crate::run::channel::profiles::Bins;
use crate::sph::langevin::SlabMean;
use crate::sph::{ParticleKind, SphSystem};

/// One member's bin means at one output.
#[derive(Clone, Debug, Default)]
pub struct MemberProfile {
    pub u: Vec<f64>,
    pub stress: Vec<M3>,
    /// The k, eps and C0 the closure used (its last evaluation).
    pub k_closure: Vec<f64>,
    pub eps: Vec<f64>,
    pub c0: Vec<f64>,
    /// The fraction of the bin's particles whose C0 is zero (clipped, `model.c0_clip`).
    pub c0_clipped: Vec<f64>,
    /// Mean `u*` of the near-wall particles, lower and upper wall.
    pub u_star: [f64; 2],
    /// Mean streamwise velocity of all fluid particles.
    pub bulk: f64,
    /// Streamwise acceleration by the wall particles ([`SphSystem::wall_acceleration`])
    /// per unit mass at each bin: the bin's sum over the count of a uniform bin (the
    /// member's fluid particles over the bins), so that [`force_stress`] integrates it.
    pub wall_accel: Vec<f64>,
    /// The streamwise Langevin drift `G (u - <u>)` per unit mass at each bin, normalised
    /// as `wall_accel`: what the mean operator leaves of momentum (zero for a mean that
    /// is the mean of the particles it acts on).
    pub drift_accel: Vec<f64>,
}

/// The per-bin streamwise mean of all members' fluid particles.
fn ensemble_u<const D: usize>(bins: &Bins, members: &[(&SphSystem<D>, &[f64])]) -> Vec<f64> {
    let mut s = vec![(0.0, 0usize); bins.count];
    for (sys, y) in members {
        let (pos, vel, _) = sys.unpack(y);
        for i in 0..sys.n() {
            if sys.kind[i] == ParticleKind::Fluid {
                let b = bins.of(pos[i][1]);
                s[b].0 += vel[i][0];
                s[b].1 += 1;
            }
        }
    }
    s.iter()
        .map(|(u, n)| if *n > 0 { u / *n as f64 } else { f64::NAN })
        .collect()
}

/// `dU/dy` of bin means at the centres: central differences, one-sided at the ends.
pub fn gradient(u: &[f64], dy: f64) -> Vec<f64> {
    let n = u.len();
    (0..n)
        .map(|b| match b {
            0 => (u[1] - u[0]) / dy,
            _ if b == n - 1 => (u[n - 1] - u[n - 2]) / dy,
            _ => (u[b + 1] - u[b - 1]) / (2.0 * dy),
        })
        .collect()
}

/// The slab mean across all members: `U` per bin, its gradient, and the Reynolds stress
/// of the fluctuations about `U` interpolated to each particle's height (with `log_wall`,
/// [`SlabMean::log_wall`], between a wall and its first centre).
pub fn slab_mean<const D: usize>(
    bins: &Bins,
    members: &[(&SphSystem<D>, &[f64])],
    log_wall: bool,
) -> SlabMean {
    let u = ensemble_u(bins, members);
    let mut slab = SlabMean {
        bin_width: bins.width,
        dudy: gradient(&u, bins.width),
        u,
        stress: vec![[[0.0; 3]; 3]; bins.count],
        accel_y: Vec::new(),
        log_wall,
    };
    let mut sums = vec![([[0.0; 3]; 3], 0usize); bins.count];
    for (sys, y) in members {
        let (pos, vel, _) = sys.unpack(y);
        let w = sys.w_prime(y);
        for i in 0..sys.n() {
            if sys.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let f = fluctuation(&slab, pos[i][1], &sys.velocity3(vel, w, i));
            let s = &mut sums[bins.of(pos[i][1])];
            add_outer(&mut s.0, &f);
            s.1 += 1;
        }
    }
    slab.stress = sums
        .iter()
        .map(|(r, n)| r.map(|row| row.map(|v| v / (*n).max(1) as f64)))
        .collect();
    slab
}

/// The mean-field pressure of the slab (`model.pressure = "slab"`): every member's fluid
/// particles deposited on the bin centres with the linear weights of [`SlabMean::node`]
/// (so the estimate moves continuously with the particles) give the mean density
/// [`slab_density`]; a linear equation of state `P = c^2 (rho - rho_0)` with the sound
/// speed `c` given; and `-(1/rho) dP/dy` at the centres (central differences, one-sided at
/// the outer centres) is the acceleration of every particle at that height: the mean
/// pressure gradient of the Reynolds equation (eq. 11), which balances `d<v'v'>/dy` and
/// holds the particles' mean density uniform, without acting between particles.
pub fn slab_pressure_acceleration<const D: usize>(
    bins: &Bins,
    members: &[(&SphSystem<D>, &[f64])],
    sound_speed: f64,
) -> Vec<f64> {
    let heights = members.iter().flat_map(|(sys, y)| {
        let (pos, _, _) = sys.unpack(y);
        (0..sys.n())
            .filter(|&i| sys.kind[i] == ParticleKind::Fluid)
            .map(move |i| pos[i][1])
    });
    let y_p = members.first().map_or(0.0, |(sys, _)| sys.p.reflect_at);
    let rel = slab_density(bins, y_p, heights);
    let c2 = sound_speed * sound_speed;
    gradient(&rel, bins.width)
        .iter()
        .zip(&rel)
        .map(|(g, r)| -c2 * g / r.max(1e-3))
        .collect()
}

/// The mean density `rho / rho_0` at the bin centres of particles at `heights`: each
/// deposited on the two nearest centres with linear weights (clamped beyond the outer
/// centres, [`SlabMean::node`]), against what a density uniform over the fluid's extent
/// `[y_p, W - y_p]` deposits on each node ([`node_catchment`]). An outer node collects
/// less than an inner one (its half hat and the clamped strip `[y_p, dy/2]`: `1 - y_p/dy`
/// of an inner node's share), so each node is normalised by its own catchment: a uniform
/// density is 1 at every node, ends included.
pub fn slab_density(bins: &Bins, y_p: f64, heights: impl Iterator<Item = f64>) -> Vec<f64> {
    let nb = bins.count;
    let mut deposit = vec![0.0f64; nb];
    let mut count = 0usize;
    for y in heights {
        let (node, f) = SlabMean::node(y, bins.width, nb);
        deposit[node] += 1.0 - f;
        deposit[(node + 1).min(nb - 1)] += f;
        count += 1;
    }
    let extent = bins.count as f64 * bins.width - 2.0 * y_p;
    let per_length = count as f64 / extent;
    deposit
        .iter()
        .enumerate()
        .map(|(b, d)| d / (per_length * node_catchment(bins, y_p, b)))
        .collect()
}

/// The length of `[y_p, W - y_p]` that node `b` collects from a uniform density: the
/// integral of its deposit weight (a hat of half-width `dy` about its centre, held at 1
/// beyond an outer centre) over the fluid's extent.
pub fn node_catchment(bins: &Bins, y_p: f64, b: usize) -> f64 {
    let (nb, dy) = (bins.count, bins.width);
    let (lo, hi) = (y_p, nb as f64 * dy - y_p);
    let c = (b as f64 + 0.5) * dy;
    // The hat's integral from its left end to `c + t dy`, in units of dy.
    let cum = |t: f64| match t {
        _ if t <= -1.0 => 0.0,
        _ if t <= 0.0 => 0.5 * (t + 1.0).powi(2),
        _ if t <= 1.0 => 1.0 - 0.5 * (1.0 - t).powi(2),
        _ => 1.0,
    };
    let (tl, th) = ((lo - c) / dy, (hi - c) / dy);
    let mut len = dy * (cum(th) - cum(tl));
    if nb > 1 && b == 0 {
        // The left half of the hat is replaced by the flat strip below the centre.
        len += (c.min(hi) - lo).max(0.0) - dy * (cum(th.min(0.0)) - cum(tl.min(0.0)));
    }
    if nb > 1 && b == nb - 1 {
        len += (hi - c.max(lo)).max(0.0) - dy * (cum(th.max(0.0)) - cum(tl.max(0.0)));
    }
    len
}

/// `u` less the mean profile at height `y` (the mean has no cross-stream component).
fn fluctuation(mean: &SlabMean, y: f64, u: &[f64; 3]) -> [f64; 3] {
    let (um, _, _) = mean.at(y);
    [u[0] - um, u[1], u[2]]
}

fn add_outer(r: &mut M3, f: &[f64; 3]) {
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += f[i] * f[j];
        }
    }
}

/// Values per bin of [`MemberSums`]: the count; `sum u_j` (3); `sum u_j u_k` (6: 00, 01, 02,
/// 11, 12, 22); `sum k`, `sum eps`, `sum C0` of the closure; then for each of the two
/// interpolation intervals a particle of the bin can fall in (between centres `b - 1, b`
/// and `b, b + 1`), with `f` its weight on the upper centre: `sum (1-f)^2`, `sum f (1-f)`,
/// `sum f^2`, `sum (1-f) u_j` (3), `sum f u_j` (3); the sum of the streamwise acceleration
/// by the wall particles; the sum of the streamwise Langevin drift `G (u - <u>)`; the
/// count of particles whose C0 is zero (clipped, `model.c0_clip`).
pub const BIN_SUMS: usize = 34;
/// Values per member and output besides the bins: `sum u*`, count, lower then upper wall;
/// `sum u`, count over all fluid particles.
pub const TAIL_SUMS: usize = 6;

/// One member's sums at one output, from which its profile about any mean profile follows
/// exactly ([`profiles`]): a run and a merge of its shards compute the statistics from
/// these, in member order, so they are the same bits.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MemberSums {
    pub bins: Vec<[f64; BIN_SUMS]>,
    pub tail: [f64; TAIL_SUMS],
}

impl MemberSums {
    /// Values per member and output, flattened ([`MemberSums::flat`]).
    pub fn len(nb: usize) -> usize {
        BIN_SUMS * nb + TAIL_SUMS
    }

    pub fn flat(&self) -> impl Iterator<Item = f64> + '_ {
        self.bins.iter().flatten().chain(&self.tail).copied()
    }

    /// From [`MemberSums::flat`]'s values for `nb` bins.
    pub fn from_flat(nb: usize, v: &[f64]) -> Self {
        assert_eq!(v.len(), Self::len(nb), "member sums of another bin count");
        Self {
            bins: v[..BIN_SUMS * nb]
                .chunks_exact(BIN_SUMS)
                .map(|c| c.try_into().expect("BIN_SUMS values"))
                .collect(),
            tail: v[BIN_SUMS * nb..].try_into().expect("TAIL_SUMS values"),
        }
    }
}

/// Index of `u_j u_k` (`j <= k`) among the six products.
const fn pair(j: usize, k: usize) -> usize {
    [[0, 1, 2], [1, 3, 4], [2, 4, 5]][j][k]
}

/// One member's sums at an output (its fluid particles' velocities, `w'` in 2-D, the
/// closure's last coefficients and the near-wall `u*`).
pub fn member_sums<const D: usize>(bins: &Bins, sys: &SphSystem<D>, y: &[f64]) -> MemberSums {
    let nb = bins.count;
    let (pos, vel, _) = sys.unpack(y);
    let w = sys.w_prime(y);
    let mut s = MemberSums {
        bins: vec![[0.0; BIN_SUMS]; nb],
        tail: [0.0; TAIL_SUMS],
    };
    let half = 0.5 * bins.width * nb as f64;
    let drifts = sys.langevin_drifts(y);
    for i in 0..sys.n() {
        if sys.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let yi = pos[i][1];
        let b = bins.of(yi);
        let u = sys.velocity3(vel, w, i);
        let c = &sys.fields.coef[i];
        let (node, f) = SlabMean::node(yi, bins.width, nb);
        // The interval this particle's mean is interpolated in: 0 for (b - 1, b), 1 for (b, b + 1).
        let side = node + 1 - b;
        debug_assert!(side <= 1, "bin {b}, node {node}");
        let r = &mut s.bins[b];
        r[0] += 1.0;
        for j in 0..3 {
            r[1 + j] += u[j];
            for k in j..3 {
                r[4 + pair(j, k)] += u[j] * u[k];
            }
        }
        r[10] += c.k;
        r[11] += c.eps;
        r[12] += c.c0;
        let o = 13 + 9 * side;
        let g = 1.0 - f;
        r[o] += g * g;
        r[o + 1] += f * g;
        r[o + 2] += f * f;
        for j in 0..3 {
            r[o + 3 + j] += g * u[j];
            r[o + 6 + j] += f * u[j];
        }
        r[31] += sys.wall_acceleration(i, y)[0];
        r[32] += drifts[i][0];
        r[33] += f64::from(u8::from(c.c0 == 0.0));
        let us = sys.fields.u_star[i];
        if !us.is_nan() {
            let k = 2 * usize::from(yi > half);
            s.tail[k] += us;
            s.tail[k + 1] += 1.0;
        }
        s.tail[4] += u[0];
        s.tail[5] += 1.0;
    }
    s
}

/// The ensemble's mean streamwise velocity per bin, from every member's sums in order.
pub fn ensemble_profile(frame: &[MemberSums]) -> Vec<f64> {
    let nb = frame.first().map_or(0, |s| s.bins.len());
    (0..nb)
        .map(|b| {
            let (u, n) = frame
                .iter()
                .fold((0.0, 0.0), |(u, n), s| (u + s.bins[b][1], n + s.bins[b][0]));
            if n > 0.0 {
                u / n
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// Every member's profile at one output: bin means, and the Reynolds stress of the
/// fluctuations about the ensemble's mean profile interpolated linearly between bin
/// centres to each particle's own height (as [`SlabMean::at`]), expanded in the sums.
pub fn profiles(frame: &[MemberSums]) -> Vec<MemberProfile> {
    let um = ensemble_profile(frame);
    frame.iter().map(|s| member_profile(s, &um)).collect()
}

fn member_profile(s: &MemberSums, um: &[f64]) -> MemberProfile {
    let nb = s.bins.len();
    let mut p = MemberProfile {
        u: vec![0.0; nb],
        stress: vec![[[0.0; 3]; 3]; nb],
        k_closure: vec![0.0; nb],
        eps: vec![0.0; nb],
        c0: vec![0.0; nb],
        c0_clipped: vec![0.0; nb],
        wall_accel: vec![0.0; nb],
        drift_accel: vec![0.0; nb],
        ..Default::default()
    };
    let uniform = s.bins.iter().map(|r| r[0]).sum::<f64>().max(1.0) / nb as f64;
    for (b, r) in s.bins.iter().enumerate() {
        p.wall_accel[b] = r[31] / uniform;
        p.drift_accel[b] = r[32] / uniform;
        let n = r[0].max(1.0);
        p.u[b] = r[1] / n;
        p.k_closure[b] = r[10] / n;
        p.eps[b] = r[11] / n;
        p.c0[b] = r[12] / n;
        p.c0_clipped[b] = r[33] / n;
        // sum f_0 f_j = sum u_0 u_j - sum U u_j (j > 0), and for j = 0 also + sum U^2,
        // with U = (1 - f) U_i + f U_{i+1} on each interval.
        let mut uu = [0.0; 3];
        let mut u2 = 0.0;
        for side in 0..2 {
            let o = 13 + 9 * side;
            if r[o] == 0.0 && r[o + 1] == 0.0 && r[o + 2] == 0.0 {
                continue; // no particle on this side (and perhaps no centre there)
            }
            let (lo, hi) = (um[b + side - 1], um[b + side]);
            for (j, x) in uu.iter_mut().enumerate() {
                *x += lo * r[o + 3 + j] + hi * r[o + 6 + j];
            }
            u2 += lo * lo * r[o] + 2.0 * lo * hi * r[o + 1] + hi * hi * r[o + 2];
        }
        let mut m = [[0.0; 3]; 3];
        for j in 0..3 {
            for k in j..3 {
                let mut v = r[4 + pair(j, k)];
                if j == 0 {
                    v -= uu[k];
                    if k == 0 {
                        v += u2 - uu[0];
                    }
                }
                m[j][k] = v / n;
                m[k][j] = m[j][k];
            }
        }
        p.stress[b] = m;
    }
    let t = &s.tail;
    let mean = |sum: f64, n: f64| if n > 0.0 { sum / n } else { f64::NAN };
    p.u_star = [mean(t[0], t[1]), mean(t[2], t[3])];
    p.bulk = t[4] / t[5].max(1.0);
    p
}

/// The shear stress a streamwise force per unit mass `f` (`accel`, constant over each of
/// the bins of `width` that tile `0..2e`) takes out of the fluid, at each bin centre:
/// `int_e^y f dy'`. The steady mean momentum balance `0 = F + d tau/dy + f`, integrated
/// from the centreline (where the stress `tau` vanishes), gives
/// `tau + int_e^y f = u*^2 (1 - y/e)` with `u*^2 = F e`: the term that closes the budget
/// where the wall acts inside the fluid (its particles' pair forces, `f_w`) or the mean
/// operator leaves momentum (`f_L`); zero where there is no such force.
pub fn force_stress(accel: &[f64], width: f64) -> Vec<f64> {
    let nb = accel.len();
    let e = 0.5 * nb as f64;
    (0..nb)
        .map(|b| {
            let y = b as f64 + 0.5;
            let (lo, hi, sign) = if y < e { (y, e, -1.0) } else { (e, y, 1.0) };
            let covered: f64 = accel
                .iter()
                .enumerate()
                .map(|(k, f)| {
                    let overlap = (hi.min(k as f64 + 1.0) - lo.max(k as f64)).max(0.0);
                    f * overlap
                })
                .sum();
            sign * covered * width
        })
        .collect()
}

/// The quantities of a profile, by their `/profiles/` names; the stress is stored whole.
pub type Get = fn(&MemberProfile, usize) -> f64;

pub fn scalars() -> Vec<(&'static str, Get)> {
    vec![
        ("u", |p, b| p.u[b]),
        ("k", |p, b| {
            0.5 * (p.stress[b][0][0] + p.stress[b][1][1] + p.stress[b][2][2])
        }),
        ("k_closure", |p, b| p.k_closure[b]),
        ("epsilon", |p, b| p.eps[b]),
        ("c0", |p, b| p.c0[b]),
        ("c0_clipped", |p, b| p.c0_clipped[b]),
        ("shear_stress/turbulent", |p, b| -p.stress[b][0][1]),
    ]
}

/// Mean and SE across members of `get` per bin (SE NaN for one member).
pub fn across(
    members: &[&MemberProfile],
    nb: usize,
    get: impl Fn(&MemberProfile, usize) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    (0..nb)
        .map(|b| {
            let x: Vec<f64> = members.iter().map(|p| get(p, b)).collect();
            crate::ensemble::mean_se(&x)
        })
        .unzip()
}

/// Each member's time average over `frames` (outputs x members), as one profile per member.
pub fn time_average(frames: &[&Vec<MemberProfile>]) -> Vec<MemberProfile> {
    let m = frames.first().map_or(0, |f| f.len());
    let n = frames.len().max(1) as f64;
    (0..m)
        .map(|k| {
            let first = &frames[0][k];
            let nb = first.u.len();
            let avg = |get: &dyn Fn(&MemberProfile) -> &Vec<f64>| -> Vec<f64> {
                (0..nb)
                    .map(|b| frames.iter().map(|f| get(&f[k])[b]).sum::<f64>() / n)
                    .collect()
            };
            MemberProfile {
                u: avg(&|p| &p.u),
                k_closure: avg(&|p| &p.k_closure),
                eps: avg(&|p| &p.eps),
                c0: avg(&|p| &p.c0),
                c0_clipped: avg(&|p| &p.c0_clipped),
                stress: (0..nb)
                    .map(|b| {
                        std::array::from_fn(|i| {
                            std::array::from_fn(|j| {
                                frames.iter().map(|f| f[k].stress[b][i][j]).sum::<f64>() / n
                            })
                        })
                    })
                    .collect(),
                u_star: [0, 1].map(|w| frames.iter().map(|f| f[k].u_star[w]).sum::<f64>() / n),
                bulk: frames.iter().map(|f| f[k].bulk).sum::<f64>() / n,
                wall_accel: avg(&|p| &p.wall_accel),
                drift_accel: avg(&|p| &p.drift_accel),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{force_stress, node_catchment, slab_density};
    use crate::run::channel::profiles::Bins;

    /// Particles spread evenly over the fluid's extent `[y_p, W - y_p]` (the reflection
    /// plane a quarter bin from each wall): the slab's mean density is 1 at every node,
    /// ends included, so a uniform density feels no mean pressure. With every node
    /// normalised by the mean deposit (before) the end nodes read `1 - y_p/dy` = 0.75 of
    /// the interior's, and the mean pressure pulled particles towards the walls.
    #[test]
    fn a_uniform_density_feels_no_slab_pressure_at_any_node() {
        for (nb, frac) in [(40, 0.25), (20, 0.25), (8, 0.1), (8, 0.0)] {
            let bins = Bins {
                count: nb,
                width: 0.1 / nb as f64,
            };
            let y_p = frac * bins.width;
            let extent = 0.1 - 2.0 * y_p;
            let n = 4000 * nb;
            let heights = (0..n).map(|k| y_p + (k as f64 + 0.5) * extent / n as f64);
            let rel = slab_density(&bins, y_p, heights);
            for (b, r) in rel.iter().enumerate() {
                assert!((r - 1.0).abs() < 1e-3, "nb = {nb}, node {b}: {r}");
            }
            let g = super::gradient(&rel, bins.width);
            assert!(g.iter().all(|g| g.abs() * bins.width < 2e-3), "{g:?}");
            // The catchments add up to the extent.
            let total: f64 = (0..nb).map(|b| node_catchment(&bins, y_p, b)).sum();
            assert!((total - extent).abs() < 1e-12, "{total} against {extent}");
        }
        let bins = Bins {
            count: 40,
            width: 2.5e-3,
        };
        let end = node_catchment(&bins, 0.25 * bins.width, 0) / bins.width;
        assert!((end - 0.75).abs() < 1e-12, "{end}");
    }

    /// A drag `c` in the two bins next to each wall (of 8, width 0.5): the stress it
    /// takes is `int_e^y c dy'`, zero beyond its reach, `-1.5 c w` and `-0.5 c w` at the
    /// lower centres (sign reversed at the upper ones); a force in the centre bins counts
    /// from the centreline out.
    #[test]
    fn the_stress_of_a_force_is_its_integral_from_the_centreline() {
        let (c, w) = (-2.0, 0.5);
        let f = [c, c, 0.0, 0.0, 0.0, 0.0, c, c];
        let s = force_stress(&f, w);
        let want = [
            -1.5 * c * w,
            -0.5 * c * w,
            0.0,
            0.0,
            0.0,
            0.0,
            0.5 * c * w,
            1.5 * c * w,
        ];
        for (a, b) in s.iter().zip(&want) {
            assert!((a - b).abs() < 1e-15, "{s:?}");
        }
        let s = force_stress(&[0.0, 0.0, 1.0, 1.0, 0.0, 0.0], 1.0);
        assert_eq!(s, vec![-1.0, -1.0, -0.5, 0.5, 1.0, 1.0]);
    }
}
