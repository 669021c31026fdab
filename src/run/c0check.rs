//! `langevin-sph c0-check`: the same ensemble with the consistent C0 (eq. 14) and with a
//! fixed C0. Only the consistent one closes the energy budget `dk/dt = P - eps`, and only
//! it reproduces the LRR-IP transport equation (eq. 13).

use super::homogeneous::{integrate, HomogeneousRun};
use super::RunOptions;
use crate::config::{C0Spec, C0Word, SceneKind};
use crate::io::plot::{plot, Figure, Series};
use crate::run::Loaded;
use anyhow::{bail, Result};
use serde_json::json;
use std::path::Path;

fn residual_json(r: &HomogeneousRun, res: &[(f64, f64, f64)]) -> serde_json::Value {
    let stats = r.stats();
    let worst = res
        .iter()
        .map(|(_, m, se)| (m / se).abs())
        .fold(0.0, f64::max);
    let mean = res.iter().map(|x| x.1).sum::<f64>() / res.len() as f64;
    json!({
        "residual": res.iter().map(|(t, m, se)| json!({"time": t, "mean": m, "stderr": se})).collect::<Vec<_>>(),
        "mean_residual": mean,
        "max_abs_residual_in_se": worst,
        "max_deviation_from_lrr_ip_in_se": stats.max_deviation_in_se(&r.lrr_ip),
        "max_deviation_from_langevin_moments_in_se": stats.max_deviation_in_se(&r.reference),
    })
}

pub fn run(
    path: &Path,
    sets: &[String],
    fixed_c0: f64,
    opts: &RunOptions,
) -> Result<serde_json::Value> {
    let base = crate::run::load(path, sets)?;
    let spec = &base.spec;
    let file = path.display();
    match spec.scene.kind {
        SceneKind::HomogeneousShear | SceneKind::DecayingIsotropic => {}
        SceneKind::FrozenOu => bail!(
            "{file}: c0-check needs k to evolve; frozen-ou holds it fixed (use homogeneous-shear or decaying-isotropic)"
        ),
        SceneKind::Poiseuille => bail!(
            "{file}: c0-check needs a homogeneous scene (homogeneous-shear or decaying-isotropic)"
        ),
    }
    let checkable: Vec<String> = crate::closure::variant::ALL
        .iter()
        .filter(|v| v.nothing_to_check().is_none())
        .map(|v| format!("\"{}\"", v.name()))
        .collect();
    let allowed = checkable.join(", ");
    match spec.model.variant.langevin() {
        Some(v) => {
            if let Some(why) = v.nothing_to_check() {
                bail!(
                    "{file}: `model.variant` = \"{}\": {why}; allowed {allowed} (e.g. --set model.card=\"../models/lrr-ip.toml\")",
                    v.name()
                );
            }
        }
        None => bail!(
            "{file}: `model.variant` = \"{}\": c0-check needs a Langevin closure with a C0; allowed {allowed}",
            spec.model.variant.name()
        ),
    }
    if !(fixed_c0.is_finite() && fixed_c0 >= 0.0) {
        bail!("--fixed-c0 {fixed_c0}: allowed a number >= 0");
    }
    let with = |c0: C0Spec| -> Result<Loaded> { Ok(base.with(|s| s.model.c0 = Some(c0))?) };
    let consistent = integrate(&with(C0Spec::Word(C0Word::Consistent))?, opts.progress)?;
    let fixed = integrate(&with(C0Spec::Value(fixed_c0))?, opts.progress)?;
    let (a, b) = (consistent.energy_residual(), fixed.energy_residual());
    let out = json!({
        "consistent": residual_json(&consistent, &a),
        "fixed": residual_json(&fixed, &b),
        "fixed_c0": fixed_c0,
        "members": consistent.members.len(),
        "particles": consistent.scene.particles,
    });
    println!("energy-budget residual (dk/dt - (P - eps))/eps, ensemble mean +- standard error");
    println!(
        "{:>8} {:>22} {:>22}",
        "t",
        "C0 consistent (eq. 14)",
        format!("C0 = {fixed_c0}")
    );
    for (x, y) in a.iter().zip(&b) {
        println!(
            "{:>8.3} {:>12.4} +- {:<7.4} {:>12.4} +- {:<7.4}",
            x.0, x.1, x.2, y.1, y.2
        );
    }
    for name in ["consistent", "fixed"] {
        println!(
            "{name:>10}: Reynolds stresses vs LRR-IP eq. 13: max {:.2} standard errors",
            out[name]["max_deviation_from_lrr_ip_in_se"]
                .as_f64()
                .unwrap_or(f64::NAN)
        );
    }
    std::fs::create_dir_all(&opts.out)?;
    crate::io::atomic::write_json(&opts.out.join("c0-check.json"), &out)?;
    let series = |name: String, res: &[(f64, f64, f64)], c: usize| {
        let mut s = Series::line(name, res.iter().map(|x| (x.0, x.1)).collect(), c);
        s.band = res
            .iter()
            .map(|x| (x.0, x.1 - 3.0 * x.2, x.1 + 3.0 * x.2))
            .collect();
        s
    };
    plot(
        &opts.out.join("c0-check.png"),
        &Figure {
            title: "Energy budget: only the consistent C0 closes dk/dt = P - eps (bands: 3 SE)",
            x_label: "time t (s)",
            y_label: "(dk/dt - (P - eps)) / eps",
            log_x: false,
            log_y: false,
            legend: Default::default(),
        },
        &[
            // The reference first, in black, so that the consistent series lies on it.
            Series::line(
                "zero (budget closed)",
                vec![
                    (a.first().map_or(0.0, |x| x.0), 0.0),
                    (a.last().map_or(1.0, |x| x.0), 0.0),
                ],
                6,
            ),
            series("C0 consistent (eq. 14)".into(), &a, 0),
            series(format!("C0 = {fixed_c0}"), &b, 1),
        ],
    )?;
    Ok(out)
}
