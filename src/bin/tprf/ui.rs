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

/// `budget` with a progress bar of its propagation events on standard error, when that is a
/// terminal (never in pipes, files or tests). The engine polls its interrupt every
/// [`tprf::transport::Interrupt::EVERY`] events; the poll advances the bar and never asks
/// for a stop. The bar is cleared when the budget is dropped at the end of the command.
pub fn with_progress(budget: tprf::Budget) -> tprf::Budget {
    use indicatif::{ProgressBar, ProgressFinish, ProgressStyle};
    if budget.interrupt.is_some() || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return budget;
    }
    let bar = ProgressBar::new(budget.max_events).with_finish(ProgressFinish::AndClear);
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} rendering: {human_pos}/{human_len} events {elapsed}",
    ) {
        bar.set_style(style);
    }
    let every = tprf::transport::Interrupt::EVERY;
    budget.with_interrupt(tprf::transport::Interrupt::new(move || {
        bar.inc(every);
        false
    }))
}
