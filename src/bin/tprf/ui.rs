//! The command line's streams and signals: messages to standard error that can never panic
//! (a closed or full stderr is ignored; the exit code still tells), and the SIGINT/SIGTERM
//! handler that removes unfinished output temporaries before exiting.

use std::io::Write;

/// Writes one line to standard error, ignoring failures (there is nowhere else to report
/// them; the exit code still says what happened).
pub fn note(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{text}").and_then(|_| err.flush());
}

/// On SIGINT or SIGTERM: remove the temporaries of unfinished outputs (and the folders made
/// for them), say so, and exit with 128 + the signal number, as a shell would report.
///
/// The handler runs on its own thread through `signal-hook`'s iterator, so the cleanup is
/// ordinary code, not an async-signal handler.
pub fn install_signal_cleanup() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return; // without the handler, temporaries are still removed on every error path
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            tprf::io::output::remove_temporaries();
            note("interrupted: unfinished outputs were removed");
            std::process::exit(128 + signal);
        }
    });
}
