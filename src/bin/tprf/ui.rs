//! The command line's streams and signals: messages to standard error that can never panic
//! (a closed or full stderr is ignored; the exit code still tells), and the SIGINT/SIGTERM
//! handler that removes unfinished output temporaries before exiting.

use std::io::Write;

/// Writes one line to standard error, ignoring failures (there is nowhere else to report
/// them; the exit code still says what happened). While a [`stages`] bar is drawn, the line
/// is written above it.
pub fn note(text: &str) {
    let write = || {
        let mut err = std::io::stderr().lock();
        let _ = writeln!(err, "{text}").and_then(|_| err.flush());
    };
    match STAGES
        .lock()
        .ok()
        .and_then(|s| s.as_ref().map(|(bar, _)| bar.clone()))
    {
        Some(bar) => bar.suspend(write),
        None => write(),
    }
}

/// The bar of [`stages`] and whether its first stage has begun.
static STAGES: std::sync::Mutex<Option<(indicatif::ProgressBar, bool)>> =
    std::sync::Mutex::new(None);

/// Clears the bar of [`stages`] when dropped.
pub struct StagesBar(());

impl Drop for StagesBar {
    fn drop(&mut self) {
        if let Some((bar, _)) = STAGES.lock().ok().and_then(|mut s| s.take()) {
            bar.finish_and_clear();
        }
    }
}

/// A progress bar of a command's `total` stages (`tprf demo`) on standard error, when that
/// is a terminal; [`stage`] starts each. Elsewhere (pipes, files, tests) there is no bar and
/// each stage is one line. The bar is cleared when the returned guard is dropped.
pub fn stages(total: u64) -> StagesBar {
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        use indicatif::{ProgressBar, ProgressStyle};
        let bar = ProgressBar::new(total);
        if let Ok(style) = ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} {elapsed}") {
            bar.set_style(style);
        }
        if let Ok(mut s) = STAGES.lock() {
            *s = Some((bar, false));
        }
    }
    StagesBar(())
}

/// Starts the next stage of the [`stages`] bar (the previous one is done), or writes `text`
/// as a line when there is no bar.
pub fn stage(text: &str) {
    let mut guard = match STAGES.lock() {
        Ok(g) => g,
        Err(_) => return note(text),
    };
    match guard.as_mut() {
        Some((bar, started)) => {
            if *started {
                bar.inc(1);
            }
            *started = true;
            bar.println(text);
            bar.set_message(text.to_string());
        }
        None => {
            drop(guard);
            note(text)
        }
    }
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
