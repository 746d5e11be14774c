//! The scene model: what a rayshade file means, independent of how it was
//! written.
//!
//! One model sits between every front-end (the `.ray` parser, the OBJ, glTF
//! and NFF importers) and every consumer (lint, export, render, the `.ray`
//! writer). It is plain data with documented invariants; building it is
//! [`crate::lower`]'s job, checking it beyond the reference's own rules is the
//! linter's.
//!
//! # Invariants
//!
//! * `surfaces[0]` is the reference's *default surface* ("white plastic",
//!   [`Surface::default_surface`]); it has no name. Every [`SurfaceId`] in the
//!   model indexes `surfaces`.
//! * `nodes` is an arena; [`NodeId`]s index it. Every node is reachable from
//!   `world` or from a [`NamedObject`]'s `root`, and the graph is acyclic (an
//!   `object` can only refer to a name defined before it). One exception, in
//!   scenes with errors only: when an aggregate is rejected (empty, or CSG
//!   without exactly two operands) its members are removed from the arena,
//!   unless a `name` definition inside it still refers to some of them; the
//!   others then stay in the arena unreachable.
//! * Values are the reference's: numbers are evaluated, defaults filled in
//!   (the program's real defaults, not the user guide's), cones with equal
//!   radii are cylinders, and primitives the reference drops as degenerate
//!   are not in the graph but listed in `dropped`.
//! * Aggregates have at least one child; CSG nodes have exactly two.
//! * Transforms are kept as written (elementary steps in order, with
//!   animated parameters as expressions); [`transform`] composes them with
//!   the reference's row-vector arithmetic.
//! * Every element keeps the [`Span`] of the text it came from, in the
//!   unit's preprocessed text; `source.map` resolves it to file, line and
//!   column.

pub mod dump;
pub mod expr;
pub mod geometry;
pub mod light;
pub mod options;
pub mod surface;
pub mod texture;
pub mod transform;

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;

use serde::Serialize;

use crate::span::{SourceUnit, Span};
pub use expr::{ANum, AVec3, AnimExpr, ExprArena, ExprId};
pub use geometry::{Aggregate, AggregateKind, Binding, Node, NodeId, NodeKind};
pub use light::{Atmosphere, Effect, EffectKind, Light, LightKind};
pub use options::{Animation, Camera, Options, Setting};
pub use surface::{Color, Surface, SurfaceId, SurfaceOrigin};
pub use texture::{Texture, TextureKind};
pub use transform::{Transform, TransformOp};

/// A data file named in the scene (height field, image, colormap, output).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FileRef {
    /// The name as written.
    pub written: Box<str>,
    /// Where it was found (the working directory first, as the reference
    /// does, then the scene file's directory); `None` if it was not found.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resolved: Option<PathBuf>,
    pub span: Span,
}

/// Index of a [`NamedObject`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(transparent)]
pub struct ObjectId(pub u32);

/// A `name NAME instance` definition. Redefinitions are kept: each
/// definition is its own entry and `object` refers to the one current at
/// that point of the file.
#[derive(Clone, Debug, Serialize)]
pub struct NamedObject {
    pub name: Box<str>,
    pub root: NodeId,
    /// The `name` item.
    pub span: Span,
    pub name_span: Span,
}

/// A `define NAME value` variable.
#[derive(Clone, Debug, Serialize)]
pub struct Variable {
    pub name: Box<str>,
    pub value: ANum,
    pub span: Span,
}

/// A value written by `print`.
#[derive(Clone, Debug, Serialize)]
pub struct Printed {
    pub value: f64,
    pub span: Span,
}

/// A primitive the reference drops, and why.
#[derive(Clone, Debug, Serialize)]
pub struct Dropped {
    pub kind: &'static str,
    pub reason: String,
    pub span: Span,
}

/// A whole scene.
#[derive(Clone, Debug, Serialize)]
pub struct Scene {
    /// Text and source map of the unit the scene was read from; spans index
    /// its text.
    #[serde(skip)]
    pub source: Arc<SourceUnit>,
    pub camera: Camera,
    pub options: Options,
    pub animation: Animation,
    /// Light sources in the order written (ambient light excluded).
    pub lights: Vec<Light>,
    /// `light I ambient` (last one wins); default 1 1 1.
    pub ambient: Setting<Color>,
    pub atmosphere: Setting<Atmosphere>,
    /// `surfaces[0]` is the default surface.
    pub surfaces: Vec<Surface>,
    pub nodes: Vec<Node>,
    /// The implicit World list: top-level instances in the order written.
    pub world: Vec<NodeId>,
    pub objects: Vec<NamedObject>,
    pub variables: Vec<Variable>,
    pub exprs: ExprArena,
    pub prints: Vec<Printed>,
    pub dropped: Vec<Dropped>,
    /// Comment spans of the unit text, in order (for tools that rewrite text).
    #[serde(skip)]
    pub comments: Vec<Span>,
    /// The spans of the items' parts that lint rules point at and edit,
    /// kept from the parse (see [`crate::syntax::parts`]).
    #[serde(skip)]
    pub item_parts: crate::syntax::parts::ItemParts,
    /// Every path the lowering looked at for a data file (height fields,
    /// images, colormaps), found or not: what the language server checks
    /// for changes before it reads a unit again.
    #[serde(skip)]
    pub data_paths: Vec<std::path::PathBuf>,
    /// Names that the front end's errors involve: the words of the items
    /// it rejected, and the names its "did you mean" suggestions offered.
    /// A surface or object among them is not reported as unused: its use
    /// is in the broken text, and the error already says so.
    #[serde(skip)]
    pub names_in_errors: HashSet<Box<str>>,
    /// Image files the scene's source holds itself (a `.glb`'s images),
    /// by the path their [`FileRef::resolved`] names: the renderer and
    /// the exporter's baker read them from here, not from disk.
    #[serde(skip)]
    pub embedded_files: EmbeddedFiles,
}

/// Files a scene's source embeds, by the (not necessarily existing) path
/// its file references resolve to, such as `model.glb#images[0]`.
#[derive(Clone, Default)]
pub struct EmbeddedFiles(pub std::collections::HashMap<PathBuf, Arc<[u8]>>);

impl EmbeddedFiles {
    /// The bytes of the file `path` names, when the source embeds it.
    pub fn get(&self, path: &std::path::Path) -> Option<&Arc<[u8]>> {
        self.0.get(path)
    }
}

impl std::fmt::Debug for EmbeddedFiles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.0.iter().map(|(p, b)| (p, b.len())))
            .finish()
    }
}

impl Scene {
    /// An empty scene with the reference's defaults.
    pub fn new(source: Arc<SourceUnit>) -> Scene {
        Scene {
            source,
            camera: Camera::default(),
            options: Options::default(),
            animation: Animation::default(),
            lights: Vec::new(),
            ambient: Setting::new(Color::gray(1.0)),
            atmosphere: Setting::new(Atmosphere::default()),
            surfaces: vec![Surface::default_surface()],
            nodes: Vec::new(),
            world: Vec::new(),
            objects: Vec::new(),
            variables: Vec::new(),
            exprs: ExprArena::default(),
            prints: Vec::new(),
            dropped: Vec::new(),
            comments: Vec::new(),
            item_parts: Default::default(),
            data_paths: Vec::new(),
            names_in_errors: HashSet::new(),
            embedded_files: EmbeddedFiles::default(),
        }
    }

    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// Node `id`'s own transforms composed at `time` and `frame`: the
    /// identity where it has none, and where they cannot be built
    /// (lowering reported those).
    pub fn node_xform(&self, id: NodeId, time: f64, frame: f64) -> transform::Xform {
        let node = self.node(id);
        if node.transforms.is_empty() {
            return transform::Xform::IDENTITY;
        }
        transform::Xform::compose(&node.transforms, &self.exprs, time, frame)
            .unwrap_or(transform::Xform::IDENTITY)
    }

    pub fn surface(&self, id: SurfaceId) -> &Surface {
        &self.surfaces[id.0 as usize]
    }

    pub fn object(&self, id: ObjectId) -> &NamedObject {
        &self.objects[id.0 as usize]
    }

    /// Frees the object graph (nodes, world, named objects) and keeps the
    /// rest (camera, options, lights, surfaces, source): for a consumer done
    /// with the geometry, like the converter once the mesh scene is built,
    /// since the graph of an imported mesh is most of the memory a
    /// conversion takes. What is left is the scene without objects.
    pub fn clear_object_graph(&mut self) {
        self.nodes = Vec::new();
        self.world = Vec::new();
        self.objects = Vec::new();
    }

    /// The text a span covers.
    pub fn text(&self, span: Span) -> &str {
        self.source.text.get(span.range()).unwrap_or("")
    }

    /// Visits every node reachable from the world, depth first, children
    /// in order, instances followed into their named objects. The callback
    /// gets the node and its depth (world members are at depth 0). Iterative:
    /// deep nesting cannot overflow the stack.
    pub fn walk(&self, mut visit: impl FnMut(NodeId, &Node, usize)) {
        let mut stack: Vec<(NodeId, usize)> = self.world.iter().rev().map(|&id| (id, 0)).collect();
        while let Some((id, depth)) = stack.pop() {
            let node = self.node(id);
            visit(id, node, depth);
            match &node.kind {
                NodeKind::Aggregate(agg) => {
                    for &child in agg.children.iter().rev() {
                        stack.push((child, depth + 1));
                    }
                }
                NodeKind::Instance { object } => {
                    stack.push((self.object(*object).root, depth + 1));
                }
                _ => {}
            }
        }
    }

    /// Counts of primitives by kind, over the node arena (each node once,
    /// however often it is instanced), as `(kind, count)` sorted by kind.
    pub fn primitive_counts(&self) -> Vec<(&'static str, usize)> {
        let mut counts: std::collections::BTreeMap<&'static str, usize> = Default::default();
        for node in &self.nodes {
            if node.kind.is_primitive() {
                *counts.entry(node.kind.name()).or_default() += 1;
            }
        }
        counts.into_iter().collect()
    }
}
