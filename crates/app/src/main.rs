//! `workcell`: the command-line program. Each command parses its arguments in `cli/` and
//! calls one library function (of `workcell-app` or `workcell-run`).

/// `println!` that ignores a closed stdout (`workcell list | head -1`) instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::{EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_INTERRUPTED, Ending};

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
    Inspect(cli::inspect::InspectArgs),
    /// Validate a scene file: print a summary, or every error with file:line:column.
    Check(cli::check::CheckArgs),
    /// List the scenes in a folder (default `scenes/`) with their descriptions.
    List(cli::list::ListArgs),
    /// Run a scene headless: print a summary, optionally write the metrics; exit 1 when an
    /// `[[expect]]` check fails.
    Run(cli::run::RunArgs),
    /// Time one camera frame of a scene: the renderer, ideal and with the scene's noise,
    /// on 1 and 2 threads, against a per-pixel ray cast through the physics engine.
    BenchSensor(cli::bench_sensor::BenchSensorArgs),
    /// Measure what sets the pace on this machine: the camera frame (ideal and noisy, 1 and
    /// all threads), the physics step (arm alone, in the cell), whole runs, and two runs
    /// side by side.
    Bench(cli::bench::BenchArgs),
    /// Measure a robot's stopping times and distances at a scene's posture (ISO 10218-1
    /// Annex B): the three joints that move the EE most, at 33, 66 and 100 % of their speed.
    StopTest(cli::stop_test::StopTestArgs),
    /// Run every draw of a scenario family under each of its methods, in parallel, into a
    /// Parquet table (a shard of it with `--shard i/n` or on a cluster's job array).
    Sweep(cli::sweep::SweepArgs),
    /// Sum a sweep's table up per family and method (rates with intervals, distance
    /// percentiles) in report.md, and write its worst draws out as scene files.
    Report(cli::report::ReportArgs),
    /// Search a scenario family's parameters for the draw that breaks a method (cross-entropy,
    /// against random or Halton search), and write the worst as scene files.
    Falsify(cli::falsify::FalsifyArgs),
    /// Which part of a cylinder about the robot the scene's cameras see, and which none does
    /// (for placing cameras); optionally a PNG top view of the unseen region.
    Coverage(cli::coverage::CoverageArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let done = |result: Result<(), String>| result.map(|()| Ending::Passed);
    let result = match cli.command {
        Command::Inspect(args) => done(cli::inspect::run(&args)),
        Command::Check(args) => done(cli::check::run(&args)),
        Command::List(args) => done(cli::list::run(&args)),
        Command::Run(args) => cli::run::run(&args),
        Command::BenchSensor(args) => done(cli::bench_sensor::run(&args)),
        Command::Bench(args) => done(cli::bench::run(&args)),
        Command::StopTest(args) => done(cli::stop_test::run(&args)),
        Command::Sweep(args) => done(cli::sweep::run(&args)),
        Command::Report(args) => done(cli::report::run(&args)),
        Command::Falsify(args) => cli::falsify::run(&args),
        Command::Coverage(args) => done(cli::coverage::run(&args)),
    };
    match result {
        Ok(Ending::Passed) => ExitCode::SUCCESS,
        Ok(Ending::CheckFailed) => ExitCode::from(EXIT_CHECK_FAILED),
        Ok(Ending::Interrupted) => ExitCode::from(EXIT_INTERRUPTED),
        Err(message) => {
            for line in message.lines() {
                eprintln!("error: {line}");
            }
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}
