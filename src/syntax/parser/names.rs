//! Names and file names (and keywords written where a name belongs).

use crate::diagnostic::codes;
use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::starts_item;
use super::{Abort, PResult};

impl<'a> Parser<'a> {
    /// An item keyword on the line of the word before it, where a name is
    /// expected and `then` accepts the token after it, is a keyword meant
    /// as a name: reported as that (RS017) and consumed as the name, where
    /// [`Parser::name`] would take it for the next item, which then misses
    /// its own arguments: two errors for one mistake.
    pub(super) fn keyword_as_name(
        &mut self,
        what: &str,
        then: impl Fn(Token) -> bool,
    ) -> Option<Name> {
        let t = self.peek();
        let TokenKind::Keyword(k) = t.kind else {
            return None;
        };
        if !(starts_item(k) || k == Keyword::End)
            || self.starts_line(t.span)
            || !then(self.peek_n(1))
        {
            return None;
        }
        self.reserved_word(k, t.span, what);
        self.bump();
        Some(Name { span: t.span })
    }

    pub(super) fn reserved_word(&mut self, k: Keyword, span: Span, what: &str) {
        self.error_at(
            codes::KEYWORD_AS_NAME,
            format!("`{}` is a reserved word and cannot be {what}", k.as_str()),
            span,
            "reserved word",
            Some(format!(
                "rayshade's keywords can never be names; try `{}_1` or another word",
                k.as_str()
            )),
        );
    }

    pub(super) fn name(&mut self, what: &str) -> PResult<Name> {
        let t = self.peek();
        match t.kind {
            TokenKind::Ident => {
                self.bump();
                Ok(Name { span: t.span })
            }
            TokenKind::Keyword(k) if !(starts_item(k) || k == Keyword::End) => {
                self.reserved_word(k, t.span, what);
                Err(Abort)
            }
            _ => Err(self.expected(what)),
        }
    }

    pub(super) fn file_name(&mut self, what: &str) -> PResult<FileName> {
        let t = self.peek();
        match t.kind {
            TokenKind::Ident | TokenKind::Path => {
                self.bump();
                Ok(FileName {
                    span: t.span,
                    is_path: t.kind == TokenKind::Path,
                })
            }
            _ => {
                let a = self.expected(what);
                if let Some(last) = self.diags.last_mut() {
                    if last.help.is_none()
                        || last
                            .help
                            .as_deref()
                            .is_some_and(|h| h.starts_with("syntax"))
                    {
                        last.help = Some("a file name is a bare word or path (`planet.map`, `./maps/x.hf`); a name starting with a digit or containing spaces cannot be written".into());
                    }
                }
                Err(a)
            }
        }
    }
}
