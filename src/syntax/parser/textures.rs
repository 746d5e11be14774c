//! Textures and their mappings.

use crate::diagnostic::{codes, Diagnostic, Severity};
use crate::span::Span;
use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, TokenKind};

use super::cursor::Parser;
use super::{suggest, Abort, PResult};

impl<'a> Parser<'a> {
    pub(super) fn texture(&mut self) -> PResult<Texture> {
        let tex_kw = self.bump();
        let saved = self.item_keyword.replace((Keyword::Texture, tex_kw.span));
        let result = self.texture_kind();
        self.item_keyword = saved;
        let kind = result?;
        let transforms = self.transforms()?;
        Ok(Texture {
            kind,
            keyword_span: tex_kw.span,
            transforms,
            span: Span::new(tex_kw.span.start, self.prev_end),
        })
    }

    pub(super) fn texture_kind(&mut self) -> PResult<TextureKind> {
        use Keyword as K;
        let t = self.peek();
        let TokenKind::Keyword(k) = t.kind else {
            return Err(self.texture_kind_expected());
        };
        let kind = match k {
            K::Checker => {
                self.bump();
                if !self.at_surface_start() {
                    return Err(self.expected("the surface of the odd checks"));
                }
                TextureKind::Checker(self.surface_spec()?)
            }
            K::Blotch => {
                let kw = self.bump();
                let [mix] = self.numbers_exact::<1>(kw, "the mix value")?;
                if !self.at_surface_start() {
                    return Err(self.expected("the blotch surface"));
                }
                TextureKind::Blotch {
                    mix,
                    surface: self.surface_spec()?,
                }
            }
            K::Bump => {
                let kw = self.bump();
                let [scale] = self.numbers_exact::<1>(kw, "the bump scale")?;
                TextureKind::Bump(scale)
            }
            K::Marble => {
                self.bump();
                let colormap = self.optional_colormap()?;
                TextureKind::Marble(colormap)
            }
            K::Fbm => {
                let kw = self.bump();
                let [offset, scale, h, lambda, octaves, threshold] =
                    self.numbers_exact::<6>(kw, "offset scale H lambda octaves threshold")?;
                let colormap = self.optional_colormap()?;
                TextureKind::Fbm {
                    offset,
                    scale,
                    h,
                    lambda,
                    octaves,
                    threshold,
                    colormap,
                }
            }
            K::Fbmbump => {
                let kw = self.bump();
                let [offset, scale, h, lambda, octaves] =
                    self.numbers_exact::<5>(kw, "offset scale H lambda octaves")?;
                TextureKind::Fbmbump {
                    offset,
                    scale,
                    h,
                    lambda,
                    octaves,
                }
            }
            K::Wood => {
                self.bump();
                TextureKind::Wood
            }
            K::Gloss => {
                let kw = self.bump();
                let [g] = self.numbers_exact::<1>(kw, "the glossiness")?;
                TextureKind::Gloss(g)
            }
            K::Cloud => {
                let kw = self.bump();
                let [scale, h, lambda, octaves, cthresh, lthresh, transcale] = self
                    .numbers_exact::<7>(kw, "scale H lambda octaves cthresh lthresh transcale")?;
                TextureKind::Cloud {
                    scale,
                    h,
                    lambda,
                    octaves,
                    cthresh,
                    lthresh,
                    transcale,
                }
            }
            K::Sky => {
                let kw = self.bump();
                let [scale, h, lambda, octaves, cthresh, lthresh] =
                    self.numbers_exact::<6>(kw, "scale H lambda octaves cthresh lthresh")?;
                TextureKind::Sky {
                    scale,
                    h,
                    lambda,
                    octaves,
                    cthresh,
                    lthresh,
                }
            }
            K::Stripe => self.stripe_texture()?,
            K::Windy => {
                let kw = self.bump();
                let [scale, windscale, chaoscale, bumpscale, octaves, tscale, hscale, offset] =
                    self.numbers_exact::<8>(
                        kw,
                        "scale windscale chaoscale bumpscale octaves tscale hscale offset",
                    )?;
                TextureKind::Windy {
                    scale,
                    windscale,
                    chaoscale,
                    bumpscale,
                    octaves,
                    tscale,
                    hscale,
                    offset,
                }
            }
            K::Mount => {
                let kw = self.bump();
                let colormap = self.file_name("a colormap file")?;
                let [turbulence, slope] = self.numbers_exact::<2>(kw, "turbulence and slope")?;
                TextureKind::Mount {
                    colormap,
                    turbulence,
                    slope,
                }
            }
            K::Image => self.image_texture()?,
            _ => return Err(self.texture_kind_expected()),
        };
        Ok(kind)
    }

    pub(super) fn texture_kind_expected(&mut self) -> Abort {
        let t = self.peek();
        if t.kind == TokenKind::Ident {
            let word = self.spelled(t.span).to_string();
            let kinds = [
                "checker", "blotch", "bump", "marble", "fbm", "fbmbump", "wood", "gloss", "cloud",
                "sky", "stripe", "windy", "mount", "image",
            ];
            if self.wants(Severity::Error) {
                let mut d =
                    Diagnostic::new(codes::UNKNOWN_KEYWORD, format!("unknown texture `{word}`"));
                d = self.located(d, t.span, Some("not a texture kind".into()));
                d = d.with_help(match suggest(&word, kinds) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => format!("textures are: {}", kinds.join(", ")),
                });
                self.emit(d);
            }
            return Abort;
        }
        self.expected("a texture kind (checker, blotch, bump, marble, fbm, fbmbump, wood, gloss, cloud, sky, stripe, windy, mount or image)")
    }

    pub(super) fn mapping(&mut self) -> PResult<Mapping> {
        use Keyword as K;
        let map_kw = self.bump();
        let t = self.peek();
        let kind = match t.kind {
            TokenKind::Keyword(K::Uv) => MapKind::Uv,
            TokenKind::Keyword(K::Planar) => MapKind::Planar,
            TokenKind::Keyword(K::Cylindrical) => MapKind::Cylindrical,
            TokenKind::Keyword(K::Spherical) => MapKind::Spherical,
            _ => return Err(self.expected("`uv`, `planar`, `cylindrical` or `spherical`")),
        };
        let kw = self.bump();
        let vectors = if kind != MapKind::Uv && self.peek().starts_number() {
            let [a, b, c, d, e, f, g, h, i] = self.numbers_exact::<9>(kw, "origin and two axes")?;
            Some(Box::new([[a, b, c], [d, e, f], [g, h, i]]))
        } else {
            None
        };
        Ok(Mapping {
            kind,
            vectors,
            span: Span::new(map_kw.span.start, self.prev_end),
        })
    }

    /// `image FILE` and its options.
    fn image_texture(&mut self) -> PResult<TextureKind> {
        self.bump();
        let file = self.file_name("an image file name")?;
        let mut options = Vec::new();
        while let Some(option) = self.image_option()? {
            options.push(option);
        }
        Ok(TextureKind::Image { file, options })
    }

    /// The next option of an `image` texture, if one follows.
    fn image_option(&mut self) -> PResult<Option<ImageOption>> {
        use Keyword as K;
        let o = self.peek();
        Ok(Some(match o.kind {
            TokenKind::Keyword(K::Component) => {
                self.bump();
                let c = self.peek();
                match c.kind {
                    TokenKind::Keyword(
                        ck @ (K::Ambient
                        | K::Diffuse
                        | K::Specular
                        | K::Body
                        | K::Reflect
                        | K::Reflective
                        | K::Transp
                        | K::Transparent
                        | K::Specpow
                        | K::Bump
                        | K::Index),
                    ) => {
                        self.bump();
                        ImageOption::Component(ck, c.span)
                    }
                    _ => {
                        return Err(self.expected(
                            "a component (ambient, diffuse, specular, body, reflect, transp, specpow, index or bump)",
                        ))
                    }
                }
            }
            TokenKind::Keyword(K::Tile) => {
                let kw = self.bump();
                let [u, v] = self.numbers_exact::<2>(kw, "u and v tiling")?;
                ImageOption::Tile(u, v)
            }
            TokenKind::Keyword(K::Textsurf) => {
                self.bump();
                if !self.at_surface_start() {
                    return Err(self.expected("a surface"));
                }
                ImageOption::Textsurf(self.surface_spec()?)
            }
            TokenKind::Keyword(K::Range) => {
                let kw = self.bump();
                let [hi, lo] = self.numbers_exact::<2>(kw, "high and low")?;
                ImageOption::Range(hi, lo)
            }
            TokenKind::Keyword(K::Smooth) => {
                self.bump();
                ImageOption::Smooth(o.span)
            }
            TokenKind::Keyword(K::Map) => ImageOption::Map(self.mapping()?),
            _ => return Ok(None),
        }))
    }

    /// `stripe SURFACE width bump [map …]`.
    fn stripe_texture(&mut self) -> PResult<TextureKind> {
        use Keyword as K;
        let kw = self.bump();
        if !self.at_surface_start() {
            return Err(self.expected("the stripe surface"));
        }
        let surface = self.surface_spec()?;
        let [width, bump] = self.numbers_exact::<2>(kw, "width and bump")?;
        let mapping = if self.at_keyword(K::Map) {
            Some(self.mapping()?)
        } else {
            None
        };
        Ok(TextureKind::Stripe {
            surface,
            width,
            bump,
            mapping,
        })
    }

    /// The colormap file that may follow `marble` or `fbm`.
    fn optional_colormap(&mut self) -> PResult<Option<FileName>> {
        Ok(
            if matches!(self.peek().kind, TokenKind::Ident | TokenKind::Path) {
                Some(self.file_name("a colormap file")?)
            } else {
                None
            },
        )
    }
}
