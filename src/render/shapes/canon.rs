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
