//! Inline suppression comments, read from the files as written (before
//! preprocessing, so they work in included files and next to macros):
//!
//! * `/* rayshade: allow(RS101, unused-object) */` — for the next item: the
//!   object, light, surface, option or definition that starts after the
//!   comment (its whole extent, so a comment before a `list` covers its
//!   members); when no item starts there, the rest of that line;
//! * `/* rayshade: allow-file(RS302) */` — anywhere in a file, for the
//!   whole file.
//!
//! Codes may be written as numbers or rule names. Front-end errors cannot
//! be suppressed. Codes that suppressed nothing are reported by
//! `RS590 unused-suppression` (see `lint/rules/unused_suppression.rs`).

use std::cell::Cell;
use std::collections::HashMap;

use super::{code, find_code, LintSettings};
use crate::diagnostic::{Applicability, Diagnostic, Edit, Fix, Severity};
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
    /// File offsets `start..end` of the item the comment applies to.
    Range(u32, u32),
}

#[derive(Debug)]
struct Suppression {
    file: FileId,
    /// The whole comment.
    comment: FileSpan,
    /// The `(...)` list.
    list: FileSpan,
    scope: Scope,
    entries: Vec<Entry>,
}

/// The suppression comments of one unit.
#[derive(Debug, Default)]
pub struct Suppressions {
    list: Vec<Suppression>,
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

impl Suppressions {
    /// Finds the suppression comments of every file of the unit.
    pub fn read(map: &SourceMap, scene: &Scene) -> Suppressions {
        let mut list = Vec::new();
        for (fi, f) in map.files.iter().enumerate() {
            let text: &str = &f.text;
            // memmem (SIMD) rather than `str::contains`: big files are
            // tens of megabytes with no suppression at all.
            if memchr::memmem::find(text.as_bytes(), b"rayshade:").is_none() {
                continue;
            }
            let file = FileId(fi as u32);
            for (cs, ce, bs, be) in comments(text) {
                let body = &text[bs..be];
                let Some(at) = body.find("rayshade:") else {
                    continue;
                };
                let rest = &body[at + "rayshade:".len()..];
                let trimmed = rest.trim_start();
                let (whole_file, after) = if let Some(r) = trimmed.strip_prefix("allow-file") {
                    (true, r)
                } else if let Some(r) = trimmed.strip_prefix("allow") {
                    (false, r)
                } else {
                    continue;
                };
                let after_trim = after.trim_start();
                let Some(inner) = after_trim.strip_prefix('(') else {
                    continue;
                };
                let Some(close) = inner.find(')') else {
                    continue;
                };
                let open_at = be - after_trim.len();
                let inner_start = open_at + 1;
                let list_span =
                    FileSpan::new(file, open_at as u32, (inner_start + close + 1) as u32);
                let mut entries = Vec::new();
                let mut pos = inner_start;
                for part in inner[..close].split(',') {
                    let lead = part.len() - part.trim_start().len();
                    let word = part.trim();
                    let start = pos + lead;
                    pos += part.len() + 1;
                    if word.is_empty() {
                        continue;
                    }
                    entries.push(Entry {
                        written: word.to_string(),
                        span: FileSpan::new(file, start as u32, (start + word.len()) as u32),
                        code: find_code(word).map(|c| c.code),
                        used: Cell::new(false),
                    });
                }
                let scope = if whole_file {
                    Scope::File
                } else {
                    let p = next_token(text, ce);
                    let line_end =
                        memchr::memchr(b'\n', &text.as_bytes()[p..]).map_or(text.len(), |k| p + k);
                    Scope::Range(p as u32, line_end as u32)
                };
                list.push(Suppression {
                    file,
                    comment: FileSpan::new(file, cs as u32, ce as u32),
                    list: list_span,
                    scope,
                    entries,
                });
            }
        }
        let mut s = Suppressions { list };
        s.extend_to_items(map, scene);
        s
    }

    /// Widens `allow(...)` scopes to the extent of the item that starts
    /// where they point.
    fn extend_to_items(&mut self, map: &SourceMap, scene: &Scene) {
        let wanted: HashMap<(u32, u32), usize> = self
            .list
            .iter()
            .enumerate()
            .filter_map(|(i, s)| match s.scope {
                Scope::Range(start, _) => Some(((s.file.0, start), i)),
                Scope::File => None,
            })
            .collect();
        if wanted.is_empty() {
            return;
        }
        let mut consider = |span: Span| {
            let Some(r) = map.resolve(span) else { return };
            if let Some(&i) = wanted.get(&(r.span.file.0, r.span.start)) {
                if let Scope::Range(_, end) = &mut self.list[i].scope {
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

    fn covers(&self, d: &Diagnostic) -> Option<&Entry> {
        if d.severity == Severity::Error && d.code.code.starts_with("RS0") {
            return None;
        }
        let at = d.primary()?;
        self.list.iter().find_map(|s| {
            if s.file != at.file {
                return None;
            }
            let inside = match s.scope {
                Scope::File => true,
                Scope::Range(a, b) => at.start >= a && at.start < b.max(a + 1),
            };
            if !inside {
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
                    Some(remove_comment(map, s.comment))
                } else {
                    remove_entry(map, s, e)
                };
                if let Some(edits) = fix {
                    d = d.with_fix(Fix {
                        title: if all {
                            "Remove the suppression comment".into()
                        } else {
                            format!("Remove `{}` from the list", e.written)
                        },
                        edits,
                        applicability: Applicability::Safe,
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
    if line_start && (le >= b.len() || b[le] == b'\n') {
        s = ls;
        e = (le + 1).min(b.len());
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
