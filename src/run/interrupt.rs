//! SIGINT and SIGTERM: the handler only sets a flag (no I/O in a handler); the step loops
//! look at it and stop at the next step, and the command line then discards the run's
//! staging directory and exits with `128 + signal`. A second signal acts at once (the
//! default action), for a user who does not want to wait for the step to end.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

static FLAG: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

fn flag() -> &'static Arc<AtomicUsize> {
    FLAG.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// Route SIGINT and SIGTERM to the flag; the second one of either terminates at once.
/// Call once.
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let seen = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // Registered first, so it sees `seen` as the previous signal left it.
        signal_hook::flag::register_conditional_default(sig, Arc::clone(&seen))?;
        signal_hook::flag::register(sig, Arc::clone(&seen))?;
        signal_hook::flag::register_usize(sig, Arc::clone(flag()), sig as usize)?;
    }
    Ok(())
}

/// A closed pipe (`langevin-sph check spec | head`) ends the program quietly, as it does
/// any command-line tool, instead of a panic in `println!`. For commands that compute
/// nothing (a run keeps the default, so that it finishes its output).
pub fn quiet_broken_pipe() -> std::io::Result<()> {
    signal_hook::flag::register_conditional_default(
        signal_hook::consts::SIGPIPE,
        Arc::new(AtomicBool::new(true)),
    )?;
    Ok(())
}

/// The signal that asked the run to stop, if one did.
pub fn requested() -> Option<i32> {
    match flag().load(Ordering::Relaxed) {
        0 => None,
        s => Some(s as i32),
    }
}

/// The signal's name, for messages.
pub fn name(sig: i32) -> &'static str {
    match sig {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// The step loops' check: `Err(message)` once a stop was asked for.
pub fn check() -> Result<(), String> {
    match requested() {
        None => Ok(()),
        Some(s) => Err(format!("interrupted by {}", name(s))),
    }
}
