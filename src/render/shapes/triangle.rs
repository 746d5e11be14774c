//! Flat, Phong and uv triangles (EXACT.md §7.11).

use glam::{DVec2, DVec3};

use super::{Geometry, Uv};
use crate::render::math::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Z,
}

#[derive(Clone, Debug)]
pub struct Triangle {
    p: [DVec3; 3],
    /// Edges scaled by `1/g_axis`.
    e: [DVec3; 3],
    nrm: DVec3,
    d: f64,
    axis: Axis,
    /// Phong vertex normals.
    vn: Option<[DVec3; 3]>,
    /// triangleuv: vertex uv and the precomputed derivatives.
    uv: Option<([DVec2; 3], DVec3, DVec3)>,
}

impl Triangle {
    /// `flip` is the `-f` option. `None` when the reference drops it.
    pub fn new(
        p: [DVec3; 3],
        normals: Option<[DVec3; 3]>,
        uvs: Option<[DVec2; 3]>,
        flip: bool,
    ) -> Option<Triangle> {
        let mut e = [p[1] - p[0], p[2] - p[1], p[0] - p[2]];
        let mut g = cross(e[0], e[1]);
        let mut nrm = g;
        if normalize(&mut nrm) == 0.0 {
            return None;
        }
        if flip {
            nrm = scale(-1.0, nrm);
        }
        let mut d = dot(nrm, p[0]);
        let mut vn = None;
        if let Some(ns) = normals {
            let mut ns = ns;
            for n in ns.iter_mut() {
                if normalize(n) == 0.0 {
                    return None;
                }
            }
            if flip {
                for n in ns.iter_mut() {
                    *n = scale(-1.0, *n);
                }
            } else if dot(ns[0], nrm) < 0.0 {
                nrm = scale(-1.0, nrm);
                g = scale(-1.0, g);
                d = -d;
                for ed in e.iter_mut() {
                    *ed = scale(-1.0, *ed);
                }
            }
            vn = Some(ns);
        }
        let uv = uvs.map(|uv| {
            let (pu, pv) = uv_derivatives(&p, &uv);
            (uv, pu, pv)
        });
        let (ax, ay, az) = (g.x.abs(), g.y.abs(), g.z.abs());
        let (axis, ga) = if ax > ay && ax > az {
            (Axis::X, g.x)
        } else if ay > az {
            (Axis::Y, g.y)
        } else {
            (Axis::Z, g.z)
        };
        let s = 1.0 / ga;
        for ed in e.iter_mut() {
            *ed = DVec3::new(ed.x * s, ed.y * s, ed.z * s);
        }
        Some(Triangle {
            p,
            e,
            nrm,
            d,
            axis,
            vn,
            uv,
        })
    }

    pub fn is_phong(&self) -> bool {
        self.vn.is_some()
    }

    pub fn bounds(&self) -> Bounds {
        let p = &self.p;
        Bounds {
            lo: p[0].min(p[1]).min(p[2]),
            hi: p[0].max(p[1]).max(p[2]),
        }
    }

    /// Acceptance `tmin ≤ t ≤ tmax`; returns the barycentric weights.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, [f64; 3])> {
        let t = ray.plane_hit(self.nrm, self.d, tmin, tmax)?;
        let (o, d, e, p) = (ray.o, ray.d, &self.e, &self.p);
        let inr = |b: f64| (0.0..=1.0).contains(&b);
        // The weights in the plane of the coordinates `u`, `v` other than
        // the dominant axis: weight k is `e[j].u·(q_v − p[j].v) −
        // e[j].v·(q_u − p[j].u)` with j = (k + 1) mod 3, where q is the hit
        // point; each is checked as soon as it is known. A macro, so that
        // each axis keeps its own straight-line code.
        macro_rules! weights {
            ($u:ident, $v:ident) => {{
                let qu = o.$u + t * d.$u;
                let qv = o.$v + t * d.$v;
                let weight = |j: usize| e[j].$u * (qv - p[j].$v) - e[j].$v * (qu - p[j].$u);
                let b0 = weight(1);
                if !inr(b0) {
                    return None;
                }
                let b1 = weight(2);
                if !inr(b1) {
                    return None;
                }
                let b2 = weight(0);
                if !inr(b2) {
                    return None;
                }
                [b0, b1, b2]
            }};
        }
        let b = match self.axis {
            Axis::X => weights!(y, z),
            Axis::Y => weights!(z, x),
            Axis::Z => weights!(x, y),
        };
        Some((t, b))
    }

    /// The data [`Triangle::intersect`] reads, packed for an aggregate's
    /// leaf-ordered store ([`TriTest`]).
    pub fn test_data(&self) -> TriTest {
        let (e, p) = (&self.e, &self.p);
        // Per axis: the ray coordinates (ia, ib) and, per weight, the edge
        // and vertex components of `A·(q_ia − PA) − B·(q_ib − PB)`, in the
        // order `intersect` evaluates them (weight k uses edge/vertex
        // (k + 1) mod 3).
        let (ia, ib, ca, cb) = match self.axis {
            Axis::X => (2u8, 1u8, (1, 2), (2, 1)),
            Axis::Y => (0u8, 2u8, (2, 0), (0, 2)),
            Axis::Z => (1u8, 0u8, (0, 1), (1, 0)),
        };
        let mut t = TriTest {
            n: self.nrm.to_array(),
            d: self.d,
            ea: [0.0; 3],
            pa: [0.0; 3],
            eb: [0.0; 3],
            pb: [0.0; 3],
            ia,
            ib,
        };
        for k in 0..3 {
            let j = (k + 1) % 3;
            t.ea[k] = e[j][ca.0];
            t.pa[k] = p[j][ca.1];
            t.eb[k] = e[j][cb.0];
            t.pb[k] = p[j][cb.1];
        }
        t
    }

    pub fn normal(&self, b: &[f64; 3]) -> Geometry {
        match &self.vn {
            None => Geometry::flat(self.nrm),
            Some(n) => {
                let mut s = DVec3::new(
                    b[0] * n[0].x + b[1] * n[1].x + b[2] * n[2].x,
                    b[0] * n[0].y + b[1] * n[1].y + b[2] * n[2].y,
                    b[0] * n[0].z + b[1] * n[1].z + b[2] * n[2].z,
                );
                normalize(&mut s);
                Geometry {
                    n: s,
                    g: self.nrm,
                    smooth: true,
                }
            }
        }
    }

    /// The stored weights are renormalized in place first.
    pub fn uv(&self, p: DVec3, b: &mut [f64; 3]) -> Uv {
        let s = b[0] + b[1] + b[2];
        for w in b.iter_mut() {
            *w /= s;
        }
        match &self.uv {
            None => {
                let v = b[2];
                let u = if equal(v, 1.0) {
                    0.0
                } else {
                    b[1] / (b[0] + b[1])
                };
                Uv {
                    u,
                    v,
                    pu: normalized(self.e[0]),
                    pv: normalized(self.p[0] - p),
                }
            }
            Some((uv, pu, pv)) => Uv {
                u: b[0] * uv[0].x + b[1] * uv[1].x + b[2] * uv[2].x,
                v: b[0] * uv[0].y + b[1] * uv[1].y + b[2] * uv[2].y,
                pu: *pu,
                pv: *pv,
            },
        }
    }
}

/// A triangle's intersection data, stored in an aggregate's leaf order
/// (no indirection through the node and its boxed primitive).
/// [`TriTest::intersect`] computes what [`Triangle::intersect`] computes,
/// the same operations on the same values: weight `k` is
/// `ea[k]·(q_ia − pa[k]) − eb[k]·(q_ib − pb[k])`, where `q_c` is the hit
/// point's coordinate `c`.
#[derive(Clone, Copy, Debug)]
pub struct TriTest {
    n: [f64; 3],
    d: f64,
    ea: [f64; 3],
    pa: [f64; 3],
    eb: [f64; 3],
    pb: [f64; 3],
    ia: u8,
    ib: u8,
}

impl TriTest {
    /// Acceptance `tmin ≤ t ≤ tmax`; returns the barycentric weights.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, [f64; 3])> {
        let n = DVec3::from_array(self.n);
        let t = ray.plane_hit(n, self.d, tmin, tmax)?;
        let (o, d) = (ray.o.to_array(), ray.d.to_array());
        let (ia, ib) = ((self.ia as usize).min(2), (self.ib as usize).min(2));
        let qa = o[ia] + t * d[ia];
        let qb = o[ib] + t * d[ib];
        let w = |k: usize| self.ea[k] * (qa - self.pa[k]) - self.eb[k] * (qb - self.pb[k]);
        let inr = |b: f64| (0.0..=1.0).contains(&b);
        let b0 = w(0);
        if !inr(b0) {
            return None;
        }
        let b1 = w(1);
        if !inr(b1) {
            return None;
        }
        let b2 = w(2);
        if !inr(b2) {
            return None;
        }
        Some((t, [b0, b1, b2]))
    }
}

/// The fixed decision tree sorting three values to (hi, mid, lo).
fn order(a: [f64; 3]) -> (usize, usize, usize) {
    if a[2] > a[1] {
        if a[1] > a[0] {
            (2, 1, 0)
        } else if a[2] > a[0] {
            (2, 0, 1)
        } else {
            (0, 2, 1)
        }
    } else if a[2] > a[0] {
        (1, 2, 0)
    } else if a[1] > a[0] {
        (1, 0, 2)
    } else {
        (0, 1, 2)
    }
}

/// One derivative: sort by `a`, interpolate along `b` (EXACT.md §7.11).
fn derivative(p: &[DVec3; 3], a: [f64; 3], b: [f64; 3]) -> DVec3 {
    let (hi, mid, lo) = order(a);
    if (a[hi] - a[lo]).abs() < EPS {
        return DVec3::ZERO;
    }
    let s = (a[mid] - a[lo]) / (a[hi] - a[lo]);
    let base = DVec3::new(
        (1.0 - s) * p[lo].x + s * p[hi].x,
        (1.0 - s) * p[lo].y + s * p[hi].y,
        (1.0 - s) * p[lo].z + s * p[hi].z,
    );
    let d = if b[mid] < (1.0 - s) * b[lo] + s * b[hi] {
        base - p[mid]
    } else {
        p[mid] - base
    };
    normalized(d)
}

fn uv_derivatives(p: &[DVec3; 3], uv: &[DVec2; 3]) -> (DVec3, DVec3) {
    let u = [uv[0].x, uv[1].x, uv[2].x];
    let v = [uv[0].y, uv[1].y, uv[2].y];
    // Pv: sort by u, interpolate v; Pu: the roles exchanged.
    let pv = derivative(p, u, v);
    let pu = derivative(p, v, u);
    (pu, pv)
}
