//! Number positions and expressions, with the reference's precedence.

use crate::diagnostic::{codes, Diagnostic, Severity};
use crate::limits::{MAX_EXPR_DEPTH, MAX_EXPR_OPERATORS};
use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::starts_item;
use super::{Abort, PResult};

impl<'a> Parser<'a> {
    /// A number position: an optionally signed number, or `( expr )`.
    pub(super) fn number(&mut self, what: &str) -> PResult<Expr> {
        let t = self.peek();
        match t.kind {
            TokenKind::Number => {
                self.bump();
                Ok(Expr {
                    kind: ExprKind::Number(t.value),
                    span: t.span,
                })
            }
            TokenKind::Punct(c @ (b'-' | b'+')) => {
                self.bump();
                let n = self.peek();
                match n.kind {
                    TokenKind::Number => {
                        // The sign is folded into the number: outside
                        // parentheses there is no operator that could bind
                        // tighter (LANGUAGE.md §2.4).
                        self.bump();
                        let value = if c == b'-' { -n.value } else { n.value };
                        Ok(Expr {
                            kind: ExprKind::Number(value),
                            span: t.span.to(n.span),
                        })
                    }
                    TokenKind::Punct(b'(') => {
                        let sign = c as char;
                        self.error_at(
                            codes::UNEXPECTED_TOKEN,
                            "a sign before `(` is not allowed outside parentheses".to_string(),
                            t.span.to(n.span),
                            "the reference reads only a number after a sign here",
                            Some(format!(
                                "move the sign inside: write `({sign}…)` instead of `{sign}(…)`"
                            )),
                        );
                        // Parse the parenthesised expression anyway.
                        let inner = self.paren_expr()?;
                        Ok(Expr {
                            kind: ExprKind::Error,
                            span: t.span.to(inner.span),
                        })
                    }
                    _ => Err(self.expected(what)),
                }
            }
            TokenKind::Punct(b'(') => self.paren_expr(),
            TokenKind::Ident => {
                // A bare name where a number is needed: the reference has no
                // such thing; variables must be parenthesised.
                let word = self.spelled(t.span).to_string();
                if self.wants(Severity::Error) {
                    let mut d = Diagnostic::new(
                        codes::UNEXPECTED_TOKEN,
                        format!("expected {what}, found name `{word}`"),
                    );
                    d = self.located(d, t.span, Some(format!("expected {what}")));
                    d = self.number_letter_help(d, t);
                    if d.help.is_none() {
                        d = d.with_help(format!(
                            "a variable must be written in parentheses where a number is expected: `({word})`"
                        ));
                    }
                    d = self.with_item_context(d);
                    self.emit(d);
                }
                Err(Abort)
            }
            _ => Err(self.expected(what)),
        }
    }

    /// `( expr )`. On an error inside, skips to the matching `)` and returns
    /// an error placeholder; `Abort` only if no `)` comes before the next item.
    pub(super) fn paren_expr(&mut self) -> PResult<Expr> {
        let open = self.bump();
        if self.expr_depth == 0 {
            self.expr_ops = 0;
        }
        if !self.nesting_fits(open.span, "too many levels of parentheses") {
            return self.skip_to_close(open);
        }
        let outer = self.paren_open;
        self.paren_open = outer.or(Some(open.span));
        let inner = self.deeper(Self::expr);
        self.paren_open = outer;
        match inner {
            Ok(e) => {
                if self.peek().is_punct(b')') {
                    let close = self.bump();
                    Ok(Expr {
                        kind: ExprKind::Paren(Box::new(e)),
                        span: open.span.to(close.span),
                    })
                } else {
                    let t = self.peek();
                    self.unclosed_paren(open, t);
                    self.skip_to_close(open)
                }
            }
            Err(Abort) => self.skip_to_close(open),
        }
    }

    /// The file ends inside parentheses: one error, at the `(` left open,
    /// and the end labelled after the last token (a label after the last
    /// newline would be on a line reports do not show).
    pub(super) fn paren_never_closed(&mut self, open: Span) {
        let d = Diagnostic::new(codes::UNBALANCED_PARENTHESES, "this `(` is never closed")
            .with_help("close the expression with `)`");
        let d = self.located(d, open, Some("opened here".into()));
        let eof = Span::point(self.prev_end);
        let d = self.located(
            d,
            eof,
            Some("the file ends here, inside the parentheses".into()),
        );
        self.emit(d);
    }

    pub(super) fn unclosed_paren(&mut self, open: Token, found: Token) {
        if found.kind == TokenKind::Rejected || !self.wants(Severity::Error) {
            return;
        }
        if found.kind == TokenKind::Eof {
            self.paren_never_closed(self.paren_open.unwrap_or(open.span));
            return;
        }
        let mut d = Diagnostic::new(
            codes::UNBALANCED_PARENTHESES,
            format!("expected `)`, found {}", found.describe(self.text)),
        );
        d = self.located(d, found.span, Some("expected `)` or an operator".into()));
        d = self.located(d, open.span, Some("to close this `(`".into()));
        d = self.number_letter_help(d, found);
        self.emit(d);
    }

    /// After an error inside parentheses: skip to the matching `)`.
    pub(super) fn skip_to_close(&mut self, open: Token) -> PResult<Expr> {
        let mut depth = 1usize;
        loop {
            let t = self.peek();
            match t.kind {
                TokenKind::Punct(b'(') => depth += 1,
                TokenKind::Punct(b')') => {
                    depth -= 1;
                    if depth == 0 {
                        let close = self.bump();
                        return Ok(Expr::error(open.span.to(close.span)));
                    }
                }
                TokenKind::Eof => return Err(Abort),
                TokenKind::Keyword(k) if starts_item(k) || k == Keyword::End => return Err(Abort),
                _ => {}
            }
            self.bump();
        }
    }

    /// The expression grammar inside parentheses (LANGUAGE.md §4.2):
    /// `+ -` < `* / %` < unary `- +` < `^` (right-associative).
    pub(super) fn expr(&mut self) -> PResult<Expr> {
        self.left_associative(Self::product, |c| match c {
            b'+' => Some(BinaryOp::Add),
            b'-' => Some(BinaryOp::Sub),
            _ => None,
        })
    }

    /// Counts a binary operator against [`MAX_EXPR_OPERATORS`]; reports the
    /// expression once, at the first operator over the limit.
    pub(super) fn count_operator(&mut self) -> PResult<()> {
        self.expr_ops += 1;
        if self.expr_ops <= MAX_EXPR_OPERATORS {
            return Ok(());
        }
        if self.expr_ops == MAX_EXPR_OPERATORS + 1 {
            let span = self.peek().span;
            self.error_at(
                codes::UNBALANCED_PARENTHESES,
                "expression too long".into(),
                span,
                "one operator too many",
                Some(format!(
                    "at most {MAX_EXPR_OPERATORS} operators are supported in one expression; build the value in steps with `define`"
                )),
            );
        }
        Err(Abort)
    }

    pub(super) fn product(&mut self) -> PResult<Expr> {
        self.left_associative(Self::unary, |c| match c {
            b'*' => Some(BinaryOp::Mul),
            b'/' => Some(BinaryOp::Div),
            b'%' => Some(BinaryOp::Rem),
            _ => None,
        })
    }

    /// Operands read by `operand`, joined from the left by the operators
    /// that `operator` knows.
    fn left_associative(
        &mut self,
        operand: fn(&mut Self) -> PResult<Expr>,
        operator: fn(u8) -> Option<BinaryOp>,
    ) -> PResult<Expr> {
        let mut lhs = operand(self)?;
        loop {
            let op = match self.peek().kind {
                TokenKind::Punct(c) => operator(c),
                _ => None,
            };
            let Some(op) = op else {
                return Ok(lhs);
            };
            self.count_operator()?;
            self.bump();
            let rhs = operand(self)?;
            lhs = binary(op, lhs, rhs);
        }
    }

    pub(super) fn unary(&mut self) -> PResult<Expr> {
        let t = self.peek();
        let op = match t.kind {
            TokenKind::Punct(b'-') => UnaryOp::Neg,
            TokenKind::Punct(b'+') => UnaryOp::Plus,
            _ => return self.power(),
        };
        self.bump();
        if !self.nesting_fits(t.span, "too many nested signs") {
            return Err(Abort);
        }
        let operand = self.deeper(Self::unary)?;
        let span = t.span.to(operand.span);
        Ok(Expr {
            kind: ExprKind::Unary {
                op,
                operand: Box::new(operand),
            },
            span,
        })
    }

    pub(super) fn power(&mut self) -> PResult<Expr> {
        let base = self.atom()?;
        if !self.peek().is_punct(b'^') {
            return Ok(base);
        }
        self.bump();
        let span = self.peek().span;
        if !self.nesting_fits(span, "too many nested powers") {
            return Err(Abort);
        }
        let exponent = self.deeper(Self::unary)?;
        Ok(binary(BinaryOp::Pow, base, exponent))
    }

    /// Whether one more level of nesting (parentheses, a call, a sign, a
    /// power) fits under [`MAX_EXPR_DEPTH`]; when not, the error, at `at`.
    fn nesting_fits(&mut self, at: Span, label: &str) -> bool {
        if self.expr_depth < MAX_EXPR_DEPTH {
            return true;
        }
        self.error_at(
            codes::UNBALANCED_PARENTHESES,
            "expression nested too deeply".into(),
            at,
            label,
            Some(format!("at most {MAX_EXPR_DEPTH} levels are supported")),
        );
        false
    }

    /// `inner`, one level of nesting deeper.
    fn deeper<T>(&mut self, inner: impl FnOnce(&mut Self) -> T) -> T {
        self.expr_depth += 1;
        let result = inner(self);
        self.expr_depth -= 1;
        result
    }

    /// The arguments of `name(`, up to its `)`.
    pub(super) fn call_args(&mut self, name: Name, start: Span) -> PResult<Expr> {
        let mut args = Vec::new();
        loop {
            args.push(self.expr()?);
            let n = self.peek();
            match n.kind {
                TokenKind::Punct(b',') => {
                    self.bump();
                }
                TokenKind::Punct(b')') => {
                    let close = self.bump();
                    return Ok(Expr {
                        kind: ExprKind::Call(Box::new(Call { name, args })),
                        span: start.to(close.span),
                    });
                }
                _ => return Err(self.expected("`,` or `)` in the argument list")),
            }
        }
    }

    pub(super) fn atom(&mut self) -> PResult<Expr> {
        let t = self.peek();
        match t.kind {
            TokenKind::Number => {
                self.bump();
                Ok(Expr {
                    kind: ExprKind::Number(t.value),
                    span: t.span,
                })
            }
            TokenKind::Ident => {
                self.bump();
                let name = Name { span: t.span };
                if !self.peek().is_punct(b'(') {
                    return Ok(Expr {
                        kind: ExprKind::Var(name),
                        span: t.span,
                    });
                }
                let open = self.bump();
                // Calls nest like parentheses (`sin(sin(…))`): same limit,
                // or the parser recursed until the stack overflowed.
                if !self.nesting_fits(open.span, "too many nested calls") {
                    return self.skip_to_close(open);
                }
                self.deeper(|p| p.call_args(name, t.span))
            }
            TokenKind::Punct(b'(') => self.paren_expr(),
            TokenKind::Path => {
                let word = self.spelled(t.span).to_string();
                let spaced = word.replace('/', " / ");
                self.error_at(
                    codes::PATH_IN_EXPRESSION,
                    format!("`{word}` is read as a file name, not a division"),
                    t.span,
                    "one file-name token",
                    Some(format!("put spaces around `/`: `{spaced}`")),
                );
                self.bump();
                Ok(Expr::error(t.span))
            }
            TokenKind::Keyword(k) => {
                self.error_at(
                    codes::KEYWORD_AS_NAME,
                    format!("keyword `{}` cannot be used as a variable", k.as_str()),
                    t.span,
                    "reserved word",
                    Some("keywords cannot name variables; choose another name".into()),
                );
                Err(Abort)
            }
            _ => Err(self.expected("a number, a name or `(`")),
        }
    }
}

/// `lhs op rhs`, spanning both.
fn binary(op: BinaryOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.to(rhs.span);
    Expr {
        kind: ExprKind::Binary {
            op,
            operands: Box::new([lhs, rhs]),
        },
        span,
    }
}
