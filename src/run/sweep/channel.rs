//! The channel sweep: scheme x dt x nx on the laminar or the turbulent channel, each run
//! against the scene's own reference (laminar: relative L2 against the Morris series at
//! the last output; turbulent: the averaged profile against the 1-D solution over
//! y+ >= 100), with its wall time. By default each scheme runs at 1, 1/2 and 1/4 of its
//! own stable step, so that every scheme is seen where it is cheapest.

use super::{axis, write_csv, Axes};
use crate::error::ConfigError;
use crate::io::plot::{plot, Figure, Legend, Series, Shape};
use crate::run::channel;
use crate::run::Loaded;
use crate::run::RunOptions;
use crate::sde::Scheme;
use anyhow::{Context, Result};

/// One run of the sweep.
#[derive(Clone, Debug)]
pub struct Row {
    pub scheme: Scheme,
    pub dt: f64,
    /// `dt` over the scheme's stable step on the scene (what `integrator.cfl` means).
    pub cfl: f64,
    pub nx: usize,
    /// `ok`, `refused` (before the run) or `failed` (during it).
    pub status: &'static str,
    pub steps: u64,
    pub drift_evaluations: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub error: f64,
    pub message: String,
}

const HEADER: &str = "scheme,dt,cfl,nx,status,steps,drift_evaluations,wall_seconds,\
particle_steps_per_second,error,message";

impl Row {
    fn csv(&self) -> String {
        format!(
            "{},{:.6e},{:.4},{},{},{},{},{:.4},{:.4e},{:.6e},\"{}\"",
            self.scheme.name(),
            self.dt,
            self.cfl,
            self.nx,
            self.status,
            self.steps,
            self.drift_evaluations,
            self.wall_seconds,
            self.particle_steps_per_second,
            self.error,
            self.message.replace('"', "'")
        )
    }
}

/// Run every combination (each run uses all threads), then write the CSV and the plot.
pub fn run(base: &Loaded, axes: &Axes, opts: &RunOptions) -> Result<Vec<Row>> {
    let nx0 = base.resolved.channel().nx;
    let schemes = axis(
        &axes.schemes,
        vec![Scheme::KickDriftKick, Scheme::Weak2, Scheme::EulerMaruyama],
    );
    let nxs = axis(&axes.nx, vec![(nx0 / 2).max(4), nx0]);
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating {}", opts.out.display()))?;
    if opts.progress {
        println!("{HEADER}");
    }
    let mut rows = Vec::new();
    for &scheme in &schemes {
        for &nx in &nxs {
            // The scheme's stable step at this resolution, from the resolved scene (a
            // resolution the scene refuses, or a scheme that cannot serve it, is refused
            // at every dt, by its row).
            let limit = base
                .with(|s| {
                    s.integrator.dt = None;
                    s.scene.nx = Some(nx);
                })
                .map_or(f64::NAN, |l| l.resolved.channel().stable_step_limit(scheme));
            let dts = match (axes.dts.is_empty(), limit.is_nan()) {
                (true, false) => vec![limit, 0.5 * limit, 0.25 * limit],
                (true, true) => vec![f64::NAN],
                (false, _) => axes.dts.clone(),
            };
            for dt in dts {
                let point = base.with(|s| {
                    s.integrator.scheme = Some(scheme);
                    s.integrator.dt = (!dt.is_nan()).then_some(dt);
                    s.scene.nx = Some(nx);
                });
                let row = one(point, scheme, dt, dt / limit, nx);
                if opts.progress {
                    println!("{}", row.csv());
                }
                rows.push(row);
            }
        }
    }
    let lines: Vec<String> = rows.iter().map(Row::csv).collect();
    write_csv(&opts.out, HEADER, &lines)?;
    plots(base, &rows, &schemes, &nxs, &opts.out)?;
    Ok(rows)
}

fn one(point: Result<Loaded, ConfigError>, scheme: Scheme, dt: f64, cfl: f64, nx: usize) -> Row {
    let mut row = Row {
        scheme,
        dt,
        cfl,
        nx,
        status: "ok",
        steps: 0,
        drift_evaluations: 0,
        wall_seconds: 0.0,
        particle_steps_per_second: 0.0,
        error: f64::NAN,
        message: String::new(),
    };
    let loaded = match point {
        Ok(l) => l,
        Err(e) => {
            row.status = "refused";
            row.message = e.to_string();
            return row;
        }
    };
    let r = channel::integrate(&loaded, false);
    row.steps = r.steps;
    row.drift_evaluations = r.drift_evaluations;
    row.wall_seconds = r.wall_seconds;
    row.particle_steps_per_second = r.fluid as f64 * r.steps as f64 / r.wall_seconds.max(1e-12);
    if let Some((f, ..)) = &r.failure {
        row.status = "failed";
        row.message = f.to_string();
        return row;
    }
    row.error = match channel::wall_units(&r, &loaded.resolved) {
        Some(w) => w.error_vs_1d,
        None => r.errors.last().map_or(f64::NAN, |e| e.rel_l2),
    };
    row
}

fn plots(
    base: &Loaded,
    rows: &[Row],
    schemes: &[Scheme],
    nxs: &[usize],
    out: &std::path::Path,
) -> Result<()> {
    // Colour: the scheme; marker shape: nx; each point labelled with its dt.
    // Every line first, then every marker: a scheme's points stay on top of the lines of
    // the schemes that coincide with it.
    let (mut series, mut markers) = (Vec::new(), Vec::new());
    for (colour, &scheme) in schemes.iter().enumerate() {
        for (k, &nx) in nxs.iter().enumerate() {
            let shape = Shape::ALL[k % Shape::ALL.len()];
            let mut pts: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scheme == scheme && r.nx == nx && r.status == "ok")
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds));
            let xy: Vec<(f64, f64)> = pts.iter().map(|r| (r.wall_seconds, r.error)).collect();
            let labels = pts
                .iter()
                .map(|r| format!("dt {}", crate::io::plot::brief(r.dt)))
                .collect();
            // The schemes' errors may coincide (the spatial error dominates): each later
            // scheme's line narrower, on top of the earlier ones.
            let width = 2 + 3 * (schemes.len() - 1 - colour) as u32;
            series.push(Series::line("", xy.clone(), colour).wide(width));
            markers.push(
                Series::markers(format!("{} nx={nx}", scheme.name()), xy, colour)
                    .shaped(shape)
                    .labelled(labels),
            );
        }
    }
    series.extend(markers);
    if series.is_empty() {
        return Ok(());
    }
    let turbulent = base.resolved.channel().turbulent.is_some();
    plot(
        &out.join("sweep-error.png"),
        &Figure {
            title: if turbulent {
                "Turbulent channel: error against wall time"
            } else {
                "Laminar channel: error against wall time"
            },
            x_label: "wall time (s); a line joins the steps dt of one scheme and nx (coinciding lines nest)",
            y_label: if turbulent {
                "profile error vs 1-D solution (rel. L2, y+ >= 100)"
            } else {
                "rel. L2 error vs Morris series at the end"
            },
            log_x: true,
            log_y: true,
            legend: Legend::UpperRight,
        },
        &series,
    )
}
