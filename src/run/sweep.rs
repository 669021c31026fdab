//! `langevin-sph sweep`: speed against error. The same homogeneous ensemble for every
//! combination of scheme x dt x N (particles per member) x M (members), each run against
//! its exact reference; writes `sweep.csv` and two plots of error against wall time.

use super::homogeneous::{default_dt, integrate};
use super::RunOptions;
use crate::config;
use crate::io::atomic::write_atomic;
use crate::io::plot::{plot, Figure, Series};
use crate::scene::homogeneous::Homogeneous;
use crate::sde::Scheme;
use anyhow::{bail, Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The axes of the sweep; empty axes take their defaults from the ensemble file.
#[derive(Clone, Debug, Default)]
pub struct Axes {
    pub schemes: Vec<Scheme>,
    pub dts: Vec<f64>,
    pub particles: Vec<usize>,
    pub members: Vec<usize>,
}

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

/// Fill empty axes: all schemes; dt x {8, 4, 2, 1, 1/2} of the file's dt; N/4 and N; M/4
/// (at least 2) and M. Also returns the file's `time.output_every`.
fn resolve(path: &Path, sets: &[String], axes: &Axes) -> Result<(Axes, Option<f64>)> {
    let loaded = config::load(path, sets)?;
    if !loaded.spec.scene.kind.is_homogeneous() {
        bail!(
            "{}: sweep needs a homogeneous scene (frozen-ou, homogeneous-shear, decaying-isotropic); \
             the channel's speed against error is `cargo bench --bench poiseuille`",
            path.display()
        );
    }
    let sc = Homogeneous::from_spec(&loaded.spec);
    let dt0 = default_dt(&loaded, &sc);
    let (n, m) = (sc.particles, loaded.spec.ensemble.members);
    let or = |v: &Vec<usize>, d: Vec<usize>| {
        let mut v = if v.is_empty() { d } else { v.clone() };
        v.dedup();
        v
    };
    let axes = Axes {
        schemes: if axes.schemes.is_empty() {
            vec![Scheme::Exponential, Scheme::Weak2, Scheme::EulerMaruyama]
        } else {
            axes.schemes.clone()
        },
        dts: if axes.dts.is_empty() {
            [8.0, 4.0, 2.0, 1.0, 0.5].iter().map(|f| f * dt0).collect()
        } else {
            axes.dts.clone()
        },
        particles: or(&axes.particles, vec![(n / 4).max(1), n]),
        members: or(&axes.members, vec![(m / 4).max(2), m]),
    };
    Ok((axes, loaded.spec.time.output_every))
}

/// Run every combination (each run uses all threads), then write the CSV and plots.
pub fn run(path: &Path, sets: &[String], axes: &Axes, opts: &RunOptions) -> Result<Vec<Row>> {
    let (axes, every) = resolve(path, sets, axes)?;
    if let Some(m) = axes.members.iter().find(|&&m| m < 2) {
        bail!("--members {m}: allowed 2 or more (standard errors are estimated across members)");
    }
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating {}", opts.out.display()))?;
    let mut rows = Vec::new();
    if opts.progress {
        eprintln!("{HEADER}");
    }
    for &scheme in &axes.schemes {
        for &n in &axes.particles {
            for &m in &axes.members {
                for &dt in &axes.dts {
                    let mut s = sets.to_vec();
                    s.extend([
                        format!("integrator.scheme=\"{}\"", scheme.name()),
                        format!("integrator.dt={dt}"),
                        format!("scene.particles={n}"),
                        format!("ensemble.members={m}"),
                    ]);
                    // Uniform steps: an output interval shorter than dt, or not a
                    // multiple of it, becomes the next multiple of dt.
                    if let Some(every) = every {
                        let k = (every / dt * (1.0 - 1e-9)).ceil().max(1.0);
                        s.push(format!("time.output_every={}", k * dt));
                    }
                    let row = one(path, &s, scheme, dt, n, m)?;
                    if opts.progress {
                        eprintln!("{}", row.csv());
                    }
                    rows.push(row);
                }
            }
        }
    }
    let mut text = format!("{HEADER}\n");
    for r in &rows {
        writeln!(text, "{}", r.csv())?;
    }
    let csv = opts.out.join("sweep.csv");
    write_atomic(&csv, |tmp| {
        std::fs::write(tmp, &text).with_context(|| format!("writing {}", tmp.display()))
    })?;
    plots(&rows, &axes, &opts.out)?;
    Ok(rows)
}

fn one(path: &Path, sets: &[String], scheme: Scheme, dt: f64, n: usize, m: usize) -> Result<Row> {
    let loaded = config::load(path, sets)?;
    let sc = Homogeneous::from_spec(&loaded.spec);
    let mut row = Row {
        scheme,
        dt,
        omega_dt: sc.omega * dt,
        shear_dt: sc.shear_rate * dt,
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
    let r = match integrate(&loaded, false) {
        Ok(r) => r,
        Err(e) => {
            row.status = "refused";
            row.message = format!("{e:#}");
            return Ok(row);
        }
    };
    row.steps = r.steps;
    row.wall_seconds = r.wall_seconds;
    row.particle_steps_per_second = (n * m) as f64 * r.steps as f64 / r.wall_seconds.max(1e-12);
    if let Some(f) = r.members.iter().find_map(|mm| mm.failure.as_ref()) {
        row.status = "failed";
        row.message = f.to_string();
        return Ok(row);
    }
    let s = r.stats();
    let last = r.times.len() - 1;
    row.max_deviation_se = s.max_deviation_in_se(&r.reference);
    row.relative_error = s.relative_error(last, &r.reference[last]);
    row.relative_stderr = s.relative_stderr(last, &r.reference[last]);
    Ok(row)
}

fn plots(rows: &[Row], axes: &Axes, out: &Path) -> Result<()> {
    let mut rel = Vec::new();
    let mut dev = Vec::new();
    let mut color = 0;
    for &scheme in &axes.schemes {
        for &n in &axes.particles {
            for &m in &axes.members {
                let pts: Vec<&Row> = rows
                    .iter()
                    .filter(|r| {
                        r.scheme == scheme && r.particles == n && r.members == m && r.status == "ok"
                    })
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let name = format!("{} N={n} M={m}", scheme.name());
                let xy = |f: &dyn Fn(&Row) -> f64| -> Vec<(f64, f64)> {
                    pts.iter().map(|r| (r.wall_seconds, f(r))).collect()
                };
                rel.push(Series::line("", xy(&|r| r.relative_error), color));
                rel.push(Series::markers(
                    name.clone(),
                    xy(&|r| r.relative_error),
                    color,
                ));
                dev.push(Series::line("", xy(&|r| r.max_deviation_se), color));
                dev.push(Series::markers(name, xy(&|r| r.max_deviation_se), color));
                color += 1;
            }
        }
    }
    if rel.is_empty() {
        return Ok(());
    }
    // The statistical floor of each ensemble size: ||SE|| / ||R|| at the end, as a level
    // across the wall-time range of its runs.
    for &n in &axes.particles {
        for &m in &axes.members {
            let pts: Vec<&Row> = rows
                .iter()
                .filter(|r| r.particles == n && r.members == m && r.status == "ok")
                .collect();
            if pts.is_empty() {
                continue;
            }
            let floor = pts.iter().map(|r| r.relative_stderr).sum::<f64>() / pts.len() as f64;
            let (t0, t1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
                (a.min(r.wall_seconds), b.max(r.wall_seconds))
            });
            rel.push(Series::line(
                format!("statistical error N={n} M={m}"),
                vec![(t0, floor), (t1, floor)],
                color,
            ));
            color += 1;
        }
    }
    plot(
        &out.join("sweep-relative-error.png"),
        &Figure {
            title:
                "Reynolds stress at the end: relative error against wall time (dt along each line)",
            x_label: "wall time (s)",
            y_label: "||R - R_exact|| / ||R_exact||",
            log_x: true,
            log_y: true,
            legend: Default::default(),
        },
        &rel,
    )?;
    let t: Vec<f64> = rows
        .iter()
        .filter(|r| r.status == "ok")
        .map(|r| r.wall_seconds)
        .collect();
    let (t0, t1) = t
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    dev.push(Series::line(
        "3 standard errors",
        vec![(t0, 3.0), (t1, 3.0)],
        99,
    ));
    plot(
        &out.join("sweep-standard-errors.png"),
        &Figure {
            title:
                "Largest deviation from the exact moments, in standard errors, against wall time",
            x_label: "wall time (s)",
            y_label: "max |R - R_exact| / SE",
            log_x: true,
            log_y: false,
            legend: Default::default(),
        },
        &dev,
    )
}
