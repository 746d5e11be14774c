//! The canonical frame of cylinders, cones and tori (EXACT.md §0.5,
//! `canon(origin, axis, r, len)`).

use glam::DVec3;

use crate::render::math::*;

/// `diag(r, r, len) × Rot × Trans(origin)`, with its inverse computed by
/// inversion of the final forward matrix. `axis` is a unit vector.
pub fn canon(origin: DVec3, axis: DVec3, r: f64, len: f64) -> Xform {
    let s = Affine {
        m: [[r, 0.0, 0.0], [0.0, r, 0.0], [0.0, 0.0, len]],
        t: [0.0; 3],
    };
    let rot_axis = if 1.0 - axis.z.abs() < EPS {
        DVec3::X
    } else {
        normalized(DVec3::new(axis.y, -axis.x, 0.0))
    };
    let rot = Xform::rotation_matrix(rot_axis, -axis.z.acos());
    let tr = Affine {
        m: Affine::IDENTITY.m,
        t: origin.to_array(),
    };
    let fwd = s.then(&rot).then(&tr);
    // A singular frame cannot happen for r, len ≥ ε; fall back to identity.
    let inv = fwd.inverse().unwrap_or(Affine::IDENTITY);
    Xform { fwd, inv }
}

/// A canonical box through the forward matrix.
pub fn canon_bounds(fwd: &Affine, lo: DVec3, hi: DVec3) -> Bounds {
    Bounds { lo, hi }.xform(fwd)
}

/// The hit of a ray with the tube of a cylinder or cone in the canonical
/// frame (EXACT.md §7.6, §7.7): of the roots of `a t² + 2b t + c = 0`,
/// those at `t ≥ tm` whose point lies in `z_lo ≤ z ≤ 1` (the ray's origin
/// `oz` and direction `dz` along the axis), the nearer, divided by `f` to
/// give a distance along the world ray, if it is within `tmax`. Inlined
/// into both shapes, as each had it written out.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn tube_hit(
    (a, b, c): (f64, f64, f64),
    oz: f64,
    dz: f64,
    z_lo: f64,
    tm: f64,
    f: f64,
    tmax: f64,
) -> Option<f64> {
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let disc = disc.sqrt();
    let t1 = (-b + disc) / a;
    let t2 = (-b - disc) / a;
    if t1 < tm && t2 < tm {
        return None;
    }
    let z1 = oz + t1 * dz;
    let z2 = oz + t2 * dz;
    let v1 = !(t1 < tm || z1 < z_lo || z1 > 1.0);
    let v2 = !(t2 < tm || z2 < z_lo || z2 > 1.0);
    let t = match (v1, v2) {
        (false, true) => t2 / f,
        (true, false) => t1 / f,
        (true, true) => (if t1 < t2 { t1 } else { t2 }) / f,
        (false, false) => return None,
    };
    (t <= tmax).then_some(t)
}
