//! Diagnostics: codes, severities, labels, and the collector every stage
//! reports into.
//!
//! Stages never stop at the first problem: they push a [`Diagnostic`] into a
//! [`Diagnostics`] list and carry on. Labels hold [`ResolvedSpan`]s, i.e.
//! places in the files the user wrote (after following macro expansions back
//! to their call sites), so a diagnostic can be rendered with nothing but the
//! unit's [`SourceMap`]. Rendering (miette for humans, JSON for tools) lives in
//! [`render`].

pub mod codes;
pub mod docs;
pub mod render;

use crate::span::{FileSpan, ResolvedSpan, SourceMap, Span};
pub use codes::Code;

/// How bad a finding is. Ordered from least to most severe.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// A suggestion; never fails a run.
    Hint,
    /// Something worth knowing (the reference's "advisory" messages).
    Info,
    /// Probably not what the author meant; the scene still works.
    Warning,
    /// The reference program would reject the scene, crash, or render garbage.
    Error,
}

impl Severity {
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Hint => "hint",
            Severity::Info => "info",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }

    pub fn parse(s: &str) -> Option<Severity> {
        Some(match s {
            "hint" => Severity::Hint,
            "info" | "note" => Severity::Info,
            "warning" | "warn" => Severity::Warning,
            "error" => Severity::Error,
            _ => return None,
        })
    }
}

/// Characters of quoted text (between backticks) kept in a message.
const MAX_QUOTED: usize = 64;

/// Shortens every run of quoted text longer than [`MAX_QUOTED`] characters
/// to its start and an ellipsis. Messages quote the user's words
/// (`unknown keyword `…``), and one word can be a 3 MB line of garbage:
/// without this a single diagnostic was megabytes of JSON and terminal.
fn shorten_quotes(message: String) -> String {
    if message.len() <= MAX_QUOTED {
        return message;
    }
    let too_long = message
        .split('`')
        .skip(1)
        .step_by(2)
        .any(|q| q.chars().nth(MAX_QUOTED).is_some());
    if !too_long {
        return message;
    }
    let mut out = String::with_capacity(message.len().min(4 * MAX_QUOTED));
    for (i, part) in message.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        if i % 2 == 1 && part.chars().nth(MAX_QUOTED).is_some() {
            out.extend(part.chars().take(MAX_QUOTED - 1));
            out.push('…');
        } else {
            out.push_str(part);
        }
    }
    out
}

/// The plural of a noun of the messages: `boxes`, `vertices`, `tori`,
/// `spheres`, `fixable findings` (the last word of a phrase).
pub fn plural(noun: &str) -> String {
    match noun {
        "vertex" => "vertices".into(),
        "index" => "indices".into(),
        "torus" => "tori".into(),
        _ if noun.ends_with(['s', 'x', 'z']) || noun.ends_with("ch") || noun.ends_with("sh") => {
            format!("{noun}es")
        }
        _ => format!("{noun}s"),
    }
}

/// A count and its noun: `1 box`, `0 errors`, `3 vertices`.
pub fn counted(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {}", plural(noun))
    }
}

/// A labelled range of a file.
#[derive(Clone, Debug)]
pub struct Label {
    pub span: FileSpan,
    pub message: Option<String>,
    pub primary: bool,
}

/// A related message with an optional place: "first defined here",
/// "in expansion of macro `X`", "included from here".
#[derive(Clone, Debug)]
pub struct Note {
    pub message: String,
    pub span: Option<FileSpan>,
}

/// A proposed text edit on an original file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Edit {
    pub span: FileSpan,
    pub replacement: String,
}

/// Whether applying a fix keeps the rendered image the same.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Applicability {
    /// Only shown, never applied.
    DisplayOnly,
    /// Changes what the scene renders; applied with `--unsafe-fixes`.
    Unsafe,
    /// Keeps the intent; applied with `--fix`.
    Safe,
}

/// A fix: edits applied together.
#[derive(Clone, Debug)]
pub struct Fix {
    pub title: String,
    pub edits: Vec<Edit>,
    pub applicability: Applicability,
}

#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub code: Code,
    pub severity: Severity,
    pub message: String,
    /// The first label is the primary one (where the diagnostic "is").
    pub labels: Vec<Label>,
    pub help: Option<String>,
    pub notes: Vec<Note>,
    pub fix: Option<Fix>,
}

impl Diagnostic {
    /// A diagnostic with the code's default severity and no labels yet.
    pub fn new(code: Code, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            severity: code.severity,
            message: shorten_quotes(message.into()),
            labels: Vec::new(),
            help: None,
            notes: Vec::new(),
            fix: None,
        }
    }

    pub fn with_severity(mut self, severity: Severity) -> Diagnostic {
        self.severity = severity;
        self
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(shorten_quotes(help.into()));
        self
    }

    /// Adds a label at a file span.
    pub fn with_file_label(mut self, span: FileSpan, message: Option<String>) -> Diagnostic {
        let primary = self.labels.is_empty();
        self.labels.push(Label {
            span,
            message: message.map(shorten_quotes),
            primary,
        });
        self
    }

    pub fn with_note(mut self, message: impl Into<String>, span: Option<FileSpan>) -> Diagnostic {
        self.notes.push(Note {
            message: shorten_quotes(message.into()),
            span,
        });
        self
    }

    pub fn with_fix(mut self, fix: Fix) -> Diagnostic {
        self.fix = Some(fix);
        self
    }

    /// The primary place, if any.
    pub fn primary(&self) -> Option<FileSpan> {
        self.labels.first().map(|l| l.span)
    }
}

/// Builds labels from unit spans through a [`SourceMap`]: follows macro
/// expansions to the call site and adds "expanded from" and "included from"
/// notes.
pub struct Locator<'a> {
    pub map: &'a SourceMap,
}

impl<'a> Locator<'a> {
    pub fn new(map: &'a SourceMap) -> Locator<'a> {
        Locator { map }
    }

    /// Adds a label for a unit span (the first one added is primary).
    pub fn label(&self, diag: Diagnostic, span: Span, message: Option<String>) -> Diagnostic {
        match self.map.resolve(span) {
            Some(resolved) => self.label_resolved(diag, &resolved, message),
            None => diag,
        }
    }

    /// Adds a primary label plus the notes that explain where it came from.
    pub fn label_resolved(
        &self,
        mut diag: Diagnostic,
        resolved: &ResolvedSpan,
        message: Option<String>,
    ) -> Diagnostic {
        let primary = diag.labels.is_empty();
        diag = diag.with_file_label(resolved.span, message);
        if primary {
            diag = self.add_origin_notes(diag, resolved);
        }
        diag
    }

    fn add_origin_notes(&self, mut diag: Diagnostic, resolved: &ResolvedSpan) -> Diagnostic {
        // Text that came from a macro *argument* (`F(foo)`, `S(1)` with
        // `#x`) is spelled inside a call, not in the `#define`: pointing a
        // "defined here" note at it sent the reader to the call again. Such
        // a note points at the definition instead.
        let in_a_call = |s: FileSpan| {
            resolved.expansions.iter().any(|&id| {
                let call = self.map.expansion(id).call_site;
                call.file == s.file && call.start <= s.start && s.end <= call.end
            })
        };
        for (i, &id) in resolved.expansions.iter().enumerate() {
            let e = self.map.expansion(id);
            let at = match resolved.spelling {
                Some(s) if i == 0 && !in_a_call(s) => Some(s),
                Some(s) if i == 0 => e.definition.or(Some(s)),
                _ => e.definition,
            };
            let message = match e.definition {
                Some(_) => format!("in expansion of macro `{}`, defined here", e.macro_name),
                None => format!(
                    "in expansion of macro `{}`, defined on the command line",
                    e.macro_name
                ),
            };
            diag = diag.with_note(message, at);
            if i >= 8 {
                break;
            }
        }
        let mut file = Some(resolved.span.file);
        let mut depth = 0;
        while let Some(f) = file {
            let Some(from) = self.map.file(f).included_from else {
                break;
            };
            diag = diag.with_note(
                format!("included from {}", self.map.file(from.file).name),
                Some(from),
            );
            file = Some(from.file);
            depth += 1;
            if depth > 64 {
                break;
            }
        }
        diag
    }
}

/// Diagnostics counted but not kept, of one code and severity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unkept {
    /// `None` for errors that were not even built past the cap
    /// ([`Diagnostics::count_dropped`]).
    pub code: Option<Code>,
    pub severity: Severity,
    pub count: usize,
}

/// The list every stage reports into. Keeps counts per severity of
/// everything reported, and stores every warning and note (up to
/// [`Diagnostics::KEEP_LIMIT`], a guard against floods) but only `cap`
/// errors (`--max-errors`): a file of garbage has an error per byte, and
/// past the first ones they say nothing new. What is not kept is counted by
/// code and severity, so that counts, exit statuses and severity changes
/// (lint's `--severity`) never depend on what was kept.
#[derive(Debug)]
pub struct Diagnostics {
    list: Vec<Diagnostic>,
    /// Errors and warnings reported, kept or not.
    errors: usize,
    warnings: usize,
    unkept: Vec<Unkept>,
    cap: usize,
}

impl Default for Diagnostics {
    fn default() -> Self {
        Diagnostics::new()
    }
}

impl Diagnostics {
    /// Default number of errors kept per unit.
    pub const DEFAULT_CAP: usize = 100;

    /// Warnings and notes kept per unit. Far above what a scene gives (the
    /// SPD's lattice has 7,282), it only stops a flood from taking
    /// gigabytes (a kept diagnostic is about a kilobyte).
    pub const KEEP_LIMIT: usize = 100_000;

    pub fn new() -> Diagnostics {
        Diagnostics::with_cap(Self::DEFAULT_CAP)
    }

    pub fn with_cap(cap: usize) -> Diagnostics {
        Diagnostics {
            list: Vec::new(),
            errors: 0,
            warnings: 0,
            unkept: Vec::new(),
            cap,
        }
    }

    fn count_reported(&mut self, severity: Severity, n: usize) {
        match severity {
            Severity::Error => self.errors += n,
            Severity::Warning => self.warnings += n,
            _ => {}
        }
    }

    fn add_unkept(&mut self, code: Option<Code>, severity: Severity, count: usize) {
        if count == 0 {
            return;
        }
        match self
            .unkept
            .iter_mut()
            .find(|u| u.code == code && u.severity == severity)
        {
            Some(u) => u.count += count,
            None => self.unkept.push(Unkept {
                code,
                severity,
                count,
            }),
        }
    }

    pub fn push(&mut self, diag: Diagnostic) {
        if self.keeps(diag.severity) {
            self.count_reported(diag.severity, 1);
            self.list.push(diag);
        } else {
            self.count_unkept(Some(diag.code), diag.severity, 1);
        }
    }

    /// Whether a diagnostic of this severity pushed now would be kept (not
    /// only counted): a stage need not build one that would not be.
    pub fn keeps(&self, severity: Severity) -> bool {
        match severity {
            Severity::Error => self.errors_kept() < self.cap,
            _ => self.list.len() < Self::KEEP_LIMIT,
        }
    }

    fn errors_kept(&self) -> usize {
        self.errors - self.unkept_errors()
    }

    /// The number of errors kept before counting only.
    pub fn cap(&self) -> usize {
        self.cap
    }

    /// Counts an error that was not even built because the cap is reached
    /// (cheap path for floods of errors).
    pub fn count_dropped(&mut self, severity: Severity) {
        self.count_unkept(None, severity, 1);
    }

    /// Counts `n` diagnostics that are not kept (a consumer passing on
    /// what another list counted).
    pub fn count_unkept(&mut self, code: Option<Code>, severity: Severity, n: usize) {
        self.count_reported(severity, n);
        self.add_unkept(code, severity, n);
    }

    /// The last diagnostic kept, to refine it (e.g. a better help text).
    pub fn last_mut(&mut self) -> Option<&mut Diagnostic> {
        self.list.last_mut()
    }

    /// Errors reported, kept or not.
    pub fn error_count(&self) -> usize {
        self.errors
    }

    /// Warnings reported, kept or not.
    pub fn warning_count(&self) -> usize {
        self.warnings
    }

    /// Diagnostics of this severity reported, kept or not.
    pub fn count(&self, severity: Severity) -> usize {
        match severity {
            Severity::Error => self.errors,
            Severity::Warning => self.warnings,
            _ => {
                self.list.iter().filter(|d| d.severity == severity).count()
                    + self
                        .unkept
                        .iter()
                        .filter(|u| u.severity == severity)
                        .map(|u| u.count)
                        .sum::<usize>()
            }
        }
    }

    pub fn has_errors(&self) -> bool {
        self.errors > 0
    }

    /// What was counted but not kept, by code and severity.
    pub fn unkept(&self) -> &[Unkept] {
        &self.unkept
    }

    /// Number of diagnostics counted but not kept.
    pub fn dropped(&self) -> usize {
        self.unkept.iter().map(|u| u.count).sum()
    }

    /// Number of errors counted but not kept.
    pub fn unkept_errors(&self) -> usize {
        self.unkept
            .iter()
            .filter(|u| u.severity == Severity::Error)
            .map(|u| u.count)
            .sum()
    }

    /// True once enough errors were seen that further work is pointless.
    pub fn is_full(&self) -> bool {
        self.errors > self.cap
    }

    pub fn iter(&self) -> impl Iterator<Item = &Diagnostic> {
        self.list.iter()
    }

    pub fn as_slice(&self) -> &[Diagnostic] {
        &self.list
    }

    pub fn into_vec(self) -> Vec<Diagnostic> {
        self.list
    }

    /// Takes the list apart: what was kept and what was only counted.
    pub fn into_parts(self) -> (Vec<Diagnostic>, Vec<Unkept>) {
        (self.list, self.unkept)
    }

    /// Appends another list. What `other` kept goes through this list's
    /// cap; what it only counted stays counted.
    pub fn extend(&mut self, other: Diagnostics) {
        let (list, unkept) = other.into_parts();
        for diag in list {
            self.push(diag);
        }
        for u in unkept {
            self.count_unkept(u.code, u.severity, u.count);
        }
    }

    /// Sorts by file, then position, keeping the order of equal places.
    pub fn sort(&mut self) {
        self.list.sort_by_key(|d| {
            d.primary()
                .map(|s| (s.file.0, s.start))
                .unwrap_or((u32::MAX, u32::MAX))
        });
    }
}
