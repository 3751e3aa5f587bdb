//! The commands, one file each: its arguments (clap) and one call into the library.

pub mod bench;
pub mod bench_sensor;
pub mod check;
pub mod coverage;
pub mod falsify;
pub mod inspect;
pub mod list;
pub mod report;
pub mod run;
pub mod stop_test;
pub mod sweep;

/// Exit code when the run completed but an `[[expect]]` check failed.
pub const EXIT_CHECK_FAILED: u8 = 1;

/// Exit code for bad input (files, arguments), as for clap's own usage errors.
pub const EXIT_BAD_INPUT: u8 = 2;

pub use workcell_app::signals::EXIT_INTERRUPTED;

/// How a command ended, when its input was good.
pub enum Ending {
    Passed,
    /// The run completed but an `[[expect]]` check failed.
    CheckFailed,
    /// The run was stopped by Ctrl-C or SIGTERM.
    Interrupted,
}

pub use workcell_app::load_scene as load;

/// Writes `text` to stdout as it is, ignoring a closed stdout (as `say!` does).
pub fn print(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stdout().write_all(text.as_bytes());
}
