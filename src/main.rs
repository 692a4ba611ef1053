//! The `skyframe` binary: parse the command line, hand off, print, exit.

use clap::Parser;
use skyframe::cli::{Cli, Command};
use skyframe::commands;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Score(args) => commands::score::run(args),
        Command::List(args) => commands::list::run(args.what),
        Command::Oracle(args) => commands::oracle::run(args),
        Command::Bench(args) => commands::bench::run(&args.what),
    };
    match result {
        Ok(text) => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (`skyframe list styles | head -1`) is not an error worth a panic.
            let _ = writeln!(out, "{text}");
            ExitCode::SUCCESS
        }
        Err(failure) => {
            eprintln!("skyframe: {failure}");
            ExitCode::from(failure.exit_code() as u8)
        }
    }
}
