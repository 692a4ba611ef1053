//! `skyframe completions SHELL` and `skyframe man`: the command line as clap knows it,
//! written for a shell's completion and for `man`.

use super::{Context, Failure, FailureKind};
use crate::cli::{Cli, CompletionShell};
use clap::CommandFactory;

/// The completion script of `shell`, for every sub-command and option.
pub fn completions(shell: CompletionShell) -> Result<String, Failure> {
    use clap_complete::Shell;
    let shell = match shell {
        CompletionShell::Bash => Shell::Bash,
        CompletionShell::Zsh => Shell::Zsh,
        CompletionShell::Fish => Shell::Fish,
    };
    let mut out = Vec::new();
    clap_complete::generate(shell, &mut Cli::command(), "skyframe", &mut out);
    text(out)
}

/// The manual page, skyframe(1), in roff: the main page, then one section for each
/// sub-command with its synopsis and options (its own headings as sub-sections), so
/// that one page holds the whole command line.
pub fn man() -> Result<String, Failure> {
    let failed = |e: std::io::Error| {
        Failure::of(
            FailureKind::Runtime,
            anyhow::Error::new(e).context("cannot write the manual page"),
        )
    };
    let cmd = Cli::command();
    let page = clap_mangen::Man::new(cmd.clone());
    let mut out = Vec::new();
    page.render_title(&mut out).map_err(failed)?;
    page.render_name_section(&mut out).map_err(failed)?;
    page.render_synopsis_section(&mut out).map_err(failed)?;
    page.render_description_section(&mut out).map_err(failed)?;
    page.render_options_section(&mut out).map_err(failed)?;
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        let name = format!("skyframe {}", sub.get_name());
        let sub = sub.clone().bin_name(name.clone());
        let part = clap_mangen::Man::new(sub.clone());
        let mut section = Vec::new();
        part.render_synopsis_section(&mut section).map_err(failed)?;
        part.render_description_section(&mut section)
            .map_err(failed)?;
        part.render_options_section(&mut section).map_err(failed)?;
        if sub.has_subcommands() {
            section.extend_from_slice(b".SS COMMANDS\n");
        }
        for inner in sub.get_subcommands().filter(|s| s.get_name() != "help") {
            let about = inner.get_about().map(|a| a.to_string()).unwrap_or_default();
            section.extend_from_slice(
                format!(
                    ".TP\n\\fB{} {}\\fR\n{}\n",
                    roff_text(&name),
                    roff_text(inner.get_name()),
                    roff_text(&about)
                )
                .as_bytes(),
            );
        }
        let section = String::from_utf8_lossy(&section).replace(".SH ", ".SS ");
        out.extend_from_slice(format!(".SH \"{}\"\n", name.to_uppercase()).as_bytes());
        out.extend_from_slice(section.as_bytes());
    }
    page.render_version_section(&mut out).map_err(failed)?;
    text(out)
}

/// Text as roff reads it: backslashes and hyphens escaped, no line starting a request.
fn roff_text(s: &str) -> String {
    let escaped = s.replace('\\', "\\\\").replace('-', "\\-");
    match escaped.chars().next() {
        Some('.' | '\'') => format!("\\&{escaped}"),
        _ => escaped,
    }
}

fn text(bytes: Vec<u8>) -> Result<String, Failure> {
    let s = String::from_utf8(bytes).runtime("the generated text is not UTF-8")?;
    Ok(s.trim_end().to_string())
}
