//! The turbulent channel with the mixing-length model (the paper's Fig. 2) against the
//! 1-D steady mixing-length solution with the same wall function and cap. The targets are
//! the issue's: averaged profile within 1 % (relative L2 over y+ >= 100, normalised by the
//! centreline velocity), u* within 2 % of sqrt(F e), bulk Re within 2 %, log-layer slope
//! within 5 % of the 1-D solution's over 100 <= y+ <= 0.2 Re_tau.

mod common;
use langevin_sph::config;
use langevin_sph::run::channel;

fn load(sets: &[&str]) -> config::Loaded {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    config::load(
        &common::repo().join("ensembles/channel-mixing-length.toml"),
        &sets,
    )
    .unwrap()
}

fn check_targets(sets: &[&str], slope: bool) -> channel::profiles::WallUnits {
    let loaded = load(sets);
    let r = channel::integrate(&loaded, false);
    assert!(r.failure.is_none(), "{:?}", r.failure.map(|f| f.0));
    let wu = channel::wall_units(&r, &loaded.spec).expect("turbulent");
    eprintln!("{sets:?}: {wu:?}");
    assert!(wu.error_vs_1d < 0.01, "error {}", wu.error_vs_1d);
    for us in [wu.u_star_lower, wu.u_star_upper] {
        let rel = (us / wu.u_star_force_balance - 1.0).abs();
        assert!(rel < 0.02, "u* {us} against {}", wu.u_star_force_balance);
    }
    assert!((wu.re_bulk / wu.re_bulk_target - 1.0).abs() < 0.02);
    if slope {
        let (s, s1) = (wu.log_slope.unwrap(), wu.log_slope_1d.unwrap());
        assert!((s / s1 - 1.0).abs() < 0.05, "slope {s} against {s1}");
    }
    wu
}

#[test]
fn paper_case_meets_the_targets_against_the_1d_solution() {
    // 40 x 40 at Re = 64,000 from the 1-D solution, averaged over t = 0.1 to 0.2 s.
    check_targets(
        &[
            "time.end=0.2",
            "time.output_every=0.025",
            "output.average_from=0.1",
        ],
        true,
    );
}

#[test]
fn coarse_channel_meets_the_targets() {
    // 20 x 20: first layer at y+ = 141. The log-layer fit has a single point there.
    check_targets(
        &[
            "scene.nx=20",
            "time.end=0.2",
            "time.output_every=0.025",
            "output.average_from=0.1",
        ],
        false,
    );
}

#[test]
fn high_reynolds_number_runs_without_blow_up() {
    // Re = 10^6 (Re_tau ~ 3.3e4, c0 ~ 250 m/s): a short stretch of the hard case; the
    // issue's t = 5 s is the ignored test below.
    let loaded = load(&[
        "scene.reynolds=1e6",
        "scene.nx=20",
        "time.end=0.01",
        "time.output_every=0.005",
    ]);
    let r = channel::integrate(&loaded, false);
    assert!(r.failure.is_none(), "{:?}", r.failure.map(|f| f.0));
    let wu = channel::wall_units(&r, &loaded.spec).unwrap();
    assert!(wu.error_vs_1d < 0.01, "{wu:?}");
}

#[test]
#[ignore = "long: Re = 10^6 to t = 5 s (about 15 minutes on 2 cores)"]
fn high_reynolds_number_runs_to_five_seconds() {
    let loaded = load(&[
        "scene.reynolds=1e6",
        "scene.nx=20",
        "time.end=5",
        "time.output_every=0.5",
    ]);
    let r = channel::integrate(&loaded, false);
    assert!(r.failure.is_none(), "{:?}", r.failure.map(|f| f.0));
    let wu = channel::wall_units(&r, &loaded.spec).unwrap();
    eprintln!("{wu:?}");
    assert!(wu.error_vs_1d < 0.01, "{wu:?}");
}
