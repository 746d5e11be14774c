//! Torus (EXACT.md §7.8): the quartic of §7.9 in the canonical frame.

use glam::DVec3;

use super::canon::{canon, canon_bounds};
use super::roots::{solve_quartic, Vec3Roots};
use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Debug)]
pub struct Torus {
    pub a: f64,
    pub b: f64,
    pub a_sq: f64,
    pub b_sq: f64,
    pub x: Xform,
}

impl Torus {
    pub fn new(a: f64, b: f64, c: DVec3, n: DVec3) -> Option<Torus> {
        let mut n = n;
        if a < EPS || b < EPS || normalize(&mut n) == 0.0 {
            return None;
        }
        Some(Torus {
            a,
            b,
            a_sq: a * a,
            b_sq: b * b,
            x: canon(c, n, 1.0, 1.0),
        })
    }

    pub fn bounds(&self) -> Bounds {
        let r = self.a + self.b;
        canon_bounds(
            &self.x.fwd,
            DVec3::new(-r, -r, -self.b),
            DVec3::new(r, r, self.b),
        )
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let mut r = *ray;
        let f = r.xform(&self.x.inv);
        let tm = tmin * f;
        let (o, d) = (r.o, r.d);
        let z0 = o.z * o.z;
        let z1 = d.z * d.z;
        let tz = o.z * d.z;
        let g0 = o.x * o.x + o.y * o.y + z0 - self.a_sq - self.b_sq;
        let g2 = o.x * d.x + o.y * d.y + tz;
        let c = [
            g0 * g0 + 4.0 * self.a_sq * (z0 - self.b_sq),
            4.0 * (g2 * g0 + 2.0 * self.a_sq * tz),
            2.0 * (g0 + 2.0 * g2 * g2 + 2.0 * self.a_sq * z1),
            4.0 * g2,
            1.0,
        ];
        let mut roots = Vec3Roots::default();
        solve_quartic(c, &mut roots);
        let mut best = 0.0;
        let mut found = false;
        for &x in roots.as_slice() {
            if x > tm && (!found || x < best) {
                best = x;
                found = true;
            }
        }
        let t = best / f;
        (t > tmin && t <= tmax).then_some(t)
    }

    pub fn normal(&self, p: DVec3) -> Geometry {
        let q = self.x.inv.point(p);
        let rho = (q.x * q.x + q.y * q.y).sqrt();
        let (xm, ym) = if rho > EPS {
            (self.a * q.x / rho, self.a * q.y / rho)
        } else {
            (0.0, 0.0)
        };
        let n = DVec3::new(q.x - xm, q.y - ym, q.z);
        Geometry::flat(normal_xform(n, &self.x.inv))
    }

    pub fn uv(&self, p: DVec3, m: DVec3) -> Uv {
        let q = self.x.inv.point(p);
        let rho = (q.x * q.x + q.y * q.y).sqrt();
        let (ct, st) = (q.x / rho, q.y / rho);
        let mut u = if ct > 1.0 {
            0.0
        } else if ct < -1.0 {
            0.5
        } else {
            ct.acos() / TWO_PI
        };
        if st < 0.0 {
            u = 1.0 - u;
        }
        let pu = normalized(self.x.fwd.vector(DVec3::new(-q.y, q.x, 0.0)));
        let cp = -(rho - self.a) / self.b;
        let mut v = if cp > 1.0 {
            0.0
        } else if cp < -1.0 {
            0.5
        } else {
            cp.acos() / TWO_PI
        };
        if q.z > 0.0 {
            v = 1.0 - v;
        }
        // [BUG] Pu is already transformed: a double transform.
        let pv = normalized(self.x.fwd.vector(cross(m, pu)));
        Uv { u, v, pu, pv }
    }
}
