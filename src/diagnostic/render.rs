//! Rendering diagnostics: miette's graphical report for people, JSON for
//! tools.
//!
//! Both need the unit's [`SourceMap`]: labels hold [`FileSpan`]s (byte
//! ranges of original files) and only the map knows the files' text, names
//! and `#line` markers. Positions are always *logical*: the file name and
//! 1-based line that the markers say, columns counted in characters.
//!
//! * [`render_human`] renders every diagnostic of a unit with miette's
//!   [`GraphicalReportHandler`], collapsing floods of one code and saying how
//!   many diagnostics the cap dropped.
//! * [`json_diagnostics`] turns them into [`JsonDiagnostic`]s, the stable
//!   objects of `--format json`.

use std::fmt;

use miette::{
    GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteError, MietteSpanContents,
    SourceCode, SourceSpan, SpanContents,
};
use serde::Serialize;

use super::{codes, Applicability, Diagnostic, Diagnostics, Severity};
use crate::span::{FileId, FileSpan, SourceFile, SourceMap};

/// How [`render_human`] draws diagnostics.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HumanOptions {
    /// ANSI colours (the CLI decides: a terminal, and `NO_COLOR` unset).
    pub color: bool,
    /// Width text is wrapped at.
    pub width: usize,
    /// Diagnostics of one code shown per unit before the rest are collapsed
    /// into one "… and N more" line.
    pub flood_limit: usize,
    /// Diagnostics less severe than this are not shown (`-q`: warnings).
    pub min_severity: Severity,
    /// Lines of context shown around each label.
    pub context_lines: usize,
}

impl HumanOptions {
    /// The deterministic style used by tests and snapshots: no colour,
    /// unicode box drawing, width 80.
    pub fn plain() -> HumanOptions {
        HumanOptions {
            color: false,
            width: 80,
            flood_limit: 20,
            min_severity: Severity::Hint,
            context_lines: 1,
        }
    }
}

impl Default for HumanOptions {
    fn default() -> Self {
        HumanOptions::plain()
    }
}

// ---------------------------------------------------------------------------
// Source code with logical line numbers

/// One original file as miette reads it: offsets are byte offsets of the
/// file's text, and the line numbers and name reported are the logical ones
/// (`#line` and `# N "file"` markers applied via
/// [`SourceFile::logical_line`]).
#[derive(Clone, Copy, Debug)]
pub struct LogicalSource<'a> {
    file: &'a SourceFile,
}

impl<'a> LogicalSource<'a> {
    pub fn new(file: &'a SourceFile) -> LogicalSource<'a> {
        LogicalSource { file }
    }
}

impl SourceCode for LogicalSource<'_> {
    fn read_span<'b>(
        &'b self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'b> + 'b>, MietteError> {
        let text: &str = &self.file.text;
        let start = span.offset();
        let end = start
            .checked_add(span.len())
            .ok_or(MietteError::OutOfBounds)?;
        if end > text.len() {
            return Err(MietteError::OutOfBounds);
        }
        let starts = self.file.line_starts();
        let line_count = starts.len() as u32;
        let first_span_line = self.file.physical_line(start as u32);
        let last_span_line = if end > start {
            self.file.physical_line(end as u32 - 1)
        } else {
            first_span_line
        };
        let mut first = first_span_line.saturating_sub(clamp_u32(context_lines_before));
        let mut last = last_span_line
            .saturating_add(clamp_u32(context_lines_after))
            .min(line_count.saturating_sub(1));
        // miette numbers the lines of a snippet consecutively from the first
        // one, so context must not cross a line marker: the lines after it
        // are numbered differently.
        for d in &self.file.line_directives {
            let n = d.next_line;
            if n > first && n <= first_span_line {
                first = n;
            }
            if n > last_span_line && n <= last {
                last = n - 1;
            }
        }
        let line_start = |l: u32| starts.get(l as usize).map_or(text.len(), |&s| s as usize);
        // Context lines are only context: one that is very long (a generated
        // scene on one line, 3 MB of garbage before the end of the file) is
        // left out, with every line beyond it. Without this a diagnostic on
        // the line after such a line printed the whole line.
        let too_long = |l: u32| line_start(l + 1).saturating_sub(line_start(l)) > LONG_LINE;
        if let Some(l) = (first..first_span_line).rev().find(|&l| too_long(l)) {
            first = l + 1;
        }
        if let Some(l) = (last_span_line + 1..=last).find(|&l| too_long(l)) {
            last = l - 1;
        }
        let (mut data_start, column) = if context_lines_before == 0 {
            // Like miette's own sources: the snippet starts at the span, and
            // the column says where that is on its line.
            let column = self.file.position(start as u32).column.saturating_sub(1);
            (start, column as usize)
        } else {
            (line_start(first), 0)
        };
        let mut data_end = line_start(last + 1).max(end).min(text.len());
        // A very long line (a generated scene on one line) is cut to a
        // window around the span: miette prints whole lines, and one
        // diagnostic must not print megabytes. The window is treated as a
        // line of its own; offsets stay those of the file.
        if start - line_start(first_span_line) > LONG_LINE {
            first = first_span_line;
            data_start = data_start.max(floor_char_boundary(text, start - CLIPPED_CONTEXT));
        }
        let span_line_end = line_start(last_span_line + 1).min(text.len());
        if span_line_end.saturating_sub(end) > LONG_LINE {
            last = last_span_line;
            data_end = ceil_char_boundary(text, end + CLIPPED_CONTEXT);
        }
        let data_start = data_start.min(data_end);
        let data = text
            .get(data_start..data_end)
            .ok_or(MietteError::OutOfBounds)?;
        let (_, logical_first) = self.file.logical_line(first);
        let (name, _) = self.file.logical_line(first_span_line);
        Ok(Box::new(MietteSpanContents::new_named(
            name.to_string(),
            data.as_bytes(),
            SourceSpan::from((data_start, data_end - data_start)),
            logical_first.saturating_sub(1) as usize,
            column,
            (last - first + 1) as usize,
        )))
    }
}

/// Bytes of a line beside a span beyond which the line is cut.
const LONG_LINE: usize = 240;
/// Bytes kept on each side of a span when a long line is cut.
const CLIPPED_CONTEXT: usize = 32;

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn ceil_char_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while i < text.len() && !text.is_char_boundary(i) {
        i += 1;
    }
    i
}

fn clamp_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

// ---------------------------------------------------------------------------
// miette adapter

/// A file of the map, if the id is valid (diagnostics are data: a bad id
/// must not panic the renderer).
fn file_of(map: &SourceMap, id: FileId) -> Option<&SourceFile> {
    map.files.get(id.0 as usize)
}

/// Lines a label may cover before it is shortened to its first line.
const MAX_LABEL_LINES: u32 = 8;

/// A file span as a miette span, clamped to the file's text. A span over
/// many lines (a whole aggregate, say) is cut to the end of its first line:
/// miette would print every line of it.
fn miette_span(file: &SourceFile, span: FileSpan) -> SourceSpan {
    let len = file.text.len();
    let start = (span.start as usize).min(len);
    let mut end = (span.end as usize).clamp(start, len);
    let first = file.physical_line(start as u32);
    if end > start && file.physical_line(end as u32 - 1) - first >= MAX_LABEL_LINES {
        // The first line without its newline (or the span's start, if the
        // span starts at the newline).
        let next = file
            .line_starts()
            .get(first as usize + 1)
            .map_or(len, |&s| s as usize);
        end = next.saturating_sub(1).max(start);
    }
    // A label over one enormous token (a 3 MB word) is shown as its start:
    // miette prints and underlines all of a label. JSON keeps the extent.
    if end - start > MAX_LABEL_BYTES {
        end = ceil_char_boundary(&file.text, start + LONG_LINE);
    }
    SourceSpan::from((start, end - start))
}

/// Bytes a label may cover before it is shown as its first [`LONG_LINE`].
const MAX_LABEL_BYTES: usize = 1024;

fn miette_severity(severity: Severity) -> miette::Severity {
    match severity {
        Severity::Error => miette::Severity::Error,
        Severity::Warning => miette::Severity::Warning,
        Severity::Info | Severity::Hint => miette::Severity::Advice,
    }
}

/// Our [`Diagnostic`] as a [`miette::Diagnostic`]: labels in the primary
/// label's file are shown in its snippet; labels in other files and notes
/// become related diagnostics, each with its own file.
struct Report<'a> {
    message: &'a str,
    code: String,
    severity: miette::Severity,
    help: Option<&'a str>,
    source: Option<LogicalSource<'a>>,
    labels: Vec<LabeledSpan>,
    related: Vec<Related<'a>>,
}

/// A note or a label in another file, shown under its diagnostic.
struct Related<'a> {
    message: String,
    source: Option<LogicalSource<'a>>,
    label: Option<LabeledSpan>,
}

impl<'a> Report<'a> {
    fn new(map: &'a SourceMap, diag: &'a Diagnostic) -> Report<'a> {
        let primary_file = diag
            .primary()
            .and_then(|s| file_of(map, s.file).map(|f| (s.file, f)));
        let mut labels = Vec::new();
        let mut related = Vec::new();
        let far_apart = primary_file.is_some_and(|(id, file)| labels_far_apart(diag, id, file));
        for (i, label) in diag.labels.iter().enumerate() {
            let Some(file) = file_of(map, label.span.file) else {
                continue;
            };
            let span = miette_span(file, label.span);
            match primary_file {
                Some((id, _)) if id == label.span.file && (i == 0 || !far_apart) => {
                    let l = if i == 0 {
                        LabeledSpan::new_primary_with_span(label.message.clone(), span)
                    } else {
                        LabeledSpan::new_with_span(label.message.clone(), span)
                    };
                    labels.push(l);
                }
                _ => related.push(Related {
                    message: label
                        .message
                        .clone()
                        .unwrap_or_else(|| "related location".to_string()),
                    source: Some(LogicalSource::new(file)),
                    label: Some(LabeledSpan::new_primary_with_span(None, span)),
                }),
            }
        }
        for note in &diag.notes {
            let located = note
                .span
                .and_then(|s| file_of(map, s.file).map(|f| (f, miette_span(f, s))));
            related.push(match located {
                Some((file, span)) => Related {
                    message: note.message.clone(),
                    source: Some(LogicalSource::new(file)),
                    label: Some(LabeledSpan::new_primary_with_span(None, span)),
                },
                None => Related {
                    message: note.message.clone(),
                    source: None,
                    label: None,
                },
            });
        }
        Report {
            message: &diag.message,
            code: format!("{}({})", diag.code.code, diag.code.name),
            severity: miette_severity(diag.severity),
            help: diag.help.as_deref(),
            source: primary_file.map(|(_, f)| LogicalSource::new(f)),
            labels,
            related,
        }
    }
}

/// Whether the labels of `diag` in the primary file cannot share one
/// snippet: one of them lies beyond [`LONG_LINE`] bytes into its line, or
/// two on one line are further apart than that. miette draws a snippet's
/// labels at their column, padded with a width argument (limited to
/// 65,535), and [`LogicalSource`] can cut a long line only around one
/// place; so such labels are shown each in a snippet of its own.
fn labels_far_apart(diag: &Diagnostic, id: FileId, file: &SourceFile) -> bool {
    let starts = file.line_starts();
    let places: Vec<(u32, usize)> = diag
        .labels
        .iter()
        .filter(|l| l.span.file == id)
        .map(|l| {
            let start = (l.span.start as usize).min(file.text.len());
            let line = file.physical_line(start as u32);
            let line_start = starts.get(line as usize).map_or(0, |&s| s as usize);
            (line, start - line_start.min(start))
        })
        .collect();
    if places.len() < 2 {
        return false;
    }
    places.iter().any(|&(_, column)| column > LONG_LINE)
        || places.iter().enumerate().any(|(i, &(line, column))| {
            places[i + 1..]
                .iter()
                .any(|&(l, c)| l == line && c.abs_diff(column) > LONG_LINE)
        })
}

impl fmt::Debug for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Report")
            .field("code", &self.code)
            .field("message", &self.message)
            .finish()
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message)
    }
}

impl std::error::Error for Report<'_> {}

impl miette::Diagnostic for Report<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        Some(Box::new(&self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(self.severity)
    }

    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.help.map(|h| Box::new(h) as Box<dyn fmt::Display + 'b>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.labels.is_empty() || self.source.is_none() {
            return None;
        }
        Some(Box::new(self.labels.iter().cloned()))
    }

    fn related<'b>(&'b self) -> Option<Box<dyn Iterator<Item = &'b dyn miette::Diagnostic> + 'b>> {
        if self.related.is_empty() {
            return None;
        }
        Some(Box::new(
            self.related.iter().map(|r| r as &dyn miette::Diagnostic),
        ))
    }
}

impl fmt::Debug for Related<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Related")
            .field("message", &self.message)
            .finish()
    }
}

impl fmt::Display for Related<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Related<'_> {}

impl miette::Diagnostic for Related<'_> {
    fn severity(&self) -> Option<miette::Severity> {
        Some(miette::Severity::Advice)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        // Without its own source, miette would read the label from the
        // parent's file: never show a span against the wrong text.
        let label = self.label.as_ref().filter(|_| self.source.is_some())?;
        Some(Box::new(std::iter::once(label.clone())))
    }
}

fn handler(options: &HumanOptions) -> GraphicalReportHandler {
    let theme = if options.color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    GraphicalReportHandler::new_themed(theme)
        .with_width(options.width)
        .with_links(false)
        .with_context_lines(options.context_lines)
        .without_syntax_highlighting()
        .with_show_related_as_nested(true)
        // Never split a word, not even at a hyphen: a broken `--max-errors`
        // reads as two options.
        .with_break_words(false)
        .with_word_splitter(textwrap::WordSplitter::NoHyphenation)
}

// ---------------------------------------------------------------------------
// Human output

/// Renders one diagnostic as miette draws it (ends with a newline).
pub fn render_diagnostic(map: &SourceMap, diag: &Diagnostic, options: &HumanOptions) -> String {
    let report = Report::new(map, diag);
    let mut out = String::new();
    if handler(options).render_report(&mut out, &report).is_err() {
        // miette gives up only on unreadable spans; still say what happened.
        out = format!(
            "{}: {} [{}]\n",
            diag.severity.as_str(),
            diag.message,
            report.code
        );
    }
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out
}

/// Renders the diagnostics of one unit, in order, separated by blank lines.
///
/// After `flood_limit` diagnostics of one code the rest of that code are
/// collapsed into one "… and N more" line at the end, and if the cap dropped
/// diagnostics an RS019 (too-many-errors) diagnostic says how many.
pub fn render_human(map: &SourceMap, diags: &Diagnostics, options: &HumanOptions) -> String {
    let mut out = String::new();
    let mut shown: Vec<(codes::Code, usize)> = Vec::new();
    for diag in diags.iter().filter(|d| d.severity >= options.min_severity) {
        let seen = match shown.iter_mut().find(|(c, _)| *c == diag.code) {
            Some(entry) => entry,
            None => {
                shown.push((diag.code, 0));
                let last = shown.len() - 1;
                &mut shown[last]
            }
        };
        seen.1 += 1;
        if seen.1 > options.flood_limit {
            continue;
        }
        out.push_str(&render_diagnostic(map, diag, options));
        out.push('\n');
    }
    let unit_name = unit_name(map);
    let mut collapsed = false;
    for (code, count) in shown {
        if count > options.flood_limit {
            collapsed = true;
            out.push_str(&format!(
                "… and {} more {} ({}) in {}\n",
                count - options.flood_limit,
                code.code,
                code.name,
                unit_name.unwrap_or("this file"),
            ));
        }
    }
    if collapsed {
        out.push('\n');
    }
    if let Some(dropped) = dropped_diagnostic(diags) {
        out.push_str(&render_diagnostic(map, &dropped, options));
        out.push('\n');
    }
    out
}

/// The name of a unit's main file.
fn unit_name(map: &SourceMap) -> Option<&str> {
    map.files.first().map(|f| &*f.name)
}

/// An RS019 diagnostic saying how many diagnostics were counted but not
/// kept, unless none were or a stage already reported it. It is an error
/// only when errors were not kept; warnings and notes beyond the flood
/// guard make it an info.
pub fn dropped_diagnostic(diags: &Diagnostics) -> Option<Diagnostic> {
    let dropped = diags.dropped();
    if dropped == 0 || diags.iter().any(|d| d.code == codes::TOO_MANY_ERRORS) {
        return None;
    }
    let errors = diags.unkept_errors();
    let others = dropped - errors;
    let count =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let (message, severity) = match (errors, others) {
        (0, n) => (
            format!(
                "{} not shown",
                count(n, "more warning or note", "more warnings and notes")
            ),
            Severity::Info,
        ),
        (e, 0) => (
            format!("{} not shown", count(e, "more error", "more errors")),
            Severity::Error,
        ),
        (e, n) => (
            format!(
                "{} and {} not shown",
                count(e, "more error", "more errors"),
                count(n, "warning or note", "warnings and notes")
            ),
            Severity::Error,
        ),
    };
    let help = if others == 0 {
        format!(
            "at most {} errors are kept per file (they are all counted); raise the limit with \
             `--max-errors`",
            diags.cap()
        )
    } else {
        format!(
            "at most {} errors and {} warnings and notes are kept per file (they are all \
             counted); `--max-errors` raises the first limit",
            diags.cap(),
            Diagnostics::KEEP_LIMIT
        )
    };
    Some(
        Diagnostic::new(codes::TOO_MANY_ERRORS, message)
            .with_severity(severity)
            .with_help(help),
    )
}

// ---------------------------------------------------------------------------
// JSON output

/// A place in a file, 1-based, logical lines, columns in characters; the end
/// is exclusive (the column just past the last character). All `null` when
/// the diagnostic has no place.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct JsonLocation {
    pub file: Option<String>,
    pub line: Option<u32>,
    pub column: Option<u32>,
    pub end_line: Option<u32>,
    pub end_column: Option<u32>,
}

impl JsonLocation {
    /// The location of a file span, or all `null` if its file is unknown.
    pub fn of(map: &SourceMap, span: FileSpan) -> JsonLocation {
        let Some(file) = file_of(map, span.file) else {
            return JsonLocation::default();
        };
        let start = file.position(span.start);
        let end = file.position(span.end.max(span.start));
        JsonLocation {
            file: Some(start.name.to_string()),
            line: Some(start.line),
            column: Some(start.column),
            end_line: Some(end.line),
            end_column: Some(end.column),
        }
    }
}

/// A label of a [`JsonDiagnostic`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct JsonLabel {
    #[serde(flatten)]
    pub location: JsonLocation,
    pub message: Option<String>,
    pub primary: bool,
}

/// A note of a [`JsonDiagnostic`] ("first defined here", "included from …").
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct JsonNote {
    pub message: String,
    #[serde(flatten)]
    pub location: JsonLocation,
}

/// One edit of a [`JsonFix`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct JsonEdit {
    #[serde(flatten)]
    pub location: JsonLocation,
    pub replacement: String,
}

/// A proposed fix.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct JsonFix {
    pub title: String,
    /// `safe`, `unsafe` or `display-only`.
    pub applicability: &'static str,
    pub edits: Vec<JsonEdit>,
}

/// A diagnostic as `--format json` writes it. Field order is stable.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct JsonDiagnostic {
    pub code: &'static str,
    pub name: &'static str,
    pub severity: &'static str,
    pub message: String,
    /// Where the primary label is; `file` falls back to the unit's file when
    /// the diagnostic has no place.
    #[serde(flatten)]
    pub location: JsonLocation,
    pub help: Option<String>,
    pub labels: Vec<JsonLabel>,
    pub notes: Vec<JsonNote>,
    pub fix: Option<JsonFix>,
}

impl JsonDiagnostic {
    /// Converts one diagnostic; `fallback_file` names the file when the
    /// diagnostic has no place (e.g. the path that could not be read).
    pub fn new(map: &SourceMap, diag: &Diagnostic, fallback_file: Option<&str>) -> JsonDiagnostic {
        let mut location = diag
            .primary()
            .map(|s| JsonLocation::of(map, s))
            .unwrap_or_default();
        if location.file.is_none() {
            location.file = fallback_file.map(str::to_string);
        }
        JsonDiagnostic {
            code: diag.code.code,
            name: diag.code.name,
            severity: diag.severity.as_str(),
            message: diag.message.clone(),
            location,
            help: diag.help.clone(),
            labels: diag
                .labels
                .iter()
                .map(|l| JsonLabel {
                    location: JsonLocation::of(map, l.span),
                    message: l.message.clone(),
                    primary: l.primary,
                })
                .collect(),
            notes: diag
                .notes
                .iter()
                .map(|n| JsonNote {
                    message: n.message.clone(),
                    location: n.span.map(|s| JsonLocation::of(map, s)).unwrap_or_default(),
                })
                .collect(),
            fix: diag.fix.as_ref().map(|f| JsonFix {
                title: f.title.clone(),
                applicability: match f.applicability {
                    Applicability::Safe => "safe",
                    Applicability::Unsafe => "unsafe",
                    Applicability::DisplayOnly => "display-only",
                },
                edits: f
                    .edits
                    .iter()
                    .map(|e| JsonEdit {
                        location: JsonLocation::of(map, e.span),
                        replacement: e.replacement.clone(),
                    })
                    .collect(),
            }),
        }
    }
}

/// The diagnostics of one unit as JSON objects, in order, with an RS019
/// object at the end if the cap dropped some. Diagnostics less severe than
/// `min_severity` are left out.
pub fn json_diagnostics(
    map: &SourceMap,
    diags: &Diagnostics,
    min_severity: Severity,
) -> Vec<JsonDiagnostic> {
    let unit = unit_name(map);
    let mut list: Vec<JsonDiagnostic> = diags
        .iter()
        .filter(|d| d.severity >= min_severity)
        .map(|d| JsonDiagnostic::new(map, d, unit))
        .collect();
    if let Some(dropped) = dropped_diagnostic(diags) {
        list.push(JsonDiagnostic::new(map, &dropped, unit));
    }
    list
}
