//! The `skyframe` binary: parse the command line, hand off, print, exit.

use clap::Parser;
use skyframe::cli::{Cli, Command};
use skyframe::commands;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    skyframe::ui::terminal::install_panic_hook();
    // Every command that flies, scores or serves keeps a log; `list` does not.
    if !matches!(
        cli.command,
        Some(Command::List(_) | Command::Completions(_) | Command::Man)
    ) {
        // No log is no reason to keep a drone on the ground: say so, and go on.
        let command = match &cli.command {
            None | Some(Command::Fly(_)) => "fly",
            Some(Command::Score(_)) => "score",
            Some(Command::List(_)) => "list",
            Some(Command::Oracle(_)) => "oracle",
            Some(Command::Replay(_)) => "replay",
            Some(Command::Emulate(_)) => "emulate",
            Some(Command::Bench(_)) => "bench",
            Some(Command::Plot(_)) => "plot",
            Some(Command::Completions(_) | Command::Man) => "help",
        };
        if let Err(failure) = commands::log::init(cli.log_level, None, command) {
            let _ = writeln!(
                std::io::stderr(),
                "skyframe: warning: {}; going on without a log",
                failure.chain().join(": ")
            );
        }
    }
    let result = match &cli.command {
        None => commands::fly::run(&cli.fly),
        Some(Command::Fly(args)) => commands::fly::run(args),
        Some(Command::Score(args)) => commands::score::run(args).map(|t| (t, 0)),
        Some(Command::List(args)) => commands::list::run(args).map(|t| (t, 0)),
        Some(Command::Oracle(args)) => commands::oracle::run(args).map(|t| (t, 0)),
        Some(Command::Replay(args)) => commands::replay::run(args).map(|t| (t, 0)),
        Some(Command::Emulate(args)) => commands::emulate::run(args).map(|t| (t, 0)),
        Some(Command::Bench(args)) => commands::bench::run(&args.what).map(|t| (t, 0)),
        Some(Command::Plot(args)) => commands::plot::run(args).map(|t| (t, 0)),
        Some(Command::Completions(args)) => commands::help::completions(args.shell).map(|t| (t, 0)),
        Some(Command::Man) => commands::help::man().map(|t| (t, 0)),
    };
    match result {
        Ok((text, code)) => {
            tracing::info!(code, "skyframe ends: {text}");
            let mut out = std::io::stdout().lock();
            // A closed pipe (`skyframe list styles | head -1`) is not an error worth a panic.
            let _ = writeln!(out, "{text}");
            if code == 1 {
                // An abnormal ending (the terminal lost, a landing never confirmed).
                commands::log::tell_log_path();
            }
            commands::log::flush();
            ExitCode::from(code as u8)
        }
        Err(failure) => {
            // The log keeps the chain on one line; stderr has a line for each cause.
            tracing::error!("skyframe fails: {}", failure.chain().join(": "));
            let message = failure.report();
            // stderr may be a terminal that hung up: a failed write must not panic.
            match failure.kind() {
                // Bad input is said in full; the log has nothing more to add.
                commands::FailureKind::Input => {
                    let _ = writeln!(std::io::stderr(), "{message}");
                }
                commands::FailureKind::Runtime => commands::log::tell_where(&message),
            }
            commands::log::flush();
            ExitCode::from(failure.exit_code() as u8)
        }
    }
}
