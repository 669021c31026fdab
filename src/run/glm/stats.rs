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
    /// Mean `u*` of the near-wall particles, lower and upper wall.
    pub u_star: [f64; 2],
    /// Mean streamwise velocity of all fluid particles.
    pub bulk: f64,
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
/// of the fluctuations about `U` interpolated to each particle's height.
pub fn slab_mean<const D: usize>(bins: &Bins, members: &[(&SphSystem<D>, &[f64])]) -> SlabMean {
    let u = ensemble_u(bins, members);
    let mut slab = SlabMean {
        bin_width: bins.width,
        dudy: gradient(&u, bins.width),
        u,
        stress: vec![[[0.0; 3]; 3]; bins.count],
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

/// One member's profile at an output, its fluctuations about the ensemble's mean profile
/// ([`slab_mean`] of all members).
pub fn member_profile<const D: usize>(
    bins: &Bins,
    sys: &SphSystem<D>,
    y: &[f64],
    mean: &SlabMean,
) -> MemberProfile {
    let nb = bins.count;
    let (pos, vel, _) = sys.unpack(y);
    let w = sys.w_prime(y);
    let mut p = MemberProfile {
        u: vec![0.0; nb],
        stress: vec![[[0.0; 3]; 3]; nb],
        k_closure: vec![0.0; nb],
        eps: vec![0.0; nb],
        c0: vec![0.0; nb],
        ..Default::default()
    };
    let mut count = vec![0usize; nb];
    let mut us = [(0.0, 0usize); 2];
    let (mut bulk, mut nf) = (0.0, 0usize);
    let half = 0.5 * bins.width * nb as f64;
    for i in 0..sys.n() {
        if sys.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let yi = pos[i][1];
        let b = bins.of(yi);
        count[b] += 1;
        p.u[b] += vel[i][0];
        add_outer(
            &mut p.stress[b],
            &fluctuation(mean, yi, &sys.velocity3(vel, w, i)),
        );
        let c = &sys.lfields.coef[i];
        p.k_closure[b] += c.k;
        p.eps[b] += c.eps;
        p.c0[b] += c.c0;
        let s = sys.fields.u_star[i];
        if !s.is_nan() {
            let k = usize::from(yi > half);
            us[k].0 += s;
            us[k].1 += 1;
        }
        bulk += vel[i][0];
        nf += 1;
    }
    for b in 0..nb {
        let n = count[b].max(1) as f64;
        p.u[b] /= n;
        p.k_closure[b] /= n;
        p.eps[b] /= n;
        p.c0[b] /= n;
        p.stress[b] = p.stress[b].map(|r| r.map(|v| v / n));
    }
    p.u_star = us.map(|(s, n)| if n > 0 { s / n as f64 } else { f64::NAN });
    p.bulk = bulk / nf.max(1) as f64;
    p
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
            }
        })
        .collect()
}
