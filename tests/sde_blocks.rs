//! The exponential scheme with a block-diagonal linear part whose blocks each have their
//! own matrix (one SPH particle's fluctuation, one G), beside components outside every
//! block (positions, SPH forces: all remainder). Against the exact solution of the
//! frozen linear system and the stationary covariance of each block (Lyapunov, faer).

use langevin_sph::closure::moments::lyapunov;
use langevin_sph::sde::{BlockGroup, Brownian, Integrator, LinearPart, Scheme, SdeSystem};

/// The drift matrix of block `b`: a damped rotation in the (0, 1) plane, its own damping
/// and frequency per block, with a third decoupled component.
fn matrix(b: usize) -> [[f64; 3]; 3] {
    let (damp, freq, third) = (0.5 + 0.25 * (b % 4) as f64, 2.0 - 0.5 * (b % 3) as f64, 1.5);
    [[-damp, freq, 0.0], [-freq, -damp, 0.0], [0.0, 0.0, -third]]
}

/// `count` blocks of 3 after `free` components that carry a constant drift `c` (all
/// remainder: `A = 0` there), and a group of `LONES` 1 x 1 blocks (one shared rate) after
/// them.
struct Blocks {
    free: usize,
    count: usize,
    c: f64,
    noise: f64,
}

impl Blocks {
    fn lone(&self) -> usize {
        self.free + 3 * self.count
    }
    /// The 1 x 1 blocks' rate.
    const LONE: f64 = -0.8;
    const LONES: usize = 4000;
}

impl SdeSystem for Blocks {
    fn dim(&self) -> usize {
        self.lone() + Self::LONES
    }
    fn drift(&mut self, _t: f64, y: &[f64], a: &mut [f64]) {
        a[..self.free].iter_mut().for_each(|v| *v = self.c);
        for b in 0..self.count {
            let m = matrix(b);
            let r = self.free + 3 * b;
            for i in 0..3 {
                a[r + i] = (0..3).map(|j| m[i][j] * y[r + j]).sum();
            }
        }
        for i in self.lone()..self.lone() + Self::LONES {
            a[i] = Self::LONE * y[i];
        }
    }
    fn has_diffusion(&self) -> bool {
        self.noise > 0.0
    }
    fn diffusion(&mut self, _t: f64, _y: &[f64], b: &mut [f64]) {
        b.iter_mut().for_each(|v| *v = 0.0);
        b[self.free..].iter_mut().for_each(|v| *v = self.noise);
    }
    fn linear_part(&mut self, _t: f64, _y: &[f64]) -> Option<LinearPart> {
        let a = (0..self.count)
            .flat_map(|b| matrix(b).into_iter().flatten())
            .collect();
        Some(LinearPart {
            groups: vec![
                BlockGroup {
                    k: 3,
                    start: self.free,
                    count: self.count,
                    a,
                },
                BlockGroup {
                    k: 1,
                    start: self.lone(),
                    count: Self::LONES,
                    a: vec![Self::LONE],
                },
            ],
            has_remainder: self.free > 0,
            shared_noise: None,
        })
    }
}

/// `exp(A t) y` of block `b`, in closed form.
fn exact(b: usize, y: [f64; 3], t: f64) -> [f64; 3] {
    let m = matrix(b);
    let (d, w) = (-m[0][0], m[0][1]);
    let (c, s) = ((w * t).cos(), (w * t).sin());
    let e = (-d * t).exp();
    [
        e * (c * y[0] + s * y[1]),
        e * (-s * y[0] + c * y[1]),
        (m[2][2] * t).exp() * y[2],
    ]
}

#[test]
fn each_block_is_stepped_exactly_with_its_own_matrix_for_any_dt() {
    let mut sys = Blocks {
        free: 2,
        count: 5,
        c: 0.3,
        noise: 0.0,
    };
    let n = sys.dim();
    let y0: Vec<f64> = (0..n).map(|i| 1.0 + 0.1 * i as f64).collect();
    // One step of 3 and ten of 0.3: the same exact answer (the free components' drift is
    // constant, so the trapezoidal rule is exact there too).
    for (steps, dt) in [(1, 3.0), (10, 0.3)] {
        let mut y = y0.clone();
        let mut integ = Integrator::new(Scheme::Exponential, n);
        for s in 0..steps {
            integ
                .step(&mut sys, s as f64 * dt, dt, &mut y, None)
                .unwrap();
        }
        let t = steps as f64 * dt;
        for i in 0..2 {
            assert!(
                (y[i] - (y0[i] + 0.3 * t)).abs() < 1e-12,
                "free component {i}"
            );
        }
        for b in 0..5 {
            let r = 2 + 3 * b;
            let want = exact(b, [y0[r], y0[r + 1], y0[r + 2]], t);
            for i in 0..3 {
                assert!(
                    (y[r + i] - want[i]).abs() < 1e-12,
                    "block {b}, component {i}: {} against {}",
                    y[r + i],
                    want[i]
                );
            }
        }
        for i in sys.lone()..n {
            assert!((y[i] - y0[i] * (Blocks::LONE * t).exp()).abs() < 1e-12);
        }
    }
}

#[test]
fn each_block_reaches_the_stationary_covariance_of_its_own_matrix() {
    // 4 distinct matrices (b % 4 sets the damping; b % 3 the frequency: 12 in all), each
    // over 1,200 blocks; one step of dt = 10 (5 to 15 relaxation times) from zero is a
    // draw from the stationary law, whatever dt.
    let count = 12 * 1200;
    let mut sys = Blocks {
        free: 0,
        count,
        c: 0.0,
        noise: 0.7,
    };
    let n = sys.dim();
    let mut y = vec![0.0; n];
    let mut rng = Brownian::new(11, 0);
    let mut integ = Integrator::new(Scheme::Exponential, n);
    integ
        .step(&mut sys, 0.0, 10.0, &mut y, Some(&mut rng))
        .unwrap();
    let q = 0.7 * 0.7;
    let q3 = [[q, 0.0, 0.0], [0.0, q, 0.0], [0.0, 0.0, q]];
    for class in 0..12 {
        let blocks: Vec<usize> = (0..count).filter(|b| b % 12 == class).collect();
        let want = lyapunov(&matrix(class), &q3).unwrap();
        for (i, j) in [(0, 0), (1, 1), (0, 1), (2, 2)] {
            let x: Vec<f64> = blocks
                .iter()
                .map(|&b| y[3 * b + i] * y[3 * b + j])
                .collect();
            let m = x.iter().sum::<f64>() / x.len() as f64;
            let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (x.len() - 1) as f64;
            let se = (v / x.len() as f64).sqrt();
            assert!(
                (m - want[i][j]).abs() < 4.0 * se,
                "class {class}, R{i}{j}: {m:.5} against the Lyapunov {:.5} (SE {se:.5})",
                want[i][j]
            );
        }
    }
    // The 1 x 1 group: variance q / (2 * 0.8), within 4 SE of the 4,000 draws (a group
    // left out of the linear part would be Brownian: b^2 dt = 16 times as large).
    let x: Vec<f64> = y[sys.lone()..].iter().map(|v| v * v).collect();
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let var = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (x.len() - 1) as f64;
    let se = (var / x.len() as f64).sqrt();
    let want = q / (2.0 * 0.8);
    assert!(
        (m - want).abs() < 4.0 * se,
        "1 x 1 group: {m:.5} against {want:.5} (SE {se:.5})"
    );
}

#[test]
fn a_linear_part_that_leaves_the_state_is_refused() {
    struct Bad;
    impl SdeSystem for Bad {
        fn dim(&self) -> usize {
            4
        }
        fn drift(&mut self, _t: f64, _y: &[f64], a: &mut [f64]) {
            a.iter_mut().for_each(|v| *v = 0.0);
        }
        fn linear_part(&mut self, _t: f64, _y: &[f64]) -> Option<LinearPart> {
            Some(LinearPart {
                groups: vec![BlockGroup {
                    k: 3,
                    start: 2,
                    count: 1,
                    a: vec![0.0; 9],
                }],
                has_remainder: false,
                shared_noise: None,
            })
        }
    }
    let mut y = vec![0.0; 4];
    let e = Integrator::new(Scheme::Exponential, 4)
        .step(&mut Bad, 0.0, 0.1, &mut y, None)
        .unwrap_err();
    assert!(e.message.contains("leave the state"), "{}", e.message);
}
