//! The parser's state and its cursor over the tokens: lookahead, bumping,
//! and the windows the lexer is limited to around text already reported.

use crate::diagnostic::Diagnostics;
use crate::span::{SourceMap, Span};
use crate::syntax::ast::*;
use crate::syntax::lexer::{LexOptions, Lexer};
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::plain_run::PlainRun;

pub(super) struct Parser<'a> {
    pub(super) text: &'a str,
    pub(super) map: &'a SourceMap,
    pub(super) lexer: Lexer<'a>,
    pub(super) diags: &'a mut Diagnostics,
    /// The next token (always fetched).
    pub(super) tok: Token,
    /// Tokens after `tok` fetched for 2- and 3-token lookahead.
    pub(super) ahead: [Token; 2],
    pub(super) ahead_len: usize,
    /// Reused buffer for lists of numbers.
    pub(super) scratch: Vec<Expr>,
    /// Reused buffer for the fast lane's numbers.
    pub(super) plain: Vec<(f64, Span)>,
    /// End of the last token consumed.
    pub(super) prev_end: u32,
    pub(super) prev: Option<Token>,
    /// The item being parsed, for error context.
    pub(super) item_keyword: Option<(Keyword, Span)>,
    pub(super) open: Vec<OpenAggregate>,
    pub(super) expr_depth: usize,
    /// Binary operators read in the current top-level expression.
    pub(super) expr_ops: usize,
    /// The outermost `(` of the expression being read.
    pub(super) paren_open: Option<Span>,
    /// Use [`Parser::fast_primitive`] (off only in tests that compare both
    /// paths).
    pub(super) fast_lane: bool,
    /// A run read ahead, and where it starts (see [`parse_with_prescan`]).
    pub(super) prescan: Option<(u32, &'a mut dyn FnMut() -> PlainRun)>,
    /// Text already reported (`SourceMap::rejected`) and the next range of
    /// it ahead of the lexer, which is limited to the text before it.
    pub(super) rejected: &'a [Span],
    pub(super) next_rejected: usize,
    /// The lexer's unterminated comment was passed on as a rejected token.
    pub(super) comment_rejected: bool,
    /// Aggregates a first parse found open at the end of the file: this
    /// parse may close that many where the layout shows them ending.
    pub(super) missing_ends: usize,
}

impl<'a> Parser<'a> {
    pub(super) fn new(
        text: &'a str,
        map: &'a SourceMap,
        options: LexOptions,
        diags: &'a mut Diagnostics,
    ) -> Parser<'a> {
        let eof = Token {
            kind: TokenKind::Eof,
            span: Span::default(),
            value: 0.0,
        };
        let mut parser = Parser {
            text,
            map,
            lexer: Lexer::new(text, options),
            diags,
            tok: eof,
            ahead: [eof; 2],
            ahead_len: 0,
            scratch: Vec::new(),
            plain: Vec::new(),
            prev_end: 0,
            prev: None,
            item_keyword: None,
            open: Vec::new(),
            expr_depth: 0,
            expr_ops: 0,
            paren_open: None,
            fast_lane: true,
            prescan: None,
            rejected: &map.rejected,
            next_rejected: 0,
            comment_rejected: false,
            missing_ends: 0,
        };
        parser.set_window();
        parser.tok = parser.pull();
        parser
    }

    /// Limits the lexer to the text before the next rejected range at or
    /// after its position.
    pub(super) fn set_window(&mut self) {
        let at = self.lexer.position() as u32;
        self.next_rejected = self.rejected.partition_point(|r| r.start < at);
        let limit = self
            .rejected
            .get(self.next_rejected)
            .map_or(usize::MAX, |r| r.start as usize);
        self.lexer.set_limit(limit);
    }

    /// Moves the lexer to `position` (anywhere in the text).
    pub(super) fn reset_lexer(&mut self, position: usize) {
        self.lexer.set_limit(usize::MAX);
        self.lexer.reset(position);
        self.set_window();
    }

    pub(super) fn finish(mut self) -> Vec<Span> {
        self.lexer.flush_diagnostics(self.map, self.diags);
        std::mem::take(&mut self.lexer.comments)
    }

    /// Pulls a token from the lexer, reporting and skipping invalid
    /// characters (so a stray `;` is one error, not a broken item).
    /// Text reported before (a failed macro call, the rest of a file after
    /// an unterminated comment) comes as one [`TokenKind::Rejected`].
    pub(super) fn pull(&mut self) -> Token {
        loop {
            let t = self.lexer.next_token();
            match t.kind {
                TokenKind::Invalid(c) => {
                    self.report_invalid(c, t.span);
                    continue;
                }
                TokenKind::Eof => {
                    // The lexer stops at the start of the next range.
                    if let Some(&range) = self.rejected.get(self.next_rejected) {
                        self.next_rejected += 1;
                        self.lexer.set_limit(usize::MAX);
                        self.lexer.reset(range.end as usize);
                        let limit = self
                            .rejected
                            .get(self.next_rejected)
                            .map_or(usize::MAX, |r| r.start as usize);
                        self.lexer.set_limit(limit);
                        return Token {
                            kind: TokenKind::Rejected,
                            span: range,
                            value: 0.0,
                        };
                    }
                    if let (Some(comment), false) =
                        (self.lexer.unterminated_comment(), self.comment_rejected)
                    {
                        self.comment_rejected = true;
                        return Token {
                            kind: TokenKind::Rejected,
                            span: comment,
                            value: 0.0,
                        };
                    }
                    return t;
                }
                _ => return t,
            }
        }
    }

    /// The token `n` places ahead (0 = the next one; at most 2).
    pub(super) fn peek_n(&mut self, n: usize) -> Token {
        if n == 0 {
            return self.tok;
        }
        let n = n.min(2);
        while self.ahead_len < n {
            let t = self.pull();
            self.ahead[self.ahead_len] = t;
            self.ahead_len += 1;
        }
        self.ahead[n - 1]
    }

    #[inline]
    pub(super) fn peek(&mut self) -> Token {
        self.tok
    }

    pub(super) fn bump(&mut self) -> Token {
        let t = self.tok;
        if self.ahead_len > 0 {
            self.tok = self.ahead[0];
            self.ahead[0] = self.ahead[1];
            self.ahead_len -= 1;
        } else if t.kind != TokenKind::Eof {
            self.tok = self.pull();
        }
        if t.kind != TokenKind::Eof {
            self.prev_end = t.span.end;
        }
        self.prev = Some(t);
        t
    }

    pub(super) fn at_keyword(&mut self, k: Keyword) -> bool {
        self.peek().is_keyword(k)
    }

    pub(super) fn eat_keyword(&mut self, k: Keyword) -> Option<Span> {
        if self.at_keyword(k) {
            Some(self.bump().span)
        } else {
            None
        }
    }

    /// True if only white space separates `span` from the previous line end.
    pub(super) fn starts_line(&self, span: Span) -> bool {
        let before = &self.text.as_bytes()[..(span.start as usize).min(self.text.len())];
        before
            .iter()
            .rev()
            .take_while(|&&b| b != b'\n')
            .all(|&b| b == b' ' || b == b'\t')
    }

    pub(super) fn spelled(&self, span: Span) -> &'a str {
        self.text.get(span.range()).unwrap_or("")
    }
}

/// An aggregate whose `end` the parser has not met yet.
pub(super) struct OpenAggregate {
    pub(super) head_start: u32,
    pub(super) keyword: Keyword,
    pub(super) keyword_span: Span,
    /// The column of the head, if it starts its line (only looked at when
    /// repairing, see [`ParseOptions::missing_ends`]).
    pub(super) indent: Option<u32>,
    /// Whether the members are indented deeper than the head: decided at
    /// the first member that starts a line of its own.
    pub(super) members_indented: Option<bool>,
}
