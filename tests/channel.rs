//! The turbulent channel with the mixing-length model (the paper's Fig. 2) against the
//! 1-D steady mixing-length solution with the same wall function and cap. The targets are
//! the issue's: averaged profile within 1 % (relative L2 over y+ >= 100, normalised by the
//! centreline velocity), u* within 2 % of sqrt(F e), bulk Re within 2 %, log-layer slope
//! within 5 % of the 1-D solution's over 100 <= y+ <= 0.2 Re_tau.

mod common;
use langevin_sph::run::channel;

fn load(sets: &[&str]) -> langevin_sph::run::Loaded {
    common::load("channel-mixing-length.toml", sets)
}

fn check_targets(sets: &[&str], slope: bool) -> channel::profiles::WallUnits {
    let loaded = load(sets);
    let r = channel::integrate(&loaded, false);
    assert!(r.failure.is_none(), "{:?}", r.failure.map(|f| f.0));
    let wu = channel::wall_units(&r, &loaded.resolved).expect("turbulent");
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

/// Re = 10^6 at 20 x 20 (Re_tau = 3.5e4, c0 = 224 m/s, dt = 1.7e-5 s) to `end`: no
/// blow-up (every particle inside, every field finite); the profile's error against the
/// 1-D solution returned.
fn high_reynolds_number_to(end: &str, every: &str) -> f64 {
    let loaded = load(&[
        "scene.reynolds=1e6",
        "scene.nx=20",
        &format!("time.end={end}"),
        &format!("time.output_every={every}"),
    ]);
    let r = channel::integrate(&loaded, false);
    assert!(r.failure.is_none(), "{:?}", r.failure.map(|f| f.0));
    let wu = channel::wall_units(&r, &loaded.resolved).unwrap();
    eprintln!("Re = 1e6 to t = {end} s: {wu:?}");
    wu.error_vs_1d
}

#[test]
fn high_reynolds_number_runs_without_blow_up() {
    // A short stretch of the hard case (600 steps), where the profile still holds the
    // 1 % target; the t = 5 s is ignored below.
    let e = high_reynolds_number_to("0.01", "0.005");
    assert!(e < 0.01, "{e}");
}

/// The eddy-viscosity channel's reflection plane at a quarter spacing from each wall: a
/// fluid particle found below it after a step (a disordered flow's, never the lattice's)
/// is mirrored back above it with its wall-normal velocity reversed and counted; one
/// found behind the wall itself stops the run with a message naming it.
#[test]
fn a_particle_below_the_reflection_plane_is_put_back_and_one_through_the_wall_stops_the_run() {
    use langevin_sph::sde::SdeSystem;
    use langevin_sph::sph::ParticleKind;
    let loaded = load(&["scene.nx=20"]);
    let p = loaded.resolved.channel().clone();
    let (mut sys, y0) = p.build::<2>();
    let n = sys.n();
    let i = (0..n)
        .find(|&i| sys.kind[i] == ParticleKind::Fluid)
        .unwrap();
    let (dx, y_p) = (p.dx, sys.p.reflect_at);
    assert_eq!(y_p, 0.25 * dx);
    let mut y = y0.clone();
    sys.after_step(0.0, &mut y).unwrap();
    assert_eq!(y, y0, "the lattice is left alone");
    assert_eq!(sys.reflections, 0);
    // Below the lower plane, moving down at 1 m/s and along at 2 m/s.
    y[2 * i + 1] = 0.1 * dx;
    y[2 * n + 2 * i] = 2.0;
    y[2 * n + 2 * i + 1] = -1.0;
    sys.after_step(0.0, &mut y).unwrap();
    assert!((y[2 * i + 1] - (2.0 * y_p - 0.1 * dx)).abs() < 1e-15);
    assert_eq!((y[2 * n + 2 * i], y[2 * n + 2 * i + 1]), (2.0, 1.0));
    assert_eq!(sys.reflections, 1);
    // Behind the wall: a blow-up, reported.
    y[2 * i + 1] = -0.01 * dx;
    let e = sys.after_step(0.0, &mut y).unwrap_err().to_string();
    assert!(
        e.contains(&format!("fluid particle {i} left the domain")),
        "{e}"
    );
}

/// A strong density diffusion (delta-SPH at delta = 1, the largest accepted) is an
/// explicit diffusion of the density with coefficient `delta h c0`: the step must keep to
/// its limit, which the acoustic one does not (both schemes failed within 20 to 130 steps
/// at cfl 0.35-0.8 before the step knew it). 0.01 s at Re = 10^6 on each scheme.
#[test]
fn a_strong_density_diffusion_gets_a_step_it_is_stable_at() {
    for scheme in ["kick-drift-kick", "weak2"] {
        let loaded = load(&[
            "scene.reynolds=1e6",
            "scene.nx=20",
            "scene.density_diffusion=1.0",
            &format!("integrator.scheme=\"{scheme}\""),
            "integrator.cfl=0.8",
            "time.end=0.01",
            "time.output_every=0.005",
        ]);
        let r = channel::integrate(&loaded, false);
        assert!(
            r.failure.is_none(),
            "{scheme}: {:?}",
            r.failure.map(|f| f.0)
        );
    }
}

#[test]
#[ignore = "long: Re = 10^6 to t = 5 s, 1.9e5 steps, about 3 minutes on one thread"]
fn high_reynolds_number_keeps_the_one_percent_target_to_five_seconds() {
    // The hard case: no blow-up to t = 5 s (asserted inside), and the profile
    // within 1 % of the 1-D solution over 0.5-5 s: 0.72 % with the transport velocity
    // (b9c7b51), 1.8 % with the background pressure in the momentum (docs/validation.md).
    let e = high_reynolds_number_to("5", "0.5");
    assert!(e < 0.01, "{e}");
}

#[test]
fn turbulent_channel_same_bits_on_one_and_two_threads_for_both_schemes() {
    for scheme in ["weak2", "kick-drift-kick"] {
        let set = format!("integrator.scheme=\"{scheme}\"");
        let loaded = load(&[
            "scene.nx=20",
            "time.end=0.01",
            "time.output_every=0.005",
            "output.average_from=0",
            &set,
        ]);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| channel::integrate(&loaded, false))
        };
        let (a, b) = (run(1), run(2));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&a.frames.velocity),
            bits(&b.frames.velocity),
            "{scheme}"
        );
        assert_eq!(
            bits(&a.frames.position),
            bits(&b.frames.position),
            "{scheme}"
        );
        assert_eq!(bits(&a.frames.nu_t), bits(&b.frames.nu_t), "{scheme}");
    }
}

/// The stress the particles exchange against their own estimate of it. Near each wall
/// the bin mean of `(nu + nu_T) du/dy` of each particle (SPH gradient, `nu_T` from it)
/// exceeds the force balance `u*^2 (1 - y/e)` by 7-14 % where the mixing length is not
/// capped (z < 0.2 e): it is each particle's estimate, its SPH gradient and a `nu_T`
/// computed from the same gradient (the estimate goes with its square). The momentum the pair
/// forces carry across each plane, which is what balances the body force, keeps to the
/// force balance, and the wall pairs pass the wall stress (the stress wall function's
/// `u*^2`) across the wall's plane. The default case, averaged over 0.5-1 s (over 0.1-0.2 s
/// the near-wall flow is still adjusting from the 1-D profile: the flux there is 0.03 u*^2
/// above the steady balance). Bound 0.02 u*^2: measured 0.007-0.008 (0.006 with the
/// transport velocity). The model's stress on the bins' mean profile is the force balance
/// too, from the fourth row on (the first three follow the wall function).
#[test]
fn the_pair_forces_carry_the_force_balance_where_the_particles_estimate_overshoots() {
    let loaded = load(&[]);
    let r = channel::integrate(&loaded, false);
    assert!(r.failure.is_none());
    let scene = &r.scene;
    let bins = channel::profiles::Bins::new(scene);
    let avg: Vec<&channel::profiles::ProfileFrame> = r
        .profiles
        .iter()
        .filter(|f| f.time >= 0.5 - 1e-12)
        .collect();
    let n = avg.len() as f64;
    let u2 = scene.body_force * 0.5 * scene.width;
    let mean = |get: &dyn Fn(&channel::profiles::ProfileFrame) -> f64| {
        avg.iter().map(|f| get(f)).sum::<f64>() / n
    };
    for w in 0..2 {
        let wall = mean(&|f| f.pair_wall[w]) / u2 * if w == 0 { 1.0 } else { -1.0 };
        assert!((wall - 1.0).abs() < 0.02, "wall {w}: {wall}");
    }
    let e = 0.5 * scene.width;
    let (mut worst_pair, mut worst_estimate) = (0.0f64, 0.0f64);
    for (b, y) in bins.centres().iter().enumerate() {
        let z = y.min(scene.width - y);
        if z > 0.2 * e {
            continue;
        }
        let balance = 1.0 - y / e;
        let pair = mean(&|f| f.pair[b]) / u2;
        let estimate = mean(&|f| f.total[b]) / u2;
        eprintln!(
            "y = {:.2} mm: balance {balance:.3}, pair {pair:.3}, estimate {estimate:.3}",
            y * 1e3
        );
        worst_pair = worst_pair.max((pair - balance).abs());
        worst_estimate = worst_estimate.max((estimate - balance).abs());
    }
    assert!(
        worst_pair < 0.02,
        "pair flux off the force balance by {worst_pair}"
    );
    assert!(
        worst_estimate > 0.05,
        "the estimate's near-wall excess is gone: {worst_estimate}"
    );
    // The model's stress on the bins' mean profile, from the fourth row on: the mean
    // profile's difference in ln z is exact for the log law and second order elsewhere
    // (below 0.003 u*^2 from 0.4 e to 0.9 e); the largest, 0.017 at 0.275 e, is the SPH
    // profile's own slope there, where the viscous operator errs most on the exact profile.
    let mut worst_model = 0.0f64;
    for (b, y) in bins.centres().iter().enumerate() {
        if y.min(scene.width - y) < 3.0 * scene.dx {
            continue;
        }
        let model = mean(&|f| f.mean_profile[b]) / u2;
        worst_model = worst_model.max((model - (1.0 - y / e)).abs());
    }
    assert!(
        worst_model < 0.025,
        "the mean profile's model stress off the force balance by {worst_model}"
    );
}

/// The particle-scale profiles (issue 20: the motion about the bin mean that no model
/// asked for): zero on the lattice the run starts from, and on a synthetic fluctuation
/// `u' = +-a`, `v' = +-b` (alternating along each row, the signs correlated) exactly
/// `a`, `b` and `-<u'v'> = -a b` in every bin.
#[test]
fn particle_scale_profiles_are_zero_on_the_lattice_and_recover_a_given_fluctuation() {
    use langevin_sph::run::channel::profiles::{sample, Bins};
    use langevin_sph::sph::ParticleKind;
    let loaded = load(&["scene.nx=20"]);
    let p = loaded.resolved.channel().clone();
    let (mut sys, y0) = p.build::<2>();
    let bins = Bins::new(&p);
    sys.field_passes(&y0);
    let f = sample(&p, &bins, &sys, &y0, 0.0, &[]);
    let u_scale = p.turbulent.as_ref().unwrap().u_centre;
    for k in 0..3 {
        let worst = f.particle_scale[k]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            worst < 1e-12 * u_scale,
            "profile {k} on the lattice: {worst}"
        );
    }
    let n = sys.n();
    let (a, b) = (0.3, 0.2);
    let mut y = y0.clone();
    let mut parity = std::collections::HashMap::new();
    for i in (0..n).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
        // Alternate along each row (bin): as many + as - in every bin.
        let row = bins.of(y0[2 * i + 1]);
        let s = parity.entry(row).or_insert(1.0f64);
        *s = -*s;
        y[2 * n + 2 * i] += *s * a;
        y[2 * n + 2 * i + 1] += *s * b;
    }
    sys.field_passes(&y);
    let f = sample(&p, &bins, &sys, &y, 0.0, &[]);
    for bin in 0..bins.count {
        let got = [
            f.particle_scale[0][bin],
            f.particle_scale[1][bin],
            f.particle_scale[2][bin],
        ];
        let want = [a, b, -a * b];
        for k in 0..3 {
            assert!(
                (got[k] - want[k]).abs() < 1e-12,
                "bin {bin}: {got:?} against {want:?}"
            );
        }
    }
}

/// The viscous operator's error on the particles' arrangement (issue 20): with every
/// particle on the 1-D solution's velocity, the operator's acceleration is `-F` exactly
/// for an exact operator. On the start's lattice at nx = 40 it is within 1 % of F where
/// the 1-D solution's `nu_T` is smooth, 0.35 e < z < 0.8 e from the nearer wall
/// (measured 0.7 % at most: a second-order operator on a smooth profile); it is large at
/// the kinks of `nu_T = L_m^2 |dU/dy|`: the cap at z = 0.2 e (-0.77 F in that bin) and
/// the centreline, where `|dU/dy|` turns (+0.26 F), and beside the wall (+0.76 F).
#[test]
fn the_viscous_operator_error_is_small_on_the_lattice_where_nu_t_is_smooth() {
    let loaded = load(&["time.end=0.05", "time.output_every=0.05"]);
    let r = channel::integrate(&loaded, false);
    assert!(r.failure.is_none());
    let f = &r.profiles[0];
    let bins = channel::profiles::Bins::new(&r.scene);
    let e = 0.5 * r.scene.width;
    let mid: Vec<f64> = bins
        .centres()
        .iter()
        .zip(&f.viscous_error)
        .filter(|(y, _)| {
            let z = y.min(2.0 * e - **y);
            z > 0.35 * e && z < 0.8 * e
        })
        .map(|(_, v)| *v)
        .collect();
    let worst = mid.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!("lattice: viscous operator error at most {worst:.4} F over 0.35 e < z < 0.8 e");
    assert!(!mid.is_empty() && worst < 0.01, "{worst}");
}

/// `scene.viscous_form = "morris-corrected"` (issue 20): on a frozen disordered frame of
/// the eddy-viscosity channel (fluid particles moved off their lattice by up to 0.2 dx,
/// every particle given the 1-D mixing-length solution), Morris's term errs by several
/// times its lattice error (the first moment of a disordered neighbourhood acting on the
/// mean shear), the corrected term by no more than its lattice error and a little: it is
/// exact for the linear part of the field on any arrangement. On the lattice the two are
/// the same operator (the first moment vanishes by symmetry).
#[test]
fn the_corrected_viscous_term_keeps_its_lattice_accuracy_on_disordered_particles() {
    use langevin_sph::sph::ParticleKind;
    let rms_error = |form: &str, jitter: f64| {
        let loaded = common::load(
            "channel-mixing-length.toml",
            &["scene.nx=20", &format!("scene.viscous_form=\"{form}\"")],
        );
        let p = loaded.resolved.channel().clone();
        let (mut sys, mut y) = p.build::<2>();
        p.jitter(&sys.kind, &mut y, jitter, 7);
        let n = sys.n();
        let acc = sys.viscous_acceleration_of(&y, |z| p.steady(z));
        // Between two kernel supports from either wall and 0.2 e from the centreline.
        let errs: Vec<f64> = (0..n)
            .filter(|&i| {
                sys.kind[i] == ParticleKind::Fluid && p.in_operator_region(y[2 * i + 1], true)
            })
            .map(|i| (acc[i] + p.body_force) / p.body_force)
            .collect();
        (errs.iter().map(|x| x * x).sum::<f64>() / errs.len() as f64).sqrt()
    };
    let lattice = rms_error("morris", 0.0);
    assert!(
        (rms_error("morris-corrected", 0.0) - lattice).abs() < 1e-6 * lattice.max(1e-3),
        "on the lattice the corrected term is Morris's"
    );
    let (morris, corrected) = (rms_error("morris", 0.2), rms_error("morris-corrected", 0.2));
    assert!(
        morris > 3.0 * lattice,
        "Morris off the lattice: {morris} vs {lattice}"
    );
    assert!(
        corrected < 1.5 * lattice,
        "corrected off the lattice: {corrected} vs {lattice}"
    );
}

/// `model.eddy_gradient = "slab"` (issue 20): the mixing length reads the mean profile's
/// gradient. On the lattice with the 1-D solution it gives the `nu_T` each particle's own
/// gradient gives (bin means within 2 % over 0.3 e to 0.8 e, beyond the kernel support),
/// and it reads the profile:
/// a uniform `u` added to every particle leaves it unchanged.
#[test]
fn the_mean_profiles_gradient_gives_the_particles_nu_t() {
    use langevin_sph::sph::ParticleKind;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let bin_nu_t = |gradient: &str, noise: f64| {
        let (gradient, shift) = match gradient.strip_suffix("-shift") {
            Some(g) => (g, 0.5),
            None => (gradient, 0.0),
        };
        let loaded = common::load(
            "channel-mixing-length.toml",
            &[
                "scene.nx=20",
                &format!("model.eddy_gradient=\"{gradient}\""),
            ],
        );
        let p = loaded.resolved.channel().clone();
        let (mut sys, mut y) = p.build::<2>();
        let n = sys.n();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let u_star = (p.body_force * 0.5 * p.width).sqrt();
        for i in (0..n).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
            let xi: f64 = StandardNormal.sample(&mut rng);
            y[2 * n + 2 * i] += noise * u_star * xi + shift;
        }
        sys.field_passes(&y);
        let e = 0.5 * p.width;
        let (mut sum, mut count) = (0.0, 0);
        for i in (0..n).filter(|&i| sys.kind[i] == ParticleKind::Fluid) {
            let z = y[2 * i + 1].min(p.width - y[2 * i + 1]);
            // Beyond the kernel support (the near-wall particles take the log law's).
            if z > 0.3 * e && z < 0.8 * e {
                sum += sys.fields.nu_t[i];
                count += 1;
            }
        }
        sum / count as f64
    };
    let (slab, particle) = (bin_nu_t("slab", 0.0), bin_nu_t("particle", 0.0));
    assert!(
        (slab / particle - 1.0).abs() < 0.02,
        "lattice: {slab} vs {particle}"
    );
    let shifted = bin_nu_t("slab-shift", 0.0);
    assert!(
        (shifted / slab - 1.0).abs() < 1e-9,
        "a uniform velocity moved the slab's nu_T: {shifted} vs {slab}"
    );
}

/// `scene.transport_pressure` (issue 20, the transport-velocity formulation): the drift
/// moves each fluid particle with `u + tau a_t`, the background pressure's push, which is
/// zero on the lattice and points a displaced particle back towards its site; the
/// momentum equation then has no background pressure; every scheme's drift moves the
/// particles so. Refused where it cannot serve.
#[test]
fn the_transport_velocity_restores_a_displaced_particle_and_nothing_else() {
    use langevin_sph::sde::SdeSystem;
    use langevin_sph::sph::ParticleKind;
    let loaded = common::load(
        "channel-mixing-length.toml",
        &["scene.nx=10", "scene.transport_pressure=0.1"],
    );
    let p = loaded.resolved.channel().clone();
    assert_eq!(
        p.background_pressure, 0.0,
        "no background pressure in the momentum"
    );
    let (mut sys, mut y) = p.build::<2>();
    let tau = 0.5 * loaded.resolved.dt;
    sys.p.transport = sys.p.transport.map(|(pt, _)| (pt, tau));
    let n = sys.n();
    let push = |sys: &mut langevin_sph::sph::SphSystem<2>, y: &[f64]| {
        let mut out = vec![0.0; y.len()];
        sys.position_rates(0.0, y, &mut out);
        (0..n)
            .map(|i| {
                [
                    out[2 * i] - y[2 * n + 2 * i],
                    out[2 * i + 1] - y[2 * n + 2 * i + 1],
                ]
            })
            .collect::<Vec<_>>()
    };
    let on_lattice = push(&mut sys, &y);
    let scale = p.dx / tau;
    for (i, v) in on_lattice.iter().enumerate() {
        if sys.kind[i] == ParticleKind::Fluid {
            assert!(
                v[0].abs() < 1e-9 * scale && v[1].abs() < 1e-9 * scale,
                "particle {i}: {v:?}"
            );
        }
    }
    // A fluid particle in the middle of the channel, moved up by 0.2 dx.
    let i = (0..n)
        .filter(|&i| sys.kind[i] == ParticleKind::Fluid)
        .min_by(|&a, &b| {
            let d =
                |k: usize| (y[2 * k + 1] - 0.5 * p.width).abs() + (y[2 * k] - 0.5 * p.length).abs();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    y[2 * i + 1] += 0.2 * p.dx;
    let moved = push(&mut sys, &y);
    assert!(
        moved[i][1] < -1e-6 * scale,
        "not pushed back: {:?}",
        moved[i]
    );
    assert!(
        moved[i][0].abs() < 1e-9 * scale,
        "pushed along x: {:?}",
        moved[i]
    );
    // Every other scheme's drift moves the positions and the density the same way.
    let (mut split, mut whole) = (vec![0.0; y.len()], vec![0.0; y.len()]);
    sys.position_rates(0.0, &y, &mut split);
    sys.drift(0.0, &y, &mut whole);
    assert_eq!(&split[..2 * n], &whole[..2 * n], "positions' rates");
    assert_eq!(
        &split[4 * n..5 * n],
        &whole[4 * n..5 * n],
        "continuity's rates"
    );
    // The file's transport velocity gives way to a --set background pressure, said.
    let old = common::load(
        "channel-mixing-length.toml",
        &["scene.background_pressure=0.002"],
    );
    let q = old.resolved.channel();
    assert_eq!((q.transport_pressure, q.background_pressure), (None, 0.002));
    assert!(
        old.notes
            .iter()
            .any(|n| n.contains("replaces the file's scene.transport_pressure")),
        "{:?}",
        old.notes
    );
    // Refused: with a background pressure (in one file), with the GLM.
    let both = std::env::temp_dir().join(format!("tvf-both-{}.toml", std::process::id()));
    let text = std::fs::read_to_string(common::repo().join("ensembles/channel-mixing-length.toml"))
        .unwrap()
        .replace(
            "transport_pressure = 0.2",
            "transport_pressure = 0.2\nbackground_pressure = 0.002",
        )
        .replace(
            "../models/",
            &format!("{}/models/", common::repo().display()),
        );
    std::fs::write(&both, text).unwrap();
    for (file, sets, needle) in [
        (
            both.to_str().unwrap(),
            &[][..],
            "not with scene.background_pressure",
        ),
        (
            "channel-glm.toml",
            &["scene.transport_pressure=0.1"][..],
            "only for the laminar and eddy-viscosity",
        ),
    ] {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let Err(e) = langevin_sph::run::load(&common::repo().join("ensembles").join(file), &sets)
        else {
            panic!("{file} {sets:?}: not refused");
        };
        assert!(e.to_string().contains(needle), "{file}: {e}");
    }
}
