//! The accuracy floor of the SPH viscous operator on disordered particles (issue 20,
//! item 3): the channel's fluid particles moved off their lattice by a uniform random
//! displacement of up to `a dx` in each direction (a frozen disordered frame, the walls
//! in place, the densities as carried), every particle given the exact steady profile
//! (the laminar parabola; the 1-D mixing-length solution with its nu_T from the
//! operator's own gradient), and the operator's acceleration compared with its exact
//! value `-F`. The rms and largest error between two kernel supports from either wall and
//! 0.2 e from the centreline (where the mixing length's nu_T has its cusp), relative to F,
//! at nx = 20, 40, 80 (three frames each), and the observed order between successive
//! resolutions. The eddy-viscosity channel runs with the Morris term and with its
//! corrected form (`scene.viscous_form = "morris-corrected"`: the pair difference less its
//! linear part). Then the pressure operator (eq. 1's symmetric form) on the same frames:
//! every particle at rest at `rho_0` with the linear pressure `p_b + rho_0 F (e - y)` (its
//! exact acceleration `F` along y), with the channel's background pressure `p_b` (0.002
//! `rho_0 c_0^2`) and without it: the zeroth moment of a disordered neighbourhood times
//! `p / rho` is the error no consistent gradient has.
//! `cargo bench --bench disorder [-- --form WORD]` (the viscous rows of one form;
//! `--form pressure`: the pressure rows alone).

mod args;

use langevin_sph::sph::ParticleKind;

/// The region's rms and largest `|acc + F| / F` of one frame, and the rms over its bins
/// (one row, `dx` high, each) of the bin means of `(acc + F) / F`: what the mean flow
/// feels (the run's `/profiles/viscous_operator_error` is such a bin mean).
fn frame_error(file: &str, form: &str, nx: usize, a: f64, seed: u64) -> (f64, f64, f64) {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = langevin_sph::run::load(
        &repo.join("ensembles").join(file),
        &[
            format!("scene.nx={nx}"),
            format!("scene.viscous_form=\"{form}\""),
        ],
    )
    .expect("a shipped spec");
    let p = loaded.resolved.channel().clone();
    let (mut sys, mut y) = p.build::<2>();
    p.jitter(&sys.kind, &mut y, a, seed);
    let n = sys.n();
    let acc = sys.viscous_acceleration_of(&y, |z| p.steady(z));
    let inside: Vec<usize> = (0..n)
        .filter(|&i| sys.kind[i] == ParticleKind::Fluid && p.in_operator_region(y[2 * i + 1], true))
        .collect();
    let err = |i: usize| (acc[i] + p.body_force) / p.body_force;
    let rms = (inside.iter().map(|&i| err(i).powi(2)).sum::<f64>() / inside.len() as f64).sqrt();
    let max = inside.iter().map(|&i| err(i).abs()).fold(0.0, f64::max);
    let nb = (p.width / p.dx).round() as usize;
    let mut bins = vec![(0.0, 0usize); nb];
    for &i in &inside {
        let b = ((y[2 * i + 1] / p.dx) as usize).min(nb - 1);
        bins[b].0 += err(i);
        bins[b].1 += 1;
    }
    let means: Vec<f64> = bins
        .iter()
        .filter(|b| b.1 > 0)
        .map(|b| b.0 / b.1 as f64)
        .collect();
    let bin_rms = (means.iter().map(|m| m * m).sum::<f64>() / means.len() as f64).sqrt();
    (rms, max, bin_rms)
}

/// The pressure operator's rms and largest `|a_y - F| / F` on one jittered frame (the same
/// region as [`frame_error`]), with background pressure `pb` (Pa) under the linear field.
fn pressure_error(nx: usize, a: f64, seed: u64, with_background: bool) -> (f64, f64) {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = langevin_sph::run::load(
        &repo.join("ensembles").join("channel-mixing-length.toml"),
        // The background pressure in the momentum (the ensemble's transport velocity has
        // none there).
        &[
            format!("scene.nx={nx}"),
            "scene.background_pressure=0.002".into(),
        ],
    )
    .expect("a shipped spec");
    let p = loaded.resolved.channel().clone();
    let (mut sys, mut y) = p.build::<2>();
    p.jitter(&sys.kind, &mut y, a, seed);
    let n = sys.n();
    y[2 * n..4 * n].fill(0.0);
    y[4 * n..5 * n].fill(p.density);
    sys.field_passes(&y);
    let e = 0.5 * p.width;
    let pb = if with_background {
        p.background_pressure * p.density * p.sound_speed.powi(2)
    } else {
        0.0
    };
    let f = p.body_force;
    for i in 0..n {
        sys.fields.p[i] = pb + p.density * f * (e - y[2 * i + 1]);
    }
    let mut rates = vec![0.0; y.len()];
    sys.pair_rates(&y, &mut rates);
    let errs: Vec<f64> = (0..n)
        .filter(|&i| {
            sys.kind[i] == ParticleKind::Fluid && p.in_operator_region(y[2 * i + 1], false)
        })
        .map(|i| (rates[2 * n + 2 * i + 1] - f) / f)
        .collect();
    let rms = (errs.iter().map(|x| x * x).sum::<f64>() / errs.len() as f64).sqrt();
    let max = errs.iter().map(|x| x.abs()).fold(0.0, f64::max);
    (rms, max)
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let only = args::word("--form");
    println!(
        "scene                      form               nx   a (dx)   rms |err|/F   max |err|/F   order (rms)   bin-mean rms"
    );
    for (file, form) in [
        ("poiseuille-laminar.toml", "morris"),
        ("channel-mixing-length.toml", "morris"),
        ("channel-mixing-length.toml", "morris-corrected"),
    ] {
        if only.as_ref().is_some_and(|w| w != form) {
            continue;
        }
        if only.as_deref() == Some("pressure") {
            continue;
        }
        for a in [0.0, 0.05, 0.1, 0.2, 0.3] {
            let mut last: Option<f64> = None;
            for nx in [20, 40, 80] {
                // Three frames (seeds) per point: their mean rms and largest error.
                let e: Vec<(f64, f64, f64)> =
                    (0..3).map(|s| frame_error(file, form, nx, a, s)).collect();
                let rms = e.iter().map(|x| x.0).sum::<f64>() / 3.0;
                let max = e.iter().map(|x| x.1).fold(0.0, f64::max);
                let bin = e.iter().map(|x| x.2).sum::<f64>() / 3.0;
                let order = last.map_or(String::from("-"), |l| format!("{:.2}", (l / rms).log2()));
                println!(
                    "{file:<26} {form:<18} {nx:>3}   {a:>5.2}    {rms:>10.3e}    {max:>10.3e}    {order:<11}   {bin:>10.3e}"
                );
                last = Some(rms);
            }
        }
    }
    if only.as_ref().is_some_and(|w| w != "pressure") {
        return;
    }
    println!();
    println!("pressure operator, linear p (exact a_y = F), interior beyond two supports");
    println!("background        nx   a (dx)   rms |err|/F   max |err|/F   order (rms)");
    for with_background in [true, false] {
        let label = if with_background {
            "p_b = 0.002 rho c^2"
        } else {
            "none"
        };
        for a in [0.0, 0.05, 0.1, 0.3] {
            let mut last: Option<f64> = None;
            for nx in [20, 40, 80] {
                let e: Vec<(f64, f64)> = (0..3)
                    .map(|s| pressure_error(nx, a, s, with_background))
                    .collect();
                let rms = e.iter().map(|x| x.0).sum::<f64>() / 3.0;
                let max = e.iter().map(|x| x.1).fold(0.0, f64::max);
                let order = last.map_or(String::from("-"), |l| format!("{:.2}", (l / rms).log2()));
                println!(
                    "{label:<17} {nx:>3}   {a:>5.2}    {rms:>10.3e}    {max:>10.3e}    {order}"
                );
                last = Some(rms);
            }
        }
    }
}
