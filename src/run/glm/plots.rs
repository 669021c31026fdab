//! The GLM channel's plots: `profiles.png` (the paper's Fig. 3: U+ against y+ with the
//! log law, the 1-D mixing-length solution and the DNS), `reynolds_stress.png` (the
//! particles' stresses in wall units with 3-SE bars, the eddy-viscosity model's `2k/3`
//! and `nu_T dU/dy`, the DNS), `shear_stress.png` (the budget against `u*^2 (1 - y/e)`)
//! `energy_budget.png` (the fluctuation-energy budget, [`super::energy`]) and
//! `particles.png` (what the paper's Fig. 3 plots: each particle's `u` and `<u>` of the
//! first stored member against y+ at the last output).

use super::statistics::{Averaged, Statistics};
use super::GlmRun;
use crate::io::dns::DnsPoint;
use crate::io::plot::{plot, Figure, Legend, Series, Shape};
use crate::run::channel::plots::{log_law_line, wall_units_line};
use crate::scene::mixing_length::MixingLengthChannel;
use anyhow::Result;
use std::path::Path;

/// What the averaged run's figures share: the run, its time average, u* and the lower
/// half's bins, the variant's name and the SE note of the legends, the DNS.
struct View<'a> {
    r: &'a GlmRun,
    st: &'a Statistics,
    av: &'a Averaged,
    /// The 1-D mixing-length channel of the run's reference.
    rf: &'a MixingLengthChannel,
    s: &'a super::statistics::Summary,
    us: f64,
    nu: f64,
    half: f64,
    centres: Vec<f64>,
    lower: Vec<usize>,
    m: usize,
    variant: String,
    se_note: String,
    dns: Vec<DnsPoint>,
}

impl<'a> View<'a> {
    /// The run, its average, u*, nu, the half width and the member count.
    fn scalars(&self) -> (&'a GlmRun, &'a Averaged, f64, f64, f64, usize) {
        (self.r, self.av, self.us, self.nu, self.half, self.m)
    }
    /// The bin centres, the lower half's bins, the DNS, the variant and the SE note.
    fn lists(&self) -> (&[f64], &[usize], &[DnsPoint], &str, &str) {
        (
            &self.centres,
            &self.lower,
            &self.dns,
            &self.variant,
            &self.se_note,
        )
    }
}

/// The figures of `st`'s time average (none without one).
pub fn all(r: &GlmRun, st: &Statistics, out: &Path) -> Result<()> {
    let Some(av) = &st.average else {
        return Ok(());
    };
    let t = r.scene.turbulent.as_ref().expect("turbulent scene");
    let half = 0.5 * r.scene.width;
    let centres = st.bins.centres();
    let lower: Vec<usize> = (0..st.bins.count).filter(|&b| centres[b] < half).collect();
    let m = av.a.members.len();
    let variant = r
        .scene
        .langevin
        .as_ref()
        .map(|l| {
            let pressure = match l.pressure {
                crate::config::PressureKind::Slab => ", slab pressure",
                crate::config::PressureKind::Cloud => ", cloud pressure",
                crate::config::PressureKind::Kernel => "",
            };
            // A carried frequency implies the particles' k.
            let k = match l.eps_from {
                crate::config::EpsFrom::Frequency => "k, omega carried".to_string(),
                _ => format!("k from {}", l.k_from.name()),
            };
            format!("{} mean{pressure}, {k}", l.mean.name())
        })
        .unwrap_or_default();
    let se_note = if m > 1 {
        format!("bars 3 SE, {m} members")
    } else {
        "1 member, no SE".into()
    };
    let v = View {
        r,
        st,
        av,
        s: &av.s,
        us: av.s.u_star_force_balance,
        nu: t.reference.nu,
        rf: &t.reference,
        half,
        centres,
        lower,
        m,
        variant,
        se_note,
        dns: crate::io::dns::channel_590(),
    };
    profiles(&v, out)?;
    reynolds_stress(&v, out)?;
    energy_budget(r, st, &v.variant, out)?;
    particles(r, st, &v.variant, out)?;
    shear_stress(&v, out)
}

/// `profiles.png`, the paper's Fig. 3: U+ against y+ (lower half) with the log law, the
/// 1-D mixing-length solution, the GLM closure's implied 1-D channel and the DNS.
fn profiles(v: &View, out: &Path) -> Result<()> {
    let (r, av, us, nu, half, m) = v.scalars();
    let s = v.s;
    let (centres, lower, dns, variant, se_note) = v.lists();
    let (a, implied, glm_1d) = (&av.a, &v.st.implied, &v.st.glm_1d);
    let rf = v.rf;
    // Fig. 3.
    let mut glm = Series::markers(
        format!("GLM, t = {:.2}-{:.2} s ({se_note})", a.from, a.to),
        lower
            .iter()
            .map(|&b| (centres[b] * us / nu, s.u[b] / us))
            .collect(),
        0,
    );
    if m > 1 {
        glm.y_err = lower.iter().map(|&b| 3.0 * s.u_se[b] / us).collect();
    }
    let y_plus = (0.5 * centres[0] * us / nu, half * us / nu);
    // With a carried frequency the implied channel is the mixing length's at the model's
    // kappa, the eddy viscosity's own line: one line, named for both.
    let carried = r
        .scene
        .langevin
        .as_ref()
        .is_some_and(|l| l.frequency.is_some());
    let implied_line = (!carried).then(|| {
        wall_units_line(
            format!("GLM closure in 1-D (L_m x {:.3})", implied.length_scale),
            glm_1d,
            us,
            y_plus,
            3,
        )
    });
    let one_d_name = match carried {
        true => format!("mixing length in 1-D, kappa = {:.3}", rf.law.kappa),
        false => "eddy viscosity: mixing length in 1-D".to_string(),
    };
    let one_d = wall_units_line(one_d_name, rf, us, y_plus, 1);
    let log_law = log_law_line(&rf.law, y_plus, 2);
    let dns_u = Series::line(
        format!("DNS Re_tau = {:.0} (MKM 1999)", crate::io::dns::RE_TAU),
        dns.iter()
            .filter(|p| p.y_plus >= y_plus.0)
            .map(|p| (p.y_plus, p.u_plus))
            .collect(),
        7,
    );
    let title = format!("GLM channel, {variant}: U+ with u* = sqrt(F e)");
    plot(
        &out.join("profiles.png"),
        &Figure {
            title: &title,
            x_label: "y+ = y u*/nu (lower half)",
            y_label: "U+ = U/u*",
            log_x: true,
            log_y: false,
            legend: Legend::Right,
        },
        &[
            Some(log_law),
            Some(one_d),
            implied_line,
            Some(dns_u),
            Some(glm),
        ]
        .into_iter()
        .flatten()
        .collect::<Vec<_>>(),
    )
}

/// `reynolds_stress.png`: the particles' stresses in wall units with 3-SE bars, the
/// eddy-viscosity model's `2k/3` and `nu_T dU/dy`, the DNS.
fn reynolds_stress(v: &View, out: &Path) -> Result<()> {
    let (r, av, us, nu, half, m) = v.scalars();
    let (centres, lower, dns, variant, se_note) = v.lists();
    let rf = v.rf;
    // Reynolds stresses in wall units against y+ (lower half), as the README's table
    // compares them: the DNS (Re_tau = 587) in its inner layer at equal y+ (up to
    // y+ = 0.2 Re_tau of the DNS, from just below the first bin: its near-wall peak is
    // outside the particles' range) and in its outer layer at equal y/e (y/e >= 0.2,
    // placed at the run's y+ of that y/e).
    let u2 = us * us;
    let re_tau = half * us / nu;
    let first = centres[lower[0]] * us / nu;
    let mut series = Vec::new();
    let comps: [(&str, usize, usize, f64, Shape); 4] = [
        ("<u'u'>+", 0, 0, 1.0, Shape::Circle),
        ("<v'v'>+", 1, 1, 1.0, Shape::Triangle),
        ("<w'w'>+", 2, 2, 1.0, Shape::Square),
        ("-<u'v'>+", 0, 1, -1.0, Shape::Diamond),
    ];
    let dns_inner_edge = 0.2 * crate::io::dns::RE_TAU;
    for (c, &(name, i, j, sign, shape)) in comps.iter().enumerate() {
        let (mean, se) = (&av.stress.0, &av.stress.1);
        let at = |b: usize| b * 9 + i * 3 + j;
        let mut sr = Series::markers(
            format!("GLM {name} ({se_note})"),
            lower
                .iter()
                .map(|&b| (centres[b] * us / nu, sign * mean[at(b)] / u2))
                .collect(),
            c,
        )
        .shaped(shape);
        if m > 1 {
            sr.y_err = lower.iter().map(|&b| 3.0 * se[at(b)] / u2).collect();
        }
        series.push(sr);
        let value = |p: &crate::io::dns::DnsPoint| match c {
            0 => p.uu,
            1 => p.vv,
            2 => p.ww,
            _ => -p.uv,
        };
        let inner: Vec<(f64, f64)> = dns
            .iter()
            .filter(|p| p.y_plus >= 0.8 * first && p.y_plus <= dns_inner_edge)
            .map(|p| (p.y_plus, value(p)))
            .collect();
        if inner.len() > 1 {
            series.push(Series::line(
                format!("DNS {name}, inner layer at equal y+"),
                inner,
                c,
            ));
        }
        series.push(Series::line(
            format!("DNS {name}, outer layer at equal y/e"),
            dns.iter()
                .filter(|p| p.y_over_e >= 0.2)
                .map(|p| (p.y_over_e * re_tau, value(p)))
                .collect(),
            c,
        ));
    }
    // The eddy-viscosity model's stresses from the 1-D solution: 2k/3 (eq. 17's k) and
    // nu_T dU/dy.
    let lm = r.scene.langevin.as_ref().expect("GLM");
    let ys: Vec<f64> = (0..=200)
        .map(|j| {
            0.8 * centres[lower[0]] * (half / (0.8 * centres[lower[0]])).powf(j as f64 / 200.0)
        })
        .filter(|&y| y < half)
        .collect();
    series.push(Series::line(
        "eddy viscosity 2k/3 (eq. 17, 1-D solution)",
        ys.iter()
            .map(|&y| {
                (
                    y * us / nu,
                    2.0 / 3.0 * lm.k_mixing_length(rf.gradient(y), y) / u2,
                )
            })
            .collect(),
        6,
    ));
    series.push(Series::line(
        "eddy viscosity nu_T dU/dy (1-D solution)",
        ys.iter()
            .map(|&y| (y * us / nu, rf.nu_t(y) * rf.gradient(y) / u2))
            .collect(),
        5,
    ));
    plot(
        &out.join("reynolds_stress.png"),
        &Figure {
            title: &format!("GLM channel, {variant}: Reynolds stresses / u*^2"),
            x_label: &format!(
                "y+ = y u*/nu, lower half (DNS Re_tau = {:.0}: inner layer at equal y+, outer at equal y/e)",
                crate::io::dns::RE_TAU
            ),
            y_label: "stress / u*^2 (u* = sqrt(F e))",
            log_x: true,
            log_y: false,
            legend: Legend::Right,
        },
        &series,
    )
}

/// `shear_stress.png`: the budget against `u*^2 (1 - y/e)`.
fn shear_stress(v: &View, out: &Path) -> Result<()> {
    let View { r, s, us, .. } = *v;
    let centres = &v.centres;
    let u2 = us * us;
    // The shear-stress budget; the wall's share only where the wall has pair forces.
    let w = r.scene.width;
    // (height in mm, stress in u*^2) at the bin centres.
    let in_units = |v: &[f64]| -> Vec<(f64, f64)> {
        centres
            .iter()
            .zip(v)
            .map(|(y, v)| (y * 1e3, v / u2))
            .collect()
    };
    let has_wall = s.wall.iter().any(|v| v.abs() > 1e-3 * u2);
    let has_mean = s.mean_operator.iter().any(|v| v.abs() > 1e-3 * u2);
    let total_label = if has_wall || has_mean {
        "total of the terms below (line)"
    } else {
        "total -<u'v'> + nu dU/dy (line)"
    };
    let mut budget = vec![
        Series::line(
            "force balance u*^2 (1 - y/e)",
            vec![(0.0, 1.0), (w * 1e3, -1.0)],
            6,
        ),
        Series::line(total_label, in_units(&s.total), 0),
        Series::markers("turbulent -<u'v'>", in_units(&s.turbulent), 1),
        Series::markers("viscous nu dU/dy", in_units(&s.viscous), 2).shaped(Shape::Triangle),
    ];
    if has_wall {
        budget.push(
            Series::markers("wall particles' pair forces, int f_w", in_units(&s.wall), 3)
                .shaped(Shape::Square),
        );
    }
    if has_mean {
        budget.push(
            Series::markers(
                "mean operator, int f_L of G(u - <u>)",
                in_units(&s.mean_operator),
                4,
            )
            .shaped(Shape::Diamond),
        );
    }
    plot(
        &out.join("shear_stress.png"),
        &Figure {
            title: "GLM channel: shear stress / u*^2 (time-averaged bin means)",
            x_label: "height y (mm)",
            y_label: "stress / u*^2",
            log_x: false,
            log_y: false,
            legend: Legend::Right,
        },
        &budget,
    )
}

/// `energy_budget.png`: the lower half's fluctuation-energy budget premultiplied by the
/// wall distance, `y term / u*^3` against y+ (the log layer's production is `1/kappa`
/// there): production, the Langevin terms' work `L` (3-SE bars) against `-eps`, the
/// transport and the residual (the SPH forces' work and what the estimates miss).
fn energy_budget(r: &GlmRun, st: &Statistics, variant: &str, out: &Path) -> Result<()> {
    let Some(av) = &st.average else {
        return Ok(());
    };
    let e = &av.energy;
    let c0 = match r.scene.langevin.as_ref().map(|l| l.closure.c0) {
        Some(crate::closure::C0Mode::Fixed(c)) => format!("fixed C0 = {c:.4}"),
        _ => "consistent C0".into(),
    };
    let us = av.s.u_star_force_balance;
    let (nu, half) = (r.scene.viscosity, 0.5 * r.scene.width);
    let centres = st.bins.centres();
    let lower: Vec<usize> = (0..st.bins.count).filter(|&b| centres[b] < half).collect();
    let scale = |b: usize| centres[b] / us.powi(3);
    let pts = |v: &[f64], sign: f64| -> Vec<(f64, f64)> {
        lower
            .iter()
            .map(|&b| (centres[b] * us / nu, sign * v[b] * scale(b)))
            .collect()
    };
    let m = av.a.members.len();
    let mut langevin = Series::markers(
        format!(
            "Langevin work L, {:.2}-{:.2} s (3 SE, M = {m})",
            av.a.from, av.a.to
        ),
        pts(&e.langevin.mean, 1.0),
        0,
    );
    if m > 1 {
        langevin.y_err = lower
            .iter()
            .map(|&b| 3.0 * e.langevin.se[b] * scale(b))
            .collect();
    }
    let series = [
        Series::line("production P", pts(&e.production.mean, 1.0), 1),
        Series::line(
            "-eps (L of a consistent closure)",
            pts(&e.epsilon.mean, -1.0),
            2,
        ),
        langevin,
        Series::markers("transport -d<v'k'>/dy", pts(&e.transport.mean, 1.0), 3)
            .shaped(Shape::Triangle),
        Series::markers(
            "residual dk/dt - (P + L + T)",
            pts(&e.residual.mean, 1.0),
            5,
        )
        .shaped(Shape::Square),
    ];
    plot(
        &out.join("energy_budget.png"),
        &Figure {
            title: &format!("Energy budget: {variant}, {c0}"),
            x_label: "y+ = y u*/nu (lower half)",
            y_label: "y x term / u*^3",
            log_x: true,
            log_y: false,
            legend: Legend::Right,
        },
        &series,
    )
}

/// `particles.png`, the paper's Fig. 3 as the paper draws it: every fluid particle of the
/// first stored member at the last output, its streamwise velocity `u` and the mean `<u>`
/// its closure relaxed it towards (the mean operator's at its last evaluation), against
/// y+ from its nearer wall (both halves), in units of `u* = sqrt(F e)`, with the log law
/// and the 1-D mixing-length solution. Nothing without a stored member.
fn particles(r: &GlmRun, st: &Statistics, variant: &str, out: &Path) -> Result<()> {
    let (Some(av), Some((index, pos, vel, _, mean_u))) = (&st.average, r.stored.first()) else {
        return Ok(());
    };
    let (n, nt) = (r.kind.len(), r.time.len());
    if nt == 0 || mean_u.len() != nt * n {
        return Ok(());
    }
    let t = r.scene.turbulent.as_ref().expect("turbulent scene");
    let rf = &t.reference;
    let us = av.s.u_star_force_balance;
    let (nu, width) = (r.scene.viscosity, r.scene.width);
    let last = nt - 1;
    let fluid = (0..n).filter(|&i| r.kind[i] == 0);
    let (mut u, mut m) = (Vec::new(), Vec::new());
    for i in fluid {
        let y = pos[(last * n + i) * 2 + 1];
        let yp = y.min(width - y) * us / nu;
        u.push((yp, vel[(last * n + i) * 2] / us));
        m.push((yp, mean_u[last * n + i] / us));
    }
    let y_plus = (
        u.iter().map(|p| p.0).fold(f64::INFINITY, f64::min).max(1.0),
        0.5 * width * us / nu,
    );
    // Small markers: u drawn first, each particle's <u> over it, smaller still, so that
    // the spread of u about <u> stays visible.
    let up = Series::markers("u, each fluid particle", u, 0).sized(2);
    let mp = Series::markers("<u> at the particle (its mean operator's)", m, 3)
        .shaped(Shape::Triangle)
        .sized(2);
    let series = [
        log_law_line(&rf.law, y_plus, 2),
        wall_units_line("mixing length in 1-D", rf, us, y_plus, 1),
        up,
        mp,
    ];
    let title = format!(
        "GLM channel, {variant}: member {index} at t = {:.2} s",
        r.time[last]
    );
    plot(
        &out.join("particles.png"),
        &Figure {
            title: &title,
            x_label: "y+ = z u*/nu (z from the nearer wall)",
            y_label: "u/u*, u* = sqrt(F e)",
            log_x: true,
            log_y: false,
            legend: Legend::Right,
        },
        &series,
    )
}
