//! Building the parser's diagnostics: "expected X, found Y" with the
//! item's context, and recovery to the next item.

use crate::diagnostic::{codes, Code, Diagnostic, Locator, Severity};
use crate::span::Span;
use crate::syntax::token::{describe_char, Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::{is_component, is_transform, starts_item, usage};
use super::{suggest, Abort};

impl<'a> Parser<'a> {
    pub(super) fn emit(&mut self, diag: Diagnostic) {
        self.diags.push(diag);
    }

    /// Whether to build a diagnostic at all (past the cap, just count).
    pub(super) fn wants(&mut self, severity: Severity) -> bool {
        if self.diags.is_full() && severity == Severity::Error {
            self.diags.count_dropped(severity);
            return false;
        }
        true
    }

    pub(super) fn report_invalid(&mut self, c: char, span: Span) {
        if !self.wants(Severity::Error) {
            return;
        }
        let help = match c {
            '"' | '\'' => "rayshade has no quoted strings: write file names as bare words or paths (`planet.map`, `./maps/x.map`)",
            '#' => "`#` starts a preprocessor directive only at the beginning of a line",
            '{' | '}' => "rayshade groups objects with `list … end`, not braces",
            ';' => "rayshade items need no separator; remove the `;`",
            '=' => "variables are defined with `define NAME value`",
            '\r' => "convert the file to LF line ends",
            _ => "only letters, digits, white space, `/* */` comments and the characters ( ) , + - * / % ^ may appear in a scene",
        };
        let d = Diagnostic::new(
            codes::INVALID_CHARACTER,
            format!("unexpected character {}", describe_char(c)),
        )
        .with_help(help);
        let d =
            Locator::new(self.map).label(d, span, Some("not part of the rayshade language".into()));
        self.emit(d);
    }

    pub(super) fn located(
        &self,
        diag: Diagnostic,
        span: Span,
        label: Option<String>,
    ) -> Diagnostic {
        Locator::new(self.map).label(diag, span, label)
    }

    /// Adds the "item starts here" label and the item's syntax as help.
    pub(super) fn with_item_context(&self, mut d: Diagnostic) -> Diagnostic {
        if let Some((k, span)) = self.item_keyword {
            d = self.located(d, span, Some(format!("in this `{}`", k.as_str())));
            if d.help.is_none() {
                if let Some(u) = usage(k) {
                    d = d.with_help(format!("syntax: {u}"));
                }
            }
        }
        d
    }

    /// Reports "expected X, found Y" at the next token and returns `Abort`.
    pub(super) fn expected(&mut self, what: &str) -> Abort {
        let found = self.peek();
        if found.kind == TokenKind::Rejected || !self.wants(Severity::Error) {
            return Abort;
        }
        if let (TokenKind::Eof, Some(open)) = (found.kind, self.paren_open) {
            // What the expression still lacked follows from the `(` left
            // open.
            self.paren_never_closed(open);
            return Abort;
        }
        let found_desc = found.describe(self.text);
        let ends_item = match found.kind {
            TokenKind::Eof => true,
            TokenKind::Keyword(k) => starts_item(k) || k == Keyword::End,
            _ => false,
        };
        let code = if ends_item {
            codes::MISSING_ARGUMENTS
        } else {
            codes::UNEXPECTED_TOKEN
        };
        let mut d = Diagnostic::new(code, format!("expected {what}, found {found_desc}"));
        d = self.located(d, found.span, Some(format!("expected {what}")));
        d = self.number_letter_help(d, found);
        d = self.with_item_context(d);
        self.emit(d);
        Abort
    }

    /// `0x10`, `3d`: a number directly followed by letters.
    pub(super) fn number_letter_help(&self, d: Diagnostic, found: Token) -> Diagnostic {
        if let (TokenKind::Ident | TokenKind::Keyword(_), Some(prev)) = (found.kind, self.prev) {
            if prev.kind == TokenKind::Number
                && prev.span.end == found.span.start
                && d.help.is_none()
            {
                return d.with_help(format!(
                    "a number cannot run into letters: `{}{}` is read as the number `{}` followed by the word `{}`",
                    self.spelled(prev.span),
                    self.spelled(found.span),
                    self.spelled(prev.span),
                    self.spelled(found.span)
                ));
            }
        }
        d
    }

    pub(super) fn error_at(
        &mut self,
        code: Code,
        message: String,
        span: Span,
        label: &str,
        help: Option<String>,
    ) {
        if !self.wants(code.severity) {
            return;
        }
        let mut d = Diagnostic::new(code, message);
        d = self.located(d, span, Some(label.to_string()));
        if let Some(h) = help {
            d = d.with_help(h);
        }
        d = self.with_item_context(d);
        self.emit(d);
    }

    /// Skips to the next token that can start an item, `end`, or the end.
    /// Also stops at a word at the start of a line: that is almost always a
    /// misspelt keyword (`samples 4`), better reported than swallowed.
    pub(super) fn recover(&mut self) {
        loop {
            let t = self.peek();
            match t.kind {
                TokenKind::Eof => return,
                TokenKind::Keyword(k) if starts_item(k) || k == Keyword::End => return,
                TokenKind::Ident if self.starts_line(t.span) => return,
                _ => {
                    self.bump();
                }
            }
        }
    }

    pub(super) fn unexpected_at_item_start(&mut self, t: Token) {
        if !self.wants(Severity::Error) {
            return;
        }
        let inside = self.open.last().map(|o| o.keyword);
        let (code, message, label, help) = match t.kind {
            TokenKind::Ident => {
                let word = self.spelled(t.span);
                let suggestion = suggest(
                    word,
                    Keyword::ALL.iter().map(|k| k.as_str()),
                );
                let help = match suggestion {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => "an item starts with a keyword such as `sphere`, `surface`, `light` or `eyep`; names are only used after a keyword".to_string(),
                };
                (
                    codes::UNKNOWN_KEYWORD,
                    format!("unknown keyword `{word}`"),
                    "not a rayshade keyword".to_string(),
                    Some(help),
                )
            }
            TokenKind::Keyword(k) if is_transform(k) || k == Keyword::Texture => (
                codes::UNEXPECTED_TOKEN,
                format!("`{}` does not follow an object here", k.as_str()),
                "no object to apply this to".to_string(),
                Some("transforms and textures must directly follow the object they apply to (before the next item)".to_string()),
            ),
            TokenKind::Keyword(k) if is_component(k) => (
                codes::UNEXPECTED_TOKEN,
                format!("surface component `{}` outside a surface", k.as_str()),
                "not inside a surface".to_string(),
                Some("components belong to `surface NAME …`, `applysurf …` or directly after a primitive's keyword".to_string()),
            ),
            TokenKind::Keyword(k) => (
                codes::UNEXPECTED_TOKEN,
                format!("keyword `{}` cannot start an item", k.as_str()),
                "unexpected here".to_string(),
                None,
            ),
            TokenKind::Number => (
                codes::UNEXPECTED_TOKEN,
                format!("unexpected number `{}`", self.spelled(t.span)),
                "an item cannot start with a number".to_string(),
                Some("the previous item may have too many numbers, or a keyword is missing".to_string()),
            ),
            TokenKind::Punct(b')') => (
                codes::UNBALANCED_PARENTHESES,
                "unmatched `)`".to_string(),
                "no `(` to close".to_string(),
                None,
            ),
            TokenKind::Path => (
                codes::UNEXPECTED_TOKEN,
                format!("unexpected file name `{}`", self.spelled(t.span)),
                "not expected here".to_string(),
                None,
            ),
            _ => (
                codes::UNEXPECTED_TOKEN,
                format!("unexpected {}", t.describe(self.text)),
                "not expected here".to_string(),
                None,
            ),
        };
        let mut d = Diagnostic::new(code, message);
        d = self.located(d, t.span, Some(label));
        d = self.number_letter_help(d, t);
        if let Some(h) = help {
            if d.help.is_none() {
                d = d.with_help(h);
            }
        }
        if let Some(k) = inside {
            if matches!(t.kind, TokenKind::Ident) {
                d = d.with_note(format!("inside a `{}`", k.as_str()), None);
            }
        }
        self.emit(d);
    }
}
