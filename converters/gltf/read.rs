//! The glTF 2.0 reader (`.gltf` with external or embedded buffers, `.glb`),
//! on the `gltf` crate: a front end into the scene model.
//!
//! * every mesh → one named object (a `list`, or a `grid` when large) of
//!   its primitives' triangles, defined once however many nodes use it;
//! * every node → an `object` instance of its mesh and/or a `list` of its
//!   children, with the node's matrix as a `transform`;
//! * materials → surfaces: the exact rayshade surface when the file was
//!   written by `rayshade convert` (its `extras`), else the inverse of
//!   `converters/material.rs`'s mapping (`docs/import.md`);
//! * the first perspective camera → `eyep`/`lookp`/`up`/`fov`/`screen`;
//! * KHR_lights_punctual → `light`s;
//! * glTF's +Y up becomes rayshade's +Z (a `rotate 1 0 0 90` on every top
//!   node), unless `--up z`.

use std::cell::OnceCell;
use std::collections::HashMap;
use std::path::Path;

use glam::{DMat4, DVec2, DVec3};
use gltf::mesh::Mode;

use crate::converters::gltf::spans::{offset_of, JsonSpans};
use crate::converters::import::{
    aggregate, apply_textures, conversion_note, define_object, frame_camera, image_format,
    image_texture, push_node, relative_name, AddedTexture, ImageFiles, ImageFormat, ImportOptions,
    Imported, Namer, Pending, SurfaceTextures, UnitBuilder,
};
use crate::converters::{TextureFormat, Up};
use crate::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::proc::mesh::Aabb;
use crate::scene::expr::{ANum, AVec3};
use crate::scene::geometry::Triangle;
use crate::scene::light::{Light, LightKind, SpotAngles};
use crate::scene::options::{Fov, Resolution};
use crate::scene::texture::ImageComponent;
use crate::scene::transform::normalize_like_reference;
use crate::scene::{
    Aggregate, AggregateKind, Binding, Color, FileRef, NodeId, NodeKind, ObjectId, Scene, Surface,
    SurfaceId, Transform, TransformOp,
};
use crate::span::Span;

/// Reads the bytes of a `.gltf` or `.glb` file into a scene; `path` names
/// it, and its external buffers and images are found beside it.
pub fn read_gltf(path: &Path, bytes: &[u8], options: &ImportOptions) -> Imported {
    let mut diagnostics = Diagnostics::new();
    let mut pending = Pending::default();
    // The unit's text is the JSON: the whole `.gltf`, or a `.glb`'s JSON
    // chunk (its JSON is text too), so diagnostics show line and column.
    let (json, blob, glb) = if bytes.starts_with(b"glTF") {
        match split_glb(bytes) {
            Ok((layout, warnings)) => {
                for w in warnings {
                    pending.push_unlocated(Diagnostic::new(codes::INVALID_MESH_FILE, w));
                }
                let json = &bytes[layout.json.0..layout.json.1];
                let blob = layout.bin.map(|(a, b)| bytes[a..b].to_vec());
                (json, blob, Some(layout))
            }
            Err(m) => {
                pending.push_unlocated(
                    Diagnostic::new(
                        codes::INVALID_MESH_FILE,
                        format!("`{}` is not a valid .glb file: {m}", path.display()),
                    )
                    .with_help("check it with the Khronos glTF validator"),
                );
                (&bytes[..0], None, None)
            }
        }
    } else {
        (bytes, None, None)
    };
    let text = String::from_utf8_lossy(json).into_owned();
    let unit = UnitBuilder::new(path, text);
    let mut scene = Scene::new(Default::default());
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut files = Vec::new();
    let places = Places {
        text: unit.main_text(),
        spans: OnceCell::new(),
        glb,
    };
    if !bytes.starts_with(b"glTF") || glb.is_some() {
        if let Some(g) = parse_document(&places, blob, path, &mut pending) {
            let buffers = load_buffers(&g, &dir, &places, &mut pending);
            let mut reader = GltfReader {
                doc: &g.document,
                places: &places,
                up: options.up.unwrap_or(Up::Y),
                grid_threshold: options.grid_threshold,
                pending: &mut pending,
                mesh_objects: HashMap::new(),
                materials: HashMap::new(),
                object_names: Namer::default(),
                surface_names: Namer::default(),
                bounds: Aabb::default(),
                dropped_modes: Vec::new(),
                textures: SurfaceTextures::new(),
                images: ImageFiles::default(),
                image_refs: HashMap::new(),
                image_dir: &dir,
                output_dir: options.output_dir.as_deref(),
                texture_format: options.texture_format,
                image_prefix: path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                dropped_maps: Vec::new(),
            };
            reader.read(&mut scene, &buffers);
            files = reader.images.files;
        }
    }
    crate::converters::import::canonical_order(&mut scene);
    let unit = unit.finish();
    pending.flush(&unit.map, &mut diagnostics);
    scene.source = unit;
    Imported {
        scene,
        diagnostics,
        files,
    }
}

/// Where the parts of a `.glb` are (file byte ranges of the chunks' data).
#[derive(Clone, Copy, Debug)]
struct GlbLayout {
    json: (usize, usize),
    bin: Option<(usize, usize)>,
}

const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Splits a `.glb` into its chunks, with file offsets in every message.
/// `Err` when there is no JSON chunk to read; problems after it (a binary
/// chunk cut short) are warnings and what is there is used.
fn split_glb(b: &[u8]) -> Result<(GlbLayout, Vec<String>), String> {
    let word = |o: usize| {
        b.get(o..o + 4)
            .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(format!(
            "the file has {} bytes, less than the 12-byte .glb header",
            b.len()
        ));
    };
    if version != 2 {
        return Err(format!(
            "the header (bytes 4–8) says glTF version {version}; only version 2 is read"
        ));
    }
    let mut warnings = Vec::new();
    let length = length as usize;
    let end = if length > b.len() {
        warnings.push(format!(
            "the .glb header (bytes 8–12) says the file has {length} bytes; it has {}: it was cut short",
            b.len()
        ));
        b.len()
    } else {
        length
    };
    let (Some(json_len), Some(json_type)) = (word(12), word(16)) else {
        return Err("the file ends before its first chunk header (bytes 12–20)".into());
    };
    if json_type != CHUNK_JSON {
        return Err(format!(
            "the first chunk (bytes 12–20) has type {json_type:#010x}, not JSON (0x4e4f534a)"
        ));
    }
    let json_end = 20 + json_len as usize;
    if json_end > end {
        return Err(format!(
            "the JSON chunk (bytes 20–{json_end}) runs past the end of the file at byte {end}"
        ));
    }
    let mut bin = None;
    let mut at = json_end;
    while at + 8 <= end {
        let (Some(len), Some(ty)) = (word(at), word(at + 4)) else {
            break;
        };
        let data = at + 8;
        let data_end = data + len as usize;
        if ty == CHUNK_BIN && bin.is_none() {
            if data_end > end {
                warnings.push(format!(
                    "the binary chunk (data at bytes {data}–{data_end}) is cut short: the file ends at byte {end}"
                ));
            }
            bin = Some((data, data_end.min(end)));
        }
        at = data_end;
    }
    Ok((
        GlbLayout {
            json: (20, json_end),
            bin,
        },
        warnings,
    ))
}

/// The reader's places: the JSON text and, built on first use, the span
/// of each of its values.
struct Places<'t> {
    text: &'t str,
    spans: OnceCell<JsonSpans>,
    glb: Option<GlbLayout>,
}

impl Places<'_> {
    /// Pushes `d` at the value of `path` (gltf-json's path form).
    fn report(&self, pending: &mut Pending, d: Diagnostic, path: &str, label: &str) {
        let d = self.glb_note(d);
        match self
            .spans
            .get_or_init(|| JsonSpans::build(self.text))
            .find(path)
        {
            Some((a, b)) => pending.push(d, Span::new(a, b), label),
            None => pending.push_unlocated(d),
        }
    }

    /// Pushes `d` at a byte offset of the JSON text.
    fn report_at(&self, pending: &mut Pending, d: Diagnostic, offset: u32, label: &str) {
        let d = self.glb_note(d);
        let end = self.text[offset as usize..]
            .chars()
            .next()
            .map_or(offset, |c| offset + c.len_utf8() as u32);
        pending.push(d, Span::new(offset, end), label);
    }

    fn glb_note(&self, d: Diagnostic) -> Diagnostic {
        match self.glb {
            Some(l) => d.with_note(
                format!(
                    "lines and columns count in the .glb's JSON chunk (file bytes {}–{})",
                    l.json.0, l.json.1
                ),
                None,
            ),
            None => d,
        }
    }

    /// Where a buffer's byte range lies, for messages: in a `.glb`'s
    /// binary chunk, as file offsets.
    fn buffer_bytes(&self, buffer: &gltf::Buffer, from: usize, to: usize) -> String {
        match (buffer.source(), self.glb.and_then(|l| l.bin)) {
            (gltf::buffer::Source::Bin, Some((start, _))) => format!(
                "bytes {from}–{to} of buffer {} (the .glb's binary chunk: file bytes {}–{})",
                buffer.index(),
                start + from,
                start + to
            ),
            _ => format!("bytes {from}–{to} of buffer {}", buffer.index()),
        }
    }
}

/// The JSON as a glTF document: a syntax or type error at its line and
/// column, every validation problem at its value. `None` when the
/// document cannot be used.
fn parse_document(
    places: &Places,
    blob: Option<Vec<u8>>,
    path: &Path,
    pending: &mut Pending,
) -> Option<gltf::Gltf> {
    use gltf::json::validation::Validate;
    let root: gltf::json::Root = match gltf::json::deserialize::from_str(places.text) {
        Ok(r) => r,
        Err(e) => {
            let message = e.to_string();
            // The place is shown; the message need not repeat it.
            let message = match message.rfind(" at line ") {
                Some(i) => message[..i].to_string(),
                None => message,
            };
            let offset = offset_of(places.text, e.line(), e.column());
            places.report_at(
                pending,
                Diagnostic::new(
                    codes::INVALID_MESH_FILE,
                    format!("`{}` is not valid glTF 2.0 JSON: {message}", path.display()),
                )
                .with_help("fix the JSON here (nothing of the file is imported until it parses)"),
                offset,
                "here",
            );
            return None;
        }
    };
    let mut problems = Vec::new();
    root.validate(&root, gltf::json::Path::new, &mut |p, e| {
        problems.push((p(), e))
    });
    if problems.is_empty() {
        return Some(gltf::Gltf {
            document: gltf::Document::from_json_without_validation(root),
            blob,
        });
    }
    use gltf::json::validation::Error as V;
    for (p, e) in &problems {
        let (what, label) = match e {
            V::IndexOutOfBounds => (
                "refers to an element the file does not have",
                "no such element",
            ),
            V::Invalid => ("has a value glTF 2.0 does not allow", "not allowed here"),
            V::Missing => ("is required but missing", "missing in here"),
            V::Oversize => ("is larger than this system can address", "too large"),
            V::Unsupported => (
                "names an extension that is required but not supported",
                "not supported",
            ),
        };
        places.report(
            pending,
            Diagnostic::new(codes::INVALID_MESH_FILE, format!("`{p}` {what}"))
                .with_help("the file breaks the glTF 2.0 rules; fix it (the Khronos glTF validator lists every problem): nothing of it is imported until then"),
            p.as_str(),
            label,
        );
    }
    None
}

/// The data of every buffer: the GLB's binary chunk, data URIs, files
/// beside the `.gltf`. A buffer that cannot be read is reported at its
/// `uri` and left empty; the meshes whose data is in it are left out.
fn load_buffers(
    g: &gltf::Gltf,
    dir: &Path,
    places: &Places,
    pending: &mut Pending,
) -> Vec<Option<Vec<u8>>> {
    let mut out = Vec::new();
    for b in g.document.buffers() {
        let i = b.index();
        let data = match b.source() {
            gltf::buffer::Source::Bin => g.blob.clone().ok_or_else(|| {
                (
                    format!("buffer {i} refers to the binary chunk, which the file does not have"),
                    format!("buffers[{i}]"),
                    "no binary chunk".to_string(),
                )
            }),
            gltf::buffer::Source::Uri(uri) => {
                let at = format!("buffers[{i}].uri");
                if let Some(rest) = uri.strip_prefix("data:") {
                    match rest.split_once(";base64,") {
                        None => Err((
                            format!("buffer {i}: a data URI that is not base64"),
                            at,
                            "not base64".into(),
                        )),
                        Some((_, data)) => base64_decode(data).ok_or_else(|| {
                            (
                                format!("buffer {i}: invalid base64 data"),
                                at,
                                "invalid base64".into(),
                            )
                        }),
                    }
                } else {
                    let name = percent_decode(uri);
                    let file = dir.join(&name);
                    std::fs::read(&file).map_err(|e| {
                        (
                            format!("cannot read buffer {i}'s file `{}`: {e}", file.display()),
                            at,
                            "named here".into(),
                        )
                    })
                }
            }
        };
        let data = data.and_then(|d| {
            if d.len() < b.length() {
                Err((
                    format!(
                        "buffer {i} has {} bytes, the file says {}{}",
                        d.len(),
                        b.length(),
                        match (b.source(), places.glb.and_then(|l| l.bin)) {
                            (gltf::buffer::Source::Bin, Some((s, e))) =>
                                format!(" (the .glb's binary chunk: file bytes {s}–{e})"),
                            _ => String::new(),
                        }
                    ),
                    format!("buffers[{i}].byteLength"),
                    "this many bytes".into(),
                ))
            } else {
                Ok(d)
            }
        });
        match data {
            Ok(d) => out.push(Some(d)),
            Err((message, at, label)) => {
                let help = match b.source() {
                    gltf::buffer::Source::Bin => "the primitives whose data is in this buffer are left out; the .glb was probably cut short",
                    gltf::buffer::Source::Uri(_) => "the primitives whose data is in this buffer are left out; put the buffer file beside the .gltf file, or fix the file",
                };
                places.report(
                    pending,
                    Diagnostic::new(codes::INVALID_MESH_FILE, message).with_help(help),
                    &at,
                    &label,
                );
                out.push(None);
            }
        }
    }
    out
}

fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(&s[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Standard base64 (with or without padding).
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let mut acc = 0u32;
    let mut bits = 0;
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            b'\n' | b'\r' | b' ' => continue,
            _ => return None,
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Some(out)
}

struct GltfReader<'a> {
    doc: &'a gltf::Document,
    places: &'a Places<'a>,
    up: Up,
    grid_threshold: usize,
    pending: &'a mut Pending,
    /// glTF mesh index → its named object (`None`: it gave no triangles).
    mesh_objects: HashMap<usize, Option<ObjectId>>,
    /// glTF material index (`None`: the default material) → surface.
    materials: HashMap<Option<usize>, SurfaceId>,
    object_names: Namer,
    surface_names: Namer,
    /// World bounds in rayshade coordinates (for the camera and lights).
    bounds: Aabb,
    dropped_modes: Vec<Mode>,
    /// The image textures of the surfaces made so far.
    textures: SurfaceTextures,
    /// Embedded images to write beside the `.ray`.
    images: ImageFiles,
    /// glTF image index → its file (`None`: it cannot be used).
    image_refs: HashMap<usize, Option<FileRef>>,
    /// The glTF file's folder (image URIs are relative to it).
    image_dir: &'a Path,
    output_dir: Option<&'a Path>,
    /// The files texture images are written as beside the `.ray`.
    texture_format: TextureFormat,
    /// Embedded images are written as `PREFIX_NAME.png` (or `.mtv`).
    image_prefix: String,
    /// Texture kinds reported as not carried over (once each).
    dropped_maps: Vec<&'static str>,
}

/// The glTF → rayshade turn of the up axis, as a matrix (column vectors).
fn up_matrix(up: Up) -> DMat4 {
    match up {
        // (x, y, z) → (x, −z, y): +Y becomes +Z.
        Up::Y => DMat4::from_cols_array(&[
            1.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, 0.0, //
            0.0, -1.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 1.0,
        ]),
        Up::Z => DMat4::IDENTITY,
    }
}

fn mat(m: [[f32; 4]; 4]) -> DMat4 {
    DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from)))
}

/// A node matrix as rayshade's `transform` (row-vector convention: row i
/// is the image of axis i, i.e. column i of the column-vector matrix).
fn matrix_op(m: &DMat4, span: Span) -> Transform {
    let c = |v: glam::DVec4| AVec3([ANum::Const(v.x), ANum::Const(v.y), ANum::Const(v.z)]);
    Transform {
        op: TransformOp::Matrix {
            rows: Box::new([c(m.x_axis), c(m.y_axis), c(m.z_axis)]),
            translate: c(m.w_axis),
        },
        span,
    }
}

impl GltfReader<'_> {
    fn read(&mut self, scene: &mut Scene, buffers: &[Option<Vec<u8>>]) {
        let roots: Vec<gltf::Node> = match self
            .doc
            .default_scene()
            .or_else(|| self.doc.scenes().next())
        {
            Some(s) => s.nodes().collect(),
            None => {
                // No scene: every node that is nobody's child.
                let mut child = vec![false; self.doc.nodes().len()];
                for n in self.doc.nodes() {
                    for c in n.children() {
                        child[c.index()] = true;
                    }
                }
                self.doc.nodes().filter(|n| !child[n.index()]).collect()
            }
        };
        let up = up_matrix(self.up);
        let mut camera_done = false;
        let mut lights = Vec::new();
        for root in &roots {
            if let Some(id) = self.node(scene, buffers, root, up, 0) {
                if self.up == Up::Y {
                    let n = &mut scene.nodes[id.0 as usize];
                    let mut t = n.transforms.to_vec();
                    t.push(Transform {
                        op: TransformOp::Rotate {
                            axis: AVec3([ANum::Const(1.0), ANum::Const(0.0), ANum::Const(0.0)]),
                            degrees: ANum::Const(90.0),
                        },
                        span: Span::default(),
                    });
                    n.transforms = t.into_boxed_slice();
                }
                scene.world.push(id);
            }
        }
        // Cameras and lights, with world matrices.
        let mut stack: Vec<(gltf::Node, DMat4)> = roots.iter().map(|n| (n.clone(), up)).collect();
        while let Some((n, parent)) = stack.pop() {
            let world = parent * mat(n.transform().matrix());
            if let (Some(cam), false) = (n.camera(), camera_done) {
                camera_done = self.camera(scene, &cam, &world);
            }
            if let Some(l) = n.light() {
                lights.push((l, world));
            }
            for c in n.children() {
                stack.push((c, world));
            }
        }
        for (l, world) in lights {
            self.light(scene, &l, &world);
        }
        if !camera_done {
            let b = self.bounds;
            frame_camera(scene, &b);
        }
    }

    /// The scene node of a glTF node (`None` when it holds no geometry).
    /// `world` is its parent's world matrix (for bounds).
    fn node(
        &mut self,
        scene: &mut Scene,
        buffers: &[Option<Vec<u8>>],
        n: &gltf::Node,
        parent: DMat4,
        depth: usize,
    ) -> Option<NodeId> {
        if depth > 256 {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::INVALID_MESH_FILE,
                    format!("the node hierarchy is more than 256 levels deep at node {} (a cycle?); the deeper nodes are left out", n.index()),
                ),
                &format!("nodes[{}].children", n.index()),
                "children of a node 256 levels down",
            );
            return None;
        }
        let local = mat(n.transform().matrix());
        let world = parent * local;
        let mut parts = Vec::new();
        if let Some(mesh) = n.mesh() {
            if let Some(object) = self.mesh_object(scene, buffers, &mesh) {
                let root = scene.object(object).root;
                let b = self.object_bounds(scene, root);
                for c in b.corners() {
                    self.bounds.add(world.transform_point3(c));
                }
                parts.push(push_node(
                    scene,
                    NodeKind::Instance { object },
                    Binding::None,
                    Span::default(),
                ));
            }
        }
        for c in n.children() {
            if let Some(id) = self.node(scene, buffers, &c, world, depth + 1) {
                parts.push(id);
            }
        }
        if parts.is_empty() {
            return None;
        }
        let id = if parts.len() == 1 {
            parts[0]
        } else {
            push_node(
                scene,
                NodeKind::Aggregate(Box::new(Aggregate {
                    kind: AggregateKind::List,
                    children: parts,
                    end_span: Span::default(),
                })),
                Binding::None,
                Span::default(),
            )
        };
        if local != DMat4::IDENTITY {
            if local.determinant().abs() < 1e-300 || !local.is_finite() {
                let json = &self.doc.as_json().nodes[n.index()];
                let field = if json.matrix.is_some() {
                    "matrix"
                } else if json.scale.is_some() {
                    "scale"
                } else {
                    "rotation"
                };
                self.places.report(
                    self.pending,
                    Diagnostic::new(
                        codes::MESH_ELEMENT_DROPPED,
                        format!(
                            "node {}{} has a singular transform (a zero scale); it is left out",
                            n.index(),
                            n.name().map(|s| format!(" `{s}`")).unwrap_or_default()
                        ),
                    ),
                    &format!("nodes[{}].{field}", n.index()),
                    "singular",
                );
                return None;
            }
            let node = &mut scene.nodes[id.0 as usize];
            let mut t = node.transforms.to_vec();
            t.push(matrix_op(&local, Span::default()));
            node.transforms = t.into_boxed_slice();
        }
        Some(id)
    }

    fn object_bounds(&self, scene: &Scene, root: NodeId) -> Aabb {
        let mut b = Aabb::default();
        let mut stack = vec![root];
        while let Some(id) = stack.pop() {
            match &scene.node(id).kind {
                NodeKind::Triangle(t) => t.points().iter().for_each(|&p| b.add(p)),
                NodeKind::Aggregate(a) => stack.extend(a.children.iter().copied()),
                _ => {}
            }
        }
        b
    }

    /// The named object of a mesh, built on first use.
    fn mesh_object(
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
                continue;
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
                continue;
            };
            if !self.readable(&position_accessor, buffers, &at, "POSITION") {
                continue;
            }
            let index_accessor = prim.indices();
            if let Some(acc) = &index_accessor {
                if !self.readable(acc, buffers, &at, "indices") {
                    continue;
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
                continue;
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
                    continue;
                }
            };
            let triangles = assemble(mode, &indices);
            let mut bad_index = 0usize;
            let mut degenerate = 0usize;
            for t in triangles {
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
                    Binding::Explicit(surface),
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
                    &at,
                    "in this primitive",
                );
            }
        }
        let mut without_uv = HashMap::new();
        let members = apply_textures(
            scene,
            members,
            &self.textures,
            self.grid_threshold,
            &mut without_uv,
        );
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
        let object = if members.is_empty() {
            None
        } else {
            let root = aggregate(
                scene,
                members,
                &bounds,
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
            Some(define_object(scene, name, root, Span::default()))
        };
        self.mesh_objects.insert(mesh.index(), object);
        object
    }

    /// Whether an accessor's data can be read: it has elements, and they
    /// lie in its buffer view and the view in its buffer. Reports why not
    /// (at the accessor, with byte offsets; a buffer that could not be
    /// loaded was reported already).
    fn readable(
        &mut self,
        acc: &gltf::Accessor,
        buffers: &[Option<Vec<u8>>],
        prim: &str,
        what: &str,
    ) -> bool {
        let a = acc.index();
        let at = format!("accessors[{a}]");
        let problem = |this: &mut Self, message: String, field: &str, label: &str| {
            this.places.report(
                this.pending,
                Diagnostic::new(
                    codes::INVALID_MESH_FILE,
                    format!("{what} of `{prim}` (accessor {a}): {message}"),
                )
                .with_help(if what == "NORMAL" || what == "TEXCOORD_0" {
                    "the primitive is imported without it"
                } else {
                    "the primitive is left out"
                }),
                &format!("{at}{field}"),
                label,
            );
            false
        };
        if acc.count() == 0 {
            return problem(self, "it has no elements".into(), ".count", "zero");
        }
        if acc.sparse().is_some() {
            return true;
        }
        let Some(view) = acc.view() else {
            return problem(
                self,
                "it has no bufferView (all zeros); rayshade would get nothing but degenerate faces"
                    .into(),
                "",
                "no bufferView",
            );
        };
        let buffer = view.buffer();
        let Some(Some(data)) = buffers.get(buffer.index()) else {
            return false;
        };
        let size = acc.size();
        let stride = view.stride().unwrap_or(size);
        let need = acc.offset() + stride * (acc.count() - 1) + size;
        if need > view.length() {
            return problem(
                self,
                format!(
                    "its {} elements need {need} bytes of bufferView {}, which has {}",
                    acc.count(),
                    view.index(),
                    view.length()
                ),
                ".count",
                "too many for the view",
            );
        }
        let view_end = view.offset() + view.length();
        if view_end > data.len() {
            let whole = self.places.buffer_bytes(&buffer, view.offset(), view_end);
            return problem(
                self,
                format!(
                    "its bufferView {} covers {whole}, which has {} bytes",
                    view.index(),
                    data.len()
                ),
                ".bufferView",
                "view past the buffer's end",
            );
        }
        true
    }

    /// An accessor that passed [`Self::readable`] and still gave no data.
    fn unreadable(&mut self, prim: &str, what: &str) {
        self.places.report(
            self.pending,
            Diagnostic::new(
                codes::INVALID_MESH_FILE,
                format!("the {what} data of `{prim}` cannot be read"),
            ),
            prim,
            "this primitive",
        );
    }

    /// The surface of a material, made on first use.
    fn material(
        &mut self,
        scene: &mut Scene,
        m: gltf::Material,
        buffers: &[Option<Vec<u8>>],
    ) -> SurfaceId {
        if let Some(&s) = self.materials.get(&m.index()) {
            return s;
        }
        let mut s = surface_from_material(&m);
        let wanted = m.name().unwrap_or("");
        let fallback = match m.index() {
            Some(i) => format!("material{i}"),
            None => "default_material".into(),
        };
        s.name = Some(self.surface_names.name(wanted, &fallback).into());
        let id = SurfaceId(scene.surfaces.len() as u32);
        scene.surfaces.push(s);
        self.materials.insert(m.index(), id);
        self.material_textures(&m, id, buffers);
        id
    }

    /// The base colour texture → an `image` texture of `diffuse` (glTF's
    /// base colour is factor × texture, and the diffuse colour comes from
    /// the factor); the textures rayshade cannot express are named.
    fn material_textures(
        &mut self,
        m: &gltf::Material,
        surface: SurfaceId,
        buffers: &[Option<Vec<u8>>],
    ) {
        let Some(i) = m.index() else {
            return;
        };
        let at = format!("materials[{i}]");
        let pbr = m.pbr_metallic_roughness();
        let mut dropped: Vec<(&'static str, &'static str, String)> = Vec::new();
        if pbr.metallic_roughness_texture().is_some() {
            dropped.push((
                "metallic-roughness textures",
                "rayshade's reflect and specpow are one number per surface",
                format!("{at}.pbrMetallicRoughness.metallicRoughnessTexture"),
            ));
        }
        if m.normal_texture().is_some() {
            dropped.push((
                "normal maps",
                "rayshade has none",
                format!("{at}.normalTexture"),
            ));
        }
        if m.occlusion_texture().is_some() {
            dropped.push((
                "occlusion maps",
                "rayshade computes shadows itself",
                format!("{at}.occlusionTexture"),
            ));
        }
        if m.emissive_texture().is_some() {
            dropped.push((
                "emissive textures",
                "the emissive factor becomes `ambient`, untextured",
                format!("{at}.emissiveTexture"),
            ));
        }
        if let Some(info) = pbr.base_color_texture() {
            let path = format!("{at}.pbrMetallicRoughness.baseColorTexture");
            if info.tex_coord() != 0 {
                dropped.push((
                    "base colour textures on TEXCOORD_1 and up",
                    "only TEXCOORD_0 is read",
                    format!("{path}.texCoord"),
                ));
            } else if let Some(file) = self.image_file(&info.texture(), &path, buffers) {
                let t = image_texture(file, ImageComponent::Diffuse, [1.0, 1.0], [0.0, 0.0]);
                self.textures.entry(surface).or_default().push(t);
                let json = &self.doc.as_json().materials[i];
                let transformed = json
                    .pbr_metallic_roughness
                    .base_color_texture
                    .as_ref()
                    .and_then(|t| t.extensions.as_ref())
                    .is_some_and(|e| e.others.contains_key("KHR_texture_transform"));
                if transformed {
                    dropped.push((
                        "texture transforms (KHR_texture_transform)",
                        "the texture is applied without its offset, scale and rotation",
                        format!("{path}.extensions"),
                    ));
                }
            }
        }
        for (kind, why, path) in dropped {
            if self.dropped_maps.contains(&kind) {
                continue;
            }
            self.dropped_maps.push(kind);
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::MESH_ELEMENT_DROPPED,
                    format!("{kind} are not carried over ({why}); the first is in material {i}"),
                ),
                &path,
                "not carried over",
            );
        }
    }

    /// The file an image texture names: an image file beside the glTF
    /// file (by its path from the `.ray`), or an embedded image written
    /// beside the `.ray`. `None` (reported) when it cannot be used.
    fn image_file(
        &mut self,
        texture: &gltf::Texture,
        path: &str,
        buffers: &[Option<Vec<u8>>],
    ) -> Option<FileRef> {
        let image = texture.source();
        let index = image.index();
        if let Some(r) = self.image_refs.get(&index) {
            return r.clone();
        }
        let at = format!("images[{index}]");
        let name = image
            .name()
            .map(str::to_owned)
            .unwrap_or_else(|| format!("image{index}"));
        let problem = |this: &mut Self, d: Diagnostic, where_: &str, label: &str| {
            this.places.report(
                this.pending,
                d.with_note(format!("used by `{path}`"), None),
                where_,
                label,
            );
            None
        };
        let embedded: Option<Vec<u8>> = match image.source() {
            gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                let file = self.image_dir.join(percent_decode(uri));
                if !file.is_file() {
                    let d = Diagnostic::new(
                        codes::MISSING_TEXTURE,
                        format!("texture image `{uri}` not found"),
                    )
                    .with_help(format!(
                        "looked in `{}`; the material is imported without it",
                        self.image_dir.display()
                    ));
                    let r = problem(self, d, &format!("{at}.uri"), "named here");
                    self.image_refs.insert(index, None);
                    return r;
                }
                let head = read_head(&file);
                if let ImageFormat::Other(format) = image_format(&head) {
                    let d = unreadable_format(uri, format);
                    let r = problem(self, d, &format!("{at}.uri"), "not PNG");
                    self.image_refs.insert(index, None);
                    return r;
                }
                let resolved = std::fs::canonicalize(&file).unwrap_or(file);
                let written = relative_name(&resolved, self.output_dir.unwrap_or(self.image_dir));
                let unwritable = !crate::converters::ray::lexical::is_file_name(&written);
                let to_mtv = self.texture_format == TextureFormat::Mtv
                    && image_format(&head) == ImageFormat::Png;
                let r = match self.output_dir {
                    Some(out) if unwritable || to_mtv => {
                        let stem = resolved
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_else(|| name.clone());
                        let added = std::fs::read(&resolved)
                            .map_err(|e| e.to_string())
                            .and_then(|bytes| {
                                self.images.add_texture(
                                    out,
                                    "",
                                    &stem,
                                    bytes,
                                    Some(&resolved),
                                    self.texture_format,
                                )
                            });
                        match added {
                            Ok(added) => {
                                if unwritable {
                                    self.places.report(
                                        self.pending,
                                        Diagnostic::new(
                                            codes::MESH_ELEMENT_DROPPED,
                                            format!(
                                                "rayshade cannot write the file name `{written}` (names are words and paths of words); the image is copied beside the .ray as `{}`",
                                                added.file.written
                                            ),
                                        ),
                                        &format!("{at}.uri"),
                                        "copied",
                                    );
                                }
                                self.conversion_note(&at, uri, &added);
                                Some(added.file)
                            }
                            Err(e) => {
                                let d = Diagnostic::new(
                                    codes::MISSING_TEXTURE,
                                    format!("texture image `{uri}` cannot be read as PNG: {e}"),
                                )
                                .with_help(
                                    "the material is imported without it; re-save the image as PNG",
                                );
                                problem(self, d, &format!("{at}.uri"), "named here")
                            }
                        }
                    }
                    _ => Some(FileRef {
                        written: written.into(),
                        resolved: Some(resolved),
                        span: Span::default(),
                    }),
                };
                self.image_refs.insert(index, r.clone());
                return r;
            }
            gltf::image::Source::Uri { uri, .. } => uri
                .split_once(";base64,")
                .and_then(|(_, data)| base64_decode(data)),
            gltf::image::Source::View { view, .. } => buffers
                .get(view.buffer().index())
                .and_then(|b| b.as_deref())
                .and_then(|b| b.get(view.offset()..view.offset() + view.length()))
                .map(<[u8]>::to_vec),
        };
        let r = match (embedded, self.output_dir) {
            (None, _) => {
                let d = Diagnostic::new(
                    codes::INVALID_MESH_FILE,
                    format!("the data of image {index} cannot be read"),
                )
                .with_help("the material is imported without its texture");
                problem(self, d, &at, "this image")
            }
            (Some(bytes), Some(out)) => match image_format(&bytes) {
                ImageFormat::Png => {
                    let prefix = self.image_prefix.clone();
                    match self.images.add_texture(
                        out,
                        &prefix,
                        &name,
                        bytes,
                        None,
                        self.texture_format,
                    ) {
                        Ok(added) => {
                            self.conversion_note(&at, &name, &added);
                            Some(added.file)
                        }
                        Err(e) => {
                            let d = Diagnostic::new(
                                codes::INVALID_MESH_FILE,
                                format!("the embedded PNG image {index} cannot be decoded: {e}"),
                            )
                            .with_help("the material is imported without its texture");
                            problem(self, d, &at, "this image")
                        }
                    }
                }
                ImageFormat::Mtv => {
                    let d = unreadable_format(&name, "an mtv");
                    problem(self, d, &at, "embedded image")
                }
                ImageFormat::Other(format) => {
                    let d = unreadable_format(&name, format);
                    problem(self, d, &at, "embedded image")
                }
            },
            (Some(_), None) => {
                let d = Diagnostic::new(
                    codes::MESH_ELEMENT_DROPPED,
                    format!("the embedded image {index} is carried over only when converting to .ray (it is written beside the .ray file as PNG)"),
                )
                .with_help("run `rayshade convert FILE.gltf FILE.ray` to keep the texture");
                problem(self, d, &at, "embedded image")
            }
        };
        self.image_refs.insert(index, r.clone());
        r
    }

    /// The RS960 note of an image whose conversion to mtv lost something.
    fn conversion_note(&mut self, at: &str, name: &str, added: &AddedTexture) {
        if !added.notes.is_empty() {
            self.places.report(
                self.pending,
                conversion_note(name, &added.file.written, &added.notes),
                at,
                "converted",
            );
        }
    }

    /// Sets the camera from a perspective camera; false for others.
    fn camera(&mut self, scene: &mut Scene, cam: &gltf::Camera, world: &DMat4) -> bool {
        let gltf::camera::Projection::Perspective(p) = cam.projection() else {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::MESH_ELEMENT_DROPPED,
                    "an orthographic camera is not carried over: rayshade's cameras are perspective",
                ),
                &format!("cameras[{}].orthographic", cam.index()),
                "orthographic",
            );
            return false;
        };
        let eye = world.transform_point3(DVec3::ZERO);
        let forward = world.transform_vector3(-DVec3::Z).normalize_or_zero();
        let up = world.transform_vector3(DVec3::Y).normalize_or_zero();
        if forward == DVec3::ZERO || up == DVec3::ZERO {
            return false;
        }
        let distance = if self.bounds.is_empty() {
            1.0
        } else {
            (self.bounds.center() - eye).dot(forward).max(1e-3)
        };
        let span = Span::default();
        scene.camera.eye.set(eye, span);
        scene.camera.look.set(eye + forward * distance, span);
        scene.camera.up.set(up, span);
        let yfov = f64::from(p.yfov());
        let aspect = p
            .aspect_ratio()
            .map(f64::from)
            .filter(|a| *a > 0.0)
            .unwrap_or(1.0);
        let hfov = 2.0 * ((yfov / 2.0).tan() * aspect).atan();
        scene.camera.fov.set(
            Fov {
                horizontal: hfov.to_degrees(),
                vertical: Some(yfov.to_degrees()),
            },
            span,
        );
        let width = 512;
        scene.options.screen.set(
            Resolution {
                x: width,
                y: ((width as f64) / aspect).round().max(1.0) as i32,
            },
            span,
        );
        true
    }

    fn light(&mut self, scene: &mut Scene, l: &gltf::khr_lights_punctual::Light, world: &DMat4) {
        use gltf::khr_lights_punctual::Kind;
        let position = world.transform_point3(DVec3::ZERO);
        let forward = world.transform_vector3(-DVec3::Z).normalize_or_zero();
        let [r, g, b] = l.color().map(f64::from);
        let intensity = f64::from(l.intensity());
        // rayshade's lights do not fall off with distance: a punctual
        // light gets the strength it has at the scene's centre (the
        // exporter's rule, inverted).
        let center = if self.bounds.is_empty() {
            DVec3::ZERO
        } else {
            self.bounds.center()
        };
        let at_center = |k: f64| k / (position - center).length_squared().max(1e-12);
        let exact = rayshade_extras(l.extras()).and_then(|x| x.get("color").cloned());
        let exact_color = exact.and_then(|c| {
            let a = c.as_array()?;
            Some(Color::new(
                a.first()?.as_f64()?,
                a.get(1)?.as_f64()?,
                a.get(2)?.as_f64()?,
            ))
        });
        let (kind, strength) = match l.kind() {
            Kind::Directional => (
                LightKind::Directional {
                    direction: -forward,
                },
                intensity,
            ),
            Kind::Point => (LightKind::Point { position }, at_center(intensity)),
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => (
                LightKind::Spot {
                    position,
                    at: position + forward,
                    coef: 1.0,
                    angles: Some(SpotAngles {
                        inner: f64::from(inner_cone_angle).to_degrees(),
                        outer: f64::from(outer_cone_angle).to_degrees(),
                    }),
                },
                at_center(intensity),
            ),
        };
        let color = exact_color.unwrap_or(Color::new(r * strength, g * strength, b * strength));
        scene.lights.push(Light {
            color,
            kind,
            noshadow: false,
            span: Span::default(),
        });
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

/// The first bytes of a file (enough to tell its image format).
fn read_head(path: &Path) -> Vec<u8> {
    use std::io::Read;
    let mut head = Vec::with_capacity(64);
    if let Ok(f) = std::fs::File::open(path) {
        let _ = f.take(64).read_to_end(&mut head);
    }
    head
}

fn unreadable_format(name: &str, format: &str) -> Diagnostic {
    let article = if format.starts_with("a") { "" } else { "a " };
    Diagnostic::new(
        codes::MESH_ELEMENT_DROPPED,
        format!("texture image `{name}` is {article}{format} image; rayshade's image texture here reads PNG (and mtv files by name), so it is left out"),
    )
    .with_help("convert the image to PNG to keep it; the material keeps its colours")
}

/// The `rayshade` object of an element's extras, if any.
fn rayshade_extras(extras: &gltf::json::Extras) -> Option<serde_json::Value> {
    let raw = extras.as_ref()?;
    let v: serde_json::Value = serde_json::from_str(raw.get()).ok()?;
    v.get("rayshade").cloned()
}

/// A surface from a glTF material: exact from the extras `rayshade
/// convert` writes, else the inverse of `converters/material.rs`.
fn surface_from_material(m: &gltf::Material) -> Surface {
    let mut s = Surface::new_surface(Span::default());
    if let Some(x) = rayshade_extras(m.extras()) {
        let color = |k: &str| -> Option<Color> {
            let a = x.get(k)?.as_array()?;
            Some(Color::new(
                a.first()?.as_f64()?,
                a.get(1)?.as_f64()?,
                a.get(2)?.as_f64()?,
            ))
        };
        let num = |k: &str| x.get(k).and_then(|v| v.as_f64());
        if let (Some(a), Some(d), Some(sp)) =
            (color("ambient"), color("diffuse"), color("specular"))
        {
            s.ambient = a;
            s.diffuse = d;
            s.specular = sp;
            s.specpow = num("specpow").unwrap_or(s.specpow);
            s.reflect = num("reflect").unwrap_or(0.0);
            s.transp = num("transp").unwrap_or(0.0);
            s.index = num("index").unwrap_or(1.0);
            s.body = color("body").unwrap_or(Color::gray(1.0));
            s.extinct = num("extinct").unwrap_or(1.0);
            if let Some(t) = x.get("translu").and_then(|t| t.as_array()) {
                if let (Some(k), Some(c), Some(e)) = (
                    t.first().and_then(|v| v.as_f64()),
                    t.get(1).and_then(|v| v.as_array()),
                    t.get(2).and_then(|v| v.as_f64()),
                ) {
                    s.translucency = k;
                    let c: Vec<f64> = c.iter().filter_map(|v| v.as_f64()).collect();
                    if c.len() == 3 {
                        s.translu_color = Color::new(c[0], c[1], c[2]);
                    }
                    s.translu_exponent = e;
                }
            }
            s.noshadow = x.get("noshadow").and_then(|v| v.as_bool()).unwrap_or(false);
            return s;
        }
    }
    let pbr = m.pbr_metallic_roughness();
    let [br, bg, bb, _] = pbr.base_color_factor().map(f64::from);
    let metallic = f64::from(pbr.metallic_factor()).clamp(0.0, 1.0);
    let roughness = f64::from(pbr.roughness_factor()).clamp(0.0, 1.0);
    let transmission = m
        .transmission()
        .map(|t| f64::from(t.transmission_factor()))
        .unwrap_or(0.0)
        .clamp(0.0, 1.0);
    // Diffuse: the base colour minus what metal and transmission take.
    let keep = (1.0 - metallic) * (1.0 - transmission);
    s.diffuse = Color::new(br * keep, bg * keep, bb * keep);
    // Specular: KHR_materials_specular's colour × factor; metal reflects
    // its base colour; a dielectric's highlight is about 4 % grey
    // otherwise, which rayshade's Phong term shows as a faint one.
    let (sf, sc) = match m.specular() {
        Some(sp) => (
            f64::from(sp.specular_factor()),
            sp.specular_color_factor().map(f64::from),
        ),
        None => (1.0, [1.0; 3]),
    };
    let dielectric = 0.04 * sf;
    s.specular = Color::new(
        (sc[0] * dielectric) * (1.0 - metallic) + br * metallic,
        (sc[1] * dielectric) * (1.0 - metallic) + bg * metallic,
        (sc[2] * dielectric) * (1.0 - metallic) + bb * metallic,
    );
    if m.specular().is_some() {
        s.specular = Color::new(sc[0] * sf, sc[1] * sf, sc[2] * sf);
    }
    // roughness = √α, α = √(2/(n+2)) (the exporter's equivalence).
    let alpha = (roughness * roughness).max(1e-4);
    s.specpow = (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 1e4);
    s.reflect = metallic;
    s.transp = transmission;
    if transmission > 0.0 {
        s.body = Color::new(br, bg, bb);
        s.index = m.ior().map(f64::from).unwrap_or(1.5);
    }
    let [er, eg, eb] = m.emissive_factor().map(f64::from);
    s.ambient = Color::new(er, eg, eb);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_the_exporters_encoding() {
        let data: Vec<u8> = (0..=255u8).chain([1, 2]).collect();
        let enc = crate::converters::gltf::back::base64(&data);
        assert_eq!(base64_decode(&enc).as_deref(), Some(&data[..]));
    }

    #[test]
    fn strips_keep_their_winding() {
        let t = assemble(Mode::TriangleStrip, &[0, 1, 2, 3, 4]);
        assert_eq!(t, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]);
        let f = assemble(Mode::TriangleFan, &[0, 1, 2, 3]);
        assert_eq!(f, vec![[0, 1, 2], [0, 2, 3]]);
    }
}
