//! Progress on stderr: a bar with time left when stderr is a terminal; otherwise (a
//! batch job, a pipe) a plain line every minute with the step, the simulated time, the
//! percentage, the elapsed time and an estimate of the time left. `--quiet` silences both.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The interval of the plain lines, in seconds: `LANGEVIN_SPH_PROGRESS_SECONDS` (for tests
/// and impatient jobs), else 60.
fn plain_interval() -> Duration {
    let s = std::env::var("LANGEVIN_SPH_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
        .unwrap_or(60.0);
    Duration::from_secs_f64(s)
}

/// A run's progress: the bar, or the plain lines.
pub struct Progress {
    bar: ProgressBar,
    plain: Option<Mutex<Plain>>,
}

struct Plain {
    total: u64,
    unit: &'static str,
    start: Instant,
    last: Instant,
    every: Duration,
    message: String,
}

/// `h m s` of a duration, to the second.
fn hms(d: Duration) -> String {
    let s = d.as_secs();
    match (s / 3600, (s / 60) % 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m {s:02}s"),
        (h, m, s) => format!("{h}h {m:02}m {s:02}s"),
    }
}

/// A duration in seconds for a message, to the second.
pub fn duration(seconds: f64) -> String {
    hms(Duration::from_secs_f64(seconds.clamp(0.0, 1e9)))
}

impl Progress {
    pub fn set_position(&self, pos: u64) {
        self.bar.set_position(pos);
        let Some(plain) = &self.plain else {
            return;
        };
        let mut p = plain.lock().expect("progress lock");
        if p.last.elapsed() < p.every || pos == 0 {
            return;
        }
        p.last = Instant::now();
        let elapsed = p.start.elapsed();
        let frac = pos as f64 / p.total.max(1) as f64;
        let left = elapsed.as_secs_f64() * (1.0 - frac) / frac.max(1e-12);
        let message = if p.message.is_empty() {
            String::new()
        } else {
            format!(", {}", p.message)
        };
        eprintln!(
            "progress: {} {pos}/{}{message} ({:.1} %), elapsed {}, estimated time left {}",
            p.unit,
            p.total,
            100.0 * frac,
            hms(elapsed),
            hms(Duration::from_secs_f64(left.min(1e9)))
        );
    }

    pub fn set_message(&self, message: String) {
        if let Some(plain) = &self.plain {
            plain
                .lock()
                .expect("progress lock")
                .message
                .clone_from(&message);
        }
        self.bar.set_message(message);
    }

    pub fn finish_and_clear(&self) {
        self.bar.finish_and_clear();
    }
}

/// The progress of `total` units (`unit`: "member-step"); nothing when `show`
/// is false (`--quiet`).
pub fn bar(total: u64, show: bool, unit: &'static str) -> Progress {
    if !show {
        return Progress {
            bar: ProgressBar::hidden(),
            plain: None,
        };
    }
    if !std::io::stderr().is_terminal() {
        let now = Instant::now();
        return Progress {
            bar: ProgressBar::hidden(),
            plain: Some(Mutex::new(Plain {
                total,
                unit,
                start: now,
                last: now,
                every: plain_interval(),
                message: String::new(),
            })),
        };
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template(
            &format!("{{spinner}} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {unit}s  {{msg}}  eta {{eta}}"),
        )
        .expect("valid template"),
    );
    Progress {
        bar: pb,
        plain: None,
    }
}
