#![allow(clippy::needless_range_loop)]
//! Start-up Poiseuille flow against the Morris et al. (1997) series.
//!
//! Resolution study (`cargo run --release -- run ensembles/poiseuille-laminar.toml
//! --set scene.nx=N`), relative L2 error of u_x / u_max at t = 100, 200, 500, 1000, 2000 s:
//!   nx = 20: 0.00112 0.00141 0.00188 0.00256 0.00421
//!   nx = 40: 0.00031 0.00040 0.00061 0.00108 0.00213
//!   nx = 80: 0.00009 0.00014 0.00032 0.00075 0.00163
//! The bound per output time is the nx = 20 error: a change that costs a factor two in
//! resolution fails. All bounds are below the 0.5 % target at 2000 s.

mod common;
use langevin_sph::run::channel;

const BOUNDS: [f64; 5] = [0.00112, 0.00141, 0.00188, 0.00256, 0.00421];

fn spec(sets: &[&str]) -> langevin_sph::run::Loaded {
    common::load("poiseuille-laminar.toml", sets)
}

#[test]
fn default_case_is_within_the_resolution_study_bounds() {
    let r = channel::integrate(&spec(&[]), false);
    assert!(r.failure.is_none());
    assert_eq!(r.fluid, 1600);
    assert_eq!(r.errors.len(), 5);
    for (e, b) in r.errors.iter().zip(BOUNDS) {
        eprintln!(
            "t = {:6} s: rel L2 {:.5}, max {:.5} (bound {b})",
            e.time, e.rel_l2, e.rel_max
        );
        assert!(e.rel_l2 < b, "t = {}: {} >= {b}", e.time, e.rel_l2);
    }
    assert!(r.errors[4].rel_l2 < 0.005);
}

#[test]
fn eq2_viscous_form_shows_its_lattice_viscosity_deficit() {
    // Eq. 2 on a square lattice: sum_b V x^2 y^2 W'/r^3 gives nu_eff = 0.886 nu at
    // h/dx = 1.5 (Wendland C2), so the flow runs fast: at t = 2000 s u_max is ~4 % high.
    // Its stronger damping along r_ab limits kick-drift-kick to 0.315 of the base step
    // here; the file's cfl is a fraction of that limit.
    let r = channel::integrate(&spec(&["scene.viscous_form=\"monaghan\""]), false);
    let e = r.errors.last().unwrap().rel_l2;
    assert!(e > 0.02 && e < 0.06, "{e}");
}

#[test]
fn same_bits_on_one_and_two_threads() {
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            channel::integrate(
                &spec(&["time.end=100", "time.output_times=[50, 100]"]),
                false,
            )
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.steps, b.steps);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.frames.velocity), bits(&b.frames.velocity));
    assert_eq!(bits(&a.frames.position), bits(&b.frames.position));
}

#[test]
fn three_dimensional_channel_runs_from_the_same_source() {
    let r = channel::integrate(
        &spec(&[
            "scene.dimension=3",
            "scene.nx=12",
            "time.end=200",
            "time.output_times=[200]",
        ]),
        false,
    );
    assert!(r.failure.is_none());
    // Measured at t = 200 s, nx = 12: 0.347 % in 3-D, 0.362 % in 2-D (`run ... --set
    // scene.dimension=3 --set scene.nx=12 --set time.end=200`). A wrong 3-D kernel
    // normalisation or viscous factor would be off by tens of percent.
    assert!(r.errors[0].rel_l2 < 0.01, "{:?}", r.errors);
}
