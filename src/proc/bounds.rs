//! Analytic bounds of primitives, and the TRS decomposition of transforms.

use glam::{DMat3, DQuat, DVec3};

use super::heightfield::{self, HeightField};
use super::mesh::Aabb;
use crate::scene::transform::{Affine, Xform};
use crate::scene::{NodeId, NodeKind, Scene};

/// A primitive's bounds in its own coordinates; `None` for the unbounded
/// plane (and for aggregates and instances, which are not primitives). A
/// height field's heights are read from its file (a field that cannot be
/// read counts as flat); [`analytic_bounds`] reads no file.
pub fn primitive_bounds(kind: &NodeKind) -> Option<Aabb> {
    match kind {
        NodeKind::Heightfield(h) => {
            let (lo, hi) = h
                .file
                .resolved
                .as_ref()
                .and_then(|p| heightfield::read(p).ok())
                .map(|f| z_range(&f))
                .unwrap_or((0.0, 0.0));
            Some(Aabb {
                min: DVec3::new(0.0, 0.0, lo),
                max: DVec3::new(1.0, 1.0, hi),
            })
        }
        kind => analytic_bounds(kind),
    }
}

/// The smallest box around a primitive in its own coordinates, from its
/// parameters alone: the box that touches the primitive on all six sides
/// (a circle of radius r around a unit axis `a` reaches `r·√(1 − aᵢ²)`
/// along axis i). `None` when unbounded (plane), when the bounds are in a
/// file (height field: see [`primitive_bounds`]) and for aggregates and
/// instances. Lint, export and `lint --deep` use this one function.
pub fn analytic_bounds(kind: &NodeKind) -> Option<Aabb> {
    // Half-extent per axis of a circle of radius r around `axis`.
    fn circle(r: f64, axis: DVec3) -> DVec3 {
        let a = axis.normalize_or_zero();
        DVec3::new(
            r * (1.0 - a.x * a.x).max(0.0).sqrt(),
            r * (1.0 - a.y * a.y).max(0.0).sqrt(),
            r * (1.0 - a.z * a.z).max(0.0).sqrt(),
        )
    }
    let ball = |center: DVec3, radius: f64| Aabb {
        min: center - DVec3::splat(radius.abs()),
        max: center + DVec3::splat(radius.abs()),
    };
    Some(match kind {
        NodeKind::Sphere { radius, center } => ball(*center, *radius),
        NodeKind::Box { corner1, corner2 } => Aabb {
            min: corner1.min(*corner2),
            max: corner1.max(*corner2),
        },
        NodeKind::Torus {
            major,
            minor,
            center,
            axis,
        } => {
            let e = circle(major.abs(), *axis) + DVec3::splat(minor.abs());
            Aabb {
                min: *center - e,
                max: *center + e,
            }
        }
        NodeKind::Blob(blob) => blob
            .balls
            .iter()
            .fold(Aabb::EMPTY, |b, m| b.union(&ball(m.center, m.radius))),
        NodeKind::Cylinder { radius, base, top } => {
            let e = circle(radius.abs(), *top - *base);
            Aabb::of_points([*base - e, *base + e, *top - e, *top + e])
        }
        NodeKind::Cone {
            base_radius,
            base,
            top_radius,
            top,
        } => {
            let a = *top - *base;
            let eb = circle(base_radius.abs(), a);
            let et = circle(top_radius.abs(), a);
            Aabb::of_points([*base - eb, *base + eb, *top - et, *top + et])
        }
        NodeKind::Disc {
            radius,
            center,
            normal,
        } => {
            let e = circle(radius.abs(), *normal);
            Aabb {
                min: *center - e,
                max: *center + e,
            }
        }
        NodeKind::Triangle(t) => Aabb::of_points(t.points()),
        NodeKind::Poly(v) => Aabb::of_points(v.iter().copied()),
        NodeKind::Plane { .. } | NodeKind::Heightfield(_) => return None,
        NodeKind::Aggregate(_) | NodeKind::Instance { .. } => return None,
    })
}

/// The analytic bounds, in world coordinates, of every bounded primitive
/// reachable from the World (instances followed), with transforms at
/// `time` and `frame`; the plane, unbounded, adds nothing. At most
/// `max_nodes` nodes are visited, 256 levels deep. What the exporter cuts
/// planes to and what `rayshade info` reports.
pub fn world_bounds(scene: &Scene, time: f64, frame: f64, max_nodes: usize) -> Aabb {
    let xform = |id: NodeId| scene.node_xform(id, time, frame);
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

    /// The bounds touch the primitive: every vertex of a fine tessellation
    /// is inside, and the tessellation reaches each side to within its
    /// chord tolerance. Tilted axes are where loose boxes (a cube of the
    /// radius around each end, the box of a rotated box) used to differ.
    #[test]
    fn bounds_are_the_smallest_box_around_the_primitive() {
        use crate::proc::tessellate::{tessellate, Chord, Context, Tolerance};
        let tilted = DVec3::new(1.0, 2.0, 0.5);
        let kinds = [
            NodeKind::Sphere {
                radius: -1.5,
                center: DVec3::new(1.0, 2.0, 3.0),
            },
            NodeKind::Torus {
                major: 2.0,
                minor: 0.5,
                center: DVec3::new(0.0, 1.0, 0.0),
                axis: tilted,
            },
            NodeKind::Cylinder {
                radius: 1.0,
                base: DVec3::ZERO,
                top: DVec3::new(3.0, 0.0, 0.0),
            },
            NodeKind::Cylinder {
                radius: 0.7,
                base: DVec3::new(-1.0, 0.0, 2.0),
                top: DVec3::new(1.0, 3.0, 0.0),
            },
            NodeKind::Cone {
                base_radius: 1.0,
                base: DVec3::ZERO,
                top_radius: 0.25,
                top: tilted * 2.0,
            },
            NodeKind::Disc {
                radius: 2.0,
                center: DVec3::new(0.0, 0.0, 1.0),
                normal: tilted,
            },
        ];
        let tol = Tolerance {
            chord: Chord::Relative(1e-4),
            ..Tolerance::default()
        };
        let ctx = Context {
            scale: 1.0,
            plane_cut: None,
            source: crate::proc::mesh::Provenance {
                node: crate::scene::NodeId(0),
                material: 0,
            },
        };
        for kind in &kinds {
            let b = analytic_bounds(kind).expect("bounded");
            assert_eq!(primitive_bounds(kind), Some(b));
            let mesh = tessellate(kind, &tol, &ctx).expect("tessellates").mesh;
            let m = mesh.bounds();
            let size = b.size().max_element();
            for axis in 0..3 {
                assert!(
                    m.min[axis] >= b.min[axis] - 1e-9,
                    "{kind:?}: {m:?} in {b:?}"
                );
                assert!(
                    m.max[axis] <= b.max[axis] + 1e-9,
                    "{kind:?}: {m:?} in {b:?}"
                );
                assert!(
                    m.min[axis] - b.min[axis] < 1e-3 * size,
                    "{kind:?}: {m:?} ~ {b:?}"
                );
                assert!(
                    b.max[axis] - m.max[axis] < 1e-3 * size,
                    "{kind:?}: {m:?} ~ {b:?}"
                );
            }
        }
        let plane = NodeKind::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        };
        assert_eq!(primitive_bounds(&plane), None);
    }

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
