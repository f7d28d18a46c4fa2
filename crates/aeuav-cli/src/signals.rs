//! SIGINT, SIGTERM and SIGHUP end the run without leaving a temporary file: a thread waits for
//! them, removes the temporary file of every output being written
//! ([`aeuav_io::output::remove_pending_outputs`]; each destination keeps its previous file),
//! then ends the process as the signal would have (the parent sees it killed by that signal).

/// Starts the thread that waits for the signals. Without it (a platform or a sandbox that
/// refuses the handlers) a signal ends the process as before: the outputs' destinations are still
/// never torn, but a temporary file may stay beside them.
pub fn remove_outputs_on_termination() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let _removed = aeuav_io::output::remove_pending_outputs();
                // The default action ends the process; exit as a shell would report it if not.
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
    drop(spawned);
}
