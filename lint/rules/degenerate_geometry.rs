//! ## What it does
//! Finds geometry that the reference keeps but that cannot render as
//! meant — what its own degenerate-primitive checks (the front end's
//! `RS040`, `RS041`) let through:
//!
//! * a `poly` with a repeated vertex (also the first written again at the
//!   end), a vertex on the straight line between its neighbours, or edges
//!   that cross (a self-intersecting outline);
//! * a `torus` whose tube radius is not smaller than its ring radius;
//! * a `blob` that can never reach its threshold (even where all the
//!   metaballs that can overlap add up, the density stays below it), or a
//!   threshold that is not positive;
//! * a `cone` whose two radii are both (nearly) zero;
//! * transforms that flatten an object to (nearly) nothing: a scale or a
//!   matrix that is not zero but whose volume factor is a millionth of its
//!   size.
//!
//! Distances are compared with a tolerance relative to the scene's size.
//!
//! ## Why is this bad?
//! Rayshade fills polygons by the non-zero winding rule and shades them
//! with the Newell normal of the vertex loop (docs/language.md#primitives, docs/language.md#csg-rules): a
//! crossing outline fills the wrong regions, and repeated or collinear
//! vertices are traps for every tool that triangulates the polygon. A torus
//! with minor ≥ major intersects itself: the hole closes and the inside of
//! the tube shows. A blob below its threshold is invisible. A flattening
//! transform makes normals and hits numerically meaningless.
//!
//! ## Example
//! ```text
//! poly 0 0 0  1 0 0  1 0 0  1 1 0  0 1 0    /* 1 0 0 twice */
//! torus 1 1.5 0 0 0 0 0 1                   /* tube wider than the ring */
//! blob 2 1 1 0 0 0                          /* strength 1 < threshold 2 */
//! ```
//!
//! ## What to do
//! Remove the repeated vertex, order the polygon's vertices around its
//! outline, make the torus's minor radius smaller than its major one, or
//! raise the blob's strengths above its threshold.
//!
//! ## Fix safety
//! A repeated polygon vertex is removed; the fix is safe (the polygon is
//! the same). The other findings have no fix.

use glam::{DVec2, DVec3};

use crate::diagnostic::Applicability;
use crate::lint::analysis::faces::{dominant_axis, newell, project};
use crate::lint::analysis::Local;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::{Node, NodeId, NodeKind};
use crate::syntax::parts::PartsOf;

pub(crate) fn node(cx: &mut Checker, id: NodeId, node: &Node) {
    let tol = cx.an.tol;
    match &node.kind {
        NodeKind::Poly(v) => poly(cx, id, node, v, tol),
        NodeKind::Torus { major, minor, .. } if minor.abs() >= major.abs() => {
            let d = cx
                .diag(
                    code::DEGENERATE_GEOMETRY,
                    "the tube of this torus is at least as wide as its ring",
                    node.span,
                    format!(
                        "tube radius {} ≥ ring radius {}",
                        crate::lint::rules::number_text(minor.abs()),
                        crate::lint::rules::number_text(major.abs())
                    ),
                )
                .with_help(
                    "a torus is `torus rmajor rminor centre axis`: the ring radius comes first and \
                     must be the larger; with rminor ≥ rmajor the surface intersects itself",
                );
            cx.push(d);
        }
        NodeKind::Blob(b) => {
            let never = if b.threshold <= 0.0 {
                Some(
                    "a threshold that is not positive puts the surface where the density is 0"
                        .to_string(),
                )
            } else {
                // At any point only metaballs whose spheres contain it add
                // up, and those all overlap one of them.
                let best = (0..b.balls.len())
                    .map(|i| {
                        let bi = &b.balls[i];
                        bi.strength
                            + b.balls
                                .iter()
                                .enumerate()
                                .filter(|(j, bj)| {
                                    *j != i
                                        && (bj.center - bi.center).length()
                                            < bj.radius.abs() + bi.radius.abs()
                                })
                                .map(|(_, bj)| bj.strength.max(0.0))
                                .sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                (best < b.threshold).then(|| {
                    format!(
                        "the density is at most {} anywhere, below the threshold {}",
                        crate::lint::rules::number_text(best),
                        crate::lint::rules::number_text(b.threshold)
                    )
                })
            };
            if let Some(why) = never {
                let d = cx
                    .diag(
                        code::DEGENERATE_GEOMETRY,
                        "this blob can never reach its threshold: it is invisible",
                        node.span,
                        why,
                    )
                    .with_help(
                        "each metaball adds strength·(1 − R²/r²)² within its radius; the surface is where \
                         the sum equals the threshold, so the strengths must be able to add up to it",
                    );
                cx.push(d);
            }
        }
        NodeKind::Cone {
            base_radius,
            top_radius,
            ..
        } if base_radius.abs() <= tol && top_radius.abs() <= tol => {
            let d = cx
                .diag(
                    code::DEGENERATE_GEOMETRY,
                    "both radii of this cone are zero",
                    node.span,
                    "a cone of zero radii is a line",
                )
                .with_help("give at least one end a radius");
            cx.push(d);
        }
        _ => {}
    }
}

fn poly(cx: &mut Checker, id: NodeId, node: &Node, v: &[DVec3], tol: f64) {
    let n = v.len();
    // Repeated vertices, the closing repeat included.
    for i in 0..n {
        let j = (i + 1) % n;
        if (v[i] - v[j]).length() <= tol {
            let (dup, kept) = if j == 0 { (i, 0) } else { (j, i) };
            let mut d = cx.diag(
                code::DEGENERATE_GEOMETRY,
                "this polygon has a repeated vertex",
                node.span,
                format!("vertex {} repeats vertex {}", dup + 1, kept + 1),
            );
            d = d.with_help(if j == 0 {
                "a `poly` closes itself: do not write the first vertex again at the end"
            } else {
                "remove the repeated vertex"
            });
            if let Some(fix) = remove_vertex(cx, node, dup) {
                d = d.with_fix(fix);
            }
            cx.push(d);
            return;
        }
    }
    if n < 3 {
        return;
    }
    let normal = newell(v);
    if normal.length() <= tol * tol {
        return;
    }
    let axis = dominant_axis(normal);
    let p: Vec<DVec2> = v.iter().map(|&q| project(q, axis)).collect();
    // A vertex on the line between its neighbours.
    for i in 0..n {
        let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
        let ab = b - a;
        let ac = c - a;
        let len = ac.length();
        if len > tol && ab.cross(ac).length() / len <= tol && ab.dot(ac) > 0.0 && ab.length() < len
        {
            let d = cx
                .diag(
                    code::DEGENERATE_GEOMETRY,
                    "this polygon has a vertex on the edge between its neighbours",
                    node.span,
                    format!(
                        "vertex {} lies on the line from vertex {} to vertex {}",
                        i + 1,
                        (i + n - 1) % n + 1,
                        (i + 1) % n + 1
                    ),
                )
                .with_help("the vertex adds nothing but a degenerate corner; remove it");
            cx.push(d);
            return;
        }
    }
    // Crossing edges (non-adjacent pairs).
    if (4..=2000).contains(&n) {
        for i in 0..n {
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                if segments_cross(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]) {
                    let d = cx
                        .diag(
                            code::DEGENERATE_GEOMETRY,
                            "the outline of this polygon crosses itself",
                            node.span,
                            format!(
                                "edge {}–{} crosses edge {}–{}",
                                i + 1,
                                (i + 1) % n + 1,
                                j + 1,
                                (j + 1) % n + 1
                            ),
                        )
                        .with_help(
                            "a self-intersecting polygon is filled by the non-zero winding rule and \
                             shaded with one normal; order the vertices along the outline",
                        );
                    cx.push(d);
                    let _ = id;
                    return;
                }
            }
        }
    }
}

/// Proper crossing of two segments (touching at an end does not count).
fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    let scale = (b - a).length() * (d - c).length();
    let eps = 1e-12 * scale.max(1e-300);
    ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps))
        && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps))
}

/// Deletes vertex `index` of a polygon with the blank before it.
fn remove_vertex(cx: &Checker, node: &Node, index: usize) -> Option<crate::diagnostic::Fix> {
    let vertices = cx.parts(node.span.start, PartsOf::Vertices)?;
    if vertices.len() <= 3 || index >= vertices.len() {
        return None;
    }
    let group = |i: usize| vertices[i].span;
    let span = if index == 0 {
        crate::span::Span::new(group(0).start, group(1).start)
    } else {
        crate::span::Span::new(group(index - 1).end, group(index).end)
    };
    cx.fix(
        format!("Remove vertex {}", index + 1),
        Applicability::Safe,
        vec![cx.edit(span, "")],
    )
}

/// Transforms that flatten their object.
pub(crate) fn transforms(cx: &mut Checker, id: NodeId, node: &Node) {
    let Local::Fixed(a) = cx.an.local(id) else {
        return;
    };
    let rows = [
        DVec3::from(a.m[0]),
        DVec3::from(a.m[1]),
        DVec3::from(a.m[2]),
    ];
    let size = rows[0].length() * rows[1].length() * rows[2].length();
    if size == 0.0 || !size.is_finite() {
        return;
    }
    let ratio = a.determinant().abs() / size;
    if ratio >= 1e-6 {
        return;
    }
    cx.push_on_transforms(
        code::DEGENERATE_GEOMETRY,
        &node.transforms,
        "these transforms flatten the object to almost nothing",
        format!("the volume shrinks by a factor of {ratio:.1e} relative to the axes' lengths"),
        "a nearly singular transform makes hits and normals numerically meaningless; flatten \
         the object with its own dimensions, or scale by at least 1e-3 of the other axes",
    );
}
