//! Macro expansion: the C algorithm, organized like GCC's.
//!
//! Expansion results are pushed as *contexts* on a stack and rescanned from
//! there; a macro is disabled while its context is on the stack, and a name
//! read while its macro is disabled is marked `NO_EXPAND` for good (the
//! "painted blue" rule), so self-reference terminates. Arguments are
//! collected raw (across contexts and, for a call in running text, from the
//! file), pre-expanded in a barrier context when a parameter is used
//! outside `#`/`##`, and substituted; `##` is applied on the substituted
//! list. Padding tokens mark the boundaries that decide the output spacing.
//!
//! Every produced token remembers the [`ExpansionId`] of the invocation
//! that produced it; an argument token keeps the expansion it got while
//! the argument was pre-expanded.

use std::sync::Arc;

use super::lex::{
    self, lex_one, Kind, Texts, Tok, NO_EXPAND, PASTE_LEFT, PREV_WHITE, REJECTED, SRC_NULL,
};
use super::macros::{Builtin, MacroKind};
use super::scan::{skip_space, Event, Stop};
use super::state::{Context, Pp, Source};
use crate::diagnostic::{codes, Diagnostic};
use crate::limits::{MAX_ARG_DEPTH, MAX_RUN_WORK, MAX_UNIT_WORK, UNIT_WORK_PER_BYTE};
use crate::span::{Expansion, ExpansionId, FileSpan};

/// What one macro call's record (its `Expansion`, the segments that
/// point to it) counts against [`MAX_UNIT_WORK`]: a file of nested
/// object-like macros made 16 million records, 1.4 GB, from 35 KB.
const STEPS_PER_EXPANSION: usize = 8;

/// A macro's kind as [`Pp::enter_macro`] needs it.
#[derive(Clone, Copy)]
enum Shape {
    Builtin(Builtin),
    Object,
    /// Number of parameters, variadic.
    Function(usize, bool),
}

/// The outcome of trying to expand a macro name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Entered {
    /// The expansion was pushed.
    Yes,
    /// Not an invocation (a function-like name without `(`).
    No,
    /// An invocation with errors (reported); its arguments were consumed
    /// and the name stays as it is.
    Dropped,
}

fn is_punct(texts: &Texts, t: &Tok, s: &str) -> bool {
    t.kind == Kind::Punct && lex::spelling(texts, t) == s
}

impl Pp<'_> {
    /// Counts work against the run's budget and the unit's; false once
    /// either is exhausted. The unit's counts the runs stopped at a limit
    /// too (their output is dropped, their time is not given back): past
    /// it, macros are no longer expanded, so the preprocessor's time stays
    /// bounded by the unit's size whatever its macros do.
    pub(super) fn charge(&mut self, n: usize) -> bool {
        self.run.work += n;
        self.unit_work += n;
        if self.run.aborted {
            return false;
        }
        if self.run.work > MAX_RUN_WORK {
            self.abort_run(format!(
                "the expansion takes more than {} million token steps",
                MAX_RUN_WORK >> 20
            ));
        } else if self.unit_work > self.work_budget() && !self.expansion_off {
            self.expansion_off = true;
            let why = self.unit_work_exhausted();
            self.abort_run(why);
        }
        !self.run.aborted
    }

    /// Counts work against the unit's budget alone: what no run accounts
    /// for (the record of every expansion, which the inert bodies printed
    /// without a run make too). Past the budget, macros are no longer
    /// expanded.
    fn charge_unit(&mut self, n: usize, at: &Tok) {
        self.unit_work += n;
        if self.unit_work > self.work_budget() && !self.expansion_off {
            self.expansion_off = true;
            if self.in_run {
                // Inside a run: it stops, and its output is dropped, as at
                // the run's own limits.
                let why = self.unit_work_exhausted();
                self.abort_run(why);
                return;
            }
            let d = Diagnostic::new(codes::MACRO_EXPANSION_LIMIT, self.unit_work_exhausted());
            self.report_tok(d, at, Some("the limit was reached here".into()));
        }
    }

    /// The message of the unit's work budget, once spent.
    fn unit_work_exhausted(&self) -> String {
        format!(
            "the file's macro expansions take more than {} token steps ({} plus {} per byte of its {} bytes); later macros are not expanded",
            self.work_budget(),
            MAX_UNIT_WORK,
            UNIT_WORK_PER_BYTE,
            self.source_bytes
        )
    }

    /// Stops the current run with RS073.
    pub(super) fn abort_run(&mut self, why: String) {
        if self.run.aborted {
            return;
        }
        self.run.aborted = true;
        let d = Diagnostic::new(
            codes::MACRO_EXPANSION_LIMIT,
            format!("macro expansion stopped: {why}"),
        )
        .with_help("a macro that expands to several copies of another grows exponentially; the expansion was dropped");
        match self.run.origin {
            Some(t) => self.report_tok(d, &t, Some("in this macro call".into())),
            None => self.report(d),
        }
    }

    pub(super) fn pop_contexts_to(&mut self, len: usize) {
        while self.ctx.len() > len {
            if let Some(c) = self.ctx.pop() {
                if let Some(m) = c.macro_index {
                    self.macros.set_disabled(m, false);
                }
            }
        }
    }

    fn push_context(&mut self, c: Context) {
        if let Some(m) = c.macro_index {
            self.macros.set_disabled(m, true);
        }
        self.ctx.push(c);
    }

    /// The next token without macro expansion. Finished contexts are popped
    /// (re-enabling their macro) and leave a padding token. With
    /// `allow_file`, a top-level run reads on from the file when the stack
    /// is empty.
    fn read_raw(&mut self, allow_file: bool) -> Option<Tok> {
        if self.run.aborted {
            return None;
        }
        let Some(c) = self.ctx.last_mut() else {
            return if allow_file && self.run.reads_file {
                self.file_token()
            } else {
                None
            };
        };
        if let Some(t) = c.take() {
            return Some(t);
        }
        if c.barrier {
            return None;
        }
        let len = self.ctx.len();
        self.pop_contexts_to(len - 1);
        Some(Tok::padding(None, self.main))
    }

    /// The next fully macro-expanded token of the current run; `None` at the
    /// end of the run (or of the barrier context).
    pub(super) fn expand_next(&mut self) -> Option<Tok> {
        let mut t = self.read_raw(false)?;
        if t.kind != Kind::Ident || t.flags & NO_EXPAND != 0 || self.expansion_off {
            return Some(t);
        }
        let name = lex::spelling(&self.texts, &t);
        if self.run.in_if && name == "defined" {
            return Some(self.defined_operator(t));
        }
        let Some(m) = self.macros.lookup(name.as_bytes()) else {
            return Some(t);
        };
        if self.macros.get(m).is_some_and(|x| x.disabled) {
            t.flags |= NO_EXPAND;
            return Some(t);
        }
        match self.enter_macro(m, &t) {
            // The expansion is rescanned from the next read on; the padding
            // stands for the name's white space.
            Entered::Yes => Some(Tok::padding(Some(&t), t.file)),
            Entered::No => Some(t),
            Entered::Dropped => {
                t.flags |= REJECTED;
                Some(t)
            }
        }
    }

    /// Expands macro `m` named by `name`: collects its arguments and pushes
    /// the substituted body.
    pub(super) fn enter_macro(&mut self, m: usize, name: &Tok) -> Entered {
        let Some(mac) = self.macros.get(m) else {
            return Entered::No;
        };
        let (body, has_paste) = (mac.body.clone(), mac.has_paste);
        // What the kind says, without cloning the parameter names.
        let kind = match &mac.kind {
            MacroKind::Builtin(b) => Shape::Builtin(*b),
            MacroKind::Object => Shape::Object,
            MacroKind::Function { params, variadic } => Shape::Function(params.len(), *variadic),
        };
        match kind {
            Shape::Builtin(b) => {
                let tok = self.builtin(b, name);
                self.push_context(Context::owned(vec![tok], None, false));
                Entered::Yes
            }
            Shape::Object => {
                let id = self.new_expansion(m, name, None);
                if !self.charge(body.len()) {
                    return Entered::Dropped;
                }
                let source = if has_paste {
                    Source::Owned(self.substitute(m, &[], id))
                } else {
                    Source::Body {
                        toks: body,
                        expansion: id,
                    }
                };
                self.push_context(Context {
                    source,
                    pos: 0,
                    macro_index: Some(m),
                    barrier: false,
                });
                Entered::Yes
            }
            Shape::Function(nparams, variadic) => {
                if !self.peek_lparen() {
                    return Entered::No;
                }
                let Some((args, rparen)) = self.collect_args(name, nparams, variadic) else {
                    return Entered::Dropped;
                };
                let Some(args) = self.check_arg_count(m, name, args, nparams, variadic) else {
                    return Entered::Dropped;
                };
                let id = self.new_expansion(m, name, Some(&rparen));
                let toks = self.substitute(m, &args, id);
                if self.run.aborted || !self.charge(toks.len()) {
                    return Entered::Dropped;
                }
                self.push_context(Context::owned(toks, Some(m), false));
                Entered::Yes
            }
        }
    }

    pub(super) fn new_expansion(
        &mut self,
        m: usize,
        name: &Tok,
        rparen: Option<&Tok>,
    ) -> ExpansionId {
        let call_site = match rparen {
            Some(r)
                if r.file == name.file && r.expansion == name.expansion && r.end >= name.start =>
            {
                FileSpan::new(name.file, name.start, r.end)
            }
            _ => name.span(),
        };
        let (macro_name, definition) = match self.macros.get(m) {
            Some(mac) => (mac.name.clone(), mac.definition),
            None => (Arc::from(lex::spelling(&self.texts, name)), None),
        };
        self.charge_unit(STEPS_PER_EXPANSION, name);
        self.map.add_expansion(Expansion {
            macro_name,
            definition,
            call_site,
            parent: name.expansion,
        })
    }

    /// After a function-like macro's name: is the next token `(`? Consumes
    /// it if so. Padding and finished contexts are passed over; when there
    /// is no `(`, one padding standing for them is put back (GCC's
    /// `funlike_invocation_p`), so the spacing stays as if nothing was read.
    fn peek_lparen(&mut self) -> bool {
        let mut padding: Option<Tok> = None;
        let merge = |padding: &mut Option<Tok>, t: Tok| {
            let replace = match padding {
                None => true,
                Some(p) => {
                    p.flags & SRC_NULL != 0
                        || (p.flags & PREV_WHITE == 0 && t.flags & SRC_NULL != 0)
                }
            };
            if replace {
                *padding = Some(t);
            }
        };
        let found = loop {
            let Some(c) = self.ctx.last_mut() else {
                break self.run.reads_file && self.file_lparen();
            };
            match c.peek() {
                Some(t) if t.kind == Kind::Padding => {
                    let t = *t;
                    c.pos += 1;
                    merge(&mut padding, t);
                }
                Some(t) => {
                    let is = is_punct(&self.texts, t, "(");
                    if is {
                        c.pos += 1;
                    }
                    break is;
                }
                None if c.barrier => break false,
                None => {
                    let len = self.ctx.len();
                    self.pop_contexts_to(len - 1);
                    merge(&mut padding, Tok::padding(None, self.main));
                }
            }
        };
        if !found {
            if let Some(p) = padding {
                self.push_context(Context::owned(vec![p], None, false));
            }
        }
        found
    }

    /// Reads the arguments after `(` up to the matching `)`.
    fn collect_args(
        &mut self,
        name: &Tok,
        nparams: usize,
        variadic: bool,
    ) -> Option<(Vec<Vec<Tok>>, Tok)> {
        let mut args: Vec<Vec<Tok>> = vec![Vec::new()];
        let mut depth = 0u32;
        loop {
            let Some(t) = self.read_raw(true) else {
                if !self.run.aborted {
                    let shown = lex::spelling(&self.texts, name).to_owned();
                    let d = Diagnostic::new(
                        codes::MACRO_ARGUMENTS,
                        format!("unterminated argument list invoking macro `{shown}`"),
                    )
                    .with_help("close the argument list with `)`; arguments cannot continue past the end of a file");
                    self.report_tok(d, name, Some("this call has no closing `)`".into()));
                }
                return None;
            };
            if !self.charge(1) {
                return None;
            }
            if t.kind == Kind::Punct {
                match lex::spelling(&self.texts, &t) {
                    "(" => depth += 1,
                    ")" if depth == 0 => return Some((args, t)),
                    ")" => depth -= 1,
                    "," if depth == 0 && !(variadic && args.len() >= nparams) => {
                        args.push(Vec::new());
                        continue;
                    }
                    _ => {}
                }
            }
            if let Some(a) = args.last_mut() {
                a.push(t);
            }
        }
    }

    fn check_arg_count(
        &mut self,
        m: usize,
        name: &Tok,
        mut args: Vec<Vec<Tok>>,
        nparams: usize,
        variadic: bool,
    ) -> Option<Vec<Vec<Tok>>> {
        let real = |a: &Vec<Tok>| a.iter().any(|t| t.kind != Kind::Padding);
        let given = args.len();
        if nparams == 0 && given == 1 && !args.first().is_some_and(real) {
            return Some(Vec::new());
        }
        if given == nparams {
            return Some(args);
        }
        if variadic && given + 1 == nparams {
            args.push(Vec::new());
            return Some(args);
        }
        let shown = lex::spelling(&self.texts, name).to_owned();
        let message = if given < nparams {
            format!("macro `{shown}` requires {nparams} arguments, but only {given} given")
        } else {
            format!("macro `{shown}` passed {given} arguments, but takes just {nparams}")
        };
        let mut d = Diagnostic::new(codes::MACRO_ARGUMENTS, message);
        if let Some(def) = self.macros.get(m).and_then(|x| x.definition) {
            d = d.with_note(format!("macro `{shown}` defined here"), Some(def));
        }
        self.report_tok(d, name, Some("in this call".into()));
        None
    }

    /// Fully expands one argument (in a barrier context: a function-like
    /// macro at its end cannot take arguments from beyond it).
    fn expand_arg(&mut self, arg: &[Tok]) -> Vec<Tok> {
        if !arg.iter().any(|t| t.kind == Kind::Ident) {
            return arg.to_vec();
        }
        self.run.depth += 1;
        if self.run.depth > MAX_ARG_DEPTH {
            self.abort_run(format!(
                "macro calls nested more than {MAX_ARG_DEPTH} deep in arguments"
            ));
            self.run.depth -= 1;
            return Vec::new();
        }
        let base = self.ctx.len();
        self.push_context(Context::owned(arg.to_vec(), None, true));
        let mut out = Vec::new();
        while let Some(t) = self.expand_next() {
            out.push(t);
            if !self.charge(1) {
                break;
            }
        }
        self.pop_contexts_to(base);
        self.run.depth -= 1;
        out
    }

    /// Builds the replacement of invocation `id` of macro `m`.
    fn substitute(&mut self, m: usize, args: &[Vec<Tok>], id: ExpansionId) -> Vec<Tok> {
        let Some(mac) = self.macros.get(m) else {
            return Vec::new();
        };
        let body = mac.body.clone();
        let has_paste = mac.has_paste;
        let (nparams, variadic) = match &mac.kind {
            MacroKind::Function { params, variadic } => (params.len(), *variadic),
            _ => (0, false),
        };
        let adopt = |t: &Tok| {
            let mut t = *t;
            // Tokens from the context the call came from become part of
            // this expansion; tokens a nested call produced while the
            // argument was pre-expanded keep their own expansion.
            if t.kind != Kind::Padding && t.expansion.map_or(true, |e| e.0 < id.0) {
                t.expansion = Some(id);
            }
            t
        };
        let mut expanded: Vec<Option<Vec<Tok>>> = vec![None; args.len()];
        let mut out: Vec<Tok> = Vec::with_capacity(body.len() + 8);
        let mut k = 0;
        while k < body.len() {
            if self.run.aborted {
                return Vec::new();
            }
            let bt = &body[k];
            let paste_before = k > 0 && body[k - 1].flags & PASTE_LEFT != 0;
            match bt.kind {
                Kind::Stringify(i) => {
                    // Padded like any argument (GCC folds `#` into the
                    // parameter token).
                    if k != 0 && !paste_before {
                        out.push(Tok::padding(Some(bt), bt.file));
                    }
                    let s = self.stringify(args.get(i as usize).map(Vec::as_slice), bt, id);
                    out.push(s);
                    if bt.flags & PASTE_LEFT == 0 {
                        out.push(Tok::padding(None, bt.file));
                    }
                }
                Kind::Param(i) => {
                    let i = i as usize;
                    let Some(arg) = args.get(i) else {
                        k += 1;
                        continue;
                    };
                    let paste_after = bt.flags & PASTE_LEFT != 0;
                    if k != 0 && !paste_before {
                        out.push(Tok::padding(Some(bt), bt.file));
                    }
                    if paste_before || paste_after {
                        if !self.charge(arg.len()) {
                            return Vec::new();
                        }
                        let start = out.len();
                        out.extend(arg.iter().filter(|t| t.kind != Kind::Padding).map(adopt));
                        if out.len() == start {
                            out.push(Tok::new(
                                Kind::Placemarker,
                                bt.file,
                                bt.start as usize,
                                bt.end as usize,
                            ));
                        }
                        if paste_after {
                            if let Some(last) = out.last_mut() {
                                last.flags |= PASTE_LEFT;
                            }
                        }
                    } else {
                        if expanded.get(i).is_some_and(Option::is_none) {
                            let e = self.expand_arg(arg);
                            if let Some(slot) = expanded.get_mut(i) {
                                *slot = Some(e);
                            }
                        }
                        let copied = expanded.get(i).and_then(Option::as_ref).map_or(0, Vec::len);
                        if !self.charge(copied) {
                            return Vec::new();
                        }
                        if let Some(Some(e)) = expanded.get(i) {
                            out.extend(e.iter().map(adopt));
                        }
                    }
                    if !paste_after {
                        out.push(Tok::padding(None, bt.file));
                    }
                }
                _ => {
                    // GNU `, ## __VA_ARGS__`: the comma goes when the
                    // variable arguments are empty.
                    let va_next = matches!(body.get(k + 1).map(|t| t.kind), Some(Kind::Param(p)) if p as usize + 1 == nparams);
                    if variadic
                        && va_next
                        && bt.flags & PASTE_LEFT != 0
                        && is_punct(&self.texts, bt, ",")
                    {
                        let va_empty = args
                            .get(nparams.saturating_sub(1))
                            .map_or(true, |a| a.iter().all(|t| t.kind == Kind::Padding));
                        if !va_empty {
                            let mut comma = adopt(bt);
                            comma.flags &= !PASTE_LEFT;
                            out.push(comma);
                        }
                    } else {
                        out.push(adopt(bt));
                    }
                }
            }
            k += 1;
        }
        if has_paste || out.iter().any(|t| t.flags & PASTE_LEFT != 0) {
            out = self.paste_all(out, id);
        }
        out.retain(|t| t.kind != Kind::Placemarker);
        out
    }

    /// `#param`: the argument's spelling as a string literal.
    fn stringify(&mut self, arg: Option<&[Tok]>, bt: &Tok, id: ExpansionId) -> Tok {
        let arg = arg.unwrap_or(&[]);
        let mut s = String::from("\"");
        // GCC's rule: one space where the token (or the macro boundary
        // before it) had white space, none at the ends.
        let mut source_white: Option<bool> = None;
        let mut first = true;
        for t in arg {
            if t.kind == Kind::Padding {
                let null = t.flags & SRC_NULL != 0;
                if source_white.is_none() || (source_white == Some(false) && null) {
                    source_white = if null { None } else { Some(t.prev_white()) };
                }
                continue;
            }
            if !first && source_white.unwrap_or(t.prev_white()) {
                s.push(' ');
            }
            first = false;
            source_white = None;
            let text = lex::spelling(&self.texts, t);
            let escape = matches!(t.kind, Kind::Str | Kind::Char)
                || (t.kind == Kind::Other && text.starts_with(['"', '\'']));
            if escape {
                for c in text.chars() {
                    if c == '"' || c == '\\' {
                        s.push('\\');
                    }
                    s.push(c);
                }
            } else {
                s.push_str(text);
            }
        }
        s.push('"');
        let real: Vec<&Tok> = arg.iter().filter(|t| t.kind != Kind::Padding).collect();
        let (file, start, end) = match (real.first(), real.last()) {
            (Some(a), Some(z)) if a.file == z.file && z.end >= a.start => (a.file, a.start, z.end),
            _ => (bt.file, bt.start, bt.end),
        };
        Tok {
            kind: Kind::Str,
            flags: bt.flags & (PREV_WHITE | PASTE_LEFT),
            file,
            start,
            end,
            text: self.texts.make(s),
            expansion: Some(id),
        }
    }

    /// Applies every `##` of a substituted list.
    fn paste_all(&mut self, toks: Vec<Tok>, id: ExpansionId) -> Vec<Tok> {
        let mut out = Vec::with_capacity(toks.len() + 4);
        let mut it = toks.into_iter();
        let mut pending: Option<Tok> = None;
        while let Some(mut cur) = pending.take().or_else(|| it.next()) {
            // The first operand of the first real paste (placemarkers just
            // vanish, as GCC drops a `##` next to an empty argument).
            let mut first: Option<Tok> = None;
            while cur.flags & PASTE_LEFT != 0 {
                let rhs = it.by_ref().find(|t| t.kind != Kind::Padding);
                let Some(rhs) = rhs else {
                    cur.flags &= !PASTE_LEFT;
                    break;
                };
                let real = cur.kind != Kind::Placemarker && rhs.kind != Kind::Placemarker;
                if real && first.is_none() {
                    first = Some(cur);
                }
                match self.paste(&cur, &rhs, id) {
                    Some(t) => cur = t,
                    None => {
                        cur.flags &= !PASTE_LEFT;
                        pending = Some(rhs);
                        break;
                    }
                }
            }
            match first {
                // GCC gives the result of a paste its own context: a padding
                // for the first operand before it, a boundary after it.
                Some(f) => {
                    out.push(Tok::padding(Some(&f), f.file));
                    out.push(cur);
                    out.push(Tok::padding(None, self.main));
                }
                None => out.push(cur),
            }
        }
        out
    }

    /// `lhs ## rhs`; `None` (reported) when the result is not one token.
    fn paste(&mut self, lhs: &Tok, rhs: &Tok, id: ExpansionId) -> Option<Tok> {
        if lhs.kind == Kind::Placemarker {
            let mut r = *rhs;
            r.flags = (r.flags & !PREV_WHITE) | (lhs.flags & PREV_WHITE);
            return Some(r);
        }
        if rhs.kind == Kind::Placemarker {
            let mut l = *lhs;
            l.flags = (l.flags & !PASTE_LEFT) | (rhs.flags & PASTE_LEFT);
            return Some(l);
        }
        let a = lex::spelling(&self.texts, lhs);
        let b = lex::spelling(&self.texts, rhs);
        let joined = format!("{a}{b}");
        let bytes = joined.as_bytes();
        let (kind, end) = lex_one(bytes, 0);
        if end != bytes.len() || bytes.starts_with(b"//") || bytes.starts_with(b"/*") {
            let d = Diagnostic::new(
                codes::MACRO_ARGUMENTS,
                format!("pasting `{a}` and `{b}` does not give a valid preprocessing token"),
            )
            .with_help("`##` must join two tokens into one C token; the two are kept apart");
            self.report_tok(d, lhs, Some("in this expansion".into()));
            return None;
        }
        let end = if rhs.file == lhs.file && rhs.end >= lhs.start {
            rhs.end
        } else {
            lhs.end
        };
        Some(Tok {
            kind,
            flags: (lhs.flags & PREV_WHITE) | (rhs.flags & PASTE_LEFT),
            file: lhs.file,
            start: lhs.start,
            end,
            text: self.texts.make(joined),
            expansion: Some(id),
        })
    }

    /// `defined X` or `defined ( X )` inside `#if`.
    fn defined_operator(&mut self, op: Tok) -> Tok {
        let first = self.read_nonpadding();
        let (ident, ok) = match first {
            Some(t) if is_punct(&self.texts, &t, "(") => {
                let id = self.read_nonpadding();
                let close = self.read_nonpadding();
                let ok = id.as_ref().is_some_and(|t| t.kind == Kind::Ident)
                    && close
                        .as_ref()
                        .is_some_and(|c| is_punct(&self.texts, c, ")"));
                (id, ok)
            }
            Some(t) if t.kind == Kind::Ident => (Some(t), true),
            other => (other, false),
        };
        let value = match (&ident, ok) {
            (Some(t), true) => self
                .macros
                .is_defined(lex::spelling(&self.texts, t).as_bytes()),
            _ => {
                self.run.if_error = true;
                let d = Diagnostic::new(
                    codes::INVALID_CONDITION,
                    "operator `defined` requires an identifier",
                )
                .with_help("write `defined NAME` or `defined(NAME)`");
                self.report_tok(d, &op, Some("here".into()));
                false
            }
        };
        Tok {
            kind: Kind::Number,
            flags: op.flags & PREV_WHITE,
            text: self.texts.make(if value { "1" } else { "0" }),
            ..op
        }
    }

    fn read_nonpadding(&mut self) -> Option<Tok> {
        loop {
            match self.read_raw(false) {
                Some(t) if t.kind == Kind::Padding => continue,
                other => return other,
            }
        }
    }

    /// The value of a builtin macro, as a token.
    fn builtin(&mut self, b: Builtin, name: &Tok) -> Tok {
        let macro_name = match b {
            Builtin::File => "__FILE__",
            Builtin::Line => "__LINE__",
            Builtin::Counter => "__COUNTER__",
            Builtin::IncludeLevel => "__INCLUDE_LEVEL__",
            Builtin::BaseFile => "__BASE_FILE__",
        };
        let id = self.map.add_expansion(Expansion {
            macro_name: macro_name.into(),
            definition: None,
            call_site: name.span(),
            parent: name.expansion,
        });
        let pos = match self.directive_pos {
            Some(p) => p,
            None => self.frames.last().map_or(0, |f| f.pos.saturating_sub(1)),
        };
        let (kind, text) = match b {
            Builtin::File | Builtin::Line => {
                let physical = self.physical_line(pos);
                let Some(file) = self.frames.last().map(|f| f.file) else {
                    return Tok::new(Kind::Number, name.file, 0, 0);
                };
                let (logical_name, line) = {
                    let (n, l) = self.map.file(file).logical_line(physical);
                    (n.clone(), l)
                };
                if b == Builtin::Line {
                    (Kind::Number, line.to_string())
                } else {
                    (Kind::Str, quote(&logical_name))
                }
            }
            Builtin::Counter => {
                self.counter += 1;
                (Kind::Number, (self.counter - 1).to_string())
            }
            Builtin::IncludeLevel => (
                Kind::Number,
                self.frames.len().saturating_sub(1).to_string(),
            ),
            Builtin::BaseFile => (Kind::Str, quote(&self.map.file(self.main).name)),
        };
        Tok {
            kind,
            flags: name.flags & PREV_WHITE,
            file: name.file,
            start: name.start,
            end: name.end,
            text: self.texts.make(text),
            expansion: Some(id),
        }
    }

    /// Macro-expands the tokens of a directive line (`#if`, `#include`,
    /// `#line`); returns them without padding, and whether `defined` was
    /// misused.
    pub(super) fn expand_line(&mut self, toks: Vec<Tok>, in_if: bool) -> (Vec<Tok>, bool) {
        let origin = toks.first().cloned();
        let saved = std::mem::take(&mut self.run);
        self.run.in_if = in_if;
        self.run.origin = origin;
        let base = self.ctx.len();
        self.push_context(Context::owned(toks, None, true));
        let mut out = Vec::new();
        // The line's own tokens are bounded by its length; expansions in it
        // are charged as they happen.
        while let Some(t) = self.expand_next() {
            if !matches!(t.kind, Kind::Padding | Kind::Placemarker) {
                out.push(t);
            }
        }
        self.pop_contexts_to(base);
        let error = self.run.if_error || self.run.aborted;
        self.run = saved;
        (out, error)
    }

    /// The next token of the innermost file for a macro's arguments.
    /// Directive lines met on the way are processed (as GCC does); `None`
    /// at the end of the file or an unterminated comment.
    fn file_token(&mut self) -> Option<Tok> {
        let mut white = false;
        loop {
            let f = self.frames.last_mut()?;
            let text = f.text.clone();
            let b = text.as_bytes();
            let sk = skip_space(b, f.pos, f.at_bol, f.line_start);
            f.pos = sk.pos;
            f.at_bol = sk.at_bol;
            f.line_start = sk.line_start;
            if let Some(e) = sk.comment_end {
                f.comment_end = e;
            }
            white |= sk.white;
            match sk.stop {
                Stop::Eof | Stop::Unterminated(_) => return None,
                Stop::Directive(hash) => {
                    self.directive(hash);
                    while self.skipping() {
                        match self.scan_skipped() {
                            Event::Directive(h) => self.directive(h),
                            _ => return None,
                        }
                    }
                    white = true;
                }
                Stop::Token => {
                    let (kind, end) = lex_one(b, sk.pos);
                    let mut t = Tok::new(kind, f.file, sk.pos, end);
                    if white {
                        t.flags |= PREV_WHITE;
                    }
                    f.pos = end;
                    f.at_bol = false;
                    return Some(t);
                }
            }
        }
    }

    /// Consumes a `(` that follows in the innermost file (not across a
    /// directive line).
    fn file_lparen(&mut self) -> bool {
        let Some(f) = self.frames.last_mut() else {
            return false;
        };
        let b = f.text.as_bytes();
        let sk = skip_space(b, f.pos, f.at_bol, f.line_start);
        if sk.stop == Stop::Token && b.get(sk.pos) == Some(&b'(') {
            f.pos = sk.pos + 1;
            f.at_bol = false;
            f.line_start = sk.line_start;
            if let Some(e) = sk.comment_end {
                f.comment_end = e;
            }
            true
        } else {
            false
        }
    }
}

/// A C string literal for `s` (`"` and `\` escaped).
fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        if c == '"' || c == '\\' {
            q.push('\\');
        }
        q.push(c);
    }
    q.push('"');
    q
}
