//! `rayshade fmt [PATH…]`: formats `.ray` files in place (see
//! `docs/format.md`), or checks (`--check`) or shows (`--diff`) what would
//! change. `-` reads standard input and writes standard output.

use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

use clap::{ArgMatches, Args};
use rayshade::converters::ray::{format_text, write_scene_reporting, FormatOptions, WriteOptions};
use rayshade::converters::{write_atomically, OutputFile};
use rayshade::diagnostic::render::{render_human, HumanOptions};
use rayshade::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use rayshade::load::{load_scene_with, LoadOptions};
use rayshade::span::SourceMap;
use rayshade::syntax::preprocess::{FileLoader, FsLoader};

use super::input::InputArgs;
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

/// Format .ray files: one item per line, aggregates indented, spacing
/// normalised; comments, `#` directives and macro uses are kept as written.
///
/// Only white space changes, so the scene stays the same. PATHs are files
/// or folders (searched for *.ray); `-` formats standard input to standard
/// output. Exit status: 0 done (or, with --check, nothing to change), 1
/// --check found files to change (or --expand found errors), 2 a file could
/// not be read or written.
#[derive(Args, Debug)]
pub struct FmtArgs {
    /// Files or folders to format; `-` for standard input.
    #[arg(value_name = "PATH", required = true)]
    pub paths: Vec<PathBuf>,

    /// Change nothing; list the files that would change and exit 1 if any.
    #[arg(long)]
    pub check: bool,

    /// Change nothing; print a unified diff of what would change.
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

    /// Keep at most N errors per file; later ones are counted, not shown.
    #[arg(
        long,
        value_name = "N",
        default_value_t = Diagnostics::DEFAULT_CAP as u32,
        value_parser = clap::value_parser!(u32).range(1..)
    )]
    pub max_errors: u32,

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

/// Standard input as one in-memory file, for `--expand` of `-`.
struct StdinLoader<'a> {
    text: &'a str,
}

impl FileLoader for StdinLoader<'_> {
    fn load(&self, path: &Path) -> io::Result<Vec<u8>> {
        if path == Path::new("<stdin>") {
            Ok(self.text.as_bytes().to_vec())
        } else {
            FsLoader.load(path)
        }
    }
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
    if !args.expand {
        return Some(format_text(text, &FormatOptions::default()));
    }
    let loader = StdinLoader { text };
    let loaded = match load_scene_with(path, &loader, load) {
        Ok(l) => l,
        Err(e) => {
            diags.push(Diagnostic::new(
                codes::IO_ERROR,
                format!("cannot read `{}`: {}", path.display(), e.error),
            ));
            return None;
        }
    };
    let mut scene_diags = loaded.diagnostics;
    if scene_diags.has_errors() {
        let mut only_errors = Diagnostics::new();
        for d in scene_diags.into_vec() {
            if d.severity == Severity::Error {
                only_errors.push(d);
            }
        }
        let _ =
            io::stderr().write_all(render_human(&loaded.unit.map, &only_errors, human).as_bytes());
        diags.push(Diagnostic::new(
            codes::FMT_UNPARSABLE,
            format!(
                "`{}` has errors; --expand needs a scene that reads cleanly, the file is left as it is",
                path.display()
            ),
        ));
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
    let load = LoadOptions {
        preprocess: input.preprocess,
        max_errors: Some(args.max_errors as usize),
        ..LoadOptions::default()
    };
    let files = collect(&args.paths, &mut diags);
    let mut changed: Vec<String> = Vec::new();
    let mut failed = false;
    let mut scene_errors = false;
    let mut stdout = io::stdout().lock();
    for path in &files {
        let stdin = path.as_os_str() == "-";
        let text = if stdin {
            let mut s = String::new();
            match io::stdin().read_to_string(&mut s) {
                Ok(_) => s,
                Err(e) => {
                    diags.push(Diagnostic::new(
                        codes::IO_ERROR,
                        format!("cannot read standard input: {e}"),
                    ));
                    failed = true;
                    continue;
                }
            }
        } else {
            match std::fs::read(path) {
                Ok(bytes) => match String::from_utf8(bytes) {
                    Ok(s) => s,
                    Err(_) => {
                        diags.push(
                            Diagnostic::new(
                                codes::IO_ERROR,
                                format!("`{}` is not UTF-8 text; left as it is", path.display()),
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
            }
        };
        let name = if stdin {
            PathBuf::from("<stdin>")
        } else {
            path.clone()
        };
        let Some(out) = formatted(&name, &text, args, &load, &mut diags, &human) else {
            scene_errors = true;
            continue;
        };
        let shown = name.display().to_string();
        if out != text {
            changed.push(shown.clone());
        }
        if args.diff {
            if out != text {
                let _ = stdout.write_all(
                    rayshade::text_diff::unified_diff(
                        &format!("a/{shown}"),
                        &format!("b/{shown}"),
                        &text,
                        &out,
                    )
                    .as_bytes(),
                );
            }
        } else if args.check {
            if out != text {
                let _ = writeln!(stdout, "would reformat {shown}");
            }
        } else if stdin {
            let _ = stdout.write_all(out.as_bytes());
        } else if out != text {
            let file = OutputFile {
                path: path.clone(),
                bytes: out.into_bytes(),
            };
            if let Err(m) = write_atomically(&[file]) {
                diags.push(Diagnostic::new(codes::IO_ERROR, m));
                failed = true;
            }
        }
    }
    let _ = stdout.flush();
    let _ = io::stderr().write_all(render_human(&SourceMap::new(), &diags, &human).as_bytes());
    let only_stdin = args.paths.len() == 1 && args.paths[0].as_os_str() == "-";
    if !(args.diff || only_stdin || args.quiet) {
        let verb = if args.check {
            "would reformat"
        } else {
            "reformatted"
        };
        let _ = writeln!(
            io::stderr(),
            "{verb} {} of {} file{}",
            changed.len(),
            files.len(),
            if files.len() == 1 { "" } else { "s" }
        );
    }
    if failed {
        EXIT_FAILURE
    } else if scene_errors || (args.check && !changed.is_empty()) {
        EXIT_ERRORS
    } else {
        EXIT_OK
    }
}
