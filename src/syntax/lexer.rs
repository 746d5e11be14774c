//! The rayshade lexer (LANGUAGE.md §2), over a unit's preprocessed text.
//!
//! It reproduces the reference's rules: unsigned numbers in C `atof` form,
//! one word pattern (`letter {letter | digit | . | _ | -}`), so `x-1` and
//! `planet.map` are single words, path words tried when they give a longer
//! match, and every other character returned as itself. `/* */` comments are
//! skipped and recorded; `//` comments only with the preprocessor on (as the
//! reference only "supports" them through cpp). Line markers and directives
//! never reach the lexer: the preprocessor consumes them.

use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator, Severity};
use crate::span::{SourceMap, Span};
use crate::syntax::number;
use crate::syntax::token::{Keyword, Token, TokenKind};

/// Lexer settings that depend on how the unit was read.
#[derive(Clone, Copy, Debug)]
pub struct LexOptions {
    /// The C preprocessor ran (the default): `//` starts a comment and a
    /// carriage return counts as white space, as GNU cpp treats them.
    pub cpp: bool,
}

impl Default for LexOptions {
    fn default() -> Self {
        LexOptions { cpp: true }
    }
}

/// See [`Lexer::peek_after_space`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Peeked {
    Eof,
    /// A keyword followed by white space or the end, and its span.
    Keyword(Keyword, Span),
    Other,
}

pub struct Lexer<'a> {
    /// The text lexed: all of `full`, or the part before a limit
    /// ([`Lexer::set_limit`]).
    text: &'a [u8],
    full: &'a [u8],
    pos: usize,
    options: LexOptions,
    /// Comment spans, in order.
    pub comments: Vec<Span>,
    /// Problems found while lexing, reported by [`Lexer::flush_diagnostics`].
    pending: Vec<Pending>,
    reported_cr: bool,
    /// End of the last run of split numbers reported (`1.5.3`): the numbers
    /// inside it are not scanned or reported again. Scanning the rest of
    /// the run for each of its numbers made `1.1.1.1…` quadratic (7 s for
    /// 110 kB).
    split_until: usize,
    /// The last keyword [`Lexer::peek_after_space`] found, as its first
    /// eight bytes (little-endian) and its length: large scenes repeat one
    /// keyword (`sphere`) a million times, and recognising it again is one
    /// load and compare instead of a word scan and a table search.
    last_keyword: Option<(Keyword, u64, usize)>,
    /// The start of a comment that runs to the end of the text.
    unterminated: Option<Span>,
}

enum Pending {
    CarriageReturn(Span),
    CppComment(Span),
    Unterminated(Span),
    SplitNumber(Span, Span),
    OutOfRange(Span),
}

const LETTER: u8 = 1;
const WORD: u8 = 2;

/// Character classes of the reference's patterns, one table lookup each.
static CLASS: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut i = 0;
    while i < 256 {
        let b = i as u8;
        if b.is_ascii_alphabetic() {
            t[i] = LETTER | WORD;
        } else if b.is_ascii_digit() || b == b'.' || b == b'_' || b == b'-' {
            t[i] = WORD;
        }
        i += 1;
    }
    t
};

#[inline]
fn is_letter(b: u8) -> bool {
    CLASS[b as usize] & LETTER != 0
}

#[inline]
fn is_word_char(b: u8) -> bool {
    CLASS[b as usize] & WORD != 0
}

impl<'a> Lexer<'a> {
    pub fn new(text: &'a str, options: LexOptions) -> Lexer<'a> {
        Lexer {
            text: text.as_bytes(),
            full: text.as_bytes(),
            pos: 0,
            options,
            comments: Vec::new(),
            pending: Vec::new(),
            reported_cr: false,
            split_until: 0,
            last_keyword: None,
            unterminated: None,
        }
    }

    #[inline]
    fn peek_byte(&self, at: usize) -> u8 {
        self.text.get(at).copied().unwrap_or(0)
    }

    /// Skips white space and comments.
    fn skip_trivia(&mut self) {
        loop {
            let Some(&b) = self.text.get(self.pos) else {
                return;
            };
            match b {
                b' ' | b'\t' | b'\n' => {
                    self.pos += 1;
                    while let Some(b' ' | b'\t' | b'\n') = self.text.get(self.pos) {
                        self.pos += 1;
                    }
                }
                b'\r' => {
                    if !self.reported_cr {
                        self.reported_cr = true;
                        self.pending.push(Pending::CarriageReturn(Span::new(
                            self.pos as u32,
                            self.pos as u32 + 1,
                        )));
                    }
                    self.pos += 1;
                }
                b'/' if self.peek_byte(self.pos + 1) == b'*' => {
                    let start = self.pos;
                    match find(&self.text[start + 2..], b"*/") {
                        Some(i) => {
                            self.pos = start + 2 + i + 2;
                            self.comments.push(Span::new(start as u32, self.pos as u32));
                        }
                        None => {
                            self.pos = self.text.len();
                            let span = Span::new(start as u32, start as u32 + 2);
                            self.unterminated = Some(span);
                            self.pending.push(Pending::Unterminated(span));
                        }
                    }
                }
                b'/' if self.peek_byte(self.pos + 1) == b'/' => {
                    let start = self.pos;
                    let end = memchr_newline(self.text, start);
                    self.pos = end;
                    let span = Span::new(start as u32, end as u32);
                    self.comments.push(span);
                    if !self.options.cpp {
                        self.pending.push(Pending::CppComment(span));
                    }
                }
                _ => return,
            }
        }
    }

    /// The next token; [`TokenKind::Eof`] at the end (and forever after).
    pub fn next_token(&mut self) -> Token {
        self.skip_trivia();
        let start = self.pos;
        let Some(&b) = self.text.get(start) else {
            return Token {
                kind: TokenKind::Eof,
                span: Span::point(start as u32),
                value: 0.0,
            };
        };
        if b.is_ascii_digit() || (b == b'.' && self.peek_byte(start + 1).is_ascii_digit()) {
            return self.number(start);
        }
        if is_letter(b) || b == b'/' || b == b'.' {
            let word_end = if is_letter(b) {
                self.word_end(start)
            } else {
                start
            };
            let path_end = self.path_end(start);
            if let Some(path_end) = path_end.filter(|&e| e > word_end) {
                self.pos = path_end;
                return self.token(TokenKind::Path, start);
            }
            if word_end > start {
                self.pos = word_end;
                let kind = match Keyword::from_word(&self.text[start..word_end]) {
                    Some(k) => TokenKind::Keyword(k),
                    None => TokenKind::Ident,
                };
                return self.token(kind, start);
            }
        }
        // A single character. Decode a whole UTF-8 character for invalid ones.
        match b {
            b'(' | b')' | b',' | b'+' | b'-' | b'*' | b'/' | b'%' | b'^' => {
                self.pos += 1;
                self.token(TokenKind::Punct(b), start)
            }
            _ => {
                let rest = std::str::from_utf8(&self.text[start..(start + 4).min(self.text.len())])
                    .or_else(|e| std::str::from_utf8(&self.text[start..start + e.valid_up_to()]))
                    .unwrap_or("");
                let c = rest.chars().next().unwrap_or(char::REPLACEMENT_CHARACTER);
                self.pos += c.len_utf8().max(1);
                self.token(TokenKind::Invalid(c), start)
            }
        }
    }

    fn token(&self, kind: TokenKind, start: usize) -> Token {
        Token {
            kind,
            span: Span::new(start as u32, self.pos as u32),
            value: 0.0,
        }
    }

    fn word_end(&self, start: usize) -> usize {
        let rest = self.text.get(start + 1..).unwrap_or(&[]);
        start
            + 1
            + rest
                .iter()
                .position(|&b| !is_word_char(b))
                .unwrap_or(rest.len())
    }

    /// End of the longest path-word match at `start`, if any:
    /// `[/][/] { ("." | ".." | word) "/" } word`.
    fn path_end(&self, start: usize) -> Option<usize> {
        let t = self.text;
        let mut p = start;
        for _ in 0..2 {
            if t.get(p) == Some(&b'/') {
                p += 1;
            }
        }
        let mut best = None;
        loop {
            match t.get(p) {
                Some(&c) if is_letter(c) => {
                    let e = self.word_end(p);
                    best = Some(e);
                    if t.get(e) == Some(&b'/') {
                        p = e + 1;
                    } else {
                        break;
                    }
                }
                Some(b'.') if t.get(p + 1) == Some(&b'.') && t.get(p + 2) == Some(&b'/') => p += 3,
                Some(b'.') if t.get(p + 1) == Some(&b'/') => p += 2,
                _ => break,
            }
        }
        best
    }

    /// A number: `d+`, `d+.d*[E]`, `d*.d+[E]`, `d+E`, E = `[eE][+-]?d+`
    /// ([`number::scan_token`]). Called where a digit, or a point and a
    /// digit, starts.
    fn number(&mut self, start: usize) -> Token {
        let t = self.text;
        let len = t.len();
        let (i, value) = number::scan_token(t, start).unwrap_or((start + 1, f64::NAN));
        self.pos = i;
        let span = Span::new(start as u32, i as u32);
        if value.is_infinite() {
            self.pending.push(Pending::OutOfRange(span));
        }
        // `1.5.3` is `1.5` then `.3` to the reference: almost always a typo.
        if i + 1 < len && t[i] == b'.' && t[i + 1].is_ascii_digit() && start >= self.split_until {
            let mut j = i + 1;
            while j < len && (t[j].is_ascii_digit() || t[j] == b'.') {
                j += 1;
            }
            self.split_until = j;
            self.pending.push(Pending::SplitNumber(
                span,
                Span::new(start as u32, j as u32),
            ));
        }
        Token {
            kind: TokenKind::Number,
            span,
            value,
        }
    }

    /// A fast path for the common case of a list of plain numbers: if the
    /// next token is a number (optionally preceded by a sign touching it)
    /// written as plain decimal digits with at most 15 significant digits,
    /// and white space or the end follows it, consumes it and returns its
    /// value (sign applied) and span. Otherwise returns `None` without
    /// moving, and the caller uses [`Lexer::next_token`]. The value is the
    /// one `next_token` would give (same fast path, correctly rounded).
    #[inline]
    pub fn fast_number(&mut self) -> Option<(f64, Span)> {
        let t = self.text;
        let mut i = self.pos;
        while let Some(b' ' | b'\t' | b'\n') = t.get(i) {
            i += 1;
        }
        let start = i;
        let (value, end) = number::scan_plain(t, start)?;
        if let Some(b) = t.get(end) {
            if !matches!(b, b' ' | b'\t' | b'\n') {
                return None;
            }
        }
        self.pos = end;
        Some((value, Span::new(start as u32, end as u32)))
    }

    /// [`Lexer::fast_number`] in a loop: appends plain numbers to `out`
    /// until `max` are there or the next one is not plain. One tight loop
    /// (no call per number: [`number::scan_plain`] is inlined): this is
    /// where large scenes spend their time.
    pub fn fast_numbers_into(&mut self, out: &mut Vec<(f64, Span)>, max: usize) {
        let t = self.text;
        let len = t.len();
        let mut i = self.pos;
        while out.len() < max {
            let mut j = i;
            while j < len && matches!(t[j], b' ' | b'\t' | b'\n') {
                j += 1;
            }
            let start = j;
            let Some((value, end)) = number::scan_plain(t, start) else {
                break;
            };
            if end < len && !matches!(t[end], b' ' | b'\t' | b'\n') {
                break;
            }
            out.push((value, Span::new(start as u32, end as u32)));
            j = end;
            i = j;
        }
        self.pos = i;
    }

    /// Makes the text end at `end` for every path of the lexer (the fast
    /// ones included): it reports the end of input there until the limit
    /// is moved on. The parser stops at text already reported as an error
    /// this way (see [`crate::span::SourceMap::rejected`]).
    pub fn set_limit(&mut self, end: usize) {
        self.text = &self.full[..end.min(self.full.len())];
        self.pos = self.pos.min(self.text.len());
    }

    /// Where the text ends for the lexer now (see [`Lexer::set_limit`]).
    pub fn limit(&self) -> usize {
        self.text.len()
    }

    /// Where an unterminated comment started, if the text ended in one.
    pub fn unterminated_comment(&self) -> Option<Span> {
        self.unterminated
    }

    /// Byte offset of the next character to lex.
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Moves back to an earlier position (after a fast path gave up).
    pub fn reset(&mut self, position: usize) {
        self.pos = position.min(self.text.len());
    }

    /// Fast path for a plain identifier followed by white space: consumes it
    /// and returns its span, or returns `None` without moving. Keywords and
    /// path words are left to [`Lexer::next_token`].
    #[inline]
    pub fn fast_ident(&mut self) -> Option<Span> {
        let t = self.text;
        let mut i = self.pos;
        while i < t.len() && matches!(t[i], b' ' | b'\t' | b'\n') {
            i += 1;
        }
        if i >= t.len() || !is_letter(t[i]) {
            return None;
        }
        let start = i;
        let end = self.word_end(start);
        if end < t.len() && !matches!(t[end], b' ' | b'\t' | b'\n') {
            return None;
        }
        if Keyword::from_word(&t[start..end]).is_some() {
            return None;
        }
        self.pos = end;
        Some(Span::new(start as u32, end as u32))
    }

    /// What follows the white space at the current position, without
    /// consuming anything: the end of input, a keyword, or something else.
    pub fn peek_after_space(&mut self) -> Peeked {
        let t = self.text;
        let mut i = self.pos;
        while i < t.len() && matches!(t[i], b' ' | b'\t' | b'\n') {
            i += 1;
        }
        if i >= t.len() {
            return Peeked::Eof;
        }
        if let (Some((k, bytes, n)), Some(chunk)) = (self.last_keyword, t.get(i..i + 8)) {
            let mut word = [0u8; 8];
            word.copy_from_slice(chunk);
            // `n` is 2..=8: the mask keeps the keyword's bytes.
            let mask = u64::MAX >> (64 - 8 * n);
            if u64::from_le_bytes(word) & mask == bytes
                && !matches!(t.get(i + n), Some(b) if !matches!(b, b' ' | b'\t' | b'\n'))
            {
                return Peeked::Keyword(k, Span::new(i as u32, (i + n) as u32));
            }
        }
        if !is_letter(t[i]) {
            return Peeked::Other;
        }
        let end = self.word_end(i);
        if end < t.len() && !matches!(t[end], b' ' | b'\t' | b'\n') {
            return Peeked::Other;
        }
        match Keyword::from_word(&t[i..end]) {
            Some(k) => {
                let n = end - i;
                if n <= 8 {
                    let mut word = [0u8; 8];
                    word[..n].copy_from_slice(&t[i..end]);
                    self.last_keyword = Some((k, u64::from_le_bytes(word), n));
                }
                Peeked::Keyword(k, Span::new(i as u32, end as u32))
            }
            None => Peeked::Other,
        }
    }

    /// Consumes a keyword found by [`Lexer::peek_after_space`] and returns
    /// its token (the lexer's next token, without lexing it again).
    pub fn take_peeked(&mut self, keyword: Keyword, span: Span) -> Token {
        self.pos = span.end as usize;
        Token {
            kind: TokenKind::Keyword(keyword),
            span,
            value: 0.0,
        }
    }

    /// True if nothing (no white space or comment) separates `span` from the
    /// next character, which is a letter.
    pub fn letter_follows(&self, span: Span) -> bool {
        self.text
            .get(span.end as usize)
            .is_some_and(|b| b.is_ascii_alphabetic() || *b == b'_')
    }

    /// Reports the lexical problems found so far.
    #[inline]
    pub fn flush_diagnostics(&mut self, map: &SourceMap, diags: &mut Diagnostics) {
        // Called before every item: the usual nothing-to-do costs no call.
        if !self.pending.is_empty() {
            self.report_pending(map, diags);
        }
    }

    fn report_pending(&mut self, map: &SourceMap, diags: &mut Diagnostics) {
        let locate = Locator::new(map);
        for p in self.pending.drain(..) {
            let d = match p {
                Pending::CarriageReturn(span) => {
                    let (severity, help) = if self.options.cpp {
                        (Severity::Info, "the C preprocessor turns CR LF into LF, so this works; without cpp (`-u`) the original rayshade stops with a syntax error. Convert the file to LF line ends (e.g. `dos2unix`).")
                    } else {
                        (Severity::Warning, "without cpp the original rayshade treats a carriage return as a syntax error; convert the file to LF line ends (e.g. `dos2unix`).")
                    };
                    let d = Diagnostic::new(codes::CR_LINE_ENDS, "the file has carriage returns (CR LF line ends)")
                        .with_severity(severity)
                        .with_help(help);
                    locate.label(d, span, Some("first carriage return".into()))
                }
                Pending::CppComment(span) => locate.label(
                    Diagnostic::new(codes::CPP_ONLY_COMMENT, "`//` comments need the C preprocessor")
                        .with_help("rayshade itself only knows `/* … */` comments; with preprocessing off (`-u`) this line is a syntax error. Write `/* … */` instead."),
                    span,
                    Some("`//` comment".into()),
                ),
                Pending::Unterminated(span) => locate.label(
                    Diagnostic::new(codes::UNTERMINATED_COMMENT, "unterminated comment")
                        .with_help("close the comment with `*/`; the original rayshade hangs at the end of the file instead of reporting this"),
                    span,
                    Some("this comment is never closed".into()),
                ),
                Pending::SplitNumber(first, whole) => {
                    let d = Diagnostic::new(
                        codes::MALFORMED_NUMBER,
                        "this is read as several numbers",
                    )
                    .with_help("a number has at most one decimal point: `1.5.3` is read as `1.5` followed by `.3`; put spaces between numbers");
                    let d = locate.label(d, whole, Some("several numbers run together".into()));
                    locate.label(d, first, Some("the first number ends here".into()))
                }
                Pending::OutOfRange(span) => locate.label(
                    Diagnostic::new(codes::NUMBER_OUT_OF_RANGE, "number too large")
                        .with_help("the value does not fit a double and would become infinity"),
                    span,
                    None,
                ),
            };
            diags.push(d);
        }
    }
}

pub use super::number::{parse_number, parse_number_bytes};

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

fn memchr_newline(text: &[u8], from: usize) -> usize {
    text[from..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(text.len(), |i| from + i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<(TokenKind, String)> {
        let mut lx = Lexer::new(text, LexOptions::default());
        let mut out = Vec::new();
        loop {
            let t = lx.next_token();
            if t.kind == TokenKind::Eof {
                break;
            }
            out.push((t.kind, text[t.span.range()].to_string()));
        }
        out
    }

    #[test]
    fn words_numbers_and_paths() {
        use TokenKind::*;
        let k =
            kinds("x-1 3-2 planet.map ./planet.map /usr/img/a.rle (a/b) (a/2) 1e 1.5.3 .5e1 42.");
        let spelled: Vec<_> = k.iter().map(|(_, s)| s.as_str()).collect();
        assert_eq!(
            spelled,
            vec![
                "x-1",
                "3",
                "-",
                "2",
                "planet.map",
                "./planet.map",
                "/usr/img/a.rle",
                "(",
                "a/b",
                ")",
                "(",
                "a",
                "/",
                "2",
                ")",
                "1",
                "e",
                "1.5",
                ".3",
                ".5e1",
                "42."
            ]
        );
        assert_eq!(k[0].0, Ident);
        assert_eq!(k[5].0, Path);
        assert_eq!(k[8].0, Path);
        assert_eq!(k[11].0, Ident);
    }

    #[test]
    fn keywords_and_invalid() {
        let k = kinds("sphere spheres { ;");
        assert_eq!(k[0].0, TokenKind::Keyword(Keyword::Sphere));
        assert_eq!(k[1].0, TokenKind::Ident);
        assert_eq!(k[2].0, TokenKind::Invalid('{'));
        assert_eq!(k[3].0, TokenKind::Invalid(';'));
    }

    #[test]
    fn numbers_match_strtod() {
        for s in [
            "0.1",
            "2.44929e-16",
            "1e5",
            "3E+2",
            ".5",
            "42.",
            "0.017453",
            "123456789012345",
            "1234567890123456789",
            "1.e5",
        ] {
            assert_eq!(parse_number(s), s.parse::<f64>().unwrap(), "{s}");
        }
    }

    #[test]
    fn fast_numbers_equal_tokens() {
        let words = [
            "1",
            "0.5",
            "-2.25",
            "12.3456",
            "+7",
            "123456789012345",
            "0.0000001",
            "99999999.9999999",
            "-0.",
            ".5",
            "5.",
            "1234567890.12345",
            "0.123456789012345",
            "1.000000000000001",
            "1e5",
            "1.5.3",
        ];
        let mut fast_count = 0;
        for word in words {
            let text = format!("{word} ");
            let mut fast = Lexer::new(&text, LexOptions::default());
            let Some((v, _)) = fast.fast_number() else {
                continue;
            };
            fast_count += 1;
            let mut slow = Lexer::new(&text, LexOptions::default());
            let mut t = slow.next_token();
            let mut sign = 1.0;
            if let TokenKind::Punct(c) = t.kind {
                sign = if c == b'-' { -1.0 } else { 1.0 };
                t = slow.next_token();
            }
            assert_eq!(t.kind, TokenKind::Number, "{word}");
            assert_eq!((sign * t.value).to_bits(), v.to_bits(), "{word}");
            assert_eq!(slow.next_token().kind, TokenKind::Eof, "{word}");
        }
        assert_eq!(fast_count, 12);
    }

    #[test]
    fn number_loop_agrees_with_single_numbers() {
        let text = " 1 -2.5\n+3. .25\t0.0000001 123456789012345 7 8e5 9";
        let mut one = Lexer::new(text, LexOptions::default());
        let mut singles = Vec::new();
        while let Some(n) = one.fast_number() {
            singles.push(n);
        }
        let mut all = Lexer::new(text, LexOptions::default());
        let mut looped = Vec::new();
        all.fast_numbers_into(&mut looped, usize::MAX);
        assert_eq!(singles.len(), 7);
        assert_eq!(singles, looped);
        assert_eq!(one.position(), all.position());
        let mut capped = Lexer::new(text, LexOptions::default());
        let mut three = Vec::new();
        capped.fast_numbers_into(&mut three, 3);
        assert_eq!(three, singles[..3].to_vec());
    }

    #[test]
    fn repeated_keywords_peek_like_the_first() {
        let text = "sphere sphere spheres\nsphere\tbox sphere(\nsphere";
        let mut lx = Lexer::new(text, LexOptions::default());
        let mut seen = Vec::new();
        loop {
            let at = lx.position();
            let peeked = lx.peek_after_space();
            // What a fresh lexer (no remembered keyword) sees there.
            let mut fresh = Lexer::new(text, LexOptions::default());
            fresh.reset(at);
            assert_eq!(peeked, fresh.peek_after_space(), "at {at}");
            seen.push(peeked);
            if peeked == Peeked::Eof {
                break;
            }
            let t = lx.next_token();
            if let Peeked::Keyword(_, span) = peeked {
                assert_eq!(t.span, span);
            }
        }
        let s = |a, b| Peeked::Keyword(Keyword::Sphere, Span::new(a, b));
        assert_eq!(seen[..3], [s(0, 6), s(7, 13), Peeked::Other]);
        assert!(seen.contains(&s(41, 47)));
        assert!(seen.contains(&Peeked::Keyword(Keyword::Box, Span::new(29, 32))));
    }

    #[test]
    fn comments_are_recorded() {
        let mut lx = Lexer::new("a /* x */ b // y\nc", LexOptions::default());
        while lx.next_token().kind != TokenKind::Eof {}
        assert_eq!(lx.comments.len(), 2);
    }
}
