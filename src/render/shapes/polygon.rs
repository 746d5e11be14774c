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
    /// For polygons with many vertices: edges binned by their extent in
    /// the first projected coordinate (see [`EdgeBins`]).
    bins: Option<EdgeBins>,
}

/// Polygons with at least this many vertices get [`EdgeBins`].
const BINNED_FROM: usize = 12;

/// The polygon's edges (`i` joins vertex `i - 1`, cyclically, to `i`)
/// binned over `[amin0, amax0]`: bin `b` lists the edges whose first
/// coordinates span a range meeting it.
///
/// Why this gives the reference's answer: its winding number counts
/// quarter turns of the quadrant sequence around the point (a diagonal
/// jump decided by its formula as passing one way or the other). For a
/// closed sequence the quarter turns are four times the net number of
/// steps across one quadrant boundary; we count those across the 0|1
/// boundary (`w[0] = c[0]`, above). Only an edge with one end left of
/// `c[0]` (`w[0] < c[0]`) and the other not can make that step, and such
/// an edge spans `c[0]`, so it is listed in `c[0]`'s bin (the bin index is
/// a monotone function of the coordinate). The quadrant tests and the
/// diagonal formula are the reference's, evaluated on the same values.
#[derive(Clone, Debug)]
struct EdgeBins {
    origin: f64,
    scale: f64,
    last: usize,
    /// Bin `b`'s edges are `edges[start[b]..start[b + 1]]`.
    start: Box<[u32]>,
    edges: Box<[u32]>,
}

impl EdgeBins {
    fn new(pts: &[[f64; 2]], amin: f64, amax: f64) -> Option<EdgeBins> {
        let n = pts.len();
        let count = (n / 2).clamp(4, 1024);
        let width = amax - amin;
        if width.is_nan() || width <= 0.0 {
            return None;
        }
        let scale = count as f64 / width;
        if !scale.is_finite() {
            return None;
        }
        let mut bins = EdgeBins {
            origin: amin,
            scale,
            last: count - 1,
            start: Box::new([]),
            edges: Box::new([]),
        };
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); count];
        for i in 0..n {
            let a = pts[(i + n - 1) % n][0];
            let b = pts[i][0];
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            for list in &mut lists[bins.bin(lo)..=bins.bin(hi)] {
                list.push(i as u32);
            }
        }
        let mut start = Vec::with_capacity(count + 1);
        let mut edges = Vec::new();
        for l in &lists {
            start.push(edges.len() as u32);
            edges.extend_from_slice(l);
        }
        start.push(edges.len() as u32);
        bins.start = start.into_boxed_slice();
        bins.edges = edges.into_boxed_slice();
        Some(bins)
    }

    #[inline]
    fn bin(&self, x: f64) -> usize {
        let f = (x - self.origin) * self.scale;
        // `as` saturates (negative and NaN give 0).
        (f as usize).min(self.last)
    }
}

impl Polygon {
    pub fn new(v: &[DVec3], flip: bool) -> Option<Polygon> {
        if v.len() < 3 {
            return None;
        }
        let mut n = crate::proc::newell_normal(v);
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
        let bins = if pts.len() >= BINNED_FROM {
            EdgeBins::new(&pts, amin[0], amax[0])
        } else {
            None
        };
        Some(Polygon {
            bins,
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
        let (t, c) = self.test_data().candidate(ray, tmin, tmax)?;
        self.contains(c).then_some(t)
    }

    /// The plane part of the test, packed for an aggregate's leaf-ordered
    /// store ([`PolyTest`]).
    pub fn test_data(&self) -> PolyTest {
        PolyTest {
            n: self.n.to_array(),
            d: self.d,
            amin: self.amin,
            amax: self.amax,
            proj: self.proj,
        }
    }

    /// Whether the projected point `c` (inside the vertices' extent) is
    /// inside by the reference's winding rule.
    #[inline]
    pub fn contains(&self, c: [f64; 2]) -> bool {
        if let Some(bins) = &self.bins {
            return bins_crossings(bins, &self.pts, c) != 0;
        }
        winding_number(&self.pts, c) != 0
    }

    /// The reference's winding loop alone, for tests.
    #[cfg(test)]
    fn winding_plain(&self, c: [f64; 2]) -> bool {
        winding_number(&self.pts, c) != 0
    }

    pub fn normal(&self) -> Geometry {
        Geometry::flat(self.n)
    }

    pub fn uv(&self, p: DVec3) -> Uv {
        Uv::flat(p.x, p.y)
    }
}

/// A polygon's plane, projection and projected extent: the part of its
/// test before the winding loop ([`PolyTest::candidate`]), stored in an
/// aggregate's leaf order so that most misses never reach the polygon.
#[derive(Clone, Copy, Debug)]
pub struct PolyTest {
    n: [f64; 3],
    d: f64,
    amin: [f64; 2],
    amax: [f64; 2],
    proj: Proj,
}

impl PolyTest {
    /// The plane hit with `tmin ≤ t ≤ tmax` and its projected point, if
    /// that lies within the vertices' extent (outside it the winding
    /// number is 0: all vertices lie in two adjacent quadrants).
    #[inline(always)]
    pub fn candidate(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, [f64; 2])> {
        let n = DVec3::from_array(self.n);
        let t = ray.plane_hit(n, self.d, tmin, tmax)?;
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
        Some((t, c))
    }
}

/// The reference's winding loop over the projected vertices (EXACT.md):
/// quadrant steps, with the edge test where a step skips a quadrant.
#[inline]
fn winding_number(pts: &[[f64; 2]], c: [f64; 2]) -> i32 {
    let mut last = pts[pts.len() - 1];
    let mut lq = quadrant(&last, c);
    let mut winding = 0i32;
    for cur in pts.iter() {
        let q = quadrant(cur, c);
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
    winding
}

/// The reference's quadrant of `w` around `c`.
#[inline]
fn quadrant(w: &[f64; 2], c: [f64; 2]) -> i32 {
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
}

/// Net steps of the quadrant sequence across the 0|1 boundary, over the
/// edges of `c[0]`'s bin (see [`EdgeBins`]).
#[inline]
fn bins_crossings(bins: &EdgeBins, pts: &[[f64; 2]], c: [f64; 2]) -> i32 {
    let b = bins.bin(c[0]);
    let (s, e) = (bins.start[b] as usize, bins.start[b + 1] as usize);
    let n = pts.len();
    let mut crossings = 0i32;
    for &i in &bins.edges[s..e] {
        let i = i as usize;
        let last = pts[if i == 0 { n - 1 } else { i - 1 }];
        let cur = pts[i];
        // Only a change of side can cross.
        if (last[0] < c[0]) == (cur[0] < c[0]) {
            continue;
        }
        let (lq, q) = (quadrant(&last, c), quadrant(&cur, c));
        let step = if (lq + 1) & 3 == q {
            1
        } else if (q + 1) & 3 == lq {
            -1
        } else {
            let rt = last[0] - cur[0];
            let lf = (last[1] - cur[1]) * (c[0] - last[0]);
            if lf + last[1] * rt > rt * c[1] {
                2
            } else {
                -2
            }
        };
        // The quadrants passed: lq, lq + step/|step|, …, q. Count 0→1
        // as +1 and 1→0 as −1.
        crossings += match (lq, step) {
            (0, 1) | (0, 2) | (3, 2) => 1,
            (1, -1) | (1, -2) | (2, -2) => -1,
            _ => 0,
        };
    }
    crossings
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A star with many points and a spiral-ish outline: the binned test
    /// agrees with the reference's loop on a dense grid of points,
    /// vertices and edge midpoints included.
    #[test]
    fn binned_winding_matches_the_loop() {
        let mut v = Vec::new();
        let n = 61;
        for i in 0..n {
            let a = i as f64 / n as f64 * std::f64::consts::TAU * 3.0;
            let r = if i % 2 == 0 {
                1.0
            } else {
                0.35 + 0.01 * i as f64
            };
            v.push(DVec3::new(r * a.cos(), r * a.sin(), 0.25));
        }
        let p = Polygon::new(&v, false).expect("polygon");
        assert!(p.bins.is_some());
        let mut pts: Vec<[f64; 2]> = Vec::new();
        for i in 0..=200 {
            for j in 0..=200 {
                pts.push([-1.1 + 2.2 * i as f64 / 200.0, -1.1 + 2.2 * j as f64 / 200.0]);
            }
        }
        for w in p.pts.iter() {
            pts.push(*w);
        }
        for k in 0..p.pts.len() {
            let (a, b) = (p.pts[k], p.pts[(k + 1) % p.pts.len()]);
            pts.push([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]);
            pts.push([a[0], b[1]]);
        }
        let bins = p.bins.as_ref().expect("bins");
        let mut inside = 0;
        for c in pts {
            let plain = p.winding_plain(c);
            assert_eq!(bins_crossings(bins, &p.pts, c) != 0, plain, "at {c:?}");
            inside += plain as usize;
        }
        assert!(inside > 1000, "{inside}");
    }
}
