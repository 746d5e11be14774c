//! `rayshade lint`: find what makes scenes render wrong, with fixes.
//!
//! Files and folders are expanded as `check` does them; each file is read
//! as its own unit, linted with the settings of the nearest `rayshade.toml`
//! (overridden by the command line), and its diagnostics are written in the
//! chosen format. With `--fix`/`--unsafe-fixes` the fixes are applied in
//! memory, the file is linted again, and so on until nothing is left to
//! fix; the files are written at the end (`--diff` prints the changes
//! instead). Exit status: 0 clean, 1 findings at or above `--fail-on` (or
//! more warnings than `--max-warnings`), 2 bad usage or a file that cannot
//! be read or written.

use std::collections::{BTreeMap, HashMap};
use std::io::{self, IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::{ArgMatches, Args};
use rayshade::diagnostic::render::{
    json_diagnostics, render_diagnostic, render_human, HumanOptions, JsonDiagnostic,
};
use rayshade::diagnostic::{codes, counted, Diagnostic, Diagnostics, Severity};
use rayshade::lint::config::{self, LintSettings, Overrides};
use rayshade::lint::{fix, lint_loaded, output};
use rayshade::load::{load_scene_with, LoadOptions, STDIN_PATH};
use rayshade::safe_write::{self, Protection};
use rayshade::span::SourceMap;
use rayshade::syntax::preprocess::FileLoader;

use super::input::{is_stdin, read_stdin, scene_path, ErrorCapArgs, InputArgs};
use super::paths::{expand_paths, io_help, Input, Schedule};
use super::report::{eprint_safe, DiagnosticRunArgs};
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

// Output format of `lint`: the same as `check`'s.
use super::report::DiagnosticFormat as LintFormat;

/// The command's name in `--watch` status lines.
const NAME: &str = "lint";

/// Find what makes scenes render wrong: CSG, coincident surfaces,
/// reversed normals, degenerate geometry, names, options (with fixes).
///
/// Reports the front end's diagnostics (RS0xx) and the lint rules'
/// (RS1xx CSG, RS2xx geometry, RS3xx names and structure, RS4xx view and
/// options, RS5xx files and text; `docs/rules/`). Settings come from the
/// nearest `rayshade.toml` (a `[lint]` table) and the options below. Exit
/// status: 0 when nothing at or above --fail-on was found, 1 when
/// something was, 2 for bad usage or a file that cannot be read or
/// written.
#[derive(Args, Debug)]
pub struct LintArgs {
    #[command(flatten)]
    pub run: DiagnosticRunArgs,

    /// Codes, code prefixes (RS1) or rule names to report, instead of all.
    #[arg(long, value_delimiter = ',', value_name = "CODES")]
    pub select: Option<Vec<String>>,

    /// Codes to report in addition to the selection.
    #[arg(long, value_delimiter = ',', value_name = "CODES")]
    pub extend_select: Vec<String>,

    /// Codes not to report (front-end errors are always reported).
    #[arg(long, value_delimiter = ',', value_name = "CODES")]
    pub ignore: Vec<String>,

    /// Change a code's severity, e.g. `--severity RS101=error`. Repeatable.
    #[arg(long, value_name = "CODE=LEVEL")]
    pub severity: Vec<String>,

    /// Also run rules in preview.
    #[arg(long)]
    pub preview: bool,

    /// Also check every CSG object with the Manifold kernel (RS105-RS107):
    /// each operand's status, genus and signed volume, slivers in the
    /// result. Slower: the operands are tessellated.
    #[arg(long)]
    pub deep: bool,

    /// Lowest severity that makes the exit status 1: error, warning
    /// (the default), info, hint, or never.
    #[arg(long, value_name = "LEVEL")]
    pub fail_on: Option<String>,

    /// Exit with status 1 when there are more than N warnings.
    #[arg(long, value_name = "N")]
    pub max_warnings: Option<usize>,

    /// Apply safe fixes (they keep the image as it is meant).
    #[arg(long)]
    pub fix: bool,

    /// Apply unsafe fixes too (they change the image); implies --fix.
    #[arg(long)]
    pub unsafe_fixes: bool,

    /// Print the fixes as a unified diff instead of writing them.
    #[arg(long)]
    pub diff: bool,

    /// Use this configuration file instead of looking for rayshade.toml.
    #[arg(long, value_name = "FILE", conflicts_with = "isolated")]
    pub config: Option<PathBuf>,

    /// Ignore every rayshade.toml.
    #[arg(long)]
    pub isolated: bool,

    /// When to colour human output.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    #[command(flatten)]
    pub errors: ErrorCapArgs,

    /// Show only errors and warnings, and no summary line.
    #[arg(short, long)]
    pub quiet: bool,

    /// Report progress on standard error (automatic for more than 20
    /// files when standard error is a terminal).
    #[arg(long)]
    pub progress: bool,

    /// Run again on every change of a scene or of a file it includes,
    /// until Ctrl-C (one status line per run on standard error).
    #[arg(long, conflicts_with = "explain")]
    pub watch: bool,

    #[command(flatten)]
    pub input: InputArgs,
}

/// Reads files from memory when a fix changed them, else from disk (or,
/// for `<stdin>`, from what standard input held).
struct Overlay<'a> {
    files: HashMap<PathBuf, String>,
    stdin: Option<&'a [u8]>,
}

impl FileLoader for Overlay<'_> {
    fn load(&self, path: &Path) -> io::Result<Vec<u8>> {
        match (self.files.get(path), self.stdin) {
            (Some(t), _) => Ok(t.as_bytes().to_vec()),
            (None, Some(stdin)) if path == Path::new(STDIN_PATH) => Ok(stdin.to_vec()),
            (None, _) => std::fs::read(path),
        }
    }
}

/// One file's lint-and-fix loop ([`fix::until_converged`]): it lints
/// through the overlay, and edits only text that is on disk byte for byte
/// (not re-decoded from Latin-1), keeping the original for the diff or the
/// write after the loop.
struct FileFixer<'a, 's> {
    path: &'a Path,
    overlay: Overlay<'s>,
    options: &'a LoadOptions,
    settings: &'a LintSettings,
    schedule: &'a mut Schedule,
    originals: BTreeMap<PathBuf, String>,
    /// Fixes applied.
    fixed: usize,
    /// Why the file could not be read, to report after the loop.
    unreadable: Option<Diagnostic>,
}

impl fix::FixTarget for FileFixer<'_, '_> {
    fn lint(&mut self) -> Option<rayshade::lint::LintResult> {
        match load_scene_with(self.path, &self.overlay, self.options) {
            Ok(loaded) => {
                self.schedule.read(&loaded.unit.map);
                Some(lint_loaded(loaded, self.settings))
            }
            Err(e) => {
                self.unreadable = Some(
                    Diagnostic::new(
                        codes::IO_ERROR,
                        format!("cannot read `{}`: {}", e.path.display(), e.error),
                    )
                    .with_help(io_help(&e.error)),
                );
                None
            }
        }
    }

    fn edit(&mut self, path: &Path, current: &str, new: String, fixes: usize) -> bool {
        if !self.overlay.files.contains_key(path) {
            match self.overlay.load(path) {
                Ok(bytes) if bytes == current.as_bytes() => {}
                _ => return false,
            }
            self.originals
                .insert(path.to_path_buf(), current.to_string());
        }
        self.fixed += fixes;
        self.overlay.files.insert(path.to_path_buf(), new);
        true
    }
}

/// Counts over the run.
#[derive(Default)]
struct Totals {
    files: usize,
    by_severity: [usize; 4],
    fixed: usize,
    fixable_safe: usize,
    fixable_unsafe: usize,
    fails: bool,
    failed: bool,
}

fn sev_index(s: Severity) -> usize {
    match s {
        Severity::Error => 0,
        Severity::Warning => 1,
        Severity::Info => 2,
        Severity::Hint => 3,
    }
}

/// Runs `rayshade lint`; returns the exit status.
pub fn run(args: &LintArgs, matches: &ArgMatches) -> u8 {
    if args.watch {
        let preprocess = args.input.to_options(matches).preprocess;
        return super::watch::watch(NAME, &args.run.paths, &preprocess, || {
            run_once(args, matches)
        });
    }
    run_once(args, matches)
}

/// One run of the command (what `--watch` repeats): the settings of every
/// file, then each file linted (and fixed), then what goes to standard
/// output at the end.
fn run_once(args: &LintArgs, matches: &ArgMatches) -> u8 {
    if let Some(status) = args.run.explain_page() {
        return status;
    }
    let input = args.input.to_options(matches);
    let min_severity = super::shown_severity(args.quiet);
    let human = super::stderr_human(
        args.run.format == LintFormat::Human && args.color.for_stderr(),
        min_severity,
    );
    let usage = input.has_errors();
    for d in &input.diagnostics {
        eprint_safe(&render_diagnostic(&SourceMap::new(), d, &human));
    }
    if usage {
        return EXIT_FAILURE;
    }
    let inputs = expand_paths(&args.run.paths);
    let settings = match RunSettings::load(args, &inputs, input.preprocess.enabled, &human) {
        Ok(s) => s,
        Err(status) => return status,
    };
    let mut options = LoadOptions {
        preprocess: input.preprocess,
        max_errors: args.errors.cap(),
        ..LoadOptions::default()
    };
    let level = fix_level(args);
    // `-`: the fixed scene goes to standard output, which the output
    // formats other than `human` already use.
    let fixes_to_stdout =
        level.is_some() && !args.diff && args.run.paths.iter().any(|p| is_stdin(p));
    if fixes_to_stdout && args.run.format != LintFormat::Human {
        eprint_safe(
            "error: `--fix` on standard input writes the fixed scene to standard output; \
             use `--format human` (diagnostics on standard error) or `--diff`\n",
        );
        return EXIT_FAILURE;
    }
    if let Err(d) = read_stdin(args.run.paths.iter().map(PathBuf::as_path), &mut options) {
        eprint_safe(&render_diagnostic(&SourceMap::new(), &d, &human));
        return EXIT_FAILURE;
    }
    // Served by the overlay, below the fixes' text (see `Overlay`).
    let stdin = options.stdin.take();
    let mut run = LintRun {
        args,
        options: &options,
        level,
        stdin: stdin.as_deref(),
        min_severity,
        sink: Sink {
            format: args.run.format,
            human: &human,
            json: Vec::new(),
            stdout: io::BufWriter::new(io::stdout()),
        },
        totals: Totals::default(),
        diffs: String::new(),
        fixed_stdin: None,
    };
    let total = inputs.len();
    let mut schedule = Schedule::new(inputs, &options.preprocess.include_dirs);
    let progress = Progress::new(args.progress, total);
    let mut n = 0;
    while let Some(item) = schedule.next() {
        n += 1;
        let path = match item {
            Input::File(p) => scene_path(&p),
            Input::Failed(d) => {
                run.sink.report_one(&mut run.totals, d, None);
                continue;
            }
        };
        progress.file(n, &path);
        run.totals.files += 1;
        // Every file's settings were made by `RunSettings::load`.
        if let Some(file_settings) = settings.of(&path) {
            run.lint_file(&path, file_settings, &mut schedule);
        }
    }
    // Files linted through their includers were linted.
    run.totals.files += schedule.through_includer;
    progress.end();
    run.finish(fixes_to_stdout, &settings)
}

/// The fix level that `--fix`, `--unsafe-fixes` and `--diff` ask for.
fn fix_level(args: &LintArgs) -> Option<fix::Level> {
    if args.unsafe_fixes {
        Some(fix::Level::Unsafe)
    } else if args.fix || args.diff {
        Some(fix::Level::Safe)
    } else {
        None
    }
}

/// The lint settings of every file of a run, by the configuration file
/// that governs it (`None`: no `rayshade.toml`, or `--isolated`).
struct RunSettings {
    isolated: bool,
    config: Option<PathBuf>,
    by_config: HashMap<Option<PathBuf>, LintSettings>,
}

impl RunSettings {
    /// Makes the settings of every file before any is linted: a
    /// configuration that cannot be used is a usage error of the run
    /// (exit 2, nothing linted), reported once however many files it
    /// governs.
    fn load(
        args: &LintArgs,
        inputs: &[Input],
        preprocess_enabled: bool,
        human: &HumanOptions,
    ) -> Result<RunSettings, u8> {
        let overrides = Overrides {
            select: args.select.clone(),
            extend_select: args.extend_select.clone(),
            ignore: args.ignore.clone(),
            preview: args.preview,
            fail_on: args.fail_on.clone(),
            max_warnings: args.max_warnings,
            severity: args.severity.clone(),
            isolated: args.isolated,
            config: args.config.clone(),
            deep: args.deep,
        };
        // Command-line mistakes are usage errors even before any file.
        if let Err(errors) = config::build_settings(None, &overrides) {
            for e in errors {
                eprint_safe(&format!("error: {e}\n"));
            }
            return Err(EXIT_FAILURE);
        }
        let mut settings = RunSettings {
            isolated: args.isolated,
            config: args.config.clone(),
            by_config: HashMap::new(),
        };
        let mut bad_configs: Vec<PathBuf> = Vec::new();
        let wanted = inputs.iter().filter_map(|i| match i {
            Input::File(p) => Some(settings.config_of(p)),
            Input::Failed(_) => None,
        });
        let wanted: Vec<Option<PathBuf>> = wanted.chain(args.config.clone().map(Some)).collect();
        for file in wanted {
            if settings.by_config.contains_key(&file)
                || file.as_ref().is_some_and(|f| bad_configs.contains(f))
            {
                continue;
            }
            match config::settings_from(file.as_deref(), &overrides, preprocess_enabled) {
                Ok(s) => {
                    settings.by_config.insert(file, s);
                }
                Err(bad) => {
                    let (map, diags) = *bad;
                    eprint_safe(&render_human(&map, &diags, human));
                    bad_configs.extend(file);
                }
            }
        }
        if bad_configs.is_empty() {
            Ok(settings)
        } else {
            Err(EXIT_FAILURE)
        }
    }

    /// The configuration file that governs `path`.
    fn config_of(&self, path: &Path) -> Option<PathBuf> {
        if self.isolated {
            None
        } else if let Some(c) = &self.config {
            Some(c.clone())
        } else {
            config::find_config(path)
        }
    }

    fn of(&self, path: &Path) -> Option<&LintSettings> {
        self.by_config.get(&self.config_of(path))
    }

    /// `--max-warnings`, or the first configuration's `max-warnings`.
    fn max_warnings(&self, args: &LintArgs) -> Option<usize> {
        args.max_warnings
            .or_else(|| self.by_config.values().find_map(|s| s.max_warnings))
    }
}

/// The `--progress` lines, or the progress line of a long run on a
/// terminal.
struct Progress {
    /// `--progress`: one line per file.
    lines: bool,
    /// A line rewritten in place (more than 20 files, standard error a
    /// terminal).
    shown: bool,
    total: usize,
}

impl Progress {
    fn new(lines: bool, total: usize) -> Progress {
        Progress {
            lines,
            shown: lines || (total > 20 && io::stderr().is_terminal()),
            total,
        }
    }

    /// Notes that the `n`th file (from 1) is being linted.
    fn file(&self, n: usize, path: &Path) {
        let total = self.total;
        if self.shown && (self.lines || (n - 1) % (total / 50).max(1) == 0) {
            if self.lines {
                eprint_safe(&format!("lint: [{n}/{total}] {}\n", path.display()));
            } else {
                eprint_safe(&format!("\r\x1b[Klinting [{n}/{total}] {}", path.display()));
            }
        }
    }

    /// Clears the line rewritten in place.
    fn end(&self) {
        if self.shown && !self.lines {
            eprint_safe("\r\x1b[K");
        }
    }
}

/// What one run gathers as it lints file after file.
struct LintRun<'a> {
    args: &'a LintArgs,
    options: &'a LoadOptions,
    level: Option<fix::Level>,
    /// What standard input held, for `-`.
    stdin: Option<&'a [u8]>,
    min_severity: Severity,
    sink: Sink<'a>,
    totals: Totals,
    /// The `--diff` output.
    diffs: String,
    /// The fixed scene of `-`, for standard output.
    fixed_stdin: Option<String>,
}

impl LintRun<'_> {
    /// Lints one file (fixing it until the fixes converge, with a fix
    /// level), writes or shows its fixes, and reports its findings.
    fn lint_file(&mut self, path: &Path, settings: &LintSettings, schedule: &mut Schedule) {
        let name = path.display().to_string();
        let mut fixer = FileFixer {
            path,
            overlay: Overlay {
                files: HashMap::new(),
                stdin: self.stdin,
            },
            options: self.options,
            settings,
            schedule,
            originals: BTreeMap::new(),
            fixed: 0,
            unreadable: None,
        };
        let result = match self.level {
            None => fix::FixTarget::lint(&mut fixer),
            Some(level) => fix::until_converged(level, &mut fixer).map(|end| {
                if !end.converged {
                    eprint_safe(&format!(
                        "warning: the fixes for `{name}` did not converge after {} passes; the \
                         last pass is not applied\n",
                        fix::MAX_PASSES
                    ));
                }
                end.result
            }),
        };
        let FileFixer {
            overlay,
            originals,
            fixed,
            unreadable,
            ..
        } = fixer;
        self.totals.fixed += fixed;
        if let Some(d) = unreadable {
            self.sink.report_one(&mut self.totals, d, Some(&name));
        }
        let Some(result) = result else { return };
        self.apply_fixes(&overlay, &originals, &name);
        for d in result.diagnostics.iter() {
            if let Some(f) = &d.fix {
                match f.applicability {
                    rayshade::diagnostic::Applicability::Safe => self.totals.fixable_safe += 1,
                    rayshade::diagnostic::Applicability::Unsafe => self.totals.fixable_unsafe += 1,
                    _ => {}
                }
            }
        }
        count(&mut self.totals, &result.diagnostics, settings);
        self.sink.emit(
            &result.unit.map,
            &result.diagnostics,
            Some(&name),
            self.min_severity,
        );
    }

    /// Writes or shows what the fixes of one file changed (`originals`:
    /// the files they edited, as they were).
    fn apply_fixes(
        &mut self,
        overlay: &Overlay,
        originals: &BTreeMap<PathBuf, String>,
        name: &str,
    ) {
        for (p, old) in originals {
            let Some(new) = overlay.files.get(p) else {
                continue;
            };
            if self.args.diff {
                self.diffs
                    .push_str(&fix::unified_diff(&p.display().to_string(), old, new));
            } else if p == Path::new(STDIN_PATH) {
                self.fixed_stdin = Some(new.clone());
            } else if let Err(e) = safe_write::write(p, new.as_bytes(), &Protection::default()) {
                let d = e.to_diagnostic();
                self.sink.report_one(&mut self.totals, d, Some(name));
            }
        }
    }

    /// Writes what goes to standard output at the end (the JSON or SARIF
    /// log, the diffs, the fixed scene of `-`) and the summary; returns
    /// the exit status.
    fn finish(self, fixes_to_stdout: bool, settings: &RunSettings) -> u8 {
        let LintRun {
            args,
            level,
            stdin,
            sink,
            totals,
            diffs,
            fixed_stdin,
            ..
        } = self;
        let Sink {
            json, mut stdout, ..
        } = sink;
        let io_fail = |r: io::Result<()>| r.is_err();
        let mut closed = false;
        match args.run.format {
            LintFormat::Json => {
                closed |= io_fail(
                    serde_json::to_writer_pretty(&mut stdout, &json).map_err(io::Error::other),
                );
                closed |= io_fail(stdout.write_all(b"\n"));
            }
            LintFormat::Sarif => {
                let log = output::sarif_log(&json, env!("CARGO_PKG_VERSION"));
                closed |= io_fail(
                    serde_json::to_writer_pretty(&mut stdout, &log).map_err(io::Error::other),
                );
                closed |= io_fail(stdout.write_all(b"\n"));
            }
            LintFormat::Github => {
                closed |= io_fail(stdout.write_all(output::github_lines(&json).as_bytes()));
            }
            LintFormat::Human => {}
        }
        if !diffs.is_empty() {
            closed |= io_fail(stdout.write_all(diffs.as_bytes()));
        }
        if fixes_to_stdout {
            // As `ruff check --fix -`: the scene, fixed or as it was.
            let text = fixed_stdin.as_ref().map(String::as_bytes);
            closed |= io_fail(stdout.write_all(text.or(stdin).unwrap_or_default()));
        }
        let _ = closed | io_fail(stdout.flush());
        if args.run.format == LintFormat::Human && !args.quiet {
            summary(&totals, level, args.diff);
        }
        let max_warnings_hit = settings
            .max_warnings(args)
            .is_some_and(|m| totals.by_severity[1] > m);
        if totals.failed {
            EXIT_FAILURE
        } else if totals.fails || max_warnings_hit || (args.diff && !diffs.is_empty()) {
            EXIT_ERRORS
        } else {
            EXIT_OK
        }
    }
}

/// Adds a file's findings to the totals: every one reported, kept or only
/// counted, so that neither the summary nor the exit status depends on
/// what was kept.
fn count(totals: &mut Totals, diags: &Diagnostics, settings: &LintSettings) {
    for severity in [
        Severity::Error,
        Severity::Warning,
        Severity::Info,
        Severity::Hint,
    ] {
        let n = diags.count(severity);
        totals.by_severity[sev_index(severity)] += n;
        if n > 0 && settings.fails(severity) {
            totals.fails = true;
        }
    }
}

/// Where the diagnostics of the run go, in the chosen format: human to
/// standard error, GitHub lines to standard output as they come, JSON and
/// SARIF gathered for the end.
struct Sink<'a> {
    format: LintFormat,
    human: &'a HumanOptions,
    json: Vec<JsonDiagnostic>,
    stdout: io::BufWriter<io::Stdout>,
}

impl Sink<'_> {
    fn emit(
        &mut self,
        map: &SourceMap,
        diags: &Diagnostics,
        fallback: Option<&str>,
        min_severity: Severity,
    ) {
        match self.format {
            LintFormat::Human => eprint_safe(&render_human(map, diags, self.human)),
            LintFormat::Github => {
                let list = fill_file(json_diagnostics(map, diags, min_severity), fallback);
                let _ = self
                    .stdout
                    .write_all(output::github_lines(&list).as_bytes());
            }
            LintFormat::Json | LintFormat::Sarif => {
                self.json.extend(fill_file(
                    json_diagnostics(map, diags, min_severity),
                    fallback,
                ));
            }
        }
    }

    /// A diagnostic about a path or the command line.
    fn report_one(&mut self, totals: &mut Totals, d: Diagnostic, file: Option<&str>) {
        if d.severity == Severity::Error {
            totals.failed = true;
        }
        totals.by_severity[sev_index(d.severity)] += 1;
        let mut diags = Diagnostics::new();
        diags.push(d);
        self.emit(&SourceMap::new(), &diags, file, Severity::Hint);
    }
}

fn fill_file(mut list: Vec<JsonDiagnostic>, file: Option<&str>) -> Vec<JsonDiagnostic> {
    if let Some(f) = file {
        for d in list.iter_mut().filter(|d| d.location.file.is_none()) {
            d.location.file = Some(f.to_string());
        }
    }
    list
}

fn summary(t: &Totals, level: Option<fix::Level>, diff: bool) {
    let [e, w, i, h] = t.by_severity;
    let mut line = format!(
        "linted {}: {}, {}, {}",
        counted(t.files, "file"),
        counted(e, "error"),
        counted(w, "warning"),
        counted(i + h, "note"),
    );
    if t.fixed > 0 {
        line.push_str(&format!(
            "; {} {}",
            counted(t.fixed, "fix"),
            if diff { "shown" } else { "applied" }
        ));
    }
    let safe_hint = level.is_none() && t.fixable_safe > 0;
    if safe_hint {
        line.push_str(&format!(
            "; {} with --fix",
            counted(t.fixable_safe, "fixable finding")
        ));
    }
    if level != Some(fix::Level::Unsafe) && t.fixable_unsafe > 0 {
        line.push_str(&format!("; {} more with --unsafe-fixes", t.fixable_unsafe));
    }
    line.push('\n');
    eprint_safe(&line);
}
