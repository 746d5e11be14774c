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
//!   node), unless `--up z` (or the file says it was written +Z up);
//! * a file `rayshade convert` wrote gives its scene back: the exact camera,
//!   lights, background, ambient and render settings from the `rayshade`
//!   extras (`native.rs`, docs/export.md "Extras").

mod images;
mod meshes;
mod native;

use native::Native;

use std::cell::OnceCell;
use std::collections::HashMap;
use std::path::Path;

use glam::{DMat4, DVec3};
use gltf::mesh::Mode;

use crate::converters::gltf::back::SCENE_EXTRAS_SCHEMA;
use crate::converters::gltf::spans::{offset_of, JsonSpans};
use crate::converters::import::{
    frame_camera, image_texture, push_node, ImageFiles, ImportOptions, Imported, Namer, Pending,
    SurfaceTextures, UnitBuilder,
};
use crate::converters::{TextureFormat, Up};
use crate::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::limits::MAX_GLTF_NODE_DEPTH;
use crate::proc::mesh::Aabb;
use crate::scene::expr::{ANum, AVec3};
use crate::scene::light::{Light, LightKind, SpotAngles};
use crate::scene::options::{Fov, Resolution};
use crate::scene::texture::ImageComponent;
use crate::scene::transform::Affine;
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
                nodes: g.document.nodes().collect(),
                kids: Vec::new(),
                visited: vec![false; g.document.nodes().len()],
                places: &places,
                up: options.up.unwrap_or(Up::Y),
                up_given: options.up,
                file_up: None,
                native_schema_ok: true,
                up_root: None,
                csg_said: Default::default(),
                light_units: 1.0,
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
                embedded_files: Default::default(),
                file: path,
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
            scene.embedded_files = reader.embedded_files;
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
    // gltf-json's own validation indexes the accessors of POSITION
    // without a bounds check (it panicked): those indices first.
    let mut problems: Vec<(gltf::json::Path, gltf::json::validation::Error)> = Vec::new();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (k, prim) in mesh.primitives.iter().enumerate() {
            let position = gltf::json::validation::Checked::Valid(gltf::Semantic::Positions);
            if let Some(a) = prim.attributes.get(&position) {
                if a.value() >= root.accessors.len() {
                    let p = gltf::json::Path::new()
                        .field("meshes")
                        .index(m)
                        .field("primitives")
                        .index(k)
                        .field("attributes")
                        .key("POSITION");
                    problems.push((p, gltf::json::validation::Error::IndexOutOfBounds));
                }
            }
        }
    }
    if problems.is_empty() {
        root.validate(&root, gltf::json::Path::new, &mut |p, e| {
            problems.push((p(), e))
        });
    }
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
                    read_buffer_file(&file, b.length()).map_err(|e| {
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

/// What an accessor used as `what` must be, when it is not: the types
/// glTF 2.0 allows for each (§3.7.2.1), those the gltf crate can read.
fn kind_problem(acc: &gltf::Accessor, what: &str) -> Option<&'static str> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    let (t, d, normalized) = (acc.data_type(), acc.dimensions(), acc.normalized());
    let ok = match what {
        "POSITION" | "NORMAL" => (t, d) == (T::F32, D::Vec3),
        "TEXCOORD_0" => {
            d == D::Vec2 && (t == T::F32 || (normalized && matches!(t, T::U8 | T::U16)))
        }
        "indices" => d == D::Scalar && !normalized && matches!(t, T::U8 | T::U16 | T::U32),
        _ => true,
    };
    (!ok).then_some(match what {
        "POSITION" | "NORMAL" => "a VEC3 of floats (5126)",
        "TEXCOORD_0" => "a VEC2 of floats, or of normalized unsigned bytes or shorts",
        _ => "a SCALAR of unsigned bytes, shorts or ints (5121, 5123, 5125)",
    })
}

/// A buffer's file: a regular file (not a device or a pipe, which could
/// be read forever: `"uri": "/dev/zero"`), of which the `byteLength` the
/// document declares is read, no more.
fn read_buffer_file(file: &Path, length: usize) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let not_regular = || std::io::Error::other("it is not a regular file");
    if !std::fs::metadata(file)?.is_file() {
        return Err(not_regular());
    }
    // Opened without blocking, should a pipe replace the file meanwhile.
    let mut open = std::fs::OpenOptions::new();
    open.read(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut open, libc::O_NONBLOCK);
    let f = open.open(file)?;
    if !f.metadata()?.is_file() {
        return Err(not_regular());
    }
    let mut data = Vec::new();
    f.take(length as u64).read_to_end(&mut data)?;
    Ok(data)
}

fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        // Two hex digits after `%`, looked at as bytes: the text after a
        // `%` may be any UTF-8 (a fuzzed URI cut a character in two), and
        // `from_str_radix` would take a sign.
        if b[i] == b'%' && i + 2 < b.len() {
            let (hi, lo) = (b[i + 1], b[i + 2]);
            if hi.is_ascii_hexdigit() && lo.is_ascii_hexdigit() {
                let digit = |c: u8| (c as char).to_digit(16).unwrap_or(0) as u8;
                out.push(digit(hi) * 16 + digit(lo));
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
    /// Every node, by index.
    nodes: Vec<gltf::Node<'a>>,
    /// The children of each node that form a forest (`graph.rs`).
    kids: Vec<Vec<usize>>,
    /// The nodes read so far: each is read once.
    visited: Vec<bool>,
    places: &'a Places<'a>,
    /// The up axis the reader turns by: `--up`, else the file's own (its
    /// extras), else glTF's +Y.
    up: Up,
    up_given: Option<Up>,
    /// The up axis the file was written with, when its extras say.
    file_up: Option<Up>,
    /// False when the extras' schema is newer than this reader's: then no
    /// `rayshade` extras are used.
    native_schema_ok: bool,
    /// The writer's root node, when its turn and the reader's cancel.
    up_root: Option<usize>,
    /// Nodes below an unevaluated CSG node already reported (RS961).
    csg_said: std::collections::HashSet<usize>,
    /// What a light intensity of the file is per unit of glTF's (683 when
    /// the extras say it was written for Blender's import).
    light_units: f64,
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
    /// Embedded images kept in the scene when not converting to `.ray`
    /// (`render model.glb`): the renderer reads them from there.
    embedded_files: crate::scene::EmbeddedFiles,
    /// The file being read (embedded images are named after it).
    file: &'a Path,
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
        let children: Vec<Vec<usize>> = self
            .nodes
            .iter()
            .map(|n| n.children().map(|c| c.index()).collect())
            .collect();
        let (kids, problems) = super::graph::node_forest(&children);
        for p in problems {
            self.places.report(
                self.pending,
                Diagnostic::new(codes::INVALID_MESH_FILE, p.message).with_help(
                    "glTF nodes form trees: each node is the child of at most one node, and never its own ancestor",
                ),
                &p.path,
                p.label,
            );
        }
        self.kids = kids;
        let mut is_child = vec![false; self.nodes.len()];
        for k in self.kids.iter().flatten() {
            is_child[*k] = true;
        }
        let gltf_scene = self
            .doc
            .default_scene()
            .or_else(|| self.doc.scenes().next());
        let settings = gltf_scene.as_ref().and_then(|s| self.scene_native(s));
        let listed: Vec<usize> = match gltf_scene {
            Some(s) => s.nodes().map(|n| n.index()).collect(),
            // No scene: every node that is nobody's child.
            None => (0..self.nodes.len()).filter(|&i| !is_child[i]).collect(),
        };
        // Each root once (a node is read once: where it is met first).
        let mut seen = vec![false; self.nodes.len()];
        let mut roots: Vec<gltf::Node> = Vec::new();
        for i in listed {
            if !std::mem::replace(&mut seen[i], true) {
                roots.push(self.nodes[i].clone());
            }
        }
        seen.fill(false);
        let up = up_matrix(self.up);
        let mut camera_done = false;
        let mut lights = Vec::new();
        if let [root] = &roots[..] {
            self.up_root = self.is_up_root(root).then_some(root.index());
        }
        let up_of = |this: &Self, n: &gltf::Node| match this.up_root == Some(n.index()) {
            true => DMat4::IDENTITY,
            false => up,
        };
        for root in &roots {
            // The writer's root stands for rayshade's World: when it adds no
            // transform of its own, its children are the World's objects
            // (a plane in a `list` would be clipped to the list's box).
            let flat = self.up_root == Some(root.index())
                || (root.mesh().is_none()
                    && mat(root.transform().matrix()) == DMat4::IDENTITY
                    && Native::of(root.extras(), "").is_some_and(|x| x.has("up")));
            let tops: Vec<NodeId> = match flat {
                true => root
                    .children()
                    .filter_map(|c| self.node(scene, buffers, &c, up_of(self, root), 1))
                    .collect(),
                false => self
                    .node(scene, buffers, root, up_of(self, root), 0)
                    .into_iter()
                    .collect(),
            };
            for id in tops {
                if self.up == Up::Y && self.up_root != Some(root.index()) {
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
        let mut stack: Vec<(gltf::Node, DMat4)> =
            roots.iter().map(|n| (n.clone(), up_of(self, n))).collect();
        while let Some((n, parent)) = stack.pop() {
            if std::mem::replace(&mut seen[n.index()], true) {
                continue;
            }
            let world = parent * self.local_matrix(&n);
            if let (Some(cam), false) = (n.camera(), camera_done) {
                camera_done = self.camera(scene, &cam, n.index(), &world);
            }
            if let Some(l) = n.light() {
                lights.push((l, world));
            }
            for &c in &self.kids[n.index()] {
                stack.push((self.nodes[c].clone(), world));
            }
        }
        // In the file's order (the writer's: the scene's order).
        lights.sort_by_key(|(l, _): &(gltf::khr_lights_punctual::Light, DMat4)| l.index());
        for (l, world) in lights {
            self.light(scene, &l, &world);
        }
        if let Some(mut n) = settings {
            native::settings(&mut n, scene);
            self.report_native(n);
        }
        if !camera_done {
            let b = self.bounds;
            frame_camera(scene, &b);
        }
    }

    /// The glTF scene's `rayshade` extras, when its schema is one this
    /// reader knows; sets the up axis the file was written with (and turns
    /// by it, unless `--up` says otherwise).
    fn scene_native(&mut self, s: &gltf::Scene) -> Option<Native> {
        let mut n = Native::of(s.extras(), &format!("scenes[{}]", s.index()))?;
        let schema = n.num("schema");
        if let Some(v) = schema.filter(|&v| v > f64::from(SCENE_EXTRAS_SCHEMA)) {
            self.native_schema_ok = false;
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::NATIVE_VALUES_IGNORED,
                    format!(
                        "the file was written by a newer rayshade (extras schema {v}; this one reads schema {SCENE_EXTRAS_SCHEMA}): its `rayshade` extras are not used, the scene is read from standard glTF"
                    ),
                )
                .with_help("convert the .ray scene with this version, or read the file with the newer one"),
                &n.path("schema"),
                "newer schema",
            );
            return None;
        }
        self.file_up = match n.text("up").as_deref() {
            Some("y") => Some(Up::Y),
            Some("z") => Some(Up::Z),
            Some(_) => {
                n.problems.push(native::Problem {
                    path: n.path("up"),
                    expected: "\"y\" or \"z\"",
                });
                None
            }
            None => None,
        };
        if let (None, Some(up)) = (self.up_given, self.file_up) {
            self.up = up;
        }
        if n.text("lights_for").as_deref() == Some("blender") {
            self.light_units = crate::converters::gltf::back::BLENDER_LUMENS_PER_WATT;
        }
        Some(n)
    }

    /// An element's `rayshade` extras (`at`: the element's path), unless
    /// the file's schema is unknown.
    fn native(&self, extras: &gltf::json::Extras, at: &str) -> Option<Native> {
        Native::of(extras, at).filter(|_| self.native_schema_ok)
    }

    /// Where the extras' positions are in the reader's coordinates.
    fn native_frame(&self) -> native::Frame {
        native::Frame::new(self.file_up.unwrap_or(Up::Y), self.up)
    }

    /// Warning RS962 for each value of the wrong form.
    fn report_native(&mut self, n: Native) {
        for p in n.problems {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::NATIVE_VALUES_IGNORED,
                    format!("`{}` is not {}; the standard glTF value is read instead", p.path, p.expected),
                )
                .with_help("the file's `rayshade` extras were edited or damaged; re-export the .ray scene for exact values"),
                &p.path,
                "not read",
            );
        }
    }

    /// Info RS962: an element moved since the export, so its exact values
    /// are not used.
    fn report_edited(&mut self, what: &str, path: &str) {
        self.places.report(
            self.pending,
            Diagnostic::new(
                codes::NATIVE_VALUES_IGNORED,
                format!(
                    "{what} is no longer where its `rayshade` extras say (it was changed after the export): it is read from standard glTF, not restored exactly"
                ),
            )
            .with_severity(crate::diagnostic::Severity::Info),
            path,
            "edited",
        );
    }

    /// How far two positions may differ and still be the same: glTF's f32
    /// and the turn of the up axis round at about 1e-7 of the scene.
    fn same_place(&self, a: DVec3, b: DVec3) -> bool {
        let size = if self.bounds.is_empty() {
            0.0
        } else {
            self.bounds.size().max_element()
        };
        let scale = size.max(a.length()).max(b.length()).max(1.0);
        (a - b).length() <= 1e-4 * scale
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
        if depth > MAX_GLTF_NODE_DEPTH {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::INVALID_MESH_FILE,
                    format!("the node hierarchy is more than {MAX_GLTF_NODE_DEPTH} levels deep at node {}; the deeper nodes are left out", n.index()),
                ),
                &format!("nodes[{}].children", n.index()),
                "children this deep",
            );
            return None;
        }
        if std::mem::replace(&mut self.visited[n.index()], true) {
            return None;
        }
        let local = self.local_matrix(n);
        let world = parent * local;
        let mut native = self.native(n.extras(), &format!("nodes[{}]", n.index()));
        let primitive = native.as_mut().and_then(|x| {
            self.csg_not_read_back(x, n);
            native::primitive(x)
        });
        let primitive = primitive.filter(|(kind, to_node)| {
            let same = n
                .mesh()
                .is_some_and(|m| mesh_is(&m, kind, to_node.as_ref()));
            if !same {
                self.report_edited(
                    &format!("the mesh of node {}", n.index()),
                    &format!("nodes[{}].mesh", n.index()),
                );
            }
            same
        });
        if let Some(x) = native {
            self.report_native(x);
        }
        let mut parts = Vec::new();
        if let (Some(mesh), Some((kind, to_node))) = (n.mesh(), primitive) {
            // A sphere or plane the writer tessellated: put back as it was.
            let material = mesh.primitives().next().map(|p| p.material());
            if let Some(m) = material {
                let surface = self.material(scene, m, buffers);
                if let NodeKind::Sphere { radius, center } = kind {
                    let box_corners = Aabb::of_points([center - radius, center + radius]);
                    for c in box_corners.corners() {
                        let c = to_node.map_or(c, |t| t.point(c));
                        self.bounds.add(world.transform_point3(c));
                    }
                }
                let id = push_node(scene, kind, Binding::Explicit(surface), Span::default());
                if let Some(t) = to_node {
                    let m = DMat4::from_cols_array_2d(&[
                        [t.m[0][0], t.m[0][1], t.m[0][2], 0.0],
                        [t.m[1][0], t.m[1][1], t.m[1][2], 0.0],
                        [t.m[2][0], t.m[2][1], t.m[2][2], 0.0],
                        [t.t[0], t.t[1], t.t[2], 1.0],
                    ]);
                    scene.nodes[id.0 as usize].transforms =
                        vec![matrix_op(&m, Span::default())].into_boxed_slice();
                }
                parts.push(id);
            }
        } else if let Some(mesh) = n.mesh() {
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
        for k in 0..self.kids[n.index()].len() {
            let c = self.nodes[self.kids[n.index()][k]].clone();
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

    /// Info RS961 for a CSG node the export left unevaluated.
    fn csg_not_read_back(&mut self, native: &mut Native, n: &gltf::Node) {
        if native.bool("csg_unevaluated") != Some(true) {
            return;
        }
        // The writer flags the nodes below an unevaluated one too: said once.
        self.csg_said.extend(n.children().map(|c| c.index()));
        if !self.csg_said.contains(&n.index()) {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::NOT_READ_BACK,
                    format!(
                        "node {}{} is a CSG object the export could not evaluate (RS903): the file holds its operands as they were, so they come back as plain objects, each whole",
                        n.index(),
                        n.name().map(|s| format!(" `{s}`")).unwrap_or_default()
                    ),
                )
                .with_help("fix the operand the export reported, or convert the .ray scene itself"),
                &native.path("csg_unevaluated"),
                "unevaluated",
            );
        }
    }

    /// A node's matrix; the identity for the root node of a file this
    /// reader turns back as its writer turned it (its rotation and the
    /// turn back cancel, so positions keep their digits).
    fn local_matrix(&self, n: &gltf::Node) -> DMat4 {
        match self.up_root == Some(n.index()) {
            true => DMat4::IDENTITY,
            false => mat(n.transform().matrix()),
        }
    }

    /// Whether `n` is the writer's root node turning rayshade's +Z onto
    /// glTF's +Y, and the reader turns it back.
    fn is_up_root(&self, n: &gltf::Node) -> bool {
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let turned = n.transform().decomposed() == ([0.0; 3], [-h, 0.0, 0.0, h], [1.0; 3]);
        let ours = Native::of(n.extras(), "").is_some_and(|x| x.has("up"));
        self.up == Up::Y && self.file_up == Some(Up::Y) && ours && turned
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
        // The gltf crate reads each attribute as the specification types it
        // (and panicked on other types): what it allows, checked first.
        if let Some(allowed) = kind_problem(acc, what) {
            return problem(
                self,
                format!("{what} must be {allowed}"),
                ".componentType",
                "not allowed here",
            );
        }
        let size = acc.size();
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            if n > acc.count() {
                let m = format!("{n} sparse elements, more than its {}", acc.count());
                return problem(self, m, ".sparse.count", "too many");
            }
            let (indices, values) = (sparse.indices(), sparse.values());
            for (view, offset, elem, field) in [
                (
                    indices.view(),
                    indices.offset(),
                    indices.index_type().size(),
                    ".sparse.indices",
                ),
                (values.view(), values.offset(), size, ".sparse.values"),
            ] {
                if let Err((m, label)) = self.fits(&view, offset, elem, elem, n, buffers) {
                    return !m.is_empty() && problem(self, m, field, label);
                }
            }
        }
        let Some(view) = acc.view() else {
            if acc.sparse().is_some() {
                return true;
            }
            return problem(
                self,
                "it has no bufferView (all zeros); rayshade would get nothing but degenerate faces"
                    .into(),
                "",
                "no bufferView",
            );
        };
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            let m = format!(
                "bufferView {} has a byteStride of {stride}, less than the {size} bytes of an element",
                view.index()
            );
            return problem(self, m, ".bufferView", "stride too small");
        }
        match self.fits(&view, acc.offset(), stride, size, acc.count(), buffers) {
            Ok(()) => true,
            Err((m, label)) => !m.is_empty() && problem(self, m, ".bufferView", label),
        }
    }

    /// Whether `count` elements of `size` bytes, `stride` apart from
    /// `offset`, lie in a view, and the view in its buffer's data. `Err`
    /// with the message and label; also `Err` (with nothing to say) when
    /// the buffer could not be loaded, which was reported already.
    fn fits(
        &self,
        view: &gltf::buffer::View,
        offset: usize,
        stride: usize,
        size: usize,
        count: usize,
        buffers: &[Option<Vec<u8>>],
    ) -> Result<(), (String, &'static str)> {
        let buffer = view.buffer();
        let Some(Some(data)) = buffers.get(buffer.index()) else {
            return Err((String::new(), ""));
        };
        if count == 0 {
            return Ok(());
        }
        let need = stride
            .checked_mul(count - 1)
            .and_then(|n| n.checked_add(offset))
            .and_then(|n| n.checked_add(size));
        match need {
            Some(need) if need <= view.length() => {}
            _ => {
                return Err((
                    format!(
                        "its {count} elements need {} bytes of bufferView {}, which has {}",
                        need.map_or("more".to_string(), |n| n.to_string()),
                        view.index(),
                        view.length()
                    ),
                    "too many for the view",
                ))
            }
        }
        let view_end = view.offset().saturating_add(view.length());
        if view_end > data.len() {
            let whole = self.places.buffer_bytes(&buffer, view.offset(), view_end);
            return Err((
                format!(
                    "its bufferView {} covers {whole}, which has {} bytes",
                    view.index(),
                    data.len()
                ),
                "view past the buffer's end",
            ));
        }
        Ok(())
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
        let mut native = m
            .index()
            .and_then(|i| self.native(m.extras(), &format!("materials[{i}]")));
        let mut s = native
            .as_mut()
            .and_then(native::surface)
            .unwrap_or_else(|| surface_from_pbr(&m));
        if let Some(mut n) = native {
            self.textures_not_read_back(&mut n);
            self.report_native(n);
        }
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

    /// Info RS961 for the textures the export dropped or baked.
    fn textures_not_read_back(&mut self, n: &mut Native) {
        let list = |names: &[String]| {
            names
                .iter()
                .map(|t| format!("`{t}`"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if let Some(dropped) = n.texts("textures_dropped").filter(|t| !t.is_empty()) {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::NOT_READ_BACK,
                    format!(
                        "the export dropped this material's {} texture{}: the file does not hold {}, so the surface comes back untextured",
                        list(&dropped),
                        if dropped.len() == 1 { "" } else { "s" },
                        if dropped.len() == 1 { "it" } else { "them" },
                    ),
                )
                .with_help("convert the .ray scene itself where the textures matter"),
                &n.path("textures_dropped"),
                "not in the file",
            );
        }
        if let Some(baked) = n.texts("textures_baked").filter(|t| !t.is_empty()) {
            self.places.report(
                self.pending,
                Diagnostic::new(
                    codes::NOT_READ_BACK,
                    format!(
                        "the export baked this material's {} texture{} into its base colour image: {} back as an `image` texture of the diffuse colour, at the image's resolution and with its sRGB values",
                        list(&baked),
                        if baked.len() == 1 { "" } else { "s" },
                        if baked.len() == 1 { "it comes" } else { "they come" },
                    ),
                ),
                &n.path("textures_baked"),
                "baked",
            );
        }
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
        // The textures rayshade has no place for: (present, what, why, where).
        let unsupported = [
            (
                pbr.metallic_roughness_texture().is_some(),
                "metallic-roughness textures",
                "rayshade's reflect and specpow are one number per surface",
                "pbrMetallicRoughness.metallicRoughnessTexture",
            ),
            (
                m.normal_texture().is_some(),
                "normal maps",
                "rayshade has none",
                "normalTexture",
            ),
            (
                m.occlusion_texture().is_some(),
                "occlusion maps",
                "rayshade computes shadows itself",
                "occlusionTexture",
            ),
            (
                m.emissive_texture().is_some(),
                "emissive textures",
                "the emissive factor becomes `ambient`, untextured",
                "emissiveTexture",
            ),
        ];
        let mut dropped: Vec<(&'static str, &'static str, String)> = unsupported
            .into_iter()
            .filter(|&(present, ..)| present)
            .map(|(_, what, why, field)| (what, why, format!("{at}.{field}")))
            .collect();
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

    /// Sets the camera from a perspective camera; false for others.
    fn camera(
        &mut self,
        scene: &mut Scene,
        cam: &gltf::Camera,
        node_index: usize,
        world: &DMat4,
    ) -> bool {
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
        let at = format!("cameras[{}]", cam.index());
        if let Some(mut n) = self.native(cam.extras(), &at) {
            let c = native::camera(&mut n, &self.native_frame());
            if c.eye.is_some_and(|e| !self.same_place(e, eye)) {
                self.report_edited("the camera", &format!("nodes[{}]", node_index));
            } else {
                restore_camera(scene, c);
            }
            self.report_native(n);
        }
        true
    }

    fn light(&mut self, scene: &mut Scene, l: &gltf::khr_lights_punctual::Light, world: &DMat4) {
        let position = world.transform_point3(DVec3::ZERO);
        let forward = world.transform_vector3(-DVec3::Z).normalize_or_zero();
        let at = format!("extensions.KHR_lights_punctual.lights[{}]", l.index());
        let mut native = self.native(l.extras(), &at);
        let light = match native.as_mut() {
            Some(n) => self.native_light(n, position, forward, &at),
            None => Err(()),
        };
        let light = match light {
            Ok(Some(light)) => Some(light),
            // The reference's default light, written for a scene without
            // lights: the scene read back has none either.
            Ok(None) => None,
            Err(()) => {
                let mut light = self.standard_light(l, position, forward);
                if let Some(n) = native.as_mut() {
                    if let Some(c) = n.color("color") {
                        light.color = c;
                    }
                    light.noshadow = n.bool("noshadow").unwrap_or(false);
                }
                Some(light)
            }
        };
        scene.lights.extend(light);
        if let Some(n) = native {
            self.report_native(n);
        }
    }

    /// A light from its extras: `Ok(None)` for the default light the
    /// writer adds to a scene without any; `Err` when the extras do not
    /// hold the light (files from before schema 1 hold only its colour)
    /// or it was moved since.
    fn native_light(
        &mut self,
        n: &mut Native,
        position: DVec3,
        forward: DVec3,
        at: &str,
    ) -> Result<Option<Light>, ()> {
        let default = n.bool("default").unwrap_or(false);
        let kind = native::light_kind(n, &self.native_frame());
        if default {
            // Written from (1, −1, 1), turned like the scene.
            let d = self
                .native_frame()
                .map(DVec3::new(1.0, -1.0, 1.0).normalize());
            return match same_direction(d, -forward) {
                true => Ok(None),
                false => {
                    self.report_edited("the default light", at);
                    Err(())
                }
            };
        }
        let kind = kind.ok_or(())?;
        let (anchor, is_direction) = native::anchor(&kind);
        let moved = match is_direction {
            true => !same_direction(anchor, -forward),
            false => !self.same_place(anchor, position),
        };
        if moved {
            self.report_edited("this light", at);
            return Err(());
        }
        let color = n.color("color").ok_or(())?;
        Ok(Some(Light {
            color,
            kind,
            noshadow: n.bool("noshadow").unwrap_or(false),
            span: Span::default(),
        }))
    }

    /// A light from KHR_lights_punctual alone, the writer's mapping
    /// inverted (docs/export.md, "Lights"): a viewer shows a diffuse
    /// surface lit by I lux as ρ·I·cos/π, rayshade as kd·C·cos, so C = I/π;
    /// a point or spot light of I candela gives I/d², taken at the scene's
    /// centre, as rayshade's lights do not fall off.
    fn standard_light(
        &self,
        l: &gltf::khr_lights_punctual::Light,
        position: DVec3,
        forward: DVec3,
    ) -> Light {
        use gltf::khr_lights_punctual::Kind;
        let [r, g, b] = l.color().map(f64::from);
        let intensity = f64::from(l.intensity()) / self.light_units / std::f64::consts::PI;
        let center = if self.bounds.is_empty() {
            DVec3::ZERO
        } else {
            self.bounds.center()
        };
        let at_center = |k: f64| k / (position - center).length_squared().max(1e-12);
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
        Light {
            color: Color::new(r * strength, g * strength, b * strength),
            kind,
            noshadow: false,
            span: Span::default(),
        }
    }
}

/// Whether two unit vectors are one direction: glTF's f32 rotations round
/// at about 1e-7, whatever the scene's size (unlike positions,
/// `GltfReader::same_place`).
fn same_direction(a: DVec3, b: DVec3) -> bool {
    (a - b).length() <= 1e-4
}

/// Whether a mesh is still the sphere or plane its node's extras say it
/// was tessellated from (and not edited since), by its accessors' bounds
/// (which glTF requires): a sphere's box within 2 % of its radius (the
/// tessellation lies inside it by at most the tolerance), a plane's box
/// centred on the plane.
fn mesh_is(mesh: &gltf::Mesh, kind: &NodeKind, to_node: Option<&Affine>) -> bool {
    let mut b = Aabb::default();
    for p in mesh.primitives() {
        let bb = p.bounding_box();
        b.add(DVec3::from(bb.min.map(f64::from)));
        b.add(DVec3::from(bb.max.map(f64::from)));
    }
    if b.is_empty() {
        return false;
    }
    // The primitive's frame in the node's.
    let map = |p: DVec3| to_node.map_or(p, |t| t.point(p));
    match *kind {
        NodeKind::Sphere { radius, center } => {
            let mut want = Aabb::default();
            for c in Aabb::of_points([center - radius, center + radius]).corners() {
                want.add(map(c));
            }
            let tol = 0.02 * want.size().max_element();
            (b.min - want.min).abs().max_element() <= tol
                && (b.max - want.max).abs().max_element() <= tol
        }
        NodeKind::Plane { point, normal } => {
            // The mapped plane's normal, from two directions in it.
            let u = normal.any_orthonormal_vector();
            let v = normal.cross(u);
            let along = |d: DVec3| to_node.map_or(d, |t| t.vector(d));
            let (p, n) = (map(point), along(u).cross(along(v)).normalize_or_zero());
            (b.center() - p).dot(n).abs() <= 1e-3 * b.size().max_element().max(1e-12)
        }
        _ => false,
    }
}

/// The camera as the extras hold it, over what glTF gave.
fn restore_camera(scene: &mut Scene, c: native::Camera) {
    let span = Span::default();
    let cam = &mut scene.camera;
    if let Some(v) = c.eye {
        cam.eye.set(v, span);
    }
    if let Some(v) = c.look {
        cam.look.set(v, span);
    }
    if let Some(v) = c.up {
        cam.up.set(v, span);
    }
    if let Some(v) = c.fov {
        cam.fov.set(v, span);
    }
    if let Some(v) = c.screen {
        scene.options.screen.set(v, span);
    }
    if let Some(v) = c.aperture.filter(|&a| a != 0.0) {
        cam.aperture.set(v, span);
    }
    if let Some(Some(v)) = c.focaldist {
        cam.focaldist.set(Some(v), span);
    }
    if let Some(Some(v)) = c.eyesep {
        cam.eyesep.set(Some(v), span);
    }
}

/// A surface from a glTF material's PBR values: the inverse of
/// `converters/material.rs` (docs/import.md, "Materials"), with the
/// emissive factor as `ambient` (a glowing surface shows its colour lit or
/// not, as rayshade's ambient term does).
fn surface_from_pbr(m: &gltf::Material) -> Surface {
    let pbr = m.pbr_metallic_roughness();
    let p = crate::converters::material::Pbr {
        base_color: pbr.base_color_factor().map(f64::from),
        metallic: f64::from(pbr.metallic_factor()),
        roughness: f64::from(pbr.roughness_factor()),
        specular: m.specular().map(|sp| {
            (
                f64::from(sp.specular_factor()),
                sp.specular_color_factor().map(f64::from),
            )
        }),
        ior: m.ior().map(f64::from),
        transmission: m.transmission().map(|t| f64::from(t.transmission_factor())),
        volume: m.volume().map(|v| {
            (
                v.attenuation_color().map(f64::from),
                f64::from(v.attenuation_distance()),
            )
        }),
        translucency: None,
        approximations: Vec::new(),
    };
    let mut s = crate::converters::material::surface_from_pbr(&p);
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
}
