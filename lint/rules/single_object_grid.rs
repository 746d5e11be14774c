//! ## What it does
//! Finds a `grid` that holds a single object.
//!
//! ## Why is this bad?
//! A grid speeds up finding which of its members a ray hits (docs/language.md#aggregates); with one member there is nothing to choose from, and the voxels
//! only cost memory and time. A `list` renders the same.
//!
//! ## Example
//! ```text
//! grid 4 4 4
//!     object teapot
//! end
//! ```
//! Use instead: `list object teapot end`, or put the grid inside the named
//! object, around its many members.
//!
//! ## Fix safety
//! The fix replaces `grid nx ny nz` with `list`. It is safe: both render
//! the union of their members.

use crate::diagnostic::Applicability;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::{Aggregate, Node, NodeId};
use crate::syntax::parts::PartsOf;

pub(crate) fn grid(cx: &mut Checker, id: NodeId, node: &Node, agg: &Aggregate) {
    if agg.children.len() != 1 {
        return;
    }
    let mut d = cx
        .diag(
            code::SINGLE_OBJECT_GRID,
            "this grid holds a single object",
            cx.keyword_span(id),
            "a grid of one",
        )
        .with_help("a grid only helps to choose among many members; a `list` renders the same");
    let head = cx
        .parts(node.span.start, PartsOf::GridHead)
        .and_then(|parts| parts.first().map(|part| part.span));
    if let Some(head) = head {
        if let Some(fix) = cx.fix(
            "Replace the grid with a `list`",
            Applicability::Safe,
            vec![cx.edit(head, "list")],
        ) {
            d = d.with_fix(fix);
        }
    }
    cx.push(d);
}
