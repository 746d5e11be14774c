//! `rayshade fmt`: a text formatter for `.ray` files.
//!
//! It works on the file as written, before preprocessing: `#` directive
//! lines are kept verbatim on their own lines, comments are kept where they
//! are, macro uses stay as written. Between the tokens (read with the
//! reference's own lexical rules, so `x-1`, `a/b` and `1.5.3` are split
//! exactly as rayshade splits them) only white space changes:
//!
//! * one item per line; the members of `list`, `grid`, `union`,
//!   `intersect`, `difference` one level deeper, `end` back out;
//! * `texture` starts a continuation line one level deeper than its object;
//! * one space between tokens, none inside parentheses or before a comma;
//! * a comment on its own line stays on its own line, a comment at the end
//!   of a line stays at the end of its line (what follows it goes on a
//!   continuation line);
//! * at most one blank line in a row, none at the start, one newline at
//!   the end, in the file's own line ending (see [`LineEnding`]).
//!
//! Because no token is changed, joined or split, the scene cannot change.
//! Tests check that anyway (the model before and after is the same).
//!
//! Which macro calls are items (`BALL(1)` where `BALL` expands to a
//! `sphere`) the text does not say: [`format_source`] reads the file as
//! rayshade does first, refuses a file that does not parse, and tells the
//! layout where macro calls start items, open aggregates or end them
//! ([`MacroItems`]).

use std::path::Path;
use std::sync::Arc;

use crate::diagnostic::Diagnostics;
use crate::span::{FileId, SourceMap, SourceUnit};
use crate::syntax::ast::{AggregateHead, AggregateTail, Item};
use crate::syntax::lexer::{LexOptions, Lexer};
use crate::syntax::parser::{parse, PlainPrimitive, Sink};
use crate::syntax::preprocess::{preprocess, FileLoader, PreprocessOptions, ReadError};
use crate::syntax::token::{Keyword, TokenKind};
/// How to indent.
#[derive(Clone, Debug)]
pub struct FormatOptions {
    pub indent: &'static str,
}

impl Default for FormatOptions {
    fn default() -> Self {
        FormatOptions { indent: "    " }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Piece<'a> {
    /// A `#` line, with its continuation lines.
    Directive(&'a str),
    /// A `/* */` or `//` comment.
    Comment(&'a str),
    Token(&'a str, TokenKind),
}

/// A piece and the white space before it.
struct Spaced<'a> {
    piece: Piece<'a>,
    /// Newlines in the white space before the piece.
    newlines: usize,
    /// Any white space before the piece.
    spaced: bool,
    /// Where the piece starts in the text.
    offset: usize,
}

/// Splits the text into directives, comments and tokens.
fn pieces(text: &str) -> Vec<Spaced<'_>> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut chunk_start = 0;
    let mut pos = 0;
    let mut line_start = true;
    let mut in_comment = false;
    // Find directive lines outside comments; lex the chunks between them.
    while pos < bytes.len() {
        if in_comment {
            if bytes[pos] == b'*' && bytes.get(pos + 1) == Some(&b'/') {
                in_comment = false;
                pos += 2;
                continue;
            }
            if bytes[pos] == b'\n' {
                line_start = true;
            }
            pos += 1;
            continue;
        }
        if line_start {
            let mut p = pos;
            while p < bytes.len() && (bytes[p] == b' ' || bytes[p] == b'\t') {
                p += 1;
            }
            if bytes.get(p) == Some(&b'#') {
                lex_chunk(text, chunk_start, pos, &mut out);
                // The directive runs to the end of the line, with `\`
                // continuations.
                let mut end = p;
                loop {
                    while end < bytes.len() && bytes[end] != b'\n' {
                        end += 1;
                    }
                    let line = &text[..end];
                    if line.trim_end_matches(['\r', ' ', '\t']).ends_with('\\') && end < bytes.len()
                    {
                        end += 1;
                        continue;
                    }
                    break;
                }
                let newlines = blank_line_before(text, pos);
                out.push(Spaced {
                    piece: Piece::Directive(text[p..end].trim_end_matches(['\r', ' ', '\t'])),
                    newlines,
                    spaced: true,
                    offset: p,
                });
                pos = end;
                chunk_start = end;
                line_start = false;
                continue;
            }
            line_start = false;
        }
        match bytes[pos] {
            b'\n' => line_start = true,
            b'/' if bytes.get(pos + 1) == Some(&b'*') => {
                in_comment = true;
                pos += 2;
                continue;
            }
            b'/' if bytes.get(pos + 1) == Some(&b'/') => {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
                continue;
            }
            _ => {}
        }
        pos += 1;
    }
    lex_chunk(text, chunk_start, bytes.len(), &mut out);
    out
}

/// 2 if a blank line comes before the line starting at `line_start`, else 1.
fn blank_line_before(text: &str, line_start: usize) -> usize {
    let before = &text[..line_start];
    let before = before.strip_suffix('\n').unwrap_or(before);
    let trimmed = before.trim_end_matches([' ', '\t', '\r']);
    if trimmed.ends_with('\n') {
        2
    } else {
        1
    }
}

/// Lexes `text[start..end]` (no directives in it) into comments and tokens.
fn lex_chunk<'a>(text: &'a str, start: usize, end: usize, out: &mut Vec<Spaced<'a>>) {
    let chunk = &text[start..end];
    let mut lexer = Lexer::new(chunk, LexOptions { cpp: true });
    let mut tokens = Vec::new();
    loop {
        let t = lexer.next_token();
        if t.kind == TokenKind::Eof {
            break;
        }
        tokens.push(t);
    }
    let mut items: Vec<(usize, usize, Option<TokenKind>)> = tokens
        .iter()
        .map(|t| (t.span.start as usize, t.span.end as usize, Some(t.kind)))
        .chain(
            lexer
                .comments
                .iter()
                .map(|c| (c.start as usize, c.end as usize, None)),
        )
        .collect();
    items.sort_by_key(|i| i.0);
    let mut last = 0;
    for (s, e, kind) in items {
        let gap = &chunk[last..s];
        let piece_text = &chunk[s..e];
        let piece = match kind {
            Some(k) => Piece::Token(piece_text, k),
            None => Piece::Comment(piece_text.trim_end_matches(['\r', '\n'])),
        };
        out.push(Spaced {
            piece,
            newlines: gap.matches('\n').count(),
            // A chunk after a directive starts after a newline.
            spaced: !gap.is_empty() || (last == 0 && start > 0),
            offset: start + s,
        });
        last = e;
    }
}

/// Keywords that start an item (LANGUAGE.md §5, §12).
fn starts_item(k: Keyword) -> bool {
    use Keyword as K;
    matches!(
        k.canonical(),
        K::Eyep
            | K::Lookp
            | K::Up
            | K::Fov
            | K::Aperture
            | K::Focaldist
            | K::Eyesep
            | K::Screen
            | K::Window
            | K::Crop
            | K::Sample
            | K::Filter
            | K::Contrast
            | K::Cutoff
            | K::Maxdepth
            | K::Background
            | K::Outfile
            | K::Report
            | K::Shadowtransp
            | K::Frames
            | K::Starttime
            | K::Shutter
            | K::Framelength
            | K::Light
            | K::Surface
            | K::Applysurf
            | K::Name
            | K::Define
            | K::Print
            | K::Atmosphere
            | K::Sphere
            | K::Box
            | K::Torus
            | K::Blob
            | K::Cylinder
            | K::Cone
            | K::Disc
            | K::Plane
            | K::Triangle
            | K::Triangleuv
            | K::Poly
            | K::Heightfield
            | K::List
            | K::Grid
            | K::Union
            | K::Intersect
            | K::Difference
            | K::Object
            | K::End
    )
}

fn is_aggregate(k: Keyword) -> bool {
    matches!(
        k,
        Keyword::List | Keyword::Grid | Keyword::Union | Keyword::Intersect | Keyword::Difference
    )
}

/// The line ending a formatted file is written with, decided as rustfmt's
/// `newline_style = "Auto"` decides: the ending of the file's first line.
/// A file with mixed endings gets that one throughout (comments and
/// directives included); a file without any line ending gets LF.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineEnding {
    Lf,
    CrLf,
}

impl LineEnding {
    /// The ending of `text`'s first line.
    pub fn of(text: &str) -> LineEnding {
        match text.find('\n') {
            Some(i) if text[..i].ends_with('\r') => LineEnding::CrLf,
            _ => LineEnding::Lf,
        }
    }
}

/// Where macro calls take part in a file's layout, which its text alone
/// does not show: byte offsets of the calls in the file, each list sorted.
/// Found by reading the file as rayshade does ([`format_source`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MacroItems {
    /// Calls whose expansion starts an item (`BALL(1)` for a `sphere`).
    pub items: Vec<u32>,
    /// Calls whose expansion holds an aggregate's keyword: the items after
    /// it are its members, one level deeper.
    pub opens: Vec<u32>,
    /// Calls whose expansion holds an aggregate's `end`.
    pub ends: Vec<u32>,
}

/// What [`format_source`] made of a file.
pub struct FormatOutcome {
    /// The file as read, for showing the diagnostics.
    pub unit: Arc<SourceUnit>,
    /// What preprocessing, lexing and parsing found (not lowering: an
    /// undefined surface does not stop the formatter).
    pub diagnostics: Diagnostics,
    /// The formatted text, or `None` when the diagnostics have errors: a
    /// file that does not parse is not formatted (as rustfmt refuses).
    pub formatted: Option<String>,
}

/// Reads the file at `path` as rayshade does (preprocessed with `preprocess`,
/// lexed, parsed; not lowered) and, if that finds no error, formats its text
/// with the macro calls' roles known ([`MacroItems`]).
pub fn format_source(
    path: &Path,
    loader: &dyn FileLoader,
    preprocess_options: &PreprocessOptions,
    options: &FormatOptions,
) -> Result<FormatOutcome, ReadError> {
    let mut diagnostics = Diagnostics::new();
    let unit = Arc::new(preprocess(
        path,
        loader,
        preprocess_options,
        &mut diagnostics,
    )?);
    let lex = LexOptions {
        cpp: preprocess_options.enabled,
    };
    let mut sink = MacroItemSink {
        map: &unit.map,
        found: MacroItems::default(),
    };
    parse(&unit, lex, &mut sink, &mut diagnostics);
    let mut found = sink.found;
    for list in [&mut found.items, &mut found.opens, &mut found.ends] {
        list.sort_unstable();
        list.dedup();
    }
    let formatted = (!diagnostics.has_errors())
        .then(|| format_with(unit.map.file(MAIN_FILE).text.as_str(), &found, options));
    Ok(FormatOutcome {
        unit,
        diagnostics,
        formatted,
    })
}

/// The file a unit was read from is the first of its source map.
const MAIN_FILE: FileId = FileId(0);

/// Collects the macro calls of the main file that items, aggregate heads
/// and `end`s come from.
struct MacroItemSink<'a> {
    map: &'a SourceMap,
    found: MacroItems,
}

impl MacroItemSink<'_> {
    /// The offset in the main file of the outermost macro call that the
    /// unit's byte `at` came from, if it came from one written there.
    fn call_site(&self, at: u32) -> Option<u32> {
        if self.map.expansions.is_empty() {
            return None;
        }
        let location = self.map.locate(at)?;
        let outermost = *self.map.expansion_chain(location.expansion).last()?;
        let call = self.map.expansion(outermost).call_site;
        (call.file == MAIN_FILE).then_some(call.start)
    }

    fn note_item(&mut self, at: u32) {
        if let Some(call) = self.call_site(at) {
            self.found.items.push(call);
        }
    }
}

impl Sink for MacroItemSink<'_> {
    fn item(&mut self, item: Item) {
        self.note_item(item.span.start);
    }

    fn begin_aggregate(&mut self, head: AggregateHead) {
        self.note_item(head.span.start);
        if let Some(call) = self.call_site(head.keyword_span.start) {
            self.found.opens.push(call);
        }
    }

    fn end_aggregate(&mut self, tail: AggregateTail) {
        if let Some(call) = tail.end_span.and_then(|end| self.call_site(end.start)) {
            self.found.ends.push(call);
        }
    }

    fn plain_primitive(&mut self, primitive: &PlainPrimitive<'_>) {
        self.note_item(primitive.span.start);
    }
}

/// Formats `.ray` text on its own, without knowing which macro calls are
/// items ([`format_source`] knows); see the module documentation.
pub fn format_text(text: &str, options: &FormatOptions) -> String {
    format_with(text, &MacroItems::default(), options)
}

/// Formats `.ray` text, with the roles of its macro calls given.
pub fn format_with(text: &str, macros: &MacroItems, options: &FormatOptions) -> String {
    let pieces = pieces(text);
    let mut layout = Layout::new(text.len(), options.indent);
    for (i, sp) in pieces.iter().enumerate() {
        match &sp.piece {
            Piece::Directive(d) => layout.directive(d, sp.newlines >= 2),
            Piece::Comment(c) => {
                let next_newlines = pieces.get(i + 1).map(|n| n.newlines);
                layout.comment(c, sp, next_newlines);
            }
            Piece::Token(t, kind) => layout.token(t, *kind, sp, macros),
        }
    }
    let out = layout.finish();
    match LineEnding::of(text) {
        LineEnding::Lf => out,
        LineEnding::CrLf => out.replace('\n', "\r\n"),
    }
}

/// What the last line written holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LastLine {
    Nothing,
    Tokens,
    Comment,
    Directive,
}

/// The output being built, and what the pieces so far mean for the next.
struct Layout<'o> {
    out: String,
    indent: &'o str,
    /// Aggregates open.
    depth: usize,
    /// An aggregate head was read: the next item is its first member.
    open_pending: bool,
    /// The indentation level of the line the current item (or texture)
    /// started on; its continuation lines are one deeper.
    item_level: Option<usize>,
    /// The next token starts a line: a comment ended the line before it, or
    /// a directive, or nothing has been written yet.
    break_forced: bool,
    last_line: LastLine,
    paren: usize,
    /// The last two tokens' kinds, to see `name NAME <object>` and
    /// `filter box`.
    prev: Option<TokenKind>,
    prev2: Option<TokenKind>,
    /// The last token was a sign (a unary `-` or `+`): the next is glued.
    after_sign: bool,
    /// Comments on lines of their own, waiting for the indentation of the
    /// line after them: the text of each line, and whether a blank line
    /// came before it.
    waiting: Vec<(String, bool)>,
}

impl<'o> Layout<'o> {
    fn new(len: usize, indent: &'o str) -> Self {
        Layout {
            out: String::with_capacity(len + len / 8),
            indent,
            depth: 0,
            open_pending: false,
            item_level: None,
            break_forced: true,
            last_line: LastLine::Nothing,
            paren: 0,
            prev: None,
            prev2: None,
            after_sign: false,
            waiting: Vec::new(),
        }
    }

    /// Ends the line being written (blanks at its end dropped) and starts
    /// one at `level`, after a blank line if `blank` (never at the start).
    fn start_line(&mut self, blank: bool, level: usize) {
        self.end_line();
        if blank && !self.out.is_empty() && !self.out.ends_with("\n\n") {
            self.out.push('\n');
        }
        for _ in 0..level {
            self.out.push_str(self.indent);
        }
    }

    fn end_line(&mut self) {
        while self.out.ends_with([' ', '\t']) {
            self.out.pop();
        }
        if !self.out.is_empty() && !self.out.ends_with('\n') {
            self.out.push('\n');
        }
    }

    /// The level of a new item's line.
    fn item_start_level(&self) -> usize {
        self.depth + usize::from(self.open_pending)
    }

    /// Writes the waiting own-line comments at `level`.
    fn flush_comments(&mut self, level: usize) {
        for (text, blank) in std::mem::take(&mut self.waiting) {
            self.start_line(blank, level);
            self.out.push_str(&text);
            self.last_line = LastLine::Comment;
        }
    }

    fn directive(&mut self, text: &str, blank: bool) {
        self.flush_comments(self.item_start_level());
        self.start_line(blank, 0);
        self.out.push_str(&text.replace("\r\n", "\n"));
        self.last_line = LastLine::Directive;
        self.break_forced = true;
    }

    /// A comment: on a line of its own it waits for the indentation of what
    /// follows; otherwise it goes on the current line, and if nothing came
    /// after it on its line, nothing does now.
    fn comment(&mut self, text: &str, sp: &Spaced, next_newlines: Option<usize>) {
        let text = text.replace("\r\n", "\n");
        let own_line = sp.newlines > 0 || self.break_forced || !self.waiting.is_empty();
        if own_line {
            match self.waiting.last_mut() {
                Some((line, _)) if sp.newlines == 0 => {
                    line.push(' ');
                    line.push_str(&text);
                }
                _ => self.waiting.push((text, sp.newlines >= 2)),
            }
            self.break_forced = true;
            return;
        }
        if !self.out.ends_with(' ') && !self.out.ends_with('(') {
            self.out.push(' ');
        }
        self.out.push_str(&text);
        if text.starts_with("//") || next_newlines.map_or(true, |n| n > 0) {
            self.break_forced = true;
        }
    }

    fn token(&mut self, text: &str, kind: TokenKind, sp: &Spaced, macros: &MacroItems) {
        let keyword = match kind {
            TokenKind::Keyword(k) => Some(k),
            _ => None,
        };
        let at = u32::try_from(sp.offset).unwrap_or(u32::MAX);
        let top = self.paren == 0;
        let macro_item = top && macros.items.binary_search(&at).is_ok();
        let macro_end = top && macros.ends.binary_search(&at).is_ok();
        let continues_name = matches!(self.prev2, Some(TokenKind::Keyword(Keyword::Name)))
            && matches!(self.prev, Some(TokenKind::Ident));
        let after_filter = matches!(self.prev, Some(TokenKind::Keyword(Keyword::Filter)));
        let starts =
            top && ((keyword.is_some_and(starts_item) && !after_filter) || macro_item || macro_end);
        let new_item = starts && !continues_name;
        let is_end = keyword == Some(Keyword::End) || macro_end;
        let texture = top && keyword == Some(Keyword::Texture);
        let level = if new_item {
            if is_end {
                if self.open_pending {
                    self.open_pending = false;
                } else {
                    self.depth = self.depth.saturating_sub(1);
                }
            } else if self.open_pending {
                self.depth += 1;
                self.open_pending = false;
            }
            Some(self.depth)
        } else if texture {
            Some(self.depth + 1)
        } else if self.break_forced {
            // The object after `name NAME` on a line of its own starts the
            // item proper; anything else continues the item one deeper.
            Some(if starts {
                self.depth
            } else {
                self.item_level.map_or(self.depth, |l| l + 1)
            })
        } else {
            None
        };
        match level {
            Some(level) => {
                // Comments before an `end` belong to the members.
                self.flush_comments(if new_item && is_end { level + 1 } else { level });
                let blank = sp.newlines >= 2 && (new_item || self.last_line != LastLine::Tokens);
                self.start_line(blank, level);
                if new_item || texture || starts {
                    self.item_level = Some(level);
                }
                self.break_forced = false;
            }
            None => {
                let glue = (self.after_sign
                    && !matches!(kind, TokenKind::Punct(b'-') | TokenKind::Punct(b'+')))
                    || self.out.ends_with('(')
                    || matches!(kind, TokenKind::Punct(b')') | TokenKind::Punct(b','))
                    || (matches!(kind, TokenKind::Punct(b'('))
                        && !sp.spaced
                        && matches!(self.prev, Some(TokenKind::Ident)));
                if !glue && !self.out.ends_with(' ') {
                    self.out.push(' ');
                }
            }
        }
        self.out.push_str(text);
        self.last_line = LastLine::Tokens;
        let opens =
            keyword.is_some_and(is_aggregate) || (top && macros.opens.binary_search(&at).is_ok());
        if opens && top {
            self.open_pending = true;
        }
        match kind {
            TokenKind::Punct(b'(') => self.paren += 1,
            TokenKind::Punct(b')') => self.paren = self.paren.saturating_sub(1),
            _ => {}
        }
        // Outside parentheses a `-` or `+` can only be a sign; inside, it is
        // one unless it follows an operand.
        self.after_sign = matches!(kind, TokenKind::Punct(b'-') | TokenKind::Punct(b'+'))
            && (self.paren == 0
                || !matches!(
                    self.prev,
                    Some(TokenKind::Number | TokenKind::Ident | TokenKind::Punct(b')'))
                ));
        self.prev2 = self.prev;
        self.prev = Some(kind);
    }

    fn finish(mut self) -> String {
        self.flush_comments(self.item_start_level());
        self.end_line();
        self.out
    }
}
