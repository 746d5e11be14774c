//! Sphere (EXACT.md §7.3).

use glam::DVec3;

use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Debug)]
pub struct Sphere {
    pub c: DVec3,
    pub r: f64,
    pub rsq: f64,
}

impl Sphere {
    pub fn new(c: DVec3, r: f64) -> Sphere {
        Sphere { c, r, rsq: r * r }
    }

    pub fn bounds(&self) -> Bounds {
        Bounds {
            lo: DVec3::new(self.c.x - self.r, self.c.y - self.r, self.c.z - self.r),
            hi: DVec3::new(self.c.x + self.r, self.c.y + self.r, self.c.z + self.r),
        }
    }

    /// Near root if beyond `tmin` (the far root is then not tried), else
    /// the far root. Acceptance `t ≤ tmax` (the caller applies the strict
    /// rule).
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let a = DVec3::new(self.c.x - ray.o.x, self.c.y - ray.o.y, self.c.z - ray.o.z);
        let b = dot(a, ray.d);
        let t = b * b - a.x * a.x - a.y * a.y - a.z * a.z + self.rsq;
        if t < 0.0 {
            return None;
        }
        let t = t.sqrt();
        let near = b - t;
        if near > tmin {
            return (near <= tmax).then_some(near);
        }
        let far = b + t;
        (far > tmin && far <= tmax).then_some(far)
    }

    pub fn normal(&self, p: DVec3) -> Geometry {
        let n = DVec3::new(
            (p.x - self.c.x) / self.r,
            (p.y - self.c.y) / self.r,
            (p.z - self.c.z) / self.r,
        );
        Geometry::flat(n)
    }

    pub fn entering(&self, ray: &Ray, tmin: f64) -> bool {
        let q = at(ray.o, tmin, ray.d) - self.c;
        dot(q, q) > self.rsq
    }

    pub fn uv(&self, p: DVec3) -> Uv {
        let w = normalized(p - self.c);
        let phi = if w.z > 1.0 {
            PI
        } else if w.z < -1.0 {
            0.0
        } else {
            (-w.z).acos()
        };
        let v = phi / PI;
        let u = if v.abs() < EPS || equal(v, 1.0) {
            0.0
        } else {
            let th = w.x / phi.sin();
            let th = if th > 1.0 {
                0.0
            } else if th < -1.0 {
                0.5
            } else {
                th.acos() / TWO_PI
            };
            if w.y > 0.0 {
                th
            } else {
                1.0 - th
            }
        };
        let pu = normalized(DVec3::new(-w.y, w.x, 0.0));
        let pv = normcross(w, pu);
        Uv { u, v, pu, pv }
    }
}
