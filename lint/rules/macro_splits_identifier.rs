//! ## What it does
//! Finds rayshade names such as `planet.map` or `my-surf` that contain, as
//! a part between `.` or `-`, the name of a macro the file `#define`s.
//!
//! ## Why is this bad?
//! The C preprocessor tokenizes C-style: it splits `planet.map` into
//! `planet`, `.`, `map` and `my-surf` into `my`, `-`, `surf`, and expands a
//! macro named `map` or `surf` *inside* the rayshade name (docs/language.md#preprocessor).
//! The file then names another file or surface than it says, depending on
//! which macros are defined.
//!
//! ## Example
//! ```text
//! #define map 4
//! texture marble planet.map     /* cpp makes it `planet.4` */
//! ```
//! Use instead: rename the macro (`MAP_SIZE`).
//!
//! ## Fix safety
//! No fix.

use std::collections::HashSet;

use crate::diagnostic::Diagnostic;
use crate::lint::code;
use crate::span::{FileSpan, SourceMap};

/// The findings, from the files' text only, so that a big scene's tens of
/// megabytes can be scanned on a thread of their own (`checker::run`).
pub(crate) fn find(map: &SourceMap) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let mut macros: HashSet<String> = HashSet::new();
    for f in &map.files {
        // Directive lines start with `#` after white space: look at each
        // `#` (memchr: a big scene is tens of megabytes of other lines).
        let bytes = f.text.as_bytes();
        for at in memchr::memchr_iter(b'#', bytes) {
            let start = memchr::memrchr(b'\n', &bytes[..at]).map_or(0, |k| k + 1);
            if !f.text[start..at].trim_start().is_empty() {
                continue;
            }
            let end = memchr::memchr(b'\n', &bytes[at..]).map_or(bytes.len(), |k| at + k);
            let rest = &f.text[at + 1..end];
            let Some(rest) = rest.trim_start().strip_prefix("define") else {
                continue;
            };
            let name: String = rest
                .trim_start()
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                macros.insert(name);
            }
        }
    }
    if macros.is_empty() {
        return out;
    }
    let mut seen: HashSet<(u32, u32)> = HashSet::new();
    for (fi, f) in map.files.iter().enumerate() {
        let bytes = f.text.as_bytes();
        let mut i = 0;
        let mut line_start = true;
        while i < bytes.len() {
            let b = bytes[i];
            if b == b'/' && bytes.get(i + 1) == Some(&b'*') {
                i = f.text[i + 2..]
                    .find("*/")
                    .map_or(bytes.len(), |k| i + 2 + k + 2);
                continue;
            }
            if b == b'/' && bytes.get(i + 1) == Some(&b'/') || (line_start && b == b'#') {
                i = memchr::memchr(b'\n', &bytes[i..]).map_or(bytes.len(), |k| i + k);
                continue;
            }
            if b == b'\n' {
                line_start = true;
                i += 1;
                continue;
            }
            if b == b' ' || b == b'\t' {
                i += 1;
                continue;
            }
            line_start = false;
            if b.is_ascii_alphabetic() {
                let s = i;
                while i < bytes.len()
                    && (bytes[i].is_ascii_alphanumeric() || matches!(bytes[i], b'.' | b'_' | b'-'))
                {
                    i += 1;
                }
                let word = &f.text[s..i];
                if !word.contains(['.', '-']) {
                    continue;
                }
                if let Some(part) = word.split(['.', '-']).find(|p| macros.contains(*p)) {
                    if !seen.insert((fi as u32, s as u32)) {
                        continue;
                    }
                    let span = FileSpan::new(crate::span::FileId(fi as u32), s as u32, i as u32);
                    let d = Diagnostic::new(
                        code::MACRO_SPLITS_IDENTIFIER,
                        format!("cpp expands the macro `{part}` inside the name `{word}`"),
                    )
                    .with_file_label(span, Some(format!("`{part}` is a macro")))
                    .with_help(
                        "cpp splits rayshade names at `.` and `-` and expands macros in the parts; \
                         rename the macro (e.g. in capitals)",
                    );
                    out.push(d);
                }
                continue;
            }
            i += 1;
        }
    }
    out
}
