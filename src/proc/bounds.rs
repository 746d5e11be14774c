//! Analytic bounds of primitives, and the TRS decomposition of transforms.

use glam::{DMat3, DQuat, DVec3};

use super::heightfield::{self, HeightField};
use super::mesh::Aabb;
use super::tessellate::canonical_frame;
use crate::scene::transform::{normalize_like_reference, Affine, Xform};
use crate::scene::{NodeId, NodeKind, Scene};

/// A primitive's bounds in its own coordinates; `None` for the unbounded
/// plane (and for aggregates and instances, which are not primitives).
pub fn primitive_bounds(kind: &NodeKind) -> Option<Aabb> {
    let mut b = Aabb::EMPTY;
    match kind {
        NodeKind::Sphere { radius, center } => {
            b.add(*center - DVec3::splat(*radius));
            b.add(*center + DVec3::splat(*radius));
        }
        NodeKind::Box { corner1, corner2 } => {
            b.add(*corner1);
            b.add(*corner2);
        }
        NodeKind::Torus {
            major,
            minor,
            center,
            axis,
        } => {
            let f = canonical_frame(*center, *axis, 1.0, 1.0);
            let r = major + minor;
            let local = Aabb {
                min: DVec3::new(-r, -r, -minor),
                max: DVec3::new(r, r, *minor),
            };
            b = local.transformed(&f);
        }
        NodeKind::Blob(blob) => {
            for m in &blob.balls {
                b.add(m.center - DVec3::splat(m.radius));
                b.add(m.center + DVec3::splat(m.radius));
            }
        }
        NodeKind::Cylinder { radius, base, top } => {
            for p in [*base, *top] {
                b.add(p - DVec3::splat(*radius));
                b.add(p + DVec3::splat(*radius));
            }
        }
        NodeKind::Cone {
            base_radius,
            base,
            top_radius,
            top,
        } => {
            b.add(*base - DVec3::splat(*base_radius));
            b.add(*base + DVec3::splat(*base_radius));
            b.add(*top - DVec3::splat(*top_radius));
            b.add(*top + DVec3::splat(*top_radius));
        }
        NodeKind::Disc {
            radius,
            center,
            normal,
        } => {
            let n = normalize_like_reference(*normal).0;
            let e = DVec3::new(
                (1.0 - n.x * n.x).max(0.0).sqrt(),
                (1.0 - n.y * n.y).max(0.0).sqrt(),
                (1.0 - n.z * n.z).max(0.0).sqrt(),
            ) * *radius;
            b.add(*center - e);
            b.add(*center + e);
        }
        NodeKind::Plane { .. } => return None,
        NodeKind::Triangle(t) => {
            for p in t.points() {
                b.add(p);
            }
        }
        NodeKind::Poly(v) => {
            for &p in v.iter() {
                b.add(p);
            }
        }
        NodeKind::Heightfield(h) => {
            let (lo, hi) = h
                .file
                .resolved
                .as_ref()
                .and_then(|p| heightfield::read(p).ok())
                .map(|f| z_range(&f))
                .unwrap_or((0.0, 0.0));
            b.add(DVec3::new(0.0, 0.0, lo));
            b.add(DVec3::new(1.0, 1.0, hi));
        }
        NodeKind::Aggregate(_) | NodeKind::Instance { .. } => return None,
    }
    Some(b)
}

/// The analytic bounds, in world coordinates, of every bounded primitive
/// reachable from the World (instances followed), with transforms at
/// `time` and `frame`; the plane, unbounded, adds nothing. At most
/// `max_nodes` nodes are visited, 256 levels deep. What the exporter cuts
/// planes to and what `rayshade info` reports.
pub fn world_bounds(scene: &Scene, time: f64, frame: f64, max_nodes: usize) -> Aabb {
    let xform = |id: NodeId| {
        let node = scene.node(id);
        if node.transforms.is_empty() {
            return Xform::IDENTITY;
        }
        // Lowering already reported transforms that cannot be built.
        Xform::compose(&node.transforms, &scene.exprs, time, frame).unwrap_or(Xform::IDENTITY)
    };
    let mut total = Aabb::EMPTY;
    // Only aggregates and instances go on the stack, with the index of
    // their parent's transform in `xforms`: a primitive child is bounded
    // where it is found, so a mesh of many faces costs no stack entry (and
    // no 200-byte transform copy) per face.
    let mut xforms: Vec<Xform> = vec![Xform::IDENTITY];
    let mut stack: Vec<(NodeId, u32, usize)> = scene.world.iter().map(|&id| (id, 0, 0)).collect();
    let mut visited = 0usize;
    while let Some((id, parent, depth)) = stack.pop() {
        visited += 1;
        if visited > max_nodes || depth > 256 {
            break;
        }
        let x = xform(id).then(&xforms[parent as usize]);
        match &scene.node(id).kind {
            NodeKind::Aggregate(a) => {
                let here = xforms.len() as u32;
                xforms.push(x);
                // Exact: an identity map gives the box its own corners.
                let untransformed = x.fwd == Affine::IDENTITY;
                for &c in &a.children {
                    let child = scene.node(c);
                    match &child.kind {
                        NodeKind::Aggregate(_) | NodeKind::Instance { .. } => {
                            stack.push((c, here, depth + 1));
                        }
                        k => {
                            visited += 1;
                            if visited > max_nodes {
                                break;
                            }
                            if let Some(b) = primitive_bounds(k) {
                                let b = if child.transforms.is_empty() {
                                    if untransformed {
                                        b
                                    } else {
                                        b.transformed(&x.fwd)
                                    }
                                } else {
                                    b.transformed(&xform(c).then(&x).fwd)
                                };
                                total = total.union(&b);
                            }
                        }
                    }
                }
            }
            NodeKind::Instance { object } => {
                let here = xforms.len() as u32;
                xforms.push(x);
                stack.push((scene.object(*object).root, here, depth + 1));
            }
            k => {
                if let Some(b) = primitive_bounds(k) {
                    total = total.union(&b.transformed(&x.fwd));
                }
            }
        }
    }
    total
}

/// The height range of a height field, with 0 included as the reference
/// does in practice (EXACT.md §7.12).
pub fn z_range(f: &HeightField) -> (f64, f64) {
    // In f32 and with `<`/`>`, as the reference's loop: NaN samples and
    // the sign of a zero change nothing (the renderer's bounds use this).
    let (mut lo, mut hi) = (0.0f32, 0.0f32);
    for &h in &f.data {
        if !HeightField::missing(h) {
            if h < lo {
                lo = h;
            }
            if h > hi {
                hi = h;
            }
        }
    }
    (lo as f64, hi as f64)
}

/// Translation, rotation and scale (column-vector convention: T·R·S).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub scale: DVec3,
}

/// Decomposes a row-vector affine map into T·R·S when it has no shear
/// (glTF nodes can only hold such matrices); `None` otherwise.
pub fn decompose_trs(a: &Affine) -> Option<Trs> {
    // Row i of the row-vector matrix is the image of axis i.
    let rows = a.m.map(DVec3::from_array);
    let s = rows.map(|r| r.length());
    if s.iter()
        .any(|&x| x.is_nan() || x <= 1e-12 || !x.is_finite())
    {
        return None;
    }
    let u = [rows[0] / s[0], rows[1] / s[1], rows[2] / s[2]];
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if u[i].dot(u[j]).abs() > 1e-7 {
            return None;
        }
    }
    let mut scale = DVec3::new(s[0], s[1], s[2]);
    let mut c0 = u[0];
    if u[0].cross(u[1]).dot(u[2]) < 0.0 {
        scale.x = -scale.x;
        c0 = -c0;
    }
    let rot = DMat3::from_cols(c0, u[1], u[2]);
    Some(Trs {
        translation: DVec3::from_array(a.t),
        rotation: DQuat::from_mat3(&rot).normalize(),
        scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::transform::Xform;

    #[test]
    fn trs_round_trip() {
        let x = Xform::scale(DVec3::new(2.0, -3.0, 0.5))
            .unwrap()
            .then(&Xform::rotate(DVec3::new(1.0, 2.0, 3.0), 40.0).unwrap())
            .then(&Xform::translate(DVec3::new(1.0, 2.0, 3.0)));
        let trs = decompose_trs(&x.fwd).expect("no shear");
        let p = DVec3::new(0.3, -0.2, 0.9);
        let q = trs.translation + trs.rotation * (trs.scale * p);
        assert!((q - x.fwd.point(p)).length() < 1e-9);
        // Rotate, then a non-uniform scale: shear.
        let s = Xform::rotate(DVec3::Z, 30.0)
            .unwrap()
            .then(&Xform::scale(DVec3::new(1.0, 2.0, 1.0)).unwrap());
        assert!(decompose_trs(&s.fwd).is_none());
    }
}
