//! ## What it does
//! Finds a `list` or `grid` used as an operand of `difference` or
//! `intersect` whose solids overlap each other where the other operand
//! cuts into them.
//!
//! ## Why is this bad?
//! A `list` is not a union: every member keeps its whole surface, so where
//! two members overlap, the inside of one holds the surface of the other
//! (docs/language.md#aggregates). CSG takes those internal surfaces for boundaries of
//! the operand: in a `difference` the cut exposes them as walls and
//! pockets, in an `intersect` they show up inside the result. The rayshade
//! guide's own example subtracts a list of two overlapping spheres from a
//! box and gets extraneous surfaces; `union` is the fix. Overlaps the other
//! operand never reaches are invisible and not reported; so are overlaps a
//! `difference` removes completely.
//!
//! ## Example
//! ```text
//! difference
//!     box -1 -1 -1 1 1 1
//!     list
//!         sphere 0.8 -0.5 0 1
//!         sphere 0.8  0.5 0 1
//!     end
//! end
//! ```
//! Use instead:
//! ```text
//! difference
//!     box -1 -1 -1 1 1 1
//!     union
//!         sphere 0.8 -0.5 0 1
//!         sphere 0.8  0.5 0 1
//!     end
//! end
//! ```
//!
//! ## Fix safety
//! For a `list` or `grid` of exactly two objects the fix replaces the
//! keyword with `union`. It is unsafe: it changes the image (the internal
//! surfaces disappear, which is the point) and, for a named object, every
//! other use of it.

use crate::diagnostic::Applicability;
use crate::lint::analysis::shell;
use crate::lint::analysis::solid::{self, Solid};
use crate::lint::analysis::{resolve, Aabb};
use crate::lint::checker::Checker;
use crate::lint::code;
use crate::lint::rules::{a_kind, side};
use crate::scene::transform::Affine;
use crate::scene::{Aggregate, AggregateKind, NodeId, NodeKind};

const BUDGET: usize = 20_000;

pub(crate) fn csg(cx: &mut Checker, id: NodeId, agg: &Aggregate) {
    if !matches!(
        agg.kind,
        AggregateKind::Difference | AggregateKind::Intersect
    ) {
        return;
    }
    let tol = cx.an.tol;
    for (k, &child) in agg.children.iter().enumerate() {
        let (root, kind) = resolve(cx.scene, child);
        let Some(inner) = kind.as_aggregate() else {
            continue;
        };
        if !matches!(inner.kind, AggregateKind::List | AggregateKind::Grid { .. }) {
            continue;
        }
        let other = agg.children[1 - k];
        let Some(pieces) = cx.an.pieces(child, BUDGET, true) else {
            continue;
        };
        let comps = shell::analyse(cx.scene, &pieces, tol);
        let solids: Vec<(usize, Solid)> = comps
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_closed(tol))
            .map(|(i, c)| (i, solid::of_component(cx.scene, c, &pieces)))
            .collect();
        let other_bounds = cx.an.bounds(other);
        // Sweep over the solids' boxes along x.
        let mut order: Vec<(usize, Aabb)> = solids
            .iter()
            .enumerate()
            .filter_map(|(i, (_, s))| s.bounds().map(|b| (i, b)))
            .collect();
        order.sort_by(|a, b| a.1.min.x.total_cmp(&b.1.min.x));
        let mut found: Option<(usize, usize)> = None;
        let mut count = 0usize;
        for x in 0..order.len() {
            let (i, bi) = order[x];
            for &(j, bj) in &order[x + 1..] {
                if bj.min.x >= bi.max.x - tol {
                    break;
                }
                let Some(region) = solid::overlap(&solids[i].1, &solids[j].1, tol) else {
                    continue;
                };
                let visible = match other_bounds {
                    // Unbounded or unknown: the other operand may reach it.
                    None => true,
                    Some(ob) => !region.apart(&ob, tol),
                } && !(agg.kind == AggregateKind::Difference
                    && k == 0
                    && solid::contains(&cx.an, other, Affine::IDENTITY, &region, tol, 0));
                if visible {
                    count += 1;
                    if found.is_none() {
                        found = Some((i, j));
                    }
                }
            }
        }
        let Some((i, j)) = found else { continue };
        let piece_of = |s: usize| comps[solids[s].0].pieces()[0];
        let (pa, pb) = (pieces[piece_of(i)].node, pieces[piece_of(j)].node);
        let what = inner.kind.keyword();
        let op = agg.kind.keyword();
        let mut d = cx.diag(
            code::OVERLAPPING_AGGREGATE_OPERAND,
            format!(
                "the {} operand of this `{op}` is a `{what}` of overlapping objects",
                side(k)
            ),
            cx.scene.node(pa).span,
            format!("{} overlaps…", a_kind(cx.scene.node(pa).kind.name())),
        );
        d = cx.label(
            d,
            cx.scene.node(pb).span,
            format!(
                "…{}: its surface is inside the first",
                a_kind(cx.scene.node(pb).kind.name())
            ),
        );
        d = cx.label(
            d,
            cx.keyword_span(root),
            format!("a `{what}` keeps every member's whole surface"),
        );
        d = cx.label(
            d,
            cx.keyword_span(id),
            format!("{} operand of this `{op}`", side(k)),
        );
        if count > 1 {
            d = d.with_note(format!("{count} overlapping pairs in this operand"), None);
        }
        d = d.with_help(if inner.children.len() == 2 {
            "CSG takes the internal surfaces for boundaries; use `union` instead of the list"
                .to_string()
        } else {
            format!(
                "CSG takes the internal surfaces for boundaries; combine the {} members with nested \
                 `union`s (`union A union B C end end`)",
                inner.children.len()
            )
        });
        if inner.children.len() == 2 {
            if let Some(fix) = to_union(cx, root, inner) {
                d = d.with_fix(fix);
            }
        }
        cx.push(d);
    }
}

/// Replaces `list` (or `grid nx ny nz`) by `union`.
fn to_union(cx: &Checker, root: NodeId, inner: &Aggregate) -> Option<crate::diagnostic::Fix> {
    let node = cx.scene.node(root);
    let head = match inner.kind {
        AggregateKind::List => cx.keyword_span(root),
        AggregateKind::Grid { .. } => {
            let item = cx.reparse(node.span)?;
            let crate::syntax::ast::ItemKind::Instance(inst) = item.kind else {
                return None;
            };
            let crate::syntax::ast::Object::Aggregate(a) = &inst.object else {
                return None;
            };
            a.head.span
        }
        _ => return None,
    };
    if !matches!(node.kind, NodeKind::Aggregate(_)) {
        return None;
    }
    cx.fix(
        "Replace the list with `union`",
        Applicability::Unsafe,
        vec![cx.edit(head, "union")],
    )
}
