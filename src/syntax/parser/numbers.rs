//! Lists of numbers after a keyword, checked against its arity.

use crate::diagnostic::{codes, Diagnostic, Severity};
use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::usage;
use super::{Abort, PResult};

impl<'a> Parser<'a> {
    /// Reads numbers while the next token can start one.
    pub(super) fn numbers_greedy(&mut self) -> Vec<Expr> {
        let mut out = Vec::new();
        while self.peek().starts_number() {
            match self.number("a number") {
                Ok(e) => out.push(e),
                Err(Abort) => {
                    out.push(Expr::error(Span::point(self.prev_end)));
                    break;
                }
            }
        }
        out
    }

    /// Exactly `N` numbers after a keyword (read greedily, then checked).
    pub(super) fn numbers_exact<const N: usize>(
        &mut self,
        kw: Token,
        what: &str,
    ) -> PResult<[Expr; N]> {
        let mut numbers = std::mem::take(&mut self.scratch);
        numbers.clear();
        loop {
            // Hot path: a plain number token, then as many plain numbers as
            // follow, read straight from the text by the lexer's fast path.
            let t = self.tok;
            if t.kind == TokenKind::Number {
                numbers.push(Expr {
                    kind: ExprKind::Number(t.value),
                    span: t.span,
                });
                if self.ahead_len > 0 {
                    self.bump();
                    continue;
                }
                let mut last = t;
                while let Some((value, span)) = self.lexer.fast_number() {
                    numbers.push(Expr {
                        kind: ExprKind::Number(value),
                        span,
                    });
                    last = Token {
                        kind: TokenKind::Number,
                        span,
                        value,
                    };
                }
                self.prev_end = last.span.end;
                self.prev = Some(last);
                self.tok = self.pull();
                continue;
            }
            if let TokenKind::Punct(c @ (b'-' | b'+')) = t.kind {
                let n = self.peek_n(1);
                if n.kind == TokenKind::Number {
                    self.bump();
                    self.bump();
                    let value = if c == b'-' { -n.value } else { n.value };
                    numbers.push(Expr {
                        kind: ExprKind::Number(value),
                        span: t.span.to(n.span),
                    });
                    continue;
                }
            }
            if !t.starts_number() {
                break;
            }
            match self.number("a number") {
                Ok(e) => numbers.push(e),
                Err(Abort) => {
                    self.scratch = numbers;
                    return Err(Abort);
                }
            }
        }
        self.exactly(kw, numbers, what)
    }

    /// The `N` numbers read for `kw` as an array, or the arity error (the
    /// scratch vector goes back for reuse either way).
    pub(super) fn exactly<const N: usize>(
        &mut self,
        kw: Token,
        mut numbers: Vec<Expr>,
        what: &str,
    ) -> PResult<[Expr; N]> {
        if numbers.len() != N {
            self.arity_error(kw, &numbers, &format!("{N} numbers ({what})"));
            self.scratch = numbers;
            return Err(Abort);
        }
        let mut it = numbers.drain(..);
        let out = std::array::from_fn(|_| it.next().unwrap_or_else(|| Expr::error(kw.span)));
        drop(it);
        self.scratch = numbers;
        Ok(out)
    }

    /// Between `min` and `max` numbers.
    pub(super) fn numbers_between(
        &mut self,
        kw: Token,
        min: usize,
        max: usize,
        what: &str,
    ) -> PResult<Vec<Expr>> {
        let numbers = self.numbers_greedy();
        if numbers
            .iter()
            .any(|e| matches!(e.kind, ExprKind::Error) && e.span.is_empty())
        {
            return Err(Abort);
        }
        if numbers.len() < min || numbers.len() > max {
            let expected = if min + 1 == max {
                format!("{min} or {max} numbers ({what})")
            } else {
                format!("{min} to {max} numbers ({what})")
            };
            self.arity_error(kw, &numbers, &expected);
            return Err(Abort);
        }
        Ok(numbers)
    }

    /// "`sphere` takes 4 numbers (radius and centre), found 3", at the
    /// keyword, with the numbers (or the token where one was expected)
    /// labelled.
    pub(super) fn arity_error(&mut self, kw: Token, numbers: &[Expr], expected: &str) {
        if numbers.iter().any(Expr::has_error) {
            return; // already reported inside an expression
        }
        // What stopped the numbers was reported before (a macro call that
        // failed may have been the missing numbers).
        if self.peek().kind == TokenKind::Rejected || !self.wants(Severity::Error) {
            return;
        }
        let name = self.spelled(kw.span).to_string();
        let found = numbers.len();
        let next = self.peek();
        if next.is_punct(b')') {
            // `sphere 1 + 2) 0 0 0`: a `)` with no `(` stopped the numbers.
            // That is the mistake to show; the count it cut short is only a
            // consequence, and the recovery after this error would skip the
            // `)` without a word (RS015 was never reported here).
            let mut d = Diagnostic::new(codes::UNBALANCED_PARENTHESES, "unmatched `)`")
                .with_help(format!(
                    "a `(` is missing before it, or the `)` is one too many; `{name}` stopped reading numbers here"
                ));
            d = self.located(d, next.span, Some("no `(` to close".into()));
            d = self.located(d, kw.span, Some(format!("`{name}` needs {expected}")));
            self.emit(d);
            return;
        }
        let mut d = Diagnostic::new(
            codes::MISSING_ARGUMENTS,
            format!("`{name}` takes {expected}, found {found}"),
        );
        d = self.located(d, kw.span, Some(format!("`{name}` needs {expected}")));
        match (numbers.first(), numbers.last()) {
            (Some(first), Some(last)) => {
                d = self.located(
                    d,
                    first.span.to(last.span),
                    Some(format!(
                        "{found} number{}",
                        if found == 1 { "" } else { "s" }
                    )),
                );
            }
            _ => {
                d = self.located(
                    d,
                    next.span,
                    Some(format!(
                        "expected a number, found {}",
                        next.describe(self.text)
                    )),
                );
                d = self.number_letter_help(d, next);
            }
        }
        let usage = Keyword::from_word(name.as_bytes())
            .and_then(usage)
            .or_else(|| self.item_keyword.and_then(|(k, _)| usage(k)));
        if let (None, Some(u)) = (&d.help, usage) {
            d = d.with_help(format!("syntax: {u}"));
        }
        self.emit(d);
    }

    pub(super) fn vec3(&mut self, what: &str) -> PResult<Vec3> {
        let kw = self.prev.unwrap_or(self.peek());
        self.numbers_exact::<3>(kw, what)
    }

    /// One or three numbers (light intensity, cutoff).
    pub(super) fn intensity(&mut self, kw: Token, what: &str) -> PResult<Intensity> {
        let numbers = self.numbers_greedy();
        if numbers
            .iter()
            .any(|e| matches!(e.kind, ExprKind::Error) && e.span.is_empty())
        {
            return Err(Abort);
        }
        match numbers.len() {
            1 => Ok(Intensity::Gray(numbers.into_iter().next().ok_or(Abort)?)),
            3 => {
                let [r, g, b]: [Expr; 3] = numbers.try_into().map_err(|_| Abort)?;
                Ok(Intensity::Rgb([r, g, b]))
            }
            _ => {
                self.arity_error(
                    kw,
                    &numbers,
                    &format!("1 or 3 numbers ({what}: grey or r g b)"),
                );
                Err(Abort)
            }
        }
    }

    /// Exactly `N` numbers, not greedy: surface components are followed by
    /// the primitive's own numbers (`sphere diffuse 1 0 0  1 0 0 0`), so
    /// they take what they need and leave the rest, as the reference does.
    pub(super) fn numbers_take<const N: usize>(
        &mut self,
        kw: Token,
        what: &str,
    ) -> PResult<[Expr; N]> {
        let mut numbers = std::mem::take(&mut self.scratch);
        numbers.clear();
        while numbers.len() < N && self.peek().starts_number() {
            match self.number("a number") {
                Ok(e) => numbers.push(e),
                Err(Abort) => {
                    self.scratch = numbers;
                    return Err(Abort);
                }
            }
        }
        self.exactly(kw, numbers, what)
    }
}
