//! The recovering parser.
//!
//! It reads a unit's tokens and emits items to a [`Sink`] as soon as each is
//! complete: lowering consumes them directly, so a file of a million spheres
//! never exists as a tree; [`TreeBuilder`] assembles an [`ast::File`] for
//! tools that want the whole tree. Aggregates are announced with
//! [`Sink::begin_aggregate`] and [`Sink::end_aggregate`] and tracked on an
//! explicit stack: 20,000 nested `list`s cannot overflow anything.
//!
//! The grammar is LANGUAGE.md §16. Lists of numbers are read greedily (while
//! the next token can start a number) and then checked against the
//! keyword's arity; for valid input this is exactly the reference's LALR(1)
//! behaviour, and for invalid input it gives "`sphere` takes 4 numbers,
//! found 3" instead of a bare syntax error.
//!
//! After an error the parser reports it, skips to the next token that can
//! start an item (or `end`), emits an [`ItemKind::Error`] placeholder and goes
//! on, so one run reports every error of a file.

use crate::diagnostic::{codes, Code, Diagnostic, Diagnostics, Locator, Severity};
use crate::limits::{MAX_EXPR_DEPTH, MAX_EXPR_OPERATORS};
use crate::span::{SourceMap, SourceUnit, Span};
use crate::syntax::ast::*;
use crate::syntax::lexer::{LexOptions, Lexer, Peeked};
use crate::syntax::token::{describe_char, Keyword, Token, TokenKind};

/// Receives the items of a file as the parser completes them.
pub trait Sink {
    /// A complete item (top level, or inside the innermost open aggregate).
    fn item(&mut self, item: Item);
    /// An aggregate starts; items until the matching `end_aggregate` are its
    /// members.
    fn begin_aggregate(&mut self, head: AggregateHead);
    /// The innermost open aggregate ends.
    fn end_aggregate(&mut self, tail: AggregateTail);
    /// A primitive written as its keyword, an optional plain surface name and
    /// plain numbers, with no transform or texture after it: the parser's
    /// fast lane for the bulk of large scenes. The default builds the
    /// ordinary item ([`PlainPrimitive::to_item`]); a sink may use the values
    /// directly instead.
    fn plain_primitive(&mut self, primitive: &PlainPrimitive<'_>) {
        self.item(primitive.to_item());
    }
    /// A run of plain primitives read ahead (see [`parse_with_prescan`]):
    /// what [`Sink::plain_primitive`] for each record in order means, which
    /// is what the default does. A sink that hands events to another thread
    /// passes the whole run on instead of copying it record by record.
    fn plain_run(&mut self, run: PlainRun) {
        run.replay(self);
    }
}

/// See [`Sink::plain_primitive`].
#[derive(Clone, Copy, Debug)]
pub struct PlainPrimitive<'a> {
    pub keyword: Keyword,
    pub keyword_span: Span,
    pub surface: Option<Name>,
    /// The numbers in written order, signs applied, with their spans (a sign
    /// is inside its number's span).
    pub numbers: &'a [(f64, Span)],
    /// From the keyword to the last number.
    pub span: Span,
}

impl PlainPrimitive<'_> {
    /// The item the general parser would have built.
    pub fn to_item(&self) -> Item {
        use Keyword as K;
        let n = self.numbers.len();
        let mut it = self.numbers.iter().map(|&(v, span)| Expr {
            kind: ExprKind::Number(v),
            span,
        });
        let kw = self.keyword_span;
        let mut next = || it.next().unwrap_or_else(|| Expr::error(kw));
        let shape = match self.keyword {
            K::Sphere => Shape::Sphere {
                radius: next(),
                center: [next(), next(), next()],
            },
            K::Box => Shape::Box {
                corner1: [next(), next(), next()],
                corner2: [next(), next(), next()],
            },
            K::Plane => Shape::Plane {
                point: [next(), next(), next()],
                normal: [next(), next(), next()],
            },
            K::Cylinder => Shape::Cylinder {
                radius: next(),
                base: [next(), next(), next()],
                top: [next(), next(), next()],
            },
            K::Disc => Shape::Disc {
                radius: next(),
                center: [next(), next(), next()],
                normal: [next(), next(), next()],
            },
            K::Torus => Shape::Torus {
                major: next(),
                minor: next(),
                center: [next(), next(), next()],
                axis: [next(), next(), next()],
            },
            K::Cone => Shape::Cone {
                base_radius: next(),
                base: [next(), next(), next()],
                top_radius: next(),
                top: [next(), next(), next()],
            },
            K::Triangle | K::Triangleuv => {
                let phong = n >= 18;
                let uv = n == 24;
                let mut vertex = || Vertex {
                    point: [next(), next(), next()],
                    normal: phong.then(|| [next(), next(), next()]),
                    uv: uv.then(|| [next(), next()]),
                };
                let (a, b, c) = (vertex(), vertex(), vertex());
                Shape::Triangle(Box::new([a, b, c]))
            }
            K::Blob => {
                let threshold = next();
                let balls = (0..n.saturating_sub(1) / 5)
                    .map(|_| Metaball {
                        strength: next(),
                        radius: next(),
                        center: [next(), next(), next()],
                    })
                    .collect();
                Shape::Blob { threshold, balls }
            }
            _ => Shape::Poly {
                vertices: (0..n / 3).map(|_| [next(), next(), next()]).collect(),
            },
        };
        Item {
            kind: ItemKind::Instance(Instance {
                name: None,
                object: Object::Primitive(Primitive {
                    keyword: self.keyword,
                    keyword_span: self.keyword_span,
                    surface: self.surface.map(|name| SurfaceSpec {
                        base: SurfaceBase::Named(name),
                        components: Vec::new(),
                        span: name.span,
                    }),
                    shape,
                }),
                transforms: Vec::new(),
                textures: Vec::new(),
            }),
            span: self.span,
        }
    }
}

/// Parses a unit, sending items to `sink`; returns the comment spans.
pub fn parse(
    unit: &SourceUnit,
    options: LexOptions,
    sink: &mut dyn Sink,
    diags: &mut Diagnostics,
) -> Vec<Span> {
    parse_unit(unit, ParseOptions::from(options), sink, diags).comments
}

/// How to parse a unit.
#[derive(Clone, Copy, Debug, Default)]
pub struct ParseOptions {
    pub lex: LexOptions,
    /// The number of aggregates an earlier parse of the same unit found
    /// open at the end ([`Parsed::unclosed`]). With it the parser closes
    /// that many where the layout shows them ending (indentation, an item
    /// that only the top level allows), so that the one error is reported
    /// at the aggregate actually left open and what follows is read as
    /// the author meant, without follow-on errors: rustc's use of
    /// indentation for an unclosed delimiter.
    pub missing_ends: usize,
}

impl From<LexOptions> for ParseOptions {
    fn from(lex: LexOptions) -> Self {
        ParseOptions {
            lex,
            missing_ends: 0,
        }
    }
}

/// What a parse found besides its items and diagnostics.
#[derive(Debug, Default)]
pub struct Parsed {
    /// The comment spans, in order.
    pub comments: Vec<Span>,
    /// Aggregates still open at the end of the text (reported as RS013).
    pub unclosed: usize,
}

/// Parses a unit, sending items to `sink`.
pub fn parse_unit(
    unit: &SourceUnit,
    options: ParseOptions,
    sink: &mut dyn Sink,
    diags: &mut Diagnostics,
) -> Parsed {
    let mut parser = Parser::new(&unit.text, &unit.map, options.lex, diags);
    parser.missing_ends = options.missing_ends;
    let unclosed = parser.file(sink);
    Parsed {
        comments: parser.finish(),
        unclosed,
    }
}

/// Consecutive plain primitives (see [`Sink::plain_primitive`]) read ahead
/// from some position of a unit, typically by another thread while the
/// parser is still busy with the text before it.
#[derive(Debug, Default)]
pub struct PlainRun {
    /// Where the run starts: the first keyword's offset.
    pub start: u32,
    /// Where the parser goes on after the run: the first token not read.
    pub end: u32,
    pub records: Vec<PlainRecord>,
    /// The numbers of all records; each record has a range of them.
    pub numbers: Vec<(f64, Span)>,
}

/// One primitive of a [`PlainRun`].
#[derive(Clone, Copy, Debug)]
pub struct PlainRecord {
    pub keyword: Keyword,
    pub keyword_span: Span,
    pub surface: Option<Name>,
    pub span: Span,
    pub numbers: (u32, u32),
}

impl PlainRun {
    /// Sends the records to `sink` as plain primitives, in order.
    pub fn replay<S: Sink + ?Sized>(&self, sink: &mut S) {
        for r in &self.records {
            let numbers = self
                .numbers
                .get(r.numbers.0 as usize..r.numbers.1 as usize)
                .unwrap_or(&[]);
            sink.plain_primitive(&PlainPrimitive {
                keyword: r.keyword,
                keyword_span: r.keyword_span,
                surface: r.surface,
                numbers,
                span: r.span,
            });
        }
    }
}

impl Sink for PlainRun {
    fn item(&mut self, _: Item) {}
    fn begin_aggregate(&mut self, _: AggregateHead) {}
    fn end_aggregate(&mut self, _: AggregateTail) {}
    fn plain_primitive(&mut self, p: &PlainPrimitive<'_>) {
        let first = self.numbers.len() as u32;
        self.numbers.extend_from_slice(p.numbers);
        self.records.push(PlainRecord {
            keyword: p.keyword,
            keyword_span: p.keyword_span,
            surface: p.surface,
            span: p.span,
            numbers: (first, self.numbers.len() as u32),
        });
    }
}

/// Reads the run of plain primitives that starts at `start` (which should
/// be the first byte of a primitive keyword at an item boundary; if it is
/// not, the run is simply empty or never used). Exactly the parser's own
/// fast lane, so replaying the run at `start` gives what parsing would.
pub fn read_plain_run(unit: &SourceUnit, options: LexOptions, start: u32) -> PlainRun {
    let mut diags = Diagnostics::new();
    let mut parser = Parser::new(&unit.text, &unit.map, options, &mut diags);
    parser.reset_lexer(start as usize);
    parser.tok = parser.pull();
    let mut run = PlainRun {
        start,
        ..PlainRun::default()
    };
    // Reserved from the rest of the text and advised for huge pages: the
    // run of half a million spheres is 50 MB (14,000 page faults in 4 KiB
    // pages, plus the copies of doubling). A number with its separator
    // takes at least two bytes, typically seven or more.
    let rest = unit.text.len().saturating_sub(start as usize);
    run.numbers.reserve_exact(rest / 8);
    run.records.reserve_exact(rest / 32);
    crate::huge_pages::advise_vec(&run.numbers);
    crate::huge_pages::advise_vec(&run.records);
    if parser.tok.span.start == start {
        while let TokenKind::Keyword(k) = parser.tok.kind {
            if !is_primitive(k) || k == Keyword::Heightfield || !parser.fast_primitive(k, &mut run)
            {
                break;
            }
        }
    }
    run.end = parser.tok.span.start;
    run
}

/// A place to split a large unit for [`read_plain_run`]: the first line at
/// or after `near` that starts with a primitive keyword and follows a line
/// ending in a digit (so the item before it is complete: it cannot be
/// `name X` or `filter`). `None` if there is none within `window` bytes.
pub fn plain_split_point(text: &str, near: usize, window: usize) -> Option<u32> {
    let bytes = text.as_bytes();
    let mut i = near.min(bytes.len());
    let limit = (near + window).min(bytes.len());
    while i < limit {
        let nl = i + bytes[i..limit].iter().position(|&b| b == b'\n')?;
        let mut p = nl + 1;
        while p < bytes.len() && matches!(bytes[p], b' ' | b'\t') {
            p += 1;
        }
        let end = bytes[p..]
            .iter()
            .position(|b| !b.is_ascii_alphabetic())
            .map_or(bytes.len(), |e| p + e);
        let keyword = Keyword::from_word(&bytes[p..end]);
        let before = bytes[..nl].iter().rev().find(|&&b| b != b' ' && b != b'\t');
        if keyword.is_some_and(|k| is_primitive(k) && k != Keyword::Heightfield)
            && bytes
                .get(end)
                .is_some_and(|b| matches!(b, b' ' | b'\t' | b'\n'))
            && before.is_some_and(u8::is_ascii_digit)
        {
            return Some(p as u32);
        }
        i = nl + 1;
    }
    None
}

/// [`parse`], replaying a run read ahead (by [`read_plain_run`], usually on
/// another thread) when the parser reaches its start. `prescan` is called
/// at most once, at that point; if the parser never stands exactly at the
/// run's start (the split point was inside a comment, say), it is not
/// called and parsing is unchanged.
pub fn parse_with_prescan(
    unit: &SourceUnit,
    options: LexOptions,
    sink: &mut dyn Sink,
    diags: &mut Diagnostics,
    start: u32,
    prescan: &mut dyn FnMut() -> PlainRun,
) -> Parsed {
    let mut parser = Parser::new(&unit.text, &unit.map, options, diags);
    parser.prescan = Some((start, prescan));
    let unclosed = parser.file(sink);
    Parsed {
        comments: parser.finish(),
        unclosed,
    }
}

/// Parses a unit into a whole tree.
pub fn parse_tree(unit: &SourceUnit, options: LexOptions, diags: &mut Diagnostics) -> File {
    let mut builder = TreeBuilder::default();
    let comments = parse(unit, options, &mut builder, diags);
    builder.finish(comments)
}

/// A [`Sink`] that assembles the whole tree.
#[derive(Default)]
pub struct TreeBuilder {
    items: Vec<Item>,
    open: Vec<(AggregateHead, Vec<Item>)>,
}

impl TreeBuilder {
    pub fn finish(mut self, comments: Vec<Span>) -> File {
        // The parser always closes what it opens; be robust anyway.
        while let Some((head, items)) = self.open.pop() {
            let span = head.span;
            self.end_aggregate_with(head, items, None, Vec::new(), Vec::new(), span);
        }
        File {
            items: self.items,
            comments,
        }
    }

    fn end_aggregate_with(
        &mut self,
        head: AggregateHead,
        items: Vec<Item>,
        end_span: Option<Span>,
        transforms: Vec<Transform>,
        textures: Vec<Texture>,
        span: Span,
    ) {
        let item = Item {
            kind: ItemKind::Instance(Instance {
                name: head.name,
                object: Object::Aggregate(Box::new(Aggregate {
                    head,
                    items,
                    end_span,
                })),
                transforms,
                textures,
            }),
            span,
        };
        self.item(item);
    }
}

impl Sink for TreeBuilder {
    fn item(&mut self, item: Item) {
        match self.open.last_mut() {
            Some((_, items)) => items.push(item),
            None => self.items.push(item),
        }
    }

    fn begin_aggregate(&mut self, head: AggregateHead) {
        self.open.push((head, Vec::new()));
    }

    fn end_aggregate(&mut self, tail: AggregateTail) {
        if let Some((head, items)) = self.open.pop() {
            self.end_aggregate_with(
                head,
                items,
                tail.end_span,
                tail.transforms,
                tail.textures,
                tail.span,
            );
        }
    }
}

/// A syntax error was reported; the caller resynchronises.
#[derive(Debug)]
struct Abort;

type PResult<T> = Result<T, Abort>;

/// Can this keyword start an item (at top level or in an aggregate)?
fn starts_item(k: Keyword) -> bool {
    use Keyword::*;
    top_level_only(k)
        || is_primitive(k)
        || matches!(
            k,
            Surface | Applysurf | Name | Object | List | Grid | Union | Intersect | Difference
        )
}

fn is_primitive(k: Keyword) -> bool {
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

fn is_component(k: Keyword) -> bool {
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

fn is_transform(k: Keyword) -> bool {
    matches!(
        k,
        Keyword::Translate | Keyword::Scale | Keyword::Rotate | Keyword::Transform
    )
}

/// Items that only make sense at top level (LANGUAGE.md §5).
fn top_level_only(k: Keyword) -> bool {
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
fn usage(k: Keyword) -> Option<&'static str> {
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

/// "Did you mean": the one policy of `src/names.rs` (kept here by name for
/// the callers that import it from the parser).
pub use crate::names::{edit_distance, suggest};

struct OpenAggregate {
    head_start: u32,
    keyword: Keyword,
    keyword_span: Span,
    /// The column of the head, if it starts its line (only looked at when
    /// repairing, see [`ParseOptions::missing_ends`]).
    indent: Option<u32>,
    /// Whether the members are indented deeper than the head: decided at
    /// the first member that starts a line of its own.
    members_indented: Option<bool>,
}

struct Parser<'a> {
    text: &'a str,
    map: &'a SourceMap,
    lexer: Lexer<'a>,
    diags: &'a mut Diagnostics,
    /// The next token (always fetched).
    tok: Token,
    /// Tokens after `tok` fetched for 2- and 3-token lookahead.
    ahead: [Token; 2],
    ahead_len: usize,
    /// Reused buffer for lists of numbers.
    scratch: Vec<Expr>,
    /// Reused buffer for the fast lane's numbers.
    plain: Vec<(f64, Span)>,
    /// End of the last token consumed.
    prev_end: u32,
    prev: Option<Token>,
    /// The item being parsed, for error context.
    item_keyword: Option<(Keyword, Span)>,
    open: Vec<OpenAggregate>,
    expr_depth: usize,
    /// Binary operators read in the current top-level expression.
    expr_ops: usize,
    /// The outermost `(` of the expression being read.
    paren_open: Option<Span>,
    /// Use [`Parser::fast_primitive`] (off only in tests that compare both
    /// paths).
    fast_lane: bool,
    /// A run read ahead, and where it starts (see [`parse_with_prescan`]).
    prescan: Option<(u32, &'a mut dyn FnMut() -> PlainRun)>,
    /// Text already reported (`SourceMap::rejected`) and the next range of
    /// it ahead of the lexer, which is limited to the text before it.
    rejected: &'a [Span],
    next_rejected: usize,
    /// The lexer's unterminated comment was passed on as a rejected token.
    comment_rejected: bool,
    /// Aggregates a first parse found open at the end of the file: this
    /// parse may close that many where the layout shows them ending.
    missing_ends: usize,
}

impl<'a> Parser<'a> {
    fn new(
        text: &'a str,
        map: &'a SourceMap,
        options: LexOptions,
        diags: &'a mut Diagnostics,
    ) -> Parser<'a> {
        let eof = Token {
            kind: TokenKind::Eof,
            span: Span::default(),
            value: 0.0,
        };
        let mut parser = Parser {
            text,
            map,
            lexer: Lexer::new(text, options),
            diags,
            tok: eof,
            ahead: [eof; 2],
            ahead_len: 0,
            scratch: Vec::new(),
            plain: Vec::new(),
            prev_end: 0,
            prev: None,
            item_keyword: None,
            open: Vec::new(),
            expr_depth: 0,
            expr_ops: 0,
            paren_open: None,
            fast_lane: true,
            prescan: None,
            rejected: &map.rejected,
            next_rejected: 0,
            comment_rejected: false,
            missing_ends: 0,
        };
        parser.set_window();
        parser.tok = parser.pull();
        parser
    }

    /// Limits the lexer to the text before the next rejected range at or
    /// after its position.
    fn set_window(&mut self) {
        let at = self.lexer.position() as u32;
        self.next_rejected = self.rejected.partition_point(|r| r.start < at);
        let limit = self
            .rejected
            .get(self.next_rejected)
            .map_or(usize::MAX, |r| r.start as usize);
        self.lexer.set_limit(limit);
    }

    /// Moves the lexer to `position` (anywhere in the text).
    fn reset_lexer(&mut self, position: usize) {
        self.lexer.set_limit(usize::MAX);
        self.lexer.reset(position);
        self.set_window();
    }

    fn finish(mut self) -> Vec<Span> {
        self.lexer.flush_diagnostics(self.map, self.diags);
        std::mem::take(&mut self.lexer.comments)
    }

    // ------------------------------------------------------------ tokens

    /// Pulls a token from the lexer, reporting and skipping invalid
    /// characters (so a stray `;` is one error, not a broken item).
    /// Text reported before (a failed macro call, the rest of a file after
    /// an unterminated comment) comes as one [`TokenKind::Rejected`].
    fn pull(&mut self) -> Token {
        loop {
            let t = self.lexer.next_token();
            match t.kind {
                TokenKind::Invalid(c) => {
                    self.report_invalid(c, t.span);
                    continue;
                }
                TokenKind::Eof => {
                    // The lexer stops at the start of the next range.
                    if let Some(&range) = self.rejected.get(self.next_rejected) {
                        self.next_rejected += 1;
                        self.lexer.set_limit(usize::MAX);
                        self.lexer.reset(range.end as usize);
                        let limit = self
                            .rejected
                            .get(self.next_rejected)
                            .map_or(usize::MAX, |r| r.start as usize);
                        self.lexer.set_limit(limit);
                        return Token {
                            kind: TokenKind::Rejected,
                            span: range,
                            value: 0.0,
                        };
                    }
                    if let (Some(comment), false) =
                        (self.lexer.unterminated_comment(), self.comment_rejected)
                    {
                        self.comment_rejected = true;
                        return Token {
                            kind: TokenKind::Rejected,
                            span: comment,
                            value: 0.0,
                        };
                    }
                    return t;
                }
                _ => return t,
            }
        }
    }

    /// The token `n` places ahead (0 = the next one; at most 2).
    fn peek_n(&mut self, n: usize) -> Token {
        if n == 0 {
            return self.tok;
        }
        let n = n.min(2);
        while self.ahead_len < n {
            let t = self.pull();
            self.ahead[self.ahead_len] = t;
            self.ahead_len += 1;
        }
        self.ahead[n - 1]
    }

    #[inline]
    fn peek(&mut self) -> Token {
        self.tok
    }

    fn bump(&mut self) -> Token {
        let t = self.tok;
        if self.ahead_len > 0 {
            self.tok = self.ahead[0];
            self.ahead[0] = self.ahead[1];
            self.ahead_len -= 1;
        } else if t.kind != TokenKind::Eof {
            self.tok = self.pull();
        }
        if t.kind != TokenKind::Eof {
            self.prev_end = t.span.end;
        }
        self.prev = Some(t);
        t
    }

    fn at_keyword(&mut self, k: Keyword) -> bool {
        self.peek().is_keyword(k)
    }

    fn eat_keyword(&mut self, k: Keyword) -> Option<Span> {
        if self.at_keyword(k) {
            Some(self.bump().span)
        } else {
            None
        }
    }

    /// True if only white space separates `span` from the previous line end.
    fn starts_line(&self, span: Span) -> bool {
        let before = &self.text.as_bytes()[..(span.start as usize).min(self.text.len())];
        before
            .iter()
            .rev()
            .take_while(|&&b| b != b'\n')
            .all(|&b| b == b' ' || b == b'\t')
    }

    fn spelled(&self, span: Span) -> &'a str {
        self.text.get(span.range()).unwrap_or("")
    }

    // ------------------------------------------------------------ diagnostics

    fn emit(&mut self, diag: Diagnostic) {
        self.diags.push(diag);
    }

    /// Whether to build a diagnostic at all (past the cap, just count).
    fn wants(&mut self, severity: Severity) -> bool {
        if self.diags.is_full() && severity == Severity::Error {
            self.diags.count_dropped(severity);
            return false;
        }
        true
    }

    fn report_invalid(&mut self, c: char, span: Span) {
        if !self.wants(Severity::Error) {
            return;
        }
        let help = match c {
            '"' | '\'' => "rayshade has no quoted strings: write file names as bare words or paths (`planet.map`, `./maps/x.map`)",
            '#' => "`#` starts a preprocessor directive only at the beginning of a line",
            '{' | '}' => "rayshade groups objects with `list … end`, not braces",
            ';' => "rayshade items need no separator; remove the `;`",
            '=' => "variables are defined with `define NAME value`",
            '\r' => "convert the file to LF line ends",
            _ => "only letters, digits, white space, `/* */` comments and the characters ( ) , + - * / % ^ may appear in a scene",
        };
        let d = Diagnostic::new(
            codes::INVALID_CHARACTER,
            format!("unexpected character {}", describe_char(c)),
        )
        .with_help(help);
        let d =
            Locator::new(self.map).label(d, span, Some("not part of the rayshade language".into()));
        self.emit(d);
    }

    fn located(&self, diag: Diagnostic, span: Span, label: Option<String>) -> Diagnostic {
        Locator::new(self.map).label(diag, span, label)
    }

    /// Adds the "item starts here" label and the item's syntax as help.
    fn with_item_context(&self, mut d: Diagnostic) -> Diagnostic {
        if let Some((k, span)) = self.item_keyword {
            d = self.located(d, span, Some(format!("in this `{}`", k.as_str())));
            if d.help.is_none() {
                if let Some(u) = usage(k) {
                    d = d.with_help(format!("syntax: {u}"));
                }
            }
        }
        d
    }

    /// Reports "expected X, found Y" at the next token and returns `Abort`.
    fn expected(&mut self, what: &str) -> Abort {
        let found = self.peek();
        if found.kind == TokenKind::Rejected || !self.wants(Severity::Error) {
            return Abort;
        }
        if let (TokenKind::Eof, Some(open)) = (found.kind, self.paren_open) {
            // What the expression still lacked follows from the `(` left
            // open.
            self.paren_never_closed(open);
            return Abort;
        }
        let found_desc = found.describe(self.text);
        let ends_item = match found.kind {
            TokenKind::Eof => true,
            TokenKind::Keyword(k) => starts_item(k) || k == Keyword::End,
            _ => false,
        };
        let code = if ends_item {
            codes::MISSING_ARGUMENTS
        } else {
            codes::UNEXPECTED_TOKEN
        };
        let mut d = Diagnostic::new(code, format!("expected {what}, found {found_desc}"));
        d = self.located(d, found.span, Some(format!("expected {what}")));
        d = self.number_letter_help(d, found);
        d = self.with_item_context(d);
        self.emit(d);
        Abort
    }

    /// `0x10`, `3d`: a number directly followed by letters.
    fn number_letter_help(&self, d: Diagnostic, found: Token) -> Diagnostic {
        if let (TokenKind::Ident | TokenKind::Keyword(_), Some(prev)) = (found.kind, self.prev) {
            if prev.kind == TokenKind::Number
                && prev.span.end == found.span.start
                && d.help.is_none()
            {
                return d.with_help(format!(
                    "a number cannot run into letters: `{}{}` is read as the number `{}` followed by the word `{}`",
                    self.spelled(prev.span),
                    self.spelled(found.span),
                    self.spelled(prev.span),
                    self.spelled(found.span)
                ));
            }
        }
        d
    }

    fn error_at(
        &mut self,
        code: Code,
        message: String,
        span: Span,
        label: &str,
        help: Option<String>,
    ) {
        if !self.wants(code.severity) {
            return;
        }
        let mut d = Diagnostic::new(code, message);
        d = self.located(d, span, Some(label.to_string()));
        if let Some(h) = help {
            d = d.with_help(h);
        }
        d = self.with_item_context(d);
        self.emit(d);
    }

    /// Skips to the next token that can start an item, `end`, or the end.
    /// Also stops at a word at the start of a line: that is almost always a
    /// misspelt keyword (`samples 4`), better reported than swallowed.
    fn recover(&mut self) {
        loop {
            let t = self.peek();
            match t.kind {
                TokenKind::Eof => return,
                TokenKind::Keyword(k) if starts_item(k) || k == Keyword::End => return,
                TokenKind::Ident if self.starts_line(t.span) => return,
                _ => {
                    self.bump();
                }
            }
        }
    }

    // ------------------------------------------------------------ file

    /// Parses the whole text; returns the number of aggregates still open
    /// at its end.
    fn file(&mut self, sink: &mut dyn Sink) -> usize {
        loop {
            self.lexer.flush_diagnostics(self.map, self.diags);
            if let Some((start, _)) = self.prescan {
                if self.tok.span.start == start && self.ahead_len == 0 && self.fast_lane {
                    self.replay_prescan(sink);
                }
            }
            let t = self.peek();
            if self.missing_ends > 0 && !self.open.is_empty() {
                self.close_by_layout(t, sink);
            }
            match t.kind {
                TokenKind::Eof => break,
                TokenKind::Keyword(Keyword::End) => {
                    self.bump();
                    self.close_aggregate(t.span, sink);
                }
                TokenKind::Keyword(k) if starts_item(k) => self.item(k, sink),
                TokenKind::Rejected => {
                    // Reported by the preprocessor or the lexer: skip what
                    // belongs to it quietly, and let the scope know it lost
                    // something (no "empty list", no "nothing to render").
                    self.bump();
                    self.recover();
                    self.error_item(t.span, None, sink);
                }
                _ => {
                    self.unexpected_at_item_start(t);
                    self.bump();
                    self.recover();
                    self.error_item(t.span, None, sink);
                }
            }
        }
        self.close_at_end(sink)
    }

    /// The placeholder for an item that could not be read, from `start` to
    /// the last token consumed.
    fn error_item(&mut self, start: Span, defines: Option<(Namespace, Name)>, sink: &mut dyn Sink) {
        let span = Span::new(start.start, self.prev_end.max(start.end));
        sink.item(Item {
            kind: ItemKind::Error { defines },
            span,
        });
    }

    /// Closes what is still open at the end of the file, innermost first,
    /// and returns how many were left open (0 when they may have been
    /// closed in text already reported).
    fn close_at_end(&mut self, sink: &mut dyn Sink) -> usize {
        let unclosed = self.open.len();
        // When the text ends in something already reported (a comment
        // never closed, a macro call that failed), the `end`s may well be
        // in it: not a problem of its own.
        let swallowed = self.prev.is_some_and(|p| p.kind == TokenKind::Rejected);
        // Labelled at the end of the last token: a label after the last
        // newline would be on a line of its own that reports do not show.
        let eof = Span::point(self.prev_end);
        let mut reported = 0;
        while let Some(open) = self.open.pop() {
            if reported < 3 && !swallowed && self.wants(Severity::Error) {
                let name = open.keyword.as_str();
                let mut d = Diagnostic::new(
                    codes::UNCLOSED_AGGREGATE,
                    format!("this `{name}` is never closed"),
                )
                .with_help(format!("add `end` after the last member of the `{name}`"));
                d = self.located(d, open.keyword_span, Some("opened here".into()));
                if reported == 0 {
                    d = self.located(
                        d,
                        eof,
                        Some(format!("the file ends here, inside the `{name}`")),
                    );
                }
                if reported == 0 && unclosed > 3 {
                    d = d.with_note(
                        format!("{} aggregates are open at the end of the file", unclosed),
                        None,
                    );
                }
                self.emit(d);
                reported += 1;
            }
            let end = self.prev_end;
            sink.end_aggregate(AggregateTail {
                end_span: None,
                transforms: Vec::new(),
                textures: Vec::new(),
                span: Span::new(open.head_start, end),
            });
        }
        if swallowed {
            0
        } else {
            unclosed
        }
    }

    /// When repairing ([`ParseOptions::missing_ends`]): closes the open
    /// aggregates that the layout shows ending before `t`, each with its
    /// RS013 there instead of at the end of the file. An aggregate whose
    /// members are indented deeper than its head ends before the first
    /// line that is not: an item at the head's column or left of it, or an
    /// `end` left of it (one at the head's column is its own). An item
    /// only allowed at the top level ends every open aggregate, if that
    /// many are missing.
    fn close_by_layout(&mut self, t: Token, sink: &mut dyn Sink) {
        let keyword = match t.kind {
            TokenKind::Keyword(k) => k,
            _ => return,
        };
        if top_level_only(keyword) && self.missing_ends >= self.open.len() {
            while self.missing_ends > 0 && !self.open.is_empty() {
                let inside = self.open.last().map_or("list", |o| o.keyword.as_str());
                let why = format!(
                    "`{}` cannot be inside a `{inside}`: the `end` belongs before this",
                    keyword.as_str()
                );
                self.close_missing(t, why, sink);
            }
            return;
        }
        if !(starts_item(keyword) || keyword == Keyword::End) {
            return;
        }
        let Some(column) = self.line_column(t.span) else {
            return;
        };
        while self.missing_ends > 0 {
            let Some(top) = self.open.last_mut() else {
                return;
            };
            let Some(indent) = top.indent else {
                return;
            };
            let indented = match top.members_indented {
                Some(indented) => indented,
                None if keyword == Keyword::End => return,
                None => {
                    top.members_indented = Some(column > indent);
                    return;
                }
            };
            let outside = if keyword == Keyword::End {
                column < indent
            } else {
                column <= indent
            };
            if !indented || !outside {
                return;
            }
            let name = top.keyword.as_str();
            let why = if keyword == Keyword::End {
                format!("this `end` is left of the `{name}`, so it closes an outer aggregate")
            } else {
                format!("not indented deeper than the `{name}`: the `end` belongs before this")
            };
            self.close_missing(t, why, sink);
        }
    }

    /// Closes the innermost aggregate before `t` (repairing): one RS013 at
    /// its head, `why` at `t`.
    fn close_missing(&mut self, t: Token, why: String, sink: &mut dyn Sink) {
        let Some(open) = self.open.pop() else {
            return;
        };
        self.missing_ends = self.missing_ends.saturating_sub(1);
        if self.wants(Severity::Error) {
            let name = open.keyword.as_str();
            let mut d = Diagnostic::new(
                codes::UNCLOSED_AGGREGATE,
                format!("this `{name}` is never closed"),
            )
            .with_help(format!("add `end` after the last member of the `{name}`"));
            d = self.located(
                d,
                open.keyword_span,
                Some(format!("this `{name}` has no `end`")),
            );
            d = self.located(d, t.span, Some(why));
            self.emit(d);
        }
        sink.end_aggregate(AggregateTail {
            end_span: None,
            transforms: Vec::new(),
            textures: Vec::new(),
            span: Span::new(open.head_start, self.prev_end),
        });
    }

    /// The column (0-based, tabs to multiples of 8) of `span` if only
    /// blanks come before it on its line.
    fn line_column(&self, span: Span) -> Option<u32> {
        let bytes = self.text.as_bytes();
        let at = (span.start as usize).min(bytes.len());
        let line_start = bytes[..at]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let mut column = 0u32;
        for &b in &bytes[line_start..at] {
            match b {
                b' ' => column += 1,
                b'\t' => column = (column / 8 + 1) * 8,
                _ => return None,
            }
        }
        Some(column)
    }

    /// Replays the run read ahead from the current position, then goes on
    /// after it, in the state the fast lane would have left.
    fn replay_prescan(&mut self, sink: &mut dyn Sink) {
        let Some((_, read)) = self.prescan.take() else {
            return;
        };
        let run = read();
        let Some(last) = run.records.last() else {
            return;
        };
        let (last_end, run_end) = (last.span.end, run.end);
        sink.plain_run(run);
        self.prev_end = last_end;
        self.prev = Some(Token {
            kind: TokenKind::Number,
            span: Span::point(last_end),
            value: 0.0,
        });
        self.reset_lexer(run_end as usize);
        self.tok = self.pull();
    }

    fn unexpected_at_item_start(&mut self, t: Token) {
        if !self.wants(Severity::Error) {
            return;
        }
        let inside = self.open.last().map(|o| o.keyword);
        let (code, message, label, help) = match t.kind {
            TokenKind::Ident => {
                let word = self.spelled(t.span);
                let suggestion = suggest(
                    word,
                    Keyword::ALL.iter().map(|k| k.as_str()),
                );
                let help = match suggestion {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => "an item starts with a keyword such as `sphere`, `surface`, `light` or `eyep`; names are only used after a keyword".to_string(),
                };
                (
                    codes::UNKNOWN_KEYWORD,
                    format!("unknown keyword `{word}`"),
                    "not a rayshade keyword".to_string(),
                    Some(help),
                )
            }
            TokenKind::Keyword(k) if is_transform(k) || k == Keyword::Texture => (
                codes::UNEXPECTED_TOKEN,
                format!("`{}` does not follow an object here", k.as_str()),
                "no object to apply this to".to_string(),
                Some("transforms and textures must directly follow the object they apply to (before the next item)".to_string()),
            ),
            TokenKind::Keyword(k) if is_component(k) => (
                codes::UNEXPECTED_TOKEN,
                format!("surface component `{}` outside a surface", k.as_str()),
                "not inside a surface".to_string(),
                Some("components belong to `surface NAME …`, `applysurf …` or directly after a primitive's keyword".to_string()),
            ),
            TokenKind::Keyword(k) => (
                codes::UNEXPECTED_TOKEN,
                format!("keyword `{}` cannot start an item", k.as_str()),
                "unexpected here".to_string(),
                None,
            ),
            TokenKind::Number => (
                codes::UNEXPECTED_TOKEN,
                format!("unexpected number `{}`", self.spelled(t.span)),
                "an item cannot start with a number".to_string(),
                Some("the previous item may have too many numbers, or a keyword is missing".to_string()),
            ),
            TokenKind::Punct(b')') => (
                codes::UNBALANCED_PARENTHESES,
                "unmatched `)`".to_string(),
                "no `(` to close".to_string(),
                None,
            ),
            TokenKind::Path => (
                codes::UNEXPECTED_TOKEN,
                format!("unexpected file name `{}`", self.spelled(t.span)),
                "not expected here".to_string(),
                None,
            ),
            _ => (
                codes::UNEXPECTED_TOKEN,
                format!("unexpected {}", t.describe(self.text)),
                "not expected here".to_string(),
                None,
            ),
        };
        let mut d = Diagnostic::new(code, message);
        d = self.located(d, t.span, Some(label));
        d = self.number_letter_help(d, t);
        if let Some(h) = help {
            if d.help.is_none() {
                d = d.with_help(h);
            }
        }
        if let Some(k) = inside {
            if matches!(t.kind, TokenKind::Ident) {
                d = d.with_note(format!("inside a `{}`", k.as_str()), None);
            }
        }
        self.emit(d);
    }

    fn close_aggregate(&mut self, end_span: Span, sink: &mut dyn Sink) {
        let Some(open) = self.open.pop() else {
            self.error_at(
                codes::UNMATCHED_END,
                "`end` without an open aggregate".into(),
                end_span,
                "nothing to end here",
                Some("`end` closes a `list`, `grid`, `union`, `intersect` or `difference`; this one has no match (an earlier `end` may be one too many)".into()),
            );
            return;
        };
        self.item_keyword = Some((open.keyword, open.keyword_span));
        let (transforms, textures) = self.instance_tail();
        self.item_keyword = None;
        sink.end_aggregate(AggregateTail {
            end_span: Some(end_span),
            transforms,
            textures,
            span: Span::new(open.head_start, self.prev_end),
        });
    }

    // ------------------------------------------------------------ items

    fn item(&mut self, k: Keyword, sink: &mut dyn Sink) {
        if self.fast_lane
            && is_primitive(k)
            && k != Keyword::Heightfield
            && self.ahead_len == 0
            && self.fast_primitive(k, sink)
        {
            return;
        }
        let start = self.peek().span;
        self.item_keyword = Some((k, start));
        let in_aggregate = !self.open.is_empty();
        let result = self.item_inner(k, sink);
        self.item_keyword = None;
        match result {
            Ok(Some(kind)) => {
                let span = Span::new(start.start, self.prev_end.max(start.end));
                if in_aggregate && top_level_only(k) {
                    let inside = self
                        .open
                        .last()
                        .map(|o| o.keyword.as_str())
                        .unwrap_or("list");
                    self.error_at(
                        codes::NOT_ALLOWED_HERE,
                        format!("`{}` is not allowed inside `{}`", k.as_str(), inside),
                        start,
                        "only objects, `surface`, `applysurf` and `name` may appear in an aggregate",
                        Some("move it to the top level of the file (outside every `list`, `grid` and CSG object)".into()),
                    );
                    return;
                }
                sink.item(Item { kind, span });
            }
            Ok(None) => {} // an aggregate was opened
            Err(Abort) => {
                let defines = self.poisoned_name(k, start);
                self.recover();
                self.error_item(start, defines, sink);
            }
        }
    }

    /// The fast lane for the overwhelmingly common primitive: keyword,
    /// optional surface name, plain numbers, and nothing after it (the next
    /// word is an item keyword, `end`, or the end of the file). Scans the
    /// text directly and hands the sink a [`PlainPrimitive`] (whose default
    /// handling builds exactly the item the general path would); anything
    /// else (a comment, an expression, a transform, the wrong count of
    /// numbers) makes it give up and rewind, and the general path, with its
    /// diagnostics, takes over.
    fn fast_primitive(&mut self, k: Keyword, sink: &mut dyn Sink) -> bool {
        use Keyword as K;
        let kw = self.tok;
        let rewind = self.lexer.position();
        let surface = self.lexer.fast_ident();
        let max = match k {
            K::Sphere => 4,
            K::Box | K::Plane => 6,
            K::Cylinder | K::Disc => 7,
            K::Torus | K::Cone => 8,
            K::Triangle => 18,
            K::Triangleuv => 24,
            _ => usize::MAX, // poly, blob: as many as follow
        };
        let mut numbers = std::mem::take(&mut self.plain);
        numbers.clear();
        self.lexer.fast_numbers_into(&mut numbers, max);
        let next = self.lexer.peek_after_space();
        let boundary = match next {
            Peeked::Eof => true,
            Peeked::Keyword(k, _) => starts_item(k) || k == K::End,
            Peeked::Other => false,
        };
        let n = numbers.len();
        let count_ok = match k {
            K::Triangle => n == 9 || n == 18,
            K::Poly | K::Polygon => n >= 9 && n % 3 == 0,
            K::Blob => n >= 6 && (n - 1) % 5 == 0,
            _ => n == max,
        };
        if !boundary || !count_ok {
            self.plain = numbers;
            self.lexer.reset(rewind);
            return false;
        }
        let end = numbers.last().map_or(kw.span.end, |(_, s)| s.end);
        self.prev_end = end;
        self.prev = Some(Token {
            kind: TokenKind::Number,
            span: Span::new(end, end),
            value: 0.0,
        });
        // The next item's keyword was already read by the boundary check.
        self.tok = match next {
            Peeked::Keyword(k, span) => self.lexer.take_peeked(k, span),
            _ => self.pull(),
        };
        sink.plain_primitive(&PlainPrimitive {
            keyword: k,
            keyword_span: kw.span,
            surface: surface.map(|span| Name { span }),
            numbers: &numbers,
            span: Span::new(kw.span.start, end),
        });
        self.plain = numbers;
        true
    }

    /// After a broken `surface`, `define` or `name` item: the name it was
    /// defining, so later uses are not reported again.
    fn poisoned_name(&self, k: Keyword, start: Span) -> Option<(Namespace, Name)> {
        let ns = match k {
            Keyword::Surface => Namespace::Surface,
            Keyword::Define => Namespace::Variable,
            Keyword::Name => Namespace::Object,
            _ => return None,
        };
        // The name is the token right after the keyword, if it was an
        // identifier: re-lex it from the text.
        let rest = self.text.get(start.end as usize..)?;
        let offset = rest.len() - rest.trim_start().len();
        let begin = start.end as usize + offset;
        let bytes = self.text.as_bytes();
        if !bytes.get(begin).is_some_and(u8::is_ascii_alphabetic) {
            return None;
        }
        let mut end = begin + 1;
        while bytes
            .get(end)
            .is_some_and(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
        {
            end += 1;
        }
        let word = &self.text[begin..end];
        if Keyword::from_word(word.as_bytes()).is_some() {
            return None;
        }
        Some((
            ns,
            Name {
                span: Span::new(begin as u32, end as u32),
            },
        ))
    }

    /// Parses one item. `Ok(None)` when an aggregate was opened instead.
    fn item_inner(&mut self, k: Keyword, sink: &mut dyn Sink) -> PResult<Option<ItemKind>> {
        use Keyword as K;
        let kind = match k {
            K::Eyep => {
                self.bump();
                let point = self.vec3("the eye position")?;
                let transforms = self.transforms()?;
                ItemKind::Eyep { point, transforms }
            }
            K::Lookp => {
                self.bump();
                ItemKind::Lookp(self.vec3("the look-at point")?)
            }
            K::Up => {
                self.bump();
                ItemKind::Up(self.vec3("the up vector")?)
            }
            K::Fov => {
                let kw = self.bump();
                let mut n = self.numbers_between(kw, 1, 2, "field of view angles")?;
                let vertical = if n.len() == 2 { n.pop() } else { None };
                let horizontal = n.pop().ok_or(Abort)?;
                ItemKind::Fov {
                    horizontal,
                    vertical,
                }
            }
            K::Aperture => {
                self.bump();
                ItemKind::Aperture(self.number("the aperture")?)
            }
            K::Focaldist => {
                self.bump();
                ItemKind::Focaldist(self.number("the focal distance")?)
            }
            K::Eyesep => {
                self.bump();
                ItemKind::Eyesep(self.number("the eye separation")?)
            }
            K::Screen | K::Resolution => {
                let kw = self.bump();
                let [x, y] = self.numbers_exact::<2>(kw, "x and y resolution")?;
                ItemKind::Screen { x, y }
            }
            K::Window => {
                let kw = self.bump();
                ItemKind::Window(self.numbers_exact::<4>(kw, "minx maxx miny maxy")?)
            }
            K::Crop => {
                let kw = self.bump();
                ItemKind::Crop(self.numbers_exact::<4>(kw, "left right bottom top")?)
            }
            K::Sample => {
                self.bump();
                let count = self.number("the number of samples")?;
                let jitter = if let Some(s) = self.eat_keyword(K::Jitter) {
                    Some((true, s))
                } else {
                    self.eat_keyword(K::Nojitter).map(|s| (false, s))
                };
                ItemKind::Sample { count, jitter }
            }
            K::Filter => {
                self.bump();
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
            K::Contrast => {
                self.bump();
                ItemKind::Contrast(self.vec3("the contrast thresholds")?)
            }
            K::Cutoff => {
                let kw = self.bump();
                ItemKind::Cutoff(self.intensity(kw, "cutoff")?)
            }
            K::Maxdepth => {
                self.bump();
                ItemKind::Maxdepth(self.number("the maximum ray depth")?)
            }
            K::Background => {
                self.bump();
                ItemKind::Background(self.vec3("the background colour")?)
            }
            K::Outfile => {
                self.bump();
                ItemKind::Outfile(self.file_name("an output file name")?)
            }
            K::Report => {
                self.bump();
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
            K::Shadowtransp => {
                self.bump();
                ItemKind::Shadowtransp
            }
            K::Frames => {
                self.bump();
                ItemKind::Frames(self.number("the number of frames")?)
            }
            K::Starttime => {
                self.bump();
                ItemKind::Starttime(self.number("the start time")?)
            }
            K::Shutter => {
                self.bump();
                ItemKind::Shutter(self.number("the shutter time")?)
            }
            K::Framelength => {
                self.bump();
                ItemKind::Framelength(self.number("the frame length")?)
            }
            K::Light => ItemKind::Light(self.light()?),
            K::Surface => {
                self.bump();
                let name = self.name("a surface name")?;
                let surface = if self.at_surface_start() {
                    self.misspelled_component()?;
                    Some(self.surface_spec()?)
                } else {
                    None
                };
                ItemKind::SurfaceDef { name, surface }
            }
            K::Applysurf => {
                self.bump();
                if !self.at_surface_start() {
                    return Err(self.expected("a surface"));
                }
                self.misspelled_component()?;
                ItemKind::ApplySurf(self.surface_spec()?)
            }
            K::Define => {
                self.bump();
                let name = self.name("a variable name")?;
                let value = self.number("the value")?;
                ItemKind::Define { name, value }
            }
            K::Print => {
                self.bump();
                ItemKind::Print(self.number("a value to print")?)
            }
            K::Atmosphere => self.atmosphere()?,
            K::Name => {
                let kw = self.bump();
                let starts_object = |t: Token| {
                    matches!(t.kind, TokenKind::Keyword(k) if is_primitive(k)
                        || matches!(k, K::Object | K::List | K::Grid | K::Union | K::Intersect | K::Difference))
                };
                // `name light sphere …`: the keyword is meant as the name
                // (lowering keeps such an object out, see `place`).
                let name = match self.keyword_as_name("an object name", starts_object) {
                    Some(name) => name,
                    None => self.name("an object name")?,
                };
                let def = NameDef {
                    keyword_span: kw.span,
                    name,
                };
                let t = self.peek();
                match t.kind {
                    TokenKind::Keyword(k2) if is_primitive(k2) || k2 == K::Object => {
                        self.item_keyword = Some((k2, t.span));
                        let instance = self.instance(Some(def), k2)?;
                        ItemKind::Instance(instance)
                    }
                    TokenKind::Keyword(
                        k2 @ (K::List | K::Grid | K::Union | K::Intersect | K::Difference),
                    ) => {
                        self.item_keyword = Some((k2, t.span));
                        self.open_aggregate(Some(def), kw.span.start, k2, sink)?;
                        return Ok(None);
                    }
                    _ => return Err(self.expected("an object after the name")),
                }
            }
            K::List | K::Grid | K::Union | K::Intersect | K::Difference => {
                let start = self.peek().span.start;
                self.open_aggregate(None, start, k, sink)?;
                return Ok(None);
            }
            k if is_primitive(k) || k == K::Object => ItemKind::Instance(self.instance(None, k)?),
            _ => return Err(self.expected("an item")),
        };
        Ok(Some(kind))
    }

    fn open_aggregate(
        &mut self,
        name: Option<NameDef>,
        head_start: u32,
        k: Keyword,
        sink: &mut dyn Sink,
    ) -> PResult<()> {
        let kw = self.bump();
        let kind = match k {
            Keyword::List => AggregateKind::List,
            Keyword::Grid => match self.numbers_exact::<3>(kw, "the grid size nx ny nz") {
                Ok(n) => AggregateKind::Grid(n),
                Err(Abort) => {
                    // Keep the structure: open the grid anyway so its `end`
                    // matches, with placeholder sizes.
                    let e = Expr::error(kw.span);
                    AggregateKind::Grid([e.clone(), e.clone(), e])
                }
            },
            Keyword::Union => AggregateKind::Union,
            Keyword::Intersect => AggregateKind::Intersect,
            _ => AggregateKind::Difference,
        };
        sink.begin_aggregate(AggregateHead {
            name,
            kind,
            keyword_span: kw.span,
            span: Span::new(head_start, self.prev_end),
        });
        let indent = if self.missing_ends > 0 {
            self.line_column(Span::point(head_start))
        } else {
            None
        };
        self.open.push(OpenAggregate {
            head_start,
            keyword: k,
            keyword_span: kw.span,
            indent,
            members_indented: None,
        });
        Ok(())
    }

    // ------------------------------------------------------------ objects

    fn instance(&mut self, name: Option<NameDef>, k: Keyword) -> PResult<Instance> {
        let object = if k == Keyword::Object {
            self.object_reference()?
        } else {
            Object::Primitive(self.primitive(k)?)
        };
        let (transforms, textures) = self.instance_tail();
        Ok(Instance {
            name,
            object,
            transforms,
            textures,
        })
    }

    /// Transforms then textures after an object. Errors inside are reported
    /// and the broken transform or texture is skipped.
    fn instance_tail(&mut self) -> (Vec<Transform>, Vec<Texture>) {
        let transforms = self.transforms().unwrap_or_default();
        let mut textures = Vec::new();
        while self.at_keyword(Keyword::Texture) {
            match self.texture() {
                Ok(t) => textures.push(t),
                Err(Abort) => {
                    // Skip the rest of the broken texture.
                    loop {
                        let t = self.peek();
                        match t.kind {
                            TokenKind::Eof => break,
                            TokenKind::Keyword(k)
                                if starts_item(k) || k == Keyword::End || k == Keyword::Texture =>
                            {
                                break
                            }
                            _ => {
                                self.bump();
                            }
                        }
                    }
                }
            }
        }
        (transforms, textures)
    }

    fn object_reference(&mut self) -> PResult<Object> {
        let kw = self.bump();
        // `object NAME` or `object SURFACE NAME`: an identifier followed by
        // another identifier or a component keyword is a surface.
        let surface = if self.surface_before_name() {
            Some(self.surface_spec()?)
        } else {
            None
        };
        // `object sphere` at the end of a line: a keyword meant as the name.
        let ends_reference = |p: &Parser, t: Token| match t.kind {
            TokenKind::Eof => true,
            TokenKind::Keyword(k) => {
                is_transform(k) || k == Keyword::Texture || p.starts_line(t.span)
            }
            _ => p.starts_line(t.span),
        };
        let next = self.peek_n(1);
        if ends_reference(self, next) && self.keyword_as_name("an object name", |_| true).is_some()
        {
            // Reported; no object can have that name, so the reference
            // is dropped rather than reported as undefined too.
            return Err(Abort);
        }
        let name = self.name("an object name")?;
        Ok(Object::Reference {
            keyword_span: kw.span,
            surface,
            name,
        })
    }

    /// For `object` and `heightfield`: does a surface come before the name?
    fn surface_before_name(&mut self) -> bool {
        let t = self.peek();
        match t.kind {
            TokenKind::Keyword(Keyword::Cursurf) => true,
            TokenKind::Keyword(k) if is_component(k) => true,
            TokenKind::Ident => {
                let next = self.peek_n(1);
                match next.kind {
                    TokenKind::Ident | TokenKind::Path => true,
                    TokenKind::Keyword(k) => is_component(k),
                    _ => false,
                }
            }
            _ => false,
        }
    }

    fn primitive(&mut self, k: Keyword) -> PResult<Primitive> {
        let kw = self.bump();
        let surface = if k == Keyword::Heightfield {
            if self.surface_before_name() {
                Some(self.surface_spec()?)
            } else {
                None
            }
        } else if self.at_surface_start() {
            Some(self.surface_spec()?)
        } else {
            None
        };
        let shape = self.shape(k, kw)?;
        Ok(Primitive {
            keyword: k,
            keyword_span: kw.span,
            surface,
            shape,
        })
    }

    fn shape(&mut self, k: Keyword, kw: Token) -> PResult<Shape> {
        use Keyword as K;
        Ok(match k {
            K::Sphere => {
                let [radius, x, y, z] = self.numbers_exact::<4>(kw, "radius and centre")?;
                Shape::Sphere {
                    radius,
                    center: [x, y, z],
                }
            }
            K::Box => {
                let n = self.numbers_exact::<6>(kw, "two opposite corners")?;
                let [a, b, c, d, e, f] = n;
                Shape::Box {
                    corner1: [a, b, c],
                    corner2: [d, e, f],
                }
            }
            K::Torus => {
                let [major, minor, cx, cy, cz, ax, ay, az] =
                    self.numbers_exact::<8>(kw, "two radii, centre and axis")?;
                Shape::Torus {
                    major,
                    minor,
                    center: [cx, cy, cz],
                    axis: [ax, ay, az],
                }
            }
            K::Blob => {
                let numbers = self.numbers_greedy();
                if numbers.len() < 6 || (numbers.len() - 1) % 5 != 0 {
                    self.arity_error(
                        kw,
                        &numbers,
                        "a threshold and then 5 numbers (strength, radius, x y z) per metaball",
                    );
                    return Err(Abort);
                }
                let mut it = numbers.into_iter();
                let threshold = it.next().ok_or(Abort)?;
                let mut balls = Vec::new();
                while let (Some(strength), Some(radius), Some(x), Some(y), Some(z)) =
                    (it.next(), it.next(), it.next(), it.next(), it.next())
                {
                    balls.push(Metaball {
                        strength,
                        radius,
                        center: [x, y, z],
                    });
                }
                Shape::Blob { threshold, balls }
            }
            K::Cylinder => {
                let [r, bx, by, bz, tx, ty, tz] =
                    self.numbers_exact::<7>(kw, "radius, base and top")?;
                Shape::Cylinder {
                    radius: r,
                    base: [bx, by, bz],
                    top: [tx, ty, tz],
                }
            }
            K::Cone => {
                let [rb, bx, by, bz, rt, tx, ty, tz] =
                    self.numbers_exact::<8>(kw, "base radius and point, top radius and point")?;
                Shape::Cone {
                    base_radius: rb,
                    base: [bx, by, bz],
                    top_radius: rt,
                    top: [tx, ty, tz],
                }
            }
            K::Disc => {
                let [r, cx, cy, cz, nx, ny, nz] =
                    self.numbers_exact::<7>(kw, "radius, centre and normal")?;
                Shape::Disc {
                    radius: r,
                    center: [cx, cy, cz],
                    normal: [nx, ny, nz],
                }
            }
            K::Plane => {
                let [px, py, pz, nx, ny, nz] =
                    self.numbers_exact::<6>(kw, "a point and a normal")?;
                Shape::Plane {
                    point: [px, py, pz],
                    normal: [nx, ny, nz],
                }
            }
            K::Triangle => {
                let numbers = self.numbers_greedy();
                let mut it = numbers.iter().cloned();
                let mut take3 = || -> Option<Vec3> { Some([it.next()?, it.next()?, it.next()?]) };
                let vertices = match numbers.len() {
                    9 => {
                        let (a, b, c) = (take3(), take3(), take3());
                        match (a, b, c) {
                            (Some(a), Some(b), Some(c)) => [
                                Vertex {
                                    point: a,
                                    normal: None,
                                    uv: None,
                                },
                                Vertex {
                                    point: b,
                                    normal: None,
                                    uv: None,
                                },
                                Vertex {
                                    point: c,
                                    normal: None,
                                    uv: None,
                                },
                            ],
                            _ => return Err(Abort),
                        }
                    }
                    18 => {
                        let mut v = Vec::with_capacity(3);
                        for _ in 0..3 {
                            match (take3(), take3()) {
                                (Some(p), Some(n)) => v.push(Vertex {
                                    point: p,
                                    normal: Some(n),
                                    uv: None,
                                }),
                                _ => return Err(Abort),
                            }
                        }
                        let [a, b, c]: [Vertex; 3] = v.try_into().map_err(|_| Abort)?;
                        [a, b, c]
                    }
                    _ => {
                        self.arity_error(kw, &numbers, "9 numbers (three vertices) or 18 (vertex, normal, vertex, normal, vertex, normal)");
                        return Err(Abort);
                    }
                };
                Shape::Triangle(Box::new(vertices))
            }
            K::Triangleuv => {
                let numbers = self.numbers_greedy();
                if numbers.len() != 24 {
                    self.arity_error(
                        kw,
                        &numbers,
                        "24 numbers: for each of the three vertices its position, normal and u v",
                    );
                    return Err(Abort);
                }
                let mut it = numbers.into_iter();
                let mut vertices = Vec::with_capacity(3);
                for _ in 0..3 {
                    let mut next = || it.next().ok_or(Abort);
                    let point = [next()?, next()?, next()?];
                    let normal = [next()?, next()?, next()?];
                    let uv = [next()?, next()?];
                    vertices.push(Vertex {
                        point,
                        normal: Some(normal),
                        uv: Some(uv),
                    });
                }
                let [a, b, c]: [Vertex; 3] = vertices.try_into().map_err(|_| Abort)?;
                Shape::Triangle(Box::new([a, b, c]))
            }
            K::Poly | K::Polygon => {
                let numbers = self.numbers_greedy();
                if numbers.len() < 9 || numbers.len() % 3 != 0 {
                    self.arity_error(kw, &numbers, "3 or more vertices of 3 numbers each");
                    return Err(Abort);
                }
                let mut vertices = Vec::with_capacity(numbers.len() / 3);
                let mut it = numbers.into_iter();
                while let (Some(x), Some(y), Some(z)) = (it.next(), it.next(), it.next()) {
                    vertices.push([x, y, z]);
                }
                Shape::Poly { vertices }
            }
            K::Heightfield => Shape::Heightfield {
                file: self.file_name("a height field file name")?,
            },
            _ => return Err(self.expected("a primitive")),
        })
    }

    // ------------------------------------------------------------ numbers

    /// Reads numbers while the next token can start one.
    fn numbers_greedy(&mut self) -> Vec<Expr> {
        let mut out = Vec::new();
        while self.peek().starts_number() {
            match self.number("a number") {
                Ok(e) => out.push(e),
                Err(Abort) => {
                    out.push(Expr::error(Span::point(self.prev_end)));
                    break;
                }
            }
        }
        out
    }

    /// Exactly `N` numbers after a keyword (read greedily, then checked).
    fn numbers_exact<const N: usize>(&mut self, kw: Token, what: &str) -> PResult<[Expr; N]> {
        let mut numbers = std::mem::take(&mut self.scratch);
        numbers.clear();
        loop {
            // Hot path: a plain number token, then as many plain numbers as
            // follow, read straight from the text by the lexer's fast path.
            let t = self.tok;
            if t.kind == TokenKind::Number {
                numbers.push(Expr {
                    kind: ExprKind::Number(t.value),
                    span: t.span,
                });
                if self.ahead_len > 0 {
                    self.bump();
                    continue;
                }
                let mut last = t;
                while let Some((value, span)) = self.lexer.fast_number() {
                    numbers.push(Expr {
                        kind: ExprKind::Number(value),
                        span,
                    });
                    last = Token {
                        kind: TokenKind::Number,
                        span,
                        value,
                    };
                }
                self.prev_end = last.span.end;
                self.prev = Some(last);
                self.tok = self.pull();
                continue;
            }
            if let TokenKind::Punct(c @ (b'-' | b'+')) = t.kind {
                let n = self.peek_n(1);
                if n.kind == TokenKind::Number {
                    self.bump();
                    self.bump();
                    let value = if c == b'-' { -n.value } else { n.value };
                    numbers.push(Expr {
                        kind: ExprKind::Number(value),
                        span: t.span.to(n.span),
                    });
                    continue;
                }
            }
            if !t.starts_number() {
                break;
            }
            match self.number("a number") {
                Ok(e) => numbers.push(e),
                Err(Abort) => {
                    self.scratch = numbers;
                    return Err(Abort);
                }
            }
        }
        self.exactly(kw, numbers, what)
    }

    /// The `N` numbers read for `kw` as an array, or the arity error (the
    /// scratch vector goes back for reuse either way).
    fn exactly<const N: usize>(
        &mut self,
        kw: Token,
        mut numbers: Vec<Expr>,
        what: &str,
    ) -> PResult<[Expr; N]> {
        if numbers.len() != N {
            self.arity_error(kw, &numbers, &format!("{N} numbers ({what})"));
            self.scratch = numbers;
            return Err(Abort);
        }
        let mut it = numbers.drain(..);
        let out = std::array::from_fn(|_| it.next().unwrap_or_else(|| Expr::error(kw.span)));
        drop(it);
        self.scratch = numbers;
        Ok(out)
    }

    /// Between `min` and `max` numbers.
    fn numbers_between(
        &mut self,
        kw: Token,
        min: usize,
        max: usize,
        what: &str,
    ) -> PResult<Vec<Expr>> {
        let numbers = self.numbers_greedy();
        if numbers
            .iter()
            .any(|e| matches!(e.kind, ExprKind::Error) && e.span.is_empty())
        {
            return Err(Abort);
        }
        if numbers.len() < min || numbers.len() > max {
            let expected = if min + 1 == max {
                format!("{min} or {max} numbers ({what})")
            } else {
                format!("{min} to {max} numbers ({what})")
            };
            self.arity_error(kw, &numbers, &expected);
            return Err(Abort);
        }
        Ok(numbers)
    }

    /// "`sphere` takes 4 numbers (radius and centre), found 3", at the
    /// keyword, with the numbers (or the token where one was expected)
    /// labelled.
    fn arity_error(&mut self, kw: Token, numbers: &[Expr], expected: &str) {
        if numbers.iter().any(Expr::has_error) {
            return; // already reported inside an expression
        }
        // What stopped the numbers was reported before (a macro call that
        // failed may have been the missing numbers).
        if self.peek().kind == TokenKind::Rejected || !self.wants(Severity::Error) {
            return;
        }
        let name = self.spelled(kw.span).to_string();
        let found = numbers.len();
        let next = self.peek();
        if next.is_punct(b')') {
            // `sphere 1 + 2) 0 0 0`: a `)` with no `(` stopped the numbers.
            // That is the mistake to show; the count it cut short is only a
            // consequence, and the recovery after this error would skip the
            // `)` without a word (RS015 was never reported here).
            let mut d = Diagnostic::new(codes::UNBALANCED_PARENTHESES, "unmatched `)`")
                .with_help(format!(
                    "a `(` is missing before it, or the `)` is one too many; `{name}` stopped reading numbers here"
                ));
            d = self.located(d, next.span, Some("no `(` to close".into()));
            d = self.located(d, kw.span, Some(format!("`{name}` needs {expected}")));
            self.emit(d);
            return;
        }
        let mut d = Diagnostic::new(
            codes::MISSING_ARGUMENTS,
            format!("`{name}` takes {expected}, found {found}"),
        );
        d = self.located(d, kw.span, Some(format!("`{name}` needs {expected}")));
        match (numbers.first(), numbers.last()) {
            (Some(first), Some(last)) => {
                d = self.located(
                    d,
                    first.span.to(last.span),
                    Some(format!(
                        "{found} number{}",
                        if found == 1 { "" } else { "s" }
                    )),
                );
            }
            _ => {
                d = self.located(
                    d,
                    next.span,
                    Some(format!(
                        "expected a number, found {}",
                        next.describe(self.text)
                    )),
                );
                d = self.number_letter_help(d, next);
            }
        }
        let usage = Keyword::from_word(name.as_bytes())
            .and_then(usage)
            .or_else(|| self.item_keyword.and_then(|(k, _)| usage(k)));
        if let (None, Some(u)) = (&d.help, usage) {
            d = d.with_help(format!("syntax: {u}"));
        }
        self.emit(d);
    }

    fn vec3(&mut self, what: &str) -> PResult<Vec3> {
        let kw = self.prev.unwrap_or(self.peek());
        self.numbers_exact::<3>(kw, what)
    }

    /// One or three numbers (light intensity, cutoff).
    fn intensity(&mut self, kw: Token, what: &str) -> PResult<Intensity> {
        let numbers = self.numbers_greedy();
        if numbers
            .iter()
            .any(|e| matches!(e.kind, ExprKind::Error) && e.span.is_empty())
        {
            return Err(Abort);
        }
        match numbers.len() {
            1 => Ok(Intensity::Gray(numbers.into_iter().next().ok_or(Abort)?)),
            3 => {
                let [r, g, b]: [Expr; 3] = numbers.try_into().map_err(|_| Abort)?;
                Ok(Intensity::Rgb([r, g, b]))
            }
            _ => {
                self.arity_error(
                    kw,
                    &numbers,
                    &format!("1 or 3 numbers ({what}: grey or r g b)"),
                );
                Err(Abort)
            }
        }
    }

    /// A number position: an optionally signed number, or `( expr )`.
    fn number(&mut self, what: &str) -> PResult<Expr> {
        let t = self.peek();
        match t.kind {
            TokenKind::Number => {
                self.bump();
                Ok(Expr {
                    kind: ExprKind::Number(t.value),
                    span: t.span,
                })
            }
            TokenKind::Punct(c @ (b'-' | b'+')) => {
                self.bump();
                let n = self.peek();
                match n.kind {
                    TokenKind::Number => {
                        // The sign is folded into the number: outside
                        // parentheses there is no operator that could bind
                        // tighter (LANGUAGE.md §2.4).
                        self.bump();
                        let value = if c == b'-' { -n.value } else { n.value };
                        Ok(Expr {
                            kind: ExprKind::Number(value),
                            span: t.span.to(n.span),
                        })
                    }
                    TokenKind::Punct(b'(') => {
                        let sign = c as char;
                        self.error_at(
                            codes::UNEXPECTED_TOKEN,
                            "a sign before `(` is not allowed outside parentheses".to_string(),
                            t.span.to(n.span),
                            "the reference reads only a number after a sign here",
                            Some(format!(
                                "move the sign inside: write `({sign}…)` instead of `{sign}(…)`"
                            )),
                        );
                        // Parse the parenthesised expression anyway.
                        let inner = self.paren_expr()?;
                        Ok(Expr {
                            kind: ExprKind::Error,
                            span: t.span.to(inner.span),
                        })
                    }
                    _ => Err(self.expected(what)),
                }
            }
            TokenKind::Punct(b'(') => self.paren_expr(),
            TokenKind::Ident => {
                // A bare name where a number is needed: the reference has no
                // such thing; variables must be parenthesised.
                let word = self.spelled(t.span).to_string();
                if self.wants(Severity::Error) {
                    let mut d = Diagnostic::new(
                        codes::UNEXPECTED_TOKEN,
                        format!("expected {what}, found name `{word}`"),
                    );
                    d = self.located(d, t.span, Some(format!("expected {what}")));
                    d = self.number_letter_help(d, t);
                    if d.help.is_none() {
                        d = d.with_help(format!(
                            "a variable must be written in parentheses where a number is expected: `({word})`"
                        ));
                    }
                    d = self.with_item_context(d);
                    self.emit(d);
                }
                Err(Abort)
            }
            _ => Err(self.expected(what)),
        }
    }

    /// `( expr )`. On an error inside, skips to the matching `)` and returns
    /// an error placeholder; `Abort` only if no `)` comes before the next item.
    fn paren_expr(&mut self) -> PResult<Expr> {
        let open = self.bump();
        if self.expr_depth == 0 {
            self.expr_ops = 0;
        }
        if self.expr_depth >= MAX_EXPR_DEPTH {
            self.error_at(
                codes::UNBALANCED_PARENTHESES,
                "expression nested too deeply".into(),
                open.span,
                "too many levels of parentheses",
                Some(format!("at most {MAX_EXPR_DEPTH} levels are supported")),
            );
            return self.skip_to_close(open);
        }
        self.expr_depth += 1;
        let outer = self.paren_open;
        self.paren_open = outer.or(Some(open.span));
        let inner = self.expr();
        self.paren_open = outer;
        self.expr_depth -= 1;
        match inner {
            Ok(e) => {
                if self.peek().is_punct(b')') {
                    let close = self.bump();
                    Ok(Expr {
                        kind: ExprKind::Paren(Box::new(e)),
                        span: open.span.to(close.span),
                    })
                } else {
                    let t = self.peek();
                    self.unclosed_paren(open, t);
                    self.skip_to_close(open)
                }
            }
            Err(Abort) => self.skip_to_close(open),
        }
    }

    /// The file ends inside parentheses: one error, at the `(` left open,
    /// and the end labelled after the last token (a label after the last
    /// newline would be on a line reports do not show).
    fn paren_never_closed(&mut self, open: Span) {
        let d = Diagnostic::new(codes::UNBALANCED_PARENTHESES, "this `(` is never closed")
            .with_help("close the expression with `)`");
        let d = self.located(d, open, Some("opened here".into()));
        let eof = Span::point(self.prev_end);
        let d = self.located(
            d,
            eof,
            Some("the file ends here, inside the parentheses".into()),
        );
        self.emit(d);
    }

    fn unclosed_paren(&mut self, open: Token, found: Token) {
        if found.kind == TokenKind::Rejected || !self.wants(Severity::Error) {
            return;
        }
        if found.kind == TokenKind::Eof {
            self.paren_never_closed(self.paren_open.unwrap_or(open.span));
            return;
        }
        let mut d = Diagnostic::new(
            codes::UNBALANCED_PARENTHESES,
            format!("expected `)`, found {}", found.describe(self.text)),
        );
        d = self.located(d, found.span, Some("expected `)` or an operator".into()));
        d = self.located(d, open.span, Some("to close this `(`".into()));
        d = self.number_letter_help(d, found);
        self.emit(d);
    }

    /// After an error inside parentheses: skip to the matching `)`.
    fn skip_to_close(&mut self, open: Token) -> PResult<Expr> {
        let mut depth = 1usize;
        loop {
            let t = self.peek();
            match t.kind {
                TokenKind::Punct(b'(') => depth += 1,
                TokenKind::Punct(b')') => {
                    depth -= 1;
                    if depth == 0 {
                        let close = self.bump();
                        return Ok(Expr::error(open.span.to(close.span)));
                    }
                }
                TokenKind::Eof => return Err(Abort),
                TokenKind::Keyword(k) if starts_item(k) || k == Keyword::End => return Err(Abort),
                _ => {}
            }
            self.bump();
        }
    }

    /// The expression grammar inside parentheses (LANGUAGE.md §4.2):
    /// `+ -` < `* / %` < unary `- +` < `^` (right-associative).
    fn expr(&mut self) -> PResult<Expr> {
        let mut lhs = self.product()?;
        loop {
            let op = match self.peek().kind {
                TokenKind::Punct(b'+') => BinaryOp::Add,
                TokenKind::Punct(b'-') => BinaryOp::Sub,
                _ => return Ok(lhs),
            };
            self.count_operator()?;
            self.bump();
            let rhs = self.product()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary {
                    op,
                    operands: Box::new([lhs, rhs]),
                },
                span,
            };
        }
    }

    /// Counts a binary operator against [`MAX_EXPR_OPERATORS`]; reports the
    /// expression once, at the first operator over the limit.
    fn count_operator(&mut self) -> PResult<()> {
        self.expr_ops += 1;
        if self.expr_ops <= MAX_EXPR_OPERATORS {
            return Ok(());
        }
        if self.expr_ops == MAX_EXPR_OPERATORS + 1 {
            let span = self.peek().span;
            self.error_at(
                codes::UNBALANCED_PARENTHESES,
                "expression too long".into(),
                span,
                "one operator too many",
                Some(format!(
                    "at most {MAX_EXPR_OPERATORS} operators are supported in one expression; build the value in steps with `define`"
                )),
            );
        }
        Err(Abort)
    }

    fn product(&mut self) -> PResult<Expr> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().kind {
                TokenKind::Punct(b'*') => BinaryOp::Mul,
                TokenKind::Punct(b'/') => BinaryOp::Div,
                TokenKind::Punct(b'%') => BinaryOp::Rem,
                _ => return Ok(lhs),
            };
            self.count_operator()?;
            self.bump();
            let rhs = self.unary()?;
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary {
                    op,
                    operands: Box::new([lhs, rhs]),
                },
                span,
            };
        }
    }

    fn unary(&mut self) -> PResult<Expr> {
        let t = self.peek();
        let op = match t.kind {
            TokenKind::Punct(b'-') => UnaryOp::Neg,
            TokenKind::Punct(b'+') => UnaryOp::Plus,
            _ => return self.power(),
        };
        self.bump();
        if self.expr_depth >= MAX_EXPR_DEPTH {
            self.error_at(
                codes::UNBALANCED_PARENTHESES,
                "expression nested too deeply".into(),
                t.span,
                "too many nested signs",
                None,
            );
            return Err(Abort);
        }
        self.expr_depth += 1;
        let operand = self.unary();
        self.expr_depth -= 1;
        let operand = operand?;
        let span = t.span.to(operand.span);
        Ok(Expr {
            kind: ExprKind::Unary {
                op,
                operand: Box::new(operand),
            },
            span,
        })
    }

    fn power(&mut self) -> PResult<Expr> {
        let base = self.atom()?;
        if !self.peek().is_punct(b'^') {
            return Ok(base);
        }
        self.bump();
        if self.expr_depth >= MAX_EXPR_DEPTH {
            let span = self.peek().span;
            self.error_at(
                codes::UNBALANCED_PARENTHESES,
                "expression nested too deeply".into(),
                span,
                "too many nested powers",
                None,
            );
            return Err(Abort);
        }
        self.expr_depth += 1;
        let exponent = self.unary();
        self.expr_depth -= 1;
        let exponent = exponent?;
        let span = base.span.to(exponent.span);
        Ok(Expr {
            kind: ExprKind::Binary {
                op: BinaryOp::Pow,
                operands: Box::new([base, exponent]),
            },
            span,
        })
    }

    /// The arguments of `name(`, up to its `)`.
    fn call_args(&mut self, name: Name, start: Span) -> PResult<Expr> {
        let mut args = Vec::new();
        loop {
            args.push(self.expr()?);
            let n = self.peek();
            match n.kind {
                TokenKind::Punct(b',') => {
                    self.bump();
                }
                TokenKind::Punct(b')') => {
                    let close = self.bump();
                    return Ok(Expr {
                        kind: ExprKind::Call(Box::new(Call { name, args })),
                        span: start.to(close.span),
                    });
                }
                _ => return Err(self.expected("`,` or `)` in the argument list")),
            }
        }
    }

    fn atom(&mut self) -> PResult<Expr> {
        let t = self.peek();
        match t.kind {
            TokenKind::Number => {
                self.bump();
                Ok(Expr {
                    kind: ExprKind::Number(t.value),
                    span: t.span,
                })
            }
            TokenKind::Ident => {
                self.bump();
                let name = Name { span: t.span };
                if !self.peek().is_punct(b'(') {
                    return Ok(Expr {
                        kind: ExprKind::Var(name),
                        span: t.span,
                    });
                }
                let open = self.bump();
                // Calls nest like parentheses (`sin(sin(…))`): same limit,
                // or the parser recursed until the stack overflowed.
                if self.expr_depth >= MAX_EXPR_DEPTH {
                    self.error_at(
                        codes::UNBALANCED_PARENTHESES,
                        "expression nested too deeply".into(),
                        open.span,
                        "too many nested calls",
                        Some(format!("at most {MAX_EXPR_DEPTH} levels are supported")),
                    );
                    return self.skip_to_close(open);
                }
                self.expr_depth += 1;
                let call = self.call_args(name, t.span);
                self.expr_depth -= 1;
                call
            }
            TokenKind::Punct(b'(') => self.paren_expr(),
            TokenKind::Path => {
                let word = self.spelled(t.span).to_string();
                let spaced = word.replace('/', " / ");
                self.error_at(
                    codes::PATH_IN_EXPRESSION,
                    format!("`{word}` is read as a file name, not a division"),
                    t.span,
                    "one file-name token",
                    Some(format!("put spaces around `/`: `{spaced}`")),
                );
                self.bump();
                Ok(Expr::error(t.span))
            }
            TokenKind::Keyword(k) => {
                self.error_at(
                    codes::KEYWORD_AS_NAME,
                    format!("keyword `{}` cannot be used as a variable", k.as_str()),
                    t.span,
                    "reserved word",
                    Some("keywords cannot name variables; choose another name".into()),
                );
                Err(Abort)
            }
            _ => Err(self.expected("a number, a name or `(`")),
        }
    }

    // ------------------------------------------------------------ names

    /// An item keyword on the line of the word before it, where a name is
    /// expected and `then` accepts the token after it, is a keyword meant
    /// as a name: reported as that (RS017) and consumed as the name, where
    /// [`Parser::name`] would take it for the next item, which then misses
    /// its own arguments: two errors for one mistake.
    fn keyword_as_name(&mut self, what: &str, then: impl Fn(Token) -> bool) -> Option<Name> {
        let t = self.peek();
        let TokenKind::Keyword(k) = t.kind else {
            return None;
        };
        if !(starts_item(k) || k == Keyword::End)
            || self.starts_line(t.span)
            || !then(self.peek_n(1))
        {
            return None;
        }
        self.reserved_word(k, t.span, what);
        self.bump();
        Some(Name { span: t.span })
    }

    fn reserved_word(&mut self, k: Keyword, span: Span, what: &str) {
        self.error_at(
            codes::KEYWORD_AS_NAME,
            format!("`{}` is a reserved word and cannot be {what}", k.as_str()),
            span,
            "reserved word",
            Some(format!(
                "rayshade's keywords can never be names; try `{}_1` or another word",
                k.as_str()
            )),
        );
    }

    fn name(&mut self, what: &str) -> PResult<Name> {
        let t = self.peek();
        match t.kind {
            TokenKind::Ident => {
                self.bump();
                Ok(Name { span: t.span })
            }
            TokenKind::Keyword(k) if !(starts_item(k) || k == Keyword::End) => {
                self.reserved_word(k, t.span, what);
                Err(Abort)
            }
            _ => Err(self.expected(what)),
        }
    }

    fn file_name(&mut self, what: &str) -> PResult<FileName> {
        let t = self.peek();
        match t.kind {
            TokenKind::Ident | TokenKind::Path => {
                self.bump();
                Ok(FileName {
                    span: t.span,
                    is_path: t.kind == TokenKind::Path,
                })
            }
            _ => {
                let a = self.expected(what);
                if let Some(last) = self.diags.last_mut() {
                    if last.help.is_none()
                        || last
                            .help
                            .as_deref()
                            .is_some_and(|h| h.starts_with("syntax"))
                    {
                        last.help = Some("a file name is a bare word or path (`planet.map`, `./maps/x.hf`); a name starting with a digit or containing spaces cannot be written".into());
                    }
                }
                Err(a)
            }
        }
    }

    // ------------------------------------------------------------ surfaces

    fn at_surface_start(&mut self) -> bool {
        match self.peek().kind {
            TokenKind::Ident => true,
            TokenKind::Keyword(Keyword::Cursurf) => true,
            TokenKind::Keyword(k) => is_component(k),
            _ => false,
        }
    }

    /// In a surface definition or `applysurf`, a name followed by a number
    /// is not a base surface (a base is followed by components or nothing)
    /// but a misspelt component: `surface red difuse 1 0 0`. Reported as
    /// that, once, rather than as an undefined surface `difuse` and then an
    /// unexpected number.
    fn misspelled_component(&mut self) -> PResult<()> {
        let t = self.peek();
        if t.kind != TokenKind::Ident || !self.peek_n(1).starts_number() {
            return Ok(());
        }
        if self.wants(Severity::Error) {
            let word = self.spelled(t.span).to_string();
            let components = Keyword::ALL.iter().filter(|k| is_component(**k));
            let help = match suggest(&word, components.clone().map(|k| k.as_str())) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!(
                    "a surface is made of components: {}",
                    components
                        .map(|k| format!("`{}`", k.as_str()))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            };
            let d = Diagnostic::new(
                codes::UNKNOWN_KEYWORD,
                format!("unknown surface component `{word}`"),
            )
            .with_help(help);
            let d = self.located(d, t.span, Some("not a surface component".into()));
            self.emit(d);
        }
        // Consumed, so that recovery does not take it for a misspelt item
        // keyword (a word at the start of a line) and report it again.
        self.bump();
        Err(Abort)
    }

    fn surface_spec(&mut self) -> PResult<SurfaceSpec> {
        let t = self.peek();
        let base = match t.kind {
            TokenKind::Ident => {
                self.bump();
                SurfaceBase::Named(Name { span: t.span })
            }
            TokenKind::Keyword(Keyword::Cursurf) => {
                self.bump();
                SurfaceBase::Cursurf(t.span)
            }
            _ => SurfaceBase::New,
        };
        let mut components = Vec::new();
        loop {
            let c = self.peek();
            match c.kind {
                TokenKind::Keyword(k) if is_component(k) => components.push(self.component(k)?),
                _ => break,
            }
        }
        if matches!(base, SurfaceBase::New) && components.is_empty() {
            return Err(self.expected("a surface"));
        }
        Ok(SurfaceSpec {
            base,
            components,
            span: Span::new(t.span.start, self.prev_end),
        })
    }

    fn component(&mut self, k: Keyword) -> PResult<Component> {
        use Keyword as K;
        let kw = self.bump();
        let saved = self.item_keyword;
        let kind = match k.canonical() {
            K::Ambient => ComponentKind::Ambient(self.color_of(kw, "ambient colour")?),
            K::Diffuse => ComponentKind::Diffuse(self.color_of(kw, "diffuse colour")?),
            K::Specular => ComponentKind::Specular(self.color_of(kw, "specular colour")?),
            K::Body => ComponentKind::Body(self.color_of(kw, "body colour")?),
            K::Specpow => ComponentKind::Specpow(self.one_of(kw, "Phong exponent")?),
            K::Extinct => ComponentKind::Extinct(self.one_of(kw, "extinction")?),
            K::Reflect => ComponentKind::Reflect(self.one_of(kw, "reflectivity")?),
            K::Transp => ComponentKind::Transp(self.one_of(kw, "transparency")?),
            K::Index => ComponentKind::Index(self.one_of(kw, "index of refraction")?),
            K::Translu => {
                let [strength, r, g, b, exponent] =
                    self.numbers_take::<5>(kw, "strength, colour and exponent")?;
                ComponentKind::Translu {
                    strength,
                    color: [r, g, b],
                    exponent,
                }
            }
            _ => ComponentKind::Noshadow,
        };
        self.item_keyword = saved;
        Ok(Component {
            kind,
            keyword: k,
            keyword_span: kw.span,
            span: Span::new(kw.span.start, self.prev_end),
        })
    }

    fn color_of(&mut self, kw: Token, what: &str) -> PResult<Vec3> {
        self.numbers_take::<3>(kw, what)
    }

    fn one_of(&mut self, kw: Token, what: &str) -> PResult<Expr> {
        let [e] = self.numbers_take::<1>(kw, what)?;
        Ok(e)
    }

    /// Exactly `N` numbers, not greedy: surface components are followed by
    /// the primitive's own numbers (`sphere diffuse 1 0 0  1 0 0 0`), so
    /// they take what they need and leave the rest, as the reference does.
    fn numbers_take<const N: usize>(&mut self, kw: Token, what: &str) -> PResult<[Expr; N]> {
        let mut numbers = std::mem::take(&mut self.scratch);
        numbers.clear();
        while numbers.len() < N && self.peek().starts_number() {
            match self.number("a number") {
                Ok(e) => numbers.push(e),
                Err(Abort) => {
                    self.scratch = numbers;
                    return Err(Abort);
                }
            }
        }
        self.exactly(kw, numbers, what)
    }

    // ------------------------------------------------------------ lights

    fn light(&mut self) -> PResult<Light> {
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

    // ------------------------------------------------------------ atmosphere

    fn atmosphere(&mut self) -> PResult<ItemKind> {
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

    // ------------------------------------------------------------ transforms

    fn transforms(&mut self) -> PResult<Vec<Transform>> {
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

    fn transform(&mut self, k: Keyword) -> PResult<Transform> {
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

    fn transform_args(&mut self, k: Keyword, kw: Token) -> PResult<TransformKind> {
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

    // ------------------------------------------------------------ textures

    fn texture(&mut self) -> PResult<Texture> {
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

    fn texture_kind(&mut self) -> PResult<TextureKind> {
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
                let colormap = if matches!(self.peek().kind, TokenKind::Ident | TokenKind::Path) {
                    Some(self.file_name("a colormap file")?)
                } else {
                    None
                };
                TextureKind::Marble(colormap)
            }
            K::Fbm => {
                let kw = self.bump();
                let [offset, scale, h, lambda, octaves, threshold] =
                    self.numbers_exact::<6>(kw, "offset scale H lambda octaves threshold")?;
                let colormap = if matches!(self.peek().kind, TokenKind::Ident | TokenKind::Path) {
                    Some(self.file_name("a colormap file")?)
                } else {
                    None
                };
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
            K::Stripe => {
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
                TextureKind::Stripe {
                    surface,
                    width,
                    bump,
                    mapping,
                }
            }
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
            K::Image => {
                self.bump();
                let file = self.file_name("an image file name")?;
                let mut options = Vec::new();
                loop {
                    let o = self.peek();
                    let opt = match o.kind {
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
                        _ => break,
                    };
                    options.push(opt);
                }
                TextureKind::Image { file, options }
            }
            _ => return Err(self.texture_kind_expected()),
        };
        Ok(kind)
    }

    fn texture_kind_expected(&mut self) -> Abort {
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

    fn mapping(&mut self) -> PResult<Mapping> {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses with or without the fast lane.
    fn parse_lane(text: &str, fast: bool) -> (File, Diagnostics) {
        let unit = SourceUnit::from_text("t.ray", text);
        let mut diags = Diagnostics::new();
        let mut builder = TreeBuilder::default();
        let mut parser = Parser::new(&unit.text, &unit.map, LexOptions::default(), &mut diags);
        parser.fast_lane = fast;
        parser.file(&mut builder);
        let comments = parser.finish();
        (builder.finish(comments), diags)
    }

    #[test]
    fn fast_lane_builds_the_same_items() {
        let cases = [
            "sphere 1 0 0 0\nsphere s 0.5 -1 2.25 3\nbox 0 0 0 1 1 1 end",
            "cone 1 0 0 0 0.5 0 0 1 cylinder s 1 0 0 0 0 0 1 disc 1 0 0 0 0 0 1",
            "plane 0 0 0 0 0 1 torus 2 0.5 0 0 0 0 0 1",
            "triangle 0 0 0 1 0 0 0 1 0\ntriangle 0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1",
            "triangleuv 0 0 0 0 0 1 0 0 1 0 0 0 0 1 1 0 0 1 0 0 0 1 0 1",
            "polygon s\n0 0 0 1 0 0 1 1 0\n0 1 0\nblob 0.5 1 1 0 0 0 1 1 1 0 0",
            "sphere 1 0 0 0 translate 1 0 0\nsphere 1 0 0 /* c */ 0\nsphere 1 0 0 1e1",
            "sphere 1 0 0\nsphere 1 0 0 0 0\nsphere diffuse 1 0 0 1 0 0 0\nsphere 1 (2) 0 0",
            "sphere - 1 0 0 0 sphere 1.5.3 0 0 0 sphere 1 0 0 0x",
            "list sphere 1 0 0 0 end sphere s 1 0 0 0 texture wood",
        ];
        for text in cases {
            let (fast, fd) = parse_lane(text, true);
            let (slow, sd) = parse_lane(text, false);
            assert_eq!(fast, slow, "{text}");
            let f: Vec<_> = fd
                .iter()
                .map(|d| (d.code.code, d.message.clone()))
                .collect();
            let s: Vec<_> = sd
                .iter()
                .map(|d| (d.code.code, d.message.clone()))
                .collect();
            assert_eq!(f, s, "{text}");
        }
    }

    #[test]
    fn replayed_runs_parse_like_the_parser() {
        let text = "surface s diffuse 1 0 0\nsphere 1 0 0 0\nsphere s 1 2 3 4\nbox 0 0 0 1 1 1\n\
            list\nsphere 1 0 0 0\nsphere 2 0 0 0\nend\nname n\nsphere 1 0 0 0\nfilter box 2\n\
            sphere 1 0 0 0 translate 1 0 0\n/* sphere 1 0 0 0\nsphere 2 0 0 0 */\nsphere 3 0 0 0\n\
            poly 0 0 0 1 0 0 1 1 0\nsphere 1 0 0\nsphere 9 9 9 9\ncone 1 0 0 0 2 0 0 1";
        let unit = SourceUnit::from_text("t.ray", text);
        let mut plain_diags = Diagnostics::new();
        let plain = parse_tree(&unit, LexOptions::default(), &mut plain_diags);
        let describe =
            |d: &Diagnostics| -> Vec<_> { d.iter().map(|d| (d.code.code, d.primary())).collect() };
        let mut replayed = 0;
        for start in 0..=text.len() as u32 {
            let run = read_plain_run(&unit, LexOptions::default(), start);
            let used = std::cell::Cell::new(false);
            let mut read = || {
                used.set(true);
                std::mem::take(&mut PlainRun { ..run_copy(&run) })
            };
            let mut diags = Diagnostics::new();
            let mut builder = TreeBuilder::default();
            let parsed = parse_with_prescan(
                &unit,
                LexOptions::default(),
                &mut builder,
                &mut diags,
                start,
                &mut read,
            );
            let tree = builder.finish(parsed.comments);
            assert_eq!(tree, plain, "split at {start}");
            assert_eq!(describe(&diags), describe(&plain_diags), "split at {start}");
            if used.get() && !run.records.is_empty() {
                replayed += 1;
            }
        }
        assert!(replayed >= 8, "only {replayed} split points replayed a run");
        // The split finder picks a line after a complete item.
        let at = plain_split_point(text, 0, text.len()).unwrap() as usize;
        assert!(
            text[at..].starts_with("sphere 1 0 0 0\nsphere s"),
            "{}",
            &text[at..]
        );
    }

    fn run_copy(run: &PlainRun) -> PlainRun {
        PlainRun {
            start: run.start,
            end: run.end,
            records: run.records.clone(),
            numbers: run.numbers.clone(),
        }
    }

    fn parse_str(text: &str) -> (File, Diagnostics) {
        let unit = SourceUnit::from_text("t.ray", text);
        let mut diags = Diagnostics::new();
        let file = parse_tree(&unit, LexOptions::default(), &mut diags);
        (file, diags)
    }

    fn codes_of(d: &Diagnostics) -> Vec<&'static str> {
        d.iter().map(|d| d.code.code).collect()
    }

    #[test]
    fn corpus_files_without_directives_parse_cleanly() {
        let dirs = [
            "../shared/corpus/rayshade4-examples",
            "../shared/corpus/spd",
        ];
        let mut seen = 0;
        for dir in dirs {
            let Ok(entries) = std::fs::read_dir(dir) else {
                continue;
            };
            for e in entries.flatten() {
                let p = e.path();
                if p.extension().and_then(|s| s.to_str()) != Some("ray") {
                    continue;
                }
                let text = std::fs::read_to_string(&p).unwrap();
                if text.lines().any(|l| l.trim_start().starts_with('#')) {
                    continue;
                }
                let (file, d) = parse_str(&text);
                let errors: Vec<_> = d.iter().filter(|d| d.severity == Severity::Error).collect();
                assert!(errors.is_empty(), "{}: {:#?}", p.display(), errors);
                assert!(!file.items.is_empty());
                seen += 1;
            }
        }
        assert!(seen >= 20, "only {seen} corpus files found");
    }

    #[test]
    fn aggregates_nest_and_close() {
        let (file, d) = parse_str("name a list sphere 1 0 0 0 union box 0 0 0 1 1 1 sphere 1 0 0 0 end end scale 2 2 2\nobject a");
        assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
        assert_eq!(file.items.len(), 2);
        let ItemKind::Instance(inst) = &file.items[0].kind else {
            panic!()
        };
        assert!(inst.name.is_some());
        assert_eq!(inst.transforms.len(), 1);
        let Object::Aggregate(agg) = &inst.object else {
            panic!()
        };
        assert_eq!(agg.items.len(), 2);
    }

    #[test]
    fn triangle_forms_and_poly() {
        let (file, d) = parse_str(
            "triangle 0 0 0 1 0 0 0 1 0\ntriangle s 0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1\ntriangleuv 0 0 0 0 0 1 0 0 1 0 0 0 0 1 1 0 0 1 0 0 0 1 0 1\npolygon 0 0 0 1 0 0 1 1 0 0 1 0",
        );
        assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
        assert_eq!(file.items.len(), 4);
        let ItemKind::Instance(i) = &file.items[1].kind else {
            panic!()
        };
        let Object::Primitive(p) = &i.object else {
            panic!()
        };
        assert!(p.surface.is_some());
        let Shape::Triangle(v) = &p.shape else {
            panic!()
        };
        assert!(v[0].normal.is_some());
    }

    #[test]
    fn expressions_follow_reference_precedence() {
        let (file, d) = parse_str("sphere (-2^2) (2^3^2) (8/2/2) (-2*3^2)");
        assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
        let ItemKind::Instance(i) = &file.items[0].kind else {
            panic!()
        };
        let Object::Primitive(p) = &i.object else {
            panic!()
        };
        let Shape::Sphere { radius, .. } = &p.shape else {
            panic!()
        };
        // -2^2 = -(2^2)
        let ExprKind::Paren(inner) = &radius.kind else {
            panic!()
        };
        assert!(matches!(
            inner.kind,
            ExprKind::Unary {
                op: UnaryOp::Neg,
                ..
            }
        ));
    }

    /// Parses twice as lowering does: again with the number of aggregates
    /// the first parse left open. The tree of the second parse, as nested
    /// keywords, and the diagnostics (`CODE@offset` of the primary label).
    fn parse_repaired(text: &str) -> (String, Vec<String>) {
        fn shape(items: &[Item], out: &mut String) {
            for item in items {
                if let ItemKind::Instance(inst) = &item.kind {
                    match &inst.object {
                        Object::Aggregate(a) => {
                            out.push_str(match a.head.kind {
                                AggregateKind::List => "list[",
                                AggregateKind::Grid(_) => "grid[",
                                AggregateKind::Union => "union[",
                                AggregateKind::Intersect => "intersect[",
                                AggregateKind::Difference => "difference[",
                            });
                            shape(&a.items, out);
                            out.push_str("] ");
                        }
                        Object::Primitive(p) => out.push_str(&format!("{} ", p.keyword.as_str())),
                        Object::Reference { .. } => out.push_str("object "),
                    }
                } else if let ItemKind::Error { .. } = item.kind {
                    out.push_str("error ");
                } else {
                    out.push_str("option ");
                }
            }
        }
        let unit = SourceUnit::from_text("t.ray", text);
        let mut first = Diagnostics::new();
        let parsed = parse_unit(
            &unit,
            ParseOptions::default(),
            &mut TreeBuilder::default(),
            &mut first,
        );
        let options = ParseOptions {
            missing_ends: parsed.unclosed,
            ..ParseOptions::default()
        };
        let mut diags = Diagnostics::new();
        let mut builder = TreeBuilder::default();
        let again = parse_unit(&unit, options, &mut builder, &mut diags);
        let file = builder.finish(again.comments);
        let mut out = String::new();
        shape(&file.items, &mut out);
        let found = diags
            .iter()
            .map(|d| format!("{}@{}", d.code.code, d.primary().map_or(0, |s| s.start)))
            .collect();
        (out.trim_end().replace(" ]", "]"), found)
    }

    #[test]
    fn missing_ends_are_placed_by_the_layout() {
        // The grid's members end before the line at its column.
        let (tree, d) =
            parse_repaired("list\n  grid 2 2 2\n    sphere 1 0 0 0\n  sphere 1 2 0 0\nend\n");
        assert_eq!(tree, "list[grid[sphere] sphere]");
        assert_eq!(d, ["RS013@7"]);
        // An `end` left of the innermost head closes an outer one.
        let (tree, d) = parse_repaired("list\n  list\n    sphere 1 0 0 0\nend\nsphere 1 0 0 0\n");
        assert_eq!(tree, "list[list[sphere]] sphere");
        assert_eq!(d, ["RS013@7"]);
        // An item only the top level allows closes what is missing.
        let (tree, d) = parse_repaired("list\nsphere 1 0 0 0\neyep 0 0 1\nsphere 1 0 0 0\n");
        assert_eq!(tree, "list[sphere] option sphere");
        assert_eq!(d, ["RS013@0"]);
        // Without indentation to go by: at the end of the file, as before.
        let (tree, d) = parse_repaired("list\nlist\nsphere 1 0 0 0\nend\nsphere 1 0 0 0\n");
        assert_eq!(tree, "list[list[sphere] sphere]");
        assert_eq!(d, ["RS013@0"]);
        // An `end` at the head's column is the head's own; members on the
        // head's line do not decide the indentation.
        let (tree, d) = parse_repaired(
            "list\n  union sphere 1 0 0 0\n    sphere 1 1 0 0\n  end\n  sphere 1 0 0 0\n",
        );
        assert_eq!(tree, "list[union[sphere sphere] sphere]");
        assert_eq!(d, ["RS013@0"]);
        // Two missing: each closed where its members end.
        let (tree, d) = parse_repaired("list\n  grid 2 2 2\n    sphere 1 0 0 0\n  list\n    sphere 1 0 0 0\n  sphere 1 0 0 0\nend\n");
        assert_eq!(tree, "list[grid[sphere] list[sphere] sphere]");
        assert_eq!(d, ["RS013@7", "RS013@39"]);
    }

    #[test]
    fn rejected_text_is_passed_over_quietly() {
        let text = "sphere 1 0 0 BAD\nBAD translate 1 0 0\nlist\n  sphere 1 0 0 0\n  BAD\nend\nsphere (1 + BAD) 0 0 0\n";
        let mut unit = SourceUnit::from_text("t.ray", text);
        unit.map.rejected = text
            .match_indices("BAD")
            .map(|(i, _)| Span::new(i as u32, i as u32 + 3))
            .collect();
        let mut diags = Diagnostics::new();
        let file = parse_tree(&unit, LexOptions::default(), &mut diags);
        assert_eq!(codes_of(&diags), Vec::<&str>::new(), "{diags:#?}");
        let kinds: Vec<bool> = file
            .items
            .iter()
            .map(|i| matches!(i.kind, ItemKind::Error { .. }))
            .collect();
        // The first sphere (with the line after it, skipped as the rest of
        // it) is an error; the list keeps its sphere and gets an error member
        // (so that it is not "empty"); the last sphere has an error for its
        // radius (which lowering leaves out quietly).
        assert_eq!(kinds, [true, false, false]);
        let ItemKind::Instance(Instance {
            object: Object::Aggregate(list),
            ..
        }) = &file.items[1].kind
        else {
            panic!("{:?}", file.items[1]);
        };
        assert!(matches!(list.items[1].kind, ItemKind::Error { .. }));
        // Without the marks, the same text has its ordinary errors.
        let (_, d) = parse_str(text);
        assert!(d.error_count() >= 3, "{d:#?}");
        // A file ending in a comment never closed: the list's `end` may be
        // in it, so it is not reported as unclosed.
        let (_, d) = parse_str("list\n  sphere 1 0 0 0\n  /* never closed\nend\n");
        assert_eq!(codes_of(&d), ["RS001"]);
    }

    #[test]
    fn errors_are_all_reported_and_parsing_goes_on() {
        let (file, d) = parse_str(
            "sphere 1 0 0\nsamples 4\nsphere 1 0 0 0\nbox 0 0 0 1 1 1 1\nend\nlist sphere 1 0 0 0",
        );
        let c = codes_of(&d);
        assert_eq!(
            c,
            vec!["RS012", "RS011", "RS012", "RS014", "RS013"],
            "{:#?}",
            d
        );
        // The good sphere and the list survive.
        assert!(
            file.items
                .iter()
                .filter(|i| matches!(i.kind, ItemKind::Instance(_)))
                .count()
                >= 2
        );
    }

    #[test]
    fn invalid_characters_are_skipped() {
        let (file, d) = parse_str("sphere 1 0 0 0; { sphere 2 0 0 0 }");
        assert_eq!(codes_of(&d), vec!["RS002", "RS002", "RS002"]);
        assert_eq!(file.items.len(), 2);
    }

    #[test]
    fn deep_nesting_does_not_recurse() {
        let n = 20_000;
        let text = format!("{}sphere 1 0 0 0 {}", "list ".repeat(n), "end ".repeat(n));
        let (file, d) = parse_str(&text);
        assert!(d.as_slice().is_empty());
        assert_eq!(file.items.len(), 1);
        // Unclosed: one diagnostic per open aggregate, capped.
        let text = "list ".repeat(n);
        let (_, d) = parse_str(&text);
        assert!(d.error_count() >= 1 && d.error_count() <= 3);
    }

    #[test]
    fn deep_expressions_are_bounded() {
        let text = format!("sphere {}1{} 0 0 0", "(".repeat(5000), ")".repeat(5000));
        let (_, d) = parse_str(&text);
        assert!(codes_of(&d).contains(&"RS015"));
    }

    #[test]
    fn object_and_heightfield_surface_lookahead() {
        let (file, d) = parse_str(
            "object s1 csg\nobject csg\nheightfield txt001 hf000.tga\nheightfield hf000.tga",
        );
        assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
        let surf = |i: usize| match &file.items[i].kind {
            ItemKind::Instance(Instance {
                object: Object::Reference { surface, .. },
                ..
            }) => surface.is_some(),
            ItemKind::Instance(Instance {
                object: Object::Primitive(p),
                ..
            }) => p.surface.is_some(),
            _ => panic!(),
        };
        assert!(surf(0) && !surf(1) && surf(2) && !surf(3));
    }

    #[test]
    fn inline_components_take_only_their_numbers() {
        let (file, d) = parse_str(
            "sphere diffuse 0 1 0  1 0 0 0\nplane ambient .1 .1 .1 diffuse .7 .7 .7 0 0 0  0 0 1\nsphere translu 1 1 1 1 5 2 0 0 0",
        );
        assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
        assert_eq!(file.items.len(), 3);
    }

    #[test]
    fn options_in_aggregates_are_rejected() {
        let (_, d) = parse_str("list light 1 point 0 0 0 sphere 1 0 0 0 end");
        assert_eq!(codes_of(&d), vec!["RS016"]);
    }

    #[test]
    fn path_in_expression() {
        let (_, d) = parse_str("sphere (a/b) 0 0 0");
        assert_eq!(codes_of(&d), vec!["RS018"]);
    }
}
