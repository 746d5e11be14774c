//! `rayshade check`: read scenes, report every problem.

use std::io::{self, Write};
use std::path::PathBuf;

use clap::{ArgMatches, Args};
use rayshade::diagnostic::render::{
    json_diagnostics, render_diagnostic, render_human, HumanOptions, JsonDiagnostic,
};
use rayshade::diagnostic::{codes, counted, Diagnostic, Diagnostics, Severity};
use rayshade::lint::output;
use rayshade::load::{load_scene, LoadOptions};
use rayshade::scene::dump::write_dump;
use rayshade::span::SourceMap;

use super::input::{read_stdin, scene_path, ErrorCapArgs, InputArgs};
use super::paths::{expand_paths, io_help, Input, Schedule};
use super::report::DiagnosticFormat as Format;
use super::report::{eprint_safe, DiagnosticRunArgs};
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

/// The command's name in `--watch` status lines.
const NAME: &str = "check";

/// Read scenes and report every problem: syntax, names, values, files.
///
/// Each FILE is read as its own unit (with everything it includes); each DIR
/// is searched recursively for `*.ray` files, in sorted order. A file that
/// another file of the run `#include`s is checked through its includer.
/// Exit status:
/// 0 when no scene has an error, 1 when one has, 2 for bad usage or a file
/// that cannot be read.
#[derive(Args, Debug)]
pub struct CheckArgs {
    #[command(flatten)]
    pub run: DiagnosticRunArgs,

    /// Print the scene model as JSON (docs/dump-format.md) to standard output
    /// instead of the diagnostics, which still go to standard error. With
    /// several paths or a folder: a JSON array with one dump per file.
    #[arg(long, conflicts_with = "format")]
    pub dump: bool,

    /// When to colour human output.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    #[command(flatten)]
    pub errors: ErrorCapArgs,

    /// Show only errors and warnings, and no summary line.
    #[arg(short, long)]
    pub quiet: bool,

    /// Run again on every change of a scene or of a file it includes,
    /// until Ctrl-C (one status line per run on standard error).
    #[arg(long, conflicts_with = "explain")]
    pub watch: bool,

    #[command(flatten)]
    pub input: InputArgs,
}

/// Writes diagnostics and dumps as the options ask, and counts.
struct Reporter {
    format: Format,
    dump: bool,
    /// Dumps go in a JSON array (several paths or a folder were given).
    dump_array: bool,
    human: HumanOptions,
    min_severity: Severity,
    stdout: io::BufWriter<io::Stdout>,
    /// Items already written into the JSON array on standard output.
    written: usize,
    /// Every diagnostic of the run, for the one SARIF log at the end.
    sarif: Vec<JsonDiagnostic>,
    files: usize,
    errors: usize,
    warnings: usize,
    /// Usage or I/O failure: exit 2.
    failed: bool,
    /// Standard output was closed (e.g. piped into `head`): stop quietly.
    stdout_closed: bool,
}

impl Reporter {
    fn json_array(&self) -> bool {
        self.format == Format::Json && !self.dump
    }

    /// Writes to standard output, noting a closed pipe or another failure.
    fn out(&mut self, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) {
        if self.stdout_closed {
            return;
        }
        if let Err(e) = write(&mut self.stdout) {
            self.stdout_closed = true;
            if e.kind() != io::ErrorKind::BrokenPipe {
                self.failed = true;
                let diag = Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot write to standard output: {e}"),
                )
                .with_help("check the disk space or the program reading the output");
                eprint_safe(&render_diagnostic(&SourceMap::new(), &diag, &self.human));
            }
        }
    }

    fn begin(&mut self) {
        if self.json_array() || (self.dump && self.dump_array) {
            self.out(|w| w.write_all(b"["));
        }
    }

    fn finish(&mut self) {
        if self.json_array() || (self.dump && self.dump_array) {
            let close: &[u8] = if self.written == 0 { b"]\n" } else { b"\n]\n" };
            self.out(|w| w.write_all(close));
        }
        if self.format == Format::Sarif && !self.dump {
            let log = output::sarif_log(&self.sarif, env!("CARGO_PKG_VERSION"));
            self.out(|w| {
                serde_json::to_writer_pretty(&mut *w, &log).map_err(io::Error::from)?;
                w.write_all(b"\n")
            });
        }
        self.out(|w| w.flush());
    }

    /// Counts and reports one unit's diagnostics (`map` may be empty for
    /// diagnostics about the command line or an unreadable path).
    fn report(&mut self, map: &SourceMap, diags: &Diagnostics, fallback_file: Option<&str>) {
        self.errors += diags.error_count();
        self.warnings += diags.warning_count();
        if self.format == Format::Human || self.dump {
            let text = render_human(map, diags, &self.human);
            eprint_safe(&text);
            return;
        }
        let mut list = json_diagnostics(map, diags, self.min_severity);
        if let Some(file) = fallback_file {
            for d in list.iter_mut().filter(|d| d.location.file.is_none()) {
                d.location.file = Some(file.to_string());
            }
        }
        match self.format {
            Format::Json => {
                for d in list {
                    self.json_item(&d);
                }
            }
            Format::Sarif => self.sarif.extend(list),
            Format::Github => {
                let lines = output::github_lines(&list);
                self.out(|w| w.write_all(lines.as_bytes()));
            }
            // Written above.
            Format::Human => {}
        }
    }

    fn json_item(&mut self, d: &JsonDiagnostic) {
        let sep: &[u8] = if self.written == 0 { b"\n" } else { b",\n" };
        self.written += 1;
        self.out(|w| {
            w.write_all(sep)?;
            // `io::Error::from` keeps the kind of a write error (a closed
            // pipe must stay `BrokenPipe`, which `out` passes over quietly);
            // `io::Error::other` turned it into "cannot write" and exit 2.
            serde_json::to_writer_pretty(&mut *w, d).map_err(io::Error::from)
        });
    }

    /// Writes the dump of one scene. It is serialized into memory first so
    /// that a model that cannot be serialized leaves no half-written JSON.
    fn dump(&mut self, scene: &rayshade::scene::Scene, name: &str) {
        let mut buffer = Vec::new();
        if let Err(e) = write_dump(scene, &mut buffer) {
            self.report_one(
                Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot write the scene model of `{name}` as JSON: {e}"),
                )
                .with_help("this is a bug in rayshade; please report it with the scene"),
                Some(name),
            );
            return;
        }
        if self.dump_array && buffer.last() == Some(&b'\n') {
            buffer.pop();
        }
        let sep: &[u8] = match (self.dump_array, self.written) {
            (false, _) => b"",
            (true, 0) => b"\n",
            (true, _) => b",\n",
        };
        self.written += 1;
        self.out(|w| {
            w.write_all(sep)?;
            w.write_all(&buffer)
        });
    }

    /// A diagnostic that belongs to no unit (command line, unreadable path).
    fn report_one(&mut self, diag: Diagnostic, file: Option<&str>) {
        if diag.severity == Severity::Error {
            self.failed = true;
        }
        let mut diags = Diagnostics::new();
        diags.push(diag);
        self.report(&SourceMap::new(), &diags, file);
    }

    fn summary(&self) {
        eprint_safe(&format!(
            "checked {}: {}, {}\n",
            counted(self.files, "file"),
            counted(self.errors, "error"),
            counted(self.warnings, "warning"),
        ));
    }
}

/// Runs `rayshade check`; returns the exit status.
pub fn run(args: &CheckArgs, matches: &ArgMatches) -> u8 {
    if args.watch {
        let preprocess = args.input.to_options(matches).preprocess;
        return super::watch::watch(NAME, &args.run.paths, &preprocess, || {
            run_once(args, matches)
        });
    }
    run_once(args, matches)
}

/// One run of the command (what `--watch` repeats).
fn run_once(args: &CheckArgs, matches: &ArgMatches) -> u8 {
    if let Some(status) = args.run.explain_page() {
        return status;
    }
    let input = args.input.to_options(matches);
    let min_severity = super::shown_severity(args.quiet);
    let color = args.run.format == Format::Human && args.color.for_stderr();
    let human = super::stderr_human(color, min_severity);
    let mut reporter = Reporter {
        format: args.run.format,
        dump: args.dump,
        dump_array: args.run.paths.len() > 1 || args.run.paths.iter().any(|p| p.is_dir()),
        human,
        min_severity,
        stdout: io::BufWriter::new(io::stdout()),
        written: 0,
        sarif: Vec::new(),
        files: 0,
        errors: 0,
        warnings: 0,
        failed: false,
        stdout_closed: false,
    };
    reporter.begin();

    let usage_error = input.has_errors();
    for diag in input.diagnostics {
        reporter.report_one(diag, None);
    }
    if usage_error {
        // Reading with a half-applied set of macros would only add noise.
        reporter.finish();
        return EXIT_FAILURE;
    }

    let mut options = LoadOptions {
        preprocess: input.preprocess,
        max_errors: args.errors.cap(),
        ..LoadOptions::default()
    };
    options.lower.item_parts = false;
    if let Err(diag) = read_stdin(args.run.paths.iter().map(PathBuf::as_path), &mut options) {
        reporter.report_one(*diag, None);
        reporter.finish();
        return EXIT_FAILURE;
    }
    let mut schedule = Schedule::new(
        expand_paths(&args.run.paths),
        &options.preprocess.include_dirs,
    );
    while let Some(input) = schedule.next() {
        let path = match input {
            Input::File(path) => scene_path(&path),
            Input::Failed(diag) => {
                reporter.report_one(diag, None);
                continue;
            }
        };
        reporter.files += 1;
        let name = path.display().to_string();
        match load_scene(&path, &options) {
            Ok(mut loaded) => {
                schedule.read(&loaded.unit.map);
                loaded.diagnostics.sort();
                if args.dump {
                    reporter.dump(&loaded.scene, &name);
                }
                reporter.report(&loaded.unit.map, &loaded.diagnostics, Some(&name));
            }
            Err(e) => {
                let diag = Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot read `{}`: {}", e.path.display(), e.error),
                )
                .with_help(io_help(&e.error));
                reporter.report_one(diag, Some(&name));
            }
        }
        if reporter.stdout_closed {
            break;
        }
    }
    // Files checked through their includers were checked.
    reporter.files += schedule.through_includer;
    reporter.finish();
    if args.run.format == Format::Human && !args.quiet {
        reporter.summary();
    }
    if reporter.failed {
        EXIT_FAILURE
    } else if reporter.errors > 0 {
        EXIT_ERRORS
    } else {
        EXIT_OK
    }
}
