//! `workcell`: the command-line program.

/// `println!` that ignores a closed stdout (`workcell list | head -1`) instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod bench;
mod bench_sensor;
mod check;
mod coverage_command;
mod falsify_command;
mod inspect;
mod list;
mod report_command;
mod run_command;
mod stop_test;
mod sweep_command;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Collaborative-robot safety simulator.
#[derive(Debug, Parser)]
#[command(name = "workcell", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a robot's joints, masses and, at a configuration, its EE pose, Jacobian,
    /// mass matrix and gravity torques.
    Inspect(inspect::InspectArgs),
    /// Validate a scene file: print a summary, or every error with file:line:column.
    Check(check::CheckArgs),
    /// List the scenes in a folder (default `scenes/`) with their descriptions.
    List(list::ListArgs),
    /// Run a scene headless: print a summary, optionally write the metrics; exit 1 when an
    /// `[[expect]]` check fails.
    Run(run_command::RunArgs),
    /// Time one camera frame of a scene: the renderer, ideal and with the scene's noise,
    /// on 1 and 2 threads, against a per-pixel ray cast through the physics engine.
    BenchSensor(bench_sensor::BenchSensorArgs),
    /// Measure what sets the pace on this machine: the camera frame (ideal and noisy, 1 and
    /// all threads), the physics step (arm alone, in the cell), whole runs, and two runs
    /// side by side.
    Bench(bench::BenchArgs),
    /// Measure a robot's stopping times and distances at a scene's posture (ISO 10218-1
    /// Annex B): the three joints that move the EE most, at 33, 66 and 100 % of their speed.
    StopTest(stop_test::StopTestArgs),
    /// Run every draw of a scenario family under each of its methods, in parallel, into a
    /// Parquet table (a shard of it with `--shard i/n` or on a cluster's job array).
    Sweep(sweep_command::SweepArgs),
    /// Sum a sweep's table up per family and method (rates with intervals, distance
    /// percentiles) in report.md, and write its worst draws out as scene files.
    Report(report_command::ReportArgs),
    /// Search a scenario family's parameters for the draw that breaks a method (cross-entropy,
    /// against random or Halton search), and write the worst as scene files.
    Falsify(falsify_command::FalsifyArgs),
    /// Which part of a cylinder about the robot the scene's cameras see, and which none does
    /// (for placing cameras); optionally a PNG top view of the unseen region.
    Coverage(coverage_command::CoverageArgs),
}

/// How a command ended, when its input was good.
pub enum Outcome {
    Passed,
    /// The run completed but an `[[expect]]` check failed.
    CheckFailed,
    /// The run was stopped by Ctrl-C.
    Interrupted,
}

/// Exit code when the run completed but an `[[expect]]` check failed.
const EXIT_CHECK_FAILED: u8 = 1;

/// Exit code for bad input (files, arguments), as for clap's own usage errors.
const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args).map(|()| Outcome::Passed),
        Command::Check(args) => check::run(&args).map(|()| Outcome::Passed),
        Command::List(args) => list::run(&args).map(|()| Outcome::Passed),
        Command::Run(args) => run_command::run(&args),
        Command::BenchSensor(args) => bench_sensor::run(&args).map(|()| Outcome::Passed),
        Command::Bench(args) => bench::run(&args).map(|()| Outcome::Passed),
        Command::StopTest(args) => stop_test::run(&args).map(|()| Outcome::Passed),
        Command::Sweep(args) => sweep_command::run(&args).map(|()| Outcome::Passed),
        Command::Report(args) => report_command::run(&args).map(|()| Outcome::Passed),
        Command::Falsify(args) => falsify_command::run(&args).map(|()| Outcome::Passed),
        Command::Coverage(args) => coverage_command::run(&args).map(|()| Outcome::Passed),
    };
    match result {
        Ok(Outcome::Passed) => ExitCode::SUCCESS,
        Ok(Outcome::CheckFailed) => ExitCode::from(EXIT_CHECK_FAILED),
        Ok(Outcome::Interrupted) => ExitCode::from(run_command::EXIT_INTERRUPTED),
        Err(message) => {
            for line in message.lines() {
                eprintln!("error: {line}");
            }
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}
