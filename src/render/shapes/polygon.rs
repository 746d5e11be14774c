//! Polygon with the reference's winding-number rule (EXACT.md §7.13).

use glam::DVec3;

use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Proj {
    X,
    Y,
    Z,
}

#[derive(Clone, Debug)]
pub struct Polygon {
    /// Projected vertices (a, b).
    pts: Box<[[f64; 2]]>,
    /// Their extent: outside it the winding number is 0 (all vertices lie
    /// in two adjacent quadrants), so the loop can be skipped exactly.
    amin: [f64; 2],
    amax: [f64; 2],
    lo: DVec3,
    hi: DVec3,
    n: DVec3,
    d: f64,
    proj: Proj,
}

impl Polygon {
    pub fn new(v: &[DVec3], flip: bool) -> Option<Polygon> {
        if v.len() < 3 {
            return None;
        }
        let mut n = DVec3::ZERO;
        let mut prev = v[v.len() - 1];
        for &cur in v {
            n.x += (prev.y - cur.y) * (prev.z + cur.z);
            n.y += (prev.z - cur.z) * (prev.x + cur.x);
            n.z += (prev.x - cur.x) * (prev.y + cur.y);
            prev = cur;
        }
        if normalize(&mut n) == 0.0 {
            return None;
        }
        if flip {
            n = scale(-1.0, n);
        }
        let d = dot(n, v[0]);
        let mx = |a: f64, b: f64| if a > b { a } else { b };
        let m = mx(n.y.abs(), n.z.abs());
        let m = mx(n.x.abs(), m);
        let proj = if m == n.x.abs() {
            Proj::X
        } else if m == n.y.abs() {
            Proj::Y
        } else {
            Proj::Z
        };
        let pts = v
            .iter()
            .map(|p| match proj {
                Proj::X => [p.y, p.z],
                Proj::Y => [p.x, p.z],
                Proj::Z => [p.x, p.y],
            })
            .collect::<Box<[[f64; 2]]>>();
        let mut amin = pts[0];
        let mut amax = pts[0];
        for p in pts.iter() {
            for k in 0..2 {
                amin[k] = amin[k].min(p[k]);
                amax[k] = amax[k].max(p[k]);
            }
        }
        let mut lo = v[0];
        let mut hi = v[0];
        for p in v {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        Some(Polygon {
            pts,
            amin,
            amax,
            lo,
            hi,
            n,
            d,
            proj,
        })
    }

    pub fn bounds(&self) -> Bounds {
        Bounds {
            lo: self.lo,
            hi: self.hi,
        }
    }

    /// Acceptance `tmin ≤ t ≤ tmax`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let k = dot(self.n, ray.d);
        if k.abs() < EPS {
            return None;
        }
        let t = (self.d - dot(self.n, ray.o)) / k;
        if t < tmin || t > tmax {
            return None;
        }
        let (o, d) = (ray.o, ray.d);
        let c = match self.proj {
            Proj::X => [o.y + t * d.y, o.z + t * d.z],
            Proj::Y => [o.x + t * d.x, o.z + t * d.z],
            Proj::Z => [o.x + t * d.x, o.y + t * d.y],
        };
        if c[0] < self.amin[0] || c[0] > self.amax[0] || c[1] < self.amin[1] || c[1] > self.amax[1]
        {
            return None;
        }
        let quad = |w: &[f64; 2]| -> i32 {
            if w[0] < c[0] {
                if w[1] < c[1] {
                    2
                } else {
                    1
                }
            } else if w[1] < c[1] {
                3
            } else {
                0
            }
        };
        let pts = &self.pts;
        let mut last = pts[pts.len() - 1];
        let mut lq = quad(&last);
        let mut winding = 0i32;
        for cur in pts.iter() {
            let q = quad(cur);
            if q == lq {
                last = *cur;
                continue;
            }
            if (lq + 1) & 3 == q {
                winding += 1;
            } else if (q + 1) & 3 == lq {
                winding -= 1;
            } else {
                let rt = last[0] - cur[0];
                let lf = (last[1] - cur[1]) * (c[0] - last[0]);
                if lf + last[1] * rt > rt * c[1] {
                    winding += 2;
                } else {
                    winding -= 2;
                }
            }
            lq = q;
            last = *cur;
        }
        (winding != 0).then_some(t)
    }

    pub fn normal(&self) -> Geometry {
        Geometry::flat(self.n)
    }

    pub fn uv(&self, p: DVec3) -> Uv {
        Uv::flat(p.x, p.y)
    }
}
