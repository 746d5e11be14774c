//! ## What it does
//! Finds flat primitives (`plane`, `disc`, `poly`, flat `triangle`) with a
//! `checker` texture whose surface lies exactly on a boundary between
//! checker cells: an integer coordinate plane of the texture's space.
//!
//! ## Why is this bad?
//! The checker picks the cell from ⌊x⌋ for x > 0 and ⌊1 − x⌋ for x ≤ 0 per
//! axis (docs/language.md#texture-kinds). On an integer plane, rounding in each hit
//! point decides which side it is on: the texture flickers between both
//! surfaces pixel by pixel. The classic case is a floor `plane 0 0 0 0 0 1`
//! with a checker: z = 0 is a cell boundary. The texture space is the
//! object's after its own transforms, then through the inverse of the
//! texture's transforms (docs/language.md#texture-order).
//!
//! ## Example
//! ```text
//! plane 0 0 0  0 0 1 texture checker red
//! ```
//! Use instead: `plane 0 0 0  0 0 1 texture checker red translate 0 0 .5`.
//!
//! ## Fix safety
//! No fix.

use glam::DVec3;

use crate::lint::analysis::Local;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::transform::{Affine, Xform};
use crate::scene::{Node, NodeId, NodeKind, TextureKind};

pub(crate) fn node(cx: &mut Checker, id: NodeId, node: &Node) {
    // A point of the surface and its normal, in the primitive's frame.
    let (p, n) = match &node.kind {
        NodeKind::Plane { point, normal } => (*point, *normal),
        NodeKind::Disc { center, normal, .. } => (*center, *normal),
        NodeKind::Poly(v) if v.len() >= 3 => (v[0], crate::lint::analysis::faces::newell(v)),
        NodeKind::Triangle(t) if !t.has_normals() => {
            let q = t.points();
            (q[0], (q[1] - q[0]).cross(q[2] - q[1]))
        }
        _ => return,
    };
    let Some(n) = n.try_normalize() else { return };
    let own = match cx.an.local(id) {
        Local::Identity => Affine::IDENTITY,
        Local::Fixed(a) => a,
        Local::Animated => return,
    };
    let t0 = cx.scene.animation.starttime.value;
    for t in node.textures.iter() {
        if !matches!(t.kind, TextureKind::Checker { .. }) {
            continue;
        }
        if t.transforms.iter().any(|s| s.is_animated()) {
            continue;
        }
        let Ok(tx) = Xform::compose(&t.transforms, &cx.scene.exprs, t0, 0.0) else {
            continue;
        };
        // Texture space: the node's transform, then the texture's inverse.
        let to_tex = own.then(&tx.inv);
        let u = n.any_orthonormal_vector();
        let v = n.cross(u);
        let (a, b, c) = (to_tex.point(p), to_tex.point(p + u), to_tex.point(p + v));
        let Some(m) = (b - a).cross(c - a).try_normalize() else {
            continue;
        };
        let Some(axis) = (0..3).find(|&i| m.to_array()[i].abs() > 1.0 - 1e-9) else {
            continue;
        };
        let level = a.to_array()[axis];
        if (level - level.round()).abs() > 1e-7 * level.abs().max(1.0) {
            continue;
        }
        let name = ["x", "y", "z"][axis];
        let d = cx
            .diag(
                code::CHECKER_ON_INTEGER_PLANE,
                format!(
                    "this surface lies on a cell boundary of its checker texture ({name} = {})",
                    level.round()
                ),
                node.span,
                "the checks flicker here",
            )
            .with_help(format!(
                "on an integer plane the checker cell is decided by rounding; move the texture by \
                 half a cell, e.g. `translate` 0.5 along {name} after `texture checker …`"
            ));
        cx.push(d);
        let _ = DVec3::ZERO;
    }
}
