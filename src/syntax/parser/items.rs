//! One item: the dispatch on its keyword.

use crate::diagnostic::codes;
use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::{is_primitive, top_level_only};
use super::{Abort, PResult, Sink};

impl<'a> Parser<'a> {
    pub(super) fn item(&mut self, k: Keyword, sink: &mut dyn Sink) {
        if self.fast_lane
            && is_primitive(k)
            && k != Keyword::Heightfield
            && self.ahead_len == 0
            && self.fast_primitive(k, sink)
        {
            return;
        }
        let start = self.peek().span;
        self.item_keyword = Some((k, start));
        let in_aggregate = !self.open.is_empty();
        let result = self.item_inner(k, sink);
        self.item_keyword = None;
        match result {
            Ok(Some(kind)) => {
                let span = Span::new(start.start, self.prev_end.max(start.end));
                if in_aggregate && top_level_only(k) {
                    let inside = self
                        .open
                        .last()
                        .map(|o| o.keyword.as_str())
                        .unwrap_or("list");
                    self.error_at(
                        codes::NOT_ALLOWED_HERE,
                        format!("`{}` is not allowed inside `{}`", k.as_str(), inside),
                        start,
                        "only objects, `surface`, `applysurf` and `name` may appear in an aggregate",
                        Some("move it to the top level of the file (outside every `list`, `grid` and CSG object)".into()),
                    );
                    return;
                }
                sink.item(Item { kind, span });
            }
            Ok(None) => {} // an aggregate was opened
            Err(Abort) => {
                let defines = self.poisoned_name(k, start);
                self.recover();
                self.error_item(start, defines, sink);
            }
        }
    }

    /// After a broken `surface`, `define` or `name` item: the name it was
    /// defining, so later uses are not reported again.
    pub(super) fn poisoned_name(&self, k: Keyword, start: Span) -> Option<(Namespace, Name)> {
        let ns = match k {
            Keyword::Surface => Namespace::Surface,
            Keyword::Define => Namespace::Variable,
            Keyword::Name => Namespace::Object,
            _ => return None,
        };
        // The name is the token right after the keyword, if it was an
        // identifier: re-lex it from the text.
        let rest = self.text.get(start.end as usize..)?;
        let offset = rest.len() - rest.trim_start().len();
        let begin = start.end as usize + offset;
        let bytes = self.text.as_bytes();
        if !bytes.get(begin).is_some_and(u8::is_ascii_alphabetic) {
            return None;
        }
        let mut end = begin + 1;
        while bytes
            .get(end)
            .is_some_and(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
        {
            end += 1;
        }
        let word = &self.text[begin..end];
        if Keyword::from_word(word.as_bytes()).is_some() {
            return None;
        }
        Some((
            ns,
            Name {
                span: Span::new(begin as u32, end as u32),
            },
        ))
    }

    /// Parses one item. `Ok(None)` when an aggregate was opened instead.
    pub(super) fn item_inner(
        &mut self,
        k: Keyword,
        sink: &mut dyn Sink,
    ) -> PResult<Option<ItemKind>> {
        use Keyword as K;
        let kind = match k {
            K::Light => ItemKind::Light(self.light()?),
            K::Surface => {
                self.bump();
                let name = self.name("a surface name")?;
                let surface = if self.at_surface_start() {
                    self.misspelled_component()?;
                    Some(self.surface_spec()?)
                } else {
                    None
                };
                ItemKind::SurfaceDef { name, surface }
            }
            K::Applysurf => {
                self.bump();
                if !self.at_surface_start() {
                    return Err(self.expected("a surface"));
                }
                self.misspelled_component()?;
                ItemKind::ApplySurf(self.surface_spec()?)
            }
            K::Define => {
                self.bump();
                let name = self.name("a variable name")?;
                let value = self.number("the value")?;
                ItemKind::Define { name, value }
            }
            K::Print => {
                self.bump();
                ItemKind::Print(self.number("a value to print")?)
            }
            K::Atmosphere => self.atmosphere()?,
            K::Name => return self.named_item(sink),
            K::List | K::Grid | K::Union | K::Intersect | K::Difference => {
                let start = self.peek().span.start;
                self.open_aggregate(None, start, k, sink)?;
                return Ok(None);
            }
            k if is_primitive(k) || k == K::Object => ItemKind::Instance(self.instance(None, k)?),
            k if top_level_only(k) => self.option(k)?,
            _ => return Err(self.expected("an item")),
        };
        Ok(Some(kind))
    }

    /// `name NAME object`: a named instance or aggregate. `Ok(None)` when
    /// an aggregate was opened.
    fn named_item(&mut self, sink: &mut dyn Sink) -> PResult<Option<ItemKind>> {
        use Keyword as K;
        let kw = self.bump();
        let starts_object = |t: Token| {
            matches!(t.kind, TokenKind::Keyword(k) if is_primitive(k)
                    || matches!(k, K::Object | K::List | K::Grid | K::Union | K::Intersect | K::Difference))
        };
        // `name light sphere …`: the keyword is meant as the name
        // (lowering keeps such an object out, see `place`).
        let name = match self.keyword_as_name("an object name", starts_object) {
            Some(name) => name,
            None => self.name("an object name")?,
        };
        let def = NameDef {
            keyword_span: kw.span,
            name,
        };
        let t = self.peek();
        match t.kind {
            TokenKind::Keyword(k2) if is_primitive(k2) || k2 == K::Object => {
                self.item_keyword = Some((k2, t.span));
                let instance = self.instance(Some(def), k2)?;
                Ok(Some(ItemKind::Instance(instance)))
            }
            TokenKind::Keyword(
                k2 @ (K::List | K::Grid | K::Union | K::Intersect | K::Difference),
            ) => {
                self.item_keyword = Some((k2, t.span));
                self.open_aggregate(Some(def), kw.span.start, k2, sink)?;
                Ok(None)
            }
            _ => Err(self.expected("an object after the name")),
        }
    }
}
