//! `rayshade check`: read scenes, report every problem.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::{ArgMatches, Args};
use rayshade::diagnostic::render::{
    json_diagnostics, render_diagnostic, render_human, HumanOptions, JsonDiagnostic,
};
use rayshade::diagnostic::{codes, counted, Diagnostic, Diagnostics, Severity};
use rayshade::lint::output;
use rayshade::load::{load_scene, LoadOptions};
use rayshade::scene::dump::write_dump;
use rayshade::span::SourceMap;

use super::input::{read_stdin, scene_path, InputArgs};
use super::report::DiagnosticFormat as Format;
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
    /// Scene files, or folders to search for `*.ray` files; `-` reads a
    /// scene from standard input.
    #[arg(required_unless_present = "explain", value_name = "FILE_OR_DIR")]
    pub paths: Vec<PathBuf>,

    /// Print the page of a diagnostic code (RS012, or its name
    /// `missing-arguments`; lint rules too) and exit.
    #[arg(long, value_name = "CODE")]
    pub explain: Option<String>,

    /// How to write diagnostics: `human` to standard error; `json` (an
    /// array of objects, see docs/diagnostics.md), `sarif` (2.1.0) or
    /// `github` (workflow commands) to standard output.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,

    /// Print the scene model as JSON (docs/dump-format.md) to standard output
    /// instead of the diagnostics, which still go to standard error. With
    /// several paths or a folder: a JSON array with one dump per file.
    #[arg(long, conflicts_with = "format")]
    pub dump: bool,

    /// When to colour human output.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    /// Keep at most N errors per file; later ones are counted, not shown.
    /// Warnings and notes are all kept; counts and the exit status cover
    /// everything.
    #[arg(
        long,
        value_name = "N",
        default_value_t = Diagnostics::DEFAULT_CAP as u32,
        value_parser = clap::value_parser!(u32).range(1..)
    )]
    pub max_errors: u32,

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

/// One path to check, or why a command-line path gave none.
pub(super) enum Input {
    File(PathBuf),
    Failed(Diagnostic),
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

/// Writes to standard error, ignoring failure (nowhere left to report it).
pub(super) fn eprint_safe(text: &str) {
    let _ = io::stderr().lock().write_all(text.as_bytes());
}

/// Runs `rayshade check`; returns the exit status.
pub fn run(args: &CheckArgs, matches: &ArgMatches) -> u8 {
    if args.watch {
        let preprocess = args.input.to_options(matches).preprocess;
        return super::watch::watch(NAME, &args.paths, &preprocess, || run_once(args, matches));
    }
    run_once(args, matches)
}

/// One run of the command (what `--watch` repeats).
fn run_once(args: &CheckArgs, matches: &ArgMatches) -> u8 {
    if let Some(key) = &args.explain {
        return super::report::explain(key);
    }
    let input = args.input.to_options(matches);
    let min_severity = super::shown_severity(args.quiet);
    let color = args.format == Format::Human && args.color.for_stderr();
    let human = super::stderr_human(color, min_severity);
    let mut reporter = Reporter {
        format: args.format,
        dump: args.dump,
        dump_array: args.paths.len() > 1 || args.paths.iter().any(|p| p.is_dir()),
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
        max_errors: Some(args.max_errors as usize),
        ..LoadOptions::default()
    };
    if let Err(diag) = read_stdin(args.paths.iter().map(PathBuf::as_path), &mut options) {
        reporter.report_one(*diag, None);
        reporter.finish();
        return EXIT_FAILURE;
    }
    let mut schedule = Schedule::new(expand_paths(&args.paths), &options.preprocess.include_dirs);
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
    if args.format == Format::Human && !args.quiet {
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

/// What to do about an I/O error.
pub(super) fn io_help(e: &io::Error) -> &'static str {
    match e.kind() {
        io::ErrorKind::NotFound => "check the path; it is relative to the current directory",
        io::ErrorKind::PermissionDenied => "check the file's permissions",
        _ => "check that the path names a readable file",
    }
}

/// The files of a run in the order they are read. A file that another
/// file of the run `#include`s (the examples' `*.def.ray`, which only
/// define objects) is checked through its includer, whose diagnostics
/// cover it: it is put after the others, and left out if a unit read
/// before it included it. Which files are included is first guessed from
/// the `#include` lines (so that an includer sorted after its include file
/// still comes first), then taken from what the units really included.
pub(super) struct Schedule {
    queue: std::collections::VecDeque<Input>,
    /// Files some other file of the run names in an `#include` line, with
    /// their canonical paths.
    deferred: std::collections::VecDeque<(PathBuf, PathBuf)>,
    /// Canonical paths of the files the units read so far included.
    included: std::collections::HashSet<PathBuf>,
    /// Files of the run left out because a unit included them.
    pub(super) through_includer: usize,
}

impl Schedule {
    pub(super) fn new(inputs: Vec<Input>, include_dirs: &[PathBuf]) -> Schedule {
        let canonical = |p: &Path| std::fs::canonicalize(p).ok();
        // Each file's canonical path, looked up once.
        let inputs: Vec<(Input, Option<PathBuf>)> = inputs
            .into_iter()
            .map(|i| {
                let c = match &i {
                    Input::File(p) => canonical(p),
                    Input::Failed(_) => None,
                };
                (i, c)
            })
            .collect();
        let files: std::collections::HashSet<&PathBuf> =
            inputs.iter().filter_map(|(_, c)| c.as_ref()).collect();
        let mut named: std::collections::HashSet<PathBuf> = std::collections::HashSet::new();
        if files.len() > 1 {
            for (input, own) in &inputs {
                let Input::File(p) = input else { continue };
                let Ok(bytes) = std::fs::read(p) else {
                    continue;
                };
                let dir = p.parent().unwrap_or(Path::new(""));
                for name in include_names(&bytes) {
                    let name = Path::new(&name);
                    let found = std::iter::once(dir.join(name))
                        .chain(include_dirs.iter().map(|d| d.join(name)))
                        .filter_map(|c| canonical(&c))
                        .find(|c| files.contains(c));
                    if let Some(c) = found.filter(|c| Some(c) != own.as_ref()) {
                        named.insert(c);
                    }
                }
            }
        }
        let mut queue = std::collections::VecDeque::new();
        let mut deferred = std::collections::VecDeque::new();
        for (input, c) in inputs {
            match input {
                Input::File(p) => match c.filter(|c| named.contains(c)) {
                    Some(c) => deferred.push_back((p, c)),
                    None => queue.push_back(Input::File(p)),
                },
                other => queue.push_back(other),
            }
        }
        Schedule {
            queue,
            deferred,
            included: std::collections::HashSet::new(),
            through_includer: 0,
        }
    }

    /// The next file to read, or a path that gave none.
    pub(super) fn next(&mut self) -> Option<Input> {
        if let Some(i) = self.queue.pop_front() {
            return Some(i);
        }
        while let Some((p, c)) = self.deferred.pop_front() {
            if self.included.contains(&c) {
                self.through_includer += 1;
            } else {
                return Some(Input::File(p));
            }
        }
        None
    }

    /// Notes the files a unit that was read includes.
    pub(super) fn read(&mut self, map: &SourceMap) {
        for f in map.files.iter().skip(1) {
            if let Ok(c) = std::fs::canonicalize(&f.path) {
                self.included.insert(c);
            }
        }
    }
}

/// The file names of a text's `#include "…"` and `#include <…>` lines.
fn include_names(text: &[u8]) -> Vec<String> {
    let is_blank = |b: &u8| matches!(b, b' ' | b'\t');
    let skip_blanks = |s: &'_ [u8]| -> usize { s.iter().take_while(|b| is_blank(b)).count() };
    let mut out = Vec::new();
    for hash in memchr::memchr_iter(b'#', text) {
        let line_start = memchr::memrchr(b'\n', &text[..hash]).map_or(0, |k| k + 1);
        if !text[line_start..hash].iter().all(is_blank) {
            continue;
        }
        let rest = &text[hash + 1..];
        let Some(rest) = rest[skip_blanks(rest)..].strip_prefix(b"include") else {
            continue;
        };
        let rest = &rest[skip_blanks(rest)..];
        let close = match rest.first() {
            Some(b'"') => b'"',
            Some(b'<') => b'>',
            _ => continue,
        };
        let name = &rest[1..];
        if let Some(end) = name.iter().position(|&b| b == close || b == b'\n') {
            if name[end] == close {
                out.push(String::from_utf8_lossy(&name[..end]).into_owned());
            }
        }
    }
    out
}

/// The files to check, in command-line order; folders expand to their
/// `*.ray` files, recursively, sorted by path.
pub(super) fn expand_paths(paths: &[PathBuf]) -> Vec<Input> {
    let mut inputs = Vec::new();
    for path in paths {
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => {
                let mut found = Vec::new();
                let mut failures = Vec::new();
                collect_ray_files(path, &mut found, &mut failures, 0);
                found.sort();
                if found.is_empty() && failures.is_empty() {
                    inputs.push(Input::Failed(
                        Diagnostic::new(
                            codes::IO_ERROR,
                            format!("no `.ray` files in folder `{}`", path.display()),
                        )
                        .with_severity(Severity::Warning)
                        .with_help("name the scene files, or a folder that holds some"),
                    ));
                }
                inputs.extend(found.into_iter().map(Input::File));
                inputs.extend(failures.into_iter().map(Input::Failed));
            }
            // A file, or a path that cannot be read: `load_scene` says why
            // (RS090), and it counts as a file checked.
            _ => inputs.push(Input::File(path.clone())),
        }
    }
    inputs
}

/// Collects `*.ray` files under `dir`. Symbolic links to folders are not
/// followed (no cycles); links to files are.
fn collect_ray_files(
    dir: &Path,
    found: &mut Vec<PathBuf>,
    failures: &mut Vec<Diagnostic>,
    depth: usize,
) {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            failures.push(
                Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot read folder `{}`: {e}", dir.display()),
                )
                .with_help(io_help(&e)),
            );
            return;
        }
    };
    for entry in entries {
        let entry = match entry {
            Ok(e) => e,
            Err(e) => {
                failures.push(Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot read folder `{}`: {e}", dir.display()),
                ));
                continue;
            }
        };
        let path = entry.path();
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        if kind.is_dir() {
            // Deep enough for any real tree, and a guard against odd mounts.
            if depth < 64 {
                collect_ray_files(&path, found, failures, depth + 1);
            }
        } else if path.extension().is_some_and(|e| e == "ray") && (kind.is_file() || path.is_file())
        {
            found.push(path);
        }
    }
}
