//! Vector helpers with the reference's exact evaluation order (EXACT.md
//! §0.2–§0.4), rays and bounding boxes.
//!
//! Everything is written out component by component so that the order of
//! every addition and multiplication is the reference's; never use
//! `mul_add` or "faster" reformulations here.

use glam::DVec3;

pub use crate::scene::transform::{Affine, Xform};

/// The reference's ε (`1e-5`).
pub const EPS: f64 = 1e-5;
/// Shadow-ray start distance, `4·ε`.
pub const SHADOW_EPS: f64 = 4.0 * EPS;
/// "No hit" distance.
pub const FAR: f64 = 1e14;
/// π as the reference's macro, rounded to double.
pub const PI: f64 = std::f64::consts::PI;
/// `2.0·π` ("TWOPI").
pub const TWO_PI: f64 = 2.0 * PI;

/// `|a − b| < ε`.
#[inline]
pub fn equal(a: f64, b: f64) -> bool {
    (a - b).abs() < EPS
}

#[inline]
pub fn dot(a: DVec3, b: DVec3) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

#[inline]
pub fn cross(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// The reference's `normalize`: returns the length, or 0 (vector left
/// unchanged) when the length is below ε.
#[inline]
pub fn normalize(v: &mut DVec3) -> f64 {
    let d = (v.x * v.x + v.y * v.y + v.z * v.z).sqrt();
    if d.abs() < EPS {
        return 0.0;
    }
    v.x /= d;
    v.y /= d;
    v.z /= d;
    d
}

/// `normalize` returning the vector.
#[inline]
pub fn normalized(mut v: DVec3) -> DVec3 {
    normalize(&mut v);
    v
}

/// `normcross(a, b)`: the normalized cross product.
#[inline]
pub fn normcross(a: DVec3, b: DVec3) -> DVec3 {
    normalized(cross(a, b))
}

/// `s·v` per component.
#[inline]
pub fn scale(s: f64, v: DVec3) -> DVec3 {
    DVec3::new(s * v.x, s * v.y, s * v.z)
}

/// `a + s·b` per component (`a.x + s·b.x`).
#[inline]
pub fn add_scaled(a: DVec3, s: f64, b: DVec3) -> DVec3 {
    DVec3::new(a.x + s * b.x, a.y + s * b.y, a.z + s * b.z)
}

/// `O + t·D`.
#[inline]
pub fn at(o: DVec3, t: f64, d: DVec3) -> DVec3 {
    add_scaled(o, t, d)
}

/// `coordsys(v) → (U, V)` (EXACT.md §0.4).
pub fn coordsys(v: DVec3) -> (DVec3, DVec3) {
    let mut u = DVec3::new(-v.y, v.x, 0.0);
    if normalize(&mut u) == 0.0 {
        u = DVec3::new(v.z, 0.0, -v.x);
        // A failure here is only a warning in the reference: U stays.
        normalize(&mut u);
    }
    let w = normcross(v, u);
    (u, w)
}

/// `bump(N, Pu, Pv, fu, fv)` (EXACT.md §0.4).
pub fn bump(n: &mut DVec3, pu: DVec3, pv: DVec3, fu: f64, fv: f64) {
    let t1 = scale(fu, cross(*n, pv));
    let t2 = scale(fv, cross(*n, pu));
    let t1 = t1 - t2;
    *n += t1;
    normalize(n);
}

/// A normal through a matrix `Q` (the reference passes the inverse of the
/// wanted map): transpose product, then normalize.
#[inline]
pub fn normal_xform(n: DVec3, q: &Affine) -> DVec3 {
    let m = &q.m;
    let mut r = DVec3::new(
        n.x * m[0][0] + n.y * m[0][1] + n.z * m[0][2],
        n.x * m[1][0] + n.y * m[1][1] + n.z * m[1][2],
        n.x * m[2][0] + n.y * m[2][1] + n.z * m[2][2],
    );
    normalize(&mut r);
    r
}

/// A ray: origin and direction (unit up to rounding, or not normalized at
/// all for reflected/refracted rays, as in the reference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: DVec3,
    pub d: DVec3,
}

impl Ray {
    /// The distance to the plane `n·p = d` with `tmin ≤ t ≤ tmax`, as the
    /// reference's triangle, polygon and disc tests take it: none when the
    /// ray runs within `EPS` of parallel to the plane.
    #[inline(always)]
    pub fn plane_hit(&self, n: DVec3, d: f64, tmin: f64, tmax: f64) -> Option<f64> {
        let k = dot(n, self.d);
        if k.abs() < EPS {
            return None;
        }
        let t = (d - dot(n, self.o)) / k;
        if t < tmin || t > tmax {
            return None;
        }
        Some(t)
    }

    /// `rayxform`: origin as a point, direction as a vector, direction
    /// normalized; returns the stretch (the direction's length before).
    #[inline]
    pub fn xform(&mut self, m: &Affine) -> f64 {
        self.o = m.point(self.o);
        self.d = m.vector(self.d);
        normalize(&mut self.d)
    }
}

/// An axis-aligned box; `lo.x > hi.x` means unbounded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Bounds {
    /// The reference's initial (empty, "unbounded") box.
    pub const EMPTY: Bounds = Bounds {
        lo: DVec3::splat(FAR),
        hi: DVec3::splat(-FAR),
    };

    pub fn is_unbounded(&self) -> bool {
        self.lo.x > self.hi.x
    }

    /// Grows by `e` on every side.
    pub fn enlarge(&mut self, e: f64) {
        self.lo -= DVec3::splat(e);
        self.hi += DVec3::splat(e);
    }

    /// The union (only called with bounded boxes).
    pub fn union(&mut self, o: &Bounds) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }

    /// Whether the point lies strictly inside on all six faces.
    #[inline]
    pub fn contains_strict(&self, p: DVec3) -> bool {
        !(p.x < self.lo.x
            || p.x > self.hi.x
            || p.y < self.lo.y
            || p.y > self.hi.y
            || p.z < self.lo.z
            || p.z > self.hi.z)
    }

    /// The box through a matrix (EXACT.md §0.5). Unbounded boxes are kept.
    pub fn xform(&self, m: &Affine) -> Bounds {
        if self.is_unbounded() {
            return *self;
        }
        let lo = self.lo.to_array();
        let hi = self.hi.to_array();
        let mut nlo = m.t;
        let mut nhi = m.t;
        for i in 0..3 {
            for j in 0..3 {
                let a = m.m[j][i] * lo[j];
                let b = m.m[j][i] * hi[j];
                if a < b {
                    nlo[i] += a;
                    nhi[i] += b;
                } else {
                    nlo[i] += b;
                    nhi[i] += a;
                }
            }
        }
        Bounds {
            lo: DVec3::from_array(nlo),
            hi: DVec3::from_array(nhi),
        }
    }

    /// The reference's slab test (EXACT.md §7.2): the distance, if the ray
    /// meets the box within `(tmin, tmax)`.
    #[inline]
    pub fn slab(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        slab_test(self, ray, tmin, tmax)
    }
}

/// One axis of [`slab_test`] for a ray not parallel to its slab: `exit`
/// and `entry` are the planes the ray leaves and enters it by (`lo` and
/// `hi` swap with the sign of `di`); narrows the interval `(a, bb)`, or
/// `None` when it is empty. The exit distance is computed first and the
/// entry only when needed, in the reference's order.
#[inline(always)]
fn clip_to_slab(exit: f64, entry: f64, oi: f64, di: f64, a: &mut f64, bb: &mut f64) -> Option<()> {
    let t = (exit - oi) / di;
    if t < *a {
        return None;
    }
    if t <= *bb {
        *bb = t;
    }
    let t = (entry - oi) / di;
    if t >= *a {
        if t > *bb {
            return None;
        }
        *a = t;
    }
    Some(())
}

/// EXACT.md §7.2, literally.
#[inline]
pub fn slab_test(b: &Bounds, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
    let mut a = tmin;
    let mut bb = tmax;
    let o = ray.o.to_array();
    let d = ray.d.to_array();
    let lo = b.lo.to_array();
    let hi = b.hi.to_array();
    for i in 0..3 {
        let (di, oi) = (d[i], o[i]);
        if di < 0.0 {
            clip_to_slab(lo[i], hi[i], oi, di, &mut a, &mut bb)?;
        } else if di > 0.0 {
            clip_to_slab(hi[i], lo[i], oi, di, &mut a, &mut bb)?;
        } else if oi < lo[i] || oi > hi[i] {
            return None;
        }
    }
    if a == tmin {
        (bb < tmax).then_some(bb)
    } else {
        (a < tmax).then_some(a)
    }
}

/// A colour (channel-wise arithmetic as in the reference).
pub type Rgb = [f64; 3];

#[inline]
pub fn cscale(s: f64, c: Rgb) -> Rgb {
    [s * c[0], s * c[1], s * c[2]]
}

#[inline]
pub fn cmul(a: Rgb, b: Rgb) -> Rgb {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

#[inline]
pub fn cadd(a: Rgb, b: Rgb) -> Rgb {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn rgb(c: crate::scene::Color) -> Rgb {
    [c.r, c.g, c.b]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalize_leaves_short_vectors() {
        let mut v = DVec3::new(1e-6, 0.0, 0.0);
        assert_eq!(normalize(&mut v), 0.0);
        assert_eq!(v.x, 1e-6);
        let mut w = DVec3::new(3.0, 4.0, 0.0);
        assert_eq!(normalize(&mut w), 5.0);
        assert_eq!(w, DVec3::new(0.6, 0.8, 0.0));
    }

    #[test]
    fn slab_inside_returns_exit() {
        let b = Bounds {
            lo: DVec3::splat(-1.0),
            hi: DVec3::splat(1.0),
        };
        let r = Ray {
            o: DVec3::ZERO,
            d: DVec3::X,
        };
        assert_eq!(b.slab(&r, EPS, FAR), Some(1.0));
        let r = Ray {
            o: DVec3::new(-5.0, 0.0, 0.0),
            d: DVec3::X,
        };
        assert_eq!(b.slab(&r, EPS, FAR), Some(4.0));
        assert_eq!(b.slab(&r, EPS, 3.0), None);
        let r = Ray {
            o: DVec3::new(-5.0, 2.0, 0.0),
            d: DVec3::X,
        };
        assert_eq!(b.slab(&r, EPS, FAR), None);
    }
}
