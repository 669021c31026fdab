//! Seeded ensembles: one reproducible random stream per member, statistics across members.

use crate::closure::M3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The stream of member `m`: the seed's xoshiro256++ generator advanced by `m` jumps of
/// 2^128 draws. Member m gets the same stream whether it runs alone or among others.
pub fn member_stream(seed: u64, m: usize) -> Xoshiro256PlusPlus {
    let mut g = Xoshiro256PlusPlus::seed_from_u64(seed);
    for _ in 0..m {
        g.jump();
    }
    g
}

/// Streams of members `first..first + count`, in O(first + count) jumps.
pub fn member_streams(seed: u64, first: usize, count: usize) -> Vec<Xoshiro256PlusPlus> {
    let mut g = member_stream(seed, first);
    let mut v = Vec::with_capacity(count);
    for _ in 0..count {
        v.push(g.clone());
        g.jump();
    }
    v
}

/// Mean and standard error (of the mean) across members of a scalar.
pub fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    if x.len() < 2 {
        return (m, f64::NAN);
    }
    let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

/// Component-wise mean and standard error across members of a 3 x 3 tensor.
pub fn mean_se_m3(x: &[M3]) -> (M3, M3) {
    let mut m = [[0.0; 3]; 3];
    let mut s = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let c: Vec<f64> = x.iter().map(|r| r[i][j]).collect();
            (m[i][j], s[i][j]) = mean_se(&c);
        }
    }
    (m, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn member_alone_equals_member_in_ensemble() {
        let all = member_streams(42, 0, 10);
        let mut alone = member_stream(42, 7);
        let mut inside = all[7].clone();
        let mut split = member_streams(42, 5, 5)[2].clone();
        for _ in 0..100 {
            let x = alone.random::<u64>();
            assert_eq!(x, inside.random::<u64>());
            assert_eq!(x, split.random::<u64>());
        }
        let mut a = all[0].clone();
        let mut b = all[1].clone();
        assert_ne!(a.random::<u64>(), b.random::<u64>());
    }
}
