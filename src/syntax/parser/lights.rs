//! `light` items.

use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, TokenKind};

use super::cursor::Parser;
use super::{Abort, PResult};

impl<'a> Parser<'a> {
    pub(super) fn light(&mut self) -> PResult<Light> {
        use Keyword as K;
        let kw = self.bump();
        let intensity = self.intensity(kw, "light intensity")?;
        let t = self.peek();
        let kind = match t.kind {
            TokenKind::Keyword(K::Ambient) => {
                self.bump();
                return Ok(Light {
                    intensity,
                    kind: LightKind::Ambient,
                    keyword_span: t.span,
                    noshadow: None,
                });
            }
            TokenKind::Keyword(K::Point) => {
                let k = self.bump();
                let [x, y, z] = self.numbers_exact::<3>(k, "the light position")?;
                LightKind::Point([x, y, z])
            }
            TokenKind::Keyword(K::Directional) => {
                let k = self.bump();
                let [x, y, z] = self.numbers_exact::<3>(k, "the direction toward the light")?;
                LightKind::Directional([x, y, z])
            }
            TokenKind::Keyword(K::Extended) => {
                let k = self.bump();
                let [r, x, y, z] = self.numbers_exact::<4>(k, "radius and position")?;
                LightKind::Extended {
                    radius: r,
                    position: [x, y, z],
                }
            }
            TokenKind::Keyword(K::Spot) => {
                let k = self.bump();
                let n = self.numbers_greedy();
                if n.len() != 7 && n.len() != 9 {
                    self.arity_error(
                        k,
                        &n,
                        "7 numbers (position, aim point, exponent) or 9 (… inner outer angles)",
                    );
                    return Err(Abort);
                }
                let mut it = n.into_iter();
                let mut next = || it.next().ok_or(Abort);
                let position = [next()?, next()?, next()?];
                let at = [next()?, next()?, next()?];
                let coef = next()?;
                let angles = match (next(), next()) {
                    (Ok(a), Ok(b)) => Some((a, b)),
                    _ => None,
                };
                LightKind::Spot {
                    position,
                    at,
                    coef,
                    angles,
                }
            }
            TokenKind::Keyword(K::Area) => {
                let k = self.bump();
                let [a, b, c, d, e, f, us, g, h, i, vs] = self.numbers_exact::<11>(
                    k,
                    "corner, u end point, u samples, v end point, v samples",
                )?;
                LightKind::Area {
                    corner: [a, b, c],
                    u_end: [d, e, f],
                    u_samples: us,
                    v_end: [g, h, i],
                    v_samples: vs,
                }
            }
            _ => return Err(self.expected(
                "a light kind (`ambient`, `point`, `directional`, `extended`, `spot` or `area`)",
            )),
        };
        let noshadow = self.eat_keyword(K::Noshadow);
        Ok(Light {
            intensity,
            kind,
            keyword_span: t.span,
            noshadow,
        })
    }
}
