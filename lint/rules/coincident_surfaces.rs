//! ## What it does
//! Looks at everything the World renders outside CSG objects (named objects
//! followed into every instance, transforms applied) for two kinds of
//! coincident surfaces: identical primitives (spheres with the same centre
//! and radius, boxes with the same corners, compared where their
//! transforms put them: a copy moved or scaled onto another, or one named
//! object instanced twice in one place, is a copy), and planar faces that lie in
//! one plane, overlap, and carry different surfaces — two solids whose
//! faces are flush and face the same way, or a polygon, triangle, disc or
//! plane lying on another face. Distances are compared with a tolerance
//! relative to the scene's size. Each group of identical primitives and
//! each pair of primitives with coincident faces is one finding, with both
//! places labelled and the faces named (identical boxes are not reported
//! again for their six faces).
//!
//! ## Why is this bad?
//! Where two surfaces coincide, which one a ray hits first is decided by
//! rounding, pixel by pixel: the image shows a speckled mix of both
//! surfaces ("z-fighting"). An identical copy of a primitive doubles its
//! cost and, with different surfaces, speckles the same way. Faces that
//! touch back to back (a box standing on another) are hidden and not
//! reported, nor are coincident faces with the same surface.
//!
//! ## Example
//! ```text
//! box red   0 0 0  1 1 1
//! poly blue 0 0 1  1 0 1  1 1 1  0 1 1    /* a label on the box top */
//! ```
//! Use instead: lift the label a little off the face (`z = 1.001`).
//!
//! ## Fix safety
//! No fix: which surface should win is a choice.

use std::collections::{HashMap, HashSet};
use std::hash::Hasher;

use glam::DVec3;

use crate::diagnostic::{counted, plural};
use crate::lint::analysis::faces::{self, Face, Which};

use crate::lint::analysis::solid::axis_aligned;
use crate::lint::analysis::{similarity_scale, Analysis, Transforms};
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::a_kind;
use crate::parallel::{self, worth_splitting, Work};
use crate::scene::transform::Affine;
use crate::scene::{Binding, NodeId, NodeKind, Scene, SurfaceId};

/// Primitives followed into instances before giving up.
const BUDGET: usize = 4_000_000;
/// Faces compared.
const FACE_BUDGET: usize = 1_000_000;
/// Findings per kind per file.
const MAX_REPORTS: usize = 20;

/// What the rule found, before it is reported: computed from the scene and
/// its transforms only, so that it can run on a thread of its own while the
/// other rules run (`checker::run`).
pub(crate) struct Found {
    /// Spheres and boxes whose keys' hashes collide with another's.
    keys: Vec<Candidate>,
    /// Identical primitives: groups of indices into `keys` (distinct
    /// nodes, in source order), in source order of their first.
    groups: Vec<Vec<usize>>,
    /// The first sphere or box met: where a summary of many pairs points.
    first_keyed: Option<NodeId>,
    faces: Vec<Face>,
    owners: Vec<(NodeId, Option<SurfaceId>, bool)>,
    coincident: Vec<faces::Coincidence>,
}

/// The sizes the rule compares with (`Analysis::size`, `tol`, `min_area`).
#[derive(Clone, Copy)]
pub(crate) struct Scale {
    pub size: f64,
    pub tol: f64,
    pub min_area: f64,
}

impl Scale {
    pub(crate) fn of(an: &Analysis) -> Scale {
        Scale {
            size: an.size,
            tol: an.tol,
            min_area: an.min_area(),
        }
    }
}

pub(crate) fn world(cx: &mut Checker) {
    let found = gather(&cx.an.transforms(), Scale::of(&cx.an));
    report(cx, found);
}

/// Walks everything the World renders outside CSG and finds identical
/// primitives and coincident faces.
pub(crate) fn gather(tf: &Transforms, scale: Scale) -> Found {
    let scene = tf.scene;
    // Copies are exact or nearly so: a fine quantum relative to the scene,
    // checked again relative to the objects' own size below.
    let quantum = (scale.size * 1e-9).max(1e-12);
    // One word per sphere or box: the high bits of its key's hash above the
    // index of the key (in visiting order). The keys themselves are only
    // computed again for the few whose hashes collide (`duplicates`): a
    // million 56-byte keys cost more in memory traffic than the search.
    let mut walk = Walk::default();
    for &top in &scene.world {
        let ok = match split_point(scene, top) {
            Some(mid) => walk.visit_split(tf, top, mid, quantum),
            None => walk.visit(tf, top, quantum),
        };
        if !ok && walk.count > BUDGET {
            break;
        }
    }
    let Walk {
        hashed,
        faces_list,
        owners,
        first_keyed,
        ..
    } = walk;
    let (keys, groups) = duplicates(tf, hashed, quantum);
    let coincident = coincident_faces(scene, &faces_list, &owners, scale);
    Found {
        keys,
        groups,
        first_keyed,
        faces: faces_list,
        owners,
        coincident,
    }
}

/// Where to split the walk of a World entry: the middle of a big non-CSG
/// aggregate's children (the second half on a thread of its own: a million
/// spheres in one grid, the walk is most of lint's work).
fn split_point(scene: &Scene, top: NodeId) -> Option<usize> {
    let agg = scene.nodes.get(top.0 as usize)?.kind.as_aggregate()?;
    let big = worth_splitting(Work::Items(agg.children.len()));
    (!agg.kind.is_csg() && big).then_some(agg.children.len() / 2)
}

/// The state of `gather`'s walk.
#[derive(Default)]
struct Walk {
    /// One word per sphere or box: the high bits of its key's hash above
    /// the index of the key (in visiting order). The keys themselves are
    /// only computed again for the few whose hashes collide
    /// (`duplicates`): a million 56-byte keys cost more in memory traffic
    /// than the search.
    hashed: Hashed,
    faces_list: Vec<Face>,
    owners: Vec<(NodeId, Option<SurfaceId>, bool)>,
    /// Primitives visited.
    count: usize,
    cache: SimilarityCache,
    first_keyed: Option<NodeId>,
}

impl Walk {
    /// The closure the visit calls for each primitive.
    fn step(
        &mut self,
        scene: &Scene,
        node: NodeId,
        xf: &Affine,
        path: &[NodeId],
        quantum: f64,
    ) -> bool {
        self.count += 1;
        if self.count > BUDGET {
            return false;
        }
        let kind = &scene.node(node).kind;
        if let Some(key) = key_of(kind, xf, quantum, &mut self.cache) {
            self.first_keyed.get_or_insert(node);
            self.hashed.push(hash_key(&key));
        }
        if self.faces_list.len() < FACE_BUDGET && has_faces(kind) {
            faces::faces_of(kind, xf, self.owners.len(), &mut self.faces_list);
            self.owners
                .push((node, surface_of(scene, path), textured(scene, path)));
        }
        true
    }

    fn visit(&mut self, tf: &Transforms, top: NodeId, quantum: f64) -> bool {
        tf.visit(top, true, &mut |node, xf, path| {
            self.step(tf.scene, node, xf, path, quantum)
        })
    }

    /// Walks the aggregate `top`'s children before `mid` here and the rest
    /// on a second thread, then appends the second part as if walked in
    /// order. Where the parts could differ from one walk in order (the
    /// budgets reached), walks `top` again in one piece.
    fn visit_split(&mut self, tf: &Transforms, top: NodeId, mid: usize, quantum: f64) -> bool {
        let len = tf
            .scene
            .node(top)
            .kind
            .as_aggregate()
            .map_or(0, |a| a.children.len());
        // Room for a key per child, for the first part after the second is
        // appended.
        self.hashed.reserve(len);
        let before = (
            self.count,
            self.hashed.len,
            self.faces_list.len(),
            self.owners.len(),
            self.first_keyed,
        );
        let (first, second) = parallel::join(
            true,
            || {
                tf.visit_children(top, 0..mid, true, &mut |node, xf, path| {
                    self.step(tf.scene, node, xf, path, quantum)
                })
            },
            || {
                let mut part = Walk::default();
                part.hashed.reserve(len - mid);
                let ok = tf.visit_children(top, mid..len, true, &mut |node, xf, path| {
                    part.step(tf.scene, node, xf, path, quantum)
                });
                (ok, part)
            },
        );
        let first = first.map(|ok| (ok, before));
        // `visit_children` is `None` (for both parts, before any step) only
        // for an animated aggregate: walk it as usual.
        let (Some((first_ok, before)), (Some(second_ok), part)) = (first, second) else {
            return self.visit(tf, top, quantum);
        };
        if !first_ok {
            // The walk in order stops where the first part stopped.
            return false;
        }
        if self.count + part.count > BUDGET
            || self.faces_list.len() + part.faces_list.len() >= FACE_BUDGET
        {
            // Undo the first part and walk in one piece.
            self.count = before.0;
            self.hashed.truncate(before.1);
            self.faces_list.truncate(before.2);
            self.owners.truncate(before.3);
            self.first_keyed = before.4;
            return self.visit(tf, top, quantum);
        }
        self.count += part.count;
        self.hashed.append(&part.hashed);
        let owned = self.owners.len();
        self.faces_list
            .extend(part.faces_list.into_iter().map(|mut f| {
                f.tag += owned;
                f
            }));
        self.owners.extend(part.owners);
        if self.first_keyed.is_none() {
            self.first_keyed = part.first_keyed;
        }
        second_ok
    }
}

/// Reports what [`gather`] found: one finding per group of identical
/// primitives, and one per pair of primitives with coincident faces that
/// are not identical (their faces coincide because they do).
pub(crate) fn report(cx: &mut Checker, found: Found) {
    report_duplicates(cx, &found.keys, &found.groups, found.first_keyed);
    let mut identical: HashSet<(NodeId, NodeId)> = HashSet::new();
    for g in &found.groups {
        for (i, &x) in g.iter().enumerate() {
            for &y in &g[i + 1..] {
                identical.insert(ordered(found.keys[x].node, found.keys[y].node));
            }
        }
    }
    report_faces(
        cx,
        &found.faces,
        &found.owners,
        &found.coincident,
        &identical,
    );
}

fn ordered(a: NodeId, b: NodeId) -> (NodeId, NodeId) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// The primitives `faces::faces_of` finds planar faces on.
fn has_faces(kind: &NodeKind) -> bool {
    matches!(
        kind,
        NodeKind::Box { .. }
            | NodeKind::Poly(_)
            | NodeKind::Triangle(_)
            | NodeKind::Disc { .. }
            | NodeKind::Plane { .. }
    )
}

/// Bits of a hashed key word that hold the key's index.
const INDEX_BITS: u32 = 22;
const INDEX_MASK: u64 = (1 << INDEX_BITS) - 1;
const _: () = assert!(BUDGET as u64 <= INDEX_MASK);

/// The surface a primitive gets: the innermost binding on its path.
fn surface_of(scene: &Scene, path: &[NodeId]) -> Option<SurfaceId> {
    path.iter()
        .rev()
        .find_map(|&n| match scene.node(n).surface {
            Binding::None => None,
            Binding::Explicit(s) | Binding::Applied(s) => Some(s),
        })
}

fn textured(scene: &Scene, path: &[NodeId]) -> bool {
    path.iter().any(|&n| !scene.node(n).textures.is_empty())
}

/// The last transform tested for being a similarity: the primitives of a
/// big aggregate mostly share one (the identity).
#[derive(Default)]
struct SimilarityCache {
    /// The transform, its scale if it is a similarity, and whether it is
    /// the identity (then points need no mapping).
    last: Option<(Affine, Option<f64>, bool)>,
}

impl SimilarityCache {
    fn scale(&mut self, xf: &Affine) -> (Option<f64>, bool) {
        match self.last {
            Some((a, s, identity)) if a == *xf => (s, identity),
            _ => {
                let s = similarity_scale(xf);
                let identity = *xf == Affine::IDENTITY;
                self.last = Some((*xf, s, identity));
                (s, identity)
            }
        }
    }
}

/// `(v / quantum).round() as i64`, without the call `f64::round` is on
/// x86-64 without SSE4.1 (a fifth of this rule's time): `x - trunc(x)` is
/// exact, and `as` truncates and saturates as `round` then `as` would.
fn quantize(v: f64, quantum: f64) -> i64 {
    let x = v / quantum;
    let i = x as i64;
    let f = x - i as f64;
    if f >= 0.5 {
        i.saturating_add(1)
    } else if f <= -0.5 {
        i.saturating_sub(1)
    } else {
        i
    }
}

/// The quantized world-space key of a sphere (centre, radius) under a
/// similarity, or of a box (its corners) under an axis-aligned map.
fn key_of(
    kind: &NodeKind,
    xf: &Affine,
    quantum: f64,
    cache: &mut SimilarityCache,
) -> Option<[i64; 7]> {
    let q = |v: f64| quantize(v, quantum);
    match kind {
        NodeKind::Sphere { radius, center } => {
            let (s, identity) = cache.scale(xf);
            let s = s?;
            let (c, r) = if identity {
                (*center, radius.abs())
            } else {
                (xf.point(*center), radius.abs() * s)
            };
            Some([0, q(c.x), q(c.y), q(c.z), q(r), 0, 0])
        }
        NodeKind::Box { corner1, corner2 } if axis_aligned(xf) => {
            let (a, b) = (xf.point(*corner1), xf.point(*corner2));
            let (lo, hi) = (a.min(b), a.max(b));
            Some([1, q(lo.x), q(lo.y), q(lo.z), q(hi.x), q(hi.y), q(hi.z)])
        }
        _ => None,
    }
}

fn hash_key(k: &[i64; 7]) -> u64 {
    // The words one by one: `Hash` for an array hashes its length and then
    // its bytes in chunks, several times the instructions.
    let mut h = crate::lint::analysis::FastHasher::default();
    for &w in k {
        h.write_i64(w);
    }
    h.finish()
}

/// Bits of a word that choose its bucket in [`Hashed`].
const BUCKET_BITS: u32 = 8;
const BUCKETS: usize = 1 << BUCKET_BITS;

/// The hashed key words of a walk, spread by their top bits into 256
/// buckets as they are made: each bucket (a few thousand words for a
/// million spheres) then fits the first- or second-level cache for the
/// search of collisions ([`colliding_indices`]). Sorting a million words
/// instead (an 11-bit radix sort: five passes, four of them writing to
/// 2,048 places megabytes apart, a TLB miss each) took 2-3x the time, and
/// all of it after the walk.
#[derive(Debug, PartialEq)]
struct Hashed {
    buckets: Vec<Vec<u64>>,
    /// Words in all: the index the next one gets.
    len: usize,
}

impl Default for Hashed {
    fn default() -> Hashed {
        Hashed {
            buckets: vec![Vec::new(); BUCKETS],
            len: 0,
        }
    }
}

impl Hashed {
    fn bucket(word: u64) -> usize {
        (word >> (64 - BUCKET_BITS)) as usize
    }

    /// Adds the word of a key's hash (its high bits) with the next index.
    fn push(&mut self, hash: u64) {
        let word = (hash & !INDEX_MASK) | self.len as u64;
        self.buckets[Self::bucket(word)].push(word);
        self.len += 1;
    }

    /// Room for about `words` more words: growing 256 buckets by doubling
    /// cost a fifth of the walk's instructions in reallocations.
    fn reserve(&mut self, words: usize) {
        let each = words / BUCKETS;
        for b in &mut self.buckets {
            b.reserve(each + each / 4 + 8);
        }
    }

    /// Keeps the first `len` words (each bucket is in index order).
    fn truncate(&mut self, len: usize) {
        for b in &mut self.buckets {
            let keep = b.partition_point(|w| ((w & INDEX_MASK) as usize) < len);
            b.truncate(keep);
        }
        self.len = self.len.min(len);
    }

    /// Appends the words of a walk that continues this one: their indices
    /// follow this one's (the sum stays below the index bits: the budget).
    fn append(&mut self, later: &Hashed) {
        let shift = self.len as u64;
        for (b, l) in self.buckets.iter_mut().zip(&later.buckets) {
            b.extend(l.iter().map(|w| w + shift));
        }
        self.len += later.len;
    }
}

/// The indices (sorted) of the words whose bits above the index equal
/// another word's: the keys whose hashes collide. Each bucket goes through
/// an open-addressing table of its own; in a big walk the second half of
/// the buckets on a second thread (the walk's last step, which the other
/// rules are often done before).
fn colliding_indices(hashed: &Hashed) -> Vec<u32> {
    let (low, high) = hashed.buckets.split_at(BUCKETS / 2);
    let (mut out, more) = parallel::join(
        worth_splitting(Work::Items(hashed.len)),
        || buckets_colliding(low),
        || buckets_colliding(high),
    );
    out.extend(more);
    out.sort_unstable();
    out.dedup();
    out
}

/// The indices of the colliding words of some buckets, unsorted, with
/// repeats.
fn buckets_colliding(buckets: &[Vec<u64>]) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::new();
    let mut table: Vec<u64> = Vec::new();
    for words in buckets {
        if words.len() < 2 {
            continue;
        }
        // At most half full, so that probe runs stay short.
        let bits = (2 * words.len()).next_power_of_two().trailing_zeros();
        let mask = (1usize << bits) - 1;
        table.clear();
        table.resize(1 << bits, EMPTY_SLOT);
        for &w in words {
            let high = w >> INDEX_BITS;
            // The slot from all the hash bits (multiplied up into the top):
            // the words of one bucket share their top bits.
            let mut slot = (high.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (64 - bits)) as usize;
            loop {
                let t = table[slot];
                if t == EMPTY_SLOT {
                    table[slot] = w;
                    break;
                }
                if t >> INDEX_BITS == high {
                    // A group of three or more pushes its first word again
                    // for each: removed by the caller's `dedup`.
                    out.push((t & INDEX_MASK) as u32);
                    out.push((w & INDEX_MASK) as u32);
                    break;
                }
                slot = (slot + 1) & mask;
            }
        }
    }
    out
}

/// An empty slot of `colliding_indices`' tables: no word has all index
/// bits set (the budget is below that).
const EMPTY_SLOT: u64 = u64::MAX;
const _: () = assert!((BUDGET as u64) < INDEX_MASK);

/// A sphere or box whose key's hash collides with another's.
struct Candidate {
    key: [i64; 7],
    node: NodeId,
    /// Where the copy is written: the primitive, or for one reached
    /// through instances the innermost `object` statement (two instances
    /// of one named object in the same place are copies too).
    place: NodeId,
    surface: Option<SurfaceId>,
    /// The primitive's extent in world coordinates (its transforms
    /// applied), for [`same_size`].
    extent: (DVec3, DVec3),
}

fn duplicates(tf: &Transforms, hashed: Hashed, quantum: f64) -> (Vec<Candidate>, Vec<Vec<usize>>) {
    // Equal keys have equal hashes: compare the keys only of those whose
    // hashes collide.
    let wanted = colliding_indices(&hashed);
    drop(hashed);
    if wanted.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let keys = candidates(tf, &wanted, quantum);
    let mut run: Vec<usize> = (0..keys.len()).collect();
    // Groups of equal keys, each in source order.
    run.sort_unstable_by(|&a, &b| {
        keys[a]
            .key
            .cmp(&keys[b].key)
            .then(keys[a].node.cmp(&keys[b].node))
    });
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut a = 0;
    while a < run.len() {
        let mut b = a + 1;
        while b < run.len() && keys[run[b]].key == keys[run[a]].key {
            b += 1;
        }
        // A copy is another primitive, or another instance of the same
        // one, in the same place at its own scale.
        let first = &keys[run[a]];
        let mut group = vec![run[a]];
        for &k in &run[a + 1..b] {
            let c = &keys[k];
            let another = group
                .iter()
                .all(|&g| (keys[g].node, keys[g].place) != (c.node, c.place));
            if another && same_size(first.extent, c.extent) {
                group.push(k);
            }
        }
        if group.len() > 1 {
            groups.push(group);
        }
        a = b;
    }
    groups.sort_unstable_by_key(|g| keys[g[0]].node);
    (keys, groups)
}

fn report_duplicates(
    cx: &mut Checker,
    keys: &[Candidate],
    groups: &[Vec<usize>],
    first_keyed: Option<NodeId>,
) {
    for group in groups.iter().take(MAX_REPORTS) {
        let kind = cx.scene.node(keys[group[0]].node).kind.name();
        // Label the primitives, or the instances where one primitive is
        // copied by instancing.
        let one_node = group.iter().all(|&k| keys[k].node == keys[group[0]].node);
        let nodes: Vec<NodeId> = group
            .iter()
            .map(|&k| {
                if one_node {
                    keys[k].place
                } else {
                    keys[k].node
                }
            })
            .collect();
        let last = nodes[nodes.len() - 1];
        let how_many = match nodes.len() {
            2 => format!("two identical {}", plural(kind)),
            n => format!("{n} identical {}", plural(kind)),
        };
        let mut d = cx.diag(
            code::COINCIDENT_SURFACES,
            how_many,
            cx.scene.node(last).span,
            if one_node {
                format!("this instance of the `{kind}` is in the same place as…")
            } else {
                format!("this `{kind}` is in the same place as…")
            },
        );
        for &n in &nodes[..nodes.len() - 1] {
            let what = if one_node { "…this one" } else { "…this" };
            d = cx.label(
                d,
                cx.scene.node(n).span,
                format!("{what} `{kind}`").replace("one `", "instance of the `"),
            );
        }
        let surface = keys[group[0]].surface;
        let differ = group.iter().any(|&k| keys[k].surface != surface);
        d = d.with_help(match (differ, nodes.len()) {
            (true, 2) => "the two have different surfaces and render as a speckled mix; remove one",
            (true, _) => "they have different surfaces and render as a speckled mix; keep one",
            (false, 2) => "the copy adds nothing but cost; remove one",
            (false, _) => "the copies add nothing but cost; keep one",
        });
        cx.push(d);
    }
    let more = groups.len().saturating_sub(MAX_REPORTS);
    if let (true, Some(first)) = (more > 0, first_keyed) {
        let d = cx
            .diag(
                code::COINCIDENT_SURFACES,
                format!("{} of identical primitives", counted(more, "more group")),
                cx.keyword_span(first),
                "in this scene",
            )
            .with_help("remove the copies");
        cx.push(d);
    }
}

/// The keys, nodes and surfaces of the spheres and boxes with these
/// indices (sorted) in the order `world` visits them: a second walk, taken
/// only when some hashes collide.
fn candidates(tf: &Transforms, wanted: &[u32], quantum: f64) -> Vec<Candidate> {
    let scene = tf.scene;
    let mut out = Vec::with_capacity(wanted.len());
    let mut index = 0u32;
    let mut count = 0usize;
    let mut cache = SimilarityCache::default();
    for &top in &scene.world {
        let ok = tf.visit(top, true, &mut |node, xf, path| {
            count += 1;
            if count > BUDGET || out.len() == wanted.len() {
                return false;
            }
            let kind = &scene.node(node).kind;
            if let Some(key) = key_of(kind, xf, quantum, &mut cache) {
                if wanted[out.len()] == index {
                    let place = path
                        .iter()
                        .rev()
                        .find(|&&n| matches!(scene.node(n).kind, NodeKind::Instance { .. }))
                        .copied()
                        .unwrap_or(node);
                    out.push(Candidate {
                        key,
                        node,
                        place,
                        surface: surface_of(scene, path),
                        extent: world_extent(kind, xf, &mut cache).unwrap_or_default(),
                    });
                }
                index += 1;
            }
            true
        });
        if !ok {
            break;
        }
    }
    out
}

fn coincident_faces(
    scene: &Scene,
    list: &[Face],
    owners: &[(NodeId, Option<SurfaceId>, bool)],
    scale: Scale,
) -> Vec<faces::Coincidence> {
    if list.len() < 2 {
        return Vec::new();
    }
    let solid = |n: NodeId| matches!(scene.node(n).kind, NodeKind::Box { .. });
    faces::coincident(list, scale.tol, scale.min_area, |a, b| {
        let (oa, ob) = (&owners[a.tag], &owners[b.tag]);
        if oa.0 == ob.0 {
            return false;
        }
        let differ = oa.1 != ob.1 || oa.2 || ob.2;
        // Two solids touching back to back hide the shared face.
        differ && (!(solid(oa.0) && solid(ob.0)) || a.normal.dot(b.normal) > 0.0)
    })
}

/// The coincident faces of one pair of primitives.
struct FacePair {
    /// The primitive written first and the other.
    a: NodeId,
    b: NodeId,
    faces_a: Vec<Which>,
    faces_b: Vec<Which>,
    area: f64,
}

fn report_faces(
    cx: &mut Checker,
    list: &[Face],
    owners: &[(NodeId, Option<SurfaceId>, bool)],
    coincident: &[faces::Coincidence],
    identical: &HashSet<(NodeId, NodeId)>,
) {
    // One finding per pair of primitives, naming its faces.
    let mut pairs: Vec<FacePair> = Vec::new();
    let mut index: HashMap<(NodeId, NodeId), usize> = HashMap::new();
    for c in coincident {
        let (fa, fb) = (&list[c.a], &list[c.b]);
        let (na, nb) = (owners[fa.tag].0, owners[fb.tag].0);
        let key = ordered(na, nb);
        if identical.contains(&key) {
            continue;
        }
        let (fa, fb) = if na == key.0 { (fa, fb) } else { (fb, fa) };
        let i = *index.entry(key).or_insert_with(|| {
            pairs.push(FacePair {
                a: key.0,
                b: key.1,
                faces_a: Vec::new(),
                faces_b: Vec::new(),
                area: 0.0,
            });
            pairs.len() - 1
        });
        let p = &mut pairs[i];
        for (faces, which) in [(&mut p.faces_a, fa.which), (&mut p.faces_b, fb.which)] {
            if !faces.contains(&which) {
                faces.push(which);
            }
        }
        p.area += c.area;
    }
    for p in pairs.iter_mut().take(MAX_REPORTS) {
        // The one that lies on the other: a polygon, triangle, disc or
        // plane on a box, else the one written later.
        let single = |n: NodeId| !matches!(cx.scene.node(n).kind, NodeKind::Box { .. });
        let ((on, on_faces), (under, under_faces)) = if single(p.a) && !single(p.b) {
            ((p.a, &mut p.faces_a), (p.b, &mut p.faces_b))
        } else {
            ((p.b, &mut p.faces_b), (p.a, &mut p.faces_a))
        };
        on_faces.sort_by_key(|w| w.order());
        under_faces.sort_by_key(|w| w.order());
        let (k_on, k_under) = (
            cx.scene.node(on).kind.name(),
            cx.scene.node(under).kind.name(),
        );
        let verb = if faces::are_several(on_faces) {
            "lie"
        } else {
            "lies"
        };
        let same = on_faces == under_faces && faces::are_several(on_faces);
        let under_text = |of: &str| {
            if same {
                format!("the same faces of {of}")
            } else {
                faces::describe_of(under_faces, of)
            }
        };
        let mut d = cx.diag(
            code::COINCIDENT_SURFACES,
            format!(
                "{} {verb} on {} with another surface",
                faces::describe_of(on_faces, &a_kind(k_on)),
                under_text(&a_kind(k_under)),
            ),
            cx.scene.node(on).span,
            format!(
                "{}…",
                faces::describe_of(on_faces, &format!("this `{k_on}`"))
            ),
        );
        d = cx.label(
            d,
            cx.scene.node(under).span,
            format!(
                "…{verb} on {} over an area of {}",
                under_text(&format!("this `{k_under}`")),
                area_text(p.area)
            ),
        );
        d = d.with_help(
            "coincident faces with different surfaces render as a speckled mix (z-fighting); move \
             one a little off the other",
        );
        cx.push(d);
    }
    if pairs.len() > MAX_REPORTS {
        let first = pairs[MAX_REPORTS].b;
        let d = cx
            .diag(
                code::COINCIDENT_SURFACES,
                format!(
                    "{} of primitives with coincident faces and different surfaces",
                    counted(pairs.len() - MAX_REPORTS, "more pair")
                ),
                cx.keyword_span(first),
                "the first of them",
            )
            .with_help("move the faces apart");
        cx.push(d);
    }
}

/// An area with three significant digits.
fn area_text(a: f64) -> String {
    if !a.is_finite() {
        return "the whole face".into();
    }
    let digits = (2 - a.abs().log10().floor() as i32).max(0) as usize;
    format!("{a:.digits$}")
}

/// True if two primitives with equal quantized keys are also equal relative
/// to their own size (tiny objects in a big scene are not copies just
/// because both are small), in world coordinates: a copy moved, turned
/// or scaled into place by its transforms is a copy.
fn same_size(a: (DVec3, DVec3), b: (DVec3, DVec3)) -> bool {
    let size = (a.1 - a.0).length().max((b.1 - b.0).length());
    size > 0.0 && (a.0 - b.0).length() <= size * 1e-6 && (a.1 - b.1).length() <= size * 1e-6
}

/// The world-space extent of a sphere or axis-aligned box under `xf`, as
/// [`key_of`] sees it (`None` where it makes no key).
fn world_extent(
    kind: &NodeKind,
    xf: &Affine,
    cache: &mut SimilarityCache,
) -> Option<(DVec3, DVec3)> {
    match kind {
        NodeKind::Sphere { radius, center } => {
            let (s, _) = cache.scale(xf);
            let r = radius.abs() * s?;
            let c = xf.point(*center);
            Some((c - DVec3::splat(r), c + DVec3::splat(r)))
        }
        NodeKind::Box { corner1, corner2 } if axis_aligned(xf) => {
            let (a, b) = (xf.point(*corner1), xf.point(*corner2));
            Some((a.min(b), a.max(b)))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parallel::SPLIT_FROM;

    /// The buckets and tables find exactly the words a sort finds.
    #[test]
    fn colliding_indices_match_a_sort() {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        let mut words: Vec<u64> = Vec::new();
        let mut hashed = Hashed::default();
        for i in 0..100_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // A few hashes repeated: pairs, a group of three, the top
            // bits shared by many (one bucket), all-ones high bits.
            let high = match i {
                10 | 20_000 => 7 << INDEX_BITS,
                30 | 31 | 99_999 => !INDEX_MASK,
                _ if i % 1_000 == 5 => x & (0xff << 56),
                _ if i % 7 == 0 => (0xab << 56) | (x >> 8 & !INDEX_MASK),
                _ => x & !INDEX_MASK,
            };
            words.push(high | i);
            hashed.push(high);
        }
        let mut sorted = words.clone();
        sorted.sort_unstable();
        let mut expected: Vec<u32> = Vec::new();
        for run in sorted.chunk_by(|a, b| a >> INDEX_BITS == b >> INDEX_BITS) {
            if run.len() > 1 {
                expected.extend(run.iter().map(|w| (w & INDEX_MASK) as u32));
            }
        }
        expected.sort_unstable();
        let found = colliding_indices(&hashed);
        assert!(found.len() >= 5, "the planted collisions");
        assert_eq!(found, expected);
        // Below the split, and after a truncation.
        hashed.truncate(SPLIT_FROM - 1);
        let kept = SPLIT_FROM as u32 - 1;
        let mut below = Vec::new();
        for run in sorted
            .iter()
            .filter(|&&w| ((w & INDEX_MASK) as u32) < kept)
            .collect::<Vec<_>>()
            .chunk_by(|a, b| **a >> INDEX_BITS == **b >> INDEX_BITS)
        {
            if run.len() > 1 {
                below.extend(run.iter().map(|w| (**w & INDEX_MASK) as u32));
            }
        }
        below.sort_unstable();
        assert!(!below.is_empty());
        assert_eq!(colliding_indices(&hashed), below);
        let mut one = Hashed::default();
        one.push(5 << INDEX_BITS);
        assert_eq!(colliding_indices(&one), Vec::<u32>::new());
    }

    /// The walk in two halves gives what the walk in one piece gives: the
    /// same words (indices included), faces, owners and first keyed node.
    #[test]
    fn split_walk_matches_the_walk_in_order() {
        let n = SPLIT_FROM + 1_000;
        let mut text = String::from("surface a diffuse 1 0 0\nsurface b diffuse 0 1 0\nlist\n");
        for i in 0..n {
            // Copies within the first half, within the second, and across.
            let x = match i {
                7 | 11 => 7,
                40_000 | 50_600 | 50_900 => 40_000,
                50_700 | 50_800 => 50_700,
                _ => i,
            };
            text.push_str(&format!("sphere a 0.25 {x} 0 0\n"));
            if i % 10_000 == 3 {
                text.push_str(&format!("box b {i} 5 0 {} 6 1\n", i + 1));
                text.push_str(&format!("poly a {i} 5 1 {} 5 1 {} 6 1\n", i + 1, i + 1));
            }
        }
        text.push_str("  translate 1 2 3 scale 2 2 2\nend\n");
        let path = std::env::temp_dir().join(format!("rs201-split-{}.ray", std::process::id()));
        std::fs::write(&path, &text).unwrap();
        let loaded = crate::load::load_scene(&path, &Default::default());
        let _ = std::fs::remove_file(&path);
        let loaded = loaded.unwrap();
        let scene = &loaded.scene;
        let an = Analysis::new(scene);
        let tf = an.transforms();
        let quantum = (an.size * 1e-9).max(1e-12);
        let top = scene.world[0];
        let mid = split_point(scene, top).expect("a big list is split");
        let mut serial = Walk::default();
        assert!(serial.visit(&tf, top, quantum));
        let mut split = Walk::default();
        assert!(split.visit_split(&tf, top, mid, quantum));
        assert_eq!(split.count, serial.count);
        assert_eq!(split.hashed, serial.hashed);
        assert_eq!(split.owners, serial.owners);
        assert_eq!(split.first_keyed, serial.first_keyed);
        let tags = |w: &Walk| w.faces_list.iter().map(|f| f.tag).collect::<Vec<_>>();
        assert_eq!(tags(&split), tags(&serial));
        let found = gather(&tf, Scale::of(&an));
        let firsts: Vec<NodeId> = found.groups.iter().map(|g| found.keys[g[0]].node).collect();
        assert_eq!(firsts.len(), 3, "three groups of copies");
        assert_eq!(
            found.owners.len(),
            2 * (n / 10_000 + 1),
            "boxes and polygons"
        );
    }
}
