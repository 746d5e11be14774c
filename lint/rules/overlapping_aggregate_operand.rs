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
//! `difference` removes completely. `rayshade convert` asks the same
//! question (`analysis::solid::visible_list_overlap`) before its RS911.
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
use crate::lint::analysis::resolve;
use crate::lint::analysis::solid::{self, ListOverlap, OperandOverlap};
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::{a_kind, side};
use crate::scene::{Aggregate, AggregateKind, NodeId, NodeKind};

pub(crate) fn csg(cx: &mut Checker, id: NodeId, agg: &Aggregate) {
    for k in 0..agg.children.len() {
        // Undecided overlaps stay silent rather than guess.
        let OperandOverlap::Shows(ListOverlap {
            root,
            first: pa,
            second: pb,
            pairs: count,
        }) = solid::visible_list_overlap(&mut cx.an, id, k)
        else {
            continue;
        };
        let NodeKind::Aggregate(inner) = resolve(cx.scene, agg.children[k]).1 else {
            continue;
        };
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
            cx.parts(node.span.start, crate::syntax::parts::PartsOf::GridHead)?
                .first()?
                .span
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
