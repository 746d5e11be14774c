//! The cpp-mode driver: the stack of open files, the scanners that copy
//! running text to the output, and the printer that writes macro
//! expansions with GCC's spacing.
//!
//! Running text is never tokenized as a whole. The active scanner walks the
//! bytes with a class table and only stops at identifier starts (to look
//! them up as macros), comments, literals, backslash-newlines and `#` at the
//! start of a line. Everything between those events is copied verbatim,
//! as one exact segment per run.

use std::collections::{HashMap, HashSet};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use memchr::{memchr, memchr2, memchr3, memmem};

use super::decode::DecodeProblem;
use super::expand::{Context, Entered, Run};
use super::lex::{
    self, avoid_paste, class, ident_end, is_blank, lex_one, literal_end, prev_in_text, splice_at,
    Kind, Prev, Tok, BACKSLASH, BLANK, HASH, IDENT, NEWLINE, PREV_WHITE, SLASH, SRC_NULL,
};
use super::macros::{Builtin, Macro, MacroKind, MacroTable};
use super::output::Output;
use super::{FileLoader, MacroOption, PreprocessOptions};
use crate::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::span::{FileId, FileSpan, Segment, SourceFile, SourceMap};

/// Most expanded text one top-level macro invocation may produce.
pub(super) const MAX_RUN_OUTPUT: usize = 8 << 20;
/// Most expanded text the whole unit may produce.
const MAX_TOTAL_EXPANDED: usize = 256 << 20;
/// Most text the unit may have at all (offsets are `u32`).
const MAX_OUTPUT: usize = 2 << 30;
/// Include nesting limit (GCC's).
pub(super) const MAX_INCLUDE_DEPTH: usize = 200;
/// Most `#include`s one unit may perform (guards against include bombs).
pub(super) const MAX_INCLUDES: usize = 1 << 16;

/// One open file.
pub(super) struct Frame {
    pub file: FileId,
    pub text: Arc<str>,
    /// The path it was read from (includes are resolved from its directory).
    pub path: PathBuf,
    /// `path` normalized, to recognize the same file on the include stack.
    pub key: PathBuf,
    pub pos: usize,
    /// Only white space and comments since the last newline.
    pub at_bol: bool,
    pub line_start: usize,
    /// Where the last block comment ended (a comment is white space).
    pub comment_end: usize,
    /// Conditionals below this index belong to the files that include it.
    pub cond_base: usize,
    counted_pos: usize,
    counted_lines: u32,
}

/// An open `#if` group.
#[derive(Clone, Debug)]
pub(super) struct Cond {
    /// The directive name of the `#if`/`#ifdef`/`#ifndef`.
    pub at: FileSpan,
    pub directive: &'static str,
    /// The current branch is not output.
    pub skipping: bool,
    /// The whole group is inside a skipped branch.
    pub outer: bool,
    /// Some branch was (or, when `outer`, counts as) taken.
    pub taken: bool,
    pub else_at: Option<FileSpan>,
}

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

/// Lexically normalized path: `.` removed, `a/..` folded.
pub(super) fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if matches!(out.components().next_back(), Some(Component::Normal(_))) {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// The printer's state between tokens of one expansion (GCC's
/// `scan_translation_unit` logic).
#[derive(Clone, Copy)]
pub(super) struct Printer {
    pub prev: Option<Prev>,
    /// A macro boundary (padding) came since the last token.
    avoid: bool,
    /// The white space of the token the pending padding stands for
    /// (GCC's `print.source`; `None` is its NULL).
    source: Option<bool>,
}

/// The end of the last top-level expansion, when the token after it in the
/// file is a macro whose expansion must be checked against it instead.
pub(super) struct LastEnd {
    out_len: usize,
    file: FileId,
    pos: usize,
    printer: Printer,
}

/// The preprocessor's whole state for one unit.
pub(super) struct Pp<'a> {
    pub loader: &'a dyn FileLoader,
    pub options: &'a PreprocessOptions,
    pub diags: &'a mut Diagnostics,
    pub map: SourceMap,
    /// The text of every file, by id (the same `Arc`s as in `map`).
    pub texts: Vec<Arc<str>>,
    pub out: Output,
    pub macros: MacroTable,
    pub conds: Vec<Cond>,
    pub frames: Vec<Frame>,
    /// Decoded files by normalized path, and whether their decoding
    /// problem was reported.
    pub cache: HashMap<PathBuf, (Arc<str>, Option<DecodeProblem>)>,
    /// Files that said `#pragma once`.
    pub once: HashSet<PathBuf>,
    pub counter: u64,
    pub includes: usize,
    expanded_total: usize,
    /// Set after the unit's expansion budget is spent: macros are no
    /// longer expanded.
    pub expansion_off: bool,
    /// Set when the output reached its hard limit: processing stops.
    halted: bool,
    pub ctx: Vec<Context>,
    pub run: Run,
    /// A top-level invocation is being expanded (directives met while
    /// collecting its arguments are processed, but write nothing).
    pub in_run: bool,
    last_end: Option<LastEnd>,
    pub main: FileId,
    /// Definitions from the command line are being read.
    pub defining_cmdline: bool,
    /// Offset of the `#` of the directive being processed (for `__LINE__`).
    pub directive_pos: Option<usize>,
}

impl<'a> Pp<'a> {
    pub fn new(
        loader: &'a dyn FileLoader,
        options: &'a PreprocessOptions,
        diags: &'a mut Diagnostics,
        map: SourceMap,
        main: FileId,
    ) -> Pp<'a> {
        let texts: Vec<Arc<str>> = map.files.iter().map(|f| f.text.clone()).collect();
        let texts_main = texts
            .get(main.0 as usize)
            .cloned()
            .unwrap_or_else(|| "".into());
        Pp {
            loader,
            options,
            diags,
            map,
            texts,
            out: Output::new(texts_main),
            macros: MacroTable::default(),
            conds: Vec::new(),
            frames: Vec::new(),
            cache: HashMap::new(),
            once: HashSet::new(),
            counter: 0,
            includes: 0,
            expanded_total: 0,
            expansion_off: false,
            halted: false,
            ctx: Vec::new(),
            run: Run::default(),
            in_run: false,
            last_end: None,
            main,
            defining_cmdline: false,
            directive_pos: None,
        }
    }

    /// Preprocesses the main file; returns the output text and the map.
    pub fn run(mut self) -> (Arc<str>, SourceMap) {
        let main_text = self
            .texts
            .get(self.main.0 as usize)
            .cloned()
            .unwrap_or_else(|| "".into());
        self.define_builtins();
        self.apply_macro_options();
        let path = self.map.file(self.main).path.clone();
        self.push_frame(self.main, path);
        // A UTF-8 byte order mark is not text (GCC skips it).
        if main_text.starts_with('\u{feff}') {
            if let Some(f) = self.frames.last_mut() {
                f.pos = 3;
            }
        }
        self.main_loop();
        if self.map.segments.is_empty() {
            self.map.push_segment(Segment {
                out_start: 0,
                file: self.main,
                file_start: 0,
                file_len: 0,
                exact: true,
                expansion: None,
            });
        }
        self.map.output_len = self.out.len() as u32;
        (self.out.finish(), self.map)
    }

    fn main_loop(&mut self) {
        while !self.frames.is_empty() {
            if self.halted {
                self.frames.clear();
                break;
            }
            let event = if self.skipping() {
                self.scan_skipped()
            } else {
                self.scan_active()
            };
            match event {
                Event::Eof => self.end_frame(),
                Event::Directive(hash) => self.directive(hash),
                Event::Unterminated(at) => {
                    self.report_unterminated(at);
                    self.end_frame();
                }
            }
        }
    }

    pub fn add_file(&mut self, file: SourceFile) -> FileId {
        self.texts.push(file.text.clone());
        self.map.add_file(file)
    }

    pub fn push_frame(&mut self, file: FileId, path: PathBuf) {
        let text = self
            .texts
            .get(file.0 as usize)
            .cloned()
            .unwrap_or_else(|| "".into());
        self.frames.push(Frame {
            file,
            text,
            key: normalize(&path),
            path,
            pos: 0,
            at_bol: true,
            line_start: 0,
            comment_end: usize::MAX,
            cond_base: self.conds.len(),
            counted_pos: 0,
            counted_lines: 0,
        });
    }

    /// Closes the innermost file: its open conditionals are errors.
    fn end_frame(&mut self) {
        let Some(frame) = self.frames.pop() else {
            return;
        };
        let open: Vec<Cond> = self
            .conds
            .drain(frame.cond_base.min(self.conds.len())..)
            .collect();
        for c in open {
            let d = Diagnostic::new(
                codes::UNTERMINATED_CONDITIONAL,
                format!("unterminated `#{}`", c.directive),
            )
            .with_file_label(
                c.at,
                Some(format!("this `#{}` has no `#endif`", c.directive)),
            )
            .with_help(
                "add the missing `#endif` (a conditional must end in the file where it starts)",
            );
            self.report_in(d, c.at.file);
        }
    }

    pub fn skipping(&self) -> bool {
        self.conds.last().is_some_and(|c| c.skipping)
    }

    /// The innermost conditional, if it belongs to the current file.
    pub fn own_cond(&mut self) -> Option<&mut Cond> {
        let base = self.frames.last().map_or(0, |f| f.cond_base);
        if self.conds.len() > base {
            self.conds.last_mut()
        } else {
            None
        }
    }

    // ---- diagnostics

    pub fn report(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Reports a diagnostic located in `file`, adding "included from" notes.
    pub fn report_in(&mut self, d: Diagnostic, file: FileId) {
        let d = self.include_notes(d, file);
        self.diags.push(d);
    }

    pub fn include_notes(&self, mut d: Diagnostic, file: FileId) -> Diagnostic {
        let mut f = file;
        for _ in 0..64 {
            let Some(from) = self
                .map
                .files
                .get(f.0 as usize)
                .and_then(|x| x.included_from)
            else {
                break;
            };
            let name = self
                .map
                .files
                .get(from.file.0 as usize)
                .map_or("?", |x| &x.name);
            d = d.with_note(format!("included from {name}"), Some(from));
            f = from.file;
        }
        d
    }

    /// Labels a token where the user can see it: itself when it is file
    /// text, otherwise the outermost call site of its expansion, with notes
    /// naming the macros it came through.
    pub fn label_tok(&self, mut d: Diagnostic, t: &Tok, label: Option<String>) -> Diagnostic {
        let chain = self.map.expansion_chain(t.expansion);
        let Some(&outer) = chain.last() else {
            let d = d.with_file_label(t.span(), label);
            return self.include_notes(d, t.file);
        };
        let call = self.map.expansion(outer).call_site;
        d = d.with_file_label(call, label);
        for (i, &id) in chain.iter().enumerate().take(8) {
            let e = self.map.expansion(id);
            let at = if i == 0 && t.exact() {
                Some(t.span())
            } else {
                e.definition
            };
            let message = match e.definition {
                Some(_) => format!("in expansion of macro `{}`, defined here", e.macro_name),
                None => format!(
                    "in expansion of macro `{}`, defined on the command line",
                    e.macro_name
                ),
            };
            d = d.with_note(message, at.or(e.definition));
        }
        self.include_notes(d, call.file)
    }

    pub fn report_tok(&mut self, d: Diagnostic, t: &Tok, label: Option<String>) {
        let d = self.label_tok(d, t, label);
        self.diags.push(d);
    }

    fn report_unterminated(&mut self, at: usize) {
        let Some(f) = self.frames.last() else {
            return;
        };
        let span = FileSpan::new(f.file, at as u32, at as u32 + 2);
        let d = Diagnostic::new(codes::UNTERMINATED_COMMENT, "unterminated comment")
            .with_file_label(span, Some("this comment is never closed".into()))
            .with_help("close the comment with `*/`; the original rayshade hangs at the end of the file instead of reporting this");
        self.report_in(d, span.file);
    }

    /// 0-based physical line of `pos` in the innermost file.
    pub fn physical_line(&mut self, pos: usize) -> u32 {
        let Some(f) = self.frames.last_mut() else {
            return 0;
        };
        let b = f.text.as_bytes();
        let pos = pos.min(b.len());
        if pos >= f.counted_pos {
            let n = memchr::memchr_iter(b'\n', &b[f.counted_pos..pos]).count() as u32;
            f.counted_lines += n;
            f.counted_pos = pos;
            f.counted_lines
        } else {
            self.map.file(f.file).physical_line(pos as u32)
        }
    }

    // ---- macros from the command line and builtins

    fn define_builtins(&mut self) {
        let builtins = [
            ("__FILE__", Builtin::File),
            ("__LINE__", Builtin::Line),
            ("__COUNTER__", Builtin::Counter),
            ("__INCLUDE_LEVEL__", Builtin::IncludeLevel),
            ("__BASE_FILE__", Builtin::BaseFile),
        ];
        for (name, b) in builtins {
            self.macros.define(Macro {
                name: name.into(),
                kind: MacroKind::Builtin(b),
                body: Vec::new().into(),
                has_paste: false,
                definition: None,
                disabled: false,
            });
        }
    }

    /// Applies `--define`/`--undefine`/`-P -D…` in order. They are written
    /// as directives into a `<command line>` file (so diagnostics can point
    /// at them) and read by the directive code.
    fn apply_macro_options(&mut self) {
        if self.options.macros.is_empty() {
            return;
        }
        let mut text = String::new();
        let mut lines = Vec::new();
        for option in &self.options.macros {
            let start = text.len();
            let (name, valid) = match option {
                MacroOption::Define { name, value } => {
                    let value = value.as_deref().unwrap_or("1").replace(['\n', '\r'], " ");
                    text.push_str("#define ");
                    let name_at = text.len();
                    text.push_str(name);
                    text.push(' ');
                    text.push_str(&value);
                    (name_at..name_at + name.len(), valid_define_name(name))
                }
                MacroOption::Undefine(name) => {
                    text.push_str("#undef ");
                    let name_at = text.len();
                    text.push_str(name);
                    let ok = !name.is_empty() && name.len() == ident_prefix(name);
                    (name_at..name_at + name.len(), ok)
                }
            };
            text.push('\n');
            lines.push((start, name, valid));
        }
        let file = self.add_file(SourceFile::new(
            PathBuf::from("<command line>"),
            "<command line>".into(),
            text.into(),
        ));
        self.push_frame(file, PathBuf::from("<command line>"));
        self.defining_cmdline = true;
        for (start, name, valid) in lines {
            if valid {
                self.directive(start);
            } else {
                let span = FileSpan::new(file, name.start as u32, name.end as u32);
                let shown = self
                    .texts
                    .get(file.0 as usize)
                    .and_then(|t| t.get(name.clone()))
                    .unwrap_or("");
                self.report(
                    Diagnostic::new(
                        codes::INVALID_MACRO_OPTION,
                        format!("`{shown}` is not a valid macro name"),
                    )
                    .with_file_label(span, Some("a macro name must be an identifier".into()))
                    .with_help("write `--define NAME` or `--define NAME=VALUE` (or `-P -DNAME=VALUE`), where NAME is letters, digits and `_`, not starting with a digit"),
                );
            }
        }
        self.defining_cmdline = false;
        self.frames.pop();
    }

    // ---- output

    /// Copies `text[from..to]` of `file` to the output as an exact segment.
    pub fn emit_verbatim(&mut self, file: FileId, text: &str, from: usize, to: usize) {
        if to <= from {
            return;
        }
        let Some(s) = text.get(from..to) else {
            return;
        };
        if !self.room_for(s.len()) {
            return;
        }
        self.map.push_segment(Segment {
            out_start: self.out.len() as u32,
            file,
            file_start: from as u32,
            file_len: s.len() as u32,
            exact: true,
            expansion: None,
        });
        self.out.push_file_text(file == self.main, from, s);
    }

    fn room_for(&mut self, n: usize) -> bool {
        if self.out.len() + n <= MAX_OUTPUT {
            return true;
        }
        if !self.halted {
            self.halted = true;
            let d = Diagnostic::new(
                codes::MACRO_EXPANSION_LIMIT,
                "the preprocessed text exceeds 2 GiB; preprocessing stopped",
            );
            self.report(d);
        }
        false
    }

    /// Writes one space mapped (non-exactly) to `span`.
    fn emit_space(&mut self, span: FileSpan, expansion: Option<crate::span::ExpansionId>) {
        if !self.room_for(1) {
            return;
        }
        self.map.push_segment(Segment {
            out_start: self.out.len() as u32,
            file: span.file,
            file_start: span.start,
            file_len: span.end.saturating_sub(span.start),
            exact: false,
            expansion,
        });
        self.out.push(' ');
    }

    /// Prints one token of an expansion (padding tokens only update the
    /// spacing state).
    pub fn print(&mut self, p: &mut Printer, t: &Tok) {
        match t.kind {
            Kind::Padding => {
                p.avoid = true;
                let src = (t.flags & SRC_NULL == 0).then_some(t.flags & PREV_WHITE != 0);
                if p.source.is_none() || (p.source == Some(false) && src.is_none()) {
                    p.source = src;
                }
                return;
            }
            Kind::Placemarker | Kind::Param(_) | Kind::Stringify(_) => return,
            _ => {}
        }
        let (len, prev, exact, mut space) = {
            let s = lex::spelling(&self.texts, t);
            let space = if p.avoid {
                let white = p.source.unwrap_or(t.prev_white());
                white
                    || p.prev
                        .is_some_and(|prev| avoid_paste(prev, t.kind, s.as_bytes()))
            } else {
                t.prev_white()
            };
            let exact = t.text.is_none() && t.end.saturating_sub(t.start) as usize == s.len();
            (s.len(), Prev::new(t.kind, s.as_bytes()), exact, space)
        };
        if self.out.at_blank() {
            space = false;
        }
        if !self.room_for(len + usize::from(space)) {
            return;
        }
        let origin = (t.file, t.start, t.end.saturating_sub(t.start));
        if space {
            self.map.push_segment(Segment {
                out_start: self.out.len() as u32,
                file: origin.0,
                file_start: origin.1,
                file_len: origin.2,
                exact: false,
                expansion: t.expansion,
            });
            self.out.push(' ');
        }
        self.map.push_segment(Segment {
            out_start: self.out.len() as u32,
            file: origin.0,
            file_start: origin.1,
            file_len: origin.2,
            exact,
            expansion: t.expansion,
        });
        self.out.push_str(lex::spelling(&self.texts, t));
        p.prev = Some(prev);
        p.avoid = false;
        p.source = None;
        self.run.out_bytes += len + usize::from(space);
        if self.run.out_bytes > MAX_RUN_OUTPUT {
            self.abort_run(format!(
                "the expansion produces more than {} MiB of text",
                MAX_RUN_OUTPUT >> 20
            ));
        }
    }

    /// Drops output written after `mark` (an aborted expansion).
    fn truncate_output(&mut self, mark: usize) {
        self.out.truncate(mark);
        while self
            .map
            .segments
            .last()
            .is_some_and(|s| s.out_start as usize >= mark)
        {
            self.map.segments.pop();
        }
        if let Some(last) = self.map.segments.last_mut() {
            let len = mark as u32 - last.out_start;
            if last.exact && last.file_len > len {
                last.file_len = len;
            }
        }
    }

    // ---- scanners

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
    fn scan_active(&mut self) -> Event {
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
                    if starts {
                        let end = ident_end(b, i);
                        if let Some(m) = self.macros.lookup(&b[i..end]) {
                            self.emit_verbatim(file, &text, run, i);
                            run = i;
                            if let Some(f) = self.frames.last_mut() {
                                f.pos = end;
                                f.at_bol = false;
                                f.comment_end = comment_end;
                            }
                            if let Some(next) = self.expand_top(i, end, m) {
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
    pub fn scan_skipped(&mut self) -> Event {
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
    pub fn file_has_lparen(&self, pos: usize) -> bool {
        let Some(f) = self.frames.last() else {
            return false;
        };
        let b = f.text.as_bytes();
        let sk = skip_space(b, pos, false, f.line_start);
        sk.stop == Stop::Token && b.get(sk.pos) == Some(&b'(')
    }

    // ---- top-level expansion

    /// Expands the macro `m` named at `name_start..name_end` in the
    /// innermost file. Returns where the running text goes on, or `None`
    /// when the name is not an invocation (a function-like macro without
    /// arguments), in which case nothing was written.
    fn expand_top(&mut self, name_start: usize, name_end: usize, m: usize) -> Option<usize> {
        let (file, text) = {
            let f = self.frames.last()?;
            (f.file, f.text.clone())
        };
        if self.macros.get(m)?.is_function() && !self.file_has_lparen(name_end) {
            return None;
        }
        let mut printer = self.printer_before(file, text.as_bytes(), name_start);
        let prev = printer.prev;
        let name = Tok::new(Kind::Ident, file, name_start, name_end);
        let out_mark = self.out.len();
        let first_expansion = self.map.expansions.len();
        self.run = Run::top(name.clone());
        self.in_run = true;
        match self.enter_macro(m, &name) {
            Entered::Yes => {
                let pad = Tok::padding(Some(&name), file);
                self.print(&mut printer, &pad);
                while let Some(t) = self.expand_next() {
                    self.print(&mut printer, &t);
                    if self.run.aborted {
                        break;
                    }
                }
            }
            Entered::No | Entered::Dropped => {
                self.in_run = false;
                self.pop_contexts_to(0);
                self.emit_verbatim(file, &text, name_start, name_end);
                return Some(self.frames.last().map_or(name_end, |f| f.pos.max(name_end)));
            }
        }
        if self.run.aborted {
            self.truncate_output(out_mark);
            self.pop_contexts_to(0);
            printer = Printer {
                prev,
                avoid: false,
                source: None,
            };
        }
        self.in_run = false;
        let next = self.frames.last().map_or(name_end, |f| f.pos.max(name_end));
        // The outermost expansion covers everything read from the file.
        if let Some(root) = self.map.expansions.get_mut(first_expansion) {
            if root.call_site.file == file && root.parent.is_none() {
                root.call_site.end = root.call_site.end.max(next as u32);
            }
        }
        self.expanded_total += self.out.len() - out_mark;
        if self.expanded_total > MAX_TOTAL_EXPANDED && !self.expansion_off {
            self.expansion_off = true;
            let d = Diagnostic::new(
                codes::MACRO_EXPANSION_LIMIT,
                format!(
                    "macro expansions produced more than {} MiB of text; later macros are not expanded",
                    MAX_TOTAL_EXPANDED >> 20
                ),
            );
            self.report_tok(d, &name, Some("the limit was reached here".into()));
        }
        self.after_expansion(file, text.as_bytes(), next, printer);
        Some(next)
    }

    /// The printer state for a macro name at `at`: what precedes it in the
    /// output decides the spacing of its expansion's first token.
    fn printer_before(&mut self, file: FileId, b: &[u8], at: usize) -> Printer {
        if let Some(last) = self.last_end.take() {
            if last.out_len == self.out.len() && last.file == file && last.pos == at {
                return last.printer;
            }
        }
        let white = self.out.at_blank() || self.frames.last().is_some_and(|f| f.comment_end == at);
        Printer {
            prev: if white { None } else { prev_in_text(b, at) },
            avoid: false,
            source: None,
        }
    }

    /// After an expansion: if the next file token would paste onto its last
    /// token, write a space (or leave the check to the next expansion when
    /// that token is itself a macro call).
    fn after_expansion(&mut self, file: FileId, b: &[u8], pos: usize, printer: Printer) {
        self.last_end = None;
        let Some(&c) = b.get(pos) else {
            return;
        };
        if is_blank(c) || c == b'\n' || splice_at(b, pos).is_some() {
            return;
        }
        if c == b'/' && matches!(b.get(pos + 1), Some(b'*' | b'/')) {
            // A comment is white space to cpp, but written after a `/` it
            // would make `//` or `/*` of it.
            if self.out.last() == Some(b'/') {
                self.emit_space(FileSpan::new(file, pos as u32, pos as u32 + 2), None);
            }
            return;
        }
        let (kind, end) = lex_one(b, pos);
        if kind == Kind::Ident && !self.expansion_off {
            if let Some(m) = self.macros.lookup(&b[pos..end]) {
                let function = self.macros.get(m).is_some_and(Macro::is_function);
                if !function || self.file_has_lparen(end) {
                    self.last_end = Some(LastEnd {
                        out_len: self.out.len(),
                        file,
                        pos,
                        printer,
                    });
                    return;
                }
            }
        }
        // A trailing macro boundary that stood for white space (an empty
        // argument after a blank, say) still separates, as in GCC.
        let white = printer.avoid && printer.source == Some(true);
        let paste = printer
            .prev
            .is_some_and(|prev| avoid_paste(prev, kind, b.get(pos..end).unwrap_or(&[])));
        let at_blank = self.out.at_blank();
        if (white || paste) && !at_blank {
            self.emit_space(FileSpan::new(file, pos as u32, end as u32), None);
        }
    }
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

/// Length of the identifier at the start of `s`.
pub(super) fn ident_prefix(s: &str) -> usize {
    let b = s.as_bytes();
    match b.first() {
        Some(&c) if class(c) == IDENT => ident_end(b, 0),
        _ => 0,
    }
}

/// `NAME` or `NAME(params)` as `--define` accepts it.
fn valid_define_name(name: &str) -> bool {
    let n = ident_prefix(name);
    n > 0 && (n == name.len() || name[n..].starts_with('('))
}

/// The diagnostic for a file that is not plain UTF-8 text.
pub(super) fn decode_diagnostic(problem: DecodeProblem, file: FileId) -> Diagnostic {
    match problem {
        DecodeProblem::Latin1 { at } => Diagnostic::new(
            codes::NOT_UTF8,
            "the file is not valid UTF-8; it was read as Latin-1",
        )
        .with_file_label(
            FileSpan::new(file, at as u32, at as u32 + 1),
            Some("first byte that is not UTF-8".into()),
        )
        .with_help("convert the file to UTF-8 (e.g. `iconv -f latin1 -t utf-8`)"),
        DecodeProblem::Binary { at } => {
            Diagnostic::new(codes::BINARY_INPUT, "the file is not text")
                .with_file_label(FileSpan::new(file, 0, 0), None)
                .with_note(format!("byte {at} is a NUL or control character"), None)
                .with_help(
                    "a scene file is plain text; is this an image, a compressed or an object file?",
                )
        }
        DecodeProblem::TooLarge { len } => Diagnostic::new(
            codes::IO_ERROR,
            format!("the file is too large ({len} bytes; the limit is 2 GiB)"),
        )
        .with_file_label(FileSpan::new(file, 0, 0), None),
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
    fn normalized_paths() {
        assert_eq!(
            normalize(Path::new("a/./b/../c.ray")),
            PathBuf::from("a/c.ray")
        );
        assert_eq!(normalize(Path::new("../x")), PathBuf::from("../x"));
    }

    #[test]
    fn define_names() {
        assert!(valid_define_name("X"));
        assert!(valid_define_name("F(x)"));
        assert!(!valid_define_name("1X"));
        assert!(!valid_define_name("X-Y"));
        assert!(!valid_define_name(""));
    }
}
