//! Per-thread tracing state: the random stream, the caches the reference
//! keeps in shared objects (resolved animated transforms, the shadow
//! cache), statistics.

use super::math::{Affine, Xform};
use super::rng::Drand48;
use super::stats::Stats;
use super::texture::Elem;
use super::world::World;

/// A shadow-cache slot: the last opaque occluder of a light at a depth,
/// and the matrix into its frame (EXACT.md §5.8).
#[derive(Clone, Copy, Debug)]
pub struct CacheEntry {
    pub node: u32,
    pub matrix: Option<Affine>,
}

pub struct Ctx {
    pub rng: Drand48,
    pub stats: Stats,
    /// Global time (of the current eye sample).
    pub time: f64,
    pub frame: f64,
    pub anim: Vec<AnimState>,
    /// `lights × (maxdepth + 1)` slots.
    pub cache: Vec<Option<CacheEntry>>,
    pub cache_depths: usize,
    /// Stop at the first hit (shadow rays in scenes where every hit
    /// blocks); CSG turns it off for its operands.
    pub any_hit: bool,
    /// With `any_hit`: only hits whose surface (before texturing) is
    /// opaque count; `inherited` is the innermost surface bound above the
    /// node being intersected.
    pub opaque_only: bool,
    pub inherited: Option<u32>,
    /// The BVH traversal stack, shared by nested aggregates (each uses
    /// the entries above the top it found and leaves it as it was): one
    /// allocation per context, none per ray.
    pub stack: Vec<StackEntry>,
}

/// A BVH lane waiting to be visited: its child and member count (see
/// [`super::accel::bvh::Wide`]) and its entry distance.
#[derive(Clone, Copy, Debug)]
pub struct StackEntry {
    pub child: u32,
    pub count: u32,
    pub tn: f32,
}

impl Ctx {
    pub fn new(rng: Drand48, anim: Vec<AnimState>, lights: usize, maxdepth: usize) -> Ctx {
        Ctx {
            rng,
            stats: Stats::default(),
            time: 0.0,
            frame: 0.0,
            anim,
            cache: vec![None; lights * (maxdepth + 1)],
            cache_depths: maxdepth + 1,
            any_hit: false,
            opaque_only: false,
            inherited: None,
            stack: Vec::with_capacity(64),
        }
    }
}

/// Resolved transforms of an animated node (per-thread cache slot).
#[derive(Clone, Debug)]
pub struct AnimState {
    /// Time of the last ray that reached the node.
    pub time: f64,
    pub elems: Vec<Xform>,
    pub total: Xform,
}

impl AnimState {
    pub fn resolve(&mut self, elems: &[Elem], w: &World, time: f64, frame: f64) {
        self.elems.clear();
        for e in elems {
            self.elems.push(e.resolve(&w.exprs, time, frame));
        }
        self.total = compose(&self.elems);
    }
}

/// The composition of elements in written order.
pub fn compose(elems: &[Xform]) -> Xform {
    let mut t = Xform::IDENTITY;
    for (i, e) in elems.iter().enumerate() {
        t = if i == 0 { *e } else { t.then(e) };
    }
    t
}
