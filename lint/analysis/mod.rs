//! Analyses shared by the rules: each node's own transform, bounding boxes,
//! the scene's size and the tolerance derived from it, the primitives under
//! a node with their transforms ([`Piece`]s), planar faces ([`faces`]) and
//! closed shells made of faces, discs and tubes ([`shell`]).
//!
//! Everything here is computed once per lint run and memoized per node, so
//! a named object instanced a thousand times is analysed once; the cost is
//! linear in the size of the node arena. Transforms are evaluated at the
//! start of frame 0 (`starttime`); nodes whose transforms vary with time are
//! marked animated, and geometric rules skip what moves (their relations
//! change from frame to frame).

pub mod faces;
pub mod shell;
pub mod solid;

/// A fast, deterministic hash for the analyses' maps of integer keys
/// (welding grids, edges): the multiply-rotate of rustc's FxHasher. The
/// keys come from the scene, not from an adversary, and SipHash was a
/// fifth of the time of linting `spd/gears.ray`.
#[derive(Clone, Copy, Default)]
pub struct FastHasher(u64);

impl std::hash::Hasher for FastHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(b));
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(v as u64);
    }
    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

/// A `HashMap` with [`FastHasher`].
pub type FastMap<K, V> = std::collections::HashMap<K, V, std::hash::BuildHasherDefault<FastHasher>>;

use glam::DVec3;

use crate::parallel::{self, worth_splitting, Work};
use crate::scene::transform::{Affine, Xform};
use crate::scene::{AggregateKind, Node, NodeId, NodeKind, Scene};

/// An axis-aligned box: the one the tessellator and exporter use.
pub use crate::proc::mesh::Aabb;

/// A node's own transform list, evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Local {
    Identity,
    Fixed(Affine),
    /// Depends on time, or cannot be built (already reported).
    Animated,
}

impl Local {
    pub fn affine(&self) -> Option<Affine> {
        match self {
            Local::Identity => Some(Affine::IDENTITY),
            Local::Fixed(a) => Some(*a),
            Local::Animated => None,
        }
    }
}

/// Maximum nesting followed when computing bounds or collecting pieces
/// (the reference supports 32 levels; deeper graphs are already errors).
const MAX_DEPTH: usize = 64;

/// Every node's own transform, evaluated, and the walk of the primitives
/// under a node with their transforms: read-only, so that a rule can walk
/// on another thread while the others run (see `checker::run`).
pub struct Transforms<'a> {
    pub scene: &'a Scene,
    /// Evaluated transform lists of the nodes that have one and that the
    /// bounds of the World met (most nodes of a big scene have none: a map
    /// keeps memory to the transformed ones); others are evaluated when
    /// asked.
    local: FastMap<u32, Local>,
    /// The time transforms are evaluated at (`starttime`).
    t0: f64,
}

/// Per-run analyses of one scene.
pub struct Analysis<'a> {
    pub scene: &'a Scene,
    transforms: std::sync::Arc<Transforms<'a>>,
    /// Bounds of aggregates, instances and transformed nodes in their
    /// parent's frame (own transform applied); `None` = unbounded (planes)
    /// or unknown (height fields, animated). A plain primitive's bounds are
    /// computed again when asked: cheaper than a cache entry per node.
    bounds: Memo,
    /// Diagonal of the bounds of everything finite in the world.
    pub size: f64,
    /// Distance below which two surfaces count as coincident: relative to
    /// the scene's size, never below the reference's ε (1e-5).
    pub tol: f64,
}

impl<'a> Analysis<'a> {
    pub fn new(scene: &'a Scene) -> Analysis<'a> {
        // Everything else waits for the world's bounds: in a big scene the
        // children of a big list or grid in two halves on two threads (the
        // text scans run alongside, see `checker::run`). The walk reads
        // every node it meets anyway, so it evaluates their transforms too
        // (a pass of its own over a million nodes cost a tenth of lint's
        // time): they are the map of the transforms shared with the rules.
        let mut transforms = Transforms {
            scene,
            local: FastMap::default(),
            t0: scene.animation.starttime.value,
        };
        let mut bounds = Memo::default();
        let mut world = Aabb::EMPTY;
        for &id in &scene.world {
            if let Some(b) = transforms.bounds_split(&mut bounds, id) {
                if b.is_finite() {
                    world = world.union(&b);
                }
            }
        }
        let size = world.diagonal();
        let size = if size.is_finite() && size > 0.0 {
            size
        } else {
            1.0
        };
        transforms.local = std::mem::take(&mut bounds.local);
        Analysis {
            scene,
            transforms: std::sync::Arc::new(transforms),
            bounds,
            size,
            tol: (size * 1e-6).max(crate::scene::transform::EPSILON),
        }
    }

    /// Smallest overlap area worth reporting: about a pixel of an image
    /// of the whole scene at a thousand pixels across.
    pub fn min_area(&self) -> f64 {
        (self.size * 1e-3).powi(2).max(self.tol * self.tol)
    }

    pub fn node(&self, id: NodeId) -> &'a Node {
        self.scene.node(id)
    }

    pub fn local(&self, id: NodeId) -> Local {
        self.transforms.local(id)
    }

    /// The transforms and the walk of primitives, shareable with a thread.
    pub fn transforms(&self) -> std::sync::Arc<Transforms<'a>> {
        self.transforms.clone()
    }

    /// The node's bounds in its parent's frame.
    pub fn bounds(&mut self, id: NodeId) -> Option<Aabb> {
        self.transforms.bounds_at(&mut self.bounds, id, 0)
    }

    /// See [`Transforms::pieces`].
    pub fn pieces(&self, id: NodeId, budget: usize, stop_at_csg: bool) -> Option<Vec<Piece>> {
        self.transforms.pieces(id, budget, stop_at_csg)
    }

    /// See [`Transforms::visit`].
    pub fn visit(
        &self,
        id: NodeId,
        stop_at_csg: bool,
        f: &mut dyn FnMut(NodeId, &Affine, &[NodeId]) -> bool,
    ) -> bool {
        self.transforms.visit(id, stop_at_csg, f)
    }
}

impl<'a> Transforms<'a> {
    /// A node's own transform list, evaluated.
    pub fn local(&self, id: NodeId) -> Local {
        match self.scene.nodes.get(id.0 as usize) {
            None => Local::Animated,
            // No map lookup for the many nodes without a transform.
            Some(n) if n.transforms.is_empty() => Local::Identity,
            Some(n) => match self.local.get(&id.0) {
                Some(&l) => l,
                None => evaluate_local(self.scene, n, self.t0),
            },
        }
    }

    /// The node's bounds in its parent's frame, memoized in `memo` (see
    /// [`Analysis::bounds`]).
    fn bounds_at(&self, memo: &mut Memo, id: NodeId, depth: usize) -> Option<Aabb> {
        let scene = self.scene;
        // A plain primitive first: it is never in the map, and most nodes of
        // a big scene are plain primitives.
        if let Some(node) = scene.nodes.get(id.0 as usize) {
            if is_plain(node) {
                return analytic_bounds(&node.kind);
            }
        }
        if let Some(b) = memo.bounds.get(&id.0) {
            return *b;
        }
        let node = scene.node(id);
        let inner = if depth > MAX_DEPTH {
            None
        } else {
            match &node.kind {
                NodeKind::Aggregate(agg) => match agg.kind {
                    AggregateKind::Intersect => {
                        // Within every operand: the smallest box known.
                        let mut acc: Option<Aabb> = None;
                        for &c in &agg.children {
                            if let Some(b) = self.bounds_at(memo, c, depth + 1) {
                                acc = Some(match acc {
                                    Some(a) => a.intersection(&b),
                                    None => b,
                                });
                            }
                        }
                        acc
                    }
                    AggregateKind::Difference => agg
                        .children
                        .first()
                        .and_then(|&c| self.bounds_at(memo, c, depth + 1)),
                    _ => self.union_of(memo, &agg.children, depth + 1),
                },
                NodeKind::Instance { object } => {
                    let root = scene.object(*object).root;
                    self.bounds_at(memo, root, depth + 1)
                }
                kind => analytic_bounds(kind),
            }
        };
        self.placed(memo, id, inner)
    }

    /// The bounds of the node `id` whose own contents are bounded by
    /// `inner`: its transform applied, memoized.
    fn placed(&self, memo: &mut Memo, id: NodeId, inner: Option<Aabb>) -> Option<Aabb> {
        let local = match self.scene.nodes.get(id.0 as usize) {
            Some(n) if !n.transforms.is_empty() && !self.local.contains_key(&id.0) => *memo
                .local
                .entry(id.0)
                .or_insert_with(|| evaluate_local(self.scene, n, self.t0)),
            _ => self.local(id),
        };
        let b = match (inner, local) {
            (Some(b), Local::Identity) => Some(b),
            (Some(b), Local::Fixed(a)) => Some(b.transformed(&a)),
            _ => None,
        };
        if (id.0 as usize) < self.scene.nodes.len() {
            memo.bounds.insert(id.0, b);
        }
        b
    }

    /// The union of the bounds of a list or grid's children (`None` if one
    /// is unbounded or unknown).
    fn union_of(&self, memo: &mut Memo, children: &[NodeId], depth: usize) -> Option<Aabb> {
        let scene = self.scene;
        let mut acc = Aabb::EMPTY;
        let mut ok = true;
        for &c in children {
            // A plain primitive child here, without the call: most children
            // of a big aggregate.
            let b = match scene.nodes.get(c.0 as usize) {
                Some(n) if is_plain(n) => analytic_bounds(&n.kind),
                _ => self.bounds_at(memo, c, depth),
            };
            match b {
                Some(b) => acc = acc.union(&b),
                None => ok = false,
            }
        }
        ok.then_some(acc)
    }

    /// [`Transforms::bounds_at`] of a World entry, with the children of a
    /// list or grid big enough ([`crate::parallel::worth_splitting`]) in two halves, the second
    /// on a thread of its own (the union of boxes does not depend on the
    /// order: the lowering keeps no NaN in a scene; the second half's memo
    /// is merged).
    fn bounds_split(&self, memo: &mut Memo, id: NodeId) -> Option<Aabb> {
        let big = self
            .scene
            .nodes
            .get(id.0 as usize)
            .and_then(|n| n.kind.as_aggregate())
            .filter(|a| !a.kind.is_csg() && worth_splitting(Work::Items(a.children.len())));
        let Some(agg) = big else {
            return self.bounds_at(memo, id, 0);
        };
        if let Some(b) = memo.bounds.get(&id.0) {
            return *b;
        }
        let (first, second) = agg.children.split_at(agg.children.len() / 2);
        let (a, (b, more)) = parallel::join(
            true,
            || self.union_of(memo, first, 1),
            || {
                let mut memo = Memo::default();
                let b = self.union_of(&mut memo, second, 1);
                (b, memo)
            },
        );
        memo.bounds.extend(more.bounds);
        memo.local.extend(more.local);
        let inner = a.zip(b).map(|(a, b)| a.union(&b));
        self.placed(memo, id, inner)
    }

    /// The primitives under `id`, with their transforms into the frame `id`
    /// is placed in (its own transform included) and the path of nodes from
    /// `id` down to them. With `stop_at_csg`, CSG nodes (`id` itself
    /// included) are returned as pieces of their own instead of being
    /// entered. `None` if something animated is met or there are more than
    /// `budget` pieces.
    pub fn pieces(&self, id: NodeId, budget: usize, stop_at_csg: bool) -> Option<Vec<Piece>> {
        let mut out = Vec::new();
        let ok = self.visit(id, stop_at_csg, &mut |node, xf, path| {
            if out.len() >= budget {
                return false;
            }
            out.push(Piece {
                node,
                xf: *xf,
                path: path.to_vec().into_boxed_slice(),
            });
            true
        });
        ok.then_some(out)
    }

    /// Calls `f(primitive, transform, path)` for every primitive under `id`
    /// (see [`Analysis::pieces`]) without collecting them; `f` returns false
    /// to stop. Returns false if stopped or if something animated was met.
    pub fn visit(
        &self,
        id: NodeId,
        stop_at_csg: bool,
        f: &mut dyn FnMut(NodeId, &Affine, &[NodeId]) -> bool,
    ) -> bool {
        let mut path = Vec::new();
        self.collect(id, Affine::IDENTITY, &mut path, stop_at_csg, f)
    }

    /// Like [`Transforms::visit`] of the non-CSG aggregate `id`, but only
    /// of its children in `range` (so that the children of one huge
    /// aggregate can be walked in parts on several threads). `None` if `id`
    /// is not such an aggregate or is animated.
    pub fn visit_children(
        &self,
        id: NodeId,
        range: std::ops::Range<usize>,
        stop_at_csg: bool,
        f: &mut dyn FnMut(NodeId, &Affine, &[NodeId]) -> bool,
    ) -> Option<bool> {
        let node = self.scene.nodes.get(id.0 as usize)?;
        let agg = node.kind.as_aggregate().filter(|a| !a.kind.is_csg())?;
        let xf = match self.local(id) {
            Local::Identity => Affine::IDENTITY,
            Local::Fixed(own) => own.then(&Affine::IDENTITY),
            Local::Animated => return None,
        };
        let children = agg.children.get(range)?;
        let mut path = vec![id];
        for &c in children {
            // As `collect` does for the children of an aggregate.
            let leaf = self.scene.nodes.get(c.0 as usize).is_some_and(is_plain);
            let go = if leaf {
                path.push(c);
                let go = f(c, &xf, &path);
                path.pop();
                go
            } else {
                self.collect(c, xf, &mut path, stop_at_csg, f)
            };
            if !go {
                return Some(false);
            }
        }
        Some(true)
    }

    fn collect(
        &self,
        id: NodeId,
        outer: Affine,
        path: &mut Vec<NodeId>,
        stop_at_csg: bool,
        f: &mut dyn FnMut(NodeId, &Affine, &[NodeId]) -> bool,
    ) -> bool {
        if path.len() > MAX_DEPTH {
            return false;
        }
        let xf = match self.local(id) {
            Local::Identity => outer,
            Local::Fixed(own) => own.then(&outer),
            // Animated: the relation of its parts to the rest changes.
            Local::Animated => return false,
        };
        path.push(id);
        let node = self.scene.node(id);
        let ok = match &node.kind {
            NodeKind::Aggregate(agg) if agg.kind.is_csg() && stop_at_csg => f(id, &xf, path),
            NodeKind::Aggregate(agg) => {
                let mut ok = true;
                for &c in &agg.children {
                    // A child without transform that is a primitive is
                    // visited here: most of a big scene, and what `collect`
                    // would do with it.
                    let leaf = self.scene.nodes.get(c.0 as usize).is_some_and(is_plain);
                    let go = if leaf && path.len() <= MAX_DEPTH {
                        path.push(c);
                        let go = f(c, &xf, path);
                        path.pop();
                        go
                    } else {
                        self.collect(c, xf, path, stop_at_csg, f)
                    };
                    if !go {
                        ok = false;
                        break;
                    }
                }
                ok
            }
            NodeKind::Instance { object } => {
                let root = self.scene.object(*object).root;
                self.collect(root, xf, path, stop_at_csg, f)
            }
            _ => f(id, &xf, path),
        };
        path.pop();
        ok
    }
}

/// What the bounds of nodes memoize: the bounds of aggregates, instances
/// and transformed nodes, and the transforms evaluated on the way.
#[derive(Debug, Default, PartialEq)]
struct Memo {
    bounds: FastMap<u32, Option<Aabb>>,
    local: FastMap<u32, Local>,
}

/// A node's transform list at time `t0`.
fn evaluate_local(scene: &Scene, n: &Node, t0: f64) -> Local {
    if n.transforms.iter().any(|t| t.is_animated()) {
        return Local::Animated;
    }
    match Xform::compose(&n.transforms, &scene.exprs, t0, 0.0) {
        Ok(x) => Local::Fixed(x.fwd),
        Err(_) => Local::Animated,
    }
}

/// A primitive without transforms: its bounds and pieces need no lookup.
fn is_plain(node: &Node) -> bool {
    node.transforms.is_empty()
        && !matches!(
            node.kind,
            NodeKind::Aggregate(_) | NodeKind::Instance { .. }
        )
}

/// A primitive (or a nested CSG node) under some node, with its transform
/// into that node's parent frame.
#[derive(Clone, Debug)]
pub struct Piece {
    pub node: NodeId,
    pub xf: Affine,
    /// From the node the pieces were collected under down to this one.
    pub path: Box<[NodeId]>,
}

/// A primitive's bounds from its parameters: the one function in
/// `src/proc/bounds.rs` (height fields are `None` here: lint reads no
/// file for a box).
pub use crate::proc::bounds::analytic_bounds;

/// The factor an affine map scales lengths by, if it is a similarity
/// (rotation, mirror, uniform scale, translation); `None` otherwise.
pub fn similarity_scale(xf: &Affine) -> Option<f64> {
    let rows = [
        DVec3::from(xf.m[0]),
        DVec3::from(xf.m[1]),
        DVec3::from(xf.m[2]),
    ];
    let l = [rows[0].length(), rows[1].length(), rows[2].length()];
    let s = (l[0] + l[1] + l[2]) / 3.0;
    if s <= 0.0 || !s.is_finite() {
        return None;
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * s.max(1.0);
    let orthogonal = rows[0].dot(rows[1]).abs() <= 1e-9 * s * s
        && rows[0].dot(rows[2]).abs() <= 1e-9 * s * s
        && rows[1].dot(rows[2]).abs() <= 1e-9 * s * s;
    (close(l[0], s) && close(l[1], s) && close(l[2], s) && orthogonal).then_some(s)
}

/// True if the map turns space inside out (negative determinant).
pub fn mirrors(xf: &Affine) -> bool {
    xf.determinant() < 0.0
}

/// The kind of a node after following `object` instances.
pub fn resolve(scene: &Scene, mut id: NodeId) -> (NodeId, &NodeKind) {
    for _ in 0..=scene.objects.len() {
        match scene.node(id).kind {
            NodeKind::Instance { object } => id = scene.object(object).root,
            _ => break,
        }
    }
    (id, &scene.node(id).kind)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parallel::SPLIT_FROM;

    /// The transforms and the world's bounds in halves are those of one
    /// pass in order.
    #[test]
    fn split_analysis_matches_the_pass_in_order() {
        let n = 2 * SPLIT_FROM + 1_000;
        let mut text = String::from("grid 10 10 10\n");
        for i in 0..n {
            let x = (i % 1_000) as f64 * 0.37 - 100.0;
            let y = (i / 1_000) as f64 * 0.53;
            text.push_str(&format!("sphere 0.25 {x} {y} {}\n", i % 7));
            if i % 20_000 == 11 {
                text.push_str(&format!(
                    "box 0 0 0 1 1 1 rotate 0 0 1 {i} translate {i} 0 0\n"
                ));
            }
        }
        text.push_str("end\nsphere 2 500 0 0 scale 2 1 1\n");
        let path = std::env::temp_dir().join(format!("analysis-split-{}.ray", std::process::id()));
        std::fs::write(&path, &text).unwrap();
        let loaded = crate::load::load_scene(&path, &Default::default());
        let _ = std::fs::remove_file(&path);
        let loaded = loaded.unwrap();
        let scene = &loaded.scene;
        assert!(scene.nodes.len() >= 2 * SPLIT_FROM);
        let an = Analysis::new(scene);
        let t0 = scene.animation.starttime.value;
        let mut transformed = 0;
        for (i, node) in scene.nodes.iter().enumerate() {
            if !node.transforms.is_empty() {
                transformed += 1;
                assert_eq!(an.local(NodeId(i as u32)), evaluate_local(scene, node, t0));
            }
        }
        assert_eq!(transformed, an.transforms.local.len());
        assert!(transformed > 5);
        let mut memo = Memo::default();
        let mut world = Aabb::EMPTY;
        for &id in &scene.world {
            let b = an.transforms.bounds_at(&mut memo, id, 0).unwrap();
            world = world.union(&b);
        }
        assert_eq!(an.size, world.diagonal());
        assert_eq!(memo.bounds, an.bounds.bounds);
    }

    #[test]
    fn boxes() {
        let a = Aabb {
            min: DVec3::ZERO,
            max: DVec3::ONE,
        };
        let b = Aabb {
            min: DVec3::splat(0.5),
            max: DVec3::splat(2.0),
        };
        let c = Aabb {
            min: DVec3::new(1.0, 0.0, 0.0),
            max: DVec3::new(2.0, 1.0, 1.0),
        };
        assert!(a.overlaps_volume(&b, 1e-9));
        assert!(!a.overlaps_volume(&c, 1e-9), "touching is not overlapping");
        assert!(!a.apart(&c, 1e-9));
        assert!(a.apart(&c.grown(-0.1), 0.01));
        assert!(b.contains(&Aabb::point(DVec3::ONE), 0.0));
    }

    #[test]
    fn similarity() {
        let r = Xform::rotate(DVec3::new(1.0, 2.0, 3.0), 33.0).unwrap().fwd;
        let s = Xform::scale(DVec3::splat(2.0)).unwrap().fwd;
        assert!((similarity_scale(&r.then(&s)).unwrap() - 2.0).abs() < 1e-12);
        let n = Xform::scale(DVec3::new(1.0, 2.0, 1.0)).unwrap().fwd;
        assert_eq!(similarity_scale(&n), None);
        assert!(mirrors(
            &Xform::scale(DVec3::new(-1.0, 1.0, 1.0)).unwrap().fwd
        ));
    }
}
