//! `rayshade fmt [PATH…]`: formats `.ray` files in place (see
//! `docs/format.md`), or checks (`--check`) or shows (`--diff`) what would
//! change. `-` reads standard input and writes standard output.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::{ArgMatches, Args};
use rayshade::converters::ray::{
    format_source, write_scene_reporting, FormatOptions, WriteOptions,
};
use rayshade::diagnostic::render::{render_human, HumanOptions};
use rayshade::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use rayshade::load::{load_scene_with, read_source, LoadOptions};
use rayshade::safe_write::{self, Protection};
use rayshade::span::SourceMap;
use rayshade::syntax::preprocess::{FileLoader, FsLoader};

use super::input::{is_stdin, read_stdin, scene_path, ErrorCapArgs, InputArgs};
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

/// Format .ray files: one item per line, aggregates indented, spacing
/// normalised; comments, `#` directives and macro uses are kept as written.
///
/// Only white space changes, so the scene stays the same. A file that does
/// not parse (a syntax, lexical or preprocessor error) is not formatted: its
/// errors are shown and it is left as it is. PATHs are files or folders
/// (searched for *.ray); `-` formats standard input to standard output.
/// Exit status: 0 done (with --check or --diff: nothing would change), 1
/// --check or --diff found files to change, or a file was left alone for
/// its errors, 2 a file could not be read or written.
#[derive(Args, Debug)]
pub struct FmtArgs {
    /// Files or folders to format; `-` for standard input.
    #[arg(value_name = "PATH", required = true)]
    pub paths: Vec<PathBuf>,

    /// Change nothing; list the files that would change and exit 1 if any.
    #[arg(long)]
    pub check: bool,

    /// Change nothing; print a unified diff of what would change (headers as
    /// `lint --diff` writes them) and exit 1 if anything would.
    #[arg(long)]
    pub diff: bool,

    /// Write the scene preprocessed and with every default explicit (from
    /// the scene model): the result needs no cpp, and comments and
    /// directives are not kept.
    #[arg(long)]
    pub expand: bool,

    /// When to colour diagnostics.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    /// Show only errors and warnings, and no summary line.
    #[arg(short, long)]
    pub quiet: bool,

    #[command(flatten)]
    pub errors: ErrorCapArgs,

    #[command(flatten)]
    pub input_args: InputArgs,
}

/// The `.ray` files named by the paths (folders searched recursively,
/// sorted; hidden folders and `target` skipped).
fn collect(paths: &[PathBuf], diags: &mut Diagnostics) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in paths {
        if p.as_os_str() == "-" || !p.is_dir() {
            out.push(p.clone());
            continue;
        }
        let mut stack = vec![p.clone()];
        let mut found = Vec::new();
        while let Some(dir) = stack.pop() {
            let entries = match std::fs::read_dir(&dir) {
                Ok(e) => e,
                Err(e) => {
                    diags.push(Diagnostic::new(
                        codes::IO_ERROR,
                        format!("cannot read the folder `{}`: {e}", dir.display()),
                    ));
                    continue;
                }
            };
            for e in entries.flatten() {
                let path = e.path();
                let name = e.file_name().to_string_lossy().into_owned();
                if path.is_dir() {
                    if !name.starts_with('.') && name != "target" {
                        stack.push(path);
                    }
                } else if name.ends_with(".ray") {
                    found.push(path);
                }
            }
        }
        found.sort();
        out.extend(found);
    }
    out
}

/// The text already read (a file or standard input) as the main file, so
/// that what is checked is what is formatted; includes from disk.
struct MainText<'a> {
    path: &'a Path,
    text: &'a str,
}

impl FileLoader for MainText<'_> {
    fn load(&self, path: &Path) -> io::Result<Vec<u8>> {
        if path == self.path {
            Ok(self.text.as_bytes().to_vec())
        } else {
            FsLoader.load(path)
        }
    }
}

/// Shows the errors among `diagnostics` on standard error, then `verdict`
/// (what happens to the file because of them).
fn show_errors(
    map: &SourceMap,
    diagnostics: Diagnostics,
    verdict: Diagnostic,
    human: &HumanOptions,
) {
    let mut errors = Diagnostics::new();
    for d in diagnostics.into_vec() {
        if d.severity == Severity::Error {
            errors.push(d);
        }
    }
    errors.push(verdict);
    let _ = io::stderr().write_all(render_human(map, &errors, human).as_bytes());
}

fn cannot_read(path: &Path, error: &io::Error) -> Diagnostic {
    Diagnostic::new(
        codes::IO_ERROR,
        format!("cannot read `{}`: {error}", path.display()),
    )
}

/// The text of one file formatted, or `None` if it does not parse: then
/// its errors are shown and the file is left as it is, as rustfmt does.
fn formatted_text(
    path: &Path,
    loader: &MainText<'_>,
    load: &LoadOptions,
    diags: &mut Diagnostics,
    human: &HumanOptions,
) -> Option<String> {
    let outcome = match format_source(path, loader, &load.preprocess, &FormatOptions::default()) {
        Ok(o) => o,
        Err(e) => {
            diags.push(cannot_read(path, &e.error));
            return None;
        }
    };
    if outcome.formatted.is_none() {
        let verdict = Diagnostic::new(
            codes::FMT_UNPARSABLE,
            format!("`{}` does not parse; it is left as it is", path.display()),
        )
        .with_help("fix the errors above, then run `rayshade fmt` again");
        show_errors(&outcome.unit.map, outcome.diagnostics, verdict, human);
    }
    outcome.formatted
}

/// The formatted text of one file, or `None` if it could not be made
/// (diagnostics say why).
fn formatted(
    path: &Path,
    text: &str,
    args: &FmtArgs,
    load: &LoadOptions,
    diags: &mut Diagnostics,
    human: &HumanOptions,
) -> Option<String> {
    let loader = MainText { path, text };
    if !args.expand {
        return formatted_text(path, &loader, load, diags, human);
    }
    let loaded = match load_scene_with(path, &loader, load) {
        Ok(l) => l,
        Err(e) => {
            diags.push(cannot_read(path, &e.error));
            return None;
        }
    };
    let mut scene_diags = loaded.diagnostics;
    if scene_diags.has_errors() {
        let verdict = Diagnostic::new(
            codes::FMT_UNPARSABLE,
            format!(
                "`{}` has errors; --expand needs a scene that reads cleanly, the file is left as it is",
                path.display()
            ),
        );
        show_errors(&loaded.unit.map, scene_diags, verdict, human);
        return None;
    }
    let text = write_scene_reporting(
        &loaded.scene,
        &WriteOptions {
            expand: true,
            ..WriteOptions::default()
        },
        &mut scene_diags,
    );
    let mut shown = Diagnostics::new();
    for d in scene_diags.into_vec() {
        if d.code.code.starts_with("RS97") {
            shown.push(d);
        }
    }
    let _ = io::stderr().write_all(render_human(&loaded.unit.map, &shown, human).as_bytes());
    if shown.has_errors() {
        return None;
    }
    Some(text)
}

/// Runs `rayshade fmt`; returns the exit status.
pub fn run(args: &FmtArgs, matches: &ArgMatches) -> u8 {
    let input = args.input_args.to_options(matches);
    let human = super::stderr_human(args.color.for_stderr(), super::shown_severity(args.quiet));
    let mut diags = Diagnostics::new();
    let usage_error = input.has_errors();
    for d in input.diagnostics {
        diags.push(d);
    }
    if usage_error {
        let _ = io::stderr().write_all(render_human(&SourceMap::new(), &diags, &human).as_bytes());
        return EXIT_FAILURE;
    }
    let mut load = LoadOptions {
        preprocess: input.preprocess,
        max_errors: args.errors.cap(),
        ..LoadOptions::default()
    };
    load.lower.item_parts = false;
    if let Err(d) = read_stdin(args.paths.iter().map(PathBuf::as_path), &mut load) {
        diags.push(*d);
        let _ = io::stderr().write_all(render_human(&SourceMap::new(), &diags, &human).as_bytes());
        return EXIT_FAILURE;
    }
    let files = collect(&args.paths, &mut diags);
    let mut changed: Vec<String> = Vec::new();
    let mut failed = false;
    let mut refused = 0usize;
    let mut stdout = io::stdout().lock();
    for path in &files {
        let stdin = is_stdin(path);
        let name = scene_path(path);
        let text = match read_source(&name, &load) {
            Ok(bytes) => match String::from_utf8(bytes) {
                Ok(s) => s,
                Err(_) => {
                    diags.push(
                        Diagnostic::new(
                            codes::IO_ERROR,
                            format!("`{}` is not UTF-8 text; left as it is", name.display()),
                        )
                        .with_help("rayshade files are plain ASCII text"),
                    );
                    failed = true;
                    continue;
                }
            },
            Err(e) => {
                diags.push(Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot read `{}`: {e}", path.display()),
                ));
                failed = true;
                continue;
            }
        };
        let Some(out) = formatted(&name, &text, args, &load, &mut diags, &human) else {
            refused += 1;
            continue;
        };
        let shown = name.display().to_string();
        if out != text {
            changed.push(shown.clone());
        }
        if args.diff {
            // The headers lint --diff writes: the path as given, twice.
            let diff = rayshade::text_diff::unified_diff(&shown, &shown, &text, &out);
            let _ = stdout.write_all(diff.as_bytes());
        } else if args.check {
            if out != text {
                let _ = writeln!(stdout, "would reformat {shown}");
            }
        } else if stdin {
            let _ = stdout.write_all(out.as_bytes());
        } else if out != text {
            super::interrupt::doing(format!("formatting {shown}"));
            // In place: the file keeps its mode, a link stays a link.
            if let Err(e) = safe_write::write(path, out.as_bytes(), &Protection::default()) {
                diags.push(e.to_diagnostic());
                failed = true;
            }
        }
    }
    let _ = stdout.flush();
    let _ = io::stderr().write_all(render_human(&SourceMap::new(), &diags, &human).as_bytes());
    let only_stdin = args.paths.len() == 1 && args.paths[0].as_os_str() == "-";
    if !(only_stdin || args.quiet) {
        let verb = if args.check || args.diff {
            "would reformat"
        } else {
            "reformatted"
        };
        let refused = if refused == 0 {
            String::new()
        } else {
            format!("; {refused} not formatted (errors)")
        };
        let _ = writeln!(
            io::stderr(),
            "{verb} {} of {} file{}{refused}",
            changed.len(),
            files.len(),
            if files.len() == 1 { "" } else { "s" },
        );
    }
    // --check and --diff fail when something would change, as ruff and
    // rustfmt do; a file that could not be formatted fails every mode.
    if failed {
        EXIT_FAILURE
    } else if refused > 0 || ((args.check || args.diff) && !changed.is_empty()) {
        EXIT_ERRORS
    } else {
        EXIT_OK
    }
}
