//! ## What it does
//! Finds `poly`s whose vertices do not lie in one plane: the farthest
//! vertex is off the polygon's best plane (the Newell plane) by more than a
//! thousandth of the polygon's size and more than the scene tolerance.
//!
//! ## Why is this bad?
//! Rayshade intersects a polygon as the flat face in the plane of its
//! Newell normal (docs/language.md#primitives: "planar polygon"), tests containment
//! in a projection, and shades it with that one normal. A warped
//! quadrilateral therefore renders as a flat face that misses its own
//! vertices, with gaps or overlaps against its neighbours. Split it into
//! triangles.
//!
//! ## Example
//! ```text
//! poly 0 0 0  1 0 0  1 1 0.3  0 1 0    /* one corner lifted */
//! ```
//! Use instead:
//! ```text
//! triangle 0 0 0  1 0 0  1 1 0.3
//! triangle 0 0 0  1 1 0.3  0 1 0
//! ```
//!
//! ## Fix safety
//! No fix.

use crate::lint::analysis::faces::newell;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::{Node, NodeKind};

pub(crate) fn node(cx: &mut Checker, node: &Node) {
    let NodeKind::Poly(v) = &node.kind else {
        return;
    };
    if v.len() < 4 {
        return;
    }
    let Some(n) = newell(v).try_normalize() else {
        return;
    };
    let centroid = v.iter().copied().sum::<glam::DVec3>() / v.len() as f64;
    let size = v
        .iter()
        .map(|p| (*p - centroid).length())
        .fold(0.0, f64::max);
    let (worst, dist) = v
        .iter()
        .enumerate()
        .map(|(i, p)| (i, (*p - centroid).dot(n).abs()))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if dist <= cx.an.tol || dist <= size * 1e-3 {
        return;
    }
    let d = cx
        .diag(
            code::NON_PLANAR_POLYGON,
            "the vertices of this polygon do not lie in one plane",
            node.span,
            format!(
                "vertex {} is {} off the polygon's plane",
                worst + 1,
                crate::lint::rules::number_text((dist * 1e6).round() / 1e6)
            ),
        )
        .with_help(
            "rayshade renders a polygon flat, in the plane of its average normal; split a warped \
             polygon into triangles",
        );
    cx.push(d);
}
