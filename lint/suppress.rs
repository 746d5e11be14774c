//! Inline suppression comments, read from the files as written (before
//! preprocessing, so they work in included files and next to macros):
//!
//! * `/* rayshade: allow(RS101, unused-object) */` on a line of its own (or
//!   before an item on the same line) — for the next item: the object,
//!   light, surface, option or definition that starts after the comment
//!   (its whole extent, so a comment before a `list` covers its members);
//!   when no item starts there, the rest of that line;
//! * the same comment after something on its line — for that line (the
//!   items and findings that start on it);
//! * `/* rayshade: allow-file(RS302) */` — anywhere in a file, for the
//!   whole file.
//!
//! A finding is suppressed when any of its labels is in a comment's scope:
//! a pair (two identical spheres, an operand and its CSG object) is
//! silenced from before either of its places. Codes may be written as
//! numbers or rule names. Front-end errors cannot be suppressed. Codes
//! that suppressed nothing are reported by `RS590 unused-suppression`
//! (`lint/rules/unused_suppression.rs`), comments that look like a
//! directive but are not one (`alow(`, `rayshade allow(`) by `RS591
//! invalid-suppression` (`lint/rules/invalid_suppression.rs`).

use std::cell::Cell;
use std::collections::HashMap;

use super::{code, find_code, LintSettings};
use crate::diagnostic::{Applicability, Diagnostic, Edit, Fix, Severity};
use crate::names::{edit_distance, suggest};
use crate::scene::Scene;
use crate::span::{FileId, FileSpan, SourceMap, Span};

/// One code in a suppression comment.
#[derive(Debug)]
struct Entry {
    written: String,
    /// Where the code is written (for the fix that removes it).
    span: FileSpan,
    code: Option<&'static str>,
    used: Cell<bool>,
}

#[derive(Debug)]
enum Scope {
    File,
    /// File offsets `start..end` of the item the comment applies to (the
    /// rest of its line until widened to the item's extent).
    Item(u32, u32),
    /// File offsets of the line the comment ends.
    Line(u32, u32),
}

#[derive(Debug)]
struct Suppression {
    file: FileId,
    /// The whole comment.
    comment: FileSpan,
    /// The directive in it: `rayshade: allow(...)`.
    directive: FileSpan,
    /// The `(...)` list.
    list: FileSpan,
    scope: Scope,
    entries: Vec<Entry>,
}

/// A comment that looks like a suppression but is not one.
#[derive(Debug)]
struct Invalid {
    span: FileSpan,
    problem: String,
    help: String,
}

/// The suppression comments of one unit.
#[derive(Debug, Default)]
pub struct Suppressions {
    list: Vec<Suppression>,
    invalid: Vec<Invalid>,
}

/// What the text of a comment says to lint (offsets in the comment's body).
#[derive(Debug, PartialEq)]
enum Directive {
    /// Not a directive.
    None,
    /// `rayshade: allow(…)` or `allow-file(…)`: where it starts, and its
    /// parentheses.
    Allow {
        whole_file: bool,
        start: usize,
        open: usize,
        close: usize,
    },
    /// Looks like a directive but is not one.
    Invalid {
        start: usize,
        end: usize,
        problem: String,
        help: String,
    },
}

const DIRECTIVES: [&str; 2] = ["allow", "allow-file"];

/// The words of a text (letters, digits, `-` and `_`) with their offsets.
fn words(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '-' || c == '_';
    let mut rest = text.char_indices().peekable();
    std::iter::from_fn(move || {
        while let Some(&(_, c)) = rest.peek() {
            if is_word(c) {
                break;
            }
            rest.next();
        }
        let (start, _) = *rest.peek()?;
        let mut end = start;
        while let Some(&(i, c)) = rest.peek() {
            if !is_word(c) {
                break;
            }
            end = i + c.len_utf8();
            rest.next();
        }
        Some((start, &text[start..end]))
    })
}

/// Reads a comment's body for a directive: `rayshade: allow(…)` and
/// `rayshade: allow-file(…)`, and what is close to them — a misspelled
/// directive (`alow(`, `allow_file(`), a misspelled or colon-less marker
/// (`rayshde: allow(`, `rayshade allow(`), a directive without its list
/// or with an unclosed one. Prose that mentions rayshade (`rayshade: the
/// program`, `rayshade allows …`) is not a directive.
fn directive(body: &str) -> Directive {
    let skip_blanks = |mut i: usize| {
        while body[i..].starts_with([' ', '\t']) {
            i += 1;
        }
        i
    };
    for (start, word) in words(body) {
        let lower = word.to_ascii_lowercase();
        let exact = lower == "rayshade";
        let misspelt = word.len() >= 6 && edit_distance(&lower, "rayshade") <= 2;
        if !(exact || misspelt) {
            continue;
        }
        let mut at = skip_blanks(start + word.len());
        let colon = body[at..].starts_with(':');
        if colon {
            at = skip_blanks(at + 1);
        }
        let Some((d_start, d)) = words(&body[at..]).next().filter(|(o, _)| *o == 0) else {
            continue;
        };
        let d_start = at + d_start;
        let after = skip_blanks(d_start + d.len());
        let paren = body[after..].starts_with('(');
        let d_lower = d.to_ascii_lowercase();
        let known = DIRECTIVES.contains(&d_lower.as_str());
        let close_to = suggest(&d_lower, DIRECTIVES);
        let invalid = |end: usize, problem: String, help: String| Directive::Invalid {
            start,
            end,
            problem,
            help,
        };
        let end = if paren {
            body[after..]
                .find(')')
                .map_or(body.len(), |k| after + k + 1)
        } else {
            d_start + d.len()
        };
        if exact && colon && known {
            if !paren {
                return invalid(
                    end,
                    format!("`{d}` without a list of codes"),
                    format!("write the codes in parentheses: `rayshade: {d}(RS101)`"),
                );
            }
            let Some(k) = body[after + 1..].find(')') else {
                return invalid(
                    body.len(),
                    "the list of codes is not closed".into(),
                    "close it with `)`".into(),
                );
            };
            let close = after + 1 + k;
            if body[after + 1..close]
                .split(',')
                .all(|c| c.trim().is_empty())
            {
                return invalid(
                    close + 1,
                    format!("`{d}()` names no code"),
                    "name the codes or rules to allow, or remove the comment".into(),
                );
            }
            return Directive::Allow {
                whole_file: d_lower == "allow-file",
                start,
                open: after,
                close,
            };
        }
        let allowish = known || close_to.is_some();
        if !(allowish || exact && colon && paren) {
            continue;
        }
        if !(colon || paren) {
            // `rayshade allows …`: prose.
            continue;
        }
        let intended = if known {
            d_lower.as_str()
        } else {
            close_to.unwrap_or("allow")
        };
        let (problem, help) = if !exact {
            (
                format!("`{word}` is not `rayshade`"),
                format!("write `rayshade: {intended}(…)`"),
            )
        } else if !known {
            (
                format!("`{d}` is not a suppression directive"),
                match close_to {
                    Some(c) => format!(
                        "did you mean `{c}`? The directives are `allow(…)` and `allow-file(…)`"
                    ),
                    None => "the directives are `allow(…)` and `allow-file(…)`".into(),
                },
            )
        } else {
            (
                "`rayshade` without the `:` of a directive".into(),
                format!("write `rayshade: {intended}(…)`"),
            )
        };
        return invalid(end, problem, help);
    }
    Directive::None
}

/// A comment in raw file text: `(start, end, body start, body end)`.
fn comments(text: &str) -> Vec<(usize, usize, usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < b.len() {
        if b[i] == b'/' && b[i + 1] == b'*' {
            let end = text[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
            out.push((i, end, i + 2, end.saturating_sub(2).max(i + 2)));
            i = end;
        } else if b[i] == b'/' && b[i + 1] == b'/' {
            let end = memchr::memchr(b'\n', &b[i..]).map_or(b.len(), |k| i + k);
            out.push((i, end, i + 2, end));
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

/// The offset of the first token after `from`: blanks and comments skipped.
fn next_token(text: &str, mut from: usize) -> usize {
    let b = text.as_bytes();
    loop {
        while from < b.len() && b[from].is_ascii_whitespace() {
            from += 1;
        }
        if b.get(from) == Some(&b'/') && b.get(from + 1) == Some(&b'*') {
            from = text[from + 2..]
                .find("*/")
                .map_or(b.len(), |k| from + 2 + k + 2);
        } else if b.get(from) == Some(&b'/') && b.get(from + 1) == Some(&b'/') {
            from = memchr::memchr(b'\n', &b[from..]).map_or(b.len(), |k| from + k);
        } else {
            return from;
        }
    }
}

/// Where the line that holds the token before a comment starts, if the
/// comment follows a token on its line (an end-of-line suppression):
/// blanks and earlier comments are passed over.
fn token_before(text: &str, comments: &[(usize, usize, usize, usize)], i: usize) -> Option<usize> {
    let b = text.as_bytes();
    let mut p = comments[i].0;
    let mut j = i;
    loop {
        while p > 0 && matches!(b[p - 1], b' ' | b'\t' | b'\r') {
            p -= 1;
        }
        if p == 0 || b[p - 1] == b'\n' {
            return None;
        }
        if j > 0 && comments[j - 1].1 == p {
            j -= 1;
            p = comments[j].0;
            continue;
        }
        return Some(memchr::memrchr(b'\n', &b[..p]).map_or(0, |k| k + 1));
    }
}

impl Suppressions {
    /// Finds the suppression comments of every file of the unit.
    pub fn read(map: &SourceMap, scene: &Scene) -> Suppressions {
        let mut out = Suppressions::default();
        for (fi, f) in map.files.iter().enumerate() {
            let text: &str = &f.text;
            // memmem (SIMD) rather than `str::contains`: big files are
            // tens of megabytes with no suppression at all. A misspelled
            // directive keeps one of the two words.
            let finds = |w: &[u8]| memchr::memmem::find(text.as_bytes(), w).is_some();
            if !finds(b"rayshade") && !finds(b"allow") {
                continue;
            }
            let file = FileId(fi as u32);
            let span = |a: usize, b: usize| FileSpan::new(file, a as u32, b as u32);
            let all = comments(text);
            for (i, &(cs, ce, bs, be)) in all.iter().enumerate() {
                let body = &text[bs..be];
                let (whole_file, start, open, close) = match directive(body) {
                    Directive::None => continue,
                    Directive::Invalid {
                        start,
                        end,
                        problem,
                        help,
                    } => {
                        out.invalid.push(Invalid {
                            span: span(bs + start, bs + end),
                            problem,
                            help,
                        });
                        continue;
                    }
                    Directive::Allow {
                        whole_file,
                        start,
                        open,
                        close,
                    } => (whole_file, bs + start, bs + open, bs + close),
                };
                let mut entries = Vec::new();
                let mut pos = open + 1;
                for part in text[open + 1..close].split(',') {
                    let lead = part.len() - part.trim_start().len();
                    let word = part.trim();
                    let at = pos + lead;
                    pos += part.len() + 1;
                    if word.is_empty() {
                        continue;
                    }
                    entries.push(Entry {
                        written: word.to_string(),
                        span: span(at, at + word.len()),
                        code: find_code(word).map(|c| c.code),
                        used: Cell::new(false),
                    });
                }
                let line_end = |p: usize| {
                    memchr::memchr(b'\n', &text.as_bytes()[p..]).map_or(text.len(), |k| p + k)
                };
                let scope = if whole_file {
                    Scope::File
                } else if let Some(line) = token_before(text, &all, i) {
                    Scope::Line(line as u32, line_end(ce) as u32)
                } else {
                    let p = next_token(text, ce);
                    Scope::Item(p as u32, line_end(p) as u32)
                };
                out.list.push(Suppression {
                    file,
                    comment: span(cs, ce),
                    directive: span(start, close + 1),
                    list: span(open, close + 1),
                    scope,
                    entries,
                });
            }
        }
        out.extend_to_items(map, scene);
        out
    }

    /// Widens `allow(...)` scopes to the extent of the item that starts
    /// where they point.
    fn extend_to_items(&mut self, map: &SourceMap, scene: &Scene) {
        // Several comments may stand before one item.
        let mut wanted: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (i, s) in self.list.iter().enumerate() {
            if let Scope::Item(start, _) = s.scope {
                wanted.entry((s.file.0, start)).or_default().push(i);
            }
        }
        if wanted.is_empty() {
            return;
        }
        let mut consider = |span: Span| {
            let Some(r) = map.resolve(span) else { return };
            for &i in wanted
                .get(&(r.span.file.0, r.span.start))
                .into_iter()
                .flatten()
            {
                if let Scope::Item(_, end) = &mut self.list[i].scope {
                    *end = (*end).max(r.span.end);
                }
            }
        };
        for n in &scene.nodes {
            consider(n.span);
        }
        for o in &scene.objects {
            consider(o.span);
        }
        for l in &scene.lights {
            consider(l.span);
        }
        for s in &scene.surfaces[1..] {
            consider(s.span);
        }
        for v in &scene.variables {
            consider(v.span);
        }
    }

    /// The entry that suppresses a finding: one naming its code, of a
    /// comment whose scope holds one of the finding's labels.
    fn covers(&self, d: &Diagnostic) -> Option<&Entry> {
        if d.severity == Severity::Error && d.code.code.starts_with("RS0") {
            return None;
        }
        self.list.iter().find_map(|s| {
            let inside = |at: &FileSpan| {
                at.file == s.file
                    && match s.scope {
                        Scope::File => true,
                        Scope::Item(a, b) | Scope::Line(a, b) => {
                            at.start >= a && at.start < b.max(a + 1)
                        }
                    }
            };
            if !d.labels.iter().any(|l| inside(&l.span)) {
                return None;
            }
            s.entries.iter().find(|e| e.code == Some(d.code.code))
        })
    }

    /// Drops the suppressed diagnostics, noting which entries were used.
    pub fn apply(&self, diags: Vec<Diagnostic>, _map: &SourceMap) -> Vec<Diagnostic> {
        if self.list.is_empty() {
            return diags;
        }
        diags
            .into_iter()
            .filter(|d| match self.covers(d) {
                Some(e) => {
                    e.used.set(true);
                    false
                }
                None => true,
            })
            .collect()
    }

    /// RS590 findings for entries that suppressed nothing.
    pub fn unused(&self, map: &SourceMap, settings: &LintSettings) -> Vec<Diagnostic> {
        let mut out = Vec::new();
        for s in &self.list {
            let unused: Vec<&Entry> = s.entries.iter().filter(|e| !e.used.get()).collect();
            if unused.is_empty() {
                continue;
            }
            for e in &unused {
                let why = match e.code {
                    None => format!("`{}` is not a known code or rule name", e.written),
                    Some(c) => {
                        let enabled = super::find_rule(c).map_or(true, |r| settings.enabled(r));
                        if enabled {
                            format!("nothing reported here is `{}`", e.written)
                        } else {
                            format!("`{}` is not enabled", e.written)
                        }
                    }
                };
                let mut d = Diagnostic::new(
                    code::UNUSED_SUPPRESSION,
                    format!("unused suppression of `{}`", e.written),
                )
                .with_file_label(e.span, Some(why))
                .with_help("remove it, so that it does not hide a later finding");
                let all = unused.len() == s.entries.len();
                let fix = if all {
                    remove_directive(map, s)
                } else {
                    remove_entry(map, s, e)
                        .map(|edits| (format!("Remove `{}` from the list", e.written), edits))
                };
                if let Some((title, edits)) = fix {
                    // Unsafe: the code may be for a finding of another
                    // run (`--deep`, another selection) or one that comes
                    // back with the next edit.
                    d = d.with_fix(Fix {
                        title,
                        edits,
                        applicability: Applicability::Unsafe,
                    });
                }
                out.push(d);
                if all {
                    // One finding per comment removes the whole comment.
                    break;
                }
            }
        }
        out
    }

    /// RS591 findings for comments that look like a directive but are not
    /// one: they suppress nothing, and whoever wrote them thinks they do.
    pub fn invalid(&self) -> Vec<Diagnostic> {
        self.invalid
            .iter()
            .map(|i| {
                Diagnostic::new(
                    code::INVALID_SUPPRESSION,
                    format!("this comment suppresses nothing: {}", i.problem),
                )
                .with_file_label(i.span, Some("not a suppression".into()))
                .with_help(i.help.clone())
            })
            .collect()
    }
}

/// Removes a suppression's directive from its comment, and the comment
/// (with its line when nothing else is on it) only when nothing else is
/// in it: the rest of the comment is the author's text.
fn remove_directive(map: &SourceMap, s: &Suppression) -> Option<(String, Vec<Edit>)> {
    let f = map.files.get(s.file.0 as usize)?;
    let text: &str = &f.text;
    let (cs, ce) = (s.comment.start as usize, s.comment.end as usize);
    let (ds, de) = (s.directive.start as usize, s.directive.end as usize);
    let body_start = cs + 2;
    let body_end = if text[cs..].starts_with("/*") && text[..ce].ends_with("*/") {
        ce - 2
    } else {
        ce
    };
    let rest_blank = text[body_start..ds].trim().is_empty() && text[de..body_end].trim().is_empty();
    if rest_blank {
        return Some((
            "Remove the suppression comment".into(),
            remove_comment(map, s.comment),
        ));
    }
    // The directive and the blanks after it, or else before it.
    let b = text.as_bytes();
    let (mut a, mut z) = (ds, de);
    while z < body_end && matches!(b[z], b' ' | b'\t') {
        z += 1;
    }
    if z == de || text[z..body_end].trim().is_empty() {
        z = de;
        while a > body_start && matches!(b[a - 1], b' ' | b'\t') {
            a -= 1;
        }
    }
    Some((
        "Remove the suppression, keep the rest of the comment".into(),
        vec![Edit {
            span: FileSpan::new(s.file, a as u32, z as u32),
            replacement: String::new(),
        }],
    ))
}

/// Removes a comment, and its line when nothing else is on it.
fn remove_comment(map: &SourceMap, c: FileSpan) -> Vec<Edit> {
    let Some(f) = map.files.get(c.file.0 as usize) else {
        return Vec::new();
    };
    let b = f.text.as_bytes();
    let (mut s, mut e) = (c.start as usize, c.end as usize);
    let mut ls = s;
    while ls > 0 && matches!(b[ls - 1], b' ' | b'\t') {
        ls -= 1;
    }
    let mut le = e;
    while le < b.len() && matches!(b[le], b' ' | b'\t') {
        le += 1;
    }
    let line_start = ls == 0 || b[ls - 1] == b'\n';
    let line_end = le >= b.len() || b[le] == b'\n';
    if line_start && line_end {
        s = ls;
        e = (le + 1).min(b.len());
    } else if line_end {
        // At the end of a line: no blanks left behind.
        s = ls;
        e = le;
    } else if le > e {
        e = le;
    }
    vec![Edit {
        span: FileSpan::new(c.file, s as u32, e as u32),
        replacement: String::new(),
    }]
}

/// Removes one code and its comma from a list.
fn remove_entry(map: &SourceMap, s: &Suppression, e: &Entry) -> Option<Vec<Edit>> {
    let f = map.files.get(s.file.0 as usize)?;
    let b = f.text.as_bytes();
    let (mut a, mut z) = (e.span.start as usize, e.span.end as usize);
    // Take the comma after (and blanks), or else the one before.
    let mut k = z;
    while k < b.len() && b[k] == b' ' {
        k += 1;
    }
    if b.get(k) == Some(&b',') {
        z = k + 1;
        while z < b.len() && b[z] == b' ' {
            z += 1;
        }
    } else {
        let mut j = a;
        while j > s.list.start as usize && b[j - 1] == b' ' {
            j -= 1;
        }
        if j > 0 && b[j - 1] == b',' {
            a = j - 1;
        }
    }
    Some(vec![Edit {
        span: FileSpan::new(s.file, a as u32, z as u32),
        replacement: String::new(),
    }])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_next_tokens() {
        let t = "a /* x */ b // y\n  /* z */ c";
        let c = comments(t);
        assert_eq!(c.len(), 3);
        assert_eq!(&t[c[0].2..c[0].3], " x ");
        assert_eq!(next_token(t, c[1].1), t.find('c').unwrap());
    }
}
