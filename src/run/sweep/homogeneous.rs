//! The homogeneous sweep: the same ensemble for every combination of scheme x dt x N
//! (particles per member) x M (members), each run against its exact moments; two plots
//! of error against wall time.

use super::{axis, write_csv, Axes};
use crate::config::Loaded;
use crate::io::plot::{plot, Figure, Legend, Series, Shape};
use crate::run::homogeneous::{default_dt, integrate};
use crate::run::RunOptions;
use crate::scene::homogeneous::Homogeneous;
use crate::sde::Scheme;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// One run of the sweep.
#[derive(Clone, Debug)]
pub struct Row {
    pub scheme: Scheme,
    pub dt: f64,
    pub omega_dt: f64,
    pub shear_dt: f64,
    pub particles: usize,
    pub members: usize,
    /// `ok`, `refused` (before the run, e.g. Euler–Maruyama beyond its limit) or `failed`.
    pub status: &'static str,
    pub steps: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    /// Largest `|mean - reference| / SE` over outputs and components.
    pub max_deviation_se: f64,
    /// Frobenius relative error of the Reynolds stress at the last output.
    pub relative_error: f64,
    /// The part of it the ensemble size explains: `||SE|| / ||R_ref||` at the last output.
    pub relative_stderr: f64,
    pub message: String,
}

const HEADER: &str = "scheme,dt,omega_dt,shear_dt,particles,members,status,steps,wall_seconds,\
particle_steps_per_second,max_deviation_se,relative_error,relative_stderr,message";

impl Row {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{:.4},{:.4e},{:.3},{:.5e},{:.5e},\"{}\"",
            self.scheme.name(),
            self.dt,
            self.omega_dt,
            self.shear_dt,
            self.particles,
            self.members,
            self.status,
            self.steps,
            self.wall_seconds,
            self.particle_steps_per_second,
            self.max_deviation_se,
            self.relative_error,
            self.relative_stderr,
            self.message.replace('"', "'")
        )
    }
}

/// Fill empty axes: exponential, weak2, Euler–Maruyama; dt x {8, 4, 2, 1, 1/2} of the
/// file's dt; N/4 and N; M/4 (at least 2) and M.
fn resolve(base: &Loaded, axes: &Axes) -> Axes {
    let sc = Homogeneous::from_spec(&base.spec);
    let dt0 = default_dt(base, &sc);
    let (n, m) = (sc.particles, base.spec.ensemble.members);
    Axes {
        schemes: axis(
            &axes.schemes,
            vec![Scheme::Exponential, Scheme::Weak2, Scheme::EulerMaruyama],
        ),
        dts: axis(
            &axes.dts,
            [8.0, 4.0, 2.0, 1.0, 0.5].iter().map(|f| f * dt0).collect(),
        ),
        particles: axis(&axes.particles, vec![(n / 4).max(1), n]),
        members: axis(&axes.members, vec![(m / 4).max(2), m]),
        nx: Vec::new(),
    }
}

/// Run every combination (each run uses all threads), then write the CSV and plots.
pub fn run(base: &Loaded, axes: &Axes, opts: &RunOptions) -> Result<Vec<Row>> {
    let axes = resolve(base, axes);
    if let Some(m) = axes.members.iter().find(|&&m| m < 2) {
        bail!("--members {m}: allowed 2 or more (standard errors are estimated across members)");
    }
    let every = base.spec.time.output_every;
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating {}", opts.out.display()))?;
    let mut rows = Vec::new();
    if opts.progress {
        println!("{HEADER}");
    }
    for &scheme in &axes.schemes {
        for &n in &axes.particles {
            for &m in &axes.members {
                for &dt in &axes.dts {
                    let point = base.with(|s| {
                        s.integrator.scheme = Some(scheme);
                        s.integrator.dt = Some(dt);
                        s.scene.particles = Some(n);
                        s.ensemble.members = m;
                        if let Some(every) = every {
                            s.time.output_every = Some(output_interval(every, dt, s.time.end));
                        }
                    });
                    let row = one(point, scheme, dt, n, m);
                    if opts.progress {
                        println!("{}", row.csv());
                    }
                    rows.push(row);
                }
            }
        }
    }
    let lines: Vec<String> = rows.iter().map(Row::csv).collect();
    write_csv(&opts.out, HEADER, &lines)?;
    plots(&rows, &axes, &opts.out)?;
    Ok(rows)
}

/// The output interval of a sweep point: uniform steps need a multiple of `dt`, and the
/// outputs must land on `end`, so the smallest multiple of `dt` not below `every` that
/// divides `end` (or `end` itself).
fn output_interval(every: f64, dt: f64, end: f64) -> f64 {
    let steps = (end / dt).round().max(1.0) as u64;
    let k0 = (every / dt * (1.0 - 1e-9)).ceil().max(1.0) as u64;
    (k0..=steps)
        .find(|k| steps.is_multiple_of(*k))
        .map_or(end, |k| end / (steps / k) as f64)
}

/// One point: refused (configuration or scheme), failed (during the run) or measured.
fn one(
    point: Result<Loaded, crate::error::ConfigError>,
    scheme: Scheme,
    dt: f64,
    n: usize,
    m: usize,
) -> Row {
    let mut row = Row {
        scheme,
        dt,
        omega_dt: f64::NAN,
        shear_dt: f64::NAN,
        particles: n,
        members: m,
        status: "ok",
        steps: 0,
        wall_seconds: 0.0,
        particle_steps_per_second: 0.0,
        max_deviation_se: f64::NAN,
        relative_error: f64::NAN,
        relative_stderr: f64::NAN,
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
    let sc = Homogeneous::from_spec(&loaded.spec);
    row.omega_dt = sc.omega * dt;
    row.shear_dt = sc.shear_rate * dt;
    let r = match integrate(&loaded, false) {
        Ok(r) => r,
        Err(e) => {
            row.status = "refused";
            row.message = format!("{e:#}");
            return row;
        }
    };
    row.steps = r.steps;
    row.wall_seconds = r.wall_seconds;
    row.particle_steps_per_second = (n * m) as f64 * r.steps as f64 / r.wall_seconds.max(1e-12);
    if let Some(f) = r.members.iter().find_map(|mm| mm.failure.as_ref()) {
        row.status = "failed";
        row.message = f.to_string();
        return row;
    }
    let s = r.stats();
    let last = r.times.len() - 1;
    row.max_deviation_se = s.max_deviation_in_se(&r.reference);
    row.relative_error = s.relative_error(last, &r.reference[last]);
    row.relative_stderr = s.relative_stderr(last, &r.reference[last]);
    row
}

fn plots(rows: &[Row], axes: &Axes, out: &Path) -> Result<()> {
    // Colour: the ensemble size (N, M); marker shape: the scheme. The statistical floor of
    // a size is drawn in its colour.
    let sizes: Vec<(usize, usize)> = axes
        .particles
        .iter()
        .flat_map(|&n| axes.members.iter().map(move |&m| (n, m)))
        .collect();
    let colour = |n: usize, m: usize| sizes.iter().position(|&s| s == (n, m)).unwrap_or(0);
    let (mut rel, mut dev) = (Vec::new(), Vec::new());
    for (k, &scheme) in axes.schemes.iter().enumerate() {
        let shape = Shape::ALL[k % Shape::ALL.len()];
        for &(n, m) in &sizes {
            let mut pts: Vec<&Row> = rows
                .iter()
                .filter(|r| {
                    r.scheme == scheme && r.particles == n && r.members == m && r.status == "ok"
                })
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds));
            let name = format!("{} N={n} M={m}", scheme.name());
            let xy = |f: &dyn Fn(&Row) -> f64| -> Vec<(f64, f64)> {
                pts.iter().map(|r| (r.wall_seconds, f(r))).collect()
            };
            let c = colour(n, m);
            rel.push(Series::line("", xy(&|r| r.relative_error), c));
            rel.push(Series::markers(name.clone(), xy(&|r| r.relative_error), c).shaped(shape));
            dev.push(Series::line("", xy(&|r| r.max_deviation_se), c));
            dev.push(Series::markers(name, xy(&|r| r.max_deviation_se), c).shaped(shape));
        }
    }
    if rel.is_empty() {
        return Ok(());
    }
    let ok: Vec<&Row> = rows.iter().filter(|r| r.status == "ok").collect();
    let (t0, t1) = ok.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.wall_seconds), b.max(r.wall_seconds))
    });
    // The statistical floor of each ensemble size: ||SE|| / ||R|| at the end, across the
    // whole wall-time range so that every run can be read against it.
    for &(n, m) in &sizes {
        let pts: Vec<&&Row> = ok
            .iter()
            .filter(|r| r.particles == n && r.members == m)
            .collect();
        if pts.is_empty() {
            continue;
        }
        // The smallest: a run that drifted away inflates its own SE with its spread.
        let floor = pts
            .iter()
            .map(|r| r.relative_stderr)
            .fold(f64::INFINITY, f64::min);
        rel.push(Series::line(
            format!("statistical error N={n} M={m}"),
            vec![(t0, floor), (t1, floor)],
            colour(n, m),
        ));
    }
    plot(
        &out.join("sweep-relative-error.png"),
        &Figure {
            title: "Reynolds stress at the end: error against wall time",
            x_label: "wall time (s); a line joins the steps dt of one scheme and size",
            y_label: "||R - R_exact|| / ||R_exact||",
            log_x: true,
            log_y: true,
            legend: Legend::Right,
        },
        &rel,
    )?;
    dev.push(Series::line(
        "3 standard errors",
        vec![(t0, 3.0), (t1, 3.0)],
        6,
    ));
    plot(
        &out.join("sweep-standard-errors.png"),
        &Figure {
            title: "Largest deviation from the exact moments, in standard errors",
            x_label: "wall time (s); a line joins the steps dt of one scheme and size",
            y_label: "max |R - R_exact| / SE",
            log_x: true,
            log_y: false,
            legend: Legend::Right,
        },
        &dev,
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn output_intervals_are_multiples_of_dt_that_divide_the_end() {
        use super::output_interval;
        // 0.6 = 3 dt does not divide 20; 0.8 = 4 dt does.
        assert_eq!(output_interval(0.5, 0.2, 20.0), 0.8);
        assert_eq!(output_interval(0.5, 0.1, 20.0), 0.5);
        assert_eq!(output_interval(5.0, 40.0, 50.0), 50.0);
        assert_eq!(output_interval(0.5, 0.4, 20.0), 0.8);
    }
}
