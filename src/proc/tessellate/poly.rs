//! Polygons, concave ones included: convex ones as a fan, simple concave
//! ones by ear clipping, anything harder (self-intersecting, repeated or
//! near-touching vertices) by the constrained Delaunay triangulation of
//! their arrangement filtered with rayshade's non-zero winding rule
//! (`arrangement.rs`); what that refuses (past its limits, or too tangled
//! to resolve on its grid) by ear clipping that never fails, reported as
//! approximate.

use glam::{DVec2, DVec3};
use smallvec::SmallVec;

use super::arrangement::{triangulate_arrangement, Refusal};
use super::flat::coordsys;
use super::{Context, TessError, TessNote};
use crate::limits::MAX_POLYGON_EDGE_PAIRS;
use crate::proc::mesh::{Mesh, MeshAppender, Provenance};
use crate::scene::transform::normalize_like_reference;

/// The Newell normal of a vertex loop, as the reference computes it
/// (EXACT.md §7.13: from the last vertex round, in this order, so that
/// lowering, lint, export and render get the same bits): not normalized,
/// its length twice the area of a planar loop. The one copy; lint's
/// `faces::newell`, lowering's degenerate check and the renderer's
/// polygon use it.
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

/// The fan of a strictly convex, counter-clockwise loop (no reflex corner,
/// no reversal, turning once around): the same triangles up to diagonals
/// as the constrained Delaunay path, without building a triangulation —
/// most polygons of real meshes are quads and other convex faces, and the
/// general path costs about ten times more. Appends the triangles to
/// `out` and says whether the loop was one (nothing appended otherwise).
fn convex_fan(p: &[DVec2], out: &mut impl Extend<[u32; 3]>) -> bool {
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
            return false;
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
        return false;
    }
    out.extend(
        (1..n - 1)
            .filter(|&i| (p[i] - p[0]).perp_dot(p[i + 1] - p[0]) > 0.0)
            .map(|i| [0, i as u32, i as u32 + 1]),
    );
    true
}

/// Twice the signed area of the triangle `a b c` (positive when counter-
/// clockwise).
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Whether a loop is simple (no two edges touch except neighbours at
/// their shared corner, no zero-length edge, no spike folding back on
/// itself), judged conservatively: anything within `eps` (an area, in
/// [`orient`]'s units) of touching counts as touching. A star-shaped loop
/// is simple by [`turns_once_around`]; the others by a sweep over the
/// edges sorted by their leftmost x: only edges whose x ranges overlap are
/// compared, which for real polygons is a few at a time.
fn is_simple(p: &[DVec2], eps: f64) -> bool {
    let n = p.len();
    let after = |i: usize| if i + 1 == n { 0 } else { i + 1 };
    for i in 0..n {
        let (a, b) = (p[i], p[after(i)]);
        let c = p[after(after(i))];
        if a == b {
            return false;
        }
        // Neighbouring edges fold back onto each other.
        if orient(a, b, c).abs() <= eps && (b - a).dot(c - b) < 0.0 {
            return false;
        }
    }
    // The faces of gears and the like: star-shaped around their corners'
    // mean, told in one pass instead of the sweep's sort and comparisons.
    let mean = p.iter().copied().sum::<DVec2>() / n as f64;
    if turns_once_around(p, mean, eps) {
        return true;
    }
    /// An edge `a b` (from corner `i`) with its x extent.
    struct Edge {
        left: f64,
        right: f64,
        a: DVec2,
        b: DVec2,
        i: usize,
    }
    // Computed once, not per comparison, and sorted by their leftmost x.
    let mut edges: Vec<Edge> = (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[after(i)]);
            Edge {
                left: a.x.min(b.x),
                right: a.x.max(b.x),
                a,
                b,
                i,
            }
        })
        .collect();
    edges.sort_unstable_by(|x, y| x.left.total_cmp(&y.left));
    // `eps` is an area; as a distance along x, relative to the size.
    let size = p
        .iter()
        .fold(0.0f64, |m, q| m.max(q.x.abs()).max(q.y.abs()))
        .max(1e-300);
    let slack = eps / size;
    let mut active: Vec<&Edge> = Vec::new();
    for e in &edges {
        let x0 = e.left - slack;
        active.retain(|f| f.right >= x0);
        for f in &active {
            let adjacent = after(e.i) == f.i || after(f.i) == e.i;
            if !adjacent && segments_touch(e.a, e.b, f.a, f.b, eps) {
                return false;
            }
        }
        active.push(e);
    }
    true
}

/// Whether every edge has `c` on its left by more than `margin` (an area,
/// in [`orient`]'s units) and the loop turns once around `c`. Such a loop
/// is simple: each edge then sweeps an angle in (0, π) around `c`, so the
/// corners' angles increase all the way round, and every ray from `c`
/// meets the loop once. One turn means one edge crossing the ray from `c`
/// towards +x (upwards, as `c` is on its left).
fn turns_once_around(p: &[DVec2], c: DVec2, margin: f64) -> bool {
    let n = p.len();
    let mut crossings = 0;
    for i in 0..n {
        let (a, b) = (p[i], p[if i + 1 == n { 0 } else { i + 1 }]);
        if orient(a, b, c) <= margin {
            return false;
        }
        if a.y <= c.y && b.y > c.y {
            crossings += 1;
        }
    }
    crossings == 1
}

/// Whether two segments touch or come within `eps` of it.
fn segments_touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2, eps: f64) -> bool {
    let (amin, amax) = (a.min(b), a.max(b));
    let (cmin, cmax) = (c.min(d), c.max(d));
    let size = (amax - amin).max(cmax - cmin).max_element().max(1e-300);
    let slack = eps / size;
    if amax.x + slack < cmin.x
        || cmax.x + slack < amin.x
        || amax.y + slack < cmin.y
        || cmax.y + slack < amin.y
    {
        return false;
    }
    let sign = |v: f64| {
        if v > eps {
            1
        } else if v < -eps {
            -1
        } else {
            0
        }
    };
    let (o1, o2) = (sign(orient(a, b, c)), sign(orient(a, b, d)));
    let (o3, o4) = (sign(orient(c, d, a)), sign(orient(c, d, b)));
    // Strictly on both sides of each other: a proper crossing. Any zero
    // (near-collinear) with overlapping boxes: treated as touching.
    (o1 != o2 || o1 == 0) && (o3 != o4 || o3 == 0)
}

/// Ear clipping of a simple counter-clockwise loop: `None` when the loop
/// is not simple or not counter-clockwise, or when no ear can be found
/// (numerically hard cases, left to the constrained Delaunay path). A
/// corner is cut off when it is convex and no reflex corner lies in or on
/// the triangle it makes with its neighbours; only reflex corners can, so
/// only they are tested.
fn ear_clip(p: &[DVec2]) -> Option<Vec<[u32; 3]>> {
    let n = p.len();
    let area2: f64 = (0..n).map(|i| p[i].perp_dot(p[(i + 1) % n])).sum();
    let size = p
        .iter()
        .fold(0.0f64, |m, q| m.max(q.x.abs()).max(q.y.abs()));
    // Areas below this (relative to the polygon's size squared) are
    // numerically collinear.
    let eps = size * size * 1e-12;
    if area2.is_nan() || area2 <= eps || !is_simple(p, eps) {
        return None;
    }
    let mut next: Vec<u32> = (1..=n as u32).collect();
    next[n - 1] = 0;
    let mut prev: Vec<u32> = (0..n as u32)
        .map(|i| (i + n as u32 - 1) % n as u32)
        .collect();
    let corner = |prev: &[u32], next: &[u32], i: u32| {
        orient(
            p[prev[i as usize] as usize],
            p[i as usize],
            p[next[i as usize] as usize],
        )
    };
    let mut reflex: Vec<bool> = (0..n as u32)
        .map(|i| corner(&prev, &next, i) <= eps)
        .collect();
    // Sorted by x (and kept so: removal only retains), so an ear test looks
    // only at the reflex corners in its box's x range, found by binary
    // search, instead of at all of them. Each with its point: the search
    // and the scan then read one array, not an index and then the point.
    let mut reflex_list: Vec<(DVec2, u32)> = (0..n as u32)
        .filter(|&i| reflex[i as usize])
        .map(|i| (p[i as usize], i))
        .collect();
    // Stable: the x order of a polygon's corners comes in runs (about two
    // per turn around it), which that sort finds and merges. Ties keep
    // either order without changing the triangles: the ear test asks about
    // all corners in the range.
    reflex_list.sort_by(|a, b| a.0.x.total_cmp(&b.0.x));
    let mut triangles = Vec::with_capacity(n - 2);
    let mut left = n;
    let mut i = 0u32;
    // Steps since the last ear: a full turn without one means stuck.
    let mut idle = 0usize;
    // Entries of `reflex_list` that are no longer reflex.
    let mut stale = 0usize;
    while left > 3 {
        if idle > left {
            return None;
        }
        let (a, c) = (prev[i as usize], next[i as usize]);
        let is_ear = !reflex[i as usize] && {
            let (pa, pb, pc) = (p[a as usize], p[i as usize], p[c as usize]);
            // The ear's box, grown by the tolerance: most reflex corners
            // are outside it.
            let (lo, hi) = (pa.min(pb).min(pc), pa.max(pb).max(pc));
            let grow = DVec2::splat(eps / (hi - lo).max_element().max(1e-300));
            let (lo, hi) = (lo - grow, hi + grow);
            let from = reflex_list.partition_point(|&(q, _)| q.x < lo.x);
            let to = from + reflex_list[from..].partition_point(|&(q, _)| q.x <= hi.x);
            reflex_list[from..to].iter().all(|&(q, r)| {
                if q.y < lo.y || q.y > hi.y {
                    return true;
                }
                if r == a || r == c || !reflex[r as usize] {
                    return true;
                }
                // In or on the ear (within eps): not an ear.
                !(orient(pa, pb, q) >= -eps
                    && orient(pb, pc, q) >= -eps
                    && orient(pc, pa, q) >= -eps)
            })
        };
        if !is_ear {
            i = c;
            idle += 1;
            continue;
        }
        triangles.push([a, i, c]);
        next[a as usize] = c;
        prev[c as usize] = a;
        left -= 1;
        idle = 0;
        for v in [a, c] {
            if reflex[v as usize] && corner(&prev, &next, v) > eps {
                reflex[v as usize] = false;
                stale += 1;
            }
        }
        // Corners no longer reflex are skipped by the test above; the list
        // is compacted only when they are half of it (compacting at every
        // turn cost more than the rest of the loop).
        if stale * 2 > reflex_list.len() {
            reflex_list.retain(|&(_, r)| reflex[r as usize]);
            stale = 0;
        }
        // Continue from the previous corner: new ears appear next to the
        // one cut.
        i = a;
    }
    let a = prev[i as usize];
    let c = next[i as usize];
    triangles.push([a, i, c]);
    Some(triangles)
}

/// The result of triangulating a polygon in its plane.
pub struct PolyTriangulation {
    /// 3-D points: the polygon's vertices (index `i` is vertex `i`), then
    /// any points added where edges cross.
    pub points: Vec<DVec3>,
    /// Counter-clockwise seen from `normal`.
    pub triangles: Vec<[u32; 3]>,
    pub normal: DVec3,
    pub self_intersecting: bool,
    /// The triangles only approximate the polygon's area: its arrangement
    /// could not be triangulated exactly (see [`Refusal`]), so ears were
    /// clipped regardless of crossings.
    pub approximate: Option<Refusal>,
}

/// Triangulates a planar polygon (non-zero winding rule). `None` for a
/// degenerate one (no area).
pub fn triangulate_polygon(v: &[DVec3]) -> Option<PolyTriangulation> {
    let (n, len) = normalize_like_reference(newell_normal(v));
    // A vertex not finite (an OBJ may say `nan`), or so huge that the
    // normal overflows: no plane, no area.
    if !(len > 0.0 && n.is_finite()) || v.len() < 3 || !v.iter().all(|p| p.is_finite()) {
        return None;
    }
    if v.len() == 3 {
        return Some(PolyTriangulation {
            points: v.to_vec(),
            triangles: vec![[0, 1, 2]],
            normal: n,
            self_intersecting: false,
            approximate: None,
        });
    }
    let (u, w) = coordsys(n);
    let origin = v[0];
    let flat: Vec<DVec2> = v
        .iter()
        .map(|&p| DVec2::new((p - origin).dot(u), (p - origin).dot(w)))
        .collect();
    let mut fan = Vec::new();
    let convex = convex_fan(&flat, &mut fan);
    if let Some(triangles) = if convex { Some(fan) } else { ear_clip(&flat) } {
        return Some(PolyTriangulation {
            points: v.to_vec(),
            triangles,
            normal: n,
            self_intersecting: false,
            approximate: None,
        });
    }
    match cdt_triangulation(v, &flat, origin, (u, w), n) {
        Ok(t) => Some(t),
        Err(Refusal::Degenerate) => None,
        Err(why) => Some(PolyTriangulation {
            points: v.to_vec(),
            triangles: ear_clip_forced(&flat),
            normal: n,
            self_intersecting: true,
            approximate: Some(why),
        }),
    }
}

/// The general path: the constrained Delaunay triangulation of the loop
/// `flat`'s arrangement (the polygon `v` in the frame `origin`, `u`, `w`),
/// its triangles kept by the non-zero winding rule.
fn cdt_triangulation(
    v: &[DVec3],
    flat: &[DVec2],
    origin: DVec3,
    (u, w): (DVec3, DVec3),
    n: DVec3,
) -> Result<PolyTriangulation, Refusal> {
    let a = triangulate_arrangement(flat)?;
    // The polygon's vertices keep their indices (a repeated vertex maps to
    // its first), the crossings come after them.
    let mut points = v.to_vec();
    let index: Vec<u32> = a
        .points
        .iter()
        .map(|&(p, corner)| match corner {
            Some(k) => k as u32,
            None => {
                points.push(origin + u * p.x + w * p.y);
                points.len() as u32 - 1
            }
        })
        .collect();
    let triangles = a
        .triangles
        .iter()
        .map(|t| t.map(|i| index[i as usize]))
        .collect();
    Ok(PolyTriangulation {
        points,
        triangles,
        normal: n,
        self_intersecting: a.crossings > 0,
        approximate: None,
    })
}

/// Ear clipping for the loops the arrangement refused: it never fails.
/// Ears are cut as [`ear_clip`] cuts them (a convex corner whose triangle
/// holds no other corner); when none is left, or after
/// [`MAX_POLYGON_EDGE_PAIRS`] corner tests, the rest of the loop is cut as
/// a fan. Each triangle is turned counter-clockwise. Where edges cross,
/// triangles overlap or leave gaps: the result is approximate.
fn ear_clip_forced(p: &[DVec2]) -> Vec<[u32; 3]> {
    let n = p.len();
    let mut next: Vec<usize> = (1..=n).collect();
    next[n - 1] = 0;
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut triangles = Vec::with_capacity(n.saturating_sub(2));
    let mut push = |t: [usize; 3]| {
        let [a, b, c] = t;
        let t = if orient(p[a], p[b], p[c]) < 0.0 {
            [a, c, b]
        } else {
            t
        };
        triangles.push(t.map(|i| i as u32));
    };
    let (mut left, mut i, mut idle, mut work) = (n, 0usize, 0usize, 0usize);
    while left > 3 {
        if idle > left || work > MAX_POLYGON_EDGE_PAIRS {
            break;
        }
        let (a, c) = (prev[i], next[i]);
        let (pa, pb, pc) = (p[a], p[i], p[c]);
        let mut ear = orient(pa, pb, pc) > 0.0;
        let mut k = next[c];
        while ear && k != a {
            work += 1;
            let q = p[k];
            ear = !(orient(pa, pb, q) > 0.0 && orient(pb, pc, q) > 0.0 && orient(pc, pa, q) > 0.0);
            k = next[k];
        }
        if !ear {
            i = c;
            idle += 1;
            continue;
        }
        push([a, i, c]);
        next[a] = c;
        prev[c] = a;
        left -= 1;
        idle = 0;
        i = a;
    }
    // What is left, as a fan from the current corner.
    let mut k = next[i];
    while next[k] != i {
        push([i, k, next[k]]);
        k = next[k];
    }
    triangles
}

/// A polygon mesh: flat, Newell normal, uv = (x, y) as rayshade maps it.
pub(super) fn poly(v: &[DVec3], ctx: &Context) -> Result<(Mesh, Vec<TessNote>), TessError> {
    let mut appender = MeshAppender::new(Mesh::default());
    let note = poly_into(v, ctx.source, &mut appender);
    let mut mesh = appender.finish();
    if mesh.sources.is_empty() {
        mesh.sources.push(ctx.source);
    }
    Ok((mesh, note.into_iter().collect()))
}

/// [`poly`]'s vertices and triangles appended to a mesh being built (what
/// the exporter does for plain polygons, without a mesh for each); the
/// note, if any.
pub fn poly_into(v: &[DVec3], source: Provenance, out: &mut MeshAppender) -> Option<TessNote> {
    if convex_into(v, source, out) {
        return None;
    }
    let Some(t) = triangulate_polygon(v) else {
        return Some(TessNote::DegeneratePolygon);
    };
    let n = t.normal;
    out.push_indexed(
        t.points.iter().map(|&p| (p, n, DVec2::new(p.x, p.y))),
        &t.triangles,
        source,
    );
    if t.approximate.is_some() {
        return Some(TessNote::ApproximatePolygon);
    }
    t.self_intersecting
        .then_some(TessNote::SelfIntersectingPolygon)
}

/// [`poly_into`] of a small convex polygon (the quads that make up most
/// faces of imported meshes): the same triangles as
/// [`triangulate_polygon`], appended without its allocations. Whether it
/// was one (nothing appended otherwise).
fn convex_into(v: &[DVec3], source: Provenance, out: &mut MeshAppender) -> bool {
    const SMALL: usize = 8;
    if v.len() < 3 || v.len() > SMALL {
        return false;
    }
    let (n, len) = normalize_like_reference(newell_normal(v));
    if !(len > 0.0 && n.is_finite()) {
        return false;
    }
    let mut triangles: SmallVec<[[u32; 3]; SMALL]> = SmallVec::new();
    if v.len() == 3 {
        triangles.push([0, 1, 2]);
    } else {
        let (u, w) = coordsys(n);
        let origin = v[0];
        let flat: SmallVec<[DVec2; SMALL]> = v
            .iter()
            .map(|&p| DVec2::new((p - origin).dot(u), (p - origin).dot(w)))
            .collect();
        if !convex_fan(&flat, &mut triangles) {
            return false;
        }
    }
    out.push_indexed(
        v.iter().map(|&p| (p, n, DVec2::new(p.x, p.y))),
        &triangles,
        source,
    );
    true
}

#[cfg(test)]
mod convex_tests {
    use super::*;

    /// Its direction is the loop's normal by the right-hand rule and its
    /// length twice the area, whatever the plane; the bits are those of the
    /// reference's order (last vertex first), which lowering, lint and
    /// render rely on alike.
    #[test]
    fn newell_normal_is_twice_the_area_along_the_normal() {
        let square = [
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(2.0, 0.0, 1.0),
            DVec3::new(2.0, 2.0, 1.0),
            DVec3::new(0.0, 2.0, 1.0),
        ];
        assert_eq!(newell_normal(&square), DVec3::new(0.0, 0.0, 8.0));
        let reversed: Vec<_> = square.iter().rev().copied().collect();
        assert_eq!(newell_normal(&reversed), DVec3::new(0.0, 0.0, -8.0));
        // A tilted triangle: (b − a) × (c − a), the same up to rounding.
        let t = [
            DVec3::new(0.3, -1.0, 2.0),
            DVec3::new(1.7, 0.4, -0.5),
            DVec3::new(-0.2, 2.2, 0.9),
        ];
        let cross = (t[1] - t[0]).cross(t[2] - t[0]);
        assert!((newell_normal(&t) - cross).length() < 1e-12);
        assert_eq!(newell_normal(&t[..2]).length(), 0.0);
        assert_eq!(newell_normal(&[]), DVec3::ZERO);
        // The order of the sum is the reference's: from the last vertex.
        let mut n = DVec3::ZERO;
        let mut prev = t[2];
        for &cur in &t {
            n.x += (prev.y - cur.y) * (prev.z + cur.z);
            n.y += (prev.z - cur.z) * (prev.x + cur.x);
            n.z += (prev.x - cur.x) * (prev.y + cur.y);
            prev = cur;
        }
        assert_eq!(newell_normal(&t).to_array(), n.to_array());
    }

    /// The winding number of a closed loop around a point.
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

    /// Checks an ear clipping of `p` against the constrained Delaunay
    /// path: every triangle counter-clockwise and inside the polygon, and
    /// the areas summing to the polygon's (inside and adding up: no
    /// overlap, no gap).
    fn ears_match_the_cdt(p: &[DVec2]) {
        let ears = ear_clip(p).expect("a simple polygon is ear-clipped");
        assert_eq!(ears.len(), p.len() - 2);
        let v: Vec<DVec3> = p.iter().map(|q| DVec3::new(q.x, q.y, 0.0)).collect();
        let cdt =
            cdt_triangulation(&v, p, DVec3::ZERO, (DVec3::X, DVec3::Y), DVec3::Z).expect("cdt");
        let tri_area =
            |t: &[u32; 3]| orient(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]) / 2.0;
        let ear_area: f64 = ears.iter().map(tri_area).sum();
        let cdt_area: f64 = cdt
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| cdt.points[i as usize]);
                (b - a).cross(c - a).z / 2.0
            })
            .sum();
        let size: f64 = p.iter().fold(0.0, |m, q| m.max(q.length()));
        assert!(
            (ear_area - cdt_area).abs() <= 1e-9 * size * size,
            "{ear_area} vs {cdt_area}"
        );
        for t in &ears {
            assert!(tri_area(t) >= 0.0, "clockwise ear {t:?}");
            let [a, b, c] = t.map(|i| p[i as usize]);
            if tri_area(t) > 1e-12 * size * size {
                assert_eq!(winding(p, (a + b + c) / 3.0), 1, "ear {t:?} outside");
            }
        }
    }

    #[test]
    fn ear_clipping_covers_concave_polygons_like_the_cdt() {
        // Star-shaped polygons with random radii: simple, very concave.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in [4, 5, 7, 12, 40, 144, 300] {
            for _ in 0..20 {
                let p: Vec<DVec2> = (0..n)
                    .map(|k| {
                        let a = (k as f64 + 0.8 * rnd()) * std::f64::consts::TAU / n as f64;
                        let r = 0.2 + rnd();
                        DVec2::new(r * a.cos(), r * a.sin())
                    })
                    .collect();
                ears_match_the_cdt(&p);
            }
        }
        // A comb (deep notches) and an L with a collinear corner.
        let mut comb = vec![DVec2::new(0.0, 0.0)];
        for k in 0..10 {
            let x = k as f64;
            comb.extend([
                DVec2::new(x + 0.25, 0.0),
                DVec2::new(x + 0.25, 5.0),
                DVec2::new(x + 0.75, 5.0),
                DVec2::new(x + 0.75, 0.0),
            ]);
        }
        comb.extend([
            DVec2::new(10.0, 0.0),
            DVec2::new(10.0, -1.0),
            DVec2::new(0.0, -1.0),
        ]);
        // Written clockwise: counter-clockwise is its reverse.
        assert!(ear_clip(&comb).is_none());
        comb.reverse();
        ears_match_the_cdt(&comb);
        let l = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        ears_match_the_cdt(&l);
    }

    #[test]
    fn ear_clipping_takes_the_gears_and_leaves_hard_polygons_to_the_cdt() {
        // The 144-gons of the SPD gears, which the CDT used to take.
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/corpus/spd/gears.obj"
        );
        let text = std::fs::read_to_string(path).expect("gears.obj");
        let mut v = Vec::new();
        let mut big = 0;
        for line in text.lines() {
            let mut t = line.split_whitespace();
            match t.next() {
                Some("v") => {
                    let c: Vec<f64> = t.map(|x| x.parse().expect("number")).collect();
                    v.push(DVec3::new(c[0], c[1], c[2]));
                }
                Some("f") => {
                    let face: Vec<DVec3> = t
                        .map(|x| v[x.parse::<usize>().expect("index") - 1])
                        .collect();
                    if face.len() < 100 {
                        continue;
                    }
                    big += 1;
                    let (n, _) = normalize_like_reference(newell_normal(&face));
                    let (u, w) = coordsys(n);
                    let flat: Vec<DVec2> = face
                        .iter()
                        .map(|&p| DVec2::new((p - face[0]).dot(u), (p - face[0]).dot(w)))
                        .collect();
                    assert!(!convex_fan(&flat, &mut Vec::new()));
                    ears_match_the_cdt(&flat);
                }
                _ => {}
            }
        }
        assert_eq!(big, 128);
        // Crossing edges, a vertex touching an edge, a repeated vertex,
        // clockwise: not for ear clipping.
        let points =
            |xy: &[[f64; 2]]| -> Vec<DVec2> { xy.iter().map(|&p| DVec2::from(p)).collect() };
        let bowtie = points(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]);
        let touching = points(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.0], [0.0, 2.0]]);
        let repeated = points(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 1.0],
            [2.0, 2.0],
            [0.0, 2.0],
            [1.0, 1.0],
        ]);
        let clockwise = points(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]);
        for (name, polygon) in [
            ("bowtie", &bowtie),
            ("touching", &touching),
            ("repeated", &repeated),
            ("clockwise", &clockwise),
        ] {
            assert!(ear_clip(polygon).is_none(), "{name}");
        }
        // The polygon path still fills them by the winding rule.
        let v: Vec<DVec3> = touching.iter().map(|q| DVec3::new(q.x, q.y, 0.0)).collect();
        assert!(triangulate_polygon(&v).is_some());
    }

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
        let mut fan = Vec::new();
        assert!(convex_fan(&square, &mut fan));
        assert_eq!(fan.len(), 2);
        // A pentagram turns the same way at every corner but twice around.
        let star: Vec<DVec2> = (0..5)
            .map(|k| {
                let a = (k as f64) * 4.0 * std::f64::consts::PI / 5.0;
                DVec2::new(a.cos(), a.sin())
            })
            .collect();
        assert!(!convex_fan(&star, &mut Vec::new()));
        // A concave L.
        let l = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        assert!(!convex_fan(&l, &mut Vec::new()));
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

    /// The allocation-free path for small convex polygons appends exactly
    /// what the general one does, and leaves the others to it.
    #[test]
    fn small_convex_polygons_append_what_the_general_path_does() {
        let source = Provenance {
            node: crate::scene::NodeId(7),
            material: 3,
        };
        let general = |v: &[DVec3]| {
            let mut out = MeshAppender::new(Mesh::default());
            let t = triangulate_polygon(v).expect("triangulates");
            let n = t.normal;
            out.push_indexed(
                t.points.iter().map(|&p| (p, n, DVec2::new(p.x, p.y))),
                &t.triangles,
                source,
            );
            out.finish()
        };
        let tilted = |k: usize, r: f64| {
            (0..k)
                .map(|i| {
                    let a = i as f64 * std::f64::consts::TAU / k as f64;
                    DVec3::new(r * a.cos(), 0.3 * r * a.sin(), r * a.sin() + 0.7)
                })
                .collect::<Vec<_>>()
        };
        let mut cases = vec![
            vec![DVec3::ZERO, DVec3::X, DVec3::Y],
            vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
            // Clockwise seen from +Z: the Newell normal turns it round.
            vec![DVec3::ZERO, DVec3::Y, DVec3::new(1.0, 1.0, 0.0), DVec3::X],
        ];
        cases.extend((3..=8).map(|k| tilted(k, 2.5)));
        for v in &cases {
            let mut out = MeshAppender::new(Mesh::default());
            assert!(convex_into(v, source, &mut out), "{v:?}");
            assert_eq!(out.finish(), general(v), "{v:?}");
        }
        // A concave L, a 9-gon and a degenerate polygon are left alone.
        let l = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .map(|(x, y)| DVec3::new(x, y, 0.0));
        let line = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0, DVec3::X * 3.0];
        for v in [&l[..], &tilted(9, 1.0), &line[..]] {
            let mut out = MeshAppender::new(Mesh::default());
            assert!(!convex_into(v, source, &mut out));
            assert!(out.is_empty());
        }
    }

    /// Star-shaped loops found by `turns_once_around` are simple by the
    /// sweep too, and loops turning twice (a pentagram) or not around the
    /// mean are left to the sweep.
    #[test]
    fn star_shaped_loops_are_simple_by_the_sweep_too() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut stars = 0;
        for _ in 0..500 {
            let n = 3 + (next() * 200.0) as usize;
            let mut angles: Vec<f64> = (0..n).map(|_| next() * std::f64::consts::TAU).collect();
            angles.sort_by(f64::total_cmp);
            let p: Vec<DVec2> = angles
                .iter()
                .map(|&a| {
                    DVec2::new(a.cos(), a.sin()) * (1.0 + 0.3 * next()) + DVec2::new(3.0, -1.0)
                })
                .collect();
            let size = p
                .iter()
                .fold(0.0f64, |m, q| m.max(q.x.abs()).max(q.y.abs()));
            let eps = size * size * 1e-12;
            let mean = p.iter().copied().sum::<DVec2>() / n as f64;
            if turns_once_around(&p, mean, eps) {
                stars += 1;
                assert!(sweep_says_simple(&p, eps), "{p:?}");
            }
        }
        assert!(stars > 50, "{stars}");
        let pentagram: Vec<DVec2> = (0..5)
            .map(|k| {
                let a = (k as f64) * 4.0 * std::f64::consts::PI / 5.0;
                DVec2::new(a.cos(), a.sin())
            })
            .collect();
        assert!(!turns_once_around(&pentagram, DVec2::ZERO, 1e-12));
        assert!(!is_simple(&pentagram, 1e-12));
    }

    /// What `is_simple` says without its star-shaped shortcut: every pair
    /// of edges that are not neighbours compared, as the sweep does.
    fn sweep_says_simple(p: &[DVec2], eps: f64) -> bool {
        let n = p.len();
        let after = |i: usize| (i + 1) % n;
        (0..n).all(|i| {
            (0..n).all(|j| {
                i == j
                    || after(i) == j
                    || after(j) == i
                    || !segments_touch(p[i], p[after(i)], p[j], p[after(j)], eps)
            })
        })
    }
}
