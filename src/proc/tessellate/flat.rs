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
    let segs = disc_segments(radius, tol, ctx)?;
    let (u, v) = coordsys(n);
    let ring: Vec<DVec3> = (0..segs)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / segs as f64;
            center + (u * a.cos() + v * a.sin()) * radius
        })
        .collect();
    Ok(disc_from_ring(center, n, radius, &ring, ctx))
}

/// The segments of a disc's rim, one triangle each (refused above the
/// cap): [`disc`]'s triangle count.
pub(super) fn disc_segments(radius: f64, tol: &Tolerance, ctx: &Context) -> Result<u64, TessError> {
    let e = local_chord(tol, ctx, 2.0 * radius);
    let segs = circle_segments(radius, e, tol).max(6);
    check_cap(segs, tol)?;
    Ok(segs)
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

/// Grid steps per side of a plane laid out for baking.
const PLANE_GRID: usize = 32;

/// An infinite plane as a square around the part of the scene it can be
/// seen with; returns the mesh and the square's half-size.
/// The triangles of [`plane`]'s mesh: a grid when it is laid out for
/// baking (a cut with an eye), else two.
pub(super) fn plane_count(ctx: &Context) -> u64 {
    let baked = ctx
        .plane_cut
        .is_some_and(|c| !c.bounds.is_empty() && c.eye.is_some());
    if baked {
        2 * (PLANE_GRID * PLANE_GRID) as u64
    } else {
        2
    }
}

pub(super) fn plane(point: DVec3, normal: DVec3, ctx: &Context) -> (Mesh, f64) {
    let n = normalize_like_reference(normal).0;
    let (u, v) = coordsys(n);
    let cut = ctx.plane_cut.filter(|c| !c.bounds.is_empty());
    // The grid is centred on the eye's foot, the plain square on the
    // bounds' centre.
    let eye = cut
        .and_then(|c| c.eye)
        .map(|e| (e - n * (e - point).dot(n), (e - point).dot(n).abs()));
    let (center, half) = match cut {
        Some(c) => {
            let b = c.bounds;
            let center = match eye {
                Some((foot, _)) => foot,
                None => b.center() - n * (b.center() - point).dot(n),
            };
            let half = b
                .corners()
                .iter()
                .map(|&k| {
                    let d = k - center;
                    d.dot(u).abs().max(d.dot(v).abs())
                })
                .fold(0.0f64, f64::max);
            // A margin, and never a point-sized plane.
            (center, (half * 1.1).max(b.size().length() * 0.05).max(1e-3))
        }
        None => (point, 100.0),
    };
    let mut mesh = Mesh::with_source(ctx.source);
    // Offsets along u and v from the centre: equal angles seen from the
    // eye at height h (h·tan θ), or just the two corners.
    let steps: Vec<f64> = match eye {
        Some((_, h)) if h > half * 1e-6 => {
            let max = (half / h).atan();
            (0..=PLANE_GRID)
                .map(|i| h * (max * (2.0 * i as f64 / PLANE_GRID as f64 - 1.0)).tan())
                .collect()
        }
        Some(_) => (0..=PLANE_GRID)
            .map(|i| half * (2.0 * i as f64 / PLANE_GRID as f64 - 1.0))
            .collect(),
        None => vec![-half, half],
    };
    let grid = eye.is_some();
    let k = steps.len();
    let mut idx = Vec::with_capacity(k * k);
    for (j, &b) in steps.iter().enumerate() {
        for (i, &a) in steps.iter().enumerate() {
            let p = center + u * a + v * b;
            let uv = if grid {
                DVec2::new(i as f64, j as f64) / (k - 1) as f64
            } else {
                let w = p - point;
                DVec2::new(w.dot(u), w.dot(v))
            };
            idx.push(mesh.vertex(p, n, uv));
        }
    }
    for j in 0..k - 1 {
        for i in 0..k - 1 {
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)].map(|(x, y)| idx[y * k + x]);
            mesh.tri(c[0], c[1], c[2]);
            mesh.tri(c[0], c[2], c[3]);
        }
    }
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
