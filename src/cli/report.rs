//! Output formats shared by the subcommands: the diagnostics formats of
//! `check` and `lint` (human, JSON, SARIF, GitHub; the machine ones in
//! `lint/output.rs`), the `--format json` report of `convert`, `render` and
//! `verify` (docs/diagnostics.md, "Output"), and `--explain`.

use std::io::{self, Write};
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use rayshade::diagnostic::render::{json_diagnostics, render_human, HumanOptions, JsonDiagnostic};
use rayshade::diagnostic::{Code, Diagnostic, Diagnostics, Severity};
use rayshade::lint::output;
use rayshade::span::SourceMap;
use serde::Serialize;

use super::{EXIT_FAILURE, EXIT_OK};

/// How `check` and `lint` write diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DiagnosticFormat {
    /// Rendered reports on standard error, with a summary line.
    Human,
    /// One JSON array of diagnostic objects on standard output.
    Json,
    /// One SARIF 2.1.0 log on standard output.
    Sarif,
    /// GitHub Actions workflow commands on standard output.
    Github,
}

/// How `convert`, `render` and `verify` write their diagnostics and
/// summary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SummaryFormat {
    /// Rendered reports and a summary line on standard error.
    Human,
    /// One JSON object on standard output: the command, its exit status,
    /// the diagnostics (the objects of `check --format json`) and a
    /// summary (docs/diagnostics.md, "Output").
    Json,
}

/// The one JSON object `convert`, `render` and `verify` write with
/// `--format json`. Field order is stable.
#[derive(Serialize)]
pub struct JsonReport<'a, S: Serialize> {
    pub command: &'static str,
    pub exit_code: u8,
    pub diagnostics: &'a [JsonDiagnostic],
    /// What was done (files written, figures), or `null` when nothing was.
    pub summary: Option<S>,
}

/// Collects the diagnostics of a run for the JSON report.
#[derive(Default)]
pub struct JsonCollector {
    pub diagnostics: Vec<JsonDiagnostic>,
}

impl JsonCollector {
    /// Adds one unit's diagnostics (those at or above `min_severity`);
    /// `file` names diagnostics without a place.
    pub fn add(
        &mut self,
        map: &SourceMap,
        diags: &Diagnostics,
        min_severity: Severity,
        file: Option<&str>,
    ) {
        let mut list = json_diagnostics(map, diags, min_severity);
        if let Some(f) = file {
            for d in list.iter_mut().filter(|d| d.location.file.is_none()) {
                d.location.file = Some(f.to_string());
            }
        }
        self.diagnostics.extend(list);
    }

    /// Writes the report to standard output and returns `exit_code`, or
    /// [`EXIT_FAILURE`] when standard output cannot be written (other than
    /// a closed pipe, which is the reader's choice).
    pub fn finish<S: Serialize>(
        &self,
        command: &'static str,
        exit_code: u8,
        summary: Option<S>,
    ) -> u8 {
        let report = JsonReport {
            command,
            exit_code,
            diagnostics: &self.diagnostics,
            summary,
        };
        let mut out = io::stdout().lock();
        let written = serde_json::to_writer_pretty(&mut out, &report)
            .map_err(io::Error::from)
            .and_then(|()| out.write_all(b"\n"))
            .and_then(|()| out.flush());
        match written {
            Err(e) if e.kind() != io::ErrorKind::BrokenPipe => {
                eprint_safe(&format!("error: cannot write to standard output: {e}\n"));
                EXIT_FAILURE
            }
            _ => exit_code,
        }
    }
}

/// Where `convert`, `render` and `verify` send their diagnostics, errors
/// and summary: rendered on standard error, or collected into the one
/// JSON report of `--format json`.
pub struct RunOutput {
    command: &'static str,
    human: HumanOptions,
    /// `Some` with `--format json`.
    json: Option<JsonCollector>,
}

impl RunOutput {
    pub fn new(command: &'static str, format: SummaryFormat, human: HumanOptions) -> RunOutput {
        RunOutput {
            command,
            human,
            json: (format == SummaryFormat::Json).then(JsonCollector::default),
        }
    }

    /// Whether the summary goes into the JSON report (not on standard
    /// error or output as text).
    pub fn is_json(&self) -> bool {
        self.json.is_some()
    }

    /// Reports one unit's diagnostics; `file` names those without a place.
    pub fn diagnostics(&mut self, map: &SourceMap, diags: &Diagnostics, file: Option<&str>) {
        match &mut self.json {
            Some(j) => j.add(map, diags, self.human.min_severity, file),
            None => eprint_safe(&render_human(map, diags, &self.human)),
        }
    }

    /// Reports a failure that has no place in a scene (a file that cannot
    /// be written, an option the renderer rejects): an `error: …` line, or
    /// an error of `code` in the JSON report.
    pub fn error(&mut self, code: Code, message: impl Into<String>) {
        let message = message.into();
        match &mut self.json {
            Some(j) => {
                let mut diags = Diagnostics::new();
                diags.push(Diagnostic::new(code, message));
                j.add(&SourceMap::new(), &diags, Severity::Hint, None);
            }
            None => eprint_safe(&format!("error: {message}\n")),
        }
    }

    /// Reports one diagnostic that has no place in a scene but says what
    /// to do (a refusal of `safe_write`, an image format the extension
    /// does not name): rendered with its help, or in the JSON report.
    pub fn diagnostic(&mut self, diagnostic: Diagnostic) {
        let mut diags = Diagnostics::new();
        diags.push(diagnostic);
        match &mut self.json {
            Some(j) => j.add(&SourceMap::new(), &diags, Severity::Hint, None),
            None => eprint_safe(&render_human(&SourceMap::new(), &diags, &self.human)),
        }
    }

    /// A line of human output (a note, the summary) on standard error;
    /// nothing with `--format json`, whose summary says it.
    pub fn note(&self, text: &str) {
        if self.json.is_none() {
            eprint_safe(text);
        }
    }

    /// Ends the run: with `--format json` writes the report (the summary,
    /// if the run got that far) and returns its status; otherwise returns
    /// `exit_code`.
    pub fn finish<S: Serialize>(self, exit_code: u8, summary: Option<S>) -> u8 {
        match self.json {
            Some(j) => j.finish(self.command, exit_code, summary),
            None => exit_code,
        }
    }
}

/// The options `check` and `lint` begin with, alike: what to read,
/// `--explain`, and how to write the diagnostics.
#[derive(Args, Debug)]
pub struct DiagnosticRunArgs {
    /// Scene files, or folders to search for `*.ray` files; `-` reads a
    /// scene from standard input (with `lint --fix`, the fixed scene goes
    /// to standard output). A file that another file of the run
    /// `#include`s is read through its includer.
    #[arg(required_unless_present = "explain", value_name = "FILE_OR_DIR")]
    pub paths: Vec<PathBuf>,

    /// Print the page of a diagnostic code or lint rule (RS012, RS101, or
    /// a name such as `missing-arguments`) and exit.
    #[arg(long, value_name = "CODE")]
    pub explain: Option<String>,

    /// How to write diagnostics: `human` to standard error; `json` (an
    /// array of objects, see docs/diagnostics.md), `sarif` (2.1.0) or
    /// `github` (workflow commands) to standard output.
    #[arg(long, value_enum, default_value_t = DiagnosticFormat::Human)]
    pub format: DiagnosticFormat,
}

impl DiagnosticRunArgs {
    /// With `--explain`: prints the page and gives the exit status.
    pub fn explain_page(&self) -> Option<u8> {
        self.explain.as_deref().map(explain)
    }
}

/// `--explain CODE` of `check` and `lint`: prints the page of a lint rule
/// or a front-end code (docs/rules/, docs/diagnostics.md) to standard
/// output.
pub fn explain(key: &str) -> u8 {
    match output::explain(key) {
        Some(text) => {
            let _ = io::stdout().lock().write_all(text.as_bytes());
            EXIT_OK
        }
        None => {
            eprint_safe(&format!(
                "error: `{key}` is not a diagnostic code or a rule name\n  help: the codes are \
                 listed in docs/diagnostics.md and docs/rules/index.md, e.g. `--explain RS012` \
                 or `--explain missing-arguments`\n"
            ));
            EXIT_FAILURE
        }
    }
}

/// Writes to standard error, ignoring failure (nowhere left to report it).
pub fn eprint_safe(text: &str) {
    let _ = io::stderr().lock().write_all(text.as_bytes());
}
