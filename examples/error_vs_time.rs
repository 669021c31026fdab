//! The profile's error against the 1-D solution at every output of several channel runs,
//! one line each (`summary.json`'s `error_vs_1d_by_output`): how a remedy's error evolves
//! against the default's (issue 20). Coinciding lines show as nested stripes (the first
//! run widest).
//!
//! `cargo run --release --example error_vs_time -- OUT.png "LABEL=RUN_DIR" ...`

use langevin_sph::io::plot::{plot, Figure, Legend, Series};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (out, runs) = args
        .split_first()
        .ok_or_else(|| anyhow::anyhow!("usage: error_vs_time OUT.png LABEL=RUN_DIR ..."))?;
    let mut series = Vec::new();
    for (k, run) in runs.iter().enumerate() {
        let (label, dir) = run
            .rsplit_once('=')
            .ok_or_else(|| anyhow::anyhow!("{run}: expected LABEL=RUN_DIR"))?;
        let path = Path::new(dir).join("summary.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let s: serde_json::Value = serde_json::from_str(&text)?;
        let by = s["error_vs_1d_by_output"].as_array().ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no error_vs_1d_by_output (a channel run?)",
                path.display()
            )
        })?;
        let points = by
            .iter()
            .filter_map(|o| Some((o["time"].as_f64()?, 100.0 * o["rel_l2"].as_f64()?)))
            .collect();
        // Earlier runs drawn wider, so that a later one lying on them leaves them visible
        // as a stripe on each side.
        let width = 2 + 2 * (runs.len() - 1 - k) as u32;
        series.push(Series::line(label, points, k).wide(width));
    }
    plot(
        Path::new(out),
        &Figure {
            title: "Mixing-length channel: the profile's error against the 1-D solution",
            x_label: "t (s)",
            y_label: "rel. L2 error over y+ >= 100 (%)",
            log_x: false,
            log_y: true,
            legend: Legend::Right,
        },
        &series,
    )
}
