//! A binned-SAH bounding volume hierarchy over the bounded members of an
//! aggregate. It only culls: which member wins is decided by the caller
//! with the reference's tie rules, so the traversal order is free.
//!
//! The binary tree is built in f64 and collapsed into a 4-wide tree of
//! single-precision boxes ([`Wide`]): one node holds its four children's
//! boxes, tested together (the lane loops vectorise). The f32 test is made
//! conservative ([`WideRay`]): boxes are rounded outwards and every slab is
//! widened by a margin far above the f32 rounding, so it accepts every box
//! the exact f64 test accepts. Culling less never changes which hit wins.

use glam::{DVec3, Vec4};

use crate::render::math::{Bounds, Ray};

/// Members per leaf at most.
pub(crate) const LEAF: usize = 4;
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
    /// The binary tree (only while building; emptied once collapsed).
    pub nodes: Vec<BvhNode>,
    /// Member indices (into the list given to [`Bvh::build`]) in leaf
    /// order: leaf ranges index this order. The caller stores its members
    /// in it (see [`Bvh::leaf_order`]), so that a leaf's members are
    /// contiguous.
    pub items: Vec<u32>,
    /// The 4-wide tree traversed by the tracer; node 0 is the root.
    pub wide: Vec<Wide>,
    /// The largest coordinate magnitude of the root box (for the f32
    /// margin).
    pub scale: f64,
    /// Entries a traversal stack needs at most (three more per level).
    pub stack: usize,
}

/// A 4-wide node: its children's boxes by plane and lane (`b[0..3]` the
/// low x, y, z planes, `b[3..6]` the high ones; one `Vec4` holds a plane of
/// the four lanes, so a node's test is a few SSE operations). A lane is a
/// leaf (`count > 0`: members `child..child + count` of the caller's list,
/// stored in leaf order), an inner node (`count == 0`: `wide[child]`) or
/// empty (`child == EMPTY`, box inverted).
#[derive(Clone, Copy, Debug)]
pub struct Wide {
    pub b: [Vec4; 6],
    pub child: [u32; 4],
    pub count: [u8; 4],
}

pub const EMPTY: u32 = u32::MAX;

impl Wide {
    const NONE: Wide = Wide {
        b: [
            Vec4::INFINITY,
            Vec4::INFINITY,
            Vec4::INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::NEG_INFINITY,
        ],
        child: [EMPTY; 4],
        count: [0; 4],
    };

    fn set(&mut self, plane: usize, lane: usize, v: f32) {
        let mut a = self.b[plane].to_array();
        a[lane] = v;
        self.b[plane] = Vec4::from_array(a);
    }
}

/// `a` where `a > b`, else `b` (a NaN `a` gives `b`): the running entry
/// distance of a slab test, where a NaN lane (∞·0) leaves its slab open.
/// SSE's `maxps` is exactly this (it returns its second operand unless the
/// first is greater); elsewhere an explicit select.
#[inline(always)]
fn greater_or(a: Vec4, b: Vec4) -> Vec4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        a.max(b)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        Vec4::select(a.cmpgt(b), a, b)
    }
}

/// `a` where `a < b`, else `b` (a NaN `a` gives `b`), as [`greater_or`].
#[inline(always)]
fn less_or(a: Vec4, b: Vec4) -> Vec4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        a.min(b)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        Vec4::select(a.cmplt(b), a, b)
    }
}

/// The next f32 towards −∞ of a finite or +∞ `f` (`f32::next_down`
/// is newer than our minimum Rust).
fn step_down(f: f32) -> f32 {
    if f == f32::INFINITY {
        f32::MAX
    } else if f == 0.0 {
        -f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() - 1)
    } else {
        f32::from_bits(f.to_bits() + 1)
    }
}

/// `x` rounded to an f32 not above it.
fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x {
        step_down(f)
    } else {
        f
    }
}

/// `x` rounded to an f32 not below it.
fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        -step_down(-f)
    } else {
        f
    }
}

/// A ray prepared for the conservative f32 box test of [`Wide`] nodes.
///
/// Why it never rejects a box the f64 test accepts: each near plane is
/// moved out by `δ = 2⁻¹⁶·(scale + max|o|)` (folded into the origins `on`
/// and `of` used for the near and far planes), while all f32 rounding
/// (origin, reciprocal, outward box rounding, the subtraction and the
/// product) stays below `2⁻²¹·(scale + max|o|)·|1/d|` in `t`; `tmax` is
/// rounded up. A NaN lane (∞·0) leaves its slab open.
#[derive(Clone, Copy)]
pub struct WideRay {
    /// Per axis: the origin moved for the near and far planes, the
    /// reciprocal, splatted over the four lanes.
    on: [Vec4; 3],
    of: [Vec4; 3],
    inv: [Vec4; 3],
    /// Per axis: the plane index (into [`Wide::b`]) of the near and far
    /// planes.
    near: [usize; 3],
    far: [usize; 3],
}

impl WideRay {
    #[inline]
    pub fn new(r: &Ray, scale: f64) -> WideRay {
        let o = r.o.to_array();
        let d = r.d.to_array();
        let omax = o.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let delta = (scale + omax) * (1.0 / 65536.0);
        let mut w = WideRay {
            on: [Vec4::ZERO; 3],
            of: [Vec4::ZERO; 3],
            inv: [Vec4::ZERO; 3],
            near: [0, 1, 2],
            far: [3, 4, 5],
        };
        for i in 0..3 {
            let neg = d[i] < 0.0;
            let s = if neg { -delta } else { delta };
            if neg {
                w.near[i] = 3 + i;
                w.far[i] = i;
            }
            w.inv[i] = Vec4::splat(if d[i] == 0.0 {
                1e30
            } else {
                (1.0 / d[i]) as f32
            });
            w.on[i] = Vec4::splat((o[i] + s) as f32);
            w.of[i] = Vec4::splat((o[i] - s) as f32);
        }
        w
    }

    /// `tmax` for [`WideRay::test`], rounded up.
    #[inline]
    pub fn limit(tmax: f64) -> f32 {
        f32_up(tmax)
    }

    /// The entry distances of the four lanes and the mask of the lanes
    /// that may hold a hit with `t ≤ tmax` (`tmax` from [`WideRay::limit`]).
    #[inline(always)]
    pub fn test(&self, n: &Wide, tmax: f32) -> (Vec4, u32) {
        let mut tn = Vec4::NEG_INFINITY;
        let mut tf = Vec4::INFINITY;
        for axis in 0..3 {
            let a = (n.b[self.near[axis]] - self.on[axis]) * self.inv[axis];
            let b = (n.b[self.far[axis]] - self.of[axis]) * self.inv[axis];
            tn = greater_or(a, tn);
            tf = less_or(b, tf);
        }
        let ok = tn.cmple(tf) & tf.cmpge(Vec4::ZERO) & tn.cmple(Vec4::splat(tmax));
        (tn, ok.bitmask())
    }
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

/// The bytes of one member while a BVH is built (for the memory
/// estimate of `rayshade info`).
pub(crate) const ITEM_BYTES: usize = std::mem::size_of::<Item>();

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
    /// `v` (indexed like the boxes given to [`Bvh::build`]) in leaf order.
    pub fn leaf_order<T: Copy>(&self, v: &[T]) -> Vec<T> {
        self.items.iter().map(|&i| v[i as usize]).collect()
    }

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
            wide: Vec::new(),
            scale: 0.0,
            stack: 1,
        };
        if !items.is_empty() {
            let n = items.len();
            bvh.build_rec(&mut items, 0, n);
            let root = bvh.nodes[0];
            bvh.scale = root
                .lo
                .iter()
                .chain(root.hi.iter())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            bvh.wide.reserve(bvh.nodes.len() / 3 + 1);
            let height = bvh.collapse(0).1;
            bvh.stack = 3 * height + 2;
            bvh.nodes = Vec::new();
        }
        bvh
    }

    /// Makes the wide node standing for binary node `bi` (and its
    /// descendants): its lanes are the binary subtrees two levels down,
    /// opening the largest inner child first. Returns its index and the
    /// height of its subtree (in wide nodes).
    fn collapse(&mut self, bi: usize) -> (u32, usize) {
        let node = self.nodes[bi];
        let mut kids: Vec<usize> = if node.count > 0 {
            vec![bi]
        } else {
            vec![bi + 1, node.index as usize]
        };
        while kids.len() < 4 {
            let open = kids
                .iter()
                .enumerate()
                .filter(|(_, &k)| self.nodes[k].count == 0)
                .max_by(|a, b| {
                    let n = |k: usize| {
                        let n = &self.nodes[k];
                        area(DVec3::from_array(n.lo), DVec3::from_array(n.hi))
                    };
                    n(*a.1)
                        .partial_cmp(&n(*b.1))
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .map(|(i, _)| i);
            let Some(i) = open else { break };
            let k = kids.swap_remove(i);
            kids.push(k + 1);
            kids.push(self.nodes[k].index as usize);
        }
        let me = self.wide.len();
        self.wide.push(Wide::NONE);
        let mut height = 1;
        for (lane, &k) in kids.iter().enumerate() {
            let n = self.nodes[k];
            let child = if n.count > 0 {
                n.index
            } else {
                let (c, h) = self.collapse(k);
                height = height.max(h + 1);
                c
            };
            let w = &mut self.wide[me];
            for axis in 0..3 {
                w.set(axis, lane, f32_down(n.lo[axis]));
                w.set(3 + axis, lane, f32_up(n.hi[axis]));
            }
            w.child[lane] = child;
            w.count[lane] = n.count as u8;
        }
        (me as u32, height)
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
