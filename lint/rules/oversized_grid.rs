//! ## What it does
//! Finds `grid nx ny nz` aggregates whose voxel count is absurd for what
//! they hold: more than 16 million voxels, or more than a million and over
//! 64 voxels per object.
//!
//! ## Why is this bad?
//! A `grid` builds nx × ny × nz cells over its members' bounding box
//! (docs/language.md#aggregates), each with a list of the members that overlap it:
//! memory and set-up time grow with the voxel count whatever the content.
//! `grid 1000 1000 1000` around twenty spheres allocates a billion cells
//! for nothing. A grid should have about as many cells as objects.
//!
//! ## Example
//! ```text
//! grid 500 500 500
//!     sphere 1 0 0 0
//!     sphere 1 3 0 0
//! end
//! ```
//! Use instead: `grid 2 1 1` (or a `list`).
//!
//! ## Fix safety
//! No fix: the right size depends on how the objects are spread.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::{Aggregate, AggregateKind, Node, NodeId};

pub(crate) fn grid(cx: &mut Checker, id: NodeId, _node: &Node, agg: &Aggregate) {
    let AggregateKind::Grid { nx, ny, nz } = agg.kind else {
        return;
    };
    // Each size is at least 1 and at most `i32::MAX`: the product fits in
    // a u128, not in an i64.
    let voxels = nx as u128 * ny as u128 * nz as u128;
    let members = agg.children.len() as u128;
    if voxels <= 16_777_216 && (voxels <= 1_000_000 || voxels <= 64 * members) {
        return;
    }
    let side = ((members as f64).cbrt().ceil() as i64).max(1);
    let d = cx
        .diag(
            code::OVERSIZED_GRID,
            format!(
                "this grid has {voxels} voxels for {members} object{}",
                if members == 1 { "" } else { "s" }
            ),
            cx.keyword_span(id),
            format!("{nx} × {ny} × {nz} cells"),
        )
        .with_help(format!(
            "every cell costs memory and set-up time; about one cell per object is enough, e.g. \
             `grid {side} {side} {side}`"
        ));
    cx.push(d);
}
