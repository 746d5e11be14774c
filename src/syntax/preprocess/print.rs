//! Writing macro expansions: the top-level invocation in running text and
//! the printer that spaces its tokens exactly as GCC's cpp does (padding
//! tokens, `avoid_paste`), mapping each token to its spelling.

use super::expand::Entered;
use super::lex::{
    self, avoid_paste, is_blank, lex_one, prev_in_text, splice_at, Kind, Prev, Texts, Tok,
    PREV_WHITE, REJECTED, SRC_NULL,
};
use super::macros::Macro;
use super::state::{LastEnd, Pp, Printer, Run};
use crate::diagnostic::{codes, Diagnostic};
use crate::limits::{
    EXPANDED_PER_BYTE, MAX_RUN_OUTPUT, MAX_TOTAL_EXPANDED, MAX_UNIT_TEXT as MAX_OUTPUT,
};
use crate::span::{ExpansionId, FileId, FileSpan, Segment};

impl Pp<'_> {
    /// Writes one space mapped (non-exactly) to `span`.
    fn emit_space(&mut self, span: FileSpan, expansion: Option<ExpansionId>) {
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
    pub(super) fn print(&mut self, p: &mut Printer, t: &Tok) {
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
        // `s` borrows `self.texts` while `self.map` and `self.out` are
        // written: separate fields, no copy of the spelling.
        let s = lex::spelling(&self.texts, t);
        let mut space = if p.avoid {
            let white = p.source.unwrap_or(t.prev_white());
            white
                || p.prev
                    .is_some_and(|prev| avoid_paste(prev, t.kind, s.as_bytes()))
        } else {
            t.prev_white()
        };
        if space && self.out.at_blank() {
            space = false;
        }
        let len = s.len() + usize::from(space);
        if self.out.len() + len > MAX_OUTPUT {
            self.room_for(len);
            return;
        }
        let file_len = t.end.saturating_sub(t.start);
        let exact = t.exact() && file_len as usize == s.len();
        if space {
            // A space that is the file's own blank between this token and
            // the previous one (macro body text) maps exactly, so the run
            // stays one segment; otherwise it maps to the token.
            let copied =
                exact && blank_continues(&self.map.segments, &self.texts, self.out.len(), t);
            self.map.push_segment(Segment {
                out_start: self.out.len() as u32,
                file: t.file,
                file_start: if copied { t.start - 1 } else { t.start },
                file_len: if copied { 1 } else { file_len },
                exact: copied,
                expansion: t.expansion,
            });
            self.out.push(' ');
        }
        let token_start = self.out.len();
        self.map.push_segment(Segment {
            out_start: self.out.len() as u32,
            file: t.file,
            file_start: t.start,
            file_len,
            exact,
            expansion: t.expansion,
        });
        self.out.push_str(s);
        p.prev = Some(Prev::new(t.kind, s.as_bytes()));
        p.avoid = false;
        p.source = None;
        if t.flags & REJECTED != 0 {
            self.reject_output(token_start);
        }
        self.run.out_bytes += len;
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
        let kept = self
            .map
            .rejected
            .partition_point(|r| (r.end as usize) <= mark);
        self.map.rejected.truncate(kept);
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

    /// Expands the macro `m` named at `name_start..name_end` in the
    /// innermost file. Returns where the running text goes on, or `None`
    /// when the name is not an invocation (a function-like macro without
    /// arguments), in which case nothing was written. `text` is the
    /// innermost file's text (the caller holds it: no reference counting
    /// per invocation).
    pub(super) fn expand_top(
        &mut self,
        text: &str,
        name_start: usize,
        name_end: usize,
        m: usize,
    ) -> Option<usize> {
        let file = self.frames.last()?.file;
        if self.macros.get(m)?.is_function() && !self.file_has_lparen(name_end) {
            return None;
        }
        let mut printer = self.printer_before(file, text.as_bytes(), name_start);
        let prev = printer.prev;
        let name = Tok::new(Kind::Ident, file, name_start, name_end);
        let out_mark = self.out.len();
        let first_expansion = self.map.expansions.len();
        self.run = Run::top(name);
        self.in_run = true;
        if self.inert_text_body(m) {
            self.print_text_body(m, &name, &mut printer);
            self.in_run = false;
            self.count_expanded(out_mark, &name);
            self.after_expansion(file, text.as_bytes(), name_end, printer);
            return Some(name_end);
        }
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
            entered @ (Entered::No | Entered::Dropped) => {
                self.in_run = false;
                self.pop_contexts_to(0);
                let name_out = self.out.len();
                self.emit_verbatim(file, text, name_start, name_end);
                if entered == Entered::Dropped {
                    // Reported (wrong arguments, a limit): the name stays
                    // in the text, marked for the parser.
                    self.reject_output(name_out);
                }
                return Some(self.frames.last().map_or(name_end, |f| f.pos.max(name_end)));
            }
        }
        if self.run.aborted {
            self.truncate_output(out_mark);
            self.reject_output(out_mark);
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
        self.count_expanded(out_mark, &name);
        self.after_expansion(file, text.as_bytes(), next, printer);
        Some(next)
    }

    /// Adds what the expansion since `out_mark` wrote to the unit's total;
    /// past the limit, macros are no longer expanded (RS073).
    fn count_expanded(&mut self, out_mark: usize, name: &Tok) {
        self.expanded_total += self.out.len().saturating_sub(out_mark);
        if self.expanded_total > self.expansion_budget() && !self.expansion_off {
            self.expansion_off = true;
            let d = Diagnostic::new(
                codes::MACRO_EXPANSION_LIMIT,
                format!(
                    "macro expansions produced more than {} bytes of text ({} plus {} per byte of the file's {}); later macros are not expanded",
                    self.expansion_budget(),
                    MAX_TOTAL_EXPANDED,
                    EXPANDED_PER_BYTE,
                    self.source_bytes
                ),
            );
            self.report_tok(d, name, Some("the limit was reached here".into()));
        }
    }

    /// Is `m` an object-like macro whose body is its own text and names no
    /// macro now? Then its expansion is that text, with nothing to rescan.
    fn inert_text_body(&mut self, m: usize) -> bool {
        let version = self.macros.version;
        let Some(mac) = self.macros.get(m) else {
            return false;
        };
        if !mac.body_is_text || mac.disabled || self.expansion_off {
            return false;
        }
        // Large bodies take the general path, which enforces the limits.
        let text_len = match (mac.body.first(), mac.body.last()) {
            (Some(a), Some(z)) => z.end.saturating_sub(a.start) as usize,
            _ => 0,
        };
        if text_len > MAX_RUN_OUTPUT {
            return false;
        }
        if mac.inert_at == version {
            return true;
        }
        let body = mac.body.clone();
        let inert = body.iter().all(|t| {
            t.kind != Kind::Ident
                || !self
                    .macros
                    .is_defined(lex::spelling(&self.texts, t).as_bytes())
        });
        if inert {
            if let Some(mac) = self.macros.list.get_mut(m) {
                mac.inert_at = version;
            }
        }
        inert
    }

    /// Writes the expansion of a macro accepted by
    /// [`Pp::inert_text_body`]: the first token through the printer (for
    /// the spacing at the boundary), the rest as one exact run.
    fn print_text_body(&mut self, m: usize, name: &Tok, printer: &mut Printer) {
        let Some(mac) = self.macros.get(m) else {
            return;
        };
        let body = mac.body.clone();
        let (Some(first), Some(last)) = (body.first(), body.last()) else {
            return;
        };
        let id = self.new_expansion(m, name, None);
        let pad = Tok::padding(Some(name), name.file);
        self.print(printer, &pad);
        self.print(
            printer,
            &Tok {
                expansion: Some(id),
                ..*first
            },
        );
        if body.len() > 1 {
            let (from, to) = (first.end as usize, last.end as usize);
            let rest = self
                .texts
                .file(first.file)
                .and_then(|t| t.get(from..to))
                .unwrap_or("");
            if self.out.len() + rest.len() > MAX_OUTPUT {
                self.room_for(rest.len());
                return;
            }
            self.map.push_segment(Segment {
                out_start: self.out.len() as u32,
                file: first.file,
                file_start: first.end,
                file_len: rest.len() as u32,
                exact: true,
                expansion: Some(id),
            });
            self.out.push_str(rest);
            printer.prev = Some(Prev::new(
                last.kind,
                lex::spelling(&self.texts, last).as_bytes(),
            ));
            self.run.out_bytes += rest.len();
        }
        // The end of the expansion, as popping its context would give.
        self.print(printer, &Tok::padding(None, name.file));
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

/// Is the byte before `t`'s spelling a blank that directly follows the last
/// segment written (same file, same expansion, ending the output)?
fn blank_continues(segments: &[Segment], texts: &Texts, out_len: usize, t: &Tok) -> bool {
    let Some(last) = segments.last() else {
        return false;
    };
    let at = t.start as usize;
    at > 0
        && last.exact
        && last.file == t.file
        && last.expansion == t.expansion
        && last.file_start + last.file_len == t.start - 1
        && (last.out_start + last.file_len) as usize == out_len
        && texts.file(t.file).and_then(|x| x.as_bytes().get(at - 1)) == Some(&b' ')
}
