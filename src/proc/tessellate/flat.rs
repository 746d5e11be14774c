//! Flat primitives: disc, plane (cut to the scene), triangle.

use glam::{DVec2, DVec3};

use super::{check_cap, circle_segments, local_chord, Context, TessError, Tolerance};
use crate::proc::mesh::Mesh;
use crate::scene::geometry::Triangle;
use crate::scene::transform::{normalize_like_reference, EPSILON};

/// The reference's `coordsys(n)`: two unit vectors U, V with U × V = n.
pub fn coordsys(n: DVec3) -> (DVec3, DVec3) {
    let (mut u, len) = normalize_like_reference(DVec3::new(-n.y, n.x, 0.0));
    if len == 0.0 {
        u = normalize_like_reference(DVec3::new(n.z, 0.0, -n.x)).0;
    }
    let v = normalize_like_reference(n.cross(u)).0;
    (u, v)
}

/// The disc's uv at a point, exactly as the reference computes it
/// (EXACT.md §7.5, with its use of the absolute x and y).
fn disc_uv(p: DVec3, q: DVec3, r: f64) -> DVec2 {
    let d = p - q;
    let e2 = d.x * d.x + d.y * d.y + d.z * d.z;
    if e2 < EPSILON {
        return DVec2::ZERO;
    }
    let e = e2.sqrt();
    let v = e / r;
    let c = p.x / e;
    let u = if c.abs() > 1.0 {
        0.5
    } else {
        let u = c.acos() / std::f64::consts::TAU;
        if p.y < 0.0 {
            1.0 - u
        } else {
            u
        }
    };
    DVec2::new(u, v)
}

/// A disc as a fan, counter-clockwise seen from its normal.
pub(super) fn disc(
    radius: f64,
    center: DVec3,
    normal: DVec3,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<Mesh, TessError> {
    let n = normalize_like_reference(normal).0;
    let e = local_chord(tol, ctx, 2.0 * radius);
    let segs = circle_segments(radius, e, tol).max(6);
    check_cap(segs, tol)?;
    let (u, v) = coordsys(n);
    let ring: Vec<DVec3> = (0..segs)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / segs as f64;
            center + (u * a.cos() + v * a.sin()) * radius
        })
        .collect();
    Ok(disc_from_ring(center, n, radius, &ring, ctx))
}

/// A disc fan over a given rim (used to cap a cylinder with exactly its
/// own rim vertices, so the two weld). The rim must run counter-clockwise
/// seen from `n`.
pub fn disc_from_ring(center: DVec3, n: DVec3, radius: f64, ring: &[DVec3], ctx: &Context) -> Mesh {
    let mut mesh = Mesh::with_source(ctx.source);
    let c = mesh.vertex(center, n, disc_uv(center, center, radius));
    let idx: Vec<u32> = ring
        .iter()
        .map(|&p| mesh.vertex(p, n, disc_uv(p, center, radius)))
        .collect();
    for i in 0..idx.len() {
        mesh.tri(c, idx[i], idx[(i + 1) % idx.len()]);
    }
    mesh
}

/// An infinite plane as a square around the part of the scene it can be
/// seen with; returns the mesh and the square's half-size.
pub(super) fn plane(point: DVec3, normal: DVec3, ctx: &Context) -> (Mesh, f64) {
    let n = normalize_like_reference(normal).0;
    let (u, v) = coordsys(n);
    let (center, half) = match ctx.plane_bounds.filter(|b| !b.is_empty()) {
        Some(b) => {
            let c = b.center();
            let c = c - n * (c - point).dot(n);
            let half = b
                .corners()
                .iter()
                .map(|&k| {
                    let d = k - c;
                    d.dot(u).abs().max(d.dot(v).abs())
                })
                .fold(0.0f64, f64::max);
            // A margin, and never a point-sized plane.
            (c, (half * 1.1).max(b.size().length() * 0.05).max(1e-3))
        }
        None => (point, 100.0),
    };
    let mut mesh = Mesh::with_source(ctx.source);
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let idx: Vec<u32> = corners
        .iter()
        .map(|&(a, b)| {
            let p = center + u * (a * half) + v * (b * half);
            let w = p - point;
            mesh.vertex(p, n, DVec2::new(w.dot(u), w.dot(v)))
        })
        .collect();
    mesh.tri(idx[0], idx[1], idx[2]);
    mesh.tri(idx[0], idx[2], idx[3]);
    (mesh, half)
}

/// A triangle: flat (normal (p2 − p1) × (p3 − p2)), Phong (vertex normals;
/// its front is where they point, as the reference turns the geometric
/// normal), or `triangleuv`. Without uvs the vertices get rayshade's
/// (u, v) = (0, 0), (1, 0), (0, 1).
pub(super) fn triangle(t: &Triangle, ctx: &Context) -> Mesh {
    let mut mesh = Mesh::with_source(ctx.source);
    let [a, b, c] = triangle_vertices(t).map(|(p, n, uv)| mesh.vertex(p, n, uv));
    mesh.tri(a, b, c);
    mesh
}

/// The three vertices (position, normal, uv) of [`triangle`]'s mesh, in
/// order: what the exporter appends without building a mesh per triangle.
pub fn triangle_vertices(t: &Triangle) -> [(DVec3, DVec3, DVec2); 3] {
    let [p1, p2, p3] = t.points();
    let g = (p2 - p1).cross(p3 - p2);
    let gn = g.normalize_or_zero();
    let mut normals = match t.normals() {
        Some(ns) => ns.map(|n| normalize_like_reference(n).0),
        None => [gn; 3],
    };
    let mut uvs = t.uvs().unwrap_or([DVec2::ZERO, DVec2::X, DVec2::Y]);
    let mut pts = [p1, p2, p3];
    if t.has_normals() && normals[0].dot(gn) < 0.0 {
        pts.swap(1, 2);
        normals.swap(1, 2);
        uvs.swap(1, 2);
    }
    [0, 1, 2].map(|k| (pts[k], normals[k], uvs[k]))
}
