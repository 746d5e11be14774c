//! Open cylinders and cones in rayshade's canonical frames (EXACT.md §7.6,
//! §7.7): u around the axis from the frame's +x, v along it.

use glam::{DVec2, DVec3};

use super::{check_cap, circle_segments, local_chord, Context, TessError, Tolerance};
use crate::proc::mesh::{normal_xform, Mesh};
use crate::scene::transform::{normalize_like_reference, Affine, Xform, EPSILON};

/// `canon(origin, axis, r, len)` of EXACT.md §0.5: the map from the
/// canonical shape (unit radius, 0 ≤ z ≤ 1) to the object, i.e.
/// `diag(r, r, len) × Rot × Trans(origin)` where `Rot` turns +z onto the
/// unit `axis`.
pub fn canonical_frame(origin: DVec3, axis: DVec3, r: f64, len: f64) -> Affine {
    let axis = normalize_like_reference(axis).0;
    let rot_axis = if 1.0 - axis.z.abs() < EPSILON {
        DVec3::X
    } else {
        normalize_like_reference(DVec3::new(axis.y, -axis.x, 0.0)).0
    };
    let rot = Xform::rotation_matrix(rot_axis, -axis.z.clamp(-1.0, 1.0).acos());
    let scale = Affine {
        m: [[r, 0.0, 0.0], [0.0, r, 0.0], [0.0, 0.0, len]],
        t: [0.0; 3],
    };
    let trans = Affine {
        t: origin.to_array(),
        ..Affine::IDENTITY
    };
    scale.then(&rot).then(&trans)
}

/// A cone from radius `r0` at `p0` to `r1` at `p1` (a cylinder when the
/// radii are equal), open at both ends.
pub(super) fn cone(
    r0: f64,
    p0: DVec3,
    r1: f64,
    p1: DVec3,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<Mesh, TessError> {
    let (rb, b, ra, ap) = small_end_first(r0, p0, r1, p1);
    let (axis, len) = normalize_like_reference(ap - b);
    let n = cone_segments(r0, r1, len, tol, ctx)? as usize;
    let cylinder = (ra - rb).abs() < EPSILON;
    // Canonical shape: rings at z0 (small end) and z1 = 1 with radii.
    let (frame, z0, rho0) = if cylinder {
        (canonical_frame(b, axis, ra, len), 0.0, 1.0)
    } else {
        let (lp, start) = apex_distance(ra, rb, len);
        let apex = b - axis * lp;
        (canonical_frame(apex, axis, ra, lp + len), start, start)
    };
    let inv = frame.inverse().unwrap_or(Affine::IDENTITY);
    let tau = std::f64::consts::TAU;
    let ring: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let a = tau * i as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect();
    let normal = |x: f64, y: f64, z: f64| -> DVec3 {
        let c = if cylinder {
            DVec3::new(x, y, 0.0)
        } else {
            DVec3::new(x * z, y * z, -x * x - y * y)
        };
        normal_xform(&inv, c)
    };
    let mut mesh = Mesh::with_source(ctx.source);
    let apex_fan = !cylinder && rho0 <= 0.0;
    let mut lower = Vec::with_capacity(n + 1);
    let mut upper = Vec::with_capacity(n + 1);
    for i in 0..=n {
        let (c, s) = ring[i % n];
        let u = i as f64 / n as f64;
        // Upper (large) ring at z = 1, radius 1.
        let nu = normal(c, s, 1.0);
        upper.push(mesh.vertex(frame.point(DVec3::new(c, s, 1.0)), nu, DVec2::new(u, 1.0)));
        if apex_fan {
            // One apex copy per column with the normal of its column.
            let um = (i as f64 + 0.5) / n as f64;
            let a = tau * um;
            let na = normal(a.cos(), a.sin(), 1.0);
            lower.push(mesh.vertex(frame.point(DVec3::ZERO), na, DVec2::new(um, 0.0)));
        } else {
            let nl = normal(c * rho0, s * rho0, z0);
            lower.push(mesh.vertex(
                frame.point(DVec3::new(c * rho0, s * rho0, z0)),
                nl,
                DVec2::new(u, 0.0),
            ));
        }
    }
    for i in 0..n {
        let (a, b2, c, d) = (lower[i], lower[i + 1], upper[i + 1], upper[i]);
        if apex_fan {
            mesh.tri(a, c, d);
        } else {
            mesh.tri(a, b2, c);
            mesh.tri(a, c, d);
        }
    }
    Ok(mesh)
}

/// The triangles of [`cone`]'s mesh (two per segment), without making it.
pub(super) fn cone_count(
    r0: f64,
    p0: DVec3,
    r1: f64,
    p1: DVec3,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<u64, TessError> {
    let (rb, b, ra, ap) = small_end_first(r0, p0, r1, p1);
    let len = normalize_like_reference(ap - b).1;
    let n = cone_segments(r0, r1, len, tol, ctx)?;
    let cylinder = (ra - rb).abs() < EPSILON;
    // A cone that comes to a point is a fan from its apex.
    let apex_fan = !cylinder && apex_distance(ra, rb, len).1 <= 0.0;
    Ok(if apex_fan { n } else { 2 * n })
}

/// A cone's ends as the reference orders them, the smaller first:
/// `(small radius, its centre, large radius, its centre)`.
fn small_end_first(r0: f64, p0: DVec3, r1: f64, p1: DVec3) -> (f64, DVec3, f64, DVec3) {
    if r1 < r0 {
        (r1, p1, r0, p0)
    } else {
        (r0, p0, r1, p1)
    }
}

/// A cone's distance from its apex to the small end (radius `rb`, the
/// large one `ra` at `len` further), and that distance as a fraction of
/// the apex's distance to the large end.
fn apex_distance(ra: f64, rb: f64, len: f64) -> (f64, f64) {
    let tan = (ra - rb) / len;
    let lp = rb / tan;
    (lp, lp / (lp + len))
}

/// The segments around a cone or cylinder of end radii `r0`, `r1` and
/// axis length `len` (refused above the cap).
fn cone_segments(
    r0: f64,
    r1: f64,
    len: f64,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<u64, TessError> {
    let rmax = r0.max(r1);
    let e = local_chord(tol, ctx, (2.0 * rmax).max(len));
    let n = circle_segments(rmax, e, tol).max(6);
    check_cap(2 * n, tol)?;
    Ok(n)
}
