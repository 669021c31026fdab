//! The homogeneous sweep: the same ensemble for every combination of scheme x dt x N
//! (particles per member) x M (members), each run against its exact moments (the weak
//! error) and, when the steps are a dyadic ladder, against a reference run on the same
//! Brownian path (the strong, pathwise error: `integrator.brownian_step` set to the
//! largest dt, so every row and the reference see increments that sum to each other's);
//! plots of error against wall time and of the strong error against dt.

use super::{axis, write_csv, Axes};
use crate::io::plot::{plot, short, Figure, Legend, Series, Shape};
use crate::run::homogeneous::integrate;
use crate::run::Loaded;
use crate::run::RunOptions;
use crate::sde::noise::refinement;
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
    /// Pathwise error at the end: rms over every particle of every member of
    /// `u'(T) - u'_ref(T)`, over the rms of `u'_ref(T)`, the reference being the same
    /// members on the same path at a quarter of the smallest dt ([`reference_scheme`]).
    /// NaN when the steps are not a dyadic ladder.
    pub strong_error: f64,
    pub message: String,
}

const HEADER: &str = "scheme,dt,omega_dt,shear_dt,particles,members,status,steps,wall_seconds,\
particle_steps_per_second,max_deviation_se,relative_error,relative_stderr,strong_error,message";

impl Row {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{:.4},{:.4e},{:.3},{:.5e},{:.5e},{:.5e},\"{}\"",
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
            self.strong_error,
            self.message.replace('"', "'")
        )
    }
}

/// Fill empty axes: exponential, weak2, Euler–Maruyama; dt x {8, 4, 2, 1, 1/2} of the
/// file's dt; N/4 and N; M/4 (at least 2) and M.
fn resolve(base: &Loaded, axes: &Axes) -> Axes {
    let cfg = &base.resolved;
    let dt0 = cfg.dt;
    let (n, m) = (cfg.homogeneous().particles, cfg.ensemble.members);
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

/// The scheme of the strong error's reference run: exponential where it serves the
/// system (exact for the linear part), else weak2.
fn reference_scheme(base: &Loaded) -> Scheme {
    if base.spec.no_linear_part().is_none() {
        Scheme::Exponential
    } else {
        Scheme::Weak2
    }
}

/// The dyadic ladder of `dts`: `(largest, refinement of each)`, if every dt is the
/// largest over a power of two (and a quarter of the smallest still is).
fn ladder(dts: &[f64]) -> Option<(f64, Vec<u32>)> {
    let h = dts.iter().copied().fold(0.0, f64::max);
    let refine: Option<Vec<u32>> = dts.iter().map(|&dt| refinement(h, dt)).collect();
    let refine = refine?;
    (refine.iter().max()? + 2 <= crate::sde::noise::MAX_REFINE).then_some((h, refine))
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
    let ladder = ladder(&axes.dts);
    if ladder.is_none() {
        eprintln!(
            "note: the steps {:?} are not the largest over powers of two: no strong (pathwise) error",
            axes.dts.iter().map(|d| short(*d)).collect::<Vec<_>>()
        );
    }
    let point = |scheme: Scheme, dt: f64, n: usize, m: usize| {
        base.with(|s| {
            s.integrator.scheme = Some(scheme);
            s.integrator.dt = Some(dt);
            s.integrator.brownian_step = ladder.as_ref().map(|l| l.0);
            s.scene.particles = Some(n);
            s.ensemble.members = m;
            if let Some(every) = every {
                s.time.output_every = Some(output_interval(every, dt, s.time.end));
            }
        })
    };
    let mut rows = Vec::new();
    if opts.progress {
        println!("{HEADER}");
    }
    for &n in &axes.particles {
        for &m in &axes.members {
            // The reference path for the strong error: a quarter of the smallest step.
            let reference = ladder.as_ref().and_then(|_| {
                let dt = axes.dts.iter().copied().fold(f64::INFINITY, f64::min) / 4.0;
                let scheme = reference_scheme(base);
                let (_, last) = one(point(scheme, dt, n, m), scheme, dt, n, m);
                if last.is_none() {
                    eprintln!("note: the strong error's reference run (N={n} M={m}, {} at dt {}) did not finish: no strong error", scheme.name(), short(dt));
                }
                last
            });
            for &scheme in &axes.schemes {
                for &dt in &axes.dts {
                    let (mut row, last) = one(point(scheme, dt, n, m), scheme, dt, n, m);
                    if let (Some(r), Some(l)) = (&reference, &last) {
                        row.strong_error = relative_rms_difference(l, r);
                    }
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

/// `rms(a - b) / rms(b)`.
fn relative_rms_difference(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() || b.is_empty() {
        return f64::NAN;
    }
    let d: f64 = a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum();
    let r: f64 = b.iter().map(|q| q * q).sum();
    (d / r).sqrt()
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

/// One point: refused (configuration or scheme), failed (during the run) or measured;
/// with every member's final `u'` (members in order) when it ran to the end.
fn one(
    point: Result<Loaded, crate::error::ConfigError>,
    scheme: Scheme,
    dt: f64,
    n: usize,
    m: usize,
) -> (Row, Option<Vec<f64>>) {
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
        strong_error: f64::NAN,
        message: String::new(),
    };
    let loaded = match point {
        Ok(l) => l,
        Err(e) => {
            row.status = "refused";
            row.message = e.to_string();
            return (row, None);
        }
    };
    let sc = loaded.resolved.homogeneous();
    row.omega_dt = crate::io::plot::tidy(sc.omega * dt);
    row.shear_dt = crate::io::plot::tidy(sc.shear_rate * dt);
    let r = match integrate(&loaded, false) {
        Ok(r) => r,
        Err(e) => {
            row.status = "refused";
            row.message = format!("{e:#}");
            return (row, None);
        }
    };
    row.steps = r.steps;
    row.wall_seconds = r.wall_seconds;
    row.particle_steps_per_second = (n * m) as f64 * r.steps as f64 / r.wall_seconds.max(1e-12);
    if let Some(f) = r.members.iter().find_map(|mm| mm.failure.as_ref()) {
        row.status = "failed";
        row.message = f.to_string();
        return (row, None);
    }
    let s = r.stats();
    let last = r.times.len() - 1;
    row.max_deviation_se = s.max_deviation_in_se(&r.reference);
    row.relative_error = s.relative_error(last, &r.reference[last]);
    row.relative_stderr = s.relative_stderr(last, &r.reference[last]);
    let finals: Vec<f64> = r
        .members
        .iter()
        .flat_map(|mm| mm.last.iter().copied())
        .collect();
    (row, (!finals.is_empty()).then_some(finals))
}

/// The plots: colour is the scheme, marker shape the ensemble size (N, M), each point
/// labelled with its dt; a line joins the steps of one scheme and size. The statistical
/// floor of a size (black, grey, ...) and the 3-SE line are named in the legend.
fn plots(rows: &[Row], axes: &Axes, out: &Path) -> Result<()> {
    let sizes: Vec<(usize, usize)> = axes
        .particles
        .iter()
        .flat_map(|&n| axes.members.iter().map(move |&m| (n, m)))
        .collect();
    let shape = |n: usize, m: usize| {
        let k = sizes.iter().position(|&s| s == (n, m)).unwrap_or(0);
        Shape::ALL[k % Shape::ALL.len()]
    };
    // Black, grey, then the palette's colours no scheme (of the default three) uses.
    let floor_colour = |k: usize| [6, 7, 3, 4].get(k).copied().unwrap_or(8 + k);
    let (mut rel, mut dev, mut strong) = (Vec::new(), Vec::new(), Vec::new());
    for (c, &scheme) in axes.schemes.iter().enumerate() {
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
            let name = format!("{} N={n} M={m}", scheme.name());
            let dt_labels = |pts: &[&Row]| -> Vec<String> {
                pts.iter()
                    .map(|r| format!("dt {}", crate::io::plot::brief(r.dt)))
                    .collect()
            };
            pts.sort_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds));
            let xy = |f: &dyn Fn(&Row) -> f64| -> Vec<(f64, f64)> {
                pts.iter().map(|r| (r.wall_seconds, f(r))).collect()
            };
            let sh = shape(n, m);
            rel.push(Series::line("", xy(&|r| r.relative_error), c));
            rel.push(
                Series::markers(name.clone(), xy(&|r| r.relative_error), c)
                    .shaped(sh)
                    .labelled(dt_labels(&pts)),
            );
            dev.push(Series::line("", xy(&|r| r.max_deviation_se), c));
            dev.push(
                Series::markers(name.clone(), xy(&|r| r.max_deviation_se), c)
                    .shaped(sh)
                    .labelled(dt_labels(&pts)),
            );
            let by_dt: Vec<(f64, f64)> = pts
                .iter()
                .filter(|r| r.strong_error.is_finite() && r.strong_error > 0.0)
                .map(|r| (r.dt, r.strong_error))
                .collect();
            if !by_dt.is_empty() {
                let mut by_dt = by_dt;
                by_dt.sort_by(|a, b| a.0.total_cmp(&b.0));
                strong.push(Series::line("", by_dt.clone(), c));
                strong.push(Series::markers(name, by_dt, c).shaped(sh));
            }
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
    for (k, &(n, m)) in sizes.iter().enumerate() {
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
            floor_colour(k),
        ));
    }
    let x_label = "wall time (s); a line joins the steps dt of one scheme and size";
    plot(
        &out.join("sweep-relative-error.png"),
        &Figure {
            title: "Reynolds stress at the end: weak error against wall time",
            x_label,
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
        floor_colour(0),
    ));
    plot(
        &out.join("sweep-standard-errors.png"),
        &Figure {
            title: "Largest deviation from the exact moments, in standard errors",
            x_label,
            y_label: "max |R - R_exact| / SE",
            log_x: true,
            log_y: false,
            legend: Legend::Right,
        },
        &dev,
    )?;
    if strong.is_empty() {
        return Ok(());
    }
    // Order-1 and order-1/2 guides from half the smallest error at the largest dt, below
    // every scheme's points.
    let pts: Vec<(f64, f64)> = strong
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    let (d0, d1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let e1 = 0.5
        * pts
            .iter()
            .filter(|p| p.0 == d1)
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min);
    for (k, (order, name)) in [(1.0, "order 1"), (0.5, "order 1/2")].iter().enumerate() {
        strong.push(Series::line(
            *name,
            vec![(d0, e1 * (d0 / d1).powf(*order)), (d1, e1)],
            floor_colour(k),
        ));
    }
    plot(
        &out.join("sweep-strong-error.png"),
        &Figure {
            title: "Strong (pathwise) error at the end against the step, on one Brownian path",
            x_label: "dt (s)",
            y_label: "rms(u' - u'_ref) / rms(u'_ref)",
            log_x: true,
            log_y: true,
            legend: Legend::Right,
        },
        &strong,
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
