//! Box (EXACT.md §7.2): the slab test on its own extent; from inside it
//! returns the exit point.

use glam::DVec3;

use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Debug)]
pub struct BoxShape {
    pub b: Bounds,
}

impl BoxShape {
    pub fn new(c1: DVec3, c2: DVec3) -> BoxShape {
        BoxShape {
            b: Bounds {
                lo: c1.min(c2),
                hi: c1.max(c2),
            },
        }
    }

    /// The slab test run without the `tmax` bound (which only rejects),
    /// then acceptance `t ≤ tmax`: equivalent to EXACT.md §7.2 with `<`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let t = slab_test(&self.b, ray, tmin, f64::INFINITY)?;
        (t <= tmax).then_some(t)
    }

    pub fn normal(&self, p: DVec3) -> Geometry {
        let (lo, hi) = (self.b.lo, self.b.hi);
        let n = if equal(p.x, hi.x) {
            DVec3::X
        } else if equal(p.x, lo.x) {
            -DVec3::X
        } else if equal(p.y, hi.y) {
            DVec3::Y
        } else if equal(p.y, lo.y) {
            -DVec3::Y
        } else if equal(p.z, hi.z) {
            DVec3::Z
        } else if equal(p.z, lo.z) {
            -DVec3::Z
        } else {
            DVec3::ZERO
        };
        Geometry::flat(n)
    }

    pub fn entering(&self, ray: &Ray, tmin: f64) -> bool {
        !self.b.contains_strict(at(ray.o, tmin, ray.d))
    }

    pub fn uv(&self) -> Uv {
        Uv::flat(0.0, 0.0)
    }
}
