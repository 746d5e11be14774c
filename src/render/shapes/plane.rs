//! Plane (EXACT.md §7.4). Unbounded.

use glam::DVec3;

use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Debug)]
pub struct Plane {
    pub q: DVec3,
    pub n: DVec3,
    pub d: f64,
}

impl Plane {
    pub fn new(q: DVec3, n: DVec3) -> Plane {
        let n = normalized(n);
        Plane { q, n, d: dot(n, q) }
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let k = dot(self.n, ray.d);
        if k.abs() < EPS {
            return None;
        }
        let t = (self.d - dot(self.n, ray.o)) / k;
        (t > tmin && t <= tmax).then_some(t)
    }

    pub fn normal(&self) -> Geometry {
        Geometry::flat(self.n)
    }

    /// `m` is the normal given by the caller (facing the ray).
    pub fn uv(&self, p: DVec3, m: DVec3) -> Uv {
        let (uu, vv) = coordsys(m);
        let w = p - self.q;
        Uv {
            u: dot(w, uu),
            v: dot(w, vv),
            pu: uu,
            pv: vv,
        }
    }
}
