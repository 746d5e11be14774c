//! The triangles an export would write, counted without writing or
//! tessellating anything (`rayshade info`).
//!
//! [`scene_triangles`] walks the object graph as [`super::scene_mesh::build`]
//! does, at the same time and tolerance, and asks each primitive's
//! tessellator for its count ([`tessellate::triangle_count`]): the same
//! segment counts, the same cap, the same context (the world stretch for an
//! absolute tolerance, the baked grid of a textured plane). Instances are
//! expanded, so the total is the `triangles` figure of `convert`'s summary
//! and what an OBJ or STL export holds. Only CSG results cannot be counted
//! without computing them: when the scene has CSG nodes, the mesh builder
//! evaluates them (and nothing else, `csg_only`) with the kernel, and their
//! result meshes are counted.

use std::collections::{BTreeMap, HashMap};

use glam::DVec3;

use super::bounds::world_bounds;
use super::mesh::Aabb;
use super::scene_mesh::{affine_bits, bakes, build, plane_cut, plane_view_bounds, BuildOptions};
use super::tessellate::{self, max_stretch, Chord, Context, TessError};
use super::Provenance;
use crate::csg::CsgKernel;
use crate::diagnostic::Diagnostics;
use crate::render::texture::bake::BakeTextures;
use crate::scene::transform::Xform;
use crate::scene::{NodeId, NodeKind, ObjectId, Scene};

/// What [`scene_triangles`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TriangleCount {
    /// Triangles with instances expanded.
    pub triangles: u64,
    /// Primitives (instances expanded) that would be left out: over the
    /// triangle cap, an unreadable height field, a blob with no surface.
    pub left_out: u64,
    /// CSG nodes whose results were evaluated to count them.
    pub csg_evaluated: u64,
}

/// Counts the triangles of the scene's export with `opts` (its tolerance,
/// time and baking; `csg_only` is ignored). `kernel` evaluates CSG, as in
/// [`build`] (`None`: a CSG node is its two operands).
pub fn scene_triangles<K: CsgKernel>(
    scene: &Scene,
    opts: &BuildOptions,
    kernel: Option<&K>,
) -> TriangleCount {
    let time = opts.time.unwrap_or(scene.animation.starttime.value);
    let has_csg = scene
        .nodes
        .iter()
        .any(|n| n.kind.as_aggregate().is_some_and(|a| a.kind.is_csg()));
    let mut csg = HashMap::new();
    if has_csg {
        let csg_opts = BuildOptions {
            csg_only: true,
            ..opts.clone()
        };
        // The builder's diagnostics are `convert`'s business.
        let mut scratch = Diagnostics::new();
        let ms = build(scene, &csg_opts, kernel, &mut scratch);
        for node in &ms.nodes {
            let Some(id) = node.source else { continue };
            let is_csg = scene
                .node(id)
                .kind
                .as_aggregate()
                .is_some_and(|a| a.kind.is_csg());
            if !is_csg {
                continue;
            }
            let leaf_mesh = node
                .children
                .first()
                .and_then(|&c| ms.nodes[c as usize].mesh);
            if let Some(m) = leaf_mesh {
                csg.entry(id)
                    .or_insert(ms.meshes[m as usize].mesh.triangle_count() as u64);
            }
        }
    }
    let has_planes = scene
        .nodes
        .iter()
        .any(|n| matches!(n.kind, NodeKind::Plane { .. }));
    let plane_bounds = if has_planes {
        plane_view_bounds(
            world_bounds(scene, time, opts.frame, opts.max_nodes),
            scene.camera.eye.value,
        )
    } else {
        Aabb::EMPTY
    };
    let mut counter = Counter {
        scene,
        opts,
        time,
        csg,
        memo: HashMap::new(),
        bake: None,
        spheres: HashMap::new(),
        not_baked: BTreeMap::new(),
        plane_bounds,
        count: TriangleCount::default(),
    };
    let mut total = Sub::default();
    for &id in &scene.world {
        total.add(counter.node(id, &Xform::IDENTITY, &[], 0));
    }
    counter.count.triangles = total.triangles;
    counter.count.left_out = total.left_out;
    counter.count
}

/// The counts of a subtree.
#[derive(Clone, Copy, Debug, Default)]
struct Sub {
    triangles: u64,
    left_out: u64,
}

impl Sub {
    fn add(&mut self, other: Sub) {
        self.triangles = self.triangles.saturating_add(other.triangles);
        self.left_out = self.left_out.saturating_add(other.left_out);
    }
}

/// An instance's subtree under one context: what its count depends on.
#[derive(Clone, PartialEq, Eq, Hash)]
struct InstanceKey {
    object: ObjectId,
    /// The world map's bits with an absolute tolerance (else zeros).
    world: [u64; 12],
    textured_by: Vec<NodeId>,
}

struct Counter<'a> {
    scene: &'a Scene,
    opts: &'a BuildOptions,
    time: f64,
    /// Triangles of each evaluated CSG node.
    csg: HashMap<NodeId, u64>,
    memo: HashMap<InstanceKey, Sub>,
    /// Made for the first textured plane when baking is on.
    bake: Option<BakeTextures>,
    /// The count of the unit sphere by the bits of its scale (all 0 with a
    /// relative tolerance, where the scale changes nothing): a million
    /// spheres ask the same question.
    spheres: HashMap<u64, Result<u64, TessError>>,
    not_baked: BTreeMap<NodeId, String>,
    /// What planes are cut to (world coordinates).
    plane_bounds: Aabb,
    count: TriangleCount,
}

impl Counter<'_> {
    fn xform(&self, id: NodeId) -> Xform {
        self.scene.node_xform(id, self.time, self.opts.frame)
    }

    /// The counts below node `id`, whose parent's local → world map is
    /// `parent`, under the textured nodes `textured_by` (innermost first).
    fn node(&mut self, id: NodeId, parent: &Xform, textured_by: &[NodeId], depth: usize) -> Sub {
        if depth > 256 {
            return Sub::default();
        }
        let scene = self.scene;
        let node = scene.node(id);
        let own: Xform;
        let world = if node.transforms.is_empty() {
            parent
        } else {
            own = self.xform(id).then(parent);
            &own
        };
        let textured: Vec<NodeId>;
        let textured_by = if node.textures.is_empty() {
            textured_by
        } else {
            textured = std::iter::once(id)
                .chain(textured_by.iter().copied())
                .collect();
            &textured
        };
        match &node.kind {
            NodeKind::Aggregate(a) if a.kind.is_csg() => {
                self.count.csg_evaluated += u64::from(self.csg.contains_key(&id));
                Sub {
                    triangles: self.csg.get(&id).copied().unwrap_or(0),
                    left_out: 0,
                }
            }
            NodeKind::Aggregate(a) => {
                let mut sub = Sub::default();
                for &c in &a.children {
                    sub.add(self.node(c, world, textured_by, depth + 1));
                }
                sub
            }
            NodeKind::Instance { object } => {
                let key = InstanceKey {
                    object: *object,
                    world: match self.opts.tolerance.chord {
                        Chord::Absolute(_) => affine_bits(&world.fwd),
                        Chord::Relative(_) => [0; 12],
                    },
                    textured_by: textured_by.to_vec(),
                };
                if let Some(&sub) = self.memo.get(&key) {
                    return sub;
                }
                let root = scene.object(*object).root;
                let sub = self.node(root, world, textured_by, depth + 1);
                self.memo.insert(key, sub);
                sub
            }
            kind => self.primitive(id, kind, world, textured_by),
        }
    }

    fn primitive(
        &mut self,
        id: NodeId,
        kind: &NodeKind,
        world: &Xform,
        textured_by: &[NodeId],
    ) -> Sub {
        // Not needed for a sphere at a relative tolerance (the common
        // case of a million spheres): computed when asked.
        let stretch = || max_stretch(&world.fwd);
        let source = Provenance {
            node: id,
            material: 0,
        };
        let counted = match kind {
            // The builder tessellates one unit sphere, scaled.
            NodeKind::Sphere { radius, .. } => {
                let (scale, key) = match self.opts.tolerance.chord {
                    Chord::Absolute(_) => {
                        let scale = stretch() * radius;
                        (scale, scale.to_bits())
                    }
                    Chord::Relative(_) => (1.0, 0),
                };
                let tol = self.opts.tolerance;
                self.spheres
                    .entry(key)
                    .or_insert_with(|| {
                        let unit = NodeKind::Sphere {
                            radius: 1.0,
                            center: DVec3::ZERO,
                        };
                        let ctx = Context {
                            scale,
                            plane_cut: None,
                            source,
                        };
                        tessellate::triangle_count(&unit, &tol, &ctx)
                    })
                    .clone()
            }
            NodeKind::Plane { point, normal } => {
                let baking = self.opts.bake_textures.is_some() && !textured_by.is_empty() && {
                    let scene = self.scene;
                    let b = self.bake.get_or_insert_with(|| BakeTextures::new(scene));
                    bakes(b, scene, id, textured_by, &mut self.not_baked)
                };
                let ctx = Context {
                    scale: stretch(),
                    plane_cut: Some(plane_cut(
                        &self.plane_bounds,
                        &world.inv,
                        self.scene.camera.eye.value,
                        (*point, *normal),
                        baking,
                    )),
                    source,
                };
                tessellate::triangle_count(kind, &self.opts.tolerance, &ctx)
            }
            _ => {
                let ctx = Context {
                    scale: stretch(),
                    plane_cut: None,
                    source,
                };
                tessellate::triangle_count(kind, &self.opts.tolerance, &ctx)
            }
        };
        match counted {
            Ok(triangles) => Sub {
                triangles,
                left_out: 0,
            },
            Err(_) => Sub {
                triangles: 0,
                left_out: 1,
            },
        }
    }
}
