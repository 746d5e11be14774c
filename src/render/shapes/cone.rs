//! Cone: x² + y² = z², start ≤ z ≤ 1 in its canonical frame (EXACT.md
//! §7.7).

use glam::DVec3;

use super::canon::{canon, canon_bounds, tube_hit};
use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Debug)]
pub struct Cone {
    pub x: Xform,
    pub start: f64,
}

impl Cone {
    /// `None` if degenerate (equal radii are built as cylinders by the
    /// lowering; coincident ends).
    pub fn new(rb: f64, b: DVec3, ra: f64, ap: DVec3) -> Option<Cone> {
        let (rb, b, ra, ap) = if ra < rb {
            (ra, ap, rb, b)
        } else {
            (rb, b, ra, ap)
        };
        if equal(ra, rb) {
            return None;
        }
        let mut a = ap - b;
        let len = normalize(&mut a);
        if len < EPS {
            return None;
        }
        let tantheta = (ra - rb) / len;
        let lp = rb / tantheta;
        let apex = DVec3::new((-lp) * a.x + b.x, (-lp) * a.y + b.y, (-lp) * a.z + b.z);
        let tl = lp + len;
        let start = lp / tl;
        Some(Cone {
            x: canon(apex, a, ra, tl),
            start,
        })
    }

    pub fn bounds(&self) -> Bounds {
        canon_bounds(&self.x.fwd, DVec3::new(-1.0, -1.0, self.start), DVec3::ONE)
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let mut r = *ray;
        let f = r.xform(&self.x.inv);
        let tm = tmin * f;
        let (o, d) = (r.o, r.d);
        let a = d.x * d.x + d.y * d.y - d.z * d.z;
        let b = d.x * o.x + d.y * o.y - d.z * o.z;
        let c = o.x * o.x + o.y * o.y - o.z * o.z;
        if a.abs() < EPS {
            let t = -0.5 * c / b;
            let z = o.z + t * d.z;
            if t < tm || z < self.start || z > 1.0 {
                return None;
            }
            let t = t / f;
            return (t <= tmax).then_some(t);
        }
        tube_hit((a, b, c), o.z, d.z, self.start, tm, f, tmax)
    }

    pub fn normal(&self, p: DVec3) -> Geometry {
        let q = self.x.inv.point(p);
        let n = DVec3::new(q.x * q.z, q.y * q.z, (-q.x) * q.x - q.y * q.y);
        Geometry::flat(normal_xform(n, &self.x.inv))
    }

    pub fn uv(&self, p: DVec3) -> Uv {
        let q = self.x.inv.point(p);
        let v = (q.z - self.start) / (1.0 - self.start);
        let u = if q.z < EPS {
            0.0
        } else {
            let c = q.x / q.z;
            if c > 1.0 {
                0.0
            } else if c < -1.0 {
                0.5
            } else {
                let u = c.acos() / TWO_PI;
                if q.y < 0.0 {
                    1.0 - u
                } else {
                    u
                }
            }
        };
        // [BUG] Pv is the canonical point; Pu goes through fwd twice.
        let pv = normalized(q);
        let pu = normalized(
            self.x
                .fwd
                .vector(self.x.fwd.vector(DVec3::new(-q.y, q.x, 0.0))),
        );
        Uv { u, v, pu, pv }
    }
}
