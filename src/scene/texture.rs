//! Textures and mappings.

use glam::DVec3;
use serde::Serialize;

use super::surface::SurfaceId;
use super::transform::Transform;
use super::FileRef;
use crate::span::Span;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MapKind {
    Uv,
    Planar,
    Cylindrical,
    Spherical,
}

/// How (u, v) are obtained for `image` and `stripe`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mapping {
    pub kind: MapKind,
    /// As written: planar `origin vaxis uaxis`; cylindrical and spherical
    /// `origin axis uaxis`. `None` = the defaults (LANGUAGE.md §15.4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vectors: Option<[DVec3; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub span: Option<Span>,
}

impl Mapping {
    /// `map uv`, the default.
    pub fn uv() -> Mapping {
        Mapping {
            kind: MapKind::Uv,
            vectors: None,
            span: None,
        }
    }
}

/// What an image texture modifies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ImageComponent {
    /// Ambient, diffuse and specular together (the default).
    Color,
    Ambient,
    Diffuse,
    Specular,
    Body,
    Reflect,
    Transp,
    Specpow,
    Index,
    Bump,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImageTexture {
    pub file: FileRef,
    pub component: ImageComponent,
    /// `range hi lo`; default 1 0.
    pub range_hi: f64,
    pub range_lo: f64,
    pub smooth: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub textsurf: Option<SurfaceId>,
    /// `tile un vn`; default 0 0 (repeat forever).
    pub tile: [f64; 2],
    pub mapping: Mapping,
}

impl ImageTexture {
    /// An `image` texture of `file` with the reference's defaults for
    /// everything else: range 1 0, not smoothed, no `textsurf`, tiled
    /// forever, uv mapping.
    pub fn new(file: FileRef, component: ImageComponent) -> ImageTexture {
        ImageTexture {
            file,
            component,
            range_hi: 1.0,
            range_lo: 0.0,
            smooth: false,
            textsurf: None,
            tile: [0.0, 0.0],
            mapping: Mapping::uv(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum TextureKind {
    Checker {
        surface: SurfaceId,
    },
    Blotch {
        mix: f64,
        surface: SurfaceId,
    },
    Bump {
        scale: f64,
    },
    Marble {
        #[serde(skip_serializing_if = "Option::is_none")]
        colormap: Option<FileRef>,
    },
    Fbm {
        offset: f64,
        scale: f64,
        h: f64,
        lambda: f64,
        octaves: i32,
        threshold: f64,
        #[serde(skip_serializing_if = "Option::is_none")]
        colormap: Option<FileRef>,
    },
    Fbmbump {
        offset: f64,
        scale: f64,
        h: f64,
        lambda: f64,
        octaves: i32,
    },
    Wood,
    Gloss {
        glossiness: f64,
    },
    Cloud {
        scale: f64,
        h: f64,
        lambda: f64,
        octaves: i32,
        cthresh: f64,
        lthresh: f64,
        transcale: f64,
    },
    Sky {
        scale: f64,
        h: f64,
        lambda: f64,
        octaves: i32,
        cthresh: f64,
        lthresh: f64,
    },
    Stripe {
        surface: SurfaceId,
        width: f64,
        bump: f64,
        mapping: Mapping,
    },
    Windy {
        scale: f64,
        windscale: f64,
        chaoscale: f64,
        bumpscale: f64,
        octaves: i32,
        tscale: f64,
        hscale: f64,
        offset: f64,
    },
    Mount {
        colormap: FileRef,
        turbulence: f64,
        slope: f64,
    },
    Image(Box<ImageTexture>),
}

impl TextureKind {
    pub fn name(&self) -> &'static str {
        match self {
            TextureKind::Checker { .. } => "checker",
            TextureKind::Blotch { .. } => "blotch",
            TextureKind::Bump { .. } => "bump",
            TextureKind::Marble { .. } => "marble",
            TextureKind::Fbm { .. } => "fbm",
            TextureKind::Fbmbump { .. } => "fbmbump",
            TextureKind::Wood => "wood",
            TextureKind::Gloss { .. } => "gloss",
            TextureKind::Cloud { .. } => "cloud",
            TextureKind::Sky { .. } => "sky",
            TextureKind::Stripe { .. } => "stripe",
            TextureKind::Windy { .. } => "windy",
            TextureKind::Mount { .. } => "mount",
            TextureKind::Image(_) => "image",
        }
    }
}

/// A texture attached to a node, with its own transforms.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Texture {
    pub kind: TextureKind,
    /// In written order. The reference reverses the groups of a list that
    /// has a time-varying step (LANGUAGE.md §14); the renderer does that.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    pub transforms: Box<[Transform]>,
    pub span: Span,
}

impl Texture {
    /// An image texture whose file was not found: the front end said so
    /// (RS060) and what becomes of the texture, so writers that drop image
    /// textures do not say it again.
    pub fn image_not_found(&self) -> bool {
        matches!(&self.kind, TextureKind::Image(i) if i.file.resolved.is_none())
    }
}

/// Whether a point lies in an odd cell of the `checker` texture's unit
/// checkerboard (LANGUAGE.md §15.2): the reference sums the three
/// coordinates' cells as C `int`s, `x > 0 ? (int)x : (int)(1 - x)`. The
/// renderer and the baking of textures for export both ask here. Out of
/// `int`'s range the conversion saturates (C leaves it undefined) and the
/// sum wraps, as the reference's does: no coordinate makes it overflow.
pub fn checker_is_odd(p: DVec3) -> bool {
    let cell = |x: f64| (if x > 0.0 { x } else { 1.0 - x }) as i32;
    cell(p.x).wrapping_add(cell(p.y)).wrapping_add(cell(p.z)) % 2 != 0
}
