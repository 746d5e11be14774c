//! The syntax tree of a rayshade scene.
//!
//! Every node keeps its [`Span`] in the unit text, and names are spans too
//! (their text is a slice of the unit text), so the tree costs no string
//! allocation. The parser does not build the whole tree itself: it emits
//! items to a [`Sink`](super::parser::Sink) as soon as they are complete,
//! with aggregates announced by `begin_aggregate`/`end_aggregate`. Lowering
//! consumes the events directly (a million spheres never exist as a tree);
//! [`TreeBuilder`](super::parser::TreeBuilder) assembles a [`File`] for
//! tools that want one.
//!
//! The tree is syntactic: numbers are not evaluated, names are not resolved,
//! optional parts are `Option`s exactly as written. After a syntax error the
//! parser emits [`ItemKind::Error`] or [`ExprKind::Error`] placeholders and
//! carries on.

use crate::span::Span;
use crate::syntax::token::Keyword;

/// A name as written: an identifier token. Its text is `&text[span]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Name {
    pub span: Span,
}

/// A file name: an identifier or a path token.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FileName {
    pub span: Span,
    /// True for a PATH token (`./x.map`, `/usr/img/a.rle`), false for a plain
    /// word (`planet.map`).
    pub is_path: bool,
}

/// An expression in a number position. Outside parentheses it is an
/// optionally signed number; inside, the full expression language.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnaryOp {
    Neg,
    Plus,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    /// `%`: both sides truncated to integers, C remainder.
    Rem,
    /// `^`: C `pow`, right-associative, binds tighter than unary minus.
    Pow,
}

impl BinaryOp {
    pub fn as_str(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Rem => "%",
            BinaryOp::Pow => "^",
        }
    }
}

/// `name(arg, …)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Call {
    pub name: Name,
    pub args: Vec<Expr>,
}

/// Kept to 16 bytes (an [`Expr`] is 24): a million spheres are four million
/// expressions moving through the parser.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number token. Outside parentheses a sign written before it is
    /// folded in (`- 3` is `Number(-3.0)` with the span covering both);
    /// inside parentheses signs are [`ExprKind::Unary`] operators.
    Number(f64),
    /// An identifier inside parentheses: a variable or predefined constant.
    Var(Name),
    /// `name(arg, …)`.
    Call(Box<Call>),
    Unary {
        op: UnaryOp,
        operand: Box<Expr>,
    },
    /// `operands[0] op operands[1]`.
    Binary {
        op: BinaryOp,
        operands: Box<[Expr; 2]>,
    },
    /// `( expr )`; the span includes the parentheses.
    Paren(Box<Expr>),
    /// Placeholder for an expression with a syntax error (already reported).
    Error,
}

const _: () = assert!(std::mem::size_of::<Expr>() == 24);

impl Expr {
    pub fn error(span: Span) -> Expr {
        Expr {
            kind: ExprKind::Error,
            span,
        }
    }

    /// True if this expression, or any part of it, is an error placeholder.
    pub fn has_error(&self) -> bool {
        match &self.kind {
            ExprKind::Error => true,
            ExprKind::Number(_) | ExprKind::Var(_) => false,
            ExprKind::Call(call) => call.args.iter().any(Expr::has_error),
            ExprKind::Unary { operand, .. } => operand.has_error(),
            ExprKind::Binary { operands, .. } => operands.iter().any(Expr::has_error),
            ExprKind::Paren(e) => e.has_error(),
        }
    }
}

/// Three numbers: a point, vector or colour.
pub type Vec3 = [Expr; 3];

/// Light intensity or `cutoff`: one number (grey) or three.
#[derive(Clone, Debug, PartialEq)]
pub enum Intensity {
    Gray(Expr),
    Rgb(Vec3),
}

// ---------------------------------------------------------------- surfaces

/// What a surface specification starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceBase {
    /// A bare component list: a new surface from the "new surface" defaults.
    New,
    /// `NAME {component}`: a defined surface (shared if no components follow,
    /// else a modified copy).
    Named(Name),
    /// `cursurf {component}`; the span is the keyword's.
    Cursurf(Span),
}

/// A surface written inline: `red`, `cursurf specular 1 1 1`,
/// `diffuse .8 0 0 ambient .1 0 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceSpec {
    pub base: SurfaceBase,
    pub components: Vec<Component>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    pub kind: ComponentKind,
    /// The keyword as written (aliases kept, e.g. `reflective`).
    pub keyword: Keyword,
    pub keyword_span: Span,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ComponentKind {
    Ambient(Vec3),
    Diffuse(Vec3),
    Specular(Vec3),
    Specpow(Expr),
    Body(Vec3),
    Extinct(Expr),
    Reflect(Expr),
    Transp(Expr),
    Index(Expr),
    Translu {
        strength: Expr,
        color: Vec3,
        exponent: Expr,
    },
    Noshadow,
}

// ---------------------------------------------------------------- items

/// One top-level or aggregate-level item.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    pub kind: ItemKind,
    /// From the first token to the last token of the item.
    pub span: Span,
}

/// Which namespace a name belongs to (for error placeholders that should
/// still define their name, so that later uses do not cascade).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Namespace {
    Variable,
    Surface,
    Object,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    // viewing
    Eyep {
        point: Vec3,
        /// Parsed and ignored by the reference.
        transforms: Vec<Transform>,
    },
    Lookp(Vec3),
    Up(Vec3),
    Fov {
        horizontal: Expr,
        vertical: Option<Expr>,
    },
    Aperture(Expr),
    Focaldist(Expr),
    Eyesep(Expr),
    // image and quality options
    /// `screen` or `resolution`.
    Screen {
        x: Expr,
        y: Expr,
    },
    Window([Expr; 4]),
    Crop([Expr; 4]),
    Sample {
        count: Expr,
        /// `jitter` (true) or `nojitter` (false), with its span.
        jitter: Option<(bool, Span)>,
    },
    Filter {
        gauss: bool,
        keyword_span: Span,
        width: Option<Expr>,
    },
    Contrast(Vec3),
    Cutoff(Intensity),
    Maxdepth(Expr),
    Background(Vec3),
    Outfile(FileName),
    Report {
        verbose: Option<Span>,
        quiet: Option<Span>,
        frequency: Option<Expr>,
        file: Option<FileName>,
    },
    Shadowtransp,
    // animation
    Frames(Expr),
    Starttime(Expr),
    Shutter(Expr),
    Framelength(Expr),
    // lights
    Light(Light),
    // surfaces
    SurfaceDef {
        name: Name,
        surface: Option<SurfaceSpec>,
    },
    ApplySurf(SurfaceSpec),
    // objects
    Instance(Instance),
    // medium
    Atmosphere {
        index: Option<Expr>,
        effects: Vec<Effect>,
    },
    // expressions
    Define {
        name: Name,
        value: Expr,
    },
    Print(Expr),
    /// A syntax error (already reported). If the broken item was defining a
    /// name, it is kept so that later uses of the name are not reported too.
    Error {
        defines: Option<(Namespace, Name)>,
    },
}

// ---------------------------------------------------------------- lights

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub intensity: Intensity,
    pub kind: LightKind,
    pub keyword_span: Span,
    /// The `noshadow` suffix.
    pub noshadow: Option<Span>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    Ambient,
    Point(Vec3),
    Directional(Vec3),
    Extended {
        radius: Expr,
        position: Vec3,
    },
    Spot {
        position: Vec3,
        at: Vec3,
        coef: Expr,
        /// `inner outer` half-angles in degrees.
        angles: Option<(Expr, Expr)>,
    },
    Area {
        corner: Vec3,
        u_end: Vec3,
        u_samples: Expr,
        v_end: Vec3,
        v_samples: Expr,
    },
}

// ---------------------------------------------------------------- atmosphere

#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    pub kind: EffectKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum EffectKind {
    Fog {
        color: Vec3,
        thinness: Vec3,
    },
    Mist {
        color: Vec3,
        thinness: Vec3,
        zero: Expr,
        scale: Expr,
    },
    Fogdeck {
        altitude: Expr,
        offset: Expr,
        scale: Vec3,
        chaoscale: Expr,
        octaves: Expr,
        color: Vec3,
        thinness: Vec3,
    },
}

// ---------------------------------------------------------------- objects

/// `name IDENT` in front of an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NameDef {
    pub keyword_span: Span,
    pub name: Name,
}

/// An object with its transforms and textures, possibly named.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    pub name: Option<NameDef>,
    pub object: Object,
    pub transforms: Vec<Transform>,
    pub textures: Vec<Texture>,
}

// Items are transient (lowering consumes each as it is parsed), so the size
// difference costs a memcpy; boxing would cost an allocation per primitive.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Object {
    Primitive(Primitive),
    /// `object [Surface] NAME`.
    Reference {
        keyword_span: Span,
        surface: Option<SurfaceSpec>,
        name: Name,
    },
    /// Only in trees assembled by `TreeBuilder`; the parser announces
    /// aggregates with `begin_aggregate`/`end_aggregate` instead.
    Aggregate(Box<Aggregate>),
}

#[derive(Clone, Debug, PartialEq)]
pub enum AggregateKind {
    List,
    Grid([Expr; 3]),
    Union,
    Intersect,
    Difference,
}

impl AggregateKind {
    pub fn keyword(&self) -> &'static str {
        match self {
            AggregateKind::List => "list",
            AggregateKind::Grid(_) => "grid",
            AggregateKind::Union => "union",
            AggregateKind::Intersect => "intersect",
            AggregateKind::Difference => "difference",
        }
    }

    pub fn is_csg(&self) -> bool {
        matches!(
            self,
            AggregateKind::Union | AggregateKind::Intersect | AggregateKind::Difference
        )
    }
}

/// The start of an aggregate: `[name N] list`, `grid 3 3 3`, `union`, …
#[derive(Clone, Debug, PartialEq)]
pub struct AggregateHead {
    pub name: Option<NameDef>,
    pub kind: AggregateKind,
    pub keyword_span: Span,
    /// From `name` (or the keyword) to the end of the grid sizes.
    pub span: Span,
}

/// The end of an aggregate: `end` and the instance's transforms and textures.
#[derive(Clone, Debug, PartialEq)]
pub struct AggregateTail {
    /// The `end` keyword; `None` if the file ended first (already reported).
    pub end_span: Option<Span>,
    pub transforms: Vec<Transform>,
    pub textures: Vec<Texture>,
    /// From the head's start to the end of the last texture.
    pub span: Span,
}

/// A whole aggregate, as assembled by `TreeBuilder`.
#[derive(Clone, Debug, PartialEq)]
pub struct Aggregate {
    pub head: AggregateHead,
    pub items: Vec<Item>,
    pub end_span: Option<Span>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// The keyword as written (`polygon` stays `polygon`).
    pub keyword: Keyword,
    pub keyword_span: Span,
    pub surface: Option<SurfaceSpec>,
    pub shape: Shape,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Metaball {
    pub strength: Expr,
    pub radius: Expr,
    pub center: Vec3,
}

/// A triangle vertex: position, optional normal, optional uv.
#[derive(Clone, Debug, PartialEq)]
pub struct Vertex {
    pub point: Vec3,
    pub normal: Option<Vec3>,
    pub uv: Option<[Expr; 2]>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Sphere {
        radius: Expr,
        center: Vec3,
    },
    Box {
        corner1: Vec3,
        corner2: Vec3,
    },
    Torus {
        major: Expr,
        minor: Expr,
        center: Vec3,
        axis: Vec3,
    },
    Blob {
        threshold: Expr,
        balls: Vec<Metaball>,
    },
    Cylinder {
        radius: Expr,
        base: Vec3,
        top: Vec3,
    },
    Cone {
        base_radius: Expr,
        base: Vec3,
        top_radius: Expr,
        top: Vec3,
    },
    Disc {
        radius: Expr,
        center: Vec3,
        normal: Vec3,
    },
    Plane {
        point: Vec3,
        normal: Vec3,
    },
    /// `triangle` (3 points, or 3 points with normals) or `triangleuv`
    /// (points, normals and uvs). Always three vertices.
    Triangle(Box<[Vertex; 3]>),
    Poly {
        vertices: Vec<Vec3>,
    },
    Heightfield {
        file: FileName,
    },
}

// ---------------------------------------------------------------- transforms

#[derive(Clone, Debug, PartialEq)]
pub struct Transform {
    pub kind: TransformKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TransformKind {
    Translate(Vec3),
    Scale(Vec3),
    Rotate {
        axis: Vec3,
        degrees: Expr,
    },
    /// `transform a b c  d e f  g h i [tx ty tz]` (row-vector convention).
    Matrix {
        rows: Box<[Vec3; 3]>,
        translate: Option<Vec3>,
    },
}

// ---------------------------------------------------------------- textures

#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub kind: TextureKind,
    pub keyword_span: Span,
    /// The transforms written after the texture (they belong to it).
    pub transforms: Vec<Transform>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKind {
    Uv,
    Planar,
    Cylindrical,
    Spherical,
}

/// `map uv` or `map planar|cylindrical|spherical [origin axis axis]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    pub kind: MapKind,
    /// For planar: origin, v axis, u axis; for cylindrical and spherical:
    /// origin, axis, u axis.
    pub vectors: Option<Box<[Vec3; 3]>>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ImageOption {
    /// `component NAME`: the keyword named and its span.
    Component(Keyword, Span),
    Tile(Expr, Expr),
    Textsurf(SurfaceSpec),
    /// `range hi lo`.
    Range(Expr, Expr),
    Smooth(Span),
    Map(Mapping),
}

#[derive(Clone, Debug, PartialEq)]
pub enum TextureKind {
    Checker(SurfaceSpec),
    Blotch {
        mix: Expr,
        surface: SurfaceSpec,
    },
    Bump(Expr),
    Marble(Option<FileName>),
    Fbm {
        offset: Expr,
        scale: Expr,
        h: Expr,
        lambda: Expr,
        octaves: Expr,
        threshold: Expr,
        colormap: Option<FileName>,
    },
    Fbmbump {
        offset: Expr,
        scale: Expr,
        h: Expr,
        lambda: Expr,
        octaves: Expr,
    },
    Wood,
    Gloss(Expr),
    Cloud {
        scale: Expr,
        h: Expr,
        lambda: Expr,
        octaves: Expr,
        cthresh: Expr,
        lthresh: Expr,
        transcale: Expr,
    },
    Sky {
        scale: Expr,
        h: Expr,
        lambda: Expr,
        octaves: Expr,
        cthresh: Expr,
        lthresh: Expr,
    },
    Stripe {
        surface: SurfaceSpec,
        width: Expr,
        bump: Expr,
        mapping: Option<Mapping>,
    },
    Windy {
        scale: Expr,
        windscale: Expr,
        chaoscale: Expr,
        bumpscale: Expr,
        octaves: Expr,
        tscale: Expr,
        hscale: Expr,
        offset: Expr,
    },
    Mount {
        colormap: FileName,
        turbulence: Expr,
        slope: Expr,
    },
    Image {
        file: FileName,
        options: Vec<ImageOption>,
    },
}

/// A whole file as a tree (see `TreeBuilder`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct File {
    pub items: Vec<Item>,
    /// Spans of `/* */` (and, with cpp, `//`) comments, in order.
    pub comments: Vec<Span>,
}

impl Drop for Aggregate {
    /// Drops nested aggregates iteratively: a tree of 20,000 nested `list`s
    /// would overflow the stack with the derived recursive drop.
    fn drop(&mut self) {
        let mut pending = std::mem::take(&mut self.items);
        while let Some(item) = pending.pop() {
            if let ItemKind::Instance(Instance {
                object: Object::Aggregate(mut inner),
                ..
            }) = item.kind
            {
                pending.append(&mut inner.items);
            }
        }
    }
}
