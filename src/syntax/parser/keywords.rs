//! What each keyword may do: start an item, be a primitive, a surface
//! component or a transform, and its syntax for help texts.

use crate::syntax::token::Keyword;

/// Can this keyword start an item (at top level or in an aggregate)?
pub(super) fn starts_item(k: Keyword) -> bool {
    use Keyword::*;
    top_level_only(k)
        || is_primitive(k)
        || matches!(
            k,
            Surface | Applysurf | Name | Object | List | Grid | Union | Intersect | Difference
        )
}

pub(super) fn is_primitive(k: Keyword) -> bool {
    use Keyword::*;
    matches!(
        k,
        Sphere
            | Box
            | Torus
            | Blob
            | Cylinder
            | Cone
            | Disc
            | Plane
            | Triangle
            | Triangleuv
            | Poly
            | Polygon
            | Heightfield
    )
}

pub(super) fn is_component(k: Keyword) -> bool {
    use Keyword::*;
    matches!(
        k,
        Ambient
            | Diffuse
            | Specular
            | Specpow
            | Body
            | Extinct
            | Reflect
            | Reflective
            | Transp
            | Transparent
            | Index
            | Translu
            | Translucency
            | Noshadow
    )
}

pub(super) fn is_transform(k: Keyword) -> bool {
    matches!(
        k,
        Keyword::Translate | Keyword::Scale | Keyword::Rotate | Keyword::Transform
    )
}

/// Items that only make sense at top level (LANGUAGE.md §5).
pub(super) fn top_level_only(k: Keyword) -> bool {
    use Keyword::*;
    matches!(
        k,
        Eyep | Lookp
            | Up
            | Fov
            | Aperture
            | Focaldist
            | Eyesep
            | Screen
            | Resolution
            | Window
            | Crop
            | Sample
            | Filter
            | Contrast
            | Cutoff
            | Maxdepth
            | Background
            | Outfile
            | Report
            | Shadowtransp
            | Frames
            | Starttime
            | Shutter
            | Framelength
            | Light
            | Define
            | Print
            | Atmosphere
    )
}

/// The syntax of an item, for help texts.
pub(super) fn usage(k: Keyword) -> Option<&'static str> {
    use Keyword::*;
    Some(match k {
        Sphere => "sphere [surface] radius x y z",
        Box => "box [surface] x1 y1 z1  x2 y2 z2",
        Torus => "torus [surface] rmajor rminor  cx cy cz  ax ay az",
        Blob => "blob [surface] threshold  strength radius x y z  [strength radius x y z …]",
        Cylinder => "cylinder [surface] radius  bx by bz  tx ty tz",
        Cone => "cone [surface] rbase  bx by bz  rtop  tx ty tz",
        Disc => "disc [surface] radius  cx cy cz  nx ny nz",
        Plane => "plane [surface] px py pz  nx ny nz",
        Triangle => "triangle [surface] p1 p2 p3  (9 numbers), or p1 n1 p2 n2 p3 n3 (18 numbers)",
        Triangleuv => "triangleuv [surface] p1 n1 u1 v1  p2 n2 u2 v2  p3 n3 u3 v3  (24 numbers)",
        Poly | Polygon => "poly [surface] x1 y1 z1  x2 y2 z2  x3 y3 z3 …  (3 or more vertices)",
        Heightfield => "heightfield [surface] file",
        Eyep => "eyep x y z",
        Lookp => "lookp x y z",
        Up => "up x y z",
        Fov => "fov horizontal [vertical]",
        Aperture => "aperture size",
        Focaldist => "focaldist distance",
        Eyesep => "eyesep separation",
        Screen | Resolution => "screen xres yres",
        Window => "window minx maxx miny maxy",
        Crop => "crop left right bottom top",
        Sample => "sample n [jitter | nojitter]",
        Filter => "filter box|gauss [width]",
        Contrast => "contrast r g b",
        Cutoff => "cutoff value  or  cutoff r g b",
        Maxdepth => "maxdepth n",
        Background => "background r g b",
        Outfile => "outfile file",
        Report => "report [verbose] [quiet] [frequency] [file]",
        Frames => "frames n",
        Starttime => "starttime time",
        Shutter => "shutter time",
        Framelength => "framelength time",
        Light => "light intensity ambient | point pos | directional dir | extended radius pos | spot pos at coef [inner outer] | area p1 p2 usamples p3 vsamples  [noshadow]",
        Surface => "surface name [components…]",
        Applysurf => "applysurf surface",
        Name => "name id object…",
        Define => "define name value",
        Print => "print value",
        Atmosphere => "atmosphere [index] [fog … | mist … | fogdeck …]",
        Object => "object [surface] name",
        Grid => "grid nx ny nz  objects…  end",
        List => "list  objects…  end",
        Union | Intersect | Difference => "union|intersect|difference  object object  end",
        Translate => "translate dx dy dz",
        Scale => "scale sx sy sz",
        Rotate => "rotate ax ay az degrees",
        Transform => "transform a b c  d e f  g h i  [tx ty tz]",
        Texture => "texture kind arguments… [transforms]",
        Fog => "fog r g b  thinness_r thinness_g thinness_b",
        Mist => "mist r g b  thinness_r thinness_g thinness_b  zero scale",
        Fogdeck => "fogdeck altitude offset  sx sy sz  chaoscale octaves  r g b  thinness_r thinness_g thinness_b",
        _ => return None,
    })
}
