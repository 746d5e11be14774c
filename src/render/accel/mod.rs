//! Intersecting the scene graph (EXACT.md §4.1, §7.14–§7.16): nodes with
//! their transform lists, lists and grids (through a BVH that only culls,
//! with the reference's test order and tie rules deciding), unbounded
//! members clipped to the aggregate's box, CSG.

pub mod bvh;

use super::ctx::{Ctx, StackEntry};
use super::math::*;
use super::shapes::{Prim, PrimState};
use super::world::*;
use bvh::{RayInv, WideRay};

/// The longest hit path (primitive … World).
pub const MAX_PATH: usize = 36;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mark {
    #[default]
    None,
    Entering,
    Exiting,
}

/// A hit: the path from the primitive (index 0) up, the CSG mark of the
/// primitive (only node 0 is ever marked), and the primitive's ray, start
/// and hit distance in its own frame.
#[derive(Clone, Debug)]
pub struct Hit {
    pub path: [u32; MAX_PATH],
    pub len: usize,
    pub mark: Mark,
    pub ray: Ray,
    pub tmin: f64,
    pub t: f64,
    pub state: PrimState,
}

impl Default for Hit {
    fn default() -> Self {
        Hit {
            path: [0; MAX_PATH],
            len: 0,
            mark: Mark::None,
            ray: Ray {
                o: glam::DVec3::ZERO,
                d: glam::DVec3::ZERO,
            },
            tmin: 0.0,
            t: 0.0,
            state: [0.0; 3],
        }
    }
}

impl Hit {
    #[inline]
    fn push(&mut self, node: u32) {
        if self.len < MAX_PATH {
            self.path[self.len] = node;
            self.len += 1;
        }
    }

    pub fn prim_node(&self) -> u32 {
        self.path[0]
    }
}

/// Statistics indices of the packed kinds (`Prim::kind_index`).
const SPHERE: usize = 0;
const TRIANGLE: usize = 8;
const POLYGON: usize = 9;

/// What [`World::test_member`] needs of the aggregate being walked.
struct MemberCx<'a> {
    a: &'a Agg,
    ray: &'a Ray,
    tmin: f64,
    tmax: f64,
    best: &'a mut Best,
    scratch: &'a mut Option<Hit>,
}

/// The running best of an aggregate: equal distances are resolved by the
/// reference's rules (EXACT.md §7.1): a `≤` hit beats a strict one; among
/// `≤` hits the one tested later wins, among strict ones the earlier.
struct Best {
    t: f64,
    key: u32,
    strict: bool,
    found: bool,
}

impl Best {
    #[inline]
    fn offer(&mut self, t: f64, key: u32, strict: bool) -> bool {
        let take = if !self.found || t < self.t {
            true
        } else if t == self.t {
            match (self.strict, strict) {
                (true, false) => true,
                (false, true) => false,
                (false, false) => key > self.key,
                (true, true) => key < self.key,
            }
        } else {
            false
        };
        if take {
            *self = Best {
                t,
                key,
                strict,
                found: true,
            };
        }
        take
    }
}

impl World {
    /// Whether a taken hit ends the search: any hit in any-hit mode; in
    /// opaque-exit mode a hit whose surface (the first bound on its partial
    /// path, else the one inherited from above) is opaque.
    #[inline]
    fn stops(&self, path: &[u32], t: f64, tmax: f64, ctx: &Ctx) -> bool {
        if t >= tmax {
            return false;
        }
        if ctx.any_hit {
            return true;
        }
        if !ctx.opaque_only {
            return false;
        }
        let s = path
            .iter()
            .find_map(|&n| self.nodes[n as usize].surface)
            .or(ctx.inherited);
        let transp = match s {
            Some(s) => self.surfaces[s as usize].transp,
            None => self.default_surface.transp,
        };
        transp < EPS
    }

    /// Traces a ray through the World with `(tmin, tmax)`: the nearest hit
    /// as the reference's acceptance rules give it, and its distance.
    pub fn trace(
        &self,
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        hit: &mut Hit,
        ctx: &mut Ctx,
    ) -> Option<f64> {
        let (t, strict) = self.intersect_node(self.root, ray, tmin, tmax, hit, ctx)?;
        (t < tmax || (t == tmax && !strict)).then_some(t)
    }

    /// Intersects one node with its transforms (EXACT.md §4.1 steps 1–4).
    /// Returns the distance in the caller's frame and whether the winning
    /// primitive's rule is strict.
    pub fn intersect_node(
        &self,
        id: u32,
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        out: &mut Hit,
        ctx: &mut Ctx,
    ) -> Option<(f64, bool)> {
        let node = &self.nodes[id as usize];
        if node.bound_test {
            if let Some(b) = &node.bounds {
                ctx.stats.bv_tests += 1;
                if !b.contains_strict(at(ray.o, tmin, ray.d)) && b.slab(ray, tmin, tmax).is_none() {
                    return None;
                }
            }
        }
        let mut r = *ray;
        let f = match &node.xf {
            NodeXf::None => 1.0,
            NodeXf::Static(x) => r.xform(&x.inv),
            NodeXf::Animated { slot, elems } => {
                let a = &mut ctx.anim[*slot as usize];
                if !equal(a.time, ctx.time) {
                    a.resolve(elems, self, ctx.time, ctx.frame);
                }
                a.time = ctx.time;
                let mut f = 1.0;
                for e in a.elems.iter().rev() {
                    f *= r.xform(&e.inv);
                }
                f
            }
        };
        let has_xf = node.has_xf();
        let (tmin2, tmax2) = if has_xf {
            (tmin * f, tmax * f)
        } else {
            (tmin, tmax)
        };
        let (t, strict) = self.intersect_kind(id, &r, tmin2, tmax2, out, ctx)?;
        out.push(id);
        Some((if has_xf { t / f } else { t }, strict))
    }

    /// A node's own intersection routine, without its transforms.
    pub fn intersect_kind(
        &self,
        id: u32,
        r: &Ray,
        tmin: f64,
        tmax: f64,
        out: &mut Hit,
        ctx: &mut Ctx,
    ) -> Option<(f64, bool)> {
        let node = &self.nodes[id as usize];
        match &node.kind {
            Kind::Prim(p) => {
                let k = p.kind_index();
                ctx.stats.prim_tests[k] += 1;
                let mut st: PrimState = [0.0; 3];
                let t = p.intersect(r, tmin, tmax, &mut st)?;
                ctx.stats.prim_hits[k] += 1;
                out.len = 0;
                out.mark = Mark::None;
                out.ray = *r;
                out.tmin = tmin;
                out.t = t;
                out.state = st;
                Some((t, p.strict()))
            }
            Kind::Agg(a) => self.intersect_agg(a, r, tmin, tmax, out, ctx),
            Kind::Csg(op, ab) => self.intersect_csg(*op, *ab, r, tmin, tmax, out, ctx),
            Kind::Instance(t) => self.intersect_node(*t, r, tmin, tmax, out, ctx),
            Kind::Empty => None,
        }
    }

    fn intersect_agg(
        &self,
        a: &Agg,
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        out: &mut Hit,
        ctx: &mut Ctx,
    ) -> Option<(f64, bool)> {
        let mut best = Best {
            t: tmax,
            key: 0,
            strict: true,
            found: false,
        };
        let mut cur = tmax;
        // Only members other than plain primitives need a scratch hit.
        let mut scratch_slot: Option<Hit> = None;
        for &(m, key) in &a.unbounded {
            let scratch = scratch_slot.get_or_insert_with(Hit::default);
            if let Some((t, s)) = self.intersect_node(m, ray, tmin, cur, scratch, ctx) {
                if best.offer(t, key, s) {
                    std::mem::swap(out, scratch);
                    cur = t;
                    if self.stops(&out.path[..out.len], t, tmax, ctx) {
                        return Some((t, s));
                    }
                }
            }
        }
        if let Some(b) = &a.bounds {
            ctx.stats.bv_tests += 1;
            if !b.contains_strict(at(ray.o, tmin, ray.d)) && b.slab(ray, tmin, cur).is_none() {
                return best.found.then_some((best.t, best.strict));
            }
            for &(m, key) in &a.leaky {
                let scratch = scratch_slot.get_or_insert_with(Hit::default);
                if let Some((t, s)) = self.intersect_node(m, ray, tmin, cur, scratch, ctx) {
                    if best.offer(t, key, s) {
                        std::mem::swap(out, scratch);
                        cur = t;
                        if self.stops(&out.path[..out.len], t, tmax, ctx) {
                            return Some((t, s));
                        }
                    }
                }
            }
            let mut cx = MemberCx {
                a,
                ray,
                tmin,
                tmax,
                best: &mut best,
                scratch: &mut scratch_slot,
            };
            match &a.bvh {
                None => {
                    let inv = RayInv::new(ray);
                    for i in 0..a.bounded.len() {
                        let bx = &a.boxes[i];
                        ctx.stats.bv_tests += 1;
                        if inv.hits(&bx.lo.to_array(), &bx.hi.to_array(), cur)
                            && self.test_member(&mut cx, i, &mut cur, out, ctx)
                        {
                            break;
                        }
                    }
                }
                Some(bvh) => {
                    // The aggregate's box was met above, so the root is
                    // entered. Of a node's hit lanes the nearest is visited
                    // next; the others are pushed farthest first with their
                    // entry distances and skipped if a hit came closer
                    // since. The stack is the context's, above `base`.
                    let wr = WideRay::new(ray, bvh.scale);
                    let base = ctx.stack.len();
                    let mut limit = WideRay::limit(cur);
                    let mut node = 0usize;
                    'nodes: loop {
                        let n = &bvh.wide[node];
                        ctx.stats.bv_tests += 4;
                        let (tv, mask) = wr.test(n, limit);
                        let ts = tv.to_array();
                        let mut lane = None;
                        if mask != 0 {
                            let first = mask.trailing_zeros() as usize;
                            let rest = mask & (mask - 1);
                            if rest == 0 {
                                lane = Some(first);
                            } else {
                                // Up to four lanes, sorted by entry
                                // distance, farthest first.
                                let mut order = [(0usize, 0.0f32); 4];
                                order[0] = (first, ts[first]);
                                let mut m = 1usize;
                                let mut bits = rest;
                                while bits != 0 {
                                    let l = bits.trailing_zeros() as usize;
                                    bits &= bits - 1;
                                    let mut j = m;
                                    while j > 0 && order[j - 1].1 < ts[l] {
                                        order[j] = order[j - 1];
                                        j -= 1;
                                    }
                                    order[j] = (l, ts[l]);
                                    m += 1;
                                }
                                for &(l, t) in &order[..m - 1] {
                                    ctx.stack.push(StackEntry {
                                        child: n.child[l],
                                        count: n.count[l] as u32,
                                        tn: t,
                                    });
                                }
                                lane = Some(order[m - 1].0);
                            }
                        }
                        let mut pick = lane.map(|l| (n.child[l], n.count[l] as u32));
                        loop {
                            let (child, count) = match pick.take() {
                                Some(c) => c,
                                None => loop {
                                    if ctx.stack.len() <= base {
                                        break 'nodes;
                                    }
                                    let Some(e) = ctx.stack.pop() else {
                                        break 'nodes;
                                    };
                                    if e.tn <= limit {
                                        break (e.child, e.count);
                                    }
                                },
                            };
                            if count == 0 {
                                node = child as usize;
                                continue 'nodes;
                            }
                            let first = child as usize;
                            for i in first..first + count as usize {
                                if self.test_member(&mut cx, i, &mut cur, out, ctx) {
                                    ctx.stack.truncate(base);
                                    return cx.best.found.then_some((cx.best.t, cx.best.strict));
                                }
                            }
                            limit = WideRay::limit(cur);
                        }
                    }
                    ctx.stack.truncate(base);
                }
            }
        }
        best.found.then_some((best.t, best.strict))
    }

    /// Tests bounded member `i` of an aggregate, and takes its hit if it
    /// wins; returns true to stop (any-hit mode). Plain triangles and
    /// polygons are tested from the aggregate's packed data; the path is
    /// written only when their hit is taken.
    #[inline(always)]
    fn test_member(
        &self,
        cx: &mut MemberCx,
        i: usize,
        cur: &mut f64,
        out: &mut Hit,
        ctx: &mut Ctx,
    ) -> bool {
        let a = cx.a;
        let (m, key) = a.bounded[i];
        let (ray, tmin) = (cx.ray, cx.tmin);
        let plain_hit = match a.fast.get(i).copied().unwrap_or(Fast::Node) {
            Fast::Triangle(j) => {
                ctx.stats.prim_tests[TRIANGLE] += 1;
                let Some((t, st)) = a.tris[j as usize].intersect(ray, tmin, *cur) else {
                    return false;
                };
                ctx.stats.prim_hits[TRIANGLE] += 1;
                Some((t, st, false))
            }
            Fast::Sphere(j) => {
                ctx.stats.prim_tests[SPHERE] += 1;
                let Some(t) = a.spheres[j as usize].intersect(ray, tmin, *cur) else {
                    return false;
                };
                ctx.stats.prim_hits[SPHERE] += 1;
                Some((t, [0.0; 3], true))
            }
            Fast::Polygon(j) => {
                ctx.stats.prim_tests[POLYGON] += 1;
                let Some((t, c)) = a.polys[j as usize].candidate(ray, tmin, *cur) else {
                    return false;
                };
                let Kind::Prim(Prim::Polygon(p)) = &self.nodes[m as usize].kind else {
                    return false;
                };
                if !p.contains(c) {
                    return false;
                }
                ctx.stats.prim_hits[POLYGON] += 1;
                Some((t, [0.0; 3], false))
            }
            Fast::Node => {
                let node = &self.nodes[m as usize];
                match &node.kind {
                    Kind::Prim(p) if node.plain => {
                        let k = p.kind_index();
                        ctx.stats.prim_tests[k] += 1;
                        let mut st: PrimState = [0.0; 3];
                        let Some(t) = p.intersect(ray, tmin, *cur, &mut st) else {
                            return false;
                        };
                        ctx.stats.prim_hits[k] += 1;
                        Some((t, st, p.strict()))
                    }
                    _ => None,
                }
            }
        };
        if let Some((t, st, strict)) = plain_hit {
            // A primitive without transforms: no scratch hit.
            if cx.best.offer(t, key, strict) {
                out.len = 0;
                out.mark = Mark::None;
                out.ray = *ray;
                out.tmin = tmin;
                out.t = t;
                out.state = st;
                out.push(m);
                *cur = t;
                return self.stops(std::slice::from_ref(&m), t, cx.tmax, ctx);
            }
            return false;
        }
        let scratch = cx.scratch.get_or_insert_with(Hit::default);
        if let Some((t, s)) = self.intersect_node(m, ray, tmin, *cur, scratch, ctx) {
            if cx.best.offer(t, key, s) {
                std::mem::swap(out, scratch);
                *cur = t;
                return self.stops(&out.path[..out.len], t, cx.tmax, ctx);
            }
        }
        false
    }

    /// Whether a hit enters its primitive (EXACT.md §7.16 "Enters").
    fn enters(&self, h: &Hit) -> bool {
        match h.mark {
            Mark::Entering => true,
            Mark::Exiting => false,
            Mark::None => match &self.nodes[h.path[0] as usize].kind {
                Kind::Prim(p) => p.entering(&h.ray, h.tmin, h.t, &h.state),
                _ => false,
            },
        }
    }

    fn mark(h: &mut Hit, entering: bool) {
        h.mark = if entering {
            Mark::Entering
        } else {
            Mark::Exiting
        };
    }

    /// CSG (EXACT.md §7.16).
    #[allow(clippy::too_many_arguments)]
    fn intersect_csg(
        &self,
        op: CsgOp,
        ab: [u32; 2],
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        out: &mut Hit,
        ctx: &mut Ctx,
    ) -> Option<(f64, bool)> {
        // CSG needs the nearest hits of its operands.
        let any = std::mem::replace(&mut ctx.any_hit, false);
        let opaque = std::mem::replace(&mut ctx.opaque_only, false);
        let r = self.csg_inner(op, ab, ray, tmin, tmax, out, ctx);
        ctx.any_hit = any;
        ctx.opaque_only = opaque;
        r
    }

    #[allow(clippy::too_many_arguments)]
    fn csg_inner(
        &self,
        op: CsgOp,
        ab: [u32; 2],
        ray: &Ray,
        tmin: f64,
        tmax: f64,
        out: &mut Hit,
        ctx: &mut Ctx,
    ) -> Option<(f64, bool)> {
        // Three hit buffers, referred to by index: no hit is moved while
        // the operands are walked.
        let mut hs = [Hit::default(), Hit::default(), Hit::default()];
        let operand = |w: &World, x: u32, t0: f64, h: &mut Hit, ctx: &mut Ctx| -> Option<f64> {
            let (t, strict) = w.intersect_node(x, ray, t0, FAR, h, ctx)?;
            (t < FAR || !strict).then_some(t)
        };
        let da = operand(self, ab[0], tmin, &mut hs[0], ctx);
        if da.is_none() && op != CsgOp::Union {
            return None;
        }
        let db = operand(self, ab[1], tmin, &mut hs[1], ctx);
        let (res, d) = match op {
            CsgOp::Union => {
                if da.is_none() && db.is_none() {
                    return None;
                }
                // (buffer, distance) of h1 and h2, h1's operand; a miss
                // counts as far.
                let (mut i1, mut d1, mut o1, mut i2, mut d2) =
                    (0usize, da.unwrap_or(FAR), 0usize, 1usize, db);
                if da.is_none() || (db.is_some() && d1 > db.unwrap_or(FAR)) {
                    std::mem::swap(&mut i1, &mut i2);
                    let t = d1;
                    d1 = d2.unwrap_or(FAR);
                    d2 = if da.is_some() { Some(t) } else { None };
                    o1 = 1;
                }
                loop {
                    if d2.is_none() || self.enters(&hs[i2]) {
                        let e = self.enters(&hs[i1]);
                        Self::mark(&mut hs[i1], e);
                        break (i1, d1);
                    }
                    let dd2 = d2.unwrap_or(FAR);
                    let free = 3 - i1 - i2;
                    match operand(self, ab[o1], dd2 + EPS, &mut hs[free], ctx) {
                        None => {
                            Self::mark(&mut hs[i2], false);
                            break (i2, dd2);
                        }
                        Some(dn) => {
                            i1 = i2;
                            d1 = dd2;
                            o1 = 1 - o1;
                            i2 = free;
                            d2 = Some(dn);
                        }
                    }
                }
            }
            CsgOp::Intersect => {
                let (Some(da), Some(db)) = (da, db) else {
                    return None;
                };
                let (mut i1, mut d1, mut o1, mut i2, mut d2) = (0usize, da, 0usize, 1usize, db);
                if d1 > d2 {
                    std::mem::swap(&mut i1, &mut i2);
                    std::mem::swap(&mut d1, &mut d2);
                    o1 = 1;
                }
                loop {
                    if !self.enters(&hs[i2]) {
                        let e = self.enters(&hs[i1]);
                        Self::mark(&mut hs[i1], e);
                        break (i1, d1);
                    }
                    let free = 3 - i1 - i2;
                    match operand(self, ab[o1], d2 + EPS, &mut hs[free], ctx) {
                        None => return None,
                        Some(dn) => {
                            i1 = i2;
                            d1 = d2;
                            o1 = 1 - o1;
                            i2 = free;
                            d2 = dn;
                        }
                    }
                }
            }
            CsgOp::Difference => {
                let mut d1 = da?;
                let (mut i1, mut i2) = (0usize, 1usize);
                let mut d2 = db;
                loop {
                    if d1 < d2.unwrap_or(FAR) {
                        if d2.is_none() || self.enters(&hs[i2]) {
                            let e = self.enters(&hs[i1]);
                            Self::mark(&mut hs[i1], e);
                            break (i1, d1);
                        }
                        let free = 3 - i1 - i2;
                        match operand(self, ab[0], d2.unwrap_or(FAR) + EPS, &mut hs[free], ctx) {
                            None => return None,
                            Some(dn) => {
                                i1 = free;
                                d1 = dn;
                            }
                        }
                    } else {
                        if !self.enters(&hs[i1]) {
                            let e = self.enters(&hs[i2]);
                            Self::mark(&mut hs[i2], !e);
                            break (i2, d2.unwrap_or(FAR));
                        }
                        let free = 3 - i1 - i2;
                        match operand(self, ab[1], d1 + EPS, &mut hs[free], ctx) {
                            None => {
                                Self::mark(&mut hs[i1], true);
                                break (i1, d1);
                            }
                            Some(dn) => {
                                i2 = free;
                                d2 = Some(dn);
                            }
                        }
                    }
                }
            }
        };
        if d < tmin || d > tmax {
            return None;
        }
        std::mem::swap(out, &mut hs[res]);
        Some((d, false))
    }
}
