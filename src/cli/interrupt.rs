//! Ctrl-C (SIGINT) and SIGTERM: the temporary files of the run are removed
//! (through [`rayshade::safe_write::abandon`], which also waits for a group
//! of renames in progress, so that a group is all or nothing), one line
//! says what was interrupted and what was written, and the process ends by
//! the signal itself, so that the shell sees it (status 130 or 143) and a
//! script's loop stops as it should.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// What the run is doing, for the line (`rendering scene.ray`).
static DOING: Mutex<Option<String>> = Mutex::new(None);

/// Set by [`watching`]: Ctrl-C is then how the run is meant to end.
static WATCHING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Says that the run watches files (`--watch`) from now on: an interrupt
/// says it stopped `what`, rather than that it was cut short.
pub fn watching(what: impl Into<String>) {
    WATCHING.store(true, std::sync::atomic::Ordering::SeqCst);
    doing(what);
}

/// Says what the run is doing from now on.
pub fn doing(what: impl Into<String>) {
    *DOING.lock().unwrap_or_else(|e| e.into_inner()) = Some(what.into());
}

/// Handles SIGINT and SIGTERM on a thread of their own from now on. If the
/// handler cannot be installed the signals keep their default action,
/// which is clean too (only temporary files could be left).
pub fn install() {
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                interrupted(signal);
            }
        });
}

fn interrupted(signal: i32) {
    let abandoned = rayshade::safe_write::abandon();
    let doing = DOING.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let watching = WATCHING.load(std::sync::atomic::Ordering::SeqCst);
    let mut line = match (&doing, watching) {
        (Some(what), true) => format!("stopped {what}"),
        (None, true) => String::from("stopped"),
        (Some(what), false) => format!("interrupted: {what}"),
        (None, false) => String::from("interrupted"),
    };
    let names = |files: &[std::path::PathBuf]| {
        files
            .iter()
            .map(|f| format!("`{}`", f.display()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match abandoned.written.as_slice() {
        [] if watching => {}
        [] if doing.is_some() => line.push_str("; no file written"),
        [] => {}
        written => line.push_str(&format!("; written before: {}", names(written))),
    }
    let mut err = std::io::stderr().lock();
    // Over a progress bar's line.
    let start = if std::io::stderr().is_terminal() {
        "\r\x1b[K"
    } else {
        ""
    };
    let _ = writeln!(err, "{start}{line}");
    let _ = err.flush();
    drop(err);
    let _ = signal_hook::low_level::emulate_default_handler(signal);
    // Not reached: the default action ends the process.
    std::process::exit(128 + signal);
}
