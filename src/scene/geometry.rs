//! Object graph nodes: primitives, aggregates, instances.

use glam::{DVec2, DVec3};
use serde::Serialize;

use super::surface::SurfaceId;
use super::texture::Texture;
use super::transform::Transform;
use super::{FileRef, ObjectId};
use crate::span::Span;

/// Index into `Scene::nodes`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(transparent)]
pub struct NodeId(pub u32);

/// The surface a node holds (LANGUAGE.md §13). When a ray hits a primitive,
/// the first surface found walking from it up to the World is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case", tag = "how", content = "surface")]
pub enum Binding {
    /// Nothing bound here.
    #[default]
    None,
    /// Written after the keyword (`sphere red …`, `object red foo`).
    Explicit(SurfaceId),
    /// The current `applysurf` surface of the scope (for aggregates: of the
    /// enclosing scope when `end` was read).
    Applied(SurfaceId),
}

impl Binding {
    pub fn surface(self) -> Option<SurfaceId> {
        match self {
            Binding::None => None,
            Binding::Explicit(s) | Binding::Applied(s) => Some(s),
        }
    }

    pub fn is_none(&self) -> bool {
        matches!(self, Binding::None)
    }
}

/// A node of the object graph.
#[derive(Clone, Debug, Serialize)]
pub struct Node {
    pub kind: NodeKind,
    #[serde(skip_serializing_if = "Binding::is_none")]
    pub surface: Binding,
    /// Applied in the order written: the first acts on the object first.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    pub transforms: Box<[Transform]>,
    /// Applied in the order written, after those of nodes further in.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    pub textures: Box<[Texture]>,
    /// From the keyword to the last transform or texture.
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metaball {
    pub strength: f64,
    pub radius: f64,
    pub center: DVec3,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Blob {
    pub threshold: f64,
    pub balls: Vec<Metaball>,
}

/// A flat triangle (`normals` and `uvs` absent), a Phong triangle
/// (`normals`), or a `triangleuv` (both). Points in written order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Triangle {
    pub points: [DVec3; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normals: Option<[DVec3; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uvs: Option<[DVec2; 3]>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Heightfield {
    pub file: FileRef,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum AggregateKind {
    List,
    /// Voxel counts, each at least 1: lowering reports smaller written
    /// sizes (RS047, the reference crashes on them) and stores 1 instead.
    Grid {
        nx: i32,
        ny: i32,
        nz: i32,
    },
    Union,
    Intersect,
    Difference,
}

impl AggregateKind {
    pub fn keyword(self) -> &'static str {
        match self {
            AggregateKind::List => "list",
            AggregateKind::Grid { .. } => "grid",
            AggregateKind::Union => "union",
            AggregateKind::Intersect => "intersect",
            AggregateKind::Difference => "difference",
        }
    }

    pub fn is_csg(self) -> bool {
        matches!(
            self,
            AggregateKind::Union | AggregateKind::Intersect | AggregateKind::Difference
        )
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Aggregate {
    pub kind: AggregateKind,
    /// In the order written. CSG: exactly two, the first is the left operand.
    pub children: Vec<NodeId>,
    /// The `end` keyword.
    pub end_span: Span,
}

/// What a node is. Parameters are as written (already evaluated), in the
/// object's own coordinates.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum NodeKind {
    Sphere {
        radius: f64,
        center: DVec3,
    },
    Box {
        corner1: DVec3,
        corner2: DVec3,
    },
    Torus {
        major: f64,
        minor: f64,
        center: DVec3,
        axis: DVec3,
    },
    Blob(Box<Blob>),
    /// Open tube without end caps (also a `cone` with equal radii).
    Cylinder {
        radius: f64,
        base: DVec3,
        top: DVec3,
    },
    /// Open truncated cone; ends as written (the renderer puts the smaller
    /// one first).
    Cone {
        base_radius: f64,
        base: DVec3,
        top_radius: f64,
        top: DVec3,
    },
    Disc {
        radius: f64,
        center: DVec3,
        normal: DVec3,
    },
    Plane {
        point: DVec3,
        normal: DVec3,
    },
    Triangle(Box<Triangle>),
    /// `poly`/`polygon`: at least three vertices, in written order.
    /// Serialized as `{"type": "poly", "vertices": [...]}` (an internally
    /// tagged variant cannot hold a bare sequence).
    #[serde(serialize_with = "poly_vertices")]
    Poly(Box<[DVec3]>),
    Heightfield(Box<Heightfield>),
    Aggregate(Box<Aggregate>),
    /// `object NAME`: shares the named object's graph.
    Instance {
        object: ObjectId,
    },
}

/// The serde form of [`NodeKind::Poly`]'s vertices: a map, so that the
/// `type` tag can be added to it.
fn poly_vertices<S: serde::Serializer>(vertices: &[DVec3], s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Poly<'a> {
        vertices: &'a [DVec3],
    }
    Poly { vertices }.serialize(s)
}

impl NodeKind {
    /// The keyword-like name of the kind (`sphere`, `list`, `object`, …).
    pub fn name(&self) -> &'static str {
        match self {
            NodeKind::Sphere { .. } => "sphere",
            NodeKind::Box { .. } => "box",
            NodeKind::Torus { .. } => "torus",
            NodeKind::Blob(_) => "blob",
            NodeKind::Cylinder { .. } => "cylinder",
            NodeKind::Cone { .. } => "cone",
            NodeKind::Disc { .. } => "disc",
            NodeKind::Plane { .. } => "plane",
            NodeKind::Triangle(t) if t.uvs.is_some() => "triangleuv",
            NodeKind::Triangle(_) => "triangle",
            NodeKind::Poly(_) => "poly",
            NodeKind::Heightfield(_) => "heightfield",
            NodeKind::Aggregate(a) => a.kind.keyword(),
            NodeKind::Instance { .. } => "object",
        }
    }

    pub fn is_primitive(&self) -> bool {
        !matches!(self, NodeKind::Aggregate(_) | NodeKind::Instance { .. })
    }

    /// True for primitives that enclose a volume (sphere, box, torus, blob).
    /// Aggregates count as closed for CSG purposes in the reference.
    pub fn is_closed_primitive(&self) -> bool {
        matches!(
            self,
            NodeKind::Sphere { .. }
                | NodeKind::Box { .. }
                | NodeKind::Torus { .. }
                | NodeKind::Blob(_)
        )
    }

    pub fn as_aggregate(&self) -> Option<&Aggregate> {
        match self {
            NodeKind::Aggregate(a) => Some(a),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_stays_small() {
        // One node per primitive: a million spheres must fit the memory budget.
        assert!(
            std::mem::size_of::<NodeKind>() <= 72,
            "{}",
            std::mem::size_of::<NodeKind>()
        );
        assert!(
            std::mem::size_of::<Node>() <= 128,
            "{}",
            std::mem::size_of::<Node>()
        );
    }
}
