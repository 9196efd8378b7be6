//! `farsight`: one binary for the project's tools. Each subcommand is a module that parses its own arguments
//! and makes a thin call into the library that does the work, so the tools stay testable without this binary.

mod closed_loop;
mod compare_labels;
mod eval;
mod features;
mod fit;
mod label;
mod launch;
mod prior;
mod progress;
mod record;
mod train;

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use tracing_subscriber::EnvFilter;

#[derive(Debug, Parser)]
#[command(
    name = "farsight",
    version,
    about = "farsight: long-range traversability priors for an off-road vehicle"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Launch(launch::LaunchCommand),
    Prior(prior::PriorCommand),
    Label(label::LabelCommand),
    Record(record::RecordCommand),
    Features(features::FeaturesCommand),
    Train(train::TrainCommand),
    Eval(eval::EvalCommand),
    CompareLabels(compare_labels::CompareLabelsCommand),
    ClosedLoopTable(closed_loop::ClosedLoopTableCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Logs go to stderr so that stdout carries only what the tools (and launched nodes) print.
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info")),
        )
        .init();
    let result = match cli.command {
        Command::Launch(command) => command.run(),
        Command::Prior(command) => command.run(),
        Command::Label(command) => command.run(),
        Command::Record(command) => command.run(),
        Command::Features(command) => command.run(),
        Command::Train(command) => command.run(),
        Command::Eval(command) => command.run(),
        Command::CompareLabels(command) => command.run(),
        Command::ClosedLoopTable(command) => command.run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
