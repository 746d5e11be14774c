//! The scanners over running text: the active one (copies text, stops at
//! macro names and directives), the one for skipped groups, and the white
//! space skipper used between macro arguments.
//!
//! Running text is never tokenized as a whole. The active scanner skips
//! with a byte table and only stops at comment and literal starts, `#`,
//! backslashes and the first bytes of macro names; everything between
//! those events is copied verbatim, as one exact segment per run.

use memchr::{memchr, memchr2, memchr3, memmem};

use super::lex::{
    self, class, ident_end, is_blank, lex_one, literal_end, splice_at, BACKSLASH, BLANK, HASH,
    NEWLINE, SLASH,
};
use super::state::{Frame, Pp};

/// What stopped a scanner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Event {
    Eof,
    /// A directive's `#` at this offset.
    Directive(usize),
    /// An unterminated `/*` at this offset.
    Unterminated(usize),
}

/// Where white space skipping stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stop {
    Token,
    Eof,
    Directive(usize),
    Unterminated(usize),
}

/// The result of [`skip_space`].
pub(super) struct Skip {
    pub pos: usize,
    pub white: bool,
    pub stop: Stop,
    pub at_bol: bool,
    pub line_start: usize,
    pub comment_end: Option<usize>,
}

/// Skips blanks, newlines, comments and backslash-newlines from `i`, and
/// stops at a `#` that starts a directive line.
pub(super) fn skip_space(b: &[u8], mut i: usize, mut at_bol: bool, mut line_start: usize) -> Skip {
    let mut white = false;
    let mut comment_end = None;
    let stop = loop {
        let Some(&c) = b.get(i) else {
            break Stop::Eof;
        };
        match class(c) {
            BLANK => {
                i += 1;
                white = true;
            }
            NEWLINE => {
                i += 1;
                white = true;
                at_bol = true;
                line_start = i;
            }
            SLASH if b.get(i + 1) == Some(&b'*') => match memmem::find(&b[i + 2..], b"*/") {
                Some(k) => {
                    i += k + 4;
                    white = true;
                    comment_end = Some(i);
                }
                None => break Stop::Unterminated(i),
            },
            SLASH if b.get(i + 1) == Some(&b'/') => {
                i = line_comment_end(b, i).0;
                white = true;
            }
            BACKSLASH if splice_at(b, i).is_some() => i += splice_at(b, i).unwrap_or(1),
            HASH if at_bol => break Stop::Directive(i),
            _ => break Stop::Token,
        }
    };
    Skip {
        pos: i,
        white,
        stop,
        at_bol,
        line_start,
        comment_end,
    }
}

/// End of the `//` comment at `i` (the offset of its newline, or the end)
/// and whether a backslash-newline continues it onto further lines.
fn line_comment_end(b: &[u8], i: usize) -> (usize, bool) {
    let mut j = i + 2;
    let mut spliced = false;
    loop {
        let nl = memchr(b'\n', &b[j.min(b.len())..]).map_or(b.len(), |k| j + k);
        if nl < b.len() && backslash_before(b, nl).is_some() {
            spliced = true;
            j = nl + 1;
            continue;
        }
        return (nl, spliced);
    }
}

/// If the newline at `nl` is escaped, the offset of the backslash.
fn backslash_before(b: &[u8], nl: usize) -> Option<usize> {
    match (
        nl.checked_sub(1).map(|k| b[k]),
        nl.checked_sub(2).map(|k| b[k]),
    ) {
        (Some(b'\\'), _) => Some(nl - 1),
        (Some(b'\r'), Some(b'\\')) => Some(nl - 2),
        _ => None,
    }
}

/// True when the file needs no preprocessing at all: no directive lines,
/// nothing a builtin macro could be, no backslash-newlines, and every
/// comment closed. Found with memchr-speed scans; conservative (any doubt
/// answers false, and the full preprocessor then decides).
pub(super) fn is_plain(text: &str) -> bool {
    let b = text.as_bytes();
    if b.starts_with(b"\xef\xbb\xbf") {
        return false;
    }
    // Quotes could hide comment starts; `\` could splice lines; `__`
    // could be `__FILE__` or `__LINE__`.
    if memchr3(b'"', b'\'', b'\\', b).is_some() || memmem::find(b, b"__").is_some() {
        return false;
    }
    let mut i = 0;
    while let Some(k) = memchr2(b'#', b'/', &b[i..]) {
        let p = i + k;
        if b[p] == b'#' {
            // A directive if only blanks (or a comment) precede it on its line.
            let mut j = p;
            while j > 0 && is_blank(b[j - 1]) {
                j -= 1;
            }
            if j == 0 || matches!(b[j - 1], b'\n' | b'/') {
                return false;
            }
            i = p + 1;
        } else {
            match b.get(p + 1) {
                Some(b'*') => match memmem::find(&b[p + 2..], b"*/") {
                    Some(e) => i = p + 2 + e + 2,
                    None => return false,
                },
                Some(b'/') => i = memchr(b'\n', &b[p..]).map_or(b.len(), |e| p + e),
                _ => i = p + 1,
            }
        }
    }
    true
}

/// The first offset from `i` whose byte is in `stop` (or the end). Eight
/// bytes at a time: the lookups are independent, so they overlap.
#[inline]
fn skip_to_stop(b: &[u8], mut i: usize, stop: &[bool; 256]) -> usize {
    while let Some(chunk) = b.get(i..i + 8) {
        let any = chunk.iter().fold(false, |acc, &c| acc | stop[c as usize]);
        if any {
            break;
        }
        i += 8;
    }
    while b.get(i).is_some_and(|&c| !stop[c as usize]) {
        i += 1;
    }
    i
}

/// Finds the bytes a skipped group must look at: `#`, `/` and quotes
/// (backslash-newlines matter only through [`Bol::line_start`]). The next
/// `'` is remembered, so that the search stays linear.
struct Specials {
    apostrophe: Option<usize>,
    searched_from: usize,
}

impl Specials {
    fn new() -> Specials {
        Specials {
            apostrophe: None,
            searched_from: usize::MAX,
        }
    }

    fn next(&mut self, b: &[u8], from: usize) -> Option<usize> {
        let rest = b.get(from..)?;
        if self.searched_from == usize::MAX || self.apostrophe.is_some_and(|a| a < from) {
            self.apostrophe = memchr(b'\'', rest).map(|k| from + k);
            self.searched_from = from;
        }
        let other = memchr3(b'#', b'/', b'"', rest).map(|k| from + k);
        match (other, self.apostrophe) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        }
    }
}

/// Finds whether a line starts before an offset: only blanks (and
/// comments) since the last newline.
pub(super) struct Bol {
    /// `(pos, line_start)`: at `pos`, only blanks and comments follow
    /// `line_start` (the start of the scan, or the end of such a comment).
    anchor: Option<(usize, usize)>,
}

impl Bol {
    fn new(f: &Frame) -> Bol {
        Bol {
            anchor: f.at_bol.then_some((f.pos, f.line_start)),
        }
    }

    /// The start of the line if only blanks and comments precede `at` on it.
    fn line_start(&self, b: &[u8], at: usize) -> Option<usize> {
        let mut j = at;
        while j > 0 && is_blank(b[j - 1]) {
            j -= 1;
        }
        if let Some((pos, start)) = self.anchor {
            if pos == j {
                return Some(start);
            }
        }
        if j == 0 {
            return Some(0);
        }
        // A newline, unless a backslash splices it away.
        (b[j - 1] == b'\n' && backslash_before(b, j - 1).is_none()).then_some(j)
    }

    /// A block comment `start..end`: if a line starts before it, it also
    /// starts before what follows the comment.
    fn comment(&mut self, b: &[u8], start: usize, end: usize) {
        if let Some(line) = self.line_start(b, start) {
            self.anchor = Some((end, line));
        }
    }
}

/// Whether a token starts at `at` (given that one starts at `boundary`),
/// and where the token that contains `at` ends. Looks back over the run of
/// pp-number and identifier characters before `at` and lexes it forward.
fn token_at(b: &[u8], boundary: usize, at: usize) -> (bool, usize) {
    let in_run = |k: usize| {
        let c = b[k];
        lex::is_ident_char(c)
            || c == b'.'
            || (matches!(c, b'+' | b'-') && k > 0 && matches!(b[k - 1], b'e' | b'E' | b'p' | b'P'))
    };
    let mut j = at;
    while j > boundary && in_run(j - 1) {
        j -= 1;
    }
    loop {
        let (_, end) = lex_one(b, j);
        let end = end.max(j + 1);
        if j == at {
            return (true, end);
        }
        if end > at {
            return (false, end);
        }
        j = end;
    }
}

impl Pp<'_> {
    /// The bytes the active scanner stops at: comment and literal starts,
    /// `#`, backslashes, and the first bytes of macro names.
    fn stop_table(&self) -> [bool; 256] {
        let mut t = if self.expansion_off {
            [false; 256]
        } else {
            self.macros.first_bytes()
        };
        for b in [b'/', b'"', b'\'', b'#', b'\\'] {
            t[b as usize] = true;
        }
        t
    }

    /// Copies running text to the output until a directive, the end of the
    /// file or an unterminated comment, expanding macros on the way.
    ///
    /// Only the bytes of [`Pp::stop_table`] stop the inner loop; whether a
    /// candidate macro name starts a token, and whether a `#` starts a
    /// line, is found by looking back (never further than the last known
    /// token boundary, so the scan stays linear).
    pub(super) fn scan_active(&mut self) -> Event {
        let Some(f) = self.frames.last() else {
            return Event::Eof;
        };
        let text = f.text.clone();
        let file = f.file;
        let b = text.as_bytes();
        let stop = self.stop_table();
        let mut i = f.pos;
        let mut run = i;
        let mut bol = Bol::new(f);
        let mut comment_end = f.comment_end;
        // A position known to start a token (or white space).
        let mut boundary = i;
        let mut line_start = f.line_start;
        let event = loop {
            i = skip_to_stop(b, i, &stop);
            let Some(&c) = b.get(i) else {
                break Event::Eof;
            };
            match c {
                b'/' => match b.get(i + 1) {
                    Some(b'*') => match memmem::find(&b[i + 2..], b"*/") {
                        Some(k) => {
                            let end = i + k + 4;
                            bol.comment(b, i, end);
                            i = end;
                            comment_end = end;
                            boundary = end;
                        }
                        None => break Event::Unterminated(i),
                    },
                    Some(b'/') => {
                        let (end, spliced) = line_comment_end(b, i);
                        if spliced {
                            // Drop the backslash-newlines, so the lexer sees
                            // one comment line as cpp does.
                            let mut j = i;
                            while let Some(k) = memchr(b'\n', &b[j..end]) {
                                let nl = j + k;
                                if let Some(bs) = backslash_before(b, nl) {
                                    self.emit_verbatim(file, &text, run, bs);
                                    run = nl + 1;
                                }
                                j = nl + 1;
                            }
                        }
                        i = end;
                        boundary = end;
                    }
                    _ => i += 1,
                },
                b'"' | b'\'' => {
                    i = literal_end(b, i).0;
                    boundary = i;
                }
                b'\\' => match splice_at(b, i) {
                    Some(n) => {
                        self.emit_verbatim(file, &text, run, i);
                        i += n;
                        run = i;
                        boundary = i;
                    }
                    None => i += 1,
                },
                b'#' => match bol.line_start(b, i) {
                    Some(start) => {
                        line_start = start;
                        break Event::Directive(i);
                    }
                    None => i += 1,
                },
                _ => {
                    // The first byte of some macro's name.
                    let (starts, token_end) = token_at(b, boundary, i);
                    boundary = token_end;
                    if starts && !self.expansion_off {
                        let end = ident_end(b, i);
                        if let Some(m) = self.macros.lookup(&b[i..end]) {
                            self.emit_verbatim(file, &text, run, i);
                            run = i;
                            if let Some(f) = self.frames.last_mut() {
                                f.pos = end;
                                f.at_bol = false;
                                f.comment_end = comment_end;
                            }
                            if let Some(next) = self.expand_top(&text, i, end, m) {
                                i = next;
                                run = next;
                                boundary = next;
                                if let Some(f) = self.frames.last() {
                                    comment_end = f.comment_end;
                                    bol = Bol::new(f);
                                }
                                continue;
                            }
                        }
                    }
                    i = token_end.max(i + 1);
                }
            }
        };
        let (cut, pos) = match event {
            Event::Eof => (b.len(), b.len()),
            Event::Directive(hash) => (line_start.max(run), hash),
            Event::Unterminated(at) => (at, at),
        };
        self.emit_verbatim(file, &text, run, cut.max(run));
        if let Some(f) = self.frames.last_mut() {
            f.pos = pos;
            f.at_bol = matches!(event, Event::Directive(_));
            f.line_start = line_start;
            f.comment_end = comment_end;
        }
        event
    }

    /// Passes over a skipped group up to the next directive line.
    pub(super) fn scan_skipped(&mut self) -> Event {
        let Some(f) = self.frames.last() else {
            return Event::Eof;
        };
        let text = f.text.clone();
        let b = text.as_bytes();
        let mut i = f.pos;
        let mut bol = Bol::new(f);
        let mut line_start = f.line_start;
        let mut specials = Specials::new();
        let event = loop {
            let Some(k) = specials.next(b, i) else {
                break Event::Eof;
            };
            i = k;
            match b[i] {
                b'/' => match b.get(i + 1) {
                    Some(b'*') => match memmem::find(&b[i + 2..], b"*/") {
                        Some(k) => {
                            let end = i + k + 4;
                            bol.comment(b, i, end);
                            i = end;
                        }
                        None => break Event::Unterminated(i),
                    },
                    Some(b'/') => i = line_comment_end(b, i).0,
                    _ => i += 1,
                },
                b'"' | b'\'' => i = literal_end(b, i).0,
                b'#' => match bol.line_start(b, i) {
                    Some(start) => {
                        line_start = start;
                        break Event::Directive(i);
                    }
                    None => i += 1,
                },
                _ => i += 1,
            }
        };
        if let Some(f) = self.frames.last_mut() {
            f.pos = match event {
                Event::Eof => b.len(),
                Event::Directive(p) | Event::Unterminated(p) => p,
            };
            f.at_bol = matches!(event, Event::Directive(_));
            f.line_start = line_start;
        }
        event
    }

    /// Whether a `(` follows `pos` in the innermost file (white space,
    /// comments and newlines allowed, but no directive line in between).
    pub(super) fn file_has_lparen(&self, pos: usize) -> bool {
        let Some(f) = self.frames.last() else {
            return false;
        };
        let b = f.text.as_bytes();
        let sk = skip_space(b, pos, false, f.line_start);
        sk.stop == Stop::Token && b.get(sk.pos) == Some(&b'(')
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_detection() {
        assert!(is_plain("sphere 1 0 0 0\n/* # not */\n a # b\n// #x\n"));
        assert!(!is_plain("#define X\n"));
        assert!(!is_plain("  # 1 \"x\"\n"));
        assert!(!is_plain("/* a */ #if 1\n"));
        assert!(!is_plain("/* open"));
        assert!(!is_plain("__LINE__"));
        assert!(!is_plain("a \\\nb"));
        assert!(!is_plain("\"x\""));
    }

    #[test]
    fn token_starts() {
        let b = b"x1e+X .5e-Y a.b X";
        // `x1e` is a name, so `+X` are two more tokens; `.5e-Y` is one
        // pp-number; `b` after `a.` starts a token.
        assert_eq!(token_at(b, 0, 4), (true, 5));
        assert_eq!(token_at(b, 6, 10), (false, 11));
        assert_eq!(token_at(b, 12, 14), (true, 15));
        assert_eq!(token_at(b, 0, 16), (true, 17));
        let b = b"1e+X";
        assert_eq!(token_at(b, 0, 3), (false, 4));
    }

    #[test]
    fn line_starts_before_hash() {
        let f = |text: &str, at: usize| {
            let bol = Bol { anchor: None };
            bol.line_start(text.as_bytes(), at)
        };
        assert_eq!(f("  #", 2), Some(0));
        assert_eq!(f("a\n \t#", 4), Some(2));
        assert_eq!(f("a #", 2), None);
        assert_eq!(f("a\\\n#", 3), None);
    }
}
