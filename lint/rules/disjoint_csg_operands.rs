//! ## What it does
//! Compares the bounding boxes of the two operands of `intersect` and
//! `difference`: an `intersect` whose operands are apart renders nothing; a
//! `difference` whose second operand is away from the first removes
//! nothing (reported as info).
//!
//! ## Why is this bad?
//! An empty `intersect` is almost always a misplaced operand (a transform
//! on the wrong object, a sign error); the object silently disappears. A
//! `difference` that removes nothing costs a CSG evaluation per ray for
//! nothing and usually means the cutter is in the wrong place.
//!
//! ## Example
//! ```text
//! intersect
//!     sphere 1 0 0 0
//!     box 2 2 2 3 3 3      /* far from the sphere */
//! end
//! ```
//!
//! ## What to do
//! Check the operands' positions and transforms: move the second operand
//! where it overlaps the first, or, for a `difference` that removes nothing,
//! leave the CSG out and keep the first operand alone.
//!
//! ## Fix safety
//! No fix.

use crate::diagnostic::Severity;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::{Aggregate, AggregateKind, NodeId};

pub(crate) fn csg(cx: &mut Checker, id: NodeId, agg: &Aggregate) {
    let (Some(&a), Some(&b)) = (agg.children.first(), agg.children.get(1)) else {
        return;
    };
    let tol = cx.an.tol;
    let (Some(ba), Some(bb)) = (cx.an.bounds(a), cx.an.bounds(b)) else {
        return;
    };
    if !ba.is_finite() || !bb.is_finite() || !ba.apart(&bb, tol) {
        return;
    }
    let (message, severity, help) = match agg.kind {
        AggregateKind::Intersect => (
            "the operands of this `intersect` do not meet: it renders nothing",
            Severity::Warning,
            "check the operands' positions and transforms",
        ),
        AggregateKind::Difference => (
            "the right operand of this `difference` is away from the left one: it removes nothing",
            Severity::Info,
            "move the cutter to where it should cut, or drop the `difference`",
        ),
        _ => return,
    };
    let mut d = cx.diag(
        code::DISJOINT_CSG_OPERANDS,
        message,
        cx.keyword_span(id),
        "here",
    );
    d = cx.label(d, cx.keyword_span(a), "the left operand…");
    d = cx.label(
        d,
        cx.keyword_span(b),
        "…and the right operand have disjoint bounds",
    );
    d = d.with_severity(severity).with_help(help);
    cx.push(d);
}
