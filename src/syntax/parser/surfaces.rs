//! Surfaces and their components.

use crate::diagnostic::{codes, Diagnostic, Severity};
use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::is_component;
use super::{suggest, Abort, PResult};

impl<'a> Parser<'a> {
    pub(super) fn at_surface_start(&mut self) -> bool {
        match self.peek().kind {
            TokenKind::Ident => true,
            TokenKind::Keyword(Keyword::Cursurf) => true,
            TokenKind::Keyword(k) => is_component(k),
            _ => false,
        }
    }

    /// In a surface definition or `applysurf`, a name followed by a number
    /// is not a base surface (a base is followed by components or nothing)
    /// but a misspelt component: `surface red difuse 1 0 0`. Reported as
    /// that, once, rather than as an undefined surface `difuse` and then an
    /// unexpected number.
    pub(super) fn misspelled_component(&mut self) -> PResult<()> {
        let t = self.peek();
        if t.kind != TokenKind::Ident || !self.peek_n(1).starts_number() {
            return Ok(());
        }
        if self.wants(Severity::Error) {
            let word = self.spelled(t.span).to_string();
            let components = Keyword::ALL.iter().filter(|k| is_component(**k));
            let help = match suggest(&word, components.clone().map(|k| k.as_str())) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!(
                    "a surface is made of components: {}",
                    components
                        .map(|k| format!("`{}`", k.as_str()))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            };
            let d = Diagnostic::new(
                codes::UNKNOWN_KEYWORD,
                format!("unknown surface component `{word}`"),
            )
            .with_help(help);
            let d = self.located(d, t.span, Some("not a surface component".into()));
            self.emit(d);
        }
        // Consumed, so that recovery does not take it for a misspelt item
        // keyword (a word at the start of a line) and report it again.
        self.bump();
        Err(Abort)
    }

    pub(super) fn surface_spec(&mut self) -> PResult<SurfaceSpec> {
        let t = self.peek();
        let base = match t.kind {
            TokenKind::Ident => {
                self.bump();
                SurfaceBase::Named(Name { span: t.span })
            }
            TokenKind::Keyword(Keyword::Cursurf) => {
                self.bump();
                SurfaceBase::Cursurf(t.span)
            }
            _ => SurfaceBase::New,
        };
        let mut components = Vec::new();
        loop {
            let c = self.peek();
            match c.kind {
                TokenKind::Keyword(k) if is_component(k) => components.push(self.component(k)?),
                _ => break,
            }
        }
        if matches!(base, SurfaceBase::New) && components.is_empty() {
            return Err(self.expected("a surface"));
        }
        Ok(SurfaceSpec {
            base,
            components,
            span: Span::new(t.span.start, self.prev_end),
        })
    }

    pub(super) fn component(&mut self, k: Keyword) -> PResult<Component> {
        use Keyword as K;
        let kw = self.bump();
        let saved = self.item_keyword;
        let kind = match k.canonical() {
            K::Ambient => ComponentKind::Ambient(self.color_of(kw, "ambient colour")?),
            K::Diffuse => ComponentKind::Diffuse(self.color_of(kw, "diffuse colour")?),
            K::Specular => ComponentKind::Specular(self.color_of(kw, "specular colour")?),
            K::Body => ComponentKind::Body(self.color_of(kw, "body colour")?),
            K::Specpow => ComponentKind::Specpow(self.one_of(kw, "Phong exponent")?),
            K::Extinct => ComponentKind::Extinct(self.one_of(kw, "extinction")?),
            K::Reflect => ComponentKind::Reflect(self.one_of(kw, "reflectivity")?),
            K::Transp => ComponentKind::Transp(self.one_of(kw, "transparency")?),
            K::Index => ComponentKind::Index(self.one_of(kw, "index of refraction")?),
            K::Translu => {
                let [strength, r, g, b, exponent] =
                    self.numbers_take::<5>(kw, "strength, colour and exponent")?;
                ComponentKind::Translu {
                    strength,
                    color: [r, g, b],
                    exponent,
                }
            }
            _ => ComponentKind::Noshadow,
        };
        self.item_keyword = saved;
        Ok(Component {
            kind,
            keyword: k,
            keyword_span: kw.span,
            span: Span::new(kw.span.start, self.prev_end),
        })
    }

    pub(super) fn color_of(&mut self, kw: Token, what: &str) -> PResult<Vec3> {
        self.numbers_take::<3>(kw, what)
    }

    pub(super) fn one_of(&mut self, kw: Token, what: &str) -> PResult<Expr> {
        let [e] = self.numbers_take::<1>(kw, what)?;
        Ok(e)
    }
}
