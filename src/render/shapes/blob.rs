//! Blob (EXACT.md §7.10): metaballs with polynomial density, intersected
//! interval by interval with the quartic solver.

use glam::DVec3;

use super::roots::{solve_quartic, Vec3Roots};
use super::{Geometry, Uv};
use crate::render::math::*;
use crate::scene::geometry::Metaball;

#[derive(Clone, Debug)]
pub struct Ball {
    pub q: DVec3,
    pub rs: f64,
    pub c0: f64,
    pub c2: f64,
    pub c4: f64,
}

#[derive(Clone, Debug)]
pub struct Blob {
    pub threshold: f64,
    /// In reverse order of writing.
    pub balls: Vec<Ball>,
}

#[derive(Clone, Copy)]
struct Entry {
    start: bool,
    ball: usize,
    dist: f64,
    acc: [f64; 5],
}

impl Blob {
    pub fn new(threshold: f64, balls: &[Metaball]) -> Option<Blob> {
        let mut out = Vec::with_capacity(balls.len());
        for m in balls.iter().rev() {
            if m.strength < EPS || m.radius < EPS {
                return None;
            }
            let rs = m.radius * m.radius;
            let s = m.strength;
            out.push(Ball {
                q: m.center,
                rs,
                c0: s,
                c2: -(2.0 * s) / rs,
                c4: s / (rs * rs),
            });
        }
        Some(Blob {
            threshold,
            balls: out,
        })
    }

    pub fn bounds(&self) -> Bounds {
        let mut b = Bounds::EMPTY;
        for ball in &self.balls {
            let r = ball.rs.sqrt();
            let bb = Bounds {
                lo: DVec3::new(ball.q.x - r, ball.q.y - r, ball.q.z - r),
                hi: DVec3::new(ball.q.x + r, ball.q.y + r, ball.q.z + r),
            };
            b.union(&bb);
        }
        b
    }

    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<f64> {
        let mut entries: smallvec::SmallVec<[Entry; 16]> = smallvec::SmallVec::new();
        for (k, ball) in self.balls.iter().enumerate() {
            let a = ball.q - ray.o;
            let b = dot(a, ray.d);
            let t = b * b - a.x * a.x - a.y * a.y - a.z * a.z + ball.rs;
            if t > 0.0 {
                let t = t.sqrt();
                let mut lo = b - t;
                if lo < tmin {
                    lo = tmin;
                }
                let hi = b + t;
                if hi > lo {
                    entries.push(Entry {
                        start: true,
                        ball: k,
                        dist: lo,
                        acc: [0.0; 5],
                    });
                    entries.push(Entry {
                        start: false,
                        ball: k,
                        dist: hi,
                        acc: [0.0; 5],
                    });
                }
            }
        }
        if entries.is_empty() {
            return None;
        }
        // Stable, as glibc's merge sort.
        entries.sort_by(|a, b| {
            a.dist
                .partial_cmp(&b.dist)
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let count = entries.len();
        let mut i = 0;
        let mut inside = 0i32;
        while i < count {
            loop {
                let e = entries[i];
                if e.start {
                    inside += 1;
                    let ball = &self.balls[e.ball];
                    let d = ray.o - ball.q;
                    let a1 = dot(d, ray.d);
                    let a0 = dot(d, d);
                    let c4 = ball.c4;
                    let q = [
                        c4 * a0 * a0 + ball.c2 * a0 + ball.c0,
                        2.0 * a1 * (2.0 * c4 * a0 + ball.c2),
                        2.0 * c4 * (2.0 * a1 * a1 + a0) + ball.c2,
                        4.0 * c4 * a1,
                        c4,
                    ];
                    let mut j = i;
                    while j < count && (entries[j].start || entries[j].ball != e.ball) {
                        for (acc, qk) in entries[j].acc.iter_mut().zip(q.iter()) {
                            *acc += qk;
                        }
                        j += 1;
                    }
                } else {
                    inside -= 1;
                }
                if inside > 0 && i + 1 < count && e.dist != entries[i + 1].dist {
                    break;
                }
                i += 1;
                if i >= count {
                    return None;
                }
            }
            let e = entries[i];
            let mut c = e.acc;
            c[0] -= self.threshold;
            let mut roots = Vec3Roots::default();
            solve_quartic(c, &mut roots);
            let (lo, hi) = (e.dist - EPS, entries[i + 1].dist + EPS);
            let mut best = 0.0;
            let mut found = false;
            for &x in roots.as_slice() {
                if x >= lo && x <= hi && (!found || x < best) {
                    best = x;
                    found = true;
                }
            }
            if !roots.is_empty() && tmin < best && best <= tmax {
                return Some(best);
            }
            i += 1;
        }
        None
    }

    pub fn normal(&self, p: DVec3) -> Geometry {
        let mut n = DVec3::ZERO;
        for ball in &self.balls {
            let d = p - ball.q;
            let e = d.x * d.x + d.y * d.y + d.z * d.z;
            if e <= ball.rs {
                let w = -2.0 * (2.0 * ball.c4 * e + ball.c2);
                n = DVec3::new(n.x + d.x * w, n.y + d.y * w, n.z + d.z * w);
            }
        }
        normalize(&mut n);
        Geometry::flat(n)
    }

    pub fn uv(&self) -> Uv {
        Uv::flat(0.0, 0.0)
    }
}
