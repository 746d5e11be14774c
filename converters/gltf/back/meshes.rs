//! The meshes and accessors pass: every mesh of the mesh scene once, a
//! primitive per material. What is written is what is used, once:
//!
//! * `TEXCOORD_0` only for a primitive whose material samples a texture
//!   (a baked one): rayshade's uvs mean nothing to a client otherwise;
//! * a vertex per distinct record (position, normal and, when written, uv,
//!   as f32, −0 as 0): a seam or a pole of a smooth mesh is one vertex, a
//!   box's corner one per normal, all at bit-identical positions, so that
//!   welding by exact position closes every closed mesh;
//! * an accessor per distinct content (the one unit sphere of several
//!   materials is stored once, the normals of equal boxes once), and a
//!   mesh per distinct list of primitives;
//! * three views in all, each holding every accessor of a kind: the vec3
//!   attributes (positions and normals, written straight into the buffer),
//!   the uvs, the indices (a view per accessor was most of a small file's
//!   JSON).

use std::collections::{BTreeMap, HashMap};
use std::hash::{BuildHasher, Hash, Hasher};

use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::buffer::Target;
use json::mesh::Semantic;
use json::validation::{Checked, USize64};

use super::{f3, Doc};
use crate::proc::mesh::Mesh;
use crate::proc::scene_mesh::MeshScene;

/// What an accessor holds: equal bytes of different kinds are different
/// accessors (a position has bounds, a normal none).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Kind {
    Position,
    Normal,
    Uv,
    Indices16,
    Indices32,
}

/// One view holding every accessor of some kinds, placed in the buffer and
/// sized when the pass ends.
struct Pool {
    /// Its bytes, or `None` for the pool written straight into the
    /// document's buffer from `start` on.
    data: Option<Vec<u8>>,
    start: usize,
    stride: Option<usize>,
    target: Target,
    view: Option<json::Index<json::buffer::View>>,
    /// (kind, hash of the bytes) → (offset in the pool, length, accessor).
    seen: HashMap<(Kind, u64), Vec<Stored>>,
}

/// An accessor written into a pool: its offset, its length, its index.
type Stored = (usize, usize, json::Index<json::Accessor>);

impl Pool {
    fn new(data: Option<Vec<u8>>, start: usize, stride: Option<usize>, target: Target) -> Pool {
        Pool {
            data,
            start,
            stride,
            target,
            view: None,
            seen: HashMap::new(),
        }
    }

    /// Adds an accessor of `count` elements whose bytes `fill` appends:
    /// an earlier accessor with the same bytes (and these are taken back
    /// out), or a new one at a 4-aligned offset of the pool.
    #[allow(clippy::too_many_arguments)]
    fn accessor(
        &mut self,
        doc: &mut Doc,
        kind: Kind,
        count: usize,
        component: ComponentType,
        ty: Type,
        bounds: Option<([f32; 3], [f32; 3])>,
        fill: impl FnOnce(&mut Vec<u8>),
    ) -> json::Index<json::Accessor> {
        let base = self.start;
        let data = match &mut self.data {
            Some(d) => d,
            None => &mut doc.bin.data,
        };
        while (data.len() - base) % 4 != 0 {
            data.push(0);
        }
        let at = data.len();
        fill(data);
        let len = data.len() - at;
        let mut hasher = rustc_hash::FxHasher::default();
        data[at..].hash(&mut hasher);
        let key = (kind, hasher.finish());
        let same = self.seen.get(&key).and_then(|candidates| {
            candidates
                .iter()
                .find(|(o, l, _)| *l == len && data[base + o..base + o + l] == data[at..])
                .map(|c| c.2)
        });
        if let Some(accessor) = same {
            data.truncate(at);
            return accessor;
        }
        let view = *self.view.get_or_insert_with(|| {
            doc.root.push(json::buffer::View {
                buffer: json::Index::new(0),
                byte_length: USize64(0),
                byte_offset: None,
                byte_stride: self.stride.map(json::buffer::Stride),
                name: None,
                target: Some(Checked::Valid(self.target)),
                extensions: None,
                extras: None,
            })
        });
        let offset = at - base;
        let accessor = doc.push_accessor(
            view,
            count,
            component,
            ty,
            bounds.map(|b| serde_json::json!(b.0)),
            bounds.map(|b| serde_json::json!(b.1)),
        );
        if offset > 0 {
            doc.root.accessors[accessor.value()].byte_offset = Some(USize64(offset as u64));
        }
        self.seen
            .entry(key)
            .or_default()
            .push((offset, len, accessor));
        accessor
    }

    /// Places the pool's bytes (after the buffer's, for a staged pool) and
    /// sizes its view.
    fn finish(self, doc: &mut Doc) {
        let Some(view) = self.view else { return };
        let (start, len) = match self.data {
            Some(d) => {
                doc.bin.align();
                let start = doc.bin.data.len();
                doc.bin.data.extend_from_slice(&d);
                (start, d.len())
            }
            None => (self.start, doc.bin.data.len() - self.start),
        };
        let v = &mut doc.root.buffer_views[view.value()];
        v.byte_offset = Some(USize64(start as u64));
        v.byte_length = USize64(len as u64);
    }
}

/// The three pools of the pass.
struct Pools {
    vec3: Pool,
    uv: Pool,
    indices: Pool,
}

/// Appends little-endian f32 values.
fn put_f32(out: &mut Vec<u8>, values: impl Iterator<Item = u32>) {
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// Appends indices as little-endian `u16` or `u32` (`W` bytes each): the
/// buffer grown once and written in place.
fn put_indices<const W: usize>(out: &mut Vec<u8>, indices: &[u32]) {
    let start = out.len();
    out.resize(start + indices.len() * W, 0);
    for (to, &i) in out[start..].chunks_exact_mut(W).zip(indices) {
        to.copy_from_slice(&i.to_le_bytes()[..W]);
    }
}

/// Writes the meshes; the result has, for each mesh of `ms`, its glTF
/// mesh, or `None` when it draws nothing.
pub(super) fn write_meshes(
    doc: &mut Doc,
    ms: &MeshScene,
    material_index: &HashMap<u32, json::Index<json::Material>>,
) -> Vec<Option<json::Index<json::Mesh>>> {
    doc.bin.align();
    let start = doc.bin.data.len();
    let mut pools = Pools {
        // Most of the data: straight into the buffer, no copy.
        vec3: Pool::new(None, start, Some(12), Target::ArrayBuffer),
        uv: Pool::new(Some(Vec::new()), 0, Some(8), Target::ArrayBuffer),
        indices: Pool::new(Some(Vec::new()), 0, None, Target::ElementArrayBuffer),
    };
    // Meshes by their primitives (attribute and index accessors and
    // material): equal ones are one mesh.
    let mut meshes: HashMap<Vec<PrimitiveKey>, json::Index<json::Mesh>> = HashMap::new();
    let mut mesh_index = Vec::with_capacity(ms.meshes.len());
    for sm in &ms.meshes {
        let m = &sm.mesh;
        if m.triangles.is_empty() {
            mesh_index.push(None);
            continue;
        }
        // Triangles grouped by material, in first-seen order.
        let mut groups: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for (ti, &s) in m.tri_source.iter().enumerate() {
            groups
                .entry(m.sources[s as usize].material)
                .or_default()
                .push(ti);
        }
        let primitives: Vec<json::mesh::Primitive> = groups
            .into_iter()
            .filter_map(|(mat, tris)| {
                let material = material_index.get(&mat).copied();
                let uvs = material.is_some_and(|i| samples_texture(doc, i));
                write_primitive(doc, &mut pools, m, &tris, material, uvs)
            })
            .collect();
        if primitives.is_empty() {
            mesh_index.push(None);
            continue;
        }
        let key: Vec<PrimitiveKey> = primitives.iter().map(primitive_key).collect();
        if let Some(&same) = meshes.get(&key) {
            mesh_index.push(Some(same));
            continue;
        }
        let index = doc.root.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some(sm.name.clone()),
            primitives,
            weights: None,
        });
        meshes.insert(key, index);
        mesh_index.push(Some(index));
    }
    pools.vec3.finish(doc);
    pools.uv.finish(doc);
    pools.indices.finish(doc);
    mesh_index
}

/// A primitive's accessors (by semantic) and material, by index.
type PrimitiveKey = (Vec<(String, u32)>, Option<u32>, Option<u32>);

fn primitive_key(p: &json::mesh::Primitive) -> PrimitiveKey {
    (
        p.attributes
            .iter()
            .map(|(k, v)| (format!("{k:?}"), v.value() as u32))
            .collect(),
        p.indices.map(|i| i.value() as u32),
        p.material.map(|i| i.value() as u32),
    )
}

/// Whether a material samples a texture (any `…Texture` of it or of its
/// extensions): then its primitives need their uvs.
fn samples_texture(doc: &Doc, material: json::Index<json::Material>) -> bool {
    fn has_texture(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Object(o) => o
                .iter()
                .any(|(k, v)| (k.ends_with("Texture") && !v.is_null()) || has_texture(v)),
            serde_json::Value::Array(a) => a.iter().any(has_texture),
            _ => false,
        }
    }
    doc.root
        .materials
        .get(material.value())
        .and_then(|m| serde_json::to_value(m).ok())
        .is_some_and(|v| has_texture(&v))
}

/// The f32 bits of a value, −0 as 0 (the same point: exact welding and
/// the vertex records must not tell them apart).
fn bits<const N: usize>(v: [f32; N]) -> [u32; N] {
    v.map(|x| (x + 0.0).to_bits())
}

/// One primitive: the triangles `tris` of `m` over their distinct vertex
/// records, numbered from 0; `None` when none of them has an area.
fn write_primitive(
    doc: &mut Doc,
    pools: &mut Pools,
    m: &Mesh,
    tris: &[usize],
    material: Option<json::Index<json::Material>>,
    uvs: bool,
) -> Option<json::mesh::Primitive> {
    // The mesh's vertices in the order first used (k), and their records.
    let mut k_of = vec![u32::MAX; m.positions.len()];
    let mut records: Vec<[u32; 8]> = Vec::new();
    let mut indices: Vec<u32> = Vec::with_capacity(tris.len() * 3);
    for &ti in tris {
        let t = m.triangles[ti];
        // Zero-area triangles draw nothing and trouble validators: left
        // out.
        let [a, b, c] = t.map(|i| m.positions[i as usize].as_vec3());
        if (b - a).cross(c - a).length_squared() == 0.0 {
            continue;
        }
        for v in t {
            let v = v as usize;
            if k_of[v] == u32::MAX {
                k_of[v] = records.len() as u32;
                records.push(vertex_record(m, v, uvs));
            }
            indices.push(k_of[v]);
        }
    }
    let (records, number) = distinct_records(records);
    for i in &mut indices {
        *i = number[*i as usize];
    }
    if indices.is_empty() {
        return None;
    }
    let n = records.len();
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for r in &records {
        for a in 0..3 {
            lo[a] = lo[a].min(f32::from_bits(r[a]));
            hi[a] = hi[a].max(f32::from_bits(r[a]));
        }
    }
    let field = |range: std::ops::Range<usize>| {
        let records = &records;
        move |out: &mut Vec<u8>| {
            out.reserve(n * range.len() * 4);
            put_f32(
                out,
                records
                    .iter()
                    .flat_map(|r| r[range.clone()].iter().copied()),
            );
        }
    };
    let mut attributes = BTreeMap::new();
    let (f32s, vec3) = (ComponentType::F32, Type::Vec3);
    let position = pools.vec3.accessor(
        doc,
        Kind::Position,
        n,
        f32s,
        vec3,
        Some((lo, hi)),
        field(0..3),
    );
    attributes.insert(Checked::Valid(Semantic::Positions), position);
    let normal = pools
        .vec3
        .accessor(doc, Kind::Normal, n, f32s, vec3, None, field(3..6));
    attributes.insert(Checked::Valid(Semantic::Normals), normal);
    if uvs {
        let uv = pools
            .uv
            .accessor(doc, Kind::Uv, n, f32s, Type::Vec2, None, field(6..8));
        attributes.insert(Checked::Valid(Semantic::TexCoords(0)), uv);
    }
    let indices = if n <= u16::MAX as usize {
        let fill = |out: &mut Vec<u8>| put_indices::<2>(out, &indices);
        let c = ComponentType::U16;
        pools.indices.accessor(
            doc,
            Kind::Indices16,
            indices.len(),
            c,
            Type::Scalar,
            None,
            fill,
        )
    } else {
        let fill = |out: &mut Vec<u8>| put_indices::<4>(out, &indices);
        let c = ComponentType::U32;
        pools.indices.accessor(
            doc,
            Kind::Indices32,
            indices.len(),
            c,
            Type::Scalar,
            None,
            fill,
        )
    };
    Some(json::mesh::Primitive {
        attributes,
        extensions: None,
        extras: None,
        indices: Some(indices),
        material,
        mode: Checked::Valid(json::mesh::Mode::Triangles),
        targets: None,
    })
}

/// The distinct records of `records`, in the order first found, and the
/// number of each record among them. Found by sorting (hash, place) pairs,
/// not through a hash table: a large mesh's table lookups were most of
/// the pass, in cache misses.
fn distinct_records(mut records: Vec<[u32; 8]>) -> (Vec<[u32; 8]>, Vec<u32>) {
    let hasher = rustc_hash::FxBuildHasher;
    let mut keyed: Vec<(u64, u32)> = (records.iter().enumerate())
        .map(|(k, r)| (hasher.hash_one(r), k as u32))
        .collect();
    keyed.sort_unstable();
    // The first place of each record's equals (itself when first).
    let mut first: Vec<u32> = (0..records.len() as u32).collect();
    for group in keyed.chunk_by_mut(|a, b| a.0 == b.0) {
        if group.len() == 1 {
            continue;
        }
        // Equal hashes, most likely equal records: equal ones side by
        // side, each run in place order.
        group.sort_unstable_by_key(|&(_, k)| (records[k as usize], k));
        for run in group.chunk_by(|a, b| records[a.1 as usize] == records[b.1 as usize]) {
            for &(_, k) in run {
                first[k as usize] = run[0].1;
            }
        }
    }
    // Kept in place: the distinct ones move down over the repeats.
    let mut number = vec![0u32; records.len()];
    let mut kept = 0;
    for k in 0..records.len() {
        let f = first[k] as usize;
        number[k] = if f == k {
            records[kept] = records[k];
            kept += 1;
            kept as u32 - 1
        } else {
            number[f]
        };
    }
    records.truncate(kept);
    (records, number)
}

/// A vertex as written: f32 position, unit normal (+Z where the mesh has
/// none usable) and, when `uvs`, the uv with v flipped (glTF's v runs down
/// the image), as bits.
fn vertex_record(m: &Mesh, v: usize, uvs: bool) -> [u32; 8] {
    let p = bits(f3(m.positions[v]));
    let n = m.normals[v].as_vec3();
    let n = bits(if n.is_finite() && n.length_squared() > 0.0 {
        n.normalize().to_array()
    } else {
        glam::Vec3::Z.to_array()
    });
    let t = if uvs {
        let t = m.uvs[v];
        let (u, w) = (t.x as f32, 1.0 - t.y as f32);
        bits(if u.is_finite() && w.is_finite() {
            [u, w]
        } else {
            [0.0, 0.0]
        })
    } else {
        [0, 0]
    };
    [p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1]]
}
