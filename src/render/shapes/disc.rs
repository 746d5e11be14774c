//! Disc (EXACT.md §7.5).

use glam::DVec3;

use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Debug)]
pub struct Disc {
    pub q: DVec3,
    pub n: DVec3,
    pub rsq: f64,
    pub d: f64,
}

impl Disc {
    pub fn new(q: DVec3, r: f64, n: DVec3) -> Disc {
        let n = normalized(n);
        Disc {
            q,
            n,
            rsq: r * r,
            d: dot(q, n),
        }
    }

    pub fn bounds(&self) -> Bounds {
        let r = self.rsq.sqrt();
        let e = |c: f64| r * (1.0 - c * c).sqrt();
        let (ex, ey, ez) = (e(self.n.x), e(self.n.y), e(self.n.z));
        Bounds {
            lo: DVec3::new(self.q.x - ex, self.q.y - ey, self.q.z - ez),
            hi: DVec3::new(self.q.x + ex, self.q.y + ey, self.q.z + ez),
        }
    }

    /// Acceptance `tmin ≤ t ≤ tmax`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let t = ray.plane_hit(self.n, self.d, tmin, tmax)?;
        let h = at(ray.o, t, ray.d) - self.q;
        (dot(h, h) <= self.rsq).then_some(t)
    }

    pub fn normal(&self) -> Geometry {
        Geometry::flat(self.n)
    }

    pub fn uv(&self, p: DVec3, m: DVec3) -> Uv {
        let dx = p.x - self.q.x;
        let dy = p.y - self.q.y;
        let dz = p.z - self.q.z;
        let e2 = dx * dx + dy * dy + dz * dz;
        if e2 < EPS {
            // Derivatives unset in the reference [UB].
            return Uv::flat(0.0, 0.0);
        }
        let e = e2.sqrt();
        let v = e / self.rsq.sqrt();
        // The absolute p.x [BUG].
        let c = p.x / e;
        let u = if c.abs() > 1.0 {
            0.5
        } else {
            let u = c.acos() / TWO_PI;
            if p.y < 0.0 {
                1.0 - u
            } else {
                u
            }
        };
        let pv = p - self.q;
        let pu = cross(pv, m);
        Uv { u, v, pu, pv }
    }
}
