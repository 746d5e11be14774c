//! The `rayshade` command line: subcommands, shared options, exit codes.
//!
//! Subcommands `check`, `lint`, `convert`, `render`, `verify`, `assemble` and `fmt` are
//! variants of [`Command`], each flattening the same
//! [`input::InputArgs`]. Options shared by every subcommand must not use
//! rayshade's own single-letter options with other meanings (`-D` is the
//! ray depth, `-R` the resolution, `-S` the samples …), which `render` will
//! take as the original program does.
//!
//! A command line whose first word is not a subcommand is the original
//! program's (`rayshade [options] [scene.ray]`, the drop-in): [`route`]
//! tells the two apart, and catches a mistyped subcommand first.
//!
//! Exit codes: 0 no errors, 1 errors in a scene, 2 usage or I/O failure.

mod assemble;
mod check;
mod convert;
mod fmt;
mod info;
mod input;
mod interrupt;
mod lint;
mod paths;
mod render;
mod report;
mod verify;
mod watch;

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};

use rayshade::diagnostic::render::HumanOptions;
use rayshade::diagnostic::Severity;
use rayshade::syntax::parser::suggest;

/// Exit status: no errors.
pub const EXIT_OK: u8 = 0;
/// Exit status: a scene has errors.
pub const EXIT_ERRORS: u8 = 1;
/// Exit status: bad usage, or a file that cannot be read or written.
pub const EXIT_FAILURE: u8 = 2;

/// A toolchain for the scene language of Craig Kolb's rayshade 4.0.
// The version is the top level's only: `-V FILE` is the original's verbose
// report file, which `render` and the drop-in take.
#[derive(Parser, Debug)]
#[command(name = "rayshade", version, about)]
#[command(subcommand_required = true, arg_required_else_help = true)]
#[command(override_usage = "rayshade <COMMAND> [ARGS]\n       \
                            rayshade [RENDER OPTIONS] [SCENE]    (the drop-in renderer)")]
#[command(after_help = TOP_EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

const TOP_EXAMPLES: &str = "\
The drop-in renderer: `rayshade [options] scene.ray`, with no subcommand, runs as
the original rayshade 4.0.6 does: its options (see `rayshade render --help`), the
image in mtv format on standard output unless -O names a file, statistics on
standard error; with no scene it reads standard input. Every subcommand reads a
scene named `-` from standard input.

Examples:
  rayshade check scene.ray
  rayshade lint --fix scenes/
  rayshade render -R 512 512 -O image.png scene.ray
  rayshade convert scene.ray scene.glb
  rayshade -R 256 256 < scene.ray > image.mtv";

#[derive(Subcommand, Debug)]
// The subcommands. Each one's `--help` text is the doc comment of its
// arguments struct (summary, then details and exit statuses): a doc
// comment on a variant here would replace it.
enum Command {
    #[command(after_help = "\
Examples:
  rayshade check scene.ray
  rayshade check --format json scenes/
  rayshade check --define QUALITY=2 scene.ray
  rayshade check --watch scene.ray
  rayshade check - < scene.ray")]
    Check(check::CheckArgs),
    #[command(after_help = "\
Examples:
  rayshade lint scene.ray
  rayshade lint --fix scenes/
  rayshade lint --diff --unsafe-fixes scene.ray
  rayshade lint --explain RS101
  rayshade lint --watch scene.ray
  rayshade lint --fix - < scene.ray > fixed.ray")]
    Lint(lint::LintArgs),
    #[command(after_help = "\
Examples:
  rayshade render scene.ray
  rayshade render -R 512 512 -S 3 -O image.png scene.ray
  rayshade render -O - scene.ray > image.mtv
  rayshade render --watch -O preview.png scene.ray
  rayshade render -O image.png - < scene.ray
The same without `render` is the drop-in (mtv on standard output):
  rayshade -R 256 256 -V report.txt < scene.ray > image.mtv")]
    Render(Box<render::RenderArgs>),
    #[command(after_help = "\
Examples:
  rayshade convert scene.ray scene.glb
  rayshade convert --tolerance 0.5% scene.ray scene.obj
  rayshade convert teapot.obj teapot.ray
  rayshade convert - scene.glb < scene.ray
  rayshade convert --from obj - mesh.glb < mesh.obj")]
    Convert(convert::ConvertArgs),
    #[command(after_help = "\
Examples:
  rayshade verify scene.ray
  rayshade verify -R 128 128 --min-psnr 35 -O heat.png scene.ray
  rayshade verify -O heat.png - < scene.ray")]
    Verify(Box<verify::VerifyArgs>),
    #[command(after_help = "\
Examples:
  parallel rayshade render scene.ray --tile {}/4 -O t{}.png ::: 1 2 3 4
  rayshade assemble t1.png t2.png t3.png t4.png -O image.png
  rayshade assemble t*.png -O image.png
Recipes for Slurm, Kubernetes and GNU parallel across hosts: docs/distributed.md")]
    Assemble(assemble::AssembleArgs),
    #[command(after_help = "\
Examples:
  rayshade fmt scene.ray
  rayshade fmt --check scenes/
  rayshade fmt --diff scene.ray
  rayshade fmt - < scene.ray > formatted.ray")]
    Fmt(fmt::FmtArgs),
    #[command(after_help = "\
Examples:
  rayshade info scene.ray
  rayshade info --format json scene.ray | jq .triangles.count
  rayshade info --tolerance 0.5% teapot.obj
  rayshade info - < scene.ray")]
    Info(info::InfoArgs),
    #[command(after_help = "\
Examples:
  rayshade lsp            (started by the editor; see docs/editors.md)")]
    Lsp(LspArgs),
    /// Print a shell completion script for rayshade.
    #[command(after_help = "\
Examples:
  rayshade completions bash > ~/.local/share/bash-completion/completions/rayshade
  rayshade completions zsh > ~/.zfunc/_rayshade
  rayshade completions fish > ~/.config/fish/completions/rayshade.fish
  rayshade completions powershell >> $PROFILE")]
    Completions(CompletionsArgs),
    /// Print the manual page (roff) of rayshade or of one subcommand.
    #[command(after_help = "\
Examples:
  rayshade man | man -l -
  rayshade man check > rayshade-check.1")]
    Man(ManArgs),
}

/// Run the language server: LSP over standard input and output.
///
/// An editor starts it (docs/editors.md has the set-up for Neovim, Helix
/// and VS Code). It reports the diagnostics of `check` and `lint` as the
/// documents are edited (with the settings of the nearest rayshade.toml),
/// and answers hover, go to definition, find references, document
/// symbols, completion, formatting (`fmt`) and code actions (lint fixes,
/// suppression comments). Exit status: 0 when the client ended the
/// session, 2 when the protocol failed.
#[derive(clap::Args, Debug)]
struct LspArgs {
    /// Accepted for editors that pass it; standard input and output are
    /// the only transport.
    #[arg(long)]
    stdio: bool,
}

/// Print a shell completion script on standard output.
///
/// The script completes the subcommands, their options and the values of
/// options that take a fixed set (`--format`, `--color` …).
#[derive(clap::Args, Debug)]
struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum, value_name = "SHELL")]
    shell: clap_complete::Shell,
}

/// Print a manual page (roff) on standard output.
///
/// The same pages are in the repository under docs/man/.
#[derive(clap::Args, Debug)]
struct ManArgs {
    /// The subcommand whose page to print (default: rayshade's own).
    #[arg(value_name = "SUBCOMMAND")]
    subcommand: Option<String>,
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
    interrupt::install();
    let command = Cli::command();
    let names: Vec<String> = command
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .chain(["help".to_string()])
        .collect();
    match route(&args, &names) {
        Route::Subcommand => {}
        Route::DropIn => return ExitCode::from(render::dropin(&args)),
        Route::Unknown { word, suggestion } => {
            // The command line as it was meant: the word replaced.
            let meant = suggestion.map(|s| {
                let rest = args.iter().skip(2).map(|a| a.to_string_lossy());
                std::iter::once(std::borrow::Cow::from(s))
                    .chain(rest)
                    .collect::<Vec<_>>()
                    .join(" ")
            });
            unknown_subcommand(
                &format!("`{word}` is not a subcommand, nor a scene file"),
                meant.as_deref(),
                &names,
            );
            report::eprint_safe(
                "  note: `rayshade [options] SCENE` renders SCENE as the original rayshade does\n",
            );
            return ExitCode::from(EXIT_FAILURE);
        }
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
        (Command::Assemble(args), _) => assemble::run(args),
        (Command::Fmt(args), Some((_, sub))) => fmt::run(args, sub),
        (Command::Info(args), Some((_, sub))) => info::run(args, sub),
        (Command::Lsp(_), _) => rayshade::lsp::run(),
        (Command::Completions(args), _) => completions(args.shell),
        (Command::Man(args), _) => man(args.subcommand.as_deref()),
        // clap guarantees the subcommand matches exist; be safe anyway.
        (_, None) => EXIT_FAILURE,
    };
    ExitCode::from(code)
}

/// How a command line is run.
#[derive(Debug, PartialEq, Eq)]
enum Route {
    /// A subcommand, help or version: clap parses it.
    Subcommand,
    /// The original program's command line.
    DropIn,
    /// A first word that is neither a subcommand nor a file.
    Unknown {
        word: String,
        suggestion: Option<String>,
    },
}

/// Tells a subcommand line from the drop-in's. The first word decides: a
/// subcommand, `-h`/`--help`/`--version` or `-V` alone go to clap; an
/// option or an existing file is the drop-in; a word that is not a file
/// is a mistyped subcommand when it is close to one, and otherwise, if it
/// has no extension, no scene either. No arguments at all: the drop-in
/// when a scene is piped or redirected in (`rayshade < scene.ray`, as the
/// original), else help.
fn route(args: &[std::ffi::OsString], subcommands: &[String]) -> Route {
    let Some(first) = args.get(1) else {
        return if stdin_is_redirected() {
            Route::DropIn
        } else {
            Route::Subcommand
        };
    };
    let first = first.to_string_lossy();
    let version_alone = first == "-V" && args.len() == 2;
    if subcommands.iter().any(|n| *n == first)
        || matches!(&*first, "-h" | "--help" | "--version")
        || version_alone
    {
        return Route::Subcommand;
    }
    let path = std::path::Path::new(&*first);
    if first.starts_with('-') || path.exists() {
        return Route::DropIn;
    }
    let suggestion = suggest(&first, subcommands.iter().map(String::as_str)).map(str::to_string);
    if suggestion.is_some() || path.extension().is_none() {
        return Route::Unknown {
            word: first.into_owned(),
            suggestion,
        };
    }
    // `missing.ray`: the drop-in says it cannot read it.
    Route::DropIn
}

/// Whether standard input is a pipe or a file, something a scene can come
/// from: not a terminal, and not a device such as `/dev/null` (a run
/// from a script or CI with no input gets help, not an empty scene).
fn stdin_is_redirected() -> bool {
    use std::os::fd::AsFd;
    use std::os::unix::fs::FileTypeExt;
    let stdin = std::io::stdin();
    if stdin.is_terminal() {
        return false;
    }
    let Ok(fd) = stdin.as_fd().try_clone_to_owned() else {
        return false;
    };
    std::fs::File::from(fd)
        .metadata()
        .is_ok_and(|m| !m.file_type().is_char_device() && !m.file_type().is_block_device())
}

/// The error for a word that should have been a subcommand: `meant` is
/// the command line (after `rayshade`) with the nearest subcommand.
fn unknown_subcommand(message: &str, meant: Option<&str>, subcommands: &[String]) {
    let mut text = format!("error: {message}\n");
    if let Some(m) = meant {
        text.push_str(&format!("  help: did you mean `rayshade {m}`?\n"));
    }
    let list: Vec<String> = subcommands.iter().map(|n| format!("`{n}`")).collect();
    text.push_str(&format!(
        "  note: the subcommands are {}\n",
        list.join(", ")
    ));
    report::eprint_safe(&text);
}

/// `rayshade completions SHELL`.
fn completions(shell: clap_complete::Shell) -> u8 {
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut Cli::command(), "rayshade", &mut script);
    write_stdout(&script)
}

/// `rayshade man [SUBCOMMAND]`.
fn man(subcommand: Option<&str>) -> u8 {
    let mut top = Cli::command();
    // Gives the subcommands their full names (`rayshade-check`).
    top.build();
    let page = match subcommand {
        None => top,
        Some(name) => match top.find_subcommand(name) {
            Some(sub) => sub.clone(),
            None => {
                let names: Vec<String> = top
                    .get_subcommands()
                    .map(|c| c.get_name().to_string())
                    .collect();
                let meant =
                    suggest(name, names.iter().map(String::as_str)).map(|s| format!("man {s}"));
                unknown_subcommand(
                    &format!("`{name}` is not a subcommand"),
                    meant.as_deref(),
                    &names,
                );
                return EXIT_FAILURE;
            }
        },
    };
    let mut roff = Vec::new();
    if let Err(e) = clap_mangen::Man::new(page).render(&mut roff) {
        report::eprint_safe(&format!("error: cannot write the manual page: {e}\n"));
        return EXIT_FAILURE;
    }
    write_stdout(&roff)
}

/// Writes everything to standard output; a closed pipe is not an error.
fn write_stdout(bytes: &[u8]) -> u8 {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|()| out.flush()) {
        Ok(()) => EXIT_OK,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => EXIT_OK,
        Err(e) => {
            report::eprint_safe(&format!("error: cannot write to standard output: {e}\n"));
            EXIT_FAILURE
        }
    }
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
