//! The parts of parsed items that lint rules point at and edit, kept from
//! the one parse the front end makes.
//!
//! Lowering turns items into nodes and drops the tree (a million spheres
//! never exist as one). The rules that offer fixes need a few spans the
//! scene does not keep: where each vertex of a polygon is written, which
//! number of a box is a face, a grid's head, a spot light's last number. They
//! are noted here as the parser hands the items on, under exactly the
//! options (`-u`, `-D`, `-I`) it read them with, so a rule sees what
//! `check` saw. Only those kinds are noted, as flat spans: a unit of
//! spheres keeps nothing.

use crate::span::Span;
use crate::syntax::ast::{self, ExprKind, Item, ItemKind, Object, Shape};
use crate::syntax::parser::{PlainPrimitive, PlainRun};
use crate::syntax::token::Keyword;

/// One noted part: its span in the unit text, and whether it was written
/// as a number literal (not an expression or a variable; vertices: never).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Part {
    pub span: Span,
    pub literal: bool,
}

/// What is noted of an item, by the kind of item.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PartsOf {
    /// A `poly`'s or a triangle's vertices (without vertex normals): one
    /// part per vertex, from its first number to its last.
    Vertices,
    /// A `box`'s six numbers, in written order.
    BoxCorners,
    /// A `disc`'s normal: its three numbers.
    DiscNormal,
    /// A `grid`'s head: the keyword and its three sizes.
    GridHead,
    /// A spot light's exponent, the number before the optional angles.
    SpotCoef,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Entry {
    /// The start of the item's keyword: a node's (and a light's) span
    /// starts there, so it is the key the rules look up.
    at: u32,
    what: PartsOf,
    /// Bit `i` set: part `i` is a number literal (boxes and discs).
    literal: u8,
    /// The item's parts are `spans[first..]` up to the next entry's.
    first: u32,
}

/// The noted parts of a unit's items, in text order: 12 bytes an item
/// and 8 a part (a million flat triangles: 36 MB).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ItemParts {
    entries: Vec<Entry>,
    spans: Vec<Span>,
    /// Whether the `note_*` calls keep anything (a command that never
    /// lints turns it off, [`crate::lower::LowerOptions::item_parts`]).
    pub noting: bool,
}

impl ItemParts {
    /// The parts noted for the item whose keyword starts at `at`, if it is
    /// of the kind `what`.
    pub fn get(&self, at: u32, what: PartsOf) -> Option<Vec<Part>> {
        let i = self.entries.binary_search_by_key(&at, |e| e.at).ok()?;
        let e = self.entries[i];
        if e.what != what {
            return None;
        }
        let end = self
            .entries
            .get(i + 1)
            .map_or(self.spans.len(), |n| n.first as usize);
        let spans = self.spans.get(e.first as usize..end)?;
        Some(
            spans
                .iter()
                .enumerate()
                .map(|(k, &span)| Part {
                    span,
                    literal: k < 8 && e.literal & (1 << k) != 0,
                })
                .collect(),
        )
    }

    /// Starts an entry; false (and nothing is noted) if it would break the
    /// text order, which the parser's items always keep.
    fn open(&mut self, at: u32, what: PartsOf) -> bool {
        if self.entries.last().is_some_and(|e| e.at >= at) {
            return false;
        }
        self.entries.push(Entry {
            at,
            what,
            literal: 0,
            first: self.spans.len() as u32,
        });
        true
    }

    /// Adds a part to the last entry (one of its first eight).
    fn push_part(&mut self, span: Span, literal: bool) {
        if let Some(e) = self.entries.last_mut() {
            let k = self.spans.len() - e.first as usize;
            if literal && k < 8 {
                e.literal |= 1 << k;
            }
        }
        self.spans.push(span);
    }

    fn push(&mut self, e: &ast::Expr) {
        self.push_part(e.span, matches!(e.kind, ExprKind::Number(_)));
    }

    /// Notes a complete item, with the members of an aggregate assembled
    /// as a tree (in text order, without recursion).
    pub fn note_item(&mut self, item: &Item) {
        if !self.noting {
            return;
        }
        let mut stack = vec![std::slice::from_ref(item).iter()];
        while let Some(items) = stack.last_mut() {
            let Some(item) = items.next() else {
                stack.pop();
                continue;
            };
            match &item.kind {
                ItemKind::Instance(inst) => match &inst.object {
                    Object::Primitive(p) => self.note_shape(p.keyword_span.start, &p.shape),
                    Object::Aggregate(agg) => {
                        self.note_head(&agg.head);
                        stack.push(agg.items.iter());
                    }
                    Object::Reference { .. } => {}
                },
                ItemKind::Light(light) => self.note_light(item.span.start, light),
                _ => {}
            }
        }
    }

    /// Notes an aggregate's head (announced before its members).
    pub fn note_head(&mut self, head: &ast::AggregateHead) {
        if !self.noting {
            return;
        }
        let ast::AggregateKind::Grid(_) = head.kind else {
            return;
        };
        // The head's span starts at a `name` before the keyword.
        let span = Span::new(head.keyword_span.start, head.span.end);
        if self.open(head.keyword_span.start, PartsOf::GridHead) {
            self.push_part(span, false);
        }
    }

    /// A light's span (the key) starts at `light`, before its intensity.
    fn note_light(&mut self, at: u32, light: &ast::Light) {
        let ast::LightKind::Spot { coef, .. } = &light.kind else {
            return;
        };
        if self.open(at, PartsOf::SpotCoef) {
            self.push(coef);
        }
    }

    fn note_shape(&mut self, at: u32, shape: &Shape) {
        let what = match shape {
            Shape::Poly { .. } => PartsOf::Vertices,
            Shape::Triangle(vs) if vs.iter().all(|v| v.normal.is_none()) => PartsOf::Vertices,
            Shape::Box { .. } => PartsOf::BoxCorners,
            Shape::Disc { .. } => PartsOf::DiscNormal,
            _ => return,
        };
        if !self.open(at, what) {
            return;
        }
        match shape {
            Shape::Poly { vertices } => {
                for v in vertices {
                    self.vertex(v[0].span.to(v[2].span));
                }
            }
            Shape::Triangle(vs) => {
                for v in vs.iter() {
                    self.vertex(v.point[0].span.to(v.point[2].span));
                }
            }
            Shape::Box { corner1, corner2 } => {
                corner1.iter().chain(corner2).for_each(|e| self.push(e));
            }
            Shape::Disc { normal, .. } => normal.iter().for_each(|e| self.push(e)),
            _ => {}
        }
    }

    fn vertex(&mut self, span: Span) {
        self.push_part(span, false);
    }

    /// Notes a primitive of the parser's fast lane: its numbers are
    /// literals, in written order.
    pub fn note_plain(&mut self, p: &PlainPrimitive<'_>) {
        if !self.noting {
            return;
        }
        let numbers = p.numbers;
        let n = numbers.len();
        let (what, noted) = match p.keyword {
            Keyword::Box if n == 6 => (PartsOf::BoxCorners, numbers),
            Keyword::Disc if n == 7 => (PartsOf::DiscNormal, &numbers[4..]),
            // A plain `poly`, or a triangle without normals (9 numbers):
            // `triangleuv` always has normals.
            Keyword::Poly | Keyword::Polygon if n >= 9 && n % 3 == 0 => {
                (PartsOf::Vertices, numbers)
            }
            Keyword::Triangle if n == 9 => (PartsOf::Vertices, numbers),
            _ => return,
        };
        if !self.open(p.keyword_span.start, what) {
            return;
        }
        if what == PartsOf::Vertices {
            for v in noted.chunks_exact(3) {
                self.vertex(v[0].1.to(v[2].1));
            }
        } else {
            noted
                .iter()
                .for_each(|&(_, span)| self.push_part(span, true));
        }
    }

    /// Notes the primitives of a run read ahead.
    pub fn note_run(&mut self, run: &PlainRun) {
        if !self.noting {
            return;
        }
        run.replay(&mut Noting(self));
    }
}

/// Replays a run into [`ItemParts::note_plain`].
struct Noting<'a>(&'a mut ItemParts);

impl crate::syntax::parser::Sink for Noting<'_> {
    fn item(&mut self, item: Item) {
        self.0.note_item(&item);
    }
    fn begin_aggregate(&mut self, head: ast::AggregateHead) {
        self.0.note_head(&head);
    }
    fn end_aggregate(&mut self, _: ast::AggregateTail) {}
    fn plain_primitive(&mut self, p: &PlainPrimitive<'_>) {
        self.0.note_plain(p);
    }
}
