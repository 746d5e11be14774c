//! Tokens of the rayshade language and its 108 reserved words.

use crate::span::Span;

/// The 108 reserved words of the reference lexer (`spec/KEYWORDS.txt`).
/// Aliases are separate variants; [`Keyword::canonical`] folds them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Keyword {
    Ambient,
    Aperture,
    Applysurf,
    Area,
    Atmosphere,
    Background,
    Blob,
    Blotch,
    Body,
    Box,
    Bump,
    Checker,
    Cloud,
    Component,
    Cone,
    Contrast,
    Crop,
    Cursurf,
    Cutoff,
    Cylinder,
    Cylindrical,
    Define,
    Difference,
    Diffuse,
    Directional,
    Disc,
    End,
    Extended,
    Extinct,
    Eyep,
    Eyesep,
    Fbm,
    Fbmbump,
    Filter,
    Focaldist,
    Fog,
    Fogdeck,
    Fov,
    Framelength,
    Frames,
    Gauss,
    Gloss,
    Grid,
    Heightfield,
    Image,
    Index,
    Intersect,
    Jitter,
    Light,
    List,
    Lookp,
    Map,
    Marble,
    Maxdepth,
    Mist,
    Mount,
    Name,
    Nojitter,
    Noshadow,
    Object,
    Outfile,
    Planar,
    Plane,
    Point,
    Poly,
    Polygon,
    Print,
    Quiet,
    Range,
    Reflect,
    Reflective,
    Report,
    Resolution,
    Rotate,
    Sample,
    Scale,
    Screen,
    Shadowtransp,
    Shutter,
    Sky,
    Smooth,
    Specpow,
    Specular,
    Sphere,
    Spherical,
    Spot,
    Starttime,
    Stripe,
    Surface,
    Textsurf,
    Texture,
    Tile,
    Torus,
    Transform,
    Translate,
    Translu,
    Translucency,
    Transp,
    Transparent,
    Triangle,
    Triangleuv,
    Union,
    Up,
    Uv,
    Verbose,
    Window,
    Windy,
    Wood,
}

impl Keyword {
    /// Every keyword, in alphabetical order.
    pub const ALL: [Keyword; 108] = [
        Keyword::Ambient,
        Keyword::Aperture,
        Keyword::Applysurf,
        Keyword::Area,
        Keyword::Atmosphere,
        Keyword::Background,
        Keyword::Blob,
        Keyword::Blotch,
        Keyword::Body,
        Keyword::Box,
        Keyword::Bump,
        Keyword::Checker,
        Keyword::Cloud,
        Keyword::Component,
        Keyword::Cone,
        Keyword::Contrast,
        Keyword::Crop,
        Keyword::Cursurf,
        Keyword::Cutoff,
        Keyword::Cylinder,
        Keyword::Cylindrical,
        Keyword::Define,
        Keyword::Difference,
        Keyword::Diffuse,
        Keyword::Directional,
        Keyword::Disc,
        Keyword::End,
        Keyword::Extended,
        Keyword::Extinct,
        Keyword::Eyep,
        Keyword::Eyesep,
        Keyword::Fbm,
        Keyword::Fbmbump,
        Keyword::Filter,
        Keyword::Focaldist,
        Keyword::Fog,
        Keyword::Fogdeck,
        Keyword::Fov,
        Keyword::Framelength,
        Keyword::Frames,
        Keyword::Gauss,
        Keyword::Gloss,
        Keyword::Grid,
        Keyword::Heightfield,
        Keyword::Image,
        Keyword::Index,
        Keyword::Intersect,
        Keyword::Jitter,
        Keyword::Light,
        Keyword::List,
        Keyword::Lookp,
        Keyword::Map,
        Keyword::Marble,
        Keyword::Maxdepth,
        Keyword::Mist,
        Keyword::Mount,
        Keyword::Name,
        Keyword::Nojitter,
        Keyword::Noshadow,
        Keyword::Object,
        Keyword::Outfile,
        Keyword::Planar,
        Keyword::Plane,
        Keyword::Point,
        Keyword::Poly,
        Keyword::Polygon,
        Keyword::Print,
        Keyword::Quiet,
        Keyword::Range,
        Keyword::Reflect,
        Keyword::Reflective,
        Keyword::Report,
        Keyword::Resolution,
        Keyword::Rotate,
        Keyword::Sample,
        Keyword::Scale,
        Keyword::Screen,
        Keyword::Shadowtransp,
        Keyword::Shutter,
        Keyword::Sky,
        Keyword::Smooth,
        Keyword::Specpow,
        Keyword::Specular,
        Keyword::Sphere,
        Keyword::Spherical,
        Keyword::Spot,
        Keyword::Starttime,
        Keyword::Stripe,
        Keyword::Surface,
        Keyword::Textsurf,
        Keyword::Texture,
        Keyword::Tile,
        Keyword::Torus,
        Keyword::Transform,
        Keyword::Translate,
        Keyword::Translu,
        Keyword::Translucency,
        Keyword::Transp,
        Keyword::Transparent,
        Keyword::Triangle,
        Keyword::Triangleuv,
        Keyword::Union,
        Keyword::Up,
        Keyword::Uv,
        Keyword::Verbose,
        Keyword::Window,
        Keyword::Windy,
        Keyword::Wood,
    ];

    /// The spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Keyword::Ambient => "ambient",
            Keyword::Aperture => "aperture",
            Keyword::Applysurf => "applysurf",
            Keyword::Area => "area",
            Keyword::Atmosphere => "atmosphere",
            Keyword::Background => "background",
            Keyword::Blob => "blob",
            Keyword::Blotch => "blotch",
            Keyword::Body => "body",
            Keyword::Box => "box",
            Keyword::Bump => "bump",
            Keyword::Checker => "checker",
            Keyword::Cloud => "cloud",
            Keyword::Component => "component",
            Keyword::Cone => "cone",
            Keyword::Contrast => "contrast",
            Keyword::Crop => "crop",
            Keyword::Cursurf => "cursurf",
            Keyword::Cutoff => "cutoff",
            Keyword::Cylinder => "cylinder",
            Keyword::Cylindrical => "cylindrical",
            Keyword::Define => "define",
            Keyword::Difference => "difference",
            Keyword::Diffuse => "diffuse",
            Keyword::Directional => "directional",
            Keyword::Disc => "disc",
            Keyword::End => "end",
            Keyword::Extended => "extended",
            Keyword::Extinct => "extinct",
            Keyword::Eyep => "eyep",
            Keyword::Eyesep => "eyesep",
            Keyword::Fbm => "fbm",
            Keyword::Fbmbump => "fbmbump",
            Keyword::Filter => "filter",
            Keyword::Focaldist => "focaldist",
            Keyword::Fog => "fog",
            Keyword::Fogdeck => "fogdeck",
            Keyword::Fov => "fov",
            Keyword::Framelength => "framelength",
            Keyword::Frames => "frames",
            Keyword::Gauss => "gauss",
            Keyword::Gloss => "gloss",
            Keyword::Grid => "grid",
            Keyword::Heightfield => "heightfield",
            Keyword::Image => "image",
            Keyword::Index => "index",
            Keyword::Intersect => "intersect",
            Keyword::Jitter => "jitter",
            Keyword::Light => "light",
            Keyword::List => "list",
            Keyword::Lookp => "lookp",
            Keyword::Map => "map",
            Keyword::Marble => "marble",
            Keyword::Maxdepth => "maxdepth",
            Keyword::Mist => "mist",
            Keyword::Mount => "mount",
            Keyword::Name => "name",
            Keyword::Nojitter => "nojitter",
            Keyword::Noshadow => "noshadow",
            Keyword::Object => "object",
            Keyword::Outfile => "outfile",
            Keyword::Planar => "planar",
            Keyword::Plane => "plane",
            Keyword::Point => "point",
            Keyword::Poly => "poly",
            Keyword::Polygon => "polygon",
            Keyword::Print => "print",
            Keyword::Quiet => "quiet",
            Keyword::Range => "range",
            Keyword::Reflect => "reflect",
            Keyword::Reflective => "reflective",
            Keyword::Report => "report",
            Keyword::Resolution => "resolution",
            Keyword::Rotate => "rotate",
            Keyword::Sample => "sample",
            Keyword::Scale => "scale",
            Keyword::Screen => "screen",
            Keyword::Shadowtransp => "shadowtransp",
            Keyword::Shutter => "shutter",
            Keyword::Sky => "sky",
            Keyword::Smooth => "smooth",
            Keyword::Specpow => "specpow",
            Keyword::Specular => "specular",
            Keyword::Sphere => "sphere",
            Keyword::Spherical => "spherical",
            Keyword::Spot => "spot",
            Keyword::Starttime => "starttime",
            Keyword::Stripe => "stripe",
            Keyword::Surface => "surface",
            Keyword::Textsurf => "textsurf",
            Keyword::Texture => "texture",
            Keyword::Tile => "tile",
            Keyword::Torus => "torus",
            Keyword::Transform => "transform",
            Keyword::Translate => "translate",
            Keyword::Translu => "translu",
            Keyword::Translucency => "translucency",
            Keyword::Transp => "transp",
            Keyword::Transparent => "transparent",
            Keyword::Triangle => "triangle",
            Keyword::Triangleuv => "triangleuv",
            Keyword::Union => "union",
            Keyword::Up => "up",
            Keyword::Uv => "uv",
            Keyword::Verbose => "verbose",
            Keyword::Window => "window",
            Keyword::Windy => "windy",
            Keyword::Wood => "wood",
        }
    }

    /// The keyword spelled exactly `word`, if any.
    ///
    /// Words of up to 16 bytes are packed into a `u128` and matched against
    /// constants, which compiles to a binary search instead of a chain of
    /// string comparisons (this is on the lexer's hot path).
    pub fn from_word(word: &[u8]) -> Option<Keyword> {
        if word.len() < 2 || word.len() > 16 {
            return None;
        }
        let mut bytes = [0u8; 16];
        bytes[..word.len()].copy_from_slice(word);
        Some(match u128::from_le_bytes(bytes) {
            0x7075 => Keyword::Up,                               // up
            0x7675 => Keyword::Uv,                               // uv
            0x646e65 => Keyword::End,                            // end
            0x676f66 => Keyword::Fog,                            // fog
            0x6d6266 => Keyword::Fbm,                            // fbm
            0x70616d => Keyword::Map,                            // map
            0x766f66 => Keyword::Fov,                            // fov
            0x786f62 => Keyword::Box,                            // box
            0x796b73 => Keyword::Sky,                            // sky
            0x61657261 => Keyword::Area,                         // area
            0x626f6c62 => Keyword::Blob,                         // blob
            0x63736964 => Keyword::Disc,                         // disc
            0x64697267 => Keyword::Grid,                         // grid
            0x646f6f77 => Keyword::Wood,                         // wood
            0x656c6974 => Keyword::Tile,                         // tile
            0x656d616e => Keyword::Name,                         // name
            0x656e6f63 => Keyword::Cone,                         // cone
            0x70657965 => Keyword::Eyep,                         // eyep
            0x706d7562 => Keyword::Bump,                         // bump
            0x706f7263 => Keyword::Crop,                         // crop
            0x746f7073 => Keyword::Spot,                         // spot
            0x7473696c => Keyword::List,                         // list
            0x7473696d => Keyword::Mist,                         // mist
            0x79646f62 => Keyword::Body,                         // body
            0x796c6f70 => Keyword::Poly,                         // poly
            0x64756f6c63 => Keyword::Cloud,                      // cloud
            0x6567616d69 => Keyword::Image,                      // image
            0x65676e6172 => Keyword::Range,                      // range
            0x656c616373 => Keyword::Scale,                      // scale
            0x656e616c70 => Keyword::Plane,                      // plane
            0x6e6f696e75 => Keyword::Union,                      // union
            0x706b6f6f6c => Keyword::Lookp,                      // lookp
            0x73736f6c67 => Keyword::Gloss,                      // gloss
            0x7373756167 => Keyword::Gauss,                      // gauss
            0x7375726f74 => Keyword::Torus,                      // torus
            0x7465697571 => Keyword::Quiet,                      // quiet
            0x746867696c => Keyword::Light,                      // light
            0x746e696f70 => Keyword::Point,                      // point
            0x746e697270 => Keyword::Print,                      // print
            0x746e756f6d => Keyword::Mount,                      // mount
            0x7865646e69 => Keyword::Index,                      // index
            0x79646e6977 => Keyword::Windy,                      // windy
            0x656c6272616d => Keyword::Marble,                   // marble
            0x656c706d6173 => Keyword::Sample,                   // sample
            0x656e69666564 => Keyword::Define,                   // define
            0x657069727473 => Keyword::Stripe,                   // stripe
            0x657265687073 => Keyword::Sphere,                   // sphere
            0x657461746f72 => Keyword::Rotate,                   // rotate
            0x66666f747563 => Keyword::Cutoff,                   // cutoff
            0x6863746f6c62 => Keyword::Blotch,                   // blotch
            0x68746f6f6d73 => Keyword::Smooth,                   // smooth
            0x6e6565726373 => Keyword::Screen,                   // screen
            0x706573657965 => Keyword::Eyesep,                   // eyesep
            0x70736e617274 => Keyword::Transp,                   // transp
            0x72616e616c70 => Keyword::Planar,                   // planar
            0x7265746c6966 => Keyword::Filter,                   // filter
            0x72657474696a => Keyword::Jitter,                   // jitter
            0x73656d617266 => Keyword::Frames,                   // frames
            0x7463656a626f => Keyword::Object,                   // object
            0x74726f706572 => Keyword::Report,                   // report
            0x776f646e6977 => Keyword::Window,                   // window
            0x65636166727573 => Keyword::Surface,                // surface
            0x656c696674756f => Keyword::Outfile,                // outfile
            0x65727574786574 => Keyword::Texture,                // texture
            0x65736f62726576 => Keyword::Verbose,                // verbose
            0x65737566666964 => Keyword::Diffuse,                // diffuse
            0x66727573727563 => Keyword::Cursurf,                // cursurf
            0x6b636564676f66 => Keyword::Fogdeck,                // fogdeck
            0x6e6f67796c6f70 => Keyword::Polygon,                // polygon
            0x706d75626d6266 => Keyword::Fbmbump,                // fbmbump
            0x72656b63656863 => Keyword::Checker,                // checker
            0x72657474756873 => Keyword::Shutter,                // shutter
            0x7463656c666572 => Keyword::Reflect,                // reflect
            0x74636e69747865 => Keyword::Extinct,                // extinct
            0x746e6569626d61 => Keyword::Ambient,                // ambient
            0x756c736e617274 => Keyword::Translu,                // translu
            0x776f7063657073 => Keyword::Specpow,                // specpow
            0x6465646e65747865 => Keyword::Extended,             // extended
            0x656c676e61697274 => Keyword::Triangle,             // triangle
            0x6572757472657061 => Keyword::Aperture,             // aperture
            0x6672757374786574 => Keyword::Textsurf,             // textsurf
            0x687470656478616d => Keyword::Maxdepth,             // maxdepth
            0x72616c7563657073 => Keyword::Specular,             // specular
            0x7265646e696c7963 => Keyword::Cylinder,             // cylinder
            0x72657474696a6f6e => Keyword::Nojitter,             // nojitter
            0x74736172746e6f63 => Keyword::Contrast,             // contrast
            0x776f646168736f6e => Keyword::Noshadow,             // noshadow
            0x656d69747472617473 => Keyword::Starttime,          // starttime
            0x6574616c736e617274 => Keyword::Translate,          // translate
            0x66727573796c707061 => Keyword::Applysurf,          // applysurf
            0x6c6163697265687073 => Keyword::Spherical,          // spherical
            0x6d726f66736e617274 => Keyword::Transform,          // transform
            0x746365737265746e69 => Keyword::Intersect,          // intersect
            0x746e656e6f706d6f63 => Keyword::Component,          // component
            0x747369646c61636f66 => Keyword::Focaldist,          // focaldist
            0x646e756f72676b636162 => Keyword::Background,       // background
            0x65636e65726566666964 => Keyword::Difference,       // difference
            0x6572656870736f6d7461 => Keyword::Atmosphere,       // atmosphere
            0x6576697463656c666572 => Keyword::Reflective,       // reflective
            0x6e6f6974756c6f736572 => Keyword::Resolution,       // resolution
            0x7675656c676e61697274 => Keyword::Triangleuv,       // triangleuv
            0x646c656966746867696568 => Keyword::Heightfield,    // heightfield
            0x6874676e656c656d617266 => Keyword::Framelength,    // framelength
            0x6c61636972646e696c7963 => Keyword::Cylindrical,    // cylindrical
            0x6c616e6f69746365726964 => Keyword::Directional,    // directional
            0x746e65726170736e617274 => Keyword::Transparent,    // transparent
            0x70736e617274776f64616873 => Keyword::Shadowtransp, // shadowtransp
            0x79636e6563756c736e617274 => Keyword::Translucency, // translucency
            _ => return None,
        })
    }

    /// Folds the five aliases onto their short forms (`polygon` → `poly`,
    /// `reflective` → `reflect`, `transparent` → `transp`, `translucency` →
    /// `translu`, `resolution` → `screen`).
    pub fn canonical(self) -> Keyword {
        match self {
            Keyword::Polygon => Keyword::Poly,
            Keyword::Reflective => Keyword::Reflect,
            Keyword::Transparent => Keyword::Transp,
            Keyword::Translucency => Keyword::Translu,
            Keyword::Resolution => Keyword::Screen,
            k => k,
        }
    }
}

/// What a token is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TokenKind {
    /// An unsigned number; its value is in [`Token::value`].
    Number,
    /// A word that is not a keyword (the reference's `STRING`).
    Ident,
    /// A path word such as `./planet.map` or `/usr/img/x.rle` (`FILENAME`).
    Path,
    Keyword(Keyword),
    /// One of `( ) , + - * / % ^`.
    Punct(u8),
    /// Any other character (the reference returns it as itself and the
    /// parser fails on it).
    Invalid(char),
    /// Text already reported as an error by an earlier stage (see
    /// [`crate::span::SourceMap::rejected`]): the parser passes over it
    /// without a diagnostic of its own.
    Rejected,
    /// End of input.
    Eof,
}

/// A token: kind, span in the unit text, and the value of a number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Token {
    pub kind: TokenKind,
    pub span: Span,
    /// The value of a [`TokenKind::Number`]; 0 otherwise.
    pub value: f64,
}

impl Token {
    pub fn is_keyword(&self, kw: Keyword) -> bool {
        matches!(self.kind, TokenKind::Keyword(k) if k == kw)
    }

    pub fn is_punct(&self, c: u8) -> bool {
        self.kind == TokenKind::Punct(c)
    }

    /// True if the token can start a number: `NUMBER`, `+`, `-`, `(`.
    pub fn starts_number(&self) -> bool {
        matches!(
            self.kind,
            TokenKind::Number
                | TokenKind::Punct(b'+')
                | TokenKind::Punct(b'-')
                | TokenKind::Punct(b'(')
        )
    }

    /// A short description for "expected X, found Y" messages.
    pub fn describe(&self, text: &str) -> String {
        let spelled = text.get(self.span.range()).unwrap_or("");
        match self.kind {
            TokenKind::Number => format!("number `{spelled}`"),
            TokenKind::Ident => format!("name `{spelled}`"),
            TokenKind::Path => format!("file name `{spelled}`"),
            TokenKind::Keyword(k) => format!("keyword `{}`", k.as_str()),
            TokenKind::Punct(c) => format!("`{}`", c as char),
            TokenKind::Invalid(c) => format!("character {}", describe_char(c)),
            TokenKind::Rejected => "text reported before".to_string(),
            TokenKind::Eof => "end of file".to_string(),
        }
    }
}

/// `'{'`, or `U+000D (carriage return)` for invisible characters.
pub fn describe_char(c: char) -> String {
    match c {
        '\r' => "U+000D (carriage return)".to_string(),
        '\t' => "tab".to_string(),
        '\x0c' => "U+000C (form feed)".to_string(),
        '\x0b' => "U+000B (vertical tab)".to_string(),
        '\0' => "U+0000 (NUL)".to_string(),
        c if c.is_control() || c.is_whitespace() => format!("U+{:04X}", c as u32),
        c => format!("`{c}`"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keywords_round_trip() {
        for k in Keyword::ALL {
            assert_eq!(Keyword::from_word(k.as_str().as_bytes()), Some(k));
        }
        assert_eq!(Keyword::from_word(b"spheres"), None);
        assert_eq!(Keyword::from_word(b"samples"), None);
    }
}
