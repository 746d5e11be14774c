//! The option statements: viewing, rendering and animation settings
//! (LANGUAGE.md §6 and §7).

use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, TokenKind};

use super::cursor::Parser;
use super::{Abort, PResult};

impl Parser<'_> {
    /// An option statement, from its keyword `k` (one of
    /// [`super::keywords::top_level_only`] other than `light`,
    /// `atmosphere`, `define` and `print`).
    pub(super) fn option(&mut self, k: Keyword) -> PResult<ItemKind> {
        use Keyword as K;
        let kw = self.bump();
        Ok(match k {
            K::Eyep => {
                let point = self.vec3("the eye position")?;
                let transforms = self.transforms()?;
                ItemKind::Eyep { point, transforms }
            }
            K::Lookp => ItemKind::Lookp(self.vec3("the look-at point")?),
            K::Up => ItemKind::Up(self.vec3("the up vector")?),
            K::Fov => {
                let mut n = self.numbers_between(kw, 1, 2, "field of view angles")?;
                let vertical = if n.len() == 2 { n.pop() } else { None };
                let horizontal = n.pop().ok_or(Abort)?;
                ItemKind::Fov {
                    horizontal,
                    vertical,
                }
            }
            K::Aperture => ItemKind::Aperture(self.number("the aperture")?),
            K::Focaldist => ItemKind::Focaldist(self.number("the focal distance")?),
            K::Eyesep => ItemKind::Eyesep(self.number("the eye separation")?),
            K::Screen | K::Resolution => {
                let [x, y] = self.numbers_exact::<2>(kw, "x and y resolution")?;
                ItemKind::Screen { x, y }
            }
            K::Window => ItemKind::Window(self.numbers_exact::<4>(kw, "minx maxx miny maxy")?),
            K::Crop => ItemKind::Crop(self.numbers_exact::<4>(kw, "left right bottom top")?),
            K::Sample => {
                let count = self.number("the number of samples")?;
                let jitter = if let Some(s) = self.eat_keyword(K::Jitter) {
                    Some((true, s))
                } else {
                    self.eat_keyword(K::Nojitter).map(|s| (false, s))
                };
                ItemKind::Sample { count, jitter }
            }
            K::Filter => {
                let t = self.peek();
                let gauss = match t.kind {
                    TokenKind::Keyword(K::Box) => false,
                    TokenKind::Keyword(K::Gauss) => true,
                    _ => return Err(self.expected("`box` or `gauss`")),
                };
                self.bump();
                let width = if self.peek().starts_number() {
                    Some(self.number("the filter width")?)
                } else {
                    None
                };
                ItemKind::Filter {
                    gauss,
                    keyword_span: t.span,
                    width,
                }
            }
            K::Contrast => ItemKind::Contrast(self.vec3("the contrast thresholds")?),
            K::Cutoff => ItemKind::Cutoff(self.intensity(kw, "cutoff")?),
            K::Maxdepth => ItemKind::Maxdepth(self.number("the maximum ray depth")?),
            K::Background => ItemKind::Background(self.vec3("the background colour")?),
            K::Outfile => ItemKind::Outfile(self.file_name("an output file name")?),
            K::Report => {
                let verbose = self.eat_keyword(K::Verbose);
                let quiet = self.eat_keyword(K::Quiet);
                let frequency = if self.peek().starts_number() {
                    Some(self.number("the report frequency")?)
                } else {
                    None
                };
                let file = if matches!(self.peek().kind, TokenKind::Ident | TokenKind::Path) {
                    Some(self.file_name("a report file name")?)
                } else {
                    None
                };
                ItemKind::Report {
                    verbose,
                    quiet,
                    frequency,
                    file,
                }
            }
            K::Shadowtransp => ItemKind::Shadowtransp,
            K::Frames => ItemKind::Frames(self.number("the number of frames")?),
            K::Starttime => ItemKind::Starttime(self.number("the start time")?),
            K::Shutter => ItemKind::Shutter(self.number("the shutter time")?),
            K::Framelength => ItemKind::Framelength(self.number("the frame length")?),
            _ => return Err(self.expected("an item")),
        })
    }
}
