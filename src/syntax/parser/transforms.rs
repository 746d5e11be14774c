//! Transforms after an object, texture or the eye point.

use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::{is_transform, starts_item};
use super::{Abort, PResult};

impl<'a> Parser<'a> {
    pub(super) fn transforms(&mut self) -> PResult<Vec<Transform>> {
        let mut out = Vec::new();
        loop {
            let t = self.peek();
            match t.kind {
                TokenKind::Keyword(k) if is_transform(k) => match self.transform(k) {
                    Ok(tr) => out.push(tr),
                    Err(Abort) => {
                        // Skip to the next transform, texture or item.
                        loop {
                            let n = self.peek();
                            match n.kind {
                                TokenKind::Eof => break,
                                TokenKind::Keyword(k)
                                    if starts_item(k)
                                        || k == Keyword::End
                                        || k == Keyword::Texture
                                        || is_transform(k) =>
                                {
                                    break
                                }
                                _ => {
                                    self.bump();
                                }
                            }
                        }
                    }
                },
                _ => return Ok(out),
            }
        }
    }

    pub(super) fn transform(&mut self, k: Keyword) -> PResult<Transform> {
        let kw = self.bump();
        let saved = self.item_keyword.replace((k, kw.span));
        let result = self.transform_args(k, kw);
        self.item_keyword = saved;
        let kind = result?;
        Ok(Transform {
            kind,
            span: Span::new(kw.span.start, self.prev_end),
        })
    }

    pub(super) fn transform_args(&mut self, k: Keyword, kw: Token) -> PResult<TransformKind> {
        Ok(match k {
            Keyword::Translate => {
                let [x, y, z] = self.numbers_exact::<3>(kw, "dx dy dz")?;
                TransformKind::Translate([x, y, z])
            }
            Keyword::Scale => {
                let [x, y, z] = self.numbers_exact::<3>(kw, "sx sy sz")?;
                TransformKind::Scale([x, y, z])
            }
            Keyword::Rotate => {
                let [x, y, z, d] = self.numbers_exact::<4>(kw, "axis and angle in degrees")?;
                TransformKind::Rotate {
                    axis: [x, y, z],
                    degrees: d,
                }
            }
            _ => {
                let n = self.numbers_greedy();
                if n.len() != 9 && n.len() != 12 {
                    self.arity_error(
                        kw,
                        &n,
                        "9 numbers (a 3 × 3 matrix) or 12 (matrix and translation)",
                    );
                    return Err(Abort);
                }
                let mut it = n.into_iter();
                let mut next3 = || -> PResult<Vec3> {
                    Ok([
                        it.next().ok_or(Abort)?,
                        it.next().ok_or(Abort)?,
                        it.next().ok_or(Abort)?,
                    ])
                };
                let rows = [next3()?, next3()?, next3()?];
                let translate = next3().ok();
                TransformKind::Matrix {
                    rows: Box::new(rows),
                    translate,
                }
            }
        })
    }
}
