//! Each pass of the SPH drift reads only what it declares (issue 19, item 1): run alone on
//! the field store the earlier passes left, with every field it does not declare as a
//! read (state or store) overwritten by a poison, a pass must write the same bits as with
//! the true fields. Two poisons (NaN, and a finite 1e3 for the fields where NaN is a
//! sentinel, `u*`), on the laminar, eddy-viscosity, paper-GLM and carried-frequency
//! systems: a pass that reads an undeclared field writes something else.

mod common;
use common::load;
use langevin_sph::sph::langevin::SlabMean;
use langevin_sph::sph::system::{Field, Fields, Pass};
use langevin_sph::sph::SphSystem;

/// Every value of `field` in the store (or the state `y`), as bits.
fn values(sys: &SphSystem<2>, y: &[f64], field: Field) -> Vec<u64> {
    let f = &sys.fields;
    let n = sys.n();
    let bits = |v: &mut dyn Iterator<Item = f64>| v.map(f64::to_bits).collect::<Vec<_>>();
    match field {
        Field::X => bits(&mut y[..2 * n].iter().copied()),
        Field::U => bits(&mut y[2 * n..4 * n].iter().copied()),
        Field::Rho => bits(&mut y[4 * n..5 * n].iter().copied()),
        Field::WPrime => bits(&mut y[5 * n..].iter().copied()),
        Field::Pairs | Field::DuDt | Field::DrhoDt => Vec::new(),
        Field::P => bits(&mut f.p.iter().copied()),
        Field::Wall => bits(&mut f.wall.iter().flat_map(|(w, d)| [f64::from(*w), *d])),
        Field::UStar => bits(&mut f.u_star.iter().copied()),
        Field::Tangent => bits(&mut f.tangent.iter().flatten().copied()),
        Field::GradU => bits(&mut f.grad_u.iter().flatten().flatten().copied()),
        Field::NuT => bits(&mut f.nu_t.iter().copied()),
        Field::DuDy => bits(&mut f.dudy.iter().copied()),
        Field::MeanU => bits(&mut f.mean_u.iter().flatten().copied()),
        Field::GradMeanU => bits(&mut f.grad_mean_u.iter().flatten().flatten().copied()),
        Field::R => bits(&mut f.stress.iter().flatten().flatten().copied()),
        Field::MeanOmega => bits(&mut f.mean_omega.iter().copied()),
        Field::K => bits(&mut f.coef.iter().map(|c| c.k)),
        Field::Eps => bits(&mut f.coef.iter().map(|c| c.eps)),
        Field::C0 => bits(&mut f.coef.iter().map(|c| c.c0)),
        Field::G => bits(&mut f.coef.iter().flat_map(|c| c.g.into_iter().flatten())),
    }
}

/// Overwrite `field` with `v` in the store (the state's fields are poisoned in `y`).
fn poison(f: &mut Fields<2>, field: Field, v: f64) {
    match field {
        Field::P => f.p.fill(v),
        Field::Wall => f.wall.iter_mut().for_each(|w| w.1 = v),
        Field::UStar => f.u_star.fill(v),
        Field::Tangent => f.tangent.fill([v; 2]),
        Field::GradU => f.grad_u.fill([[v; 2]; 2]),
        Field::NuT => f.nu_t.fill(v),
        Field::DuDy => f.dudy.fill(v),
        Field::MeanU => f.mean_u.fill([v; 3]),
        Field::GradMeanU => f.grad_mean_u.fill([[v; 3]; 3]),
        Field::R => f.stress.fill([[v; 3]; 3]),
        Field::MeanOmega => f.mean_omega.fill(v),
        Field::K => f.coef.iter_mut().for_each(|c| c.k = v),
        Field::Eps => f.coef.iter_mut().for_each(|c| c.eps = v),
        Field::C0 => f.coef.iter_mut().for_each(|c| c.c0 = v),
        Field::G => f.coef.iter_mut().for_each(|c| c.g = [[v; 3]; 3]),
        _ => {}
    }
}

const STORE: [Field; 15] = [
    Field::P,
    Field::Wall,
    Field::UStar,
    Field::Tangent,
    Field::GradU,
    Field::NuT,
    Field::DuDy,
    Field::MeanU,
    Field::GradMeanU,
    Field::R,
    Field::MeanOmega,
    Field::K,
    Field::Eps,
    Field::C0,
    Field::G,
];

/// Run `pass` on `sys` at `y` with every field it neither reads nor writes poisoned by `v` (none:
/// the true fields): what it writes, and the rates of the pair pass. The store is put
/// back as it was.
fn run_poisoned(
    sys: &mut SphSystem<2>,
    y: &[f64],
    pass: Pass,
    (reads, writes): (&[Field], &[Field]),
    v: Option<f64>,
) -> (Vec<Vec<u64>>, Vec<u64>) {
    let kept = sys.fields.clone();
    let mut y = y.to_vec();
    let n = sys.n();
    if let Some(v) = v {
        // A field the pass writes keeps its entries where the pass writes none (wall
        // particles): it is not poisoned.
        for f in STORE {
            if !reads.contains(&f) && !writes.contains(&f) {
                poison(&mut sys.fields, f, v);
            }
        }
        // The state: the positions stay (the build's pairs are theirs); the rest is
        // poisoned where the pass does not read it.
        let ranges = [
            (Field::U, 2 * n..4 * n),
            (Field::Rho, 4 * n..5 * n),
            (Field::WPrime, 5 * n..y.len()),
        ];
        for (f, r) in ranges {
            if !reads.contains(&f) {
                y[r].fill(v);
            }
        }
    }
    let mut rates = vec![0.0; y.len()];
    if pass == Pass::PairForces {
        sys.pair_rates(&y, &mut rates);
    } else {
        sys.run_pass(pass, &y);
    }
    let out = STORE.iter().map(|f| values(sys, &y, *f)).collect();
    sys.fields = kept;
    (out, rates.iter().map(|r| r.to_bits()).collect())
}

/// Check every pass of `sys` at `y`, each on the store the passes before it wrote at `y`.
fn check_passes(label: &str, mut sys: SphSystem<2>, y: &[f64]) {
    let (wall, langevin) = sys.pass_context();
    sys.field_passes(y);
    let passes = sys.passes.clone();
    for pass in passes {
        let (reads, writes) = pass.io(wall, langevin);
        let (clean, clean_rates) = run_poisoned(&mut sys, y, pass, (reads, writes), None);
        for v in [f64::NAN, 1e3] {
            let (out, rates) = run_poisoned(&mut sys, y, pass, (reads, writes), Some(v));
            for (k, f) in STORE.iter().enumerate() {
                assert!(
                    !writes.contains(f) || out[k] == clean[k],
                    "{label}: pass {} writes other {} with the fields it does not declare poisoned by {v}: it reads one",
                    pass.name(),
                    f.name()
                );
            }
            assert!(
                pass != Pass::PairForces || rates == clean_rates,
                "{label}: the pair forces' rates change with the fields they do not declare poisoned by {v}"
            );
        }
        sys.run_pass(pass, y);
    }
}

#[test]
fn every_pass_reads_only_what_it_declares() {
    for (label, file, sets) in [
        ("laminar", "poiseuille-laminar.toml", &["scene.nx=10"][..]),
        (
            "eddy viscosity",
            "channel-mixing-length.toml",
            &["scene.nx=10"][..],
        ),
        (
            "eddy viscosity, corrected Morris term",
            "channel-mixing-length.toml",
            &["scene.nx=10", "scene.viscous_form=\"morris-corrected\""][..],
        ),
        (
            "eddy viscosity, the mean profile's gradient",
            "channel-mixing-length.toml",
            &["scene.nx=10", "model.eddy_gradient=\"slab\""][..],
        ),
        (
            "paper GLM (kernel mean, boundary particles)",
            "channel-glm-fig3.toml",
            &["scene.nx=10"][..],
        ),
        (
            "GLM, kernel mean, stress wall",
            "channel-glm.toml",
            &["scene.nx=10"][..],
        ),
    ] {
        let loaded = load(file, sets);
        let p = loaded.resolved.channel().clone();
        let (sys, y) = p.build::<2>();
        check_passes(label, sys, &y);
    }
    // The carried frequency: the slab's means (set by the runner) with a profile of
    // `<omega>`.
    let loaded = load("channel-pdf-frequency.toml", &["scene.nx=10"]);
    let p = loaded.resolved.channel().clone();
    let (mut sys, y) = p.build::<2>();
    let nb = 10;
    sys.slab = Some(SlabMean {
        bin_width: 0.1 / nb as f64,
        u: (0..nb).map(|b| 0.1 * b as f64).collect(),
        dudy: vec![10.0; nb],
        stress: vec![[[0.01, -0.003, 0.0], [-0.003, 0.005, 0.0], [0.0, 0.0, 0.005]]; nb],
        accel_y: vec![0.0; nb],
        log_wall: false,
        omega: (0..nb).map(|b| 2.0 + b as f64).collect(),
    });
    check_passes("carried frequency (slab)", sys, &y);
}
