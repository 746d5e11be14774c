//! A binned-SAH bounding volume hierarchy over the bounded members of an
//! aggregate. It only culls: which member wins is decided by the caller
//! with the reference's tie rules, so the traversal order is free.

use glam::DVec3;

use crate::render::math::{Bounds, Ray};

/// Members per leaf at most.
const LEAF: usize = 4;
const BINS: usize = 12;

#[derive(Clone, Copy, Debug)]
pub struct BvhNode {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    /// Leaf: first member index; inner: index of the second child (the
    /// first child follows this node).
    pub index: u32,
    /// Number of members (0 for inner nodes).
    pub count: u16,
    pub axis: u8,
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    /// Member indices (into the caller's member list), in leaf order.
    pub items: Vec<u32>,
}

/// Precomputed reciprocals for box tests.
#[derive(Clone, Copy)]
pub struct RayInv {
    pub o: [f64; 3],
    pub inv: [f64; 3],
    pub neg: [bool; 3],
}

impl RayInv {
    pub fn new(r: &Ray) -> RayInv {
        let d = r.d.to_array();
        let mut inv = [0.0; 3];
        let mut neg = [false; 3];
        for i in 0..3 {
            // A huge finite value instead of ∞ keeps 0·x well defined.
            inv[i] = if d[i] == 0.0 { 1e300 } else { 1.0 / d[i] };
            neg[i] = inv[i] < 0.0;
        }
        RayInv {
            o: r.o.to_array(),
            inv,
            neg,
        }
    }

    /// The entry distance if the box may hold a hit with `t ≤ tmax`.
    #[inline]
    pub fn entry(&self, lo: &[f64; 3], hi: &[f64; 3], tmax: f64) -> Option<f64> {
        let mut tn = f64::NEG_INFINITY;
        let mut tf = f64::INFINITY;
        for i in 0..3 {
            let a = (lo[i] - self.o[i]) * self.inv[i];
            let b = (hi[i] - self.o[i]) * self.inv[i];
            let (a, b) = if self.neg[i] { (b, a) } else { (a, b) };
            tn = if a > tn { a } else { tn };
            tf = if b < tf { b } else { tf };
        }
        (tn <= tf && tf >= 0.0 && tn <= tmax).then_some(tn)
    }

    /// Whether the box may hold a hit with `t ≤ tmax`.
    #[inline]
    pub fn hits(&self, lo: &[f64; 3], hi: &[f64; 3], tmax: f64) -> bool {
        let mut tn = f64::NEG_INFINITY;
        let mut tf = f64::INFINITY;
        for i in 0..3 {
            let a = (lo[i] - self.o[i]) * self.inv[i];
            let b = (hi[i] - self.o[i]) * self.inv[i];
            let (a, b) = if self.neg[i] { (b, a) } else { (a, b) };
            if a > tn {
                tn = a;
            }
            if b < tf {
                tf = b;
            }
        }
        tn <= tf && tf >= 0.0 && tn <= tmax
    }
}

struct Item {
    b: Bounds,
    c: DVec3,
    idx: u32,
}

fn area(lo: DVec3, hi: DVec3) -> f64 {
    let d = (hi - lo).max(DVec3::ZERO);
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

impl Bvh {
    /// Builds over `boxes` (member `i` has box `boxes[i]`, all bounded).
    pub fn build(boxes: &[Bounds]) -> Bvh {
        let mut items: Vec<Item> = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| Item {
                b: *b,
                c: (b.lo + b.hi) * 0.5,
                idx: i as u32,
            })
            .collect();
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF + 1),
            items: Vec::with_capacity(boxes.len()),
        };
        if !items.is_empty() {
            let n = items.len();
            bvh.build_rec(&mut items, 0, n);
        }
        bvh
    }

    fn build_rec(&mut self, items: &mut [Item], start: usize, end: usize) -> usize {
        let slice = &mut items[start..end];
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut clo = lo;
        let mut chi = hi;
        for it in slice.iter() {
            lo = lo.min(it.b.lo);
            hi = hi.max(it.b.hi);
            clo = clo.min(it.c);
            chi = chi.max(it.c);
        }
        let me = self.nodes.len();
        self.nodes.push(BvhNode {
            lo: lo.to_array(),
            hi: hi.to_array(),
            index: 0,
            count: 0,
            axis: 0,
        });
        let n = slice.len();
        let make_leaf = |s: &mut Bvh, slice: &[Item]| {
            let first = s.items.len() as u32;
            for it in slice {
                s.items.push(it.idx);
            }
            s.nodes[me].index = first;
            s.nodes[me].count = slice.len() as u16;
        };
        if n <= LEAF {
            make_leaf(self, slice);
            return me;
        }
        let ext = chi - clo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let (cmin, cext) = (clo[axis], ext[axis]);
        let mut mid = n / 2;
        if cext > 0.0 {
            let mut bins = [(
                0usize,
                DVec3::splat(f64::INFINITY),
                DVec3::splat(f64::NEG_INFINITY),
            ); BINS];
            let bin_of = |c: f64| (((c - cmin) / cext * BINS as f64) as usize).min(BINS - 1);
            for it in slice.iter() {
                let b = &mut bins[bin_of(it.c[axis])];
                b.0 += 1;
                b.1 = b.1.min(it.b.lo);
                b.2 = b.2.max(it.b.hi);
            }
            let mut best = (f64::INFINITY, 0usize);
            for split in 1..BINS {
                let (mut nl, mut ll, mut lh) = (
                    0,
                    DVec3::splat(f64::INFINITY),
                    DVec3::splat(f64::NEG_INFINITY),
                );
                for b in &bins[..split] {
                    nl += b.0;
                    ll = ll.min(b.1);
                    lh = lh.max(b.2);
                }
                let (mut nr, mut rl, mut rh) = (
                    0,
                    DVec3::splat(f64::INFINITY),
                    DVec3::splat(f64::NEG_INFINITY),
                );
                for b in &bins[split..] {
                    nr += b.0;
                    rl = rl.min(b.1);
                    rh = rh.max(b.2);
                }
                if nl == 0 || nr == 0 {
                    continue;
                }
                let cost = nl as f64 * area(ll, lh) + nr as f64 * area(rl, rh);
                if cost < best.0 {
                    best = (cost, split);
                }
            }
            if best.0.is_finite() {
                let split = best.1;
                let mut i = 0;
                for j in 0..n {
                    if bin_of(slice[j].c[axis]) < split {
                        slice.swap(i, j);
                        i += 1;
                    }
                }
                mid = i;
            }
        }
        if mid == 0 || mid == n {
            slice.sort_by(|a, b| {
                a.c[axis]
                    .partial_cmp(&b.c[axis])
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            mid = n / 2;
        }
        self.nodes[me].axis = axis as u8;
        self.build_rec(items, start, start + mid);
        let right = self.build_rec(items, start + mid, end);
        self.nodes[me].index = right as u32;
        me
    }
}
