//! Formatting through `rayshade fmt`'s library function, and code
//! actions: the lint fixes (marked safe or unsafe), all safe fixes of a
//! file at once (as `lint --fix` applies them), and suppression comments.

use std::collections::HashMap;
use std::path::Path;

use lsp_types::{
    CodeAction, CodeActionKind, CodeActionOrCommand, Range, TextEdit, Url, WorkspaceEdit,
};

use crate::converters::ray::{format_source, FormatOptions};
use crate::diagnostic::{Applicability, Diagnostic, Severity};
use crate::lint::{find_rule, fix};
use crate::span::{FileSpan, SourceMap};
use crate::syntax::preprocess::{FileLoader, PreprocessOptions};

use super::diagnostics::{convert, place, Analysis};
use super::documents::{line_starts, text_range, uri_of};
use super::symbols::file_ids;

/// Why a document was not formatted.
pub enum NotFormatted {
    /// It has syntax, lexical or preprocessor errors (`fmt` refuses it).
    DoesNotParse(usize),
    Unreadable(String),
}

/// The edit that formats the document at `path` (read through `loader`),
/// or none when it is formatted already.
pub fn format(
    path: &Path,
    text: &str,
    loader: &dyn FileLoader,
) -> Result<Vec<TextEdit>, NotFormatted> {
    let outcome = format_source(
        path,
        loader,
        &PreprocessOptions::default(),
        &FormatOptions::default(),
    )
    .map_err(|e| NotFormatted::Unreadable(e.to_string()))?;
    let Some(formatted) = outcome.formatted else {
        return Err(NotFormatted::DoesNotParse(
            outcome.diagnostics.error_count(),
        ));
    };
    if formatted == text {
        return Ok(Vec::new());
    }
    // One edit for the whole text: `fmt` only changes white space, and a
    // client keeps the cursor where it can.
    let starts = line_starts(text);
    let range = text_range(text, &starts, 0, text.len() as u32);
    Ok(vec![TextEdit::new(range, formatted)])
}

/// The code actions for the lines of `range` in the document at `path`.
pub fn code_actions(analysis: &Analysis, path: &Path, range: Range) -> Vec<CodeActionOrCommand> {
    let map = &analysis.unit.map;
    let ids = file_ids(map, path);
    let mut out = Vec::new();
    let here = |d: &&Diagnostic| {
        d.primary().is_some_and(|s| {
            ids.contains(&s.file)
                && place(map, s).is_some_and(|(_, r)| {
                    // By lines: a client asks at the cursor, and the
                    // finding on its line is the one meant.
                    r.start.line <= range.end.line && range.start.line <= r.end.line
                })
        })
    };
    for d in analysis.diagnostics.iter().filter(here) {
        let (_, lsp_diag) = convert(map, d, &analysis.root);
        if let Some(f) = d.fix.as_ref().filter(|f| !f.edits.is_empty()) {
            let safe = f.applicability == Applicability::Safe;
            if f.applicability >= Applicability::Unsafe {
                let title = if safe {
                    format!("Fix {}: {} (safe)", d.code.code, f.title)
                } else {
                    format!(
                        "Fix {}: {} (unsafe: changes the image)",
                        d.code.code, f.title
                    )
                };
                let edits = f.edits.iter().map(|e| (e.span, e.replacement.clone()));
                out.push(action(
                    title,
                    CodeActionKind::QUICKFIX,
                    workspace_edit(map, edits),
                    Some(lsp_diag.clone()),
                    safe,
                ));
            }
        }
        if let Some(edit) = suppression(map, d) {
            let title = format!("Suppress {} on this line", d.code.code);
            out.push(action(
                title,
                CodeActionKind::QUICKFIX,
                edit,
                Some(lsp_diag),
                false,
            ));
        }
    }
    if let Some(all) = fix_all(analysis, path) {
        out.push(all);
    }
    out
}

/// Every safe fix of the file, as one pass of `lint --fix` takes them.
fn fix_all(analysis: &Analysis, path: &Path) -> Option<CodeActionOrCommand> {
    let map = &analysis.unit.map;
    let plan = fix::plan(analysis.diagnostics.as_slice(), map, fix::Level::Safe);
    let ids = file_ids(map, path);
    let file = *ids.first()?;
    let (_, edits) = plan
        .into_iter()
        .find(|(p, _)| super::documents::normal_path(p) == path)?;
    if edits.fixes == 0 {
        return None;
    }
    let title = format!(
        "Apply {} safe fix{} in this file (lint --fix)",
        edits.fixes,
        if edits.fixes == 1 { "" } else { "es" }
    );
    let edits = edits
        .edits
        .into_iter()
        .map(|(s, e, r)| (FileSpan::new(file, s, e), r));
    Some(action(
        title,
        CodeActionKind::SOURCE_FIX_ALL,
        workspace_edit(map, edits),
        None,
        false,
    ))
}

/// A line comment `/* rayshade: allow(CODE) */` at the end of the line
/// where the finding starts (before a `//` comment there). Front-end
/// errors cannot be suppressed.
fn suppression(map: &SourceMap, d: &Diagnostic) -> Option<WorkspaceEdit> {
    if d.severity == Severity::Error && find_rule(d.code.code).is_none() {
        return None;
    }
    let span = d.primary()?;
    let file = map.files.get(span.file.0 as usize)?;
    let text = file.text.as_str();
    let start = span.start as usize;
    let line_end = memchr::memchr(b'\n', &text.as_bytes()[start.min(text.len())..])
        .map_or(text.len(), |i| start + i);
    let line_start =
        memchr::memrchr(b'\n', &text.as_bytes()[..start.min(text.len())]).map_or(0, |i| i + 1);
    let line = &text[line_start..line_end];
    let at = match line.find("//") {
        Some(i) => line_start + line[..i].trim_end().len(),
        None => line_start + line.trim_end().len(),
    };
    let comment = format!(" /* rayshade: allow({}) */", d.code.code);
    let edits = std::iter::once((FileSpan::new(span.file, at as u32, at as u32), comment));
    Some(workspace_edit(map, edits))
}

fn workspace_edit(
    map: &SourceMap,
    edits: impl Iterator<Item = (FileSpan, String)>,
) -> WorkspaceEdit {
    let mut changes: HashMap<Url, Vec<TextEdit>> = HashMap::new();
    for (span, replacement) in edits {
        let Some((path, range)) = place(map, span) else {
            continue;
        };
        let Some(uri) = uri_of(&path) else { continue };
        let list = changes.entry(uri).or_default();
        let edit = TextEdit::new(range, replacement);
        if !list.contains(&edit) {
            list.push(edit);
        }
    }
    WorkspaceEdit {
        changes: Some(changes),
        ..WorkspaceEdit::default()
    }
}

fn action(
    title: String,
    kind: CodeActionKind,
    edit: WorkspaceEdit,
    diagnostic: Option<lsp_types::Diagnostic>,
    preferred: bool,
) -> CodeActionOrCommand {
    CodeActionOrCommand::CodeAction(CodeAction {
        title,
        kind: Some(kind),
        diagnostics: diagnostic.map(|d| vec![d]),
        edit: Some(edit),
        command: None,
        is_preferred: preferred.then_some(true),
        disabled: None,
        data: None,
    })
}
