//! The whole file: the top-level loop, and the aggregates it opens and
//! closes (with the layout-guided repair of a missing `end`).

use crate::diagnostic::{codes, Diagnostic, Severity};
use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::{OpenAggregate, Parser};
use super::keywords::{starts_item, top_level_only};
use super::{Abort, PResult, Sink};

impl<'a> Parser<'a> {
    /// Parses the whole text; returns the number of aggregates still open
    /// at its end.
    pub(super) fn file(&mut self, sink: &mut dyn Sink) -> usize {
        loop {
            self.lexer.flush_diagnostics(self.map, self.diags);
            if let Some((start, _)) = self.prescan {
                if self.tok.span.start == start && self.ahead_len == 0 && self.fast_lane {
                    self.replay_prescan(sink);
                }
            }
            let t = self.peek();
            if self.missing_ends > 0 && !self.open.is_empty() {
                self.close_by_layout(t, sink);
            }
            match t.kind {
                TokenKind::Eof => break,
                TokenKind::Keyword(Keyword::End) => {
                    self.bump();
                    self.close_aggregate(t.span, sink);
                }
                TokenKind::Keyword(k) if starts_item(k) => self.item(k, sink),
                TokenKind::Rejected => {
                    // Reported by the preprocessor or the lexer: skip what
                    // belongs to it quietly, and let the scope know it lost
                    // something (no "empty list", no "nothing to render").
                    self.bump();
                    self.recover();
                    self.error_item(t.span, None, sink);
                }
                _ => {
                    self.unexpected_at_item_start(t);
                    self.bump();
                    self.recover();
                    self.error_item(t.span, None, sink);
                }
            }
        }
        self.close_at_end(sink)
    }

    /// The placeholder for an item that could not be read, from `start` to
    /// the last token consumed.
    pub(super) fn error_item(
        &mut self,
        start: Span,
        defines: Option<(Namespace, Name)>,
        sink: &mut dyn Sink,
    ) {
        let span = Span::new(start.start, self.prev_end.max(start.end));
        sink.item(Item {
            kind: ItemKind::Error { defines },
            span,
        });
    }

    /// Closes what is still open at the end of the file, innermost first,
    /// and returns how many were left open (0 when they may have been
    /// closed in text already reported).
    pub(super) fn close_at_end(&mut self, sink: &mut dyn Sink) -> usize {
        let unclosed = self.open.len();
        // When the text ends in something already reported (a comment
        // never closed, a macro call that failed), the `end`s may well be
        // in it: not a problem of its own.
        let swallowed = self.prev.is_some_and(|p| p.kind == TokenKind::Rejected);
        // Labelled at the end of the last token: a label after the last
        // newline would be on a line of its own that reports do not show.
        let eof = Span::point(self.prev_end);
        let mut reported = 0;
        while let Some(open) = self.open.pop() {
            if reported < 3 && !swallowed && self.wants(Severity::Error) {
                let name = open.keyword.as_str();
                let mut d = Diagnostic::new(
                    codes::UNCLOSED_AGGREGATE,
                    format!("this `{name}` is never closed"),
                )
                .with_help(format!("add `end` after the last member of the `{name}`"));
                d = self.located(d, open.keyword_span, Some("opened here".into()));
                if reported == 0 {
                    d = self.located(
                        d,
                        eof,
                        Some(format!("the file ends here, inside the `{name}`")),
                    );
                }
                if reported == 0 && unclosed > 3 {
                    d = d.with_note(
                        format!("{} aggregates are open at the end of the file", unclosed),
                        None,
                    );
                }
                self.emit(d);
                reported += 1;
            }
            let end = self.prev_end;
            sink.end_aggregate(AggregateTail {
                end_span: None,
                transforms: Vec::new(),
                textures: Vec::new(),
                span: Span::new(open.head_start, end),
            });
        }
        if swallowed {
            0
        } else {
            unclosed
        }
    }

    /// When repairing ([`ParseOptions::missing_ends`]): closes the open
    /// aggregates that the layout shows ending before `t`, each with its
    /// RS013 there instead of at the end of the file. An aggregate whose
    /// members are indented deeper than its head ends before the first
    /// line that is not: an item at the head's column or left of it, or an
    /// `end` left of it (one at the head's column is its own). An item
    /// only allowed at the top level ends every open aggregate, if that
    /// many are missing.
    pub(super) fn close_by_layout(&mut self, t: Token, sink: &mut dyn Sink) {
        let keyword = match t.kind {
            TokenKind::Keyword(k) => k,
            _ => return,
        };
        if top_level_only(keyword) && self.missing_ends >= self.open.len() {
            while self.missing_ends > 0 && !self.open.is_empty() {
                let inside = self.open.last().map_or("list", |o| o.keyword.as_str());
                let why = format!(
                    "`{}` cannot be inside a `{inside}`: the `end` belongs before this",
                    keyword.as_str()
                );
                self.close_missing(t, why, sink);
            }
            return;
        }
        if !(starts_item(keyword) || keyword == Keyword::End) {
            return;
        }
        let Some(column) = self.line_column(t.span) else {
            return;
        };
        while self.missing_ends > 0 {
            let Some(top) = self.open.last_mut() else {
                return;
            };
            let Some(indent) = top.indent else {
                return;
            };
            let indented = match top.members_indented {
                Some(indented) => indented,
                None if keyword == Keyword::End => return,
                None => {
                    top.members_indented = Some(column > indent);
                    return;
                }
            };
            let outside = if keyword == Keyword::End {
                column < indent
            } else {
                column <= indent
            };
            if !indented || !outside {
                return;
            }
            let name = top.keyword.as_str();
            let why = if keyword == Keyword::End {
                format!("this `end` is left of the `{name}`, so it closes an outer aggregate")
            } else {
                format!("not indented deeper than the `{name}`: the `end` belongs before this")
            };
            self.close_missing(t, why, sink);
        }
    }

    /// Closes the innermost aggregate before `t` (repairing): one RS013 at
    /// its head, `why` at `t`.
    pub(super) fn close_missing(&mut self, t: Token, why: String, sink: &mut dyn Sink) {
        let Some(open) = self.open.pop() else {
            return;
        };
        self.missing_ends = self.missing_ends.saturating_sub(1);
        if self.wants(Severity::Error) {
            let name = open.keyword.as_str();
            let mut d = Diagnostic::new(
                codes::UNCLOSED_AGGREGATE,
                format!("this `{name}` is never closed"),
            )
            .with_help(format!("add `end` after the last member of the `{name}`"));
            d = self.located(
                d,
                open.keyword_span,
                Some(format!("this `{name}` has no `end`")),
            );
            d = self.located(d, t.span, Some(why));
            self.emit(d);
        }
        sink.end_aggregate(AggregateTail {
            end_span: None,
            transforms: Vec::new(),
            textures: Vec::new(),
            span: Span::new(open.head_start, self.prev_end),
        });
    }

    /// The column (0-based, tabs to multiples of 8) of `span` if only
    /// blanks come before it on its line.
    pub(super) fn line_column(&self, span: Span) -> Option<u32> {
        let bytes = self.text.as_bytes();
        let at = (span.start as usize).min(bytes.len());
        let line_start = bytes[..at]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let mut column = 0u32;
        for &b in &bytes[line_start..at] {
            match b {
                b' ' => column += 1,
                b'\t' => column = (column / 8 + 1) * 8,
                _ => return None,
            }
        }
        Some(column)
    }

    pub(super) fn close_aggregate(&mut self, end_span: Span, sink: &mut dyn Sink) {
        let Some(open) = self.open.pop() else {
            self.error_at(
                codes::UNMATCHED_END,
                "`end` without an open aggregate".into(),
                end_span,
                "nothing to end here",
                Some("`end` closes a `list`, `grid`, `union`, `intersect` or `difference`; this one has no match (an earlier `end` may be one too many)".into()),
            );
            return;
        };
        self.item_keyword = Some((open.keyword, open.keyword_span));
        let (transforms, textures) = self.instance_tail();
        self.item_keyword = None;
        sink.end_aggregate(AggregateTail {
            end_span: Some(end_span),
            transforms,
            textures,
            span: Span::new(open.head_start, self.prev_end),
        });
    }

    pub(super) fn open_aggregate(
        &mut self,
        name: Option<NameDef>,
        head_start: u32,
        k: Keyword,
        sink: &mut dyn Sink,
    ) -> PResult<()> {
        let kw = self.bump();
        let kind = match k {
            Keyword::List => AggregateKind::List,
            Keyword::Grid => match self.numbers_exact::<3>(kw, "the grid size nx ny nz") {
                Ok(n) => AggregateKind::Grid(n),
                Err(Abort) => {
                    // Keep the structure: open the grid anyway so its `end`
                    // matches, with placeholder sizes.
                    let e = Expr::error(kw.span);
                    AggregateKind::Grid([e.clone(), e.clone(), e])
                }
            },
            Keyword::Union => AggregateKind::Union,
            Keyword::Intersect => AggregateKind::Intersect,
            _ => AggregateKind::Difference,
        };
        sink.begin_aggregate(AggregateHead {
            name,
            kind,
            keyword_span: kw.span,
            span: Span::new(head_start, self.prev_end),
        });
        let indent = if self.missing_ends > 0 {
            self.line_column(Span::point(head_start))
        } else {
            None
        };
        self.open.push(OpenAggregate {
            head_start,
            keyword: k,
            keyword_span: kw.span,
            indent,
            members_indented: None,
        });
        Ok(())
    }
}
