//! Planar faces of primitives and the search for coincident ones.
//!
//! A box has six faces, a triangle or `poly` one, a disc one (as a
//! 24-sided polygon), a plane one without an outline. Faces keep the
//! side their primitive treats as "outside": the box's outward normals, the
//! winding normal `(p2 − p1) × (p3 − p2)` of triangles (the Newell normal of
//! polygons), a disc's or plane's normal (LANGUAGE.md §17.9), transformed
//! with the primitive's transform (a mirror keeps the side, not the
//! winding).
//!
//! [`coincident`] finds pairs of faces that lie in one plane (within a
//! tolerance) and overlap with a positive area. Faces are grouped by plane
//! (sorted by quantized normal, then by offset) and, within a plane, only
//! pairs whose outlines' boxes overlap are clipped, so the cost is close to
//! linear in the number of faces.

use glam::{DVec2, DVec3};

use super::mirrors;
use crate::scene::transform::Affine;
use crate::scene::NodeKind;

/// Which face of its primitive a face is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// A box face: 0 = −x, 1 = +x, 2 = −y, 3 = +y, 4 = −z, 5 = +z.
    BoxFace(u8),
    Triangle,
    Poly,
    Disc,
    Plane,
}

impl Which {
    /// Box faces in the order −x, +x, −y, +y, −z, +z; other faces after.
    pub fn order(self) -> u8 {
        match self {
            Which::BoxFace(i) => i,
            _ => 6,
        }
    }

    /// A box face's name (`−x`, …, `top (+z)`); `None` for a primitive that
    /// is a single face.
    pub fn box_face(self) -> Option<&'static str> {
        match self {
            Which::BoxFace(0) => Some("−x"),
            Which::BoxFace(1) => Some("+x"),
            Which::BoxFace(2) => Some("−y"),
            Which::BoxFace(3) => Some("+y"),
            Which::BoxFace(4) => Some("bottom (−z)"),
            Which::BoxFace(_) => Some("top (+z)"),
            _ => None,
        }
    }
}

/// True if the faces are several box faces (a verb after them is plural).
pub fn are_several(faces: &[Which]) -> bool {
    faces.iter().filter(|w| w.box_face().is_some()).count() > 1
}

/// Some faces of one primitive, `of` naming it: "the +x face of a `box`",
/// "the −y and +y faces of this `box`"; a primitive that is a single face
/// is just `of` ("a `poly`").
pub fn describe_of(faces: &[Which], of: &str) -> String {
    let names: Vec<&str> = faces.iter().filter_map(|w| w.box_face()).collect();
    match names.as_slice() {
        [] => of.to_string(),
        [one] => format!("the {one} face of {of}"),
        [first @ .., last] => format!("the {} and {last} faces of {of}", first.join(", ")),
    }
}

/// A planar face in some common frame.
#[derive(Clone, Debug)]
pub struct Face {
    /// The outline, in order (empty for a plane, which is infinite).
    pub points: Vec<DVec3>,
    /// Unit normal toward the primitive's outside.
    pub normal: DVec3,
    /// `normal · p` for points p of the face.
    pub offset: f64,
    pub which: Which,
    /// Caller's tag (e.g. the index of the piece the face belongs to).
    pub tag: usize,
}

impl Face {
    pub fn is_infinite(&self) -> bool {
        self.points.is_empty()
    }

    pub fn area(&self) -> f64 {
        if self.points.is_empty() {
            return f64::INFINITY;
        }
        newell(&self.points).length() / 2.0
    }
}

/// The Newell normal of a polygon, not normalized (its length is twice the
/// area for a planar polygon): the one in `src/proc`.
pub use crate::proc::newell_normal as newell;

fn polygon_face(points: Vec<DVec3>, xf: &Affine, which: Which, tag: usize) -> Option<Face> {
    let pts: Vec<DVec3> = points.iter().map(|&p| xf.point(p)).collect();
    let mut n = newell(&pts);
    if mirrors(xf) {
        // A mirror reverses the winding but not which side is outside.
        n = -n;
    }
    let n = n.try_normalize()?;
    let offset = pts.iter().map(|p| n.dot(*p)).sum::<f64>() / pts.len() as f64;
    Some(Face {
        points: pts,
        normal: n,
        offset,
        which,
        tag,
    })
}

/// The planar faces of a primitive mapped by `xf`; curved primitives have
/// none.
pub fn faces_of(kind: &NodeKind, xf: &Affine, tag: usize, out: &mut Vec<Face>) {
    match kind {
        NodeKind::Box { corner1, corner2 } => {
            let (a, b) = (corner1.min(*corner2), corner1.max(*corner2));
            let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
            // Counter-clockwise seen from outside.
            let quads = [
                [
                    p(a.x, a.y, a.z),
                    p(a.x, a.y, b.z),
                    p(a.x, b.y, b.z),
                    p(a.x, b.y, a.z),
                ],
                [
                    p(b.x, a.y, a.z),
                    p(b.x, b.y, a.z),
                    p(b.x, b.y, b.z),
                    p(b.x, a.y, b.z),
                ],
                [
                    p(a.x, a.y, a.z),
                    p(b.x, a.y, a.z),
                    p(b.x, a.y, b.z),
                    p(a.x, a.y, b.z),
                ],
                [
                    p(a.x, b.y, a.z),
                    p(a.x, b.y, b.z),
                    p(b.x, b.y, b.z),
                    p(b.x, b.y, a.z),
                ],
                [
                    p(a.x, a.y, a.z),
                    p(a.x, b.y, a.z),
                    p(b.x, b.y, a.z),
                    p(b.x, a.y, a.z),
                ],
                [
                    p(a.x, a.y, b.z),
                    p(b.x, a.y, b.z),
                    p(b.x, b.y, b.z),
                    p(a.x, b.y, b.z),
                ],
            ];
            for (i, q) in quads.into_iter().enumerate() {
                if let Some(f) = polygon_face(q.to_vec(), xf, Which::BoxFace(i as u8), tag) {
                    out.push(f);
                }
            }
        }
        NodeKind::Triangle(t) => {
            if let Some(f) = polygon_face(t.points().to_vec(), xf, Which::Triangle, tag) {
                out.push(f);
            }
        }
        NodeKind::Poly(v) => {
            if let Some(f) = polygon_face(v.to_vec(), xf, Which::Poly, tag) {
                out.push(f);
            }
        }
        NodeKind::Disc {
            radius,
            center,
            normal,
        } => {
            let Some(n) = normal.try_normalize() else {
                return;
            };
            let u = n.any_orthonormal_vector();
            let v = n.cross(u);
            let pts: Vec<DVec3> = (0..24)
                .map(|i| {
                    let a = i as f64 * std::f64::consts::TAU / 24.0;
                    *center + (u * a.cos() + v * a.sin()) * *radius
                })
                .collect();
            if let Some(f) = polygon_face(pts, xf, Which::Disc, tag) {
                out.push(f);
            }
        }
        NodeKind::Plane { point, normal } => {
            let Some(n) = normal.try_normalize() else {
                return;
            };
            // Normals map with the inverse transpose; a point and two
            // in-plane directions give the same plane without inverting.
            let u = n.any_orthonormal_vector();
            let v = n.cross(u);
            let p = xf.point(*point);
            let du = xf.vector(u);
            let dv = xf.vector(v);
            let mut m = du.cross(dv);
            if mirrors(xf) {
                m = -m;
            }
            let Some(m) = m.try_normalize() else {
                return;
            };
            out.push(Face {
                points: Vec::new(),
                normal: m,
                offset: m.dot(p),
                which: Which::Plane,
                tag,
            });
        }
        _ => {}
    }
}

/// A pair of coincident faces: indices into the face list, the area they
/// share, and whether their outside normals point the same way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coincidence {
    pub a: usize,
    pub b: usize,
    pub area: f64,
    pub same_side: bool,
}

/// Pairs of faces that lie in one plane within `tol` and overlap with an
/// area larger than `min_area` and than a thousandth of the smaller face,
/// for which `wanted(a, b)` holds (called before the outlines are clipped,
/// so it should be cheap).
pub fn coincident(
    faces: &[Face],
    tol: f64,
    min_area: f64,
    mut wanted: impl FnMut(&Face, &Face) -> bool,
) -> Vec<Coincidence> {
    // Canonical plane: the normal's sign chosen so its largest component
    // is positive; quantized for grouping.
    const ANGLE: f64 = 1e-6;
    let canon = |f: &Face| -> (DVec3, f64) {
        let n = f.normal;
        let big = if n.x.abs() >= n.y.abs() && n.x.abs() >= n.z.abs() {
            n.x
        } else if n.y.abs() >= n.z.abs() {
            n.y
        } else {
            n.z
        };
        if big < 0.0 {
            (-n, -f.offset)
        } else {
            (n, f.offset)
        }
    };
    let mut keyed: Vec<((i64, i64, i64), f64, usize)> = faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let (n, d) = canon(f);
            let q = |v: f64| (v / ANGLE).round() as i64;
            ((q(n.x), q(n.y), q(n.z)), d, i)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut out = Vec::new();
    let mut start = 0;
    while start < keyed.len() {
        let mut end = start + 1;
        while end < keyed.len() && keyed[end].0 == keyed[start].0 {
            end += 1;
        }
        // Faces of one normal, sorted by offset: runs within `tol`.
        let mut i = start;
        while i < end {
            let mut j = i + 1;
            while j < end && keyed[j].1 - keyed[j - 1].1 <= tol {
                j += 1;
            }
            if j - i > 1 {
                let group: Vec<usize> = keyed[i..j].iter().map(|k| k.2).collect();
                plane_group(faces, &group, tol, min_area, &mut wanted, &mut out);
            }
            i = j;
        }
        start = end;
    }
    out
}

/// Pairs within one plane: sweep over the outlines' boxes.
fn plane_group(
    faces: &[Face],
    group: &[usize],
    tol: f64,
    min_area: f64,
    wanted: &mut impl FnMut(&Face, &Face) -> bool,
    out: &mut Vec<Coincidence>,
) {
    let n = faces[group[0]].normal;
    let axis = dominant_axis(n);
    let boxes: Vec<(usize, Option<(DVec2, DVec2)>)> = group
        .iter()
        .map(|&i| {
            let f = &faces[i];
            if f.is_infinite() {
                (i, None)
            } else {
                let mut lo = DVec2::splat(f64::INFINITY);
                let mut hi = DVec2::splat(f64::NEG_INFINITY);
                for &p in &f.points {
                    let q = project(p, axis);
                    lo = lo.min(q);
                    hi = hi.max(q);
                }
                (i, Some((lo, hi)))
            }
        })
        .collect();
    // Infinite planes overlap every face of their plane.
    let (infinite, mut finite): (Vec<_>, Vec<_>) = boxes.into_iter().partition(|b| b.1.is_none());
    for (k, &(pi, _)) in infinite.iter().enumerate() {
        for &(qi, _) in &infinite[k + 1..] {
            push_pair(faces, pi, qi, f64::INFINITY, wanted, out);
        }
        for &(qi, _) in &finite {
            let area = faces[qi].area();
            if area > min_area {
                push_pair(faces, pi, qi, area, wanted, out);
            }
        }
    }
    finite.sort_by(|a, b| {
        let (x, y) = (a.1.map_or(0.0, |b| b.0.x), b.1.map_or(0.0, |b| b.0.x));
        x.total_cmp(&y)
    });
    // Outlines are cut into convex pieces once per face, when first needed.
    let mut outlines: std::collections::HashMap<usize, std::rc::Rc<Outline>> = Default::default();
    for k in 0..finite.len() {
        let (i, Some((alo, ahi))) = finite[k] else {
            continue;
        };
        for &(j, bb) in &finite[k + 1..] {
            let Some((blo, bhi)) = bb else { continue };
            if blo.x >= ahi.x - tol {
                break;
            }
            if blo.y >= ahi.y - tol || alo.y >= bhi.y - tol {
                continue;
            }
            if !wanted(&faces[i], &faces[j]) {
                continue;
            }
            let area = {
                let mut outline = |f: usize| -> std::rc::Rc<Outline> {
                    outlines
                        .entry(f)
                        .or_insert_with(|| {
                            let p: Vec<DVec2> =
                                faces[f].points.iter().map(|&p| project(p, axis)).collect();
                            std::rc::Rc::new(Outline::new(&p))
                        })
                        .clone()
                };
                let (oa, ob) = (outline(i), outline(j));
                oa.overlap(&ob) / n.to_array()[axis].abs().max(1e-12)
            };
            let smaller = faces[i].area().min(faces[j].area());
            if area > min_area && area > smaller * 1e-3 {
                out.push(Coincidence {
                    a: i.min(j),
                    b: i.max(j),
                    area,
                    same_side: faces[i].normal.dot(faces[j].normal) > 0.0,
                });
            }
        }
    }
}

fn push_pair(
    faces: &[Face],
    i: usize,
    j: usize,
    area: f64,
    wanted: &mut impl FnMut(&Face, &Face) -> bool,
    out: &mut Vec<Coincidence>,
) {
    if wanted(&faces[i], &faces[j]) {
        out.push(Coincidence {
            a: i.min(j),
            b: i.max(j),
            area,
            same_side: faces[i].normal.dot(faces[j].normal) > 0.0,
        });
    }
}

/// The axis along which a normal is largest (dropped when projecting).
pub fn dominant_axis(n: DVec3) -> usize {
    let a = n.abs();
    if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    }
}

/// Drops coordinate `axis`.
pub fn project(p: DVec3, axis: usize) -> DVec2 {
    match axis {
        0 => DVec2::new(p.y, p.z),
        1 => DVec2::new(p.z, p.x),
        _ => DVec2::new(p.x, p.y),
    }
}

/// Signed area of a 2-D polygon (positive when counter-clockwise).
pub fn signed_area(p: &[DVec2]) -> f64 {
    let mut a = 0.0;
    for i in 0..p.len() {
        let (u, v) = (p[i], p[(i + 1) % p.len()]);
        a += u.x * v.y - v.x * u.y;
    }
    a / 2.0
}

fn is_convex(p: &[DVec2]) -> bool {
    let n = p.len();
    if n < 4 {
        return true;
    }
    let mut sign = 0.0;
    for i in 0..n {
        let (a, b, c) = (p[i], p[(i + 1) % n], p[(i + 2) % n]);
        let cr = (b - a).perp_dot(c - b);
        if cr.abs() < 1e-15 {
            continue;
        }
        if sign == 0.0 {
            sign = cr.signum();
        } else if cr.signum() != sign {
            return false;
        }
    }
    true
}

/// Counter-clockwise copy of a polygon.
fn ccw(p: &[DVec2]) -> Vec<DVec2> {
    let mut v = p.to_vec();
    if signed_area(&v) < 0.0 {
        v.reverse();
    }
    v
}

/// Splits a simple polygon into triangles (ear clipping; O(n²), the
/// largest polygons of the corpus have 144 vertices).
pub fn triangulate(p: &[DVec2]) -> Vec<[DVec2; 3]> {
    let poly = ccw(p);
    let mut idx: Vec<usize> = (0..poly.len()).collect();
    let mut out = Vec::new();
    let mut guard = 0;
    while idx.len() > 3 && guard < 10 * poly.len() * poly.len() + 10 {
        guard += 1;
        let n = idx.len();
        let mut clipped = false;
        for k in 0..n {
            let (ia, ib, ic) = (idx[(k + n - 1) % n], idx[k], idx[(k + 1) % n]);
            let (a, b, c) = (poly[ia], poly[ib], poly[ic]);
            if (b - a).perp_dot(c - b) <= 0.0 {
                continue;
            }
            // A vertex on the ear's boundary blocks it too (a reflex corner
            // on the diagonal).
            let inside = idx.iter().any(|&m| {
                let q = poly[m];
                m != ia
                    && m != ib
                    && m != ic
                    && q != a
                    && q != b
                    && q != c
                    && point_in_triangle(q, a, b, c)
            });
            if !inside {
                out.push([a, b, c]);
                idx.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            // Not simple (or degenerate): fall back to a fan.
            break;
        }
    }
    if idx.len() >= 3 {
        for k in 1..idx.len() - 1 {
            out.push([poly[idx[0]], poly[idx[k]], poly[idx[k + 1]]]);
        }
    }
    out
}

fn point_in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    let d1 = (b - a).perp_dot(p - a);
    let d2 = (c - b).perp_dot(p - b);
    let d3 = (a - c).perp_dot(p - c);
    d1 >= 0.0 && d2 >= 0.0 && d3 >= 0.0
}

/// Area of the intersection of two convex counter-clockwise polygons
/// (Sutherland–Hodgman). `buf` holds two scratch lists reused across calls
/// (this runs for every pair of pieces of coincident faces).
fn convex_overlap(a: &[DVec2], b: &[DVec2], buf: &mut [Vec<DVec2>; 2]) -> f64 {
    let [out, input] = buf;
    out.clear();
    out.extend_from_slice(a);
    for i in 0..b.len() {
        if out.is_empty() {
            return 0.0;
        }
        let (e0, e1) = (b[i], b[(i + 1) % b.len()]);
        let inside = |p: DVec2| (e1 - e0).perp_dot(p - e0) >= 0.0;
        std::mem::swap(out, input);
        out.clear();
        for k in 0..input.len() {
            let (p, q) = (input[k], input[(k + 1) % input.len()]);
            let (ip, iq) = (inside(p), inside(q));
            if ip {
                out.push(p);
            }
            if ip != iq {
                let d = q - p;
                let den = (e1 - e0).perp_dot(d);
                if den.abs() > 0.0 {
                    let t = (e1 - e0).perp_dot(e0 - p) / den;
                    out.push(p + d * t.clamp(0.0, 1.0));
                }
            }
        }
    }
    signed_area(out).abs()
}

/// A 2-D outline cut into convex counter-clockwise pieces (itself when it
/// is convex, else its triangles), each with its bounding box, so that
/// overlaps are only clipped where pieces can meet.
pub struct Outline {
    pieces: Vec<(Vec<DVec2>, DVec2, DVec2)>,
}

impl Outline {
    pub fn new(p: &[DVec2]) -> Outline {
        let c = ccw(p);
        let convex: Vec<Vec<DVec2>> = if is_convex(&c) {
            vec![c]
        } else {
            triangulate(&c).into_iter().map(|t| t.to_vec()).collect()
        };
        let pieces = convex
            .into_iter()
            .map(|piece| {
                let mut lo = DVec2::splat(f64::INFINITY);
                let mut hi = DVec2::splat(f64::NEG_INFINITY);
                for &q in &piece {
                    lo = lo.min(q);
                    hi = hi.max(q);
                }
                (piece, lo, hi)
            })
            .collect();
        Outline { pieces }
    }

    /// Area of the intersection with another outline.
    pub fn overlap(&self, other: &Outline) -> f64 {
        let mut buf = [Vec::new(), Vec::new()];
        let mut sum = 0.0;
        for (a, alo, ahi) in &self.pieces {
            for (b, blo, bhi) in &other.pieces {
                if blo.x >= ahi.x || alo.x >= bhi.x || blo.y >= ahi.y || alo.y >= bhi.y {
                    continue;
                }
                sum += convex_overlap(a, b, &mut buf);
            }
        }
        sum
    }
}

/// Area of the intersection of two simple polygons.
pub fn overlap_area(a: &[DVec2], b: &[DVec2]) -> f64 {
    Outline::new(a).overlap(&Outline::new(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, s: f64) -> Vec<DVec2> {
        vec![
            DVec2::new(x0, y0),
            DVec2::new(x0 + s, y0),
            DVec2::new(x0 + s, y0 + s),
            DVec2::new(x0, y0 + s),
        ]
    }

    #[test]
    fn convex_and_concave_overlaps() {
        assert!((overlap_area(&square(0.0, 0.0, 2.0), &square(1.0, 1.0, 2.0)) - 1.0).abs() < 1e-12);
        assert!(overlap_area(&square(0.0, 0.0, 1.0), &square(1.0, 0.0, 1.0)).abs() < 1e-12);
        // An L shape (area 3) against the square it wraps.
        let l = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        assert!((overlap_area(&l, &square(1.0, 1.0, 1.0))).abs() < 1e-12);
        assert!((overlap_area(&l, &square(0.0, 0.0, 2.0)) - 3.0).abs() < 1e-12);
        assert_eq!(triangulate(&l).len(), 4);
    }

    #[test]
    fn box_faces_point_outward_and_mirrors_keep_sides() {
        let b = NodeKind::Box {
            corner1: DVec3::ZERO,
            corner2: DVec3::ONE,
        };
        let mut out = Vec::new();
        faces_of(&b, &Affine::IDENTITY, 0, &mut out);
        assert_eq!(out.len(), 6);
        assert_eq!(out[5].normal, DVec3::Z);
        assert_eq!(out[0].normal, -DVec3::X);
        let mirror = crate::scene::transform::Xform::scale(DVec3::new(-1.0, 1.0, 1.0))
            .unwrap()
            .fwd;
        let mut m = Vec::new();
        faces_of(&b, &mirror, 0, &mut m);
        // The +x face maps to x = −1, still facing away from the box.
        assert_eq!(m[1].normal, -DVec3::X);
        assert!((m[1].offset - 1.0).abs() < 1e-12);
    }

    #[test]
    fn coincident_faces_are_paired() {
        let mut faces = Vec::new();
        let outer = NodeKind::Box {
            corner1: DVec3::ZERO,
            corner2: DVec3::ONE,
        };
        let inner = NodeKind::Box {
            corner1: DVec3::splat(0.25),
            corner2: DVec3::new(0.75, 0.75, 1.0),
        };
        faces_of(&outer, &Affine::IDENTITY, 0, &mut faces);
        faces_of(&inner, &Affine::IDENTITY, 1, &mut faces);
        let pairs = coincident(&faces, 1e-9, 1e-12, |a, b| a.tag != b.tag);
        assert_eq!(pairs.len(), 1, "{pairs:?}");
        assert!((pairs[0].area - 0.25).abs() < 1e-12);
        assert!(pairs[0].same_side);
    }
}
