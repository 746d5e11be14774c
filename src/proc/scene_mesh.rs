//! The whole scene as meshes: what every export back-end writes, what
//! `rayshade lint --deep` checks and what render verification draws.
//!
//! [`build`] walks the object graph once, at one time (`starttime`, frame 0
//! by default: animated transforms are frozen there), and produces a tree
//! of [`MeshNode`]s that mirrors the rayshade hierarchy:
//!
//! * one node per aggregate (`list`, `grid`, CSG), per `object` instance
//!   (named after the object) and per sphere; the other primitives that are
//!   direct members of an aggregate (or of the World) are merged into one
//!   mesh under that aggregate, one mesh per aggregate, split by material;
//! * a named object instanced many times shares its meshes between the
//!   instances (as long as the instances resolve to the same materials);
//!   spheres share one unit sphere per tessellation and material;
//! * node transforms are kept when they are translation · rotation · scale
//!   (what glTF nodes can hold); a transform with shear is pushed down and
//!   baked into the meshes below it;
//! * CSG nodes are evaluated with the [`CsgKernel`] into one mesh; an operand
//!   the kernel rejects is reported and the operands are written as they are.
//!
//! Meshes carry per-face [`Provenance`]: the primitive node and an index
//! into [`MeshScene::materials`] (a surface plus the textured nodes that
//! modify it on the way up).

use std::collections::{BTreeMap, HashMap};

use glam::DVec3;

use super::bounds::{decompose_trs, world_bounds};
use super::mesh::{Aabb, Mesh, MeshAppender, Provenance};
use super::tessellate::{
    self, max_stretch, triangle_vertices, Context, PlaneCut, TessError, TessNote, Tolerance,
};
use crate::csg::{check_operand, BoolOp, CsgKernel, OperandReport, Rejection};
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::render::texture::bake::{normal_only, BakeTextures};
use crate::scene::transform::{Affine, Xform};
use crate::scene::{AggregateKind, NodeId, NodeKind, Scene, SurfaceId, Texture};
use crate::span::Span;

/// The fewest texels per side of a baked image.
pub const MIN_BAKE_SIZE: u32 = 16;

/// The side of the image baked for a primitive of `extent` (its largest
/// side in the world) in a scene of `scene` (the bounded geometry's): `n`
/// for one as large as the scene, proportionally fewer texels for smaller
/// ones (a power of two, at least [`MIN_BAKE_SIZE`], at most `n`), so that
/// texels are about the same size everywhere.
pub fn bake_size(n: u32, extent: f64, scene: f64) -> u32 {
    let share = if scene > 0.0 && extent.is_finite() {
        (extent / scene).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let texels = (n as f64 * share).ceil().max(1.0) as u32;
    texels.next_power_of_two().clamp(MIN_BAKE_SIZE.min(n), n)
}

/// How far an infinite plane reaches around the eye, in eye heights above
/// it (the square's edge is then 1/20 rad below the horizon).
pub const PLANE_REACH: f64 = 20.0;

/// What planes are cut to, in world coordinates: the bounded geometry
/// (`world`) and the eye, with half their size to spare around them, so
/// that seen from the camera the planes reach well past the scene.
pub fn plane_view_bounds(world: Aabb, eye: DVec3) -> Aabb {
    let mut view = world;
    view.add(eye);
    let margin = view.size() * 0.5;
    Aabb {
        min: view.min - margin,
        max: view.max + margin,
    }
}

/// The square an infinite plane (`point`, `normal` in its own frame,
/// which `inv` maps the world into) is tessellated as: the view bounds,
/// grown to [`PLANE_REACH`] eye heights around the eye, so that seen from
/// the eye the square's edge is near the horizon of rayshade's infinite
/// plane. `baking`: a texture is baked over it (the grid around the eye).
pub fn plane_cut(
    view: &Aabb,
    inv: &Affine,
    eye: DVec3,
    (point, normal): (DVec3, DVec3),
    baking: bool,
) -> PlaneCut {
    let mut bounds = view.transformed(inv);
    let eye = inv.point(eye);
    let height = (eye - point).dot(normal.normalize_or_zero()).abs();
    let reach = DVec3::splat(PLANE_REACH * height);
    if reach.is_finite() {
        bounds.add(eye - reach);
        bounds.add(eye + reach);
    }
    PlaneCut {
        bounds,
        eye: baking.then_some(eye),
    }
}

/// How to build the mesh scene.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    pub tolerance: Tolerance,
    /// The time at which animated transforms are evaluated; `None`: the
    /// scene's `starttime`.
    pub time: Option<f64>,
    /// The frame number seen by expressions using `frame`.
    pub frame: f64,
    /// Most nodes instancing may expand to.
    pub max_nodes: usize,
    /// Only evaluate CSG nodes (what `lint --deep` needs): other
    /// primitives are not tessellated.
    pub csg_only: bool,
    /// Bake the textures of textured primitives into N×N images (when
    /// every texture on the way up can be evaluated).
    pub bake_textures: Option<u32>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            tolerance: Tolerance::default(),
            time: None,
            frame: 0.0,
            max_nodes: crate::limits::MAX_EXPORT_NODES,
            csg_only: false,
            bake_textures: None,
        }
    }
}

/// A material: the surface that applies and the nodes whose textures
/// modify it, innermost first.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct MaterialRef {
    pub surface: SurfaceId,
    pub textured_by: Vec<NodeId>,
    /// The baked image ([`MeshScene::images`]) holding the textured base
    /// colour, when the textures were baked.
    pub baked: Option<u32>,
}

/// A mesh shared by one or more nodes.
#[derive(Clone, Debug)]
pub struct SharedMesh {
    pub name: String,
    pub mesh: Mesh,
    /// How many nodes use it.
    pub uses: usize,
}

/// A node of the exported tree.
#[derive(Clone, Debug)]
pub struct MeshNode {
    /// The named object's name for instances; `None` otherwise.
    pub name: Option<String>,
    /// What the node is (`list`, `union`, `sphere`, `primitives`…).
    pub label: String,
    /// Local → parent, row-vector convention; always decomposable by
    /// [`decompose_trs`].
    pub local: Affine,
    pub children: Vec<u32>,
    pub mesh: Option<u32>,
    /// The scene node it stands for.
    pub source: Option<NodeId>,
    /// A CSG node whose operands were written as they are.
    pub csg_unevaluated: bool,
    /// For a sphere's or a plane's node: the primitive its mesh stands
    /// for, so that a writer can record it for readers.
    pub analytic: Option<Analytic>,
}

/// A primitive a mesh node's mesh was tessellated from, in the
/// primitive's coordinates, and the map from those to the node's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Analytic {
    pub primitive: AnalyticKind,
    pub to_node: Affine,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnalyticKind {
    Sphere {
        radius: f64,
        center: DVec3,
    },
    /// An infinite plane (its mesh is a square cut around the scene).
    Plane {
        point: DVec3,
        normal: DVec3,
    },
}

/// What the kernel said about one CSG node (for `lint --deep`).
#[derive(Clone, Debug)]
pub struct CsgRecord {
    pub node: NodeId,
    pub op: BoolOp,
    pub span: Span,
    pub operand_nodes: [NodeId; 2],
    pub operands: [OperandReport; 2],
    /// Result volume and genus (0 when not evaluated).
    pub volume: f64,
    pub genus: i32,
    /// Pieces of the result thinner than the sliver threshold, as
    /// (estimated thickness, volume, area).
    pub slivers: Vec<(f64, f64, f64)>,
    pub evaluated: bool,
}

/// The scene as a tree of meshes.
#[derive(Clone, Debug, Default)]
pub struct MeshScene {
    pub nodes: Vec<MeshNode>,
    pub roots: Vec<u32>,
    pub meshes: Vec<SharedMesh>,
    pub materials: Vec<MaterialRef>,
    /// Bounds of the bounded geometry in world coordinates (+Z up).
    pub world_bounds: Aabb,
    /// The time the scene was frozen at.
    pub time: f64,
    pub csg: Vec<CsgRecord>,
    /// Baked texture images, indexed by [`MaterialRef::baked`].
    pub images: Vec<super::bake::BakedImage>,
    /// The textures of every node in a [`MaterialRef::textured_by`]: what
    /// the back ends name when they bake or drop them, kept here so that
    /// they need no scene node (the converter frees the object graph
    /// before writing).
    pub textures: BTreeMap<NodeId, Box<[Texture]>>,
    /// Textured nodes whose textures cannot be baked, and why (naming the
    /// texture).
    pub not_baked: BTreeMap<NodeId, String>,
}

impl MeshScene {
    /// Triangles with instances expanded.
    pub fn expanded_triangles(&self) -> usize {
        let mut total = 0;
        let mut stack: Vec<u32> = self.roots.clone();
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if let Some(m) = node.mesh {
                total += self.meshes[m as usize].mesh.triangle_count();
            }
            stack.extend(&node.children);
        }
        total
    }

    /// The textures of a node a material is textured by (none for any
    /// other node).
    pub fn textures_of(&self, id: NodeId) -> &[Texture] {
        self.textures.get(&id).map_or(&[], |t| t)
    }

    /// The names of a material's textures, as (baked, dropped): all are
    /// dropped unless `baked` says its image holds them; an image texture
    /// whose file was not found is dropped either way.
    pub fn texture_names(
        &self,
        m: &MaterialRef,
        baked: bool,
    ) -> (Vec<&'static str>, Vec<&'static str>) {
        let (mut kept, mut dropped) = (Vec::new(), Vec::new());
        for t in m.textured_by.iter().flat_map(|&tn| self.textures_of(tn)) {
            match baked && !t.image_not_found() {
                true => kept.push(t.kind.name()),
                false => dropped.push(t.kind.name()),
            }
        }
        (kept, dropped)
    }

    /// Triangles stored once per shared mesh.
    pub fn stored_triangles(&self) -> usize {
        self.meshes.iter().map(|m| m.mesh.triangle_count()).sum()
    }

    /// The object each node belongs to, for writers that name objects
    /// (OBJ's `o`, STL's `solid`): for the nodes of a named object's
    /// instance, the instance (the nearest named node above); `None` for
    /// the others.
    pub fn named_owners(&self) -> Vec<Option<u32>> {
        let mut owner: Vec<Option<u32>> = vec![None; self.nodes.len()];
        let mut stack: Vec<(u32, Option<u32>)> = self.roots.iter().map(|&r| (r, None)).collect();
        while let Some((n, inherited)) = stack.pop() {
            let node = &self.nodes[n as usize];
            let own = if node.name.is_some() {
                Some(n)
            } else {
                inherited
            };
            owner[n as usize] = own;
            for &c in &node.children {
                stack.push((c, own));
            }
        }
        owner
    }

    /// Visits every node with its local → world map (row-vector).
    pub fn walk(&self, mut visit: impl FnMut(u32, &MeshNode, &Affine)) {
        let mut stack: Vec<(u32, Affine)> = self
            .roots
            .iter()
            .rev()
            .map(|&r| (r, self.nodes[r as usize].local))
            .collect();
        while let Some((n, world)) = stack.pop() {
            let node = &self.nodes[n as usize];
            visit(n, node, &world);
            for &c in node.children.iter().rev() {
                let w = self.nodes[c as usize].local.then(&world);
                stack.push((c, w));
            }
        }
    }
}

/// Whether primitive `id`, under the textured nodes `textured_by`
/// (innermost first), gets its textures baked: some texture on the way up
/// changes its colour, every one can be baked (their files read), and the
/// renderer has the primitive. Why a node's textures cannot be is kept in
/// `not_baked`.
pub(crate) fn bakes(
    textures: &mut BakeTextures,
    scene: &Scene,
    id: NodeId,
    textured_by: &[NodeId],
    not_baked: &mut BTreeMap<NodeId, String>,
) -> bool {
    let colours = textured_by
        .iter()
        .flat_map(|&t| scene.node(t).textures.iter())
        .any(|t| !normal_only(&t.kind) && !t.image_not_found());
    if !colours {
        return false;
    }
    let mut all = true;
    for &t in textured_by {
        if let Err(why) = textures.node_textures(scene, t) {
            not_baked.entry(t).or_insert(why);
            all = false;
        }
    }
    all && textures.prepare_primitive(scene, id)
}

/// The walk's state below a node.
#[derive(Clone)]
struct Ctx {
    /// The innermost surface bound above.
    outer: Option<SurfaceId>,
    /// Nodes with textures above, innermost first.
    textures: Vec<NodeId>,
    /// For each of `textures`, the map from world coordinates to its
    /// texture space's frame (for baking).
    frames: Vec<super::bake::TextureFrame>,
    /// The true local → world map of the parent.
    world: Xform,
    /// A transform with shear waiting to be baked into meshes below.
    bake: Xform,
}

struct Builder<'a, K: CsgKernel> {
    scene: &'a Scene,
    opts: &'a BuildOptions,
    kernel: Option<&'a K>,
    time: f64,
    out: MeshScene,
    diags: &'a mut Diagnostics,
    /// Looked up once per primitive; FxHash, as in `MeshAppender`.
    materials: rustc_hash::FxHashMap<MaterialRef, u32>,
    mesh_cache: HashMap<MeshKey, u32>,
    batch_cache: HashMap<MeshKey, Vec<(u32, Affine)>>,
    reported_tess: std::collections::HashSet<NodeId>,
    too_large: bool,
    /// Each surface's first twin with the same optical values (converters
    /// write one surface per object, identical ones included).
    canonical_surface: Vec<SurfaceId>,
    /// What infinite planes are cut to (world coordinates).
    plane_bounds: Aabb,
    /// Lint's analysis of the scene, made when an operand's pieces overlap:
    /// whether that shows in rayshade's image is its question (RS102).
    analysis: Option<crate::lint::analysis::Analysis<'a>>,
    /// The renderer's textures, for baking (when baking is on).
    bake_textures: Option<BakeTextures>,
    /// The baked images of [`MeshScene::images`] by a hash of their
    /// pixels.
    baked_images: HashMap<u64, Vec<u32>>,
}

/// The optical values of a surface, bit for bit (name and span aside).
fn surface_key(s: &crate::scene::Surface) -> Vec<u64> {
    let mut k = Vec::with_capacity(24);
    for c in [s.ambient, s.diffuse, s.specular, s.body, s.translu_color] {
        k.extend([c.r, c.g, c.b].map(f64::to_bits));
    }
    for v in [
        s.specpow,
        s.reflect,
        s.transp,
        s.index,
        s.extinct,
        s.translucency,
        s.translu_exponent,
    ] {
        k.push(v.to_bits());
    }
    k.push(s.noshadow as u64);
    k
}

#[derive(Clone, PartialEq, Eq, Hash)]
struct MeshKey {
    what: u8,
    node: NodeId,
    outer: Option<SurfaceId>,
    textures: Vec<NodeId>,
    bake: [u64; 12],
    detail: u64,
}

pub(crate) fn affine_bits(a: &Affine) -> [u64; 12] {
    let mut b = [0u64; 12];
    for i in 0..3 {
        for j in 0..3 {
            b[i * 3 + j] = a.m[i][j].to_bits();
        }
        b[9 + i] = a.t[i].to_bits();
    }
    b
}

/// Builds the mesh scene. `kernel` evaluates CSG (`None`: CSG operands are
/// written as they are, with a diagnostic). Diagnostics go to `diags`.
pub fn build<K: CsgKernel>(
    scene: &Scene,
    opts: &BuildOptions,
    kernel: Option<&K>,
    diags: &mut Diagnostics,
) -> MeshScene {
    let time = opts.time.unwrap_or(scene.animation.starttime.value);
    let mut b = Builder {
        scene,
        opts,
        kernel,
        time,
        out: MeshScene {
            time,
            world_bounds: Aabb::EMPTY,
            ..MeshScene::default()
        },
        diags,
        materials: rustc_hash::FxHashMap::default(),
        mesh_cache: HashMap::new(),
        batch_cache: HashMap::new(),
        reported_tess: Default::default(),
        too_large: false,
        plane_bounds: Aabb::EMPTY,
        analysis: None,
        bake_textures: opts.bake_textures.map(|_| BakeTextures::new(scene)),
        baked_images: HashMap::new(),
        canonical_surface: {
            let mut first: HashMap<Vec<u64>, SurfaceId> = HashMap::new();
            scene
                .surfaces
                .iter()
                .enumerate()
                .map(|(i, s)| *first.entry(surface_key(s)).or_insert(SurfaceId(i as u32)))
                .collect()
        },
    };
    b.out.world_bounds = world_bounds(scene, time, opts.frame, opts.max_nodes);
    b.plane_bounds = plane_view_bounds(b.out.world_bounds, scene.camera.eye.value);
    let animated: Vec<Span> = scene
        .nodes
        .iter()
        .flat_map(|n| {
            n.transforms
                .iter()
                .filter(|t| t.is_animated())
                .map(|t| t.span)
        })
        .take(1)
        .collect();
    if let Some(&span) = animated.first() {
        b.report(
            Diagnostic::new(
                codes::ANIMATION_FROZEN,
                format!(
                    "animated transforms are exported at time {time} (frame {})",
                    opts.frame
                ),
            )
            .with_help("pass another time to export another moment"),
            span,
            None,
        );
    }
    let ctx = Ctx {
        outer: None,
        textures: Vec::new(),
        frames: Vec::new(),
        world: Xform::IDENTITY,
        bake: Xform::IDENTITY,
    };
    let world = scene.world.clone();
    let roots = b.members(None, &world, &ctx, "World primitives");
    b.out.roots = roots;
    for m in &b.out.materials {
        for &id in &m.textured_by {
            b.out
                .textures
                .entry(id)
                .or_insert_with(|| scene.node(id).textures.clone());
        }
    }
    b.out
}

impl<K: CsgKernel> Builder<'_, K> {
    fn report(&mut self, d: Diagnostic, span: Span, label: Option<String>) {
        let d = Locator::new(&self.scene.source.map).label(d, span, label);
        self.diags.push(d);
    }

    fn xform(&self, id: NodeId) -> Xform {
        self.scene.node_xform(id, self.time, self.opts.frame)
    }

    fn material(&mut self, surface: SurfaceId, textures: &[NodeId]) -> u32 {
        let surface = self
            .canonical_surface
            .get(surface.0 as usize)
            .copied()
            .unwrap_or(surface);
        self.material_index(MaterialRef {
            surface,
            textured_by: textures.to_vec(),
            baked: None,
        })
    }

    /// The index of a baked image in [`MeshScene::images`]: equal bakes
    /// (symmetric parts under one planar map) are one image.
    fn baked_image(&mut self, img: super::bake::BakedImage) -> u32 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        img.hash(&mut h);
        let same = self.baked_images.entry(h.finish()).or_default();
        if let Some(&i) = same.iter().find(|&&i| self.out.images[i as usize] == img) {
            return i;
        }
        self.out.images.push(img);
        let i = (self.out.images.len() - 1) as u32;
        same.push(i);
        i
    }

    /// The index of a material, added when new.
    fn material_index(&mut self, key: MaterialRef) -> u32 {
        if let Some(&i) = self.materials.get(&key) {
            return i;
        }
        let i = self.out.materials.len() as u32;
        self.out.materials.push(key.clone());
        self.materials.insert(key, i);
        i
    }

    /// The context below node `id` (its surface and textures added).
    fn child_ctx(&self, id: NodeId, ctx: &Ctx, own: &Xform) -> Ctx {
        let node = self.scene.node(id);
        let mut textures = ctx.textures.clone();
        let mut frames = ctx.frames.clone();
        if !node.textures.is_empty() {
            textures.insert(0, id);
            let to_frame = Xform {
                fwd: ctx.world.inv,
                inv: ctx.world.fwd,
            };
            frames.insert(0, (id, to_frame));
        }
        Ctx {
            outer: node.surface.surface().or(ctx.outer),
            textures,
            frames,
            world: own.then(&ctx.world),
            bake: Xform::IDENTITY,
        }
    }

    fn push_node(&mut self, node: MeshNode) -> u32 {
        if self.out.nodes.len() >= self.opts.max_nodes {
            self.too_large = true;
        }
        self.out.nodes.push(node);
        (self.out.nodes.len() - 1) as u32
    }

    /// The members of an aggregate (or of the World): spheres, aggregates
    /// and instances become nodes, the other primitives one merged mesh.
    /// Returns the node indices.
    fn members(
        &mut self,
        owner: Option<NodeId>,
        children: &[NodeId],
        ctx: &Ctx,
        batch_name: &str,
    ) -> Vec<u32> {
        let mut nodes = Vec::new();
        // The merged primitives of a named aggregate are made once per
        // material context and shared by all its instances.
        let key = owner.map(|id| MeshKey {
            what: 4,
            node: id,
            outer: ctx.outer,
            textures: ctx.textures.clone(),
            bake: affine_bits(&ctx.bake.fwd),
            detail: 0,
        });
        let cached = key.as_ref().and_then(|k| self.batch_cache.get(k).cloned());
        let mut batch = MeshAppender::new(Mesh::default());
        // No transform to bake here and no texture to bake: a primitive
        // without transforms of its own is appended as tessellated.
        let plain = affine_bits(&ctx.bake.fwd) == affine_bits(&Xform::IDENTITY.fwd)
            && (self.opts.bake_textures.is_none() || ctx.textures.is_empty());
        if plain && cached.is_none() {
            // Exactly sized for a mesh of triangles (doubling would leave
            // up to half of a large mesh's vertex arrays unused).
            let (mut vertices, mut triangles) = (0, 0);
            for &c in children {
                match &self.scene.node(c).kind {
                    NodeKind::Triangle(_) => (vertices, triangles) = (vertices + 3, triangles + 1),
                    // Simple polygons give no new points.
                    NodeKind::Poly(v) => {
                        (vertices, triangles) =
                            (vertices + v.len(), triangles + v.len().saturating_sub(2))
                    }
                    _ => {}
                }
            }
            batch.reserve(vertices, triangles);
        }
        let mut pieces: Vec<Mesh> = Vec::new();
        for &c in children {
            if self.too_large {
                break;
            }
            let node = self.scene.node(c);
            // Spheres and planes get nodes of their own, which say what
            // they are (`MeshNode::analytic`).
            let batchable = node.kind.is_primitive()
                && !matches!(node.kind, NodeKind::Sphere { .. } | NodeKind::Plane { .. });
            if self.opts.csg_only && node.kind.is_primitive() {
                continue;
            }
            if batchable {
                if cached.is_some() {
                    continue;
                }
                // The common case of imported meshes, a plain triangle:
                // appended as it is, without a mesh of its own (a million
                // of them made a million small meshes).
                // Plain polygons too (the quads and gear faces of imported
                // meshes).
                if plain && node.transforms.is_empty() && node.textures.is_empty() {
                    let far =
                        |b: Aabb| b.center().length() > 4096.0 * b.size().max_element().max(1e-300);
                    let surface = node
                        .surface
                        .surface()
                        .or(ctx.outer)
                        .unwrap_or(SurfaceId::DEFAULT);
                    match &node.kind {
                        NodeKind::Triangle(t) => {
                            let vertices = triangle_vertices(t);
                            if !far(Aabb::of_points(vertices.map(|v| v.0))) {
                                let material = self.material(surface, &ctx.textures);
                                batch.push_triangle(vertices, Provenance { node: c, material });
                                continue;
                            }
                        }
                        NodeKind::Poly(v) if !far(Aabb::of_points(v.iter().copied())) => {
                            let material = self.material(surface, &ctx.textures);
                            let source = Provenance { node: c, material };
                            if let Some(note) = tessellate::poly_into(v, source, &mut batch) {
                                self.tess_note(c, &note);
                            }
                            continue;
                        }
                        _ => {}
                    }
                }
                let own = self.xform(c);
                let cctx = self.child_ctx(c, ctx, &own);
                let total = own.then(&ctx.bake);
                if let Some(mut m) = self.primitive_mesh(c, &cctx, None) {
                    m.transform(&total.fwd, &total.inv);
                    // Far from the origin for its size: its own recentred
                    // node, or f32 positions would lose it.
                    let b = m.bounds();
                    if !b.is_empty()
                        && b.center().length() > 4096.0 * b.size().max_element().max(1e-300)
                    {
                        pieces.push(m);
                    } else {
                        batch.push(&m);
                    }
                }
            } else if let Some(n) = self.node(c, ctx) {
                nodes.push(n);
            }
        }
        let batch = batch.finish();
        let leaves: Vec<(u32, Affine)> = match cached {
            Some(l) => {
                for (m, _) in &l {
                    self.out.meshes[*m as usize].uses += 1;
                }
                l
            }
            None => {
                let mut l = Vec::new();
                if !batch.is_empty() {
                    l.push(self.new_mesh(batch, batch_name));
                }
                for p in pieces {
                    l.push(self.new_mesh(p, batch_name));
                }
                if let Some(k) = key {
                    self.batch_cache.insert(k, l.clone());
                }
                l
            }
        };
        for (m, local) in leaves {
            nodes.push(self.push_node(MeshNode {
                name: None,
                label: batch_name.to_string(),
                local,
                children: Vec::new(),
                mesh: Some(m),
                source: owner,
                csg_unevaluated: false,
                analytic: None,
            }));
        }
        if self.too_large && !self.diags.iter().any(|d| d.code == codes::EXPORT_TOO_LARGE) {
            let d = Diagnostic::new(
                codes::EXPORT_TOO_LARGE,
                format!(
                    "instancing expands to more than {} nodes; the rest is left out",
                    self.opts.max_nodes
                ),
            );
            self.diags.push(d);
        }
        nodes
    }

    /// Stores a mesh, recentred when it lies far from its origin; returns
    /// its index and the translation its node must carry.
    fn new_mesh(&mut self, mut mesh: Mesh, name: &str) -> (u32, Affine) {
        let b = mesh.bounds();
        let mut local = Affine::IDENTITY;
        if !b.is_empty() {
            let c = b.center();
            if c.length() > 4.0 * b.size().max_element().max(1e-12) {
                for p in &mut mesh.positions {
                    *p -= c;
                }
                local.t = c.to_array();
            }
        }
        self.out.meshes.push(SharedMesh {
            name: name.to_string(),
            mesh,
            uses: 1,
        });
        ((self.out.meshes.len() - 1) as u32, local)
    }

    /// A leaf node using a cached mesh.
    fn shared_mesh_node(
        &mut self,
        key: MeshKey,
        local: Affine,
        label: &str,
        source: NodeId,
        make: impl FnOnce(&mut Self) -> Option<Mesh>,
    ) -> Option<u32> {
        let m = match self.mesh_cache.get(&key) {
            Some(&m) => {
                self.out.meshes[m as usize].uses += 1;
                m
            }
            None => {
                let mesh = make(self)?;
                let m = self.out.meshes.len() as u32;
                self.out.meshes.push(SharedMesh {
                    name: label.to_string(),
                    mesh,
                    uses: 1,
                });
                self.mesh_cache.insert(key, m);
                m
            }
        };
        Some(self.push_node(MeshNode {
            name: None,
            label: label.to_string(),
            local,
            children: Vec::new(),
            mesh: Some(m),
            source: Some(source),
            csg_unevaluated: false,
            analytic: None,
        }))
    }

    /// A node for a scene node (not a batched primitive).
    fn node(&mut self, id: NodeId, ctx: &Ctx) -> Option<u32> {
        let scene = self.scene;
        let node = scene.node(id);
        let own = self.xform(id);
        let local = own.then(&ctx.bake);
        let cctx = self.child_ctx(id, ctx, &own);
        let bake_here = self.wants_bake(id, &cctx);
        match &node.kind {
            NodeKind::Sphere { radius, center } if !bake_here => {
                // The unit sphere placed by the node: one mesh for every
                // sphere with the same tessellation and material.
                let place = Xform::scale(DVec3::splat(*radius))
                    .unwrap_or(Xform::IDENTITY)
                    .then(&Xform::translate(*center))
                    .then(&local);
                let material =
                    self.material(cctx.outer.unwrap_or(SurfaceId::DEFAULT), &cctx.textures);
                let tol = self.opts.tolerance;
                let scale = max_stretch(&cctx.world.fwd) * radius;
                let key_detail = match tol.chord {
                    tessellate::Chord::Relative(_) => 0,
                    tessellate::Chord::Absolute(_) => scale.to_bits(),
                };
                let trs = decompose_trs(&place.fwd).is_some();
                let key = MeshKey {
                    what: 1,
                    node: if trs { NodeId(u32::MAX) } else { id },
                    outer: Some(SurfaceId(material)),
                    textures: Vec::new(),
                    bake: if trs {
                        [0; 12]
                    } else {
                        affine_bits(&place.fwd)
                    },
                    detail: key_detail,
                };
                let source = Provenance { node: id, material };
                let node_local = if trs { place.fwd } else { Affine::IDENTITY };
                let n = self.shared_mesh_node(key, node_local, "sphere", id, |b| {
                    let unit = NodeKind::Sphere {
                        radius: 1.0,
                        center: DVec3::ZERO,
                    };
                    let ctx = Context {
                        scale,
                        plane_cut: None,
                        source,
                    };
                    match tessellate::tessellate(&unit, &tol, &ctx) {
                        Ok(mut t) => {
                            if !trs {
                                t.mesh.transform(&place.fwd, &place.inv);
                            }
                            Some(t.mesh)
                        }
                        Err(e) => {
                            b.tess_error(id, &e);
                            None
                        }
                    }
                })?;
                // Spheres keep their surface per node in provenance; shared
                // meshes were made for the first one, same material.
                self.out.nodes[n as usize].analytic = Some(Analytic {
                    primitive: AnalyticKind::Sphere {
                        radius: 1.0,
                        center: DVec3::ZERO,
                    },
                    to_node: if trs { Affine::IDENTITY } else { place.fwd },
                });
                Some(n)
            }
            NodeKind::Aggregate(agg) => {
                let (node_local, bake) = split_trs(&local);
                let label = agg.kind.keyword().to_string();
                if agg.kind.is_csg() {
                    let mut ctx2 = cctx.clone();
                    ctx2.bake = bake;
                    // A named CSG object instanced many times is evaluated
                    // once per material context and shared.
                    let key = MeshKey {
                        what: 3,
                        node: id,
                        outer: cctx.outer,
                        textures: cctx.textures.clone(),
                        bake: affine_bits(&bake.fwd),
                        detail: 0,
                    };
                    let me = self.push_node(MeshNode {
                        name: None,
                        label: label.clone(),
                        local: node_local,
                        children: Vec::new(),
                        mesh: None,
                        source: Some(id),
                        csg_unevaluated: false,
                        analytic: None,
                    });
                    let mut evaluated = true;
                    let leaf = self.shared_mesh_node(key, Affine::IDENTITY, &label, id, |b| {
                        let (mesh, ok) = b.csg(id, &ctx2);
                        evaluated = ok;
                        let mut mesh = mesh?;
                        mesh.transform(&bake.fwd, &bake.inv);
                        Some(mesh)
                    });
                    if let Some(leaf) = leaf {
                        let unevaluated =
                            !evaluated || self.out.csg.iter().any(|r| r.node == id && !r.evaluated);
                        self.out.nodes[leaf as usize].csg_unevaluated = unevaluated;
                        self.out.nodes[me as usize].csg_unevaluated = unevaluated;
                        self.out.nodes[me as usize].children.push(leaf);
                    }
                    return Some(me);
                }
                let mut ctx2 = cctx;
                ctx2.bake = bake;
                let children = agg.children.clone();
                let kids = self.members(Some(id), &children, &ctx2, &format!("{label} primitives"));
                Some(self.push_node(MeshNode {
                    name: None,
                    label,
                    local: node_local,
                    children: kids,
                    mesh: None,
                    source: Some(id),
                    csg_unevaluated: false,
                    analytic: None,
                }))
            }
            NodeKind::Instance { object } => {
                let obj = scene.object(*object);
                let (node_local, bake) = split_trs(&local);
                let mut ctx2 = cctx;
                ctx2.bake = bake;
                let root = obj.root;
                let child = self.node(root, &ctx2);
                Some(self.push_node(MeshNode {
                    name: Some(obj.name.to_string()),
                    label: format!("object {}", obj.name),
                    local: node_local,
                    children: child.into_iter().collect(),
                    mesh: None,
                    source: Some(id),
                    csg_unevaluated: false,
                    analytic: None,
                }))
            }
            _ if self.opts.csg_only => None,
            _ => {
                // A lone primitive (the root of a named object).
                let (node_local, bake) = split_trs(&local);
                let key = MeshKey {
                    what: 2,
                    node: id,
                    outer: cctx.outer,
                    textures: cctx.textures.clone(),
                    bake: affine_bits(&bake.fwd),
                    detail: 0,
                };
                let label = node.kind.name();
                let n = self.shared_mesh_node(key, node_local, label, id, |b| {
                    let mut m = b.primitive_mesh(id, &cctx, None)?;
                    m.transform(&bake.fwd, &bake.inv);
                    Some(m)
                })?;
                if let NodeKind::Plane { point, normal } = node.kind {
                    self.out.nodes[n as usize].analytic = Some(Analytic {
                        primitive: AnalyticKind::Plane { point, normal },
                        to_node: bake.fwd,
                    });
                }
                Some(n)
            }
        }
    }

    /// Whether primitive `id` under this context gets its textures baked
    /// ([`bakes`]).
    fn wants_bake(&mut self, id: NodeId, cctx: &Ctx) -> bool {
        let Some(textures) = &mut self.bake_textures else {
            return false;
        };
        bakes(
            textures,
            self.scene,
            id,
            &cctx.textures,
            &mut self.out.not_baked,
        )
    }

    fn tess_error(&mut self, id: NodeId, e: &TessError) {
        if !self.reported_tess.insert(id) {
            return;
        }
        let node = self.scene.node(id);
        let d = match e {
            TessError::TooManyTriangles { needed, cap } => Diagnostic::new(
                codes::TOO_MANY_TRIANGLES,
                format!(
                    "this {} would need {needed} triangles at the requested tolerance, more than the cap of {cap}; it is left out",
                    node.kind.name()
                ),
            )
            .with_help("raise --max-triangles or loosen --tolerance"),
            TessError::HeightField(m) => Diagnostic::new(
                codes::HEIGHTFIELD_EXPORT,
                format!("height field left out: {m}"),
            ),
            TessError::Empty(m) => Diagnostic::new(
                codes::NOTHING_EXPORTED,
                format!("this {} gives no triangles: {m}", node.kind.name()),
            ),
        };
        self.report(d, node.span, None);
    }

    /// Tessellates a primitive in its own coordinates, with its material.
    /// `material` overrides the one from the context.
    fn primitive_mesh(&mut self, id: NodeId, cctx: &Ctx, material: Option<u32>) -> Option<Mesh> {
        let material = match material {
            Some(m) => m,
            None => self.material(cctx.outer.unwrap_or(SurfaceId::DEFAULT), &cctx.textures),
        };
        let baking = self.wants_bake(id, cctx);
        let node = self.scene.node(id);
        let plane_cut = match node.kind {
            NodeKind::Plane { point, normal } => Some(plane_cut(
                &self.plane_bounds,
                &cctx.world.inv,
                self.scene.camera.eye.value,
                (point, normal),
                baking,
            )),
            _ => None,
        };
        let ctx = Context {
            scale: max_stretch(&cctx.world.fwd),
            plane_cut,
            source: Provenance { node: id, material },
        };
        match tessellate::tessellate(&node.kind, &self.opts.tolerance, &ctx) {
            Ok(mut t) => {
                for note in &t.notes {
                    self.tess_note(id, note);
                }
                let size = match (self.opts.bake_textures, &node.kind) {
                    (Some(n), NodeKind::Plane { .. }) => Some(n),
                    (Some(n), _) => {
                        let extent = t.mesh.bounds().transformed(&cctx.world.fwd).size();
                        Some(bake_size(
                            n,
                            extent.max_element(),
                            self.out.world_bounds.size().max_element(),
                        ))
                    }
                    (None, _) => None,
                };
                if let (Some(size), true, Some(textures)) = (size, baking, &self.bake_textures) {
                    let sid = cctx.outer.unwrap_or(SurfaceId::DEFAULT);
                    if let Some(img) = super::bake::bake(
                        self.scene,
                        id,
                        &mut t.mesh,
                        &cctx.world,
                        &cctx.frames,
                        self.scene.surface(sid),
                        size,
                        textures,
                        self.time,
                    ) {
                        // Equal bakes (symmetric parts under one planar
                        // map) are one image and one material.
                        let image = self.baked_image(img);
                        let key = MaterialRef {
                            surface: self
                                .canonical_surface
                                .get(sid.0 as usize)
                                .copied()
                                .unwrap_or(sid),
                            textured_by: cctx.textures.clone(),
                            baked: Some(image),
                        };
                        let m = self.material_index(key);
                        t.mesh.set_source(Provenance {
                            node: id,
                            material: m,
                        });
                    }
                }
                Some(t.mesh)
            }
            Err(e) => {
                self.tess_error(id, &e);
                None
            }
        }
    }

    fn tess_note(&mut self, id: NodeId, note: &TessNote) {
        if !self.reported_tess.insert(id) {
            return;
        }
        let span = self.scene.node(id).span;
        let d = match note {
            TessNote::SelfIntersectingPolygon => Diagnostic::new(
                codes::SELF_INTERSECTING_POLYGON,
                "the edges of this polygon cross; it is exported filled by the non-zero winding rule, as rayshade fills it",
            ),
            TessNote::ApproximatePolygon => Diagnostic::new(
                codes::POLYGON_APPROXIMATED,
                "the edges of this polygon cross too often or too nearly at one point to be triangulated exactly; its triangles only approximate it",
            ),
            TessNote::DegeneratePolygon => Diagnostic::new(
                codes::NOTHING_EXPORTED,
                "this polygon has no area (repeated or collinear vertices); it gives no triangles",
            ),
            TessNote::MissingSamples { samples, cells } => Diagnostic::new(
                codes::NOT_CARRIED_OVER,
                format!("{samples} height field samples are marked missing (≤ −1000); the {cells} cells touching them are left out, as rayshade leaves them out"),
            )
            .with_severity(crate::diagnostic::Severity::Info),
            TessNote::PlaneCut { half_size } => Diagnostic::new(
                codes::PLANE_CUT,
                format!("this infinite plane is exported as a square of side {:.4} around the scene", 2.0 * half_size),
            ),
        };
        self.report(d, span, None);
    }

    /// The solid geometry of an operand subtree in the coordinates of its
    /// parent (its own transforms applied).
    fn operand_mesh(&mut self, id: NodeId, ctx: &Ctx, depth: usize) -> Mesh {
        let own = self.xform(id);
        let cctx = self.child_ctx(id, ctx, &own);
        let mut mesh = self.operand_geometry(id, &cctx, depth);
        mesh.transform(&own.fwd, &own.inv);
        mesh
    }

    /// An operand's geometry in its own coordinates.
    fn operand_geometry(&mut self, id: NodeId, cctx: &Ctx, depth: usize) -> Mesh {
        let node = self.scene.node(id);
        if depth > 64 {
            return Mesh::default();
        }
        match &node.kind {
            NodeKind::Aggregate(agg) if agg.kind.is_csg() => {
                let (m, _) = self.csg(id, cctx);
                m.unwrap_or_default()
            }
            NodeKind::Aggregate(agg) => {
                let mut parts: Vec<(NodeId, Mesh)> = Vec::new();
                for &c in &agg.children.clone() {
                    let m = self.operand_mesh(c, cctx, depth + 1);
                    parts.push((c, m));
                }
                self.cap_discs(&mut parts);
                let mut out = Mesh::default();
                for (_, m) in &parts {
                    out.append(m);
                }
                out
            }
            NodeKind::Instance { object } => {
                let root = self.scene.object(*object).root;
                self.operand_mesh(root, cctx, depth + 1)
            }
            _ => self.primitive_mesh(id, cctx, None).unwrap_or_default(),
        }
    }

    /// Replaces each disc of a list whose rim coincides with an open rim of
    /// another member (the usual capped cylinder: `list cylinder disc disc
    /// end`) by a fan over exactly that rim's vertices, so the pieces weld
    /// into one closed solid.
    fn cap_discs(&mut self, parts: &mut [(NodeId, Mesh)]) {
        let discs: Vec<usize> = (0..parts.len())
            .filter(|&i| matches!(self.scene.node(parts[i].0).kind, NodeKind::Disc { .. }))
            .collect();
        if discs.is_empty() {
            return;
        }
        for &di in &discs {
            let disc = &parts[di].1;
            if disc.is_empty() {
                continue;
            }
            // The disc after its transforms: centre = first vertex, normal
            // from its first triangle, radius = farthest rim vertex.
            let center = disc.positions[0];
            let normal = disc.normals[0];
            let radius = disc
                .positions
                .iter()
                .map(|p| (*p - center).length())
                .fold(0.0, f64::max);
            let tol = radius * 1e-6 + 1e-12;
            let mut found: Option<Vec<(DVec3, DVec3)>> = None;
            for (j, (_, other)) in parts.iter().enumerate() {
                if j == di || discs.contains(&j) {
                    continue;
                }
                for rim in boundary_loops(other) {
                    let fits = rim.len() >= 3
                        && rim.iter().all(|(a, _)| {
                            let d = *a - center;
                            (d.length() - radius).abs() <= tol * 10.0
                                && d.dot(normal).abs() <= tol * 10.0
                        });
                    if fits {
                        found = Some(rim);
                        break;
                    }
                }
                if found.is_some() {
                    break;
                }
            }
            let Some(rim) = found else { continue };
            let src = parts[di].1.sources.first().copied();
            let Some(src) = src else { continue };
            // Triangles (centre, b, a) for each rim edge a → b of the other
            // member: the edge is then used once in each direction.
            let mut fan = Mesh::with_source(src);
            let rim_normal = rim
                .iter()
                .map(|(a, b)| (*a - center).cross(*b - center))
                .sum::<DVec3>();
            let n = -rim_normal.normalize_or_zero();
            if n.dot(normal) < 0.0 {
                let span = self.scene.node(parts[di].0).span;
                self.report(
                    Diagnostic::new(
                        codes::DISC_CAP_REVERSED,
                        "this disc caps a cylinder or cone of a CSG operand but its normal points into the solid; it is exported facing out",
                    ),
                    span,
                    None,
                );
            }
            let c = fan.vertex(center, n, glam::DVec2::ZERO);
            for (a, b) in &rim {
                let uv = |p: DVec3| {
                    let v = (p - center).length() / radius.max(1e-300);
                    glam::DVec2::new(0.0, v)
                };
                let ib = fan.vertex(*b, n, uv(*b));
                let ia = fan.vertex(*a, n, uv(*a));
                fan.tri(c, ib, ia);
            }
            parts[di].1 = fan;
        }
    }

    /// Evaluates a CSG node into a mesh in its own coordinates (before its
    /// transforms, with `ctx.bake` not applied). Returns the mesh and whether
    /// the boolean was evaluated (false: the operands as they are).
    fn csg(&mut self, id: NodeId, cctx: &Ctx) -> (Option<Mesh>, bool) {
        let node = self.scene.node(id);
        let Some(agg) = node.kind.as_aggregate() else {
            return (None, false);
        };
        let op = match agg.kind {
            AggregateKind::Union => BoolOp::Union,
            AggregateKind::Intersect => BoolOp::Intersect,
            _ => BoolOp::Difference,
        };
        let (ia, ib) = (agg.children[0], agg.children[1]);
        let mut a = self.operand_mesh(ia, cctx, 1);
        let mut b = self.operand_mesh(ib, cctx, 1);
        crate::csg::weld_operand(&mut a);
        crate::csg::weld_operand(&mut b);
        let span = node.span;
        let Some(k) = self.kernel else {
            self.report(
                Diagnostic::new(
                    codes::CSG_OPERAND_REJECTED,
                    format!(
                        "this {} is exported as its two operands: rayshade was built without the `csg` feature (Manifold)",
                        agg.kind.keyword()
                    ),
                ),
                span,
                None,
            );
            let mut both = a;
            both.append(&b);
            return (Some(both), false);
        };
        let table = crate::csg::unify_sources(&mut [&mut a, &mut b]);
        let ra = self.operand_solid(k, &a, id, 0);
        let rb = self.operand_solid(k, &b, id, 1);
        let mut record = CsgRecord {
            node: id,
            op,
            span,
            operand_nodes: [ia, ib],
            operands: [ra.1.clone(), rb.1.clone()],
            volume: 0.0,
            genus: 0,
            slivers: Vec::new(),
            evaluated: false,
        };
        let result = match (ra.0, rb.0) {
            (Some(sa), Some(sb)) => {
                let r = k.boolean(&sa, &sb, op);
                record.volume = k.volume(&r);
                record.genus = k.genus(&r);
                record.evaluated = true;
                let mesh = k.to_mesh(&r, &table);
                record.slivers = slivers(&mesh, self.out.world_bounds.size().max_element());
                (Some(mesh), true)
            }
            _ => {
                for (rep, operand) in [(&ra.1, ia), (&rb.1, ib)] {
                    if let Some(rej) = &rep.rejection {
                        let ospan = self.scene.node(operand).span;
                        let d = Diagnostic::new(
                            codes::CSG_OPERAND_REJECTED,
                            format!(
                                "an operand of this {} is not a closed, outward solid ({rej}); the {} is exported as its two operands, not evaluated",
                                agg.kind.keyword(),
                                agg.kind.keyword()
                            ),
                        )
                        .with_help(operand_help(rep));
                        let d = Locator::new(&self.scene.source.map).label(
                            d,
                            ospan,
                            Some(format!("{}: {rej}", self.scene.node(operand).kind.name())),
                        );
                        let d = Locator::new(&self.scene.source.map).label(
                            d,
                            span,
                            Some("in this CSG object".into()),
                        );
                        self.diags.push(d);
                    }
                }
                let mut both = a;
                both.append(&b);
                (Some(both), false)
            }
        };
        self.out.csg.push(record);
        result
    }

    /// Checks operand `index` of the CSG node `csg`; several shells are
    /// united first (a list of separate solids), with a warning when they
    /// overlap where rayshade shows it.
    fn operand_solid(
        &mut self,
        k: &K,
        mesh: &Mesh,
        csg: NodeId,
        index: usize,
    ) -> (Option<K::Solid>, OperandReport) {
        let (ids, count) = mesh.shells();
        if count <= 1 {
            return check_operand(k, mesh);
        }
        let mut acc: Option<K::Solid> = None;
        let mut sum = 0.0;
        let mut report: Option<OperandReport> = None;
        for s in 0..count as u32 {
            let piece = mesh.filter_triangles(|t| ids[t] == s);
            let (solid, rep) = check_operand(k, &piece);
            match solid {
                Some(solid) => {
                    sum += rep.kernel_volume;
                    acc = Some(match acc {
                        None => solid,
                        Some(a) => k.boolean(&a, &solid, BoolOp::Union),
                    });
                }
                None => {
                    let mut rep = rep;
                    rep.shells = count;
                    return (None, rep);
                }
            }
            report.get_or_insert(rep);
        }
        let Some(solid) = acc else {
            return check_operand(k, mesh);
        };
        let united = k.volume(&solid);
        let mut rep = report.unwrap_or_else(|| check_operand(k, mesh).1);
        rep.shells = count;
        rep.kernel_volume = united;
        rep.signed_volume = mesh.signed_volume();
        rep.genus = k.genus(&solid);
        rep.triangles = mesh.triangle_count();
        rep.edges = mesh.edge_report();
        if united < sum * (1.0 - 1e-6) {
            self.report_overlap(csg, index, count, sum, united);
        }
        (Some(solid), rep)
    }

    /// Warns that the pieces of operand `index` of `csg` overlap (their
    /// volumes add up to `sum`, their union is `united`) when that shows in
    /// rayshade's image. Whether it shows is lint's question (RS102): the
    /// pieces' internal surfaces show only where the CSG reaches the
    /// overlap (the examples' csg.ray subtracts the whole overlap of `s1`,
    /// and the reference renders it as the export does), so `convert` and
    /// `lint` give one answer. Where lint cannot decide, the warning says
    /// so rather than stay silent about what it measured.
    fn report_overlap(&mut self, csg: NodeId, index: usize, count: usize, sum: f64, united: f64) {
        use crate::lint::analysis::{solid, Analysis};
        let scene = self.scene;
        let an = self.analysis.get_or_insert_with(|| Analysis::new(scene));
        let found = match solid::visible_list_overlap(an, csg, index) {
            solid::OperandOverlap::Hidden => return,
            solid::OperandOverlap::Shows(found) => Some(found),
            solid::OperandOverlap::Unknown => None,
        };
        let operand = scene
            .node(csg)
            .kind
            .as_aggregate()
            .map_or(csg, |a| a.children[index]);
        let volumes = format!("volumes add up to {sum:.6}, their union is {united:.6}");
        let message = match found {
            Some(_) => format!(
                "this CSG operand has {count} pieces that overlap where the other operand reaches ({volumes}); rayshade shows their internal surfaces there, the export uses their union"
            ),
            None => format!(
                "this CSG operand has {count} pieces that overlap ({volumes}); where the other operand reaches the overlap, rayshade shows their internal surfaces and the export uses their union (whether it does here is not decided: only spheres, boxes and capped cylinders are)"
            ),
        };
        let map = &scene.source.map;
        let mut d = Diagnostic::new(codes::OVERLAPPING_OPERAND_PIECES, message).with_help(
            "use `union` instead of `list` for overlapping solids inside CSG (`rayshade lint --explain RS102` says why)",
        );
        d = Locator::new(map).label(d, scene.node(operand).span, None);
        if let Some(found) = found {
            let name = |n: NodeId| scene.node(n).kind.name();
            d = Locator::new(map).label(
                d,
                scene.node(found.first).span,
                Some(format!("this `{}` overlaps…", name(found.first))),
            );
            d = Locator::new(map).label(
                d,
                scene.node(found.second).span,
                Some(format!("…this `{}`", name(found.second))),
            );
        }
        self.diags.push(d);
    }
}

/// What to do about a rejected operand.
fn operand_help(r: &OperandReport) -> String {
    match &r.rejection {
        Some(Rejection::InsideOut { .. }) => {
            "its faces point inward: reverse the vertex order of its triangles or polygons".into()
        }
        Some(Rejection::Empty) => "the operand has no geometry to export".into(),
        _ if r.edges.boundary > 0 => format!(
            "it has {} open edges: open primitives (cylinder, cone, disc, triangle, polygon, plane) only bound a volume together with caps that meet them exactly",
            r.edges.boundary
        ),
        _ if r.edges.misoriented > 0 => format!(
            "{} edges join faces of opposite orientation: some faces point the wrong way",
            r.edges.misoriented
        ),
        _ => "make the operand a closed surface with outward normals".into(),
    }
}

/// Splits a local map into the part a glTF node can hold and the rest to
/// bake below: (node matrix, bake).
fn split_trs(local: &Xform) -> (Affine, Xform) {
    if decompose_trs(&local.fwd).is_some() {
        (local.fwd, Xform::IDENTITY)
    } else {
        (Affine::IDENTITY, *local)
    }
}

/// The open rims of a mesh: loops of boundary edges as (from, to)
/// positions, in the direction the mesh's triangles use them.
pub fn boundary_loops(m: &Mesh) -> Vec<Vec<(DVec3, DVec3)>> {
    let weld = m.weld();
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &m.triangles {
        let w = t.map(|i| weld[i as usize]);
        for k in 0..3 {
            *directed.entry((w[k], w[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut next: HashMap<u32, u32> = HashMap::new();
    for (&(a, b), _) in directed.iter() {
        if !directed.contains_key(&(b, a)) {
            next.insert(a, b);
        }
    }
    let mut loops = Vec::new();
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    let mut seen = std::collections::HashSet::new();
    for s in starts {
        if seen.contains(&s) {
            continue;
        }
        let mut l = Vec::new();
        let mut v = s;
        while seen.insert(v) {
            let Some(&n) = next.get(&v) else { break };
            l.push((m.positions[v as usize], m.positions[n as usize]));
            v = n;
        }
        if v == s && !l.is_empty() {
            loops.push(l);
        }
    }
    loops
}

/// Pieces of a mesh thinner than 1e-4 of the scene size (coincident
/// surfaces leave such slivers), as (thickness, volume, area).
pub fn slivers(m: &Mesh, scene_size: f64) -> Vec<(f64, f64, f64)> {
    let (ids, count) = m.shells();
    if count == 0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    for s in 0..count as u32 {
        let piece = m.filter_triangles(|t| ids[t] == s);
        let area = piece.area();
        let volume = piece.signed_volume().abs();
        if area <= 0.0 {
            continue;
        }
        // A slab of thickness t has volume ≈ area · t / 2.
        let thickness = 2.0 * volume / area;
        if thickness < scene_size.max(1e-12) * 1e-4 {
            out.push((thickness, volume, area));
        }
    }
    out
}
