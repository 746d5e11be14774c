//! Polygons, concave ones included, by spade's constrained Delaunay
//! triangulation filtered with rayshade's non-zero winding rule.

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::flat::coordsys;
use super::{Context, TessError, TessNote};
use crate::proc::mesh::Mesh;
use crate::scene::transform::normalize_like_reference;

/// The Newell normal of a vertex loop, as the reference computes it.
pub fn newell_normal(v: &[DVec3]) -> DVec3 {
    let mut n = DVec3::ZERO;
    let Some(&last) = v.last() else {
        return n;
    };
    let mut prev = last;
    for &cur in v {
        n.x += (prev.y - cur.y) * (prev.z + cur.z);
        n.y += (prev.z - cur.z) * (prev.x + cur.x);
        n.z += (prev.x - cur.x) * (prev.y + cur.y);
        prev = cur;
    }
    n
}

/// The winding number of a closed 2-D loop around a point.
fn winding(loop2: &[DVec2], p: DVec2) -> i32 {
    let mut w = 0;
    let n = loop2.len();
    for i in 0..n {
        let a = loop2[i];
        let b = loop2[(i + 1) % n];
        let cross = (b - a).perp_dot(p - a);
        if a.y <= p.y {
            if b.y > p.y && cross > 0.0 {
                w += 1;
            }
        } else if b.y <= p.y && cross < 0.0 {
            w -= 1;
        }
    }
    w
}

/// The fan of a strictly convex, counter-clockwise loop (no reflex corner,
/// no reversal, turning once around): the same triangles up to diagonals
/// as the constrained Delaunay path, without building a triangulation —
/// most polygons of real meshes are quads and other convex faces, and the
/// general path costs about ten times more. `None` for anything else.
fn convex_fan(p: &[DVec2]) -> Option<Vec<[u32; 3]>> {
    let n = p.len();
    let (mut x_changes, mut y_changes) = (0, 0);
    let (mut last_dx, mut last_dy) = (0.0f64, 0.0f64);
    for i in 0..n {
        let a = p[i];
        let b = p[(i + 1) % n];
        let c = p[(i + 2) % n];
        let (e, f) = (b - a, c - b);
        let cross = e.perp_dot(f);
        if cross < 0.0 || (cross == 0.0 && e.dot(f) < 0.0) {
            return None;
        }
        // A convex loop's edge directions change the sign of dx (and of dy)
        // exactly twice; a star's more often.
        if e.x != 0.0 {
            if last_dx != 0.0 && (e.x > 0.0) != (last_dx > 0.0) {
                x_changes += 1;
            }
            last_dx = e.x;
        }
        if e.y != 0.0 {
            if last_dy != 0.0 && (e.y > 0.0) != (last_dy > 0.0) {
                y_changes += 1;
            }
            last_dy = e.y;
        }
    }
    // Close the loop: compare the last direction with the first.
    let first = p[1] - p[0];
    if first.x != 0.0 && last_dx != 0.0 && (first.x > 0.0) != (last_dx > 0.0) {
        x_changes += 1;
    }
    if first.y != 0.0 && last_dy != 0.0 && (first.y > 0.0) != (last_dy > 0.0) {
        y_changes += 1;
    }
    if x_changes > 2 || y_changes > 2 {
        return None;
    }
    let mut triangles = Vec::with_capacity(n - 2);
    for i in 1..n - 1 {
        if (p[i] - p[0]).perp_dot(p[i + 1] - p[0]) > 0.0 {
            triangles.push([0, i as u32, i as u32 + 1]);
        }
    }
    Some(triangles)
}

/// The result of triangulating a polygon in its plane.
pub struct PolyTriangulation {
    /// 3-D points: the polygon's vertices, then any points added where
    /// edges cross.
    pub points: Vec<DVec3>,
    /// Counter-clockwise seen from `normal`.
    pub triangles: Vec<[u32; 3]>,
    pub normal: DVec3,
    pub self_intersecting: bool,
}

/// Triangulates a planar polygon (non-zero winding rule). `None` for a
/// degenerate one (no area).
pub fn triangulate_polygon(v: &[DVec3]) -> Option<PolyTriangulation> {
    let (n, len) = normalize_like_reference(newell_normal(v));
    if len == 0.0 || v.len() < 3 {
        return None;
    }
    if v.len() == 3 {
        return Some(PolyTriangulation {
            points: v.to_vec(),
            triangles: vec![[0, 1, 2]],
            normal: n,
            self_intersecting: false,
        });
    }
    let (u, w) = coordsys(n);
    let origin = v[0];
    let flat: Vec<DVec2> = v
        .iter()
        .map(|&p| DVec2::new((p - origin).dot(u), (p - origin).dot(w)))
        .collect();
    if let Some(triangles) = convex_fan(&flat) {
        return Some(PolyTriangulation {
            points: v.to_vec(),
            triangles,
            normal: n,
            self_intersecting: false,
        });
    }
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut handles = Vec::with_capacity(v.len());
    for q in &flat {
        match cdt.insert(Point2::new(q.x, q.y)) {
            Ok(h) => handles.push(h),
            // Not finite or too large for the exact predicates.
            Err(_) => return None,
        }
    }
    let unique = cdt.num_vertices();
    for i in 0..handles.len() {
        let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
        if a != b {
            cdt.add_constraint_and_split(a, b, |p| p);
        }
    }
    let self_intersecting = cdt.num_vertices() > unique;
    // spade numbers vertices in insertion order; repeated points map to the
    // first one, added crossing points come after.
    let mut points: Vec<DVec3> = Vec::with_capacity(cdt.num_vertices());
    let mut first_of = vec![usize::MAX; cdt.num_vertices()];
    for (i, h) in handles.iter().enumerate() {
        if first_of[h.index()] == usize::MAX {
            first_of[h.index()] = i;
        }
    }
    for vh in cdt.vertices() {
        let i = vh.fix().index();
        points.push(match first_of.get(i) {
            Some(&k) if k != usize::MAX => v[k],
            _ => {
                let p = vh.position();
                origin + u * p.x + w * p.y
            }
        });
    }
    let mut triangles = Vec::new();
    for f in cdt.inner_faces() {
        let vs = f.vertices();
        let q = vs.map(|x| {
            let p = x.position();
            DVec2::new(p.x, p.y)
        });
        let centroid = (q[0] + q[1] + q[2]) / 3.0;
        if winding(&flat, centroid) == 0 {
            continue;
        }
        let mut t = vs.map(|x| x.fix().index() as u32);
        if (q[1] - q[0]).perp_dot(q[2] - q[0]) < 0.0 {
            t.swap(1, 2);
        }
        triangles.push(t);
    }
    Some(PolyTriangulation {
        points,
        triangles,
        normal: n,
        self_intersecting,
    })
}

/// A polygon mesh: flat, Newell normal, uv = (x, y) as rayshade maps it.
pub(super) fn poly(v: &[DVec3], ctx: &Context) -> Result<(Mesh, Vec<TessNote>), TessError> {
    let mut notes = Vec::new();
    let mut mesh = Mesh::with_source(ctx.source);
    let Some(t) = triangulate_polygon(v) else {
        notes.push(TessNote::DegeneratePolygon);
        return Ok((mesh, notes));
    };
    if t.self_intersecting {
        notes.push(TessNote::SelfIntersectingPolygon);
    }
    for &p in &t.points {
        mesh.vertex(p, t.normal, DVec2::new(p.x, p.y));
    }
    for tri in &t.triangles {
        mesh.tri(tri[0], tri[1], tri[2]);
    }
    Ok((mesh, notes))
}

#[cfg(test)]
mod convex_tests {
    use super::*;

    fn area(t: &PolyTriangulation) -> f64 {
        t.triangles
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|i| t.points[i as usize]);
                (b - a).cross(c - a).length() / 2.0
            })
            .sum()
    }

    #[test]
    fn convex_polygons_take_the_fan_and_stars_do_not() {
        let square = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        assert_eq!(convex_fan(&square).map(|t| t.len()), Some(2));
        // A pentagram turns the same way at every corner but twice around.
        let star: Vec<DVec2> = (0..5)
            .map(|k| {
                let a = (k as f64) * 4.0 * std::f64::consts::PI / 5.0;
                DVec2::new(a.cos(), a.sin())
            })
            .collect();
        assert!(convex_fan(&star).is_none());
        // A concave L.
        let l = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        assert!(convex_fan(&l).is_none());
        let l3: Vec<DVec3> = l.iter().map(|p| DVec3::new(p.x, p.y, 0.0)).collect();
        let t = triangulate_polygon(&l3).expect("triangulates");
        assert!((area(&t) - 3.0).abs() < 1e-12);
        // A regular 12-gon: the fan covers exactly its area.
        let ring: Vec<DVec3> = (0..12)
            .map(|k| {
                let a = (k as f64) * std::f64::consts::PI / 6.0;
                DVec3::new(a.cos(), 0.0, a.sin())
            })
            .collect();
        let t = triangulate_polygon(&ring).expect("triangulates");
        assert_eq!(t.triangles.len(), 10);
        assert!((area(&t) - 3.0).abs() < 1e-12);
    }
}
