//! Sphere and torus: latitude–longitude grids in rayshade's uv layout.

use glam::{DVec2, DVec3};

use super::quadric::canonical_frame;
use super::{apply, check_cap, circle_segments, local_chord, Context, TessError, Tolerance};
use crate::proc::mesh::Mesh;
use crate::scene::transform::Xform;

/// A sphere: `n` segments around +z (u = 0 on +x, 0.25 toward +y), `m`
/// rings from the south pole (v = 0 at −z) to the north pole (v = 1).
/// Closed: the seam column and the poles are copies of the same positions.
pub(super) fn sphere(
    radius: f64,
    center: DVec3,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<Mesh, TessError> {
    let (n, m) = sphere_grid(radius, tol, ctx)?;
    Ok(unit_grid_sphere(
        n as usize, m as usize, radius, center, ctx,
    ))
}

/// The triangles of [`sphere`]'s mesh, without making it.
pub(super) fn sphere_count(radius: f64, tol: &Tolerance, ctx: &Context) -> Result<u64, TessError> {
    let (n, m) = sphere_grid(radius, tol, ctx)?;
    Ok(2 * n * (m - 1))
}

/// The segments around and the rings of a sphere's grid (refused above
/// the cap).
fn sphere_grid(radius: f64, tol: &Tolerance, ctx: &Context) -> Result<(u64, u64), TessError> {
    let e = local_chord(tol, ctx, 2.0 * radius);
    // The worst chord is a cell diagonal, at most √2 times the angular
    // step θ: r·(1 − cos(θ/√2)) ≤ e bounds its sagitta.
    let by_chord = if e >= radius {
        3.0
    } else {
        let theta = std::f64::consts::SQRT_2 * (1.0 - e / radius).acos();
        (std::f64::consts::TAU / theta.max(1e-9)).ceil()
    };
    let n = (circle_segments(radius, radius, tol) as f64)
        .max(by_chord)
        .clamp(6.0, 1e12) as u64;
    let m = n.div_ceil(2).max(3);
    check_cap(2 * n * (m - 1), tol)?;
    Ok((n, m))
}

fn unit_grid_sphere(n: usize, m: usize, r: f64, c: DVec3, ctx: &Context) -> Mesh {
    let tau = std::f64::consts::TAU;
    let mut mesh = Mesh::with_source(ctx.source);
    // Unit directions of ring j, column i (column n copies column 0).
    let ring: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let a = tau * i as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect();
    let mut index = vec![0u32; (m + 1) * (n + 1)];
    for j in 0..=m {
        let phi = std::f64::consts::PI * j as f64 / m as f64;
        let (rho, z) = if j == 0 {
            (0.0, -1.0)
        } else if j == m {
            (0.0, 1.0)
        } else {
            (phi.sin(), -phi.cos())
        };
        for i in 0..=n {
            let (cx, cy) = ring[i % n];
            let dir = DVec3::new(rho * cx, rho * cy, z);
            // At the poles each column gets its own copy with the u of the
            // middle of its triangle, so textures do not swirl.
            let u = if j == 0 || j == m {
                (i as f64 + 0.5) / n as f64
            } else {
                i as f64 / n as f64
            };
            let v = j as f64 / m as f64;
            index[j * (n + 1) + i] = mesh.vertex(c + dir * r, dir, DVec2::new(u, v));
        }
    }
    let at = |j: usize, i: usize| index[j * (n + 1) + i];
    for j in 0..m {
        for i in 0..n {
            let (a, b, cc, d) = (at(j, i), at(j, i + 1), at(j + 1, i + 1), at(j + 1, i));
            if j == 0 {
                // South pole: a and b are the pole.
                mesh.tri(a, cc, d);
            } else if j + 1 == m {
                // North pole: c and d are the pole.
                mesh.tri(a, b, d);
            } else {
                mesh.tri(a, b, cc);
                mesh.tri(a, cc, d);
            }
        }
    }
    mesh
}

/// A torus with rayshade's uv: u around the axis from the canonical frame's
/// +x, v = 0 at the innermost point of the tube, 0.25 on the −axis side.
pub(super) fn torus(
    major: f64,
    minor: f64,
    center: DVec3,
    axis: DVec3,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<Mesh, TessError> {
    let (n, k) = torus_grid(major, minor, tol, ctx)?;
    let (n, k) = (n as usize, k as usize);
    let tau = std::f64::consts::TAU;
    let mut mesh = Mesh::with_source(ctx.source);
    let around: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let a = tau * i as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect();
    let tube: Vec<(f64, f64)> = (0..k)
        .map(|j| {
            let a = tau * j as f64 / k as f64;
            (a.cos(), a.sin())
        })
        .collect();
    let mut index = vec![0u32; (k + 1) * (n + 1)];
    for j in 0..=k {
        let (cp, sp) = tube[j % k];
        for i in 0..=n {
            let (ct, st) = around[i % n];
            let rho = major - minor * cp;
            let p = DVec3::new(rho * ct, rho * st, -minor * sp);
            let nrm = DVec3::new(-cp * ct, -cp * st, -sp);
            let uv = DVec2::new(i as f64 / n as f64, j as f64 / k as f64);
            index[j * (n + 1) + i] = mesh.vertex(p, nrm, uv);
        }
    }
    let at = |j: usize, i: usize| index[j * (n + 1) + i];
    for j in 0..k {
        for i in 0..n {
            let (a, b, c, d) = (at(j, i), at(j, i + 1), at(j + 1, i + 1), at(j + 1, i));
            mesh.tri(a, b, c);
            mesh.tri(a, c, d);
        }
    }
    // Into the torus's frame (rotation onto the axis, then the centre).
    let frame = canonical_frame(center, axis, 1.0, 1.0);
    let x = Xform {
        fwd: frame,
        inv: frame.inverse().unwrap_or(frame),
    };
    apply(&mut mesh, &x);
    // The frame is a rotation: keep the analytic normals exact.
    for nn in &mut mesh.normals {
        *nn = nn.normalize_or_zero();
    }
    Ok(mesh)
}

/// The triangles of [`torus`]'s mesh, without making it.
pub(super) fn torus_count(
    major: f64,
    minor: f64,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<u64, TessError> {
    let (n, k) = torus_grid(major, minor, tol, ctx)?;
    Ok(2 * n * k)
}

/// The segments around the axis and around the tube of a torus's grid
/// (refused above the cap).
fn torus_grid(
    major: f64,
    minor: f64,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<(u64, u64), TessError> {
    let e = local_chord(tol, ctx, 2.0 * (major + minor));
    let n = circle_segments(major + minor, e * 0.45, tol).max(6);
    let k = circle_segments(minor, e * 0.45, tol).max(4);
    check_cap(2 * n * k, tol)?;
    Ok((n, k))
}
