//! The `rayshade` command line: subcommands, shared options, exit codes.
//!
//! Subcommands `check`, `lint`, `convert`, `render` and `fmt` are variants of
//! [`Command`], each flattening the same
//! [`input::InputArgs`]. Options shared by every subcommand must not use
//! rayshade's own single-letter options with other meanings (`-D` is the
//! ray depth, `-R` the resolution, `-S` the samples …), which `render` will
//! take as the original program does.
//!
//! Exit codes: 0 no errors, 1 errors in a scene, 2 usage or I/O failure.

mod check;
mod convert;
mod fmt;
mod input;
mod lint;
mod render;
mod report;
mod verify;

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};

use rayshade::diagnostic::render::HumanOptions;
use rayshade::diagnostic::Severity;

/// Exit status: no errors.
pub const EXIT_OK: u8 = 0;
/// Exit status: a scene has errors.
pub const EXIT_ERRORS: u8 = 1;
/// Exit status: bad usage, or a file that cannot be read or written.
pub const EXIT_FAILURE: u8 = 2;

/// A toolchain for the scene language of Craig Kolb's rayshade 4.0.
#[derive(Parser, Debug)]
#[command(name = "rayshade", version, about, propagate_version = true)]
#[command(subcommand_required = true, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Read scenes and report every problem: syntax, names, values, files.
    Check(check::CheckArgs),
    /// Find what makes scenes render wrong: CSG, coincident surfaces,
    /// reversed normals, degenerate geometry, names, options (with fixes).
    Lint(lint::LintArgs),
    /// Render a scene as the original rayshade 4.0.6 does.
    Render(Box<render::RenderArgs>),
    /// Convert a scene: to glTF 2.0 (.glb, .gltf), Wavefront OBJ, or .ray.
    Convert(convert::ConvertArgs),
    /// Render a scene analytically and from its tessellation; heat map
    /// and PSNR.
    Verify(Box<verify::VerifyArgs>),
    /// Format .ray files canonically (white space only: comments, `#`
    /// directives and macros stay as written).
    Fmt(fmt::FmtArgs),
}

/// When to colour human output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ColorChoice {
    /// Only when standard error is a terminal and `NO_COLOR` is not set.
    Auto,
    Always,
    Never,
}

impl ColorChoice {
    /// Whether to colour what goes to standard error.
    pub fn for_stderr(self) -> bool {
        match self {
            ColorChoice::Always => true,
            ColorChoice::Never => false,
            ColorChoice::Auto => {
                // https://no-color.org: set and not empty disables colour.
                let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
                !no_color && std::io::stderr().is_terminal()
            }
        }
    }
}

/// The width to wrap diagnostics at: the terminal's, or 80 when standard
/// error is not a terminal (files, pipes, tests: deterministic).
/// The least severe diagnostic shown: `-q` leaves out infos and hints.
pub fn shown_severity(quiet: bool) -> Severity {
    if quiet {
        Severity::Warning
    } else {
        Severity::Hint
    }
}

/// How diagnostics are drawn on standard error: the terminal's width,
/// colour as asked, nothing below `min_severity`.
pub fn stderr_human(color: bool, min_severity: Severity) -> HumanOptions {
    HumanOptions {
        color,
        width: stderr_width(),
        min_severity,
        ..HumanOptions::plain()
    }
}

pub fn stderr_width() -> usize {
    if std::io::stderr().is_terminal() {
        if let Some((terminal_size::Width(w), _)) =
            terminal_size::terminal_size_of(std::io::stderr())
        {
            return usize::from(w).max(40);
        }
    }
    80
}

/// Runs the program on the process arguments.
pub fn main() -> ExitCode {
    run(std::env::args_os())
}

/// Runs the program on `args` (the first one is the program name).
pub fn run<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    let command = Cli::command();
    let names: Vec<String> = command
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .collect();
    if let Some(code) = render::dropin(args.clone(), &|s| names.iter().any(|n| n == s)) {
        return ExitCode::from(code);
    }
    let matches = match command.try_get_matches_from(args) {
        Ok(m) => m,
        Err(e) => return clap_exit(&e),
    };
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => return clap_exit(&e),
    };
    let code = match (&cli.command, matches.subcommand()) {
        (Command::Check(args), Some((_, sub))) => check::run(args, sub),
        (Command::Lint(args), Some((_, sub))) => lint::run(args, sub),
        (Command::Render(args), Some((_, sub))) => render::run(args, sub),
        (Command::Convert(args), Some((_, sub))) => convert::run(args, sub),
        (Command::Verify(args), Some((_, sub))) => verify::run(args, sub),
        (Command::Fmt(args), Some((_, sub))) => fmt::run(args, sub),
        // clap guarantees the subcommand matches exist; be safe anyway.
        (_, None) => EXIT_FAILURE,
    };
    ExitCode::from(code)
}

/// Prints a clap error (or `--help`/`--version`) and picks the exit status:
/// 0 for help and version, 2 for usage errors.
fn clap_exit(e: &clap::Error) -> ExitCode {
    // Printing can only fail on a closed stream; the status still tells.
    let _ = e.print();
    ExitCode::from(if e.use_stderr() {
        EXIT_FAILURE
    } else {
        EXIT_OK
    })
}
