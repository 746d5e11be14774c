//! The one place that talks to the C++ Manifold library (through the raw C
//! API of `luacad-manifold-sys`, which vendors Manifold 3.4.0).
//!
//! This is the only `unsafe` code of the project. Every handle is owned by
//! a Rust value and freed by its `Drop`; every pointer handed to the C API
//! points into a live Rust buffer of the length the call reads; lengths
//! are read back from the library before copying out.
//!
//! Vertex properties sent to Manifold: position (3), normal (3), uv (2) and
//! a provenance tag (1: an index into the caller's source table, constant
//! over each triangle, so interpolation keeps it). Normals are the first
//! property after the position (`normalIdx` 0 of `GetMeshGL64` counts from
//! there: measured, 3 would name the uv channels), which lets Manifold flip
//! them on faces that a difference turns inside out.

#![allow(unsafe_code)]

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use luacad_manifold_sys as sys;

use super::{BoolOp, CsgKernel, Status};
use crate::proc::mesh::{Mesh, Provenance};

const NPROP: usize = 9;

/// A Manifold solid owned by Rust.
pub struct ManifoldSolid {
    ptr: *mut sys::ManifoldManifold,
}

impl Drop for ManifoldSolid {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from `manifold_alloc_manifold` and was built in
        // place by a constructor of the C API; it is freed exactly once.
        unsafe { sys::manifold_delete_manifold(self.ptr) }
    }
}

/// A MeshGL64 owned by Rust.
struct MeshGl {
    ptr: *mut sys::ManifoldMeshGL64,
}

impl Drop for MeshGl {
    fn drop(&mut self) {
        // SAFETY: allocated by `manifold_alloc_meshgl64`, constructed in
        // place, freed once.
        unsafe { sys::manifold_delete_meshgl64(self.ptr) }
    }
}

/// The Manifold kernel (stateless; Manifold keeps its own global ids).
#[derive(Clone, Copy, Debug, Default)]
pub struct ManifoldKernel;

fn status_of(e: sys::ManifoldError) -> Status {
    match e {
        sys::ManifoldError_MANIFOLD_NO_ERROR => Status::NoError,
        sys::ManifoldError_MANIFOLD_NON_FINITE_VERTEX => Status::NonFiniteVertex,
        sys::ManifoldError_MANIFOLD_NOT_MANIFOLD => Status::NotManifold,
        sys::ManifoldError_MANIFOLD_VERTEX_INDEX_OUT_OF_BOUNDS => Status::VertexOutOfBounds,
        sys::ManifoldError_MANIFOLD_RESULT_TOO_LARGE => Status::ResultTooLarge,
        other => Status::Other(other as i32),
    }
}

/// Raw input of one solid: interleaved properties and triangle indices,
/// plus merge pairs for vertices at the same position.
pub struct RawMesh {
    pub props: Vec<f64>,
    pub tris: Vec<u64>,
    pub merge_from: Vec<u64>,
    pub merge_to: Vec<u64>,
}

impl RawMesh {
    /// From a mesh: one property vertex per (vertex, source) pair, merged
    /// with every other vertex at a bit-identical position.
    pub fn from_mesh(mesh: &Mesh) -> RawMesh {
        let weld = mesh.weld();
        let mut props = Vec::with_capacity(mesh.positions.len() * NPROP);
        let mut tris = Vec::with_capacity(mesh.triangles.len() * 3);
        let mut slot: HashMap<(u32, u32), u64> = HashMap::with_capacity(mesh.positions.len());
        // The first property vertex made for each welded position.
        let mut canonical: HashMap<u32, u64> = HashMap::with_capacity(mesh.positions.len());
        let (mut merge_from, mut merge_to) = (Vec::new(), Vec::new());
        for (t, &src) in mesh.triangles.iter().zip(&mesh.tri_source) {
            for &v in t {
                let id = *slot.entry((v, src)).or_insert_with(|| {
                    let i = (props.len() / NPROP) as u64;
                    let (p, n, uv) = (
                        mesh.positions[v as usize],
                        mesh.normals[v as usize],
                        mesh.uvs[v as usize],
                    );
                    props.extend_from_slice(&[p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y]);
                    props.push(src as f64);
                    let w = weld[v as usize];
                    match canonical.get(&w) {
                        Some(&c) => {
                            merge_from.push(i);
                            merge_to.push(c);
                        }
                        None => {
                            canonical.insert(w, i);
                        }
                    }
                    i
                });
                tris.push(id);
            }
        }
        RawMesh {
            props,
            tris,
            merge_from,
            merge_to,
        }
    }
}

impl ManifoldSolid {
    /// Builds a solid from raw arrays (Manifold checks them; see
    /// [`ManifoldSolid::status`]).
    pub fn from_raw(raw: &mut RawMesh) -> ManifoldSolid {
        let n_verts = raw.props.len() / NPROP;
        let n_tris = raw.tris.len() / 3;
        let mut options = sys::ManifoldMeshGL64Options {
            run_indices: std::ptr::null_mut(),
            run_indices_length: 0,
            run_original_ids: std::ptr::null_mut(),
            run_original_ids_length: 0,
            merge_from_vert: if raw.merge_from.is_empty() {
                std::ptr::null_mut()
            } else {
                raw.merge_from.as_mut_ptr()
            },
            merge_to_vert: if raw.merge_to.is_empty() {
                std::ptr::null_mut()
            } else {
                raw.merge_to.as_mut_ptr()
            },
            merge_verts_length: raw.merge_from.len().min(raw.merge_to.len()),
            halfedge_tangents: std::ptr::null_mut(),
        };
        // SAFETY: the MeshGL64 constructor copies `n_verts * NPROP` doubles
        // from `props`, `n_tris * 3` indices from `tris` and
        // `merge_verts_length` entries from each merge array; all are live
        // Rust buffers at least that long. Empty buffers are never read (0
        // lengths). The mesh is freed by `MeshGl::drop` after the Manifold
        // constructor has copied it.
        unsafe {
            let mem = sys::manifold_alloc_meshgl64();
            let gl = MeshGl {
                ptr: sys::manifold_meshgl64_w_options(
                    mem as *mut _,
                    raw.props.as_mut_ptr(),
                    n_verts,
                    NPROP,
                    raw.tris.as_mut_ptr(),
                    n_tris,
                    &mut options,
                ),
            };
            let mm = sys::manifold_alloc_manifold();
            ManifoldSolid {
                ptr: sys::manifold_of_meshgl64(mm as *mut _, gl.ptr),
            }
        }
    }

    pub fn status(&self) -> Status {
        // SAFETY: `ptr` is a live Manifold.
        status_of(unsafe { sys::manifold_status(self.ptr) })
    }

    pub fn volume(&self) -> f64 {
        // SAFETY: `ptr` is a live Manifold.
        unsafe { sys::manifold_volume(self.ptr) }
    }

    pub fn genus(&self) -> i32 {
        // SAFETY: `ptr` is a live Manifold.
        unsafe { sys::manifold_genus(self.ptr) }
    }

    pub fn triangle_count(&self) -> usize {
        // SAFETY: `ptr` is a live Manifold.
        unsafe { sys::manifold_num_tri(self.ptr) }
    }

    pub fn is_empty(&self) -> bool {
        // SAFETY: `ptr` is a live Manifold.
        unsafe { sys::manifold_is_empty(self.ptr) != 0 }
    }

    pub fn boolean(&self, other: &ManifoldSolid, op: BoolOp) -> ManifoldSolid {
        let op = match op {
            BoolOp::Union => sys::ManifoldOpType_MANIFOLD_ADD,
            BoolOp::Difference => sys::ManifoldOpType_MANIFOLD_SUBTRACT,
            BoolOp::Intersect => sys::ManifoldOpType_MANIFOLD_INTERSECT,
        };
        // SAFETY: both operands are live; the result is built in freshly
        // allocated memory and owned by the returned value.
        unsafe {
            let mem = sys::manifold_alloc_manifold();
            ManifoldSolid {
                ptr: sys::manifold_boolean(mem as *mut _, self.ptr, other.ptr, op),
            }
        }
    }

    /// The triangles, with normals (flipped where Manifold turned faces)
    /// and the provenance tags given at construction.
    pub fn raw_output(&self) -> (Vec<f64>, usize, Vec<u64>) {
        // SAFETY: the MeshGL64 is built from a live Manifold; each copy-out
        // call writes exactly the length reported by the matching `_length`
        // function into a Rust buffer of that length.
        unsafe {
            let mem = sys::manifold_alloc_meshgl64();
            let gl = MeshGl {
                ptr: sys::manifold_get_meshgl64_w_normals(mem as *mut _, self.ptr, 0),
            };
            let nprop = sys::manifold_meshgl64_num_prop(gl.ptr);
            let plen = sys::manifold_meshgl64_vert_properties_length(gl.ptr);
            let tlen = sys::manifold_meshgl64_tri_length(gl.ptr);
            let mut props = vec![0.0f64; plen];
            let mut tris = vec![0u64; tlen];
            if plen > 0 {
                sys::manifold_meshgl64_vert_properties(props.as_mut_ptr() as *mut _, gl.ptr);
            }
            if tlen > 0 {
                sys::manifold_meshgl64_tri_verts(tris.as_mut_ptr() as *mut _, gl.ptr);
            }
            (props, nprop, tris)
        }
    }
}

impl CsgKernel for ManifoldKernel {
    type Solid = ManifoldSolid;

    fn name(&self) -> &'static str {
        "Manifold 3.4.0"
    }

    fn solid(&self, mesh: &Mesh) -> ManifoldSolid {
        ManifoldSolid::from_raw(&mut RawMesh::from_mesh(mesh))
    }

    fn status(&self, s: &ManifoldSolid) -> Status {
        s.status()
    }

    fn volume(&self, s: &ManifoldSolid) -> f64 {
        s.volume()
    }

    fn genus(&self, s: &ManifoldSolid) -> i32 {
        s.genus()
    }

    fn boolean(&self, a: &ManifoldSolid, b: &ManifoldSolid, op: BoolOp) -> ManifoldSolid {
        a.boolean(b, op)
    }

    fn to_mesh(&self, s: &ManifoldSolid, sources: &[Provenance]) -> Mesh {
        let (props, nprop, tris) = s.raw_output();
        let mut mesh = Mesh {
            sources: sources.to_vec(),
            ..Mesh::default()
        };
        if nprop < NPROP {
            // Only positions came back (an empty or degenerate result).
            for p in props.chunks_exact(nprop.max(3)) {
                mesh.vertex(DVec3::new(p[0], p[1], p[2]), DVec3::Z, DVec2::ZERO);
            }
            for t in tris.chunks_exact(3) {
                mesh.triangles.push([t[0] as u32, t[1] as u32, t[2] as u32]);
                mesh.tri_source.push(0);
            }
            if mesh.sources.is_empty() && !mesh.triangles.is_empty() {
                mesh.triangles.clear();
                mesh.tri_source.clear();
            }
            return mesh;
        }
        let mut tags = Vec::with_capacity(props.len() / nprop);
        for p in props.chunks_exact(nprop) {
            mesh.vertex(
                DVec3::new(p[0], p[1], p[2]),
                DVec3::new(p[3], p[4], p[5]).normalize_or_zero(),
                DVec2::new(p[6], p[7]),
            );
            tags.push(p[8].round().max(0.0) as u32);
        }
        let last = sources.len().saturating_sub(1) as u32;
        for t in tris.chunks_exact(3) {
            let tri = [t[0] as u32, t[1] as u32, t[2] as u32];
            mesh.triangles.push(tri);
            mesh.tri_source.push(tags[tri[0] as usize].min(last));
        }
        mesh
    }
}
