//! cpp's tokenization: C preprocessing tokens over bytes.
//!
//! This is *not* rayshade's lexer. cpp splits `planet.map` into `planet`,
//! `.`, `map` and keeps `1e5` or `0x10` as one pp-number, and that is what
//! decides which words a macro can replace. Only the spelling boundaries
//! matter here; values are computed where needed (`#if`).

use crate::span::{ExpansionId, FileId, FileSpan, SharedText};

/// Byte classes for the scanners' hot loops.
pub(super) const PLAIN: u8 = 0;
pub(super) const BLANK: u8 = 1;
pub(super) const NEWLINE: u8 = 2;
pub(super) const IDENT: u8 = 3;
pub(super) const DIGIT: u8 = 4;
pub(super) const DOT: u8 = 5;
pub(super) const SLASH: u8 = 6;
pub(super) const QUOTE: u8 = 7;
pub(super) const HASH: u8 = 8;
pub(super) const BACKSLASH: u8 = 9;

/// The class of every byte (see the constants above).
pub(super) static CLASS: [u8; 256] = build_classes();

const fn build_classes() -> [u8; 256] {
    let mut t = [PLAIN; 256];
    let mut i = 0;
    while i < 256 {
        let b = i as u8;
        t[i] = if b == b' ' || b == b'\t' || b == b'\r' || b == 0x0b || b == 0x0c {
            BLANK
        } else if b == b'\n' {
            NEWLINE
        } else if b.is_ascii_alphabetic() || b == b'_' || b == b'$' || b >= 0x80 {
            // GCC accepts `$` and (UTF-8) extended characters in identifiers.
            IDENT
        } else if b.is_ascii_digit() {
            DIGIT
        } else if b == b'.' {
            DOT
        } else if b == b'/' {
            SLASH
        } else if b == b'"' || b == b'\'' {
            QUOTE
        } else if b == b'#' {
            HASH
        } else if b == b'\\' {
            BACKSLASH
        } else {
            PLAIN
        };
        i += 1;
    }
    t
}

#[inline]
pub(super) fn class(b: u8) -> u8 {
    CLASS[b as usize]
}

#[inline]
pub(super) fn is_ident_char(b: u8) -> bool {
    matches!(class(b), IDENT | DIGIT)
}

/// White space inside a line (cpp also counts CR, VT and FF).
#[inline]
pub(super) fn is_blank(b: u8) -> bool {
    class(b) == BLANK
}

/// The kind of a preprocessing token (plus the expander's internal kinds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    Ident,
    Number,
    /// A string literal `"…"`.
    Str,
    /// A character constant `'…'`.
    Char,
    Punct,
    /// Any other character, or an unterminated literal (which runs to the
    /// end of the line, as GCC lexes it).
    Other,
    /// Marks a macro boundary for the output spacing rules (GCC's
    /// `CPP_PADDING`); never printed.
    Padding,
    /// An empty argument next to `##`; removed after pasting.
    Placemarker,
    /// A parameter reference in a macro body.
    Param(u16),
    /// `#param` in a function-like macro body.
    Stringify(u16),
}

/// White space came before the token (for padding tokens: before the
/// token the padding stands for).
pub(super) const PREV_WHITE: u8 = 1;
/// The token names a macro that was disabled when it was read ("painted
/// blue"): it is never expanded again.
pub(super) const NO_EXPAND: u8 = 2;
/// The token is followed by `##` in a macro body.
pub(super) const PASTE_LEFT: u8 = 4;
/// A padding token with no source token (GCC's `pfile->avoid_paste`).
pub(super) const SRC_NULL: u8 = 8;
/// The name of a macro call that failed (reported): printed as it is, and
/// marked in [`crate::span::SourceMap::rejected`] for the parser.
pub(super) const REJECTED: u8 = 16;

/// A preprocessing token with its origin. Small and `Copy`: a spelling
/// that is not file text lives in [`Texts`].
#[derive(Clone, Copy, Debug)]
pub(super) struct Tok {
    pub kind: Kind,
    pub flags: u8,
    /// Where the token is spelled.
    pub file: FileId,
    pub start: u32,
    pub end: u32,
    /// 0 when the spelling is exactly `file[start..end]`; otherwise the
    /// [`Texts`] entry holding it (tokens made by `#`, `##`, builtins, or
    /// lexed across a backslash-newline).
    pub text: u32,
    /// The macro expansion that produced the token, if any.
    pub expansion: Option<ExpansionId>,
}

impl Tok {
    pub fn new(kind: Kind, file: FileId, start: usize, end: usize) -> Tok {
        Tok {
            kind,
            flags: 0,
            file,
            start: start as u32,
            end: end as u32,
            text: 0,
            expansion: None,
        }
    }

    /// A padding token standing for `source` (its white space), or for
    /// nothing when `source` is `None`.
    pub fn padding(source: Option<&Tok>, file: FileId) -> Tok {
        let mut t = Tok::new(Kind::Padding, file, 0, 0);
        match source {
            Some(s) => {
                t.flags = s.flags & PREV_WHITE;
                t.start = s.start;
                t.end = s.start;
                t.file = s.file;
            }
            None => t.flags = SRC_NULL,
        }
        t
    }

    pub fn prev_white(&self) -> bool {
        self.flags & PREV_WHITE != 0
    }

    pub fn span(&self) -> FileSpan {
        FileSpan::new(self.file, self.start, self.end)
    }

    /// True when the output text is exactly the file text at the origin.
    pub fn exact(&self) -> bool {
        self.text == 0
    }
}

/// The texts token spellings refer to: every file's text by id, and the
/// spellings the preprocessor made (kept until the unit is done).
#[derive(Default)]
pub(super) struct Texts {
    pub files: Vec<SharedText>,
    made: Vec<Box<str>>,
}

impl Texts {
    pub fn new(files: Vec<SharedText>) -> Texts {
        Texts {
            files,
            made: Vec::new(),
        }
    }

    /// Keeps a made spelling; the value for [`Tok::text`].
    pub fn make(&mut self, s: impl Into<Box<str>>) -> u32 {
        self.made.push(s.into());
        self.made.len() as u32
    }

    pub fn file(&self, file: FileId) -> Option<&SharedText> {
        self.files.get(file.0 as usize)
    }
}

/// The spelling of a token.
pub(super) fn spelling<'a>(texts: &'a Texts, t: &Tok) -> &'a str {
    if t.text != 0 {
        return texts.made.get(t.text as usize - 1).map_or("", |s| s);
    }
    texts
        .files
        .get(t.file.0 as usize)
        .and_then(|text| text.get(t.start as usize..t.end as usize))
        .unwrap_or("")
}

/// End of the identifier starting at `i`.
#[inline]
pub(super) fn ident_end(b: &[u8], mut i: usize) -> usize {
    i += 1;
    while i < b.len() && is_ident_char(b[i]) {
        i += 1;
    }
    i
}

/// End of the pp-number starting at `i` (a digit, or `.` and a digit):
/// `{digit | letter | _ | . | e+ | e- | p+ | p- }`.
#[inline]
pub(super) fn number_end(b: &[u8], mut i: usize) -> usize {
    i += 1;
    while let Some(&c) = b.get(i) {
        let exponent_sign =
            matches!(c, b'+' | b'-') && matches!(b[i - 1], b'e' | b'E' | b'p' | b'P');
        if exponent_sign || is_ident_char(c) || c == b'.' {
            i += 1;
        } else {
            break;
        }
    }
    i
}

/// End of the string or character literal starting at `i` and whether it
/// was closed. An unclosed literal ends at the end of the line (it is then
/// GCC's `CPP_OTHER` token covering the rest of the line).
pub(super) fn literal_end(b: &[u8], i: usize) -> (usize, bool) {
    let quote = b[i];
    let mut j = i + 1;
    while let Some(&c) = b.get(j) {
        if c == b'\\' {
            j += 2;
        } else if c == quote {
            return (j + 1, true);
        } else if c == b'\n' {
            return (j, false);
        } else {
            j += 1;
        }
    }
    (b.len(), false)
}

/// The canonical spelling of a punctuator: the digraphs `<: :> <% %> %:
/// %:%:` are C's spellings of `[ ] { } # ##`.
pub(super) fn canonical_punct(s: &[u8]) -> &[u8] {
    match s {
        b"<:" => b"[",
        b":>" => b"]",
        b"<%" => b"{",
        b"%>" => b"}",
        b"%:" => b"#",
        b"%:%:" => b"##",
        other => other,
    }
}

/// Length of the C punctuator at the start of `b` (maximal munch), or 0.
#[inline]
fn punct_len(b: &[u8]) -> usize {
    let at = |k: usize| b.get(k).copied().unwrap_or(0);
    let (c0, c1) = (at(0), at(1));
    match c0 {
        b'%' => match c1 {
            b':' if at(2) == b'%' && at(3) == b':' => 4,
            b':' | b'=' | b'>' => 2,
            _ => 1,
        },
        b'.' => {
            if c1 == b'.' && at(2) == b'.' {
                3
            } else {
                1
            }
        }
        b'<' => match c1 {
            b'<' if at(2) == b'=' => 3,
            b'<' | b'=' | b':' | b'%' => 2,
            _ => 1,
        },
        b'>' => match c1 {
            b'>' if at(2) == b'=' => 3,
            b'>' | b'=' => 2,
            _ => 1,
        },
        b'-' => 1 + usize::from(matches!(c1, b'>' | b'-' | b'=')),
        b'+' => 1 + usize::from(matches!(c1, b'+' | b'=')),
        b'&' => 1 + usize::from(matches!(c1, b'&' | b'=')),
        b'|' => 1 + usize::from(matches!(c1, b'|' | b'=')),
        b'=' | b'!' | b'*' | b'/' | b'^' => 1 + usize::from(c1 == b'='),
        b'#' => 1 + usize::from(c1 == b'#'),
        b':' => 1 + usize::from(c1 == b'>'),
        b'[' | b']' | b'(' | b')' | b'{' | b'}' | b'~' | b'?' | b';' | b',' => 1,
        _ => 0,
    }
}

/// End of the punctuator (or other single character) starting at `i`.
pub(super) fn punct_end(b: &[u8], i: usize) -> (Kind, usize) {
    match punct_len(b.get(i..).unwrap_or(&[])) {
        0 => (Kind::Other, i + 1),
        n => (Kind::Punct, i + n),
    }
}

/// Lexes the token at `i`, which is not white space or a comment start.
pub(super) fn lex_one(b: &[u8], i: usize) -> (Kind, usize) {
    let Some(&c) = b.get(i) else {
        return (Kind::Other, i);
    };
    match class(c) {
        IDENT => (Kind::Ident, ident_end(b, i)),
        DIGIT => (Kind::Number, number_end(b, i)),
        DOT if b.get(i + 1).is_some_and(u8::is_ascii_digit) => (Kind::Number, number_end(b, i)),
        QUOTE => match literal_end(b, i) {
            (end, true) if c == b'"' => (Kind::Str, end),
            (end, true) => (Kind::Char, end),
            (end, false) => (Kind::Other, end),
        },
        _ => punct_end(b, i),
    }
}

/// Whether a backslash-newline (`\` `\n` or `\` `\r\n`) starts at `i`;
/// returns its length.
#[inline]
pub(super) fn splice_at(b: &[u8], i: usize) -> Option<usize> {
    if b.get(i) != Some(&b'\\') {
        return None;
    }
    match (b.get(i + 1), b.get(i + 2)) {
        (Some(b'\n'), _) => Some(2),
        (Some(b'\r'), Some(b'\n')) => Some(3),
        _ => None,
    }
}

/// What the output printer knows about the last token it wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Prev {
    pub kind: Kind,
    /// The first (up to) three bytes of the spelling.
    pub text: [u8; 3],
    pub len: u8,
}

impl Prev {
    #[inline]
    pub fn new(kind: Kind, spelling: &[u8]) -> Prev {
        let spelling = if kind == Kind::Punct {
            canonical_punct(spelling)
        } else {
            spelling
        };
        // A byte loop, not `copy_from_slice`: that is a `memcpy` call here,
        // on the printer's hot path.
        let mut text = [0u8; 3];
        let mut len = 0;
        for (d, &c) in text.iter_mut().zip(spelling) {
            *d = c;
            len += 1;
        }
        Prev {
            kind,
            text,
            len: len as u8,
        }
    }

    fn bytes(&self) -> &[u8] {
        &self.text[..self.len as usize]
    }
}

/// GCC's `cpp_avoid_paste`: would `prev` followed directly by `next` lex
/// differently (so the printer must put a space between them)? The rules
/// were measured on GCC's cpp (see the `paste_table` test).
pub(super) fn avoid_paste(prev: Prev, next_kind: Kind, next: &[u8]) -> bool {
    let c = if next_kind == Kind::Punct {
        next.first().copied()
    } else {
        None
    };
    match prev.kind {
        // A number pastes onto a name only when it is all identifier
        // characters (`a` `12`, not `a` `1.5`), as GCC's `name_p` decides.
        Kind::Ident => {
            matches!(next_kind, Kind::Ident | Kind::Str | Kind::Char)
                || (next_kind == Kind::Number && next.iter().all(|&c| is_ident_char(c)))
        }
        Kind::Number => {
            matches!(next_kind, Kind::Number | Kind::Ident | Kind::Char)
                || matches!(c, Some(b'.' | b'+' | b'-'))
        }
        Kind::Other => prev.bytes().first() == Some(&b'\\') && next_kind == Kind::Ident,
        Kind::Punct => {
            let a = prev.bytes();
            let eq_able = matches!(
                a,
                b"=" | b"!"
                    | b">"
                    | b"<"
                    | b"+"
                    | b"-"
                    | b"*"
                    | b"/"
                    | b"%"
                    | b"&"
                    | b"|"
                    | b"^"
                    | b">>"
                    | b"<<"
            );
            if eq_able && c == Some(b'=') {
                return true;
            }
            match a {
                b">" => c == Some(b'>'),
                b"<" => matches!(c, Some(b'<' | b'%' | b':')),
                b"+" => c == Some(b'+'),
                b"-" => matches!(c, Some(b'-' | b'>')),
                b"/" => matches!(c, Some(b'/' | b'*')),
                // Digraphs: `%>`, `%:`, `<%`, `<:`, `:>`; `<=>` (C++).
                b"%" => matches!(c, Some(b':' | b'>')),
                b"<=" => c == Some(b'>'),
                b"&" => c == Some(b'&'),
                b"|" => c == Some(b'|'),
                b":" => matches!(c, Some(b':' | b'>')),
                b"->" => c == Some(b'*'),
                b"." => matches!(c, Some(b'.' | b'%')) || next_kind == Kind::Number,
                b"#" => matches!(c, Some(b'#' | b'%')),
                _ => false,
            }
        }
        _ => false,
    }
}

/// The token that ends just before `at` in verbatim text, as far as
/// [`avoid_paste`] needs it; `None` when white space (or the start of the
/// text) is there. A punctuator is taken as the longest one ending there.
pub(super) fn prev_in_text(b: &[u8], at: usize) -> Option<Prev> {
    let before = b.get(..at)?;
    let &last = before.last()?;
    match class(last) {
        BLANK | NEWLINE => None,
        IDENT | DIGIT => Some(Prev::new(Kind::Ident, &[last])),
        QUOTE => Some(Prev::new(
            if last == b'"' { Kind::Str } else { Kind::Char },
            &[last],
        )),
        _ => {
            for n in [4, 3, 2] {
                if let Some(tail) = before.len().checked_sub(n).and_then(|k| before.get(k..)) {
                    if punct_len(tail) == n {
                        return Some(Prev::new(Kind::Punct, tail));
                    }
                }
            }
            Some(Prev::new(punct_end(&[last], 0).0, &[last]))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Vec<&str> {
        let b = s.as_bytes();
        let mut i = 0;
        let mut out = Vec::new();
        while i < b.len() {
            if is_blank(b[i]) || b[i] == b'\n' {
                i += 1;
                continue;
            }
            let (_, end) = lex_one(b, i);
            out.push(&s[i..end]);
            i = end;
        }
        out
    }

    #[test]
    fn cpp_splits_rayshade_words() {
        assert_eq!(
            toks("planet.map my-surf"),
            ["planet", ".", "map", "my", "-", "surf"]
        );
        assert_eq!(
            toks("1e5 1.5e-3 0x10 3d .5x -45.678"),
            ["1e5", "1.5e-3", "0x10", "3d", ".5x", "-", "45.678"]
        );
        assert_eq!(
            toks("a->b ... x##y <<= 'c' \"s\\\"t\""),
            [
                "a",
                "->",
                "b",
                "...",
                "x",
                "##",
                "y",
                "<<=",
                "'c'",
                "\"s\\\"t\""
            ]
        );
        assert_eq!(toks("don't stop /* x */"), ["don", "'t stop /* x */"]);
    }

    #[test]
    fn paste_avoidance_follows_gcc() {
        let p = |k, s: &str| Prev::new(k, s.as_bytes());
        assert!(avoid_paste(p(Kind::Punct, "-"), Kind::Punct, b"-"));
        assert!(avoid_paste(p(Kind::Punct, "+"), Kind::Punct, b"+"));
        assert!(avoid_paste(p(Kind::Punct, "/"), Kind::Punct, b"*"));
        assert!(avoid_paste(p(Kind::Ident, "a"), Kind::Ident, b"b"));
        assert!(avoid_paste(p(Kind::Number, "1"), Kind::Punct, b"."));
        assert!(!avoid_paste(p(Kind::Punct, "/"), Kind::Ident, b"usr"));
        assert!(!avoid_paste(p(Kind::Ident, "mandrill"), Kind::Punct, b"."));
        assert!(!avoid_paste(p(Kind::Punct, "."), Kind::Ident, b"rle"));
        assert!(!avoid_paste(p(Kind::Punct, "-"), Kind::Number, b"1"));
    }

    #[test]
    fn previous_token_from_text() {
        assert_eq!(prev_in_text(b"a ", 2), None);
        assert_eq!(prev_in_text(b"a->", 3), Some(Prev::new(Kind::Punct, b"->")));
        assert_eq!(prev_in_text(b"x-", 2), Some(Prev::new(Kind::Punct, b"-")));
        assert_eq!(prev_in_text(b"", 0), None);
    }
}
