//! The `skyframe` binary: parse the command line, hand off, print, exit.

use clap::Parser;
use skyframe::cli::{Cli, Command};
use skyframe::commands;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        None => commands::fly::run(&cli.fly),
        Some(Command::Fly(args)) => commands::fly::run(args),
        Some(Command::Score(args)) => commands::score::run(args).map(|t| (t, 0)),
        Some(Command::List(args)) => commands::list::run(args.what).map(|t| (t, 0)),
        Some(Command::Oracle(args)) => commands::oracle::run(args).map(|t| (t, 0)),
        Some(Command::Replay(args)) => commands::replay::run(args).map(|t| (t, 0)),
        Some(Command::Emulate(args)) => commands::emulate::run(args).map(|t| (t, 0)),
        Some(Command::Bench(args)) => commands::bench::run(&args.what).map(|t| (t, 0)),
    };
    match result {
        Ok((text, code)) => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (`skyframe list styles | head -1`) is not an error worth a panic.
            let _ = writeln!(out, "{text}");
            ExitCode::from(code as u8)
        }
        Err(failure) => {
            eprintln!("skyframe: {failure}");
            ExitCode::from(failure.exit_code() as u8)
        }
    }
}
