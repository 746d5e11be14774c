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

/// A flat triangle (no normals, no uvs), a Phong triangle (normals), or a
/// `triangleuv` (both; importers may also give uvs alone). Points in
/// written order.
///
/// Stored as one boxed run of numbers holding only what the triangle has
/// (points, then normals, then uvs): an imported mesh is a million of them,
/// mostly flat, and a flat one takes 72 bytes instead of the 208 of three
/// inline arrays with two options.
#[derive(Clone, PartialEq)]
pub struct Triangle {
    /// 9 numbers (points), 15 (points, uvs), 18 (points, normals) or 24
    /// (points, normals, uvs).
    data: Box<[f64]>,
}

impl Triangle {
    pub fn new(
        points: [DVec3; 3],
        normals: Option<[DVec3; 3]>,
        uvs: Option<[DVec2; 3]>,
    ) -> Triangle {
        let len = 9 + normals.map_or(0, |_| 9) + uvs.map_or(0, |_| 6);
        let mut data = Vec::with_capacity(len);
        data.extend(points.iter().flat_map(|p| p.to_array()));
        if let Some(n) = normals {
            data.extend(n.iter().flat_map(|p| p.to_array()));
        }
        if let Some(t) = uvs {
            data.extend(t.iter().flat_map(|p| p.to_array()));
        }
        Triangle {
            data: data.into_boxed_slice(),
        }
    }

    /// A flat triangle.
    pub fn flat(points: [DVec3; 3]) -> Triangle {
        Triangle::new(points, None, None)
    }

    fn vec3s(&self, at: usize) -> [DVec3; 3] {
        let d = &self.data[at..at + 9];
        [
            DVec3::new(d[0], d[1], d[2]),
            DVec3::new(d[3], d[4], d[5]),
            DVec3::new(d[6], d[7], d[8]),
        ]
    }

    pub fn points(&self) -> [DVec3; 3] {
        self.vec3s(0)
    }

    /// The vertex normals of a Phong triangle.
    pub fn normals(&self) -> Option<[DVec3; 3]> {
        self.has_normals().then(|| self.vec3s(9))
    }

    pub fn has_normals(&self) -> bool {
        self.data.len() >= 18
    }

    /// The vertex uvs of a `triangleuv`.
    pub fn uvs(&self) -> Option<[DVec2; 3]> {
        if !self.has_uvs() {
            return None;
        }
        let d = &self.data[self.data.len() - 6..];
        Some([
            DVec2::new(d[0], d[1]),
            DVec2::new(d[2], d[3]),
            DVec2::new(d[4], d[5]),
        ])
    }

    pub fn has_uvs(&self) -> bool {
        matches!(self.data.len(), 15 | 24)
    }

    /// Replaces the vertex normals of a Phong triangle; `false` (and
    /// nothing changed) for a triangle without them.
    pub fn set_normals(&mut self, normals: [DVec3; 3]) -> bool {
        if !self.has_normals() {
            return false;
        }
        for (k, n) in normals.iter().enumerate() {
            self.data[9 + 3 * k..12 + 3 * k].copy_from_slice(&n.to_array());
        }
        true
    }
}

impl std::fmt::Debug for Triangle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Triangle")
            .field("points", &self.points())
            .field("normals", &self.normals())
            .field("uvs", &self.uvs())
            .finish()
    }
}

/// Serialized as it reads: `points`, and `normals` and `uvs` when present.
impl Serialize for Triangle {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Fields {
            points: [DVec3; 3],
            #[serde(skip_serializing_if = "Option::is_none")]
            normals: Option<[DVec3; 3]>,
            #[serde(skip_serializing_if = "Option::is_none")]
            uvs: Option<[DVec2; 3]>,
        }
        Fields {
            points: self.points(),
            normals: self.normals(),
            uvs: self.uvs(),
        }
        .serialize(s)
    }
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
    Triangle(Triangle),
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
            NodeKind::Triangle(t) if t.has_uvs() => "triangleuv",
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

    #[test]
    fn triangle_keeps_what_it_was_given() {
        let p = [DVec3::X, DVec3::Y, DVec3::new(0.5, -1.0, 2.0)];
        let n = [DVec3::Z, DVec3::new(0.0, 0.6, 0.8), -DVec3::Z];
        let t = [DVec2::ZERO, DVec2::new(0.25, 1.5), DVec2::Y];
        for normals in [None, Some(n)] {
            for uvs in [None, Some(t)] {
                let mut tri = Triangle::new(p, normals, uvs);
                assert_eq!(tri.points(), p);
                assert_eq!(tri.normals(), normals);
                assert_eq!(tri.uvs(), uvs);
                assert_eq!(tri.has_normals(), normals.is_some());
                assert_eq!(tri.has_uvs(), uvs.is_some());
                let flipped = n.map(|v| -v);
                assert_eq!(tri.set_normals(flipped), normals.is_some());
                assert_eq!(tri.normals(), normals.map(|_| flipped));
                assert_eq!(tri.points(), p);
                assert_eq!(tri.uvs(), uvs);
            }
        }
        assert_eq!(std::mem::size_of_val(&*Triangle::flat(p).data), 72);
    }
}
