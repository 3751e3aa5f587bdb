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

/// A parser of a whole-number option that takes `min..=max`, and whose refusal of a
/// negative number, a fraction or text says what the option takes (clap's own parser of
/// unsigned numbers says "invalid digit found in string" for `-1`).
pub fn whole_number<T>(min: T, max: T) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync
where
    T: std::str::FromStr + PartialOrd + Copy + std::fmt::Display + Send + Sync + 'static,
{
    move |text| match text.trim().parse::<T>() {
        Ok(n) if min <= n && n <= max => Ok(n),
        _ => Err(format!("{text:?} is not a whole number in {min}..={max}")),
    }
}

/// [`whole_number`] with no upper bound but the type's.
pub fn whole_number_from<T>(min: T) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync
where
    T: std::str::FromStr + PartialOrd + Copy + std::fmt::Display + Send + Sync + 'static,
{
    move |text| match text.trim().parse::<T>() {
        Ok(n) if min <= n => Ok(n),
        _ => Err(format!("{text:?} is not a whole number of at least {min}")),
    }
}

/// Writes `text` to stdout as it is, ignoring a closed stdout (as `say!` does).
pub fn print(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stdout().write_all(text.as_bytes());
}
