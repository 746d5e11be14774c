//! Cylinder: an open tube of radius 1, 0 ≤ z ≤ 1 in its canonical frame
//! (EXACT.md §7.6).

use glam::DVec3;

use super::canon::{canon, canon_bounds, tube_hit};
use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Debug)]
pub struct Cylinder {
    pub x: Xform,
}

impl Cylinder {
    /// `None` if degenerate (r ≤ 0 or the ends coincide).
    pub fn new(r: f64, base: DVec3, top: DVec3) -> Option<Cylinder> {
        if r <= 0.0 {
            return None;
        }
        let mut a = top - base;
        let len = normalize(&mut a);
        if len < EPS {
            return None;
        }
        Some(Cylinder {
            x: canon(base, a, r, len),
        })
    }

    pub fn bounds(&self) -> Bounds {
        canon_bounds(&self.x.fwd, DVec3::new(-1.0, -1.0, 0.0), DVec3::ONE)
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let mut r = *ray;
        let f = r.xform(&self.x.inv);
        let tm = tmin * f;
        let (o, d) = (r.o, r.d);
        let a = d.x * d.x + d.y * d.y;
        if a < EPS * EPS {
            return None;
        }
        let b = d.x * o.x + d.y * o.y;
        let c = o.x * o.x + o.y * o.y - 1.0;
        tube_hit((a, b, c), o.z, d.z, 0.0, tm, f, tmax)
    }

    pub fn normal(&self, p: DVec3) -> Geometry {
        let mut q = self.x.inv.point(p);
        q.z = 0.0;
        Geometry::flat(normal_xform(q, &self.x.inv))
    }

    pub fn uv(&self, p: DVec3) -> Uv {
        let q = self.x.inv.point(p);
        let v = q.z;
        let mut u = if q.x > 1.0 {
            0.0
        } else if q.x < -1.0 {
            0.5
        } else {
            q.x.acos() / TWO_PI
        };
        if q.y < 0.0 {
            u = 1.0 - u;
        }
        let pv = normalized(self.x.fwd.vector(DVec3::Z));
        let pu = normalized(self.x.fwd.vector(DVec3::new(-q.y, q.x, 0.0)));
        Uv { u, v, pu, pv }
    }
}
