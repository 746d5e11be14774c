//! `atmosphere` items and their effects.

use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, TokenKind};

use super::cursor::Parser;
use super::PResult;

impl<'a> Parser<'a> {
    pub(super) fn atmosphere(&mut self) -> PResult<ItemKind> {
        use Keyword as K;
        self.bump();
        let index = if self.peek().starts_number() {
            Some(self.number("the index of refraction")?)
        } else {
            None
        };
        let mut effects = Vec::new();
        loop {
            let t = self.peek();
            let kind = match t.kind {
                TokenKind::Keyword(K::Fog) => {
                    let k = self.bump();
                    let [r, g, b, tr, tg, tb] =
                        self.numbers_exact::<6>(k, "colour and thinness")?;
                    EffectKind::Fog {
                        color: [r, g, b],
                        thinness: [tr, tg, tb],
                    }
                }
                TokenKind::Keyword(K::Mist) => {
                    let k = self.bump();
                    let [r, g, b, tr, tg, tb, zero, scale] =
                        self.numbers_exact::<8>(k, "colour, thinness, zero and scale")?;
                    EffectKind::Mist {
                        color: [r, g, b],
                        thinness: [tr, tg, tb],
                        zero,
                        scale,
                    }
                }
                TokenKind::Keyword(K::Fogdeck) => {
                    let k = self.bump();
                    let [alt, off, sx, sy, sz, chaos, oct, r, g, b, tr, tg, tb] = self
                        .numbers_exact::<13>(
                        k,
                        "altitude, offset, scale vector, chaos scale, octaves, colour, thinness",
                    )?;
                    EffectKind::Fogdeck {
                        altitude: alt,
                        offset: off,
                        scale: [sx, sy, sz],
                        chaoscale: chaos,
                        octaves: oct,
                        color: [r, g, b],
                        thinness: [tr, tg, tb],
                    }
                }
                _ => break,
            };
            effects.push(Effect {
                kind,
                span: Span::new(t.span.start, self.prev_end),
            });
        }
        Ok(ItemKind::Atmosphere { index, effects })
    }
}
