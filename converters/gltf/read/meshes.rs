//! The glTF reader's meshes: each mesh becomes a named object of
//! triangles, its primitives read through their accessors.

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use gltf::mesh::Mode;

use super::GltfReader;
use crate::converters::import::{aggregate, apply_textures, define_object, push_node};
use crate::diagnostic::{codes, Diagnostic};
use crate::proc::mesh::Aabb;
use crate::scene::geometry::Triangle;
use crate::scene::transform::normalize_like_reference;
use crate::scene::{
    Aggregate, AggregateKind, Binding, NodeId, NodeKind, ObjectId, Scene, SurfaceId,
};
use crate::span::Span;

/// What [`GltfReader::read_primitive`] reads of a triangle primitive.
struct PrimitiveData {
    /// The primitive's place in the JSON (`meshes[i].primitives[j]`).
    at: String,
    triangles: Vec<[u32; 3]>,
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    uvs: Option<Vec<DVec2>>,
    surface: SurfaceId,
}

impl GltfReader<'_> {
    /// The named object of a mesh, built on first use.
    pub(super) fn mesh_object(
        &mut self,
        scene: &mut Scene,
        buffers: &[Option<Vec<u8>>],
        mesh: &gltf::Mesh,
    ) -> Option<ObjectId> {
        if let Some(o) = self.mesh_objects.get(&mesh.index()) {
            return *o;
        }
        let mut members = Vec::new();
        let mut bounds = Aabb::default();
        for prim in mesh.primitives() {
            let Some(data) = self.read_primitive(scene, buffers, mesh, &prim) else {
                continue;
            };
            self.push_triangles(scene, mesh, &prim, &data, &mut members, &mut bounds);
        }
        let mut without_uv = HashMap::new();
        let members = apply_textures(
            scene,
            members,
            &self.textures,
            self.grid_threshold,
            &mut without_uv,
        );
        self.report_untextured(scene, mesh, without_uv);
        let object = if members.is_empty() {
            None
        } else {
            Some(self.mesh_root(scene, mesh, members, &bounds))
        };
        self.mesh_objects.insert(mesh.index(), object);
        object
    }

    /// The vertices, indices and material of a triangle primitive, or
    /// `None` (reported) for points, lines and primitives whose data
    /// cannot be read.
    fn read_primitive(
        &mut self,
        scene: &mut Scene,
        buffers: &[Option<Vec<u8>>],
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
    ) -> Option<PrimitiveData> {
        let at = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
        let mode = prim.mode();
        if matches!(
            mode,
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
        ) {
            if !self.dropped_modes.contains(&mode) {
                self.dropped_modes.push(mode);
                self.places.report(
                    self.pending,
                    Diagnostic::new(
                        codes::MESH_ELEMENT_DROPPED,
                        format!(
                            "primitives of mode {mode:?} (first in mesh {}{}) are not carried over: rayshade has no points or lines",
                            mesh.index(),
                            mesh.name().map(|s| format!(" `{s}`")).unwrap_or_default()
                        ),
                    ),
                    &format!("{at}.mode"),
                    "points or lines",
                );
            }
            return None;
        }
        let Some(position_accessor) = prim.get(&gltf::Semantic::Positions) else {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::INVALID_MESH_FILE,
                    format!(
                        "primitive {} of mesh {} has no POSITION attribute; it is left out",
                        prim.index(),
                        mesh.index()
                    ),
                ),
                &format!("{at}.attributes"),
                "no POSITION here",
            );
            return None;
        };
        if !self.readable(&position_accessor, buffers, &at, "POSITION") {
            return None;
        }
        let index_accessor = prim.indices();
        if let Some(acc) = &index_accessor {
            if !self.readable(acc, buffers, &at, "indices") {
                return None;
            }
        }
        let normal_accessor = prim
            .get(&gltf::Semantic::Normals)
            .filter(|acc| self.readable(acc, buffers, &at, "NORMAL"));
        let uv_accessor = prim
            .get(&gltf::Semantic::TexCoords(0))
            .filter(|acc| self.readable(acc, buffers, &at, "TEXCOORD_0"));
        let surface = self.material(scene, prim.material(), buffers);
        let reader = prim.reader(|b| buffers.get(b.index()).and_then(|v| v.as_deref()));
        let Some(positions) = reader.read_positions() else {
            self.unreadable(&at, "POSITION");
            return None;
        };
        let positions: Vec<DVec3> = positions.map(|p| DVec3::from(p.map(f64::from))).collect();
        let normals: Option<Vec<DVec3>> = match normal_accessor {
            None => None,
            Some(_) => match reader.read_normals() {
                Some(n) => Some(n.map(|p| DVec3::from(p.map(f64::from))).collect()),
                None => {
                    self.unreadable(&at, "NORMAL");
                    None
                }
            },
        };
        // glTF's v runs down the image; rayshade's up.
        let uvs: Option<Vec<DVec2>> = match uv_accessor {
            None => None,
            Some(_) => match reader.read_tex_coords(0) {
                Some(t) => Some(
                    t.into_f32()
                        .map(|[u, v]| DVec2::new(f64::from(u), 1.0 - f64::from(v)))
                        .collect(),
                ),
                None => {
                    self.unreadable(&at, "TEXCOORD_0");
                    None
                }
            },
        };
        let indices: Vec<u32> = match (&index_accessor, reader.read_indices()) {
            (_, Some(i)) => i.into_u32().collect(),
            (None, None) => (0..positions.len() as u32).collect(),
            (Some(_), None) => {
                self.unreadable(&at, "indices");
                return None;
            }
        };
        Some(PrimitiveData {
            at,
            triangles: assemble(mode, &indices),
            positions,
            normals,
            uvs,
            surface,
        })
    }

    /// The triangles of a primitive as nodes (in `members`, their points
    /// in `bounds`), leaving out and reporting those with an index past
    /// the last vertex and those of no area.
    fn push_triangles(
        &mut self,
        scene: &mut Scene,
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
        data: &PrimitiveData,
        members: &mut Vec<NodeId>,
        bounds: &mut Aabb,
    ) {
        let PrimitiveData {
            at,
            triangles,
            positions,
            normals,
            uvs,
            surface,
        } = data;
        let mut bad_index = 0usize;
        let mut degenerate = 0usize;
        for &t in triangles {
            if t.iter().any(|&i| i as usize >= positions.len()) {
                bad_index += 1;
                continue;
            }
            let p = t.map(|i| positions[i as usize]);
            let (n, len) = normalize_like_reference((p[1] - p[0]).cross(p[2] - p[1]));
            if len == 0.0 {
                degenerate += 1;
                continue;
            }
            let normals = normals.as_ref().map(|ns| {
                t.map(|i| {
                    let v = ns.get(i as usize).copied().unwrap_or(n);
                    if v == DVec3::ZERO || !v.is_finite() {
                        n
                    } else {
                        v
                    }
                })
            });
            let uvs = uvs
                .as_ref()
                .map(|us| t.map(|i| us.get(i as usize).copied().unwrap_or(DVec2::ZERO)));
            // rayshade's triangleuv needs normals: the face's own.
            let normals = match (normals, uvs) {
                (None, Some(_)) => Some([n; 3]),
                (x, _) => x,
            };
            p.iter().for_each(|&q| bounds.add(q));
            members.push(push_node(
                scene,
                NodeKind::Triangle(Triangle::new(p, normals, uvs)),
                Binding::Explicit(*surface),
                Span::default(),
            ));
        }
        if bad_index > 0 {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::MESH_INDEX,
                    format!(
                        "{bad_index} triangle(s) of primitive {} of mesh {} refer to vertices that do not exist (it has {}); they are left out",
                        prim.index(),
                        mesh.index(),
                        positions.len()
                    ),
                ),
                &format!("{at}.indices"),
                "indices past the last vertex",
            );
        }
        if degenerate > 0 {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::DEGENERATE_FACE,
                    format!(
                        "{degenerate} triangle(s) of primitive {} of mesh {} have no area; they are left out",
                        prim.index(),
                        mesh.index()
                    ),
                )
                .with_severity(crate::diagnostic::Severity::Info),
                at,
                "in this primitive",
            );
        }
    }

    /// Names the surfaces whose texture could not be applied to some of
    /// the mesh's triangles (they have no texture coordinates).
    fn report_untextured(
        &mut self,
        scene: &Scene,
        mesh: &gltf::Mesh,
        without_uv: HashMap<SurfaceId, usize>,
    ) {
        let mut without_uv: Vec<(SurfaceId, usize)> = without_uv.into_iter().collect();
        without_uv.sort();
        for (surface, count) in without_uv {
            let name = scene.surfaces[surface.0 as usize].name.clone();
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::MESH_ELEMENT_DROPPED,
                    format!(
                        "{count} triangle(s) of mesh {} have material `{}`, which has a texture, but no TEXCOORD_0: the texture is not applied to them",
                        mesh.index(),
                        name.as_deref().unwrap_or("?")
                    ),
                ),
                &format!("meshes[{}]", mesh.index()),
                "no texture coordinates",
            );
        }
    }

    /// The named object of a mesh's triangles.
    fn mesh_root(
        &mut self,
        scene: &mut Scene,
        mesh: &gltf::Mesh,
        members: Vec<NodeId>,
        bounds: &Aabb,
    ) -> ObjectId {
        let root = aggregate(
            scene,
            members,
            bounds,
            self.grid_threshold,
            Binding::None,
            Span::default(),
        );
        // An object must be an aggregate to be instanced with its own
        // transform in some readers; a single triangle is wrapped.
        let root = if scene.node(root).kind.as_aggregate().is_none() {
            push_node(
                scene,
                NodeKind::Aggregate(Box::new(Aggregate {
                    kind: AggregateKind::List,
                    children: vec![root],
                    end_span: Span::default(),
                })),
                Binding::None,
                Span::default(),
            )
        } else {
            root
        };
        let name = self
            .object_names
            .name(mesh.name().unwrap_or(""), &format!("mesh{}", mesh.index()));
        define_object(scene, name, root, Span::default())
    }
}

/// Triangles of a primitive by its mode; strips alternate their winding so
/// every triangle keeps the strip's orientation.
fn assemble(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::Triangles => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        Mode::TriangleStrip => (2..idx.len())
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..idx.len())
            .map(|i| [idx[0], idx[i - 1], idx[i]])
            .collect(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_keep_their_winding() {
        let t = assemble(Mode::TriangleStrip, &[0, 1, 2, 3, 4]);
        assert_eq!(t, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]);
        let f = assemble(Mode::TriangleFan, &[0, 1, 2, 3]);
        assert_eq!(f, vec![[0, 1, 2], [0, 2, 3]]);
    }
}
