//! The reference's polynomial solvers for the torus and the blob
//! (EXACT.md §7.9). "Zero" is `−1e-9 < x < 1e-9`; the constants are the
//! double results of the divisions written.

const EQN_EPS: f64 = 1e-9;

#[inline]
fn is_zero(x: f64) -> bool {
    x > -EQN_EPS && x < EQN_EPS
}

/// Roots of `c[2]·x² + c[1]·x + c[0]`, appended to `out`.
pub fn solve_quadric(c: [f64; 3], out: &mut Vec3Roots) {
    let p = c[1] / (2.0 * c[2]);
    let q = c[0] / c[2];
    let d = p * p - q;
    if is_zero(d) {
        out.push(-p);
    } else if d > 0.0 {
        let sd = d.sqrt();
        out.push(sd - p);
        out.push(-sd - p);
    }
}

/// Roots of `c[3]·x³ + … + c[0]`.
pub fn solve_cubic(c: [f64; 4], out: &mut Vec3Roots) {
    let start = out.len();
    let a = c[2] / c[3];
    let b = c[1] / c[3];
    let cc = c[0] / c[3];
    let a2 = a * a;
    let p = (1.0 / 3.0) * ((-1.0 / 3.0) * a2 + b);
    let q = (1.0 / 2.0) * ((2.0 / 27.0) * a * a2 - (1.0 / 3.0) * a * b + cc);
    let p3 = p * p * p;
    let d = q * q + p3;
    if is_zero(d) {
        if is_zero(q) {
            out.push(0.0);
        } else {
            let u = (-q).cbrt();
            out.push(2.0 * u);
            out.push(-u);
        }
    } else if d < 0.0 {
        let phi = (1.0 / 3.0) * (-q / (-p3).sqrt()).acos();
        let t = 2.0 * (-p).sqrt();
        out.push(t * phi.cos());
        out.push(-t * (phi + std::f64::consts::PI / 3.0).cos());
        out.push(-t * (phi - std::f64::consts::PI / 3.0).cos());
    } else {
        let s = d.sqrt();
        let u = (s - q).cbrt();
        let v = -(s + q).cbrt();
        out.push(u + v);
    }
    let sub = (1.0 / 3.0) * a;
    for r in out.as_mut_slice()[start..].iter_mut() {
        *r -= sub;
    }
}

/// Roots of `c[4]·x⁴ + … + c[0]`.
pub fn solve_quartic(c: [f64; 5], out: &mut Vec3Roots) {
    out.clear();
    let a = c[3] / c[4];
    let b = c[2] / c[4];
    let cc = c[1] / c[4];
    let d = c[0] / c[4];
    let a2 = a * a;
    let p = (-3.0 / 8.0) * a2 + b;
    let q = (1.0 / 8.0) * a2 * a - (1.0 / 2.0) * a * b + cc;
    let r = (-3.0 / 256.0) * a2 * a2 + (1.0 / 16.0) * a2 * b - (1.0 / 4.0) * a * cc + d;
    if is_zero(r) {
        solve_cubic([q, p, 0.0, 1.0], out);
        out.push(0.0);
    } else {
        let mut cub = Vec3Roots::default();
        solve_cubic(
            [
                (1.0 / 2.0) * r * p - (1.0 / 8.0) * q * q,
                -r,
                -(1.0 / 2.0) * p,
                1.0,
            ],
            &mut cub,
        );
        let z = cub.as_slice()[0];
        let mut u = z * z - r;
        let mut v = 2.0 * z - p;
        if is_zero(u) {
            u = 0.0;
        } else if u > 0.0 {
            u = u.sqrt();
        } else {
            return;
        }
        if is_zero(v) {
            v = 0.0;
        } else if v > 0.0 {
            v = v.sqrt();
        } else {
            return;
        }
        solve_quadric([z - u, if q < 0.0 { -v } else { v }, 1.0], out);
        solve_quadric([z + u, if q < 0.0 { v } else { -v }, 1.0], out);
    }
    let sub = (1.0 / 4.0) * a;
    for x in out.as_mut_slice().iter_mut() {
        *x -= sub;
    }
}

/// Up to four roots, without allocation.
#[derive(Clone, Copy, Debug, Default)]
pub struct Vec3Roots {
    v: [f64; 4],
    n: usize,
}

impl Vec3Roots {
    #[inline]
    pub fn push(&mut self, x: f64) {
        if self.n < 4 {
            self.v[self.n] = x;
            self.n += 1;
        }
    }
    pub fn len(&self) -> usize {
        self.n
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    pub fn clear(&mut self) {
        self.n = 0;
    }
    pub fn as_slice(&self) -> &[f64] {
        &self.v[..self.n]
    }
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.v[..self.n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartic_with_known_roots() {
        // (x−1)(x−2)(x−3)(x−4) = x⁴ − 10x³ + 35x² − 50x + 24
        let mut r = Vec3Roots::default();
        solve_quartic([24.0, -50.0, 35.0, -10.0, 1.0], &mut r);
        let mut v = r.as_slice().to_vec();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(v.len(), 4);
        for (x, e) in v.iter().zip([1.0, 2.0, 3.0, 4.0]) {
            assert!((x - e).abs() < 1e-9, "{v:?}");
        }
        // x⁴ + 1 has no real roots.
        solve_quartic([1.0, 0.0, 0.0, 0.0, 1.0], &mut r);
        assert!(r.is_empty());
    }

    #[test]
    fn cubic_three_roots() {
        // (x−1)(x+2)(x−3) = x³ − 2x² − 5x + 6
        let mut r = Vec3Roots::default();
        solve_cubic([6.0, -5.0, -2.0, 1.0], &mut r);
        let mut v = r.as_slice().to_vec();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for (x, e) in v.iter().zip([-2.0, 1.0, 3.0]) {
            assert!((x - e).abs() < 1e-9, "{v:?}");
        }
    }
}
