//! Directive lines: reading them (backslash-newlines, comments as white
//! space) and carrying them out.

use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;

use memchr::memmem;

use super::decode::decode;
use super::driver::{decode_diagnostic, normalize};
use super::lex::{self, is_blank, lex_one, Kind, Texts, Tok, PASTE_LEFT, PREV_WHITE};
use super::macros::{same_definition, Macro, MacroKind};
use super::state::{Cond, Pp};
use crate::diagnostic::{codes, Diagnostic, Severity};
use crate::limits::{MAX_INCLUDES, MAX_INCLUDE_DEPTH, MAX_LINE_NUMBER};
use crate::span::{FileId, FileSpan, LineDirective, SharedText, SourceFile};

/// A directive line, lexed.
pub(super) struct Line {
    /// The tokens after the `#`.
    pub toks: Vec<Tok>,
    /// Where the text after the line starts.
    pub end: usize,
    /// The newline that ends the line, if any.
    pub newline: Option<usize>,
    /// A `/*` on the line that is never closed.
    pub unterminated: Option<usize>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    Normal,
    Block,
    LineComment,
    Literal(u8),
}

/// Length of a backslash-newline at `i`; blanks may stand between the two
/// (GCC accepts that with a warning).
fn splice_len(b: &[u8], i: usize) -> Option<usize> {
    if b.get(i) != Some(&b'\\') {
        return None;
    }
    let mut j = i + 1;
    while b.get(j).is_some_and(|&c| c == b' ' || c == b'\t') {
        j += 1;
    }
    match (b.get(j), b.get(j + 1)) {
        (Some(b'\n'), _) => Some(j + 1 - i),
        (Some(b'\r'), Some(b'\n')) => Some(j + 2 - i),
        _ => None,
    }
}

/// Reads the directive line whose text starts at `from` (just after `#`).
pub(super) fn read_line(texts: &mut Texts, file: FileId, text: &str, from: usize) -> Line {
    let b = text.as_bytes();
    let mut clean: Vec<u8> = Vec::new();
    // (clean offset, raw offset) after each backslash-newline.
    let mut marks: Vec<(usize, usize)> = vec![(0, from)];
    let mut i = from;
    let mut state = State::Normal;
    let mut block_start = 0;
    let mut newline = None;
    while let Some(&c) = b.get(i) {
        if c == b'\\' {
            if let Some(n) = splice_len(b, i) {
                i += n;
                marks.push((clean.len(), i));
                continue;
            }
        }
        match state {
            State::Normal => match c {
                b'\n' => {
                    newline = Some(i);
                    break;
                }
                b'/' if b.get(i + 1) == Some(&b'*') => {
                    state = State::Block;
                    block_start = i;
                    clean.extend_from_slice(b"/*");
                    i += 2;
                    continue;
                }
                b'/' if b.get(i + 1) == Some(&b'/') => state = State::LineComment,
                b'"' | b'\'' => state = State::Literal(c),
                _ => {}
            },
            State::Block => {
                if c == b'*' && b.get(i + 1) == Some(&b'/') {
                    clean.extend_from_slice(b"*/");
                    i += 2;
                    state = State::Normal;
                    continue;
                }
            }
            State::LineComment => {
                if c == b'\n' {
                    newline = Some(i);
                    break;
                }
            }
            State::Literal(q) => match c {
                b'\n' => {
                    newline = Some(i);
                    break;
                }
                b'\\' if b.get(i + 1).is_some_and(|&n| n != b'\n') => {
                    clean.push(c);
                    i += 1;
                    if let Some(&n) = b.get(i) {
                        clean.push(n);
                        i += 1;
                    }
                    continue;
                }
                _ if c == q => state = State::Normal,
                _ => {}
            },
        }
        clean.push(c);
        i += 1;
    }
    let end = newline.map_or(b.len(), |n| n + 1);
    let unterminated = (state == State::Block).then_some(block_start);
    let raw = |c: usize| -> usize {
        let k = marks.partition_point(|&(cl, _)| cl <= c).saturating_sub(1);
        let (cl, r) = marks.get(k).copied().unwrap_or((0, from));
        r + (c - cl)
    };
    let mut toks = Vec::new();
    let mut j = 0;
    let mut white = false;
    while j < clean.len() {
        let c = clean[j];
        if is_blank(c) || c == b'\n' {
            white = true;
            j += 1;
            continue;
        }
        if c == b'/' && clean.get(j + 1) == Some(&b'*') {
            j = memmem::find(&clean[j + 2..], b"*/").map_or(clean.len(), |k| j + 2 + k + 2);
            white = true;
            continue;
        }
        if c == b'/' && clean.get(j + 1) == Some(&b'/') {
            break;
        }
        let (kind, e) = lex_one(&clean, j);
        let e = e.max(j + 1).min(clean.len());
        let rs = raw(j);
        let re = raw(e - 1) + 1;
        let mut t = Tok::new(kind, file, rs, re);
        if white {
            t.flags |= PREV_WHITE;
        }
        if re - rs != e - j {
            t.text = texts.make(String::from_utf8_lossy(&clean[j..e]));
        }
        toks.push(t);
        white = false;
        j = e;
    }
    Line {
        toks,
        end,
        newline,
        unterminated,
    }
}

/// Which conditional directive.
#[derive(Clone, Copy, PartialEq, Eq)]
enum CondKind {
    If,
    Ifdef,
    Ifndef,
}

impl Pp<'_> {
    fn spell(&self, t: &Tok) -> String {
        lex::spelling(&self.texts, t).to_owned()
    }

    /// Carries out the directive whose `#` is at `hash` in the innermost
    /// file, and moves past its line.
    pub(super) fn directive(&mut self, hash: usize) {
        let Some(f) = self.frames.last() else {
            return;
        };
        let (file, text) = (f.file, f.text.clone());
        let line = read_line(&mut self.texts, file, &text, hash + 1);
        if let Some(f) = self.frames.last_mut() {
            f.pos = line.end;
            f.at_bol = true;
            f.line_start = line.end;
        }
        if let Some(at) = line.unterminated {
            let span = FileSpan::new(file, at as u32, at as u32 + 2);
            let d = Diagnostic::new(codes::UNTERMINATED_COMMENT, "unterminated comment")
                .with_file_label(span, Some("this comment is never closed".into()))
                .with_help("close the comment with `*/`; the original rayshade hangs at the end of the file instead of reporting this");
            self.report_in(d, file);
        }
        self.directive_pos = Some(hash);
        let hash_tok = Tok::new(Kind::Punct, file, hash, hash + 1);
        self.dispatch(&line, &hash_tok);
        self.directive_pos = None;
        if !self.skipping() && !self.in_run && !self.defining_cmdline {
            if let Some(nl) = line.newline {
                self.emit_verbatim(file, &text, nl, nl + 1);
            }
        }
    }

    fn dispatch(&mut self, line: &Line, hash: &Tok) {
        let skipping = self.skipping();
        let toks = &line.toks;
        let Some(first) = toks.first() else {
            return; // the null directive
        };
        let rest = &toks[1..];
        let name = self.spell(first);
        if first.kind == Kind::Ident {
            match name.as_str() {
                "if" => return self.do_if(CondKind::If, rest, first),
                "ifdef" => return self.do_if(CondKind::Ifdef, rest, first),
                "ifndef" => return self.do_if(CondKind::Ifndef, rest, first),
                "elif" => return self.do_elif(None, rest, first),
                "elifdef" => return self.do_elif(Some(false), rest, first),
                "elifndef" => return self.do_elif(Some(true), rest, first),
                "else" => return self.do_else(rest, first),
                "endif" => return self.do_endif(rest, first),
                _ => {}
            }
        }
        if skipping {
            return;
        }
        if first.kind == Kind::Number {
            // GNU line marker: `# 33 "file" 1 3`.
            return self.do_line(toks, first, true);
        }
        if first.kind != Kind::Ident {
            let d = Diagnostic::new(codes::INVALID_DIRECTIVE, format!("invalid preprocessing directive `#{name}`"))
                .with_help("a `#` at the start of a line begins a directive such as `#define`, `#include` or `#if`");
            return self.report_tok(d, first, Some("not a directive".into()));
        }
        match name.as_str() {
            "define" => self.do_define(rest, first),
            "undef" => self.do_undef(rest, first),
            "include" | "include_next" | "import" => self.do_include(rest, first, name == "import"),
            "line" => self.do_line(rest, first, false),
            "error" => self.do_message(rest, first, false),
            "warning" => self.do_message(rest, first, true),
            "pragma" => {
                if rest.first().is_some_and(|t| self.spell(t) == "once") {
                    if let Some(f) = self.frames.last() {
                        self.once.insert(f.key.clone());
                    }
                }
            }
            "ident" | "sccs" | "assert" | "unassert" => {}
            _ => {
                let d = Diagnostic::new(codes::INVALID_DIRECTIVE, format!("invalid preprocessing directive `#{name}`"))
                    .with_help("known directives: #define #undef #include #if #ifdef #ifndef #elif #else #endif #line #error #warning #pragma");
                let _ = hash;
                self.report_tok(d, first, Some("unknown directive".into()));
            }
        }
    }

    /// Warns about tokens after a directive that takes none (or no more).
    fn extra_tokens(&mut self, extra: &[Tok], directive: &str) {
        let Some(t) = extra.first() else {
            return;
        };
        let d = Diagnostic::new(
            codes::INVALID_DIRECTIVE,
            format!("extra tokens at end of `#{directive}` directive"),
        )
        .with_severity(Severity::Warning)
        .with_help("cpp ignores them; put a comment in `/* */` if it is one");
        self.report_tok(d, t, Some("ignored".into()));
    }

    // ---- conditionals

    fn do_if(&mut self, kind: CondKind, rest: &[Tok], dir: &Tok) {
        let outer = self.skipping();
        let directive = match kind {
            CondKind::If => "if",
            CondKind::Ifdef => "ifdef",
            CondKind::Ifndef => "ifndef",
        };
        let value = if outer {
            false
        } else {
            match kind {
                CondKind::If => self.eval_condition(rest, dir),
                CondKind::Ifdef => self.ifdef_value(rest, dir, false),
                CondKind::Ifndef => self.ifdef_value(rest, dir, true),
            }
        };
        self.conds.push(Cond {
            at: dir.span(),
            directive,
            skipping: outer || !value,
            outer,
            taken: outer || value,
            else_at: None,
        });
    }

    fn ifdef_value(&mut self, rest: &[Tok], dir: &Tok, negate: bool) -> bool {
        let directive = self.spell(dir);
        let Some(t) = rest.first() else {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                format!("no macro name given in `#{directive}` directive"),
            );
            self.report_tok(d, dir, Some("a macro name must follow".into()));
            return false;
        };
        if t.kind != Kind::Ident {
            let d = Diagnostic::new(codes::INVALID_DIRECTIVE, "macro names must be identifiers");
            self.report_tok(d, t, Some("not an identifier".into()));
            return false;
        }
        self.extra_tokens(&rest[1..], &directive);
        let defined = self
            .macros
            .is_defined(lex::spelling(&self.texts, t).as_bytes());
        defined != negate
    }

    fn unmatched(&mut self, dir: &Tok) {
        let name = self.spell(dir);
        let d = Diagnostic::new(codes::UNMATCHED_CONDITIONAL, format!("`#{name}` without `#if`"))
            .with_help("every `#else`, `#elif` and `#endif` needs an `#if`, `#ifdef` or `#ifndef` before it in the same file");
        self.report_tok(d, dir, Some("no open `#if` here".into()));
    }

    /// `#elif` (`ifdef` = `None`), `#elifdef` (`Some(false)`), `#elifndef`.
    fn do_elif(&mut self, ifdef: Option<bool>, rest: &[Tok], dir: &Tok) {
        let Some(c) = self.own_cond() else {
            if !self.skipping() {
                self.unmatched(dir);
            }
            return;
        };
        let (outer, taken, else_at) = (c.outer, c.taken, c.else_at);
        if let Some(e) = else_at {
            if !outer {
                let name = self.spell(dir);
                let d =
                    Diagnostic::new(codes::INVALID_DIRECTIVE, format!("`#{name}` after `#else`"))
                        .with_note("the `#else` is here", Some(e));
                self.report_tok(d, dir, None);
            }
        }
        if outer || taken {
            if let Some(c) = self.own_cond() {
                c.skipping = true;
            }
            return;
        }
        let value = match ifdef {
            None => self.eval_condition(rest, dir),
            Some(negate) => self.ifdef_value(rest, dir, negate),
        };
        if let Some(c) = self.own_cond() {
            c.skipping = !value;
            c.taken = value;
        }
    }

    fn do_else(&mut self, rest: &[Tok], dir: &Tok) {
        let Some(c) = self.own_cond() else {
            if !self.skipping() {
                self.unmatched(dir);
            }
            return;
        };
        let previous_else = c.else_at;
        c.else_at = Some(dir.span());
        c.skipping = c.outer || c.taken;
        c.taken = true;
        let outer = c.outer;
        if outer {
            return;
        }
        if let Some(e) = previous_else {
            let d = Diagnostic::new(codes::INVALID_DIRECTIVE, "`#else` after `#else`")
                .with_note("the first `#else` is here", Some(e));
            self.report_tok(d, dir, None);
        }
        self.extra_tokens(rest, "else");
    }

    fn do_endif(&mut self, rest: &[Tok], dir: &Tok) {
        if self.own_cond().is_none() {
            if !self.skipping() {
                self.unmatched(dir);
            }
            return;
        }
        if let Some(c) = self.conds.pop() {
            if !c.outer {
                self.extra_tokens(rest, "endif");
            }
        }
    }

    // ---- macros

    fn do_define(&mut self, rest: &[Tok], dir: &Tok) {
        match self.parse_define(rest, dir) {
            Ok((m, name_tok)) => self.install(m, &name_tok),
            Err(e) => {
                let (d, at) = *e;
                self.report_tok(d, &at, None);
            }
        }
    }

    /// Parses `NAME[(params)] body`.
    fn parse_define(
        &mut self,
        toks: &[Tok],
        dir: &Tok,
    ) -> Result<(Macro, Tok), Box<(Diagnostic, Tok)>> {
        let fail =
            |msg: String, at: &Tok| Box::new((Diagnostic::new(codes::INVALID_DIRECTIVE, msg), *at));
        let Some(name_tok) = toks.first() else {
            return Err(fail(
                "no macro name given in `#define` directive".into(),
                dir,
            ));
        };
        if name_tok.kind != Kind::Ident {
            return Err(fail("macro names must be identifiers".into(), name_tok));
        }
        let name = self.spell(name_tok);
        if name == "defined" {
            return Err(fail(
                "`defined` cannot be used as a macro name".into(),
                name_tok,
            ));
        }
        let mut idx = 1;
        let mut kind = MacroKind::Object;
        if toks
            .get(1)
            .is_some_and(|t| !t.prev_white() && self.spell(t) == "(")
        {
            let (params, variadic, next) = self
                .parse_params(toks, 2)
                .map_err(|(msg, at)| fail(msg, &at))?;
            idx = next;
            kind = MacroKind::Function { params, variadic };
        }
        let params: &[Rc<str>] = match &kind {
            MacroKind::Function { params, .. } => params,
            _ => &[],
        };
        let function = matches!(kind, MacroKind::Function { .. });
        let raw = toks.get(idx..).unwrap_or(&[]);
        let param = |x: &Tok, s: &str| -> Option<u16> {
            if x.kind != Kind::Ident {
                return None;
            }
            params.iter().position(|p| &**p == s).map(|p| p as u16)
        };
        let mut body: Vec<Tok> = Vec::with_capacity(raw.len());
        let mut j = 0;
        while let Some(t) = raw.get(j) {
            let s = lex::spelling(&self.texts, t);
            if function && t.kind == Kind::Punct && s == "#" {
                let next = raw.get(j + 1);
                let Some((n, p)) =
                    next.and_then(|n| Some((n, param(n, lex::spelling(&self.texts, n))?)))
                else {
                    return Err(fail("`#` is not followed by a macro parameter".into(), t));
                };
                let mut st = *t;
                st.kind = Kind::Stringify(p);
                if n.file == t.file && n.end >= t.start {
                    st.end = n.end;
                }
                body.push(st);
                j += 2;
                continue;
            }
            if t.kind == Kind::Punct && s == "##" {
                let last = body.last_mut().filter(|_| j + 1 < raw.len());
                let Some(last) = last else {
                    return Err(fail(
                        "`##` cannot appear at either end of a macro expansion".into(),
                        t,
                    ));
                };
                last.flags |= PASTE_LEFT;
                j += 1;
                continue;
            }
            let mut bt = *t;
            if let Some(p) = param(t, s) {
                bt.kind = Kind::Param(p);
            }
            body.push(bt);
            j += 1;
        }
        if let Some(first) = body.first_mut() {
            first.flags &= !PREV_WHITE;
        }
        let has_paste = body.iter().any(|t| t.flags & PASTE_LEFT != 0);
        let body_is_text = !function && !has_paste && self.body_is_text(&body);
        let definition = if self.defining_cmdline {
            None
        } else {
            Some(name_tok.span())
        };
        let m = Macro {
            name: name.into(),
            kind,
            body: body.into(),
            has_paste,
            definition,
            disabled: false,
            body_is_text,
            inert_at: 0,
        };
        Ok((m, *name_tok))
    }

    /// Parses a parameter list from `toks[idx]` (just after the `(`):
    /// the names, whether the last is variadic, and the index after `)`.
    #[allow(clippy::type_complexity)]
    fn parse_params(
        &self,
        toks: &[Tok],
        mut idx: usize,
    ) -> Result<(Vec<Rc<str>>, bool, usize), (String, Tok)> {
        let mut params: Vec<Rc<str>> = Vec::new();
        let mut variadic = false;
        loop {
            let Some(t) = toks.get(idx) else {
                let last = toks
                    .last()
                    .cloned()
                    .unwrap_or_else(|| Tok::new(Kind::Other, FileId(0), 0, 0));
                return Err(("missing `)` in macro parameter list".into(), last));
            };
            let s = self.spell(t);
            idx += 1;
            match (t.kind, s.as_str()) {
                (Kind::Punct, ")") if params.is_empty() => return Ok((params, variadic, idx)),
                (Kind::Punct, "...") => {
                    params.push("__VA_ARGS__".into());
                    variadic = true;
                }
                (Kind::Ident, p) => {
                    if p == "__VA_ARGS__" {
                        let msg =
                            "`__VA_ARGS__` can only appear in the expansion of a variadic macro";
                        return Err((msg.into(), *t));
                    }
                    if params.iter().any(|q| &**q == p) {
                        return Err((format!("duplicate macro parameter `{p}`"), *t));
                    }
                    params.push(p.into());
                    if toks.get(idx).is_some_and(|n| self.spell(n) == "...") {
                        variadic = true;
                        idx += 1;
                    }
                }
                _ => return Err((format!("expected a parameter name, found `{s}`"), *t)),
            }
            let Some(sep) = toks.get(idx) else {
                return Err(("missing `)` in macro parameter list".into(), *t));
            };
            idx += 1;
            match self.spell(sep).as_str() {
                ")" => return Ok((params, variadic, idx)),
                "," if !variadic => {}
                other => {
                    let msg =
                        format!("expected `,` or `)` in macro parameter list, found `{other}`");
                    return Err((msg, *sep));
                }
            }
        }
    }

    /// Whether a body prints as its own file text: exact tokens of one
    /// file, each separated from the previous by nothing or one space
    /// (where it had white space).
    fn body_is_text(&self, body: &[Tok]) -> bool {
        let Some(first) = body.first() else {
            return false;
        };
        let Some(text) = self.texts.file(first.file) else {
            return false;
        };
        let b = text.as_bytes();
        let mut end = first.start;
        for (k, t) in body.iter().enumerate() {
            let gap = if k == 0 || !t.prev_white() { 0 } else { 1 };
            let ok = t.exact()
                && t.file == first.file
                && !matches!(t.kind, Kind::Param(_) | Kind::Stringify(_))
                && t.start == end + gap
                && (gap == 0 || b.get(end as usize) == Some(&b' '));
            if !ok {
                return false;
            }
            end = t.end;
        }
        true
    }

    /// Defines `m`, warning when it replaces a different definition.
    fn install(&mut self, m: Macro, name_tok: &Tok) {
        if let Some(old) = self.macros.by_name(m.name.as_bytes()) {
            let texts = &self.texts;
            if !same_definition(old, &m, |t| lex::spelling(texts, t).to_owned()) {
                let (note, at) = match (old.definition, &old.kind) {
                    (_, MacroKind::Builtin(_)) => ("this is a builtin macro".to_string(), None),
                    (Some(def), _) => ("previous definition here".to_string(), Some(def)),
                    (None, _) => ("previously defined on the command line".to_string(), None),
                };
                let d = Diagnostic::new(codes::MACRO_REDEFINED, format!("macro `{}` redefined", m.name))
                    .with_help("the new definition is used from here on; `#undef` it first to make that explicit")
                    .with_note(note, at);
                self.report_tok(d, name_tok, Some("redefined here".into()));
            }
        }
        self.macros.define(m);
    }

    fn do_undef(&mut self, rest: &[Tok], dir: &Tok) {
        let Some(t) = rest.first() else {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                "no macro name given in `#undef` directive",
            );
            return self.report_tok(d, dir, None);
        };
        if t.kind != Kind::Ident {
            let d = Diagnostic::new(codes::INVALID_DIRECTIVE, "macro names must be identifiers");
            return self.report_tok(d, t, None);
        }
        let name = self.spell(t);
        if name == "defined" {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                "`defined` cannot be used as a macro name",
            );
            return self.report_tok(d, t, None);
        }
        self.macros.undefine(name.as_bytes());
        self.extra_tokens(&rest[1..], "undef");
    }

    // ---- #line, #error, #warning

    fn do_line(&mut self, rest: &[Tok], dir: &Tok, marker: bool) {
        let toks: Vec<Tok> = if rest.first().is_some_and(|t| t.kind == Kind::Number) {
            rest.to_vec()
        } else {
            self.expand_line(rest.to_vec(), false).0
        };
        let what = if marker { "line marker" } else { "`#line`" };
        let Some(num) = toks.first() else {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                format!("{what} without a line number"),
            );
            return self.report_tok(d, dir, None);
        };
        let digits = self.spell(num);
        let is_digits = num.kind == Kind::Number && digits.bytes().all(|c| c.is_ascii_digit());
        let line = if is_digits {
            digits.parse::<u32>().ok().filter(|&n| n <= MAX_LINE_NUMBER)
        } else {
            None
        };
        if line.is_none() && is_digits {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                format!("line number {digits} out of range in {what}; the marker is ignored"),
            )
            .with_help(format!(
                "a line marker may claim lines 0 to {MAX_LINE_NUMBER}"
            ));
            return self.report_tok(d, num, None);
        }
        let Some(line) = line else {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                format!("`{digits}` after {what} is not a positive integer in range"),
            );
            return self.report_tok(d, num, None);
        };
        let mut name = None;
        if let Some(t) = toks.get(1) {
            if t.kind == Kind::Str {
                let s = self.spell(t);
                let inner = unescape(s.get(1..s.len().saturating_sub(1)).unwrap_or(""));
                name = Some(Arc::<str>::from(if inner.is_empty() {
                    "stdin"
                } else {
                    inner.as_str()
                }));
                if !marker {
                    self.extra_tokens(&toks[2..], "line");
                }
            } else {
                let d = Diagnostic::new(
                    codes::INVALID_DIRECTIVE,
                    format!("invalid file name `{}` in {what}", self.spell(t)),
                )
                .with_help("the file name must be a string literal: `#line 10 \"file.ray\"`");
                return self.report_tok(d, t, None);
            }
        }
        let Some(f) = self.frames.last() else {
            return;
        };
        let (file, end) = (f.file, f.pos);
        let next_line = self.physical_line(end);
        self.map.file_mut(file).line_directives.push(LineDirective {
            next_line,
            logical_line: line,
            name,
        });
    }

    fn do_message(&mut self, rest: &[Tok], dir: &Tok, warning: bool) {
        let mut msg = String::new();
        for t in rest {
            if !msg.is_empty() && t.prev_white() {
                msg.push(' ');
            }
            msg.push_str(lex::spelling(&self.texts, t));
        }
        let (code, word) = if warning {
            (codes::WARNING_DIRECTIVE, "warning")
        } else {
            (codes::ERROR_DIRECTIVE, "error")
        };
        let message = if msg.is_empty() {
            format!("#{word}")
        } else {
            format!("#{word} {msg}")
        };
        let d = Diagnostic::new(code, message);
        self.report_tok(d, dir, Some(format!("`#{word}` directive")));
    }

    // ---- #include

    /// The file name of an `#include` line: (name, angled, span).
    fn include_name(&mut self, rest: &[Tok]) -> Option<(String, bool, FileSpan)> {
        let first = rest.first()?;
        let direct = matches!(first.kind, Kind::Str) || self.spell(first) == "<";
        let (toks, span) = if direct {
            (rest.to_vec(), None)
        } else {
            let last = rest.last().unwrap_or(first);
            let span = FileSpan::new(first.file, first.start, last.end.max(first.start));
            (self.expand_line(rest.to_vec(), false).0, Some(span))
        };
        let head = toks.first()?;
        let s = self.spell(head);
        if head.kind == Kind::Str {
            let inner = s
                .get(1..s.len().saturating_sub(1))
                .unwrap_or("")
                .to_string();
            let extra: Vec<Tok> = toks.get(1..).unwrap_or(&[]).to_vec();
            self.extra_tokens(&extra, "include");
            return Some((inner, false, span.unwrap_or(head.span())));
        }
        if s != "<" {
            return None;
        }
        let mut name = String::new();
        for (k, t) in toks.iter().enumerate().skip(1) {
            let ts = lex::spelling(&self.texts, t);
            if ts == ">" {
                let end_span = FileSpan::new(
                    head.file,
                    head.start,
                    if t.file == head.file {
                        t.end.max(head.start)
                    } else {
                        head.end
                    },
                );
                let extra: Vec<Tok> = toks.get(k + 1..).unwrap_or(&[]).to_vec();
                self.extra_tokens(&extra, "include");
                return Some((name, true, span.unwrap_or(end_span)));
            }
            if k > 1 && t.prev_white() {
                name.push(' ');
            }
            name.push_str(ts);
        }
        None
    }

    fn do_include(&mut self, rest: &[Tok], dir: &Tok, once: bool) {
        if self.in_run {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                "`#include` inside the arguments of a macro call",
            )
            .with_help("finish the macro call before the `#include` line");
            return self.report_tok(d, dir, Some("ignored".into()));
        }
        let Some((name, angled, span)) = self.include_name(rest) else {
            let d = Diagnostic::new(
                codes::INVALID_DIRECTIVE,
                "`#include` expects \"FILENAME\" or <FILENAME>",
            );
            return self.report_tok(d, rest.first().unwrap_or(dir), None);
        };
        if name.is_empty() {
            let d = Diagnostic::new(codes::INVALID_DIRECTIVE, "empty file name in `#include`");
            return self.report_in(d.with_file_label(span, None), span.file);
        }
        if self.frames.len() >= MAX_INCLUDE_DEPTH {
            let d = Diagnostic::new(codes::INCLUDE_TOO_DEEP, format!("`#include` nested more than {MAX_INCLUDE_DEPTH} levels deep"))
                .with_file_label(span, Some(format!("including `{name}`")))
                .with_help("an include chain this long is almost certainly a file including itself through others");
            return self.report_in(d, span.file);
        }
        if self.includes >= MAX_INCLUDES {
            let d = Diagnostic::new(
                codes::INCLUDE_TOO_DEEP,
                format!("more than {MAX_INCLUDES} `#include`s in one scene; the rest are ignored"),
            )
            .with_file_label(span, None);
            return self.report_in(d, span.file);
        }
        let candidates = self.include_candidates(&name, angled);
        let mut found = None;
        for cand in &candidates {
            match self.load_include(cand) {
                Ok(Some(text)) => {
                    found = Some((cand.clone(), text));
                    break;
                }
                Ok(None) => {}
                Err(e) => {
                    let d = Diagnostic::new(
                        codes::IO_ERROR,
                        format!("cannot read `{}`: {e}", cand.display()),
                    )
                    .with_file_label(span, Some("included here".into()));
                    return self.report_in(d, span.file);
                }
            }
        }
        let Some((path, (text, problem))) = found else {
            let looked: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
            let help = if looked.is_empty() {
                "no include directories were given; `<…>` names are only searched in `-I` directories".to_string()
            } else {
                format!(
                    "looked for {}; add a directory to search with `-I DIR`",
                    looked.join(", ")
                )
            };
            let d = Diagnostic::new(
                codes::INCLUDE_NOT_FOUND,
                format!("cannot find include file `{name}`"),
            )
            .with_file_label(span, Some("included here".into()))
            .with_help(help);
            return self.report_in(d, span.file);
        };
        let key = normalize(&path);
        if self.once.contains(&key) {
            return;
        }
        if once {
            self.once.insert(key.clone());
        }
        if self.cyclic.contains(&key) {
            let d = Diagnostic::new(
                codes::INCLUDE_CYCLE,
                format!(
                    "`{}` includes itself (the cycle is reported above); this `#include` is skipped",
                    path.display()
                ),
            )
            .with_file_label(span, Some("skipped".into()))
            .with_help("protect the file with an include guard (`#ifndef NAME` / `#define NAME` / … / `#endif`) or remove the `#include`");
            return self.report_in(d, span.file);
        }
        let on_stack = self.frames.iter().filter(|f| f.key == key).count();
        if on_stack >= 2 {
            self.cyclic.insert(key.clone());
            let chain: Vec<String> = self
                .frames
                .iter()
                .skip_while(|f| f.key != key)
                .map(|f| self.map.file(f.file).name.to_string())
                .chain(std::iter::once(path.display().to_string()))
                .collect();
            let d = Diagnostic::new(codes::INCLUDE_CYCLE, format!("`{}` includes itself: {}", path.display(), chain.join(" → ")))
                .with_file_label(span, Some("this `#include` closes the cycle".into()))
                .with_help("protect the file with an include guard (`#ifndef NAME` / `#define NAME` / … / `#endif`) or remove the `#include`");
            return self.report_in(d, span.file);
        }
        let mut source = SourceFile::new(path.clone(), path.display().to_string().into(), text);
        source.included_from = Some(span);
        let id = self.add_file(source);
        if let Some(p) = problem {
            let d = decode_diagnostic(p, id);
            self.report_in(d, id);
        }
        self.includes += 1;
        self.push_frame(id, path);
    }

    /// Where `#include` looks, in order.
    fn include_candidates(&self, name: &str, angled: bool) -> Vec<PathBuf> {
        let written = Path::new(name);
        if written.is_absolute() {
            return vec![written.to_path_buf()];
        }
        let mut out = Vec::new();
        if !angled {
            let dir = self
                .frames
                .last()
                .and_then(|f| f.path.parent().map(Path::to_path_buf));
            out.push(match dir {
                Some(d) if !d.as_os_str().is_empty() => d.join(written),
                _ => written.to_path_buf(),
            });
        }
        for d in &self.options.include_dirs {
            out.push(d.join(written));
        }
        out
    }

    /// Loads a file for `#include` (once per path: the text is shared).
    /// `Ok(None)` when it does not exist. The decoding problem is returned
    /// the first time only.
    #[allow(clippy::type_complexity)]
    fn load_include(
        &mut self,
        path: &Path,
    ) -> std::io::Result<Option<(SharedText, Option<super::decode::DecodeProblem>)>> {
        let key = normalize(path);
        if let Some((text, _)) = self.cache.get(&key) {
            return Ok(Some((text.clone(), None)));
        }
        match self.loader.load(path) {
            Ok(bytes) => {
                let d = decode(bytes);
                self.cache.insert(key, (d.text.clone(), d.problem));
                Ok(Some((d.text, d.problem)))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        }
    }
}

/// Undoes `\\` and `\"` in a `#line` file name.
fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            if let Some(n) = chars.next() {
                out.push(n);
            }
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spelled(text: &str) -> Vec<String> {
        let mut texts = Texts::new(vec![text.into()]);
        let line = read_line(&mut texts, FileId(0), text, 1);
        line.toks
            .iter()
            .map(|t| lex::spelling(&texts, t).to_string())
            .collect()
    }

    #[test]
    fn lines_with_continuations_and_comments() {
        assert_eq!(
            spelled("#define X 1 /* c */ 2\nnext"),
            ["define", "X", "1", "2"]
        );
        assert_eq!(
            spelled("#define X a\\\nb c\\\n d\nnext"),
            ["define", "X", "ab", "c", "d"]
        );
        assert_eq!(
            spelled("#define X 1 /* multi\nline */ 2\nnext"),
            ["define", "X", "1", "2"]
        );
        assert_eq!(
            spelled("#define U \"http://x\" // c\n"),
            ["define", "U", "\"http://x\""]
        );
        let l = read_line(&mut Texts::default(), FileId(0), "#if 1 /* open\n", 1);
        assert_eq!(l.unterminated, Some(6));
        let l = read_line(&mut Texts::default(), FileId(0), "#x\\\ny\nz", 1);
        assert_eq!(l.end, 6);
        assert_eq!(l.toks.len(), 1);
        assert!(!l.toks[0].exact());
    }
}
