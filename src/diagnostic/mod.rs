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
            message: message.into(),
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
        self.help = Some(help.into());
        self
    }

    /// Adds a label at a file span.
    pub fn with_file_label(mut self, span: FileSpan, message: Option<String>) -> Diagnostic {
        let primary = self.labels.is_empty();
        self.labels.push(Label {
            span,
            message,
            primary,
        });
        self
    }

    pub fn with_note(mut self, message: impl Into<String>, span: Option<FileSpan>) -> Diagnostic {
        self.notes.push(Note {
            message: message.into(),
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
        for (i, &id) in resolved.expansions.iter().enumerate() {
            let e = self.map.expansion(id);
            let at = if i == 0 {
                resolved.spelling.or(e.definition)
            } else {
                e.definition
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

/// The list every stage reports into. Keeps counts per severity and stops
/// storing (but keeps counting) after `cap` errors, so a file of garbage
/// cannot produce millions of diagnostics.
#[derive(Debug)]
pub struct Diagnostics {
    list: Vec<Diagnostic>,
    errors: usize,
    warnings: usize,
    dropped: usize,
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

    pub fn new() -> Diagnostics {
        Diagnostics::with_cap(Self::DEFAULT_CAP)
    }

    pub fn with_cap(cap: usize) -> Diagnostics {
        Diagnostics {
            list: Vec::new(),
            errors: 0,
            warnings: 0,
            dropped: 0,
            cap,
        }
    }

    pub fn push(&mut self, diag: Diagnostic) {
        match diag.severity {
            Severity::Error => self.errors += 1,
            Severity::Warning => self.warnings += 1,
            _ => {}
        }
        // Errors beyond the cap are counted, not kept; so are warnings and
        // notes once the list is very long.
        let over = match diag.severity {
            Severity::Error => self.errors > self.cap,
            _ => self.list.len() >= self.list_cap(),
        };
        if over {
            self.dropped += 1;
        } else {
            self.list.push(diag);
        }
    }

    /// The number of errors kept before counting only.
    pub fn cap(&self) -> usize {
        self.cap
    }

    /// Counts a diagnostic that was not even built because the cap is
    /// reached (cheap path for floods of errors).
    pub fn count_dropped(&mut self, severity: Severity) {
        match severity {
            Severity::Error => self.errors += 1,
            Severity::Warning => self.warnings += 1,
            _ => {}
        }
        self.dropped += 1;
    }

    /// The last diagnostic kept, to refine it (e.g. a better help text).
    pub fn last_mut(&mut self) -> Option<&mut Diagnostic> {
        self.list.last_mut()
    }

    pub fn error_count(&self) -> usize {
        self.errors
    }

    pub fn warning_count(&self) -> usize {
        self.warnings
    }

    pub fn has_errors(&self) -> bool {
        self.errors > 0
    }

    /// The number of diagnostics of any severity kept: warnings and notes
    /// beyond it are counted, not kept.
    pub fn list_cap(&self) -> usize {
        self.cap.saturating_mul(20)
    }

    /// Number of diagnostics counted but not kept because of the cap.
    pub fn dropped(&self) -> usize {
        self.dropped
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

    /// Appends another list. What `other` kept goes through this list's
    /// cap; what it only counted stays counted.
    pub fn extend(&mut self, other: Diagnostics) {
        let kept =
            |severity: Severity| other.list.iter().filter(|d| d.severity == severity).count();
        let unkept_errors = other.errors.saturating_sub(kept(Severity::Error));
        let unkept_warnings = other.warnings.saturating_sub(kept(Severity::Warning));
        // Push first: the cap must see only the errors kept so far.
        for diag in other.list {
            self.push(diag);
        }
        self.errors += unkept_errors;
        self.warnings += unkept_warnings;
        self.dropped += other.dropped;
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
