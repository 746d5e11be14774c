//! Surfaces: the optical properties bound to objects.

use serde::Serialize;

use crate::span::Span;

/// An RGB colour (nominally 0–1 per channel, not clamped).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
}

impl Color {
    pub const BLACK: Color = Color::new(0.0, 0.0, 0.0);

    pub const fn new(r: f64, g: f64, b: f64) -> Color {
        Color { r, g, b }
    }

    pub const fn gray(v: f64) -> Color {
        Color { r: v, g: v, b: v }
    }

    pub fn to_array(self) -> [f64; 3] {
        [self.r, self.g, self.b]
    }
}

/// Index into `Scene::surfaces`; `SurfaceId::DEFAULT` is the default surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(transparent)]
pub struct SurfaceId(pub u32);

impl SurfaceId {
    /// The reference's default surface (white plastic).
    pub const DEFAULT: SurfaceId = SurfaceId(0);
}

/// Where a surface's starting values came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "from", content = "surface")]
pub enum SurfaceOrigin {
    /// The built-in default surface.
    Default,
    /// A bare component list (starts from [`Surface::new_surface`]).
    New,
    /// A copy of another surface (`NAME components…`, `cursurf …`, or a
    /// `surface NEW OLD` definition), then modified.
    CopyOf(SurfaceId),
}

/// A surface with every component filled in.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Surface {
    /// Set for `surface NAME …` definitions.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<Box<str>>,
    pub ambient: Color,
    pub diffuse: Color,
    pub specular: Color,
    pub specpow: f64,
    pub reflect: f64,
    pub transp: f64,
    pub body: Color,
    pub index: f64,
    pub extinct: f64,
    pub translucency: f64,
    pub translu_color: Color,
    /// Phong exponent of transmitted highlights (`translu`'s last number).
    pub translu_exponent: f64,
    pub noshadow: bool,
    pub origin: SurfaceOrigin,
    /// The definition or inline specification.
    pub span: Span,
}

impl Surface {
    /// The surface used when nothing is bound: ambient 0.1, diffuse 0.6,
    /// specular 0.5, specpow 12, transmitted exponent 12, body 1, extinct 1,
    /// index 1 (LANGUAGE.md §10.2).
    pub fn default_surface() -> Surface {
        Surface {
            name: None,
            ambient: Color::gray(0.1),
            diffuse: Color::gray(0.6),
            specular: Color::gray(0.5),
            specpow: 12.0,
            reflect: 0.0,
            transp: 0.0,
            body: Color::gray(1.0),
            index: 1.0,
            extinct: 1.0,
            translucency: 0.0,
            translu_color: Color::BLACK,
            translu_exponent: 12.0,
            noshadow: false,
            origin: SurfaceOrigin::Default,
            span: Span::default(),
        }
    }

    /// The start of a surface built from components: all colours 0 except
    /// body 1, specpow 15, transmitted exponent 15, extinct 1, index 1.
    pub fn new_surface(span: Span) -> Surface {
        Surface {
            name: None,
            ambient: Color::BLACK,
            diffuse: Color::BLACK,
            specular: Color::BLACK,
            specpow: 15.0,
            reflect: 0.0,
            transp: 0.0,
            body: Color::gray(1.0),
            index: 1.0,
            extinct: 1.0,
            translucency: 0.0,
            translu_color: Color::BLACK,
            translu_exponent: 15.0,
            noshadow: false,
            origin: SurfaceOrigin::New,
            span,
        }
    }
}
