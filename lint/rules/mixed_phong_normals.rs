//! ## What it does
//! Finds Phong triangles (`triangle` with vertex normals, `triangleuv`)
//! whose vertex normals point to different sides of the triangle: some
//! agree with the face, others point against it.
//!
//! ## Why is this bad?
//! The reference orients a Phong triangle by its first vertex normal
//! (reversing the geometric normal if needed, with an advisory: the front
//! end's `RS042`) and then interpolates the three normals across the face
//! (docs/language.md#primitives, docs/language.md#csg-rules). When they point to opposite sides, the
//! interpolated normal passes through zero inside the triangle: the shading
//! turns black along a line and flips across it. Usually one normal was
//! exported with the wrong sign.
//!
//! ## Example
//! ```text
//! triangle 0 0 0  0 0 1   1 0 0  0 0 1   0 1 0  0 0 -1   /* last normal flipped */
//! ```
//!
//! ## What to do
//! Flip the vertex normal that points the other way (or export the mesh
//! again with consistent normals).
//!
//! ## Fix safety
//! No fix: which normal is wrong cannot be told from one triangle.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::{Node, NodeKind};

pub(crate) fn node(cx: &mut Checker, node: &Node) {
    let NodeKind::Triangle(t) = &node.kind else {
        return;
    };
    let Some(n) = t.normals() else { return };
    let p = t.points();
    let mut g = (p[1] - p[0]).cross(p[2] - p[1]);
    if g.dot(n[0]) < 0.0 {
        g = -g;
    }
    let g = g.normalize_or_zero();
    if g == glam::DVec3::ZERO {
        return;
    }
    let against: Vec<usize> = (0..3)
        .filter(|&i| n[i].normalize_or_zero().dot(g) < -1e-9)
        .collect();
    if against.is_empty() {
        return;
    }
    let which = against
        .iter()
        .map(|i| format!("{}", i + 1))
        .collect::<Vec<_>>()
        .join(" and ");
    let d = cx
        .diag(
            code::MIXED_PHONG_NORMALS,
            "the vertex normals of this triangle point to both of its sides",
            node.span,
            format!("vertex normal {which} points against the face the first normal chooses"),
        )
        .with_help(
            "interpolated normals pass through zero inside the triangle and the shading breaks; \
             make all three normals point to the same side",
        );
    cx.push(d);
}
