//! Mode `-u`: no preprocessing, only the reference lexer's own handling of
//! first-column `#` lines (LANGUAGE.md §2.3).
//!
//! A `#` in the first column (outside a comment) starts a line marker:
//! `# N "file" [anything]`, `# N`, `#line N "file"` or `#line N`. It sets
//! the logical line (and file name) of the next line and is dropped from
//! the output. A `#` followed by nothing but blanks is accepted silently.
//! Anything else is what the original rayshade rejects with "unknown '#'
//! control"; here it is RS009 and the line is dropped. `//` is not a
//! comment in this mode, so it stays in the text (the lexer reports it).

use std::sync::Arc;

use memchr::{memchr, memchr2, memmem};

use crate::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::limits::MAX_LINE_NUMBER;
use crate::span::{FileId, FileSpan, LineDirective, Segment, SharedText, SourceMap};

/// What a first-column `#` line is.
#[derive(Debug, PartialEq, Eq)]
enum HashLine {
    /// A line marker: the next line is `line`, maybe in file `name`.
    Marker { line: u32, name: Option<Arc<str>> },
    /// A line marker claiming a line past [`MAX_LINE_NUMBER`]; the range
    /// of its number.
    OutOfRange { number: (usize, usize) },
    /// `#` and blanks.
    Blank,
    /// Anything else; the range of the word after `#` (for the label).
    Unknown { word: (usize, usize) },
}

/// Runs the `-u` mode over the main file: fills the file's line directives
/// and the map's segments and returns the output text (the file's own text
/// when it has no `#` lines).
pub(super) fn run(map: &mut SourceMap, file: FileId, diags: &mut Diagnostics) -> SharedText {
    let text = map.file(file).text.clone();
    let b = text.as_bytes();
    let lines = hash_lines(b);
    if lines.is_empty() {
        map.push_segment(Segment {
            out_start: 0,
            file,
            file_start: 0,
            file_len: b.len() as u32,
            exact: true,
            expansion: None,
        });
        map.output_len = b.len() as u32;
        return text;
    }
    let mut out = String::with_capacity(text.len());
    let mut copied = 0usize;
    let mut physical_line = 0u32;
    let mut counted_to = 0usize;
    for start in lines {
        let end = memchr(b'\n', &b[start..]).map_or(b.len(), |i| start + i);
        copy(map, &mut out, &text, file, copied, start);
        copied = end; // the newline itself is kept
        let line_text = text.get(start..end).unwrap_or("");
        match classify(line_text) {
            HashLine::Marker { line, name } => {
                physical_line += count_newlines(&b[counted_to..start]);
                counted_to = start;
                map.file_mut(file).line_directives.push(LineDirective {
                    next_line: physical_line + 1,
                    logical_line: line,
                    name,
                });
            }
            HashLine::OutOfRange { number } => {
                let digits = text.get(start + number.0..start + number.1).unwrap_or("");
                diags.push(
                    Diagnostic::new(
                        codes::INVALID_DIRECTIVE,
                        format!("line number {digits} out of range in line marker; the marker is ignored"),
                    )
                    .with_file_label(
                        FileSpan::new(file, (start + number.0) as u32, (start + number.1) as u32),
                        None,
                    )
                    .with_help(format!("a line marker may claim lines 0 to {MAX_LINE_NUMBER}")),
                );
            }
            HashLine::Blank => {}
            HashLine::Unknown { word } => {
                let label_end = if word.1 > word.0 { start + word.1 } else { end };
                let what = text.get(start..label_end).unwrap_or("#").trim_end();
                diags.push(
                    Diagnostic::new(
                        codes::DIRECTIVE_WITHOUT_CPP,
                        format!("`{what}` line without the C preprocessor"),
                    )
                    .with_file_label(
                        FileSpan::new(file, start as u32, label_end as u32),
                        Some("only a line marker (`# N \"file\"` or `#line N`) is allowed here".into()),
                    )
                    .with_note(
                        "the original rayshade stops with \"unknown '#' control\" when it reads this without cpp",
                        None,
                    )
                    .with_help("run without `-u` so the file goes through the C preprocessor, or remove the line"),
                );
            }
        }
    }
    copy(map, &mut out, &text, file, copied, b.len());
    map.output_len = out.len() as u32;
    SharedText::from(out)
}

fn copy(map: &mut SourceMap, out: &mut String, text: &str, file: FileId, from: usize, to: usize) {
    if to <= from {
        return;
    }
    let Some(s) = text.get(from..to) else {
        return;
    };
    map.push_segment(Segment {
        out_start: out.len() as u32,
        file,
        file_start: from as u32,
        file_len: s.len() as u32,
        exact: true,
        expansion: None,
    });
    out.push_str(s);
}

fn count_newlines(b: &[u8]) -> u32 {
    memchr::memchr_iter(b'\n', b).count() as u32
}

/// Offsets of the first-column `#` that are not inside a comment.
fn hash_lines(b: &[u8]) -> Vec<usize> {
    let mut found = Vec::new();
    let mut i = 0;
    while let Some(k) = memchr2(b'#', b'/', &b[i..]) {
        let p = i + k;
        if b[p] == b'#' {
            if p == 0 || b[p - 1] == b'\n' {
                found.push(p);
            }
            i = p + 1;
        } else if b.get(p + 1) == Some(&b'*') {
            match memmem::find(&b[p + 2..], b"*/") {
                Some(e) => i = p + 2 + e + 2,
                // Unterminated: the rest is a comment; the lexer reports it.
                None => break,
            }
        } else {
            i = p + 1;
        }
    }
    found
}

fn is_blank(c: char) -> bool {
    c == ' ' || c == '\t'
}

/// Reads a first-column `#` line the way the reference lexer does.
fn classify(line: &str) -> HashLine {
    let after_hash = line.get(1..).unwrap_or("");
    let rest = after_hash.trim_start_matches(is_blank);
    let lead = line.len() - rest.len();
    if rest.is_empty() {
        return HashLine::Blank;
    }
    let word_end = rest
        .find(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .unwrap_or(rest.len());
    // No word (`#é`, `#{`): label the first character, whole; one byte
    // would split a multi-byte one and give a span that is not text.
    let first_char = rest.chars().next().map_or(1, char::len_utf8);
    let unknown = HashLine::Unknown {
        word: (0, lead + word_end.max(first_char)),
    };
    let numbered = if let Some(after) = rest.strip_prefix("line") {
        // `#line` needs a blank before the number.
        if !after.starts_with(is_blank) {
            return unknown;
        }
        after.trim_start_matches(is_blank)
    } else {
        rest
    };
    let digits = numbered.bytes().take_while(u8::is_ascii_digit).count();
    if digits == 0 {
        return unknown;
    }
    // The reference's atoi overflows past `int`; a claim past
    // MAX_LINE_NUMBER is reported and the marker ignored.
    let at = line.len() - numbered.len();
    let Some(line_no) = numbered[..digits]
        .parse::<u32>()
        .ok()
        .filter(|&n| n <= MAX_LINE_NUMBER)
    else {
        return HashLine::OutOfRange {
            number: (at, at + digits),
        };
    };
    let after = &numbered[digits..];
    let tail = after.trim_start_matches(is_blank);
    if tail.is_empty() {
        return HashLine::Marker {
            line: line_no,
            name: None,
        };
    }
    if !after.starts_with(is_blank) && !after.starts_with('"') {
        return unknown;
    }
    let Some(quoted) = tail.strip_prefix('"') else {
        return unknown;
    };
    let Some(close) = quoted.find('"') else {
        return unknown;
    };
    let name = &quoted[..close];
    let name = if name.is_empty() { "stdin" } else { name };
    HashLine::Marker {
        line: line_no,
        name: Some(name.into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn marker(line: u32, name: Option<&str>) -> HashLine {
        HashLine::Marker {
            line,
            name: name.map(Into::into),
        }
    }

    #[test]
    fn marker_shapes() {
        assert_eq!(classify("# 12 \"a.ray\" 1 3"), marker(12, Some("a.ray")));
        assert_eq!(classify("# 12"), marker(12, None));
        assert_eq!(classify("#line 7 \"b\""), marker(7, Some("b")));
        assert_eq!(classify("#  line 7"), marker(7, None));
        assert_eq!(classify("# 3 \"\""), marker(3, Some("stdin")));
        assert_eq!(classify("#   \t"), HashLine::Blank);
        assert_eq!(classify("#"), HashLine::Blank);
        assert!(matches!(
            classify("#define X 1"),
            HashLine::Unknown { word: (0, 7) }
        ));
        assert!(matches!(classify("#line"), HashLine::Unknown { .. }));
        assert!(matches!(classify("# 3 x"), HashLine::Unknown { .. }));
        assert!(matches!(classify("# 3 \"x"), HashLine::Unknown { .. }));
        assert!(matches!(classify("#linex 3"), HashLine::Unknown { .. }));
    }

    #[test]
    fn only_first_column_outside_comments() {
        assert_eq!(hash_lines(b"#a\n #b\n/*\n#c */\n#d"), vec![0, 16]);
        assert_eq!(hash_lines(b"x /* \n#a"), Vec::<usize>::new());
    }
}
