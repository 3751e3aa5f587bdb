//! Ctrl-C and SIGTERM (what `kill`, `timeout`, CI cancellation and container stops send)
//! for the commands that stop cleanly (docs/robustness.md, "Stopping a run"): installed
//! before any output is created, the first signal asks the work to stop at its next safe
//! point, so that its outputs are complete; a second waits a bounded time for them to be
//! written, then exits with 130.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Exit code of a command stopped by Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// How long a second signal waits for the outputs to be finished before exiting.
const FINISH_WAIT: Duration = Duration::from_secs(5);

/// The signal handler's state.
pub struct Signals {
    interrupted: Arc<AtomicBool>,
    /// Set once the outputs are complete.
    finished: Arc<AtomicBool>,
}

impl Signals {
    /// Installs the handler; `stopping` says, on the first signal, where the work stops.
    pub fn install(stopping: &'static str) -> Result<Signals, String> {
        let interrupted = Arc::new(AtomicBool::new(false));
        let finished = Arc::new(AtomicBool::new(false));
        let (stop, done) = (interrupted.clone(), finished.clone());
        ctrlc::set_handler(move || {
            if !stop.swap(true, Ordering::SeqCst) {
                eprintln!("\ninterrupted: {stopping} (again: finish the outputs and exit)");
                return;
            }
            eprintln!("\ninterrupted again: finishing the outputs, then exiting");
            let waited = Instant::now();
            while !done.load(Ordering::SeqCst) && waited.elapsed() < FINISH_WAIT {
                std::thread::sleep(Duration::from_millis(20));
            }
            std::process::exit(EXIT_INTERRUPTED.into());
        })
        .map_err(|e| format!("cannot handle Ctrl-C and SIGTERM: {e}"))?;
        Ok(Signals {
            interrupted,
            finished,
        })
    }

    /// The flag a signal sets, for the work to look at.
    pub fn interrupted(&self) -> &AtomicBool {
        &self.interrupted
    }

    /// Says that the outputs are complete: a second signal need not wait.
    pub fn finished(&self) {
        self.finished.store(true, Ordering::SeqCst);
    }
}
