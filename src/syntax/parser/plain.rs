//! The fast lane for plain primitives, and runs of them read ahead by
//! another thread.

use crate::diagnostic::Diagnostics;
use crate::span::{SourceUnit, Span};
use crate::syntax::ast::*;
use crate::syntax::lexer::{LexOptions, Peeked};
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::{is_primitive, starts_item};
use super::plain_run::{PlainRecord, PlainRun};
use super::Sink;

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

impl<'a> Parser<'a> {
    /// Replays the run read ahead from the current position, then goes on
    /// after it, in the state the fast lane would have left.
    pub(super) fn replay_prescan(&mut self, sink: &mut dyn Sink) {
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

    /// The fast lane for the overwhelmingly common primitive: keyword,
    /// optional surface name, plain numbers, and nothing after it (the next
    /// word is an item keyword, `end`, or the end of the file). Scans the
    /// text directly and hands the sink a [`PlainPrimitive`] (whose default
    /// handling builds exactly the item the general path would); anything
    /// else (a comment, an expression, a transform, the wrong count of
    /// numbers) makes it give up and rewind, and the general path, with its
    /// diagnostics, takes over.
    pub(super) fn fast_primitive(&mut self, k: Keyword, sink: &mut dyn Sink) -> bool {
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
}
