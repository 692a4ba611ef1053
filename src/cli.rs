//! The command line, as clap parses it. Only commands that work are offered here.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// A terminal ground station that flies a camera drone to the best-composed view.
#[derive(Debug, Parser)]
#[command(name = "skyframe", version, about, arg_required_else_help = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The sub-commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Score the composition of a layout file (subjects and lines given as JSON).
    Score(ScoreArgs),
    /// List what can be named on the command line.
    List(ListArgs),
}

/// `skyframe score`.
#[derive(Debug, Args)]
pub struct ScoreArgs {
    /// A layout file: {"width", "height", "subjects": [{"x","y","w","h","anchor"?,"weight"?}],
    /// "lines": [{"x1","y1","x2","y2"}]}.
    #[arg(long, value_name = "FILE.json")]
    pub layout: PathBuf,
    /// The style: a name (see `skyframe list styles`) or the path of a style file.
    #[arg(long, value_name = "NAME|FILE", default_value = "single-thirds")]
    pub style: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `skyframe list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// Which kind of thing to list.
    pub what: ListWhat,
}

/// What `skyframe list` can list.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ListWhat {
    /// Composition styles: shipped, and the user's in ~/.config/skyframe/styles.
    Styles,
}
