//! The channel's plots: `profiles.png` (laminar: against the Morris series; turbulent:
//! the paper's Fig. 2 in wall units), `profile.png` (turbulent, in m and m/s) and
//! `shear_stress.png` (turbulent: viscous, eddy and total, the mean profile's and the pair
//! forces' against `u*^2 (1 - y/e)`).

use super::profiles::{mean_and_stderr, Bins, ProfileFrame, Quantity};
use super::ChannelRun;
use crate::closure::wall::LogLaw;
use crate::io::plot::{plot, Figure, Legend, Series, Shape};
use crate::scene::mixing_length::MixingLengthChannel;
use anyhow::Result;
use std::path::Path;

/// `y+` at 301 points evenly spaced in `ln y+` over `(lo, hi)`.
fn log_grid((lo, hi): (f64, f64)) -> impl Iterator<Item = f64> {
    (0..=300).map(move |j| lo * (hi / lo).powf(j as f64 / 300.0))
}

/// U+ of a 1-D channel against y+ (wall units of `us`) over `y_plus`, from its wall
/// function's point `delta` on.
pub fn wall_units_line(
    name: impl Into<String>,
    channel: &MixingLengthChannel,
    us: f64,
    y_plus: (f64, f64),
    colour: usize,
) -> Series {
    let nu = channel.nu;
    Series::line(
        name,
        log_grid(y_plus)
            .filter(|&yp| yp * nu / us >= channel.delta())
            .map(|yp| (yp, channel.velocity(yp * nu / us) / us))
            .collect(),
        colour,
    )
}

/// The log law `ln(y+)/kappa + B` over `y_plus`.
pub fn log_law_line(law: &LogLaw, y_plus: (f64, f64), colour: usize) -> Series {
    Series::line(
        format!("log law ln(y+)/{} + {}", law.kappa, law.b),
        log_grid(y_plus).map(|yp| (yp, law.u_plus(yp))).collect(),
        colour,
    )
}

pub fn laminar(r: &ChannelRun, path: &Path) -> Result<()> {
    let d = r.scene.dimension;
    let n = r.kind.len();
    let u_max = r.scene.u_max();
    let (mut series, mut errors) = (Vec::new(), Vec::new());
    for (k, &t) in r.frames.time.iter().enumerate() {
        let pos = &r.frames.position[k * n * d..(k + 1) * n * d];
        let vel = &r.frames.velocity[k * n * d..(k + 1) * n * d];
        let fluid = || (0..n).filter(|&i| r.kind[i] == 0);
        let line: Vec<(f64, f64)> = (0..=200)
            .map(|j| {
                let y = r.scene.width * j as f64 / 200.0;
                (r.scene.reference(y, t) * 1e3, y * 1e3)
            })
            .collect();
        series.push(Series::line(format!("Morris series, t = {t} s"), line, k));
        let pts: Vec<(f64, f64)> = fluid()
            .map(|i| (vel[i * d] * 1e3, pos[i * d + 1] * 1e3))
            .collect();
        series.push(Series::markers(format!("SPH, t = {t} s"), pts, k));
        let err: Vec<(f64, f64)> = fluid()
            .map(|i| {
                let y = pos[i * d + 1];
                (
                    100.0 * (vel[i * d] - r.scene.reference(y, t)) / u_max,
                    y * 1e3,
                )
            })
            .collect();
        errors.push(
            Series::markers(format!("t = {t} s"), err, k).shaped(Shape::ALL[k % Shape::ALL.len()]),
        );
    }
    plot(
        path,
        &Figure {
            title: "Start-up Poiseuille flow: SPH (markers) against the Morris series (lines)",
            x_label: "velocity u_x (mm/s)",
            y_label: "height y (mm)",
            log_x: false,
            log_y: false,
            legend: Legend::Right,
        },
        &series,
    )?;
    // The error, which the profiles are too close to show.
    let mut zero = Series::line("zero", vec![(0.0, 0.0), (0.0, r.scene.width * 1e3)], 6);
    zero.name = "no error".into();
    errors.insert(0, zero);
    plot(
        &path.with_file_name("profiles_error.png"),
        &Figure {
            title: "Start-up Poiseuille flow: SPH minus the Morris series, per particle",
            x_label: "(u_x - u_Morris) / u_max (%)",
            y_label: "height y (mm)",
            log_x: false,
            log_y: false,
            legend: Legend::Right,
        },
        &errors,
    )
}

/// `profiles.png`, `profile.png` and `shear_stress.png` of a turbulent channel.
pub fn turbulent(
    r: &ChannelRun,
    bins: &Bins,
    avg: &[&ProfileFrame],
    u: &[f64],
    u_se: &[f64],
    out: &Path,
) -> Result<()> {
    let t = r.scene.turbulent.as_ref().expect("turbulent scene");
    let rf = &t.reference;
    let (nu, us) = (rf.nu, rf.u_star);
    let half = 0.5 * r.scene.width;
    let centres = bins.centres();
    let lower: Vec<usize> = (0..bins.count).filter(|&b| centres[b] < half).collect();
    let t0 = avg.first().map_or(0.0, |f| f.time);
    let t1 = avg.last().map_or(0.0, |f| f.time);
    // Fig. 2: U+ against y+ (lower half), with the log law and the 1-D solution.
    let bars: Vec<f64> = lower
        .iter()
        .map(|&b| {
            if u_se[b].is_finite() {
                3.0 * u_se[b] / us
            } else {
                0.0
            }
        })
        .collect();
    let widest = bars.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut sph = Series::markers(
        format!("SPH, mean over t = {t0:.2} to {t1:.2} s (bars: 3 SE, at most {widest:.2e})"),
        lower
            .iter()
            .map(|&b| (centres[b] * us / nu, u[b] / us))
            .collect(),
        0,
    );
    sph.y_err = bars;
    let y_plus = (0.5 * centres[0] * us / nu, half * us / nu);
    let one_d = wall_units_line("1-D mixing-length solution", rf, us, y_plus, 1);
    let log_law = log_law_line(&rf.law, y_plus, 2);
    let title = format!(
        "Turbulent channel, mixing length, Re = {:.0}: U+ against y+ (u* = {:.4} m/s)",
        r.scene.reynolds, us
    );
    plot(
        &out.join("profiles.png"),
        &Figure {
            title: &title,
            x_label: "y+ = y u*/nu (lower half)",
            y_label: "U+ = U/u*",
            log_x: true,
            log_y: false,
            legend: crate::io::plot::Legend::LowerRight,
        },
        &[log_law, one_d, sph],
    )?;
    // The profile in metres and m/s across the whole channel.
    let sph_si = Series::markers(
        "SPH bin means",
        (0..bins.count).map(|b| (u[b], centres[b] * 1e3)).collect(),
        0,
    );
    let one_d_si = Series::line(
        "1-D mixing-length solution",
        (0..=400)
            .map(|j| {
                let y = r.scene.width * j as f64 / 400.0;
                (rf.velocity(y), y * 1e3)
            })
            .collect(),
        1,
    );
    plot(
        &out.join("profile.png"),
        &Figure {
            title: "Turbulent channel: time-averaged velocity profile",
            x_label: "velocity u_x (m/s)",
            y_label: "height y (mm)",
            log_x: false,
            log_y: false,
            legend: Default::default(),
        },
        &[one_d_si, sph_si],
    )?;
    // Shear stresses (in units of u*^2) against the force balance.
    let u2 = us * us;
    let scaled = |get: Quantity| -> Vec<(f64, f64)> {
        let (mean, _) = mean_and_stderr(bins.count, avg, get);
        centres
            .iter()
            .zip(mean)
            .map(|(y, m)| (y * 1e3, m / u2))
            .collect()
    };
    let (visc, eddy, total, pair, model) = (
        scaled(|f| &f.viscous),
        scaled(|f| &f.eddy),
        scaled(|f| &f.total),
        scaled(|f| &f.pair),
        scaled(|f| &f.mean_profile),
    );
    // What the wall pairs pass: the pair forces' flux across each wall's plane, drawn on
    // the walls (the stress wall function makes it the near-wall particles' u*^2).
    let n = avg.len().max(1) as f64;
    let wall_flux: [f64; 2] =
        std::array::from_fn(|w| avg.iter().map(|f| f.pair_wall[w]).sum::<f64>() / n);
    let wall = Series::markers(
        "passed by the wall pairs (across y = 0 and y = W)",
        vec![
            (0.0, wall_flux[0] / u2),
            (r.scene.width * 1e3, wall_flux[1] / u2),
        ],
        3,
    )
    .shaped(crate::io::plot::Shape::Diamond);
    let exact = Series::line(
        "force balance (1 - y/e)",
        vec![(0.0, 1.0), (r.scene.width * 1e3, -1.0)],
        6,
    );
    plot(
        &out.join("shear_stress.png"),
        &Figure {
            title: "Turbulent channel: shear stress / u*^2 (time-averaged)",
            x_label: "height y (mm)",
            y_label: "stress / u*^2",
            log_x: false,
            log_y: false,
            legend: Default::default(),
        },
        &[
            exact,
            Series::line(
                "(nu + nu_T) du/dy of each particle, bin mean (line)",
                total,
                0,
            ),
            Series::line("(nu + nu_T) dU/dy of the bins' mean profile", model, 5),
            Series::markers("eddy nu_T du/dy", eddy, 1),
            Series::markers("viscous nu du/dy", visc, 2),
            Series::markers("carried by the pair forces across each bin centre", pair, 4)
                .shaped(crate::io::plot::Shape::Square),
            wall,
        ],
    )
}
