//! The Wavefront OBJ + MTL reader: a front end into the scene model.
//!
//! Hand-written rather than on `tobj` (the design card's choice), because
//! tobj cannot give what this reader must: its `LoadError` has no line or
//! column and ends the whole load at the first bad token, so a file with
//! one bad number would give nothing; and it triangulates polygons as fans,
//! which is wrong for concave ones. This reader is one pass over the text
//! with byte offsets for every element, reports each problem at its place
//! and leaves only the element concerned out.
//!
//! What becomes what (see `docs/import.md`):
//! * `f` with 3 corners → `triangle` (Phong `triangle` with `vn` or in a
//!   smoothing group `s N`, see [`Smoothing`];
//!   `triangleuv` with `vt`); with more → `poly` when planar and without
//!   normals or uvs, else triangles from a constrained Delaunay
//!   triangulation in the polygon's plane (never a fan);
//! * `o`/`g` → a named object per group (instanced once in the World);
//! * `usemtl` → the surface of that name from the `mtllib` files;
//! * groups of [`GRID_THRESHOLD`](crate::converters::import::GRID_THRESHOLD)
//!   faces or more → a `grid`.
//!
//! Indices refer to elements defined before the face (negative ones count
//! back from the last), as the OBJ specification says; a face that refers
//! to elements defined after it is built once the whole file is read, as
//! other readers do, with a note (RS951, info).

mod mtl;

use std::collections::HashMap;
use std::path::Path;

use glam::{DVec2, DVec3};

use crate::converters::import::{
    aggregate, apply_textures, decode_text, define_object, frame_camera, push_node, ImageFiles,
    ImportOptions, Imported, Namer, Pending, SurfaceTextures, UnitBuilder,
};
use crate::converters::Up;
use crate::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::proc::mesh::Aabb;
use crate::proc::tessellate::poly::{newell_normal, triangulate_polygon};
use crate::scene::geometry::Triangle;
use crate::scene::transform::normalize_like_reference;
use crate::scene::{Binding, NodeId, NodeKind, Scene, Surface, SurfaceId, SurfaceOrigin};
use crate::span::Span;
use mtl::{read_mtl, MtlSink};

/// Reads the bytes of an OBJ file (and the MTL libraries it names,
/// beside it) into a scene.
pub fn read_obj(path: &Path, bytes: Vec<u8>, options: &ImportOptions) -> Imported {
    let mut diagnostics = Diagnostics::new();
    let text = decode_text(path, bytes, &mut diagnostics);
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    read_obj_text(path, text, &dir, options, diagnostics)
}

/// Reads OBJ text; `dir` is where `mtllib` names are looked up.
pub fn read_obj_text(
    path: &Path,
    text: String,
    dir: &Path,
    options: &ImportOptions,
    mut diagnostics: Diagnostics,
) -> Imported {
    let mut unit = UnitBuilder::new(path, text);
    let mut scene = Scene::new(Default::default());
    let mut pending = Pending::default();
    let header = Header::read(unit.main_text());
    if let Some(span) = header.by_rayshade {
        pending.push(
            Diagnostic::new(
                codes::NOT_READ_BACK,
                "this OBJ file was written by `rayshade convert`: OBJ holds the meshes and their materials, not the scene's camera, lights, background or render settings, so the scene read back has rayshade's defaults and a camera framed on the mesh",
            )
            .with_help("convert the .ray scene to .glb for a file that keeps them"),
            span,
            "written by rayshade",
        );
    }
    let mut reader = ObjReader {
        up: options.up.or(header.up),
        positions: Vec::new(),
        uvs: Vec::new(),
        normals: Vec::new(),
        groups: Vec::new(),
        group_index: HashMap::new(),
        current_group: None,
        ungrouped: Group::default(),
        materials: HashMap::new(),
        material_uses: Vec::new(),
        current_material: None,
        libraries: Vec::new(),
        libraries_named: 0,
        dropped_kinds: Vec::new(),
        corners: Vec::new(),
        scratch: Vec::new(),
        face_nodes: Vec::new(),
        faces: 0,
        smoothing: Smoothing::default(),
        forward: Vec::new(),
        corner_spans: Vec::new(),
    };
    reader.parse(unit.main_text(), &mut scene, &mut pending);
    reader.resolve_forward(&mut scene, &mut pending);

    // Material libraries: appended to the unit so their diagnostics point
    // into them.
    let mut surface_namer = Namer::default();
    let mut found: HashMap<String, SurfaceId> = HashMap::new();
    let mut textures = SurfaceTextures::new();
    let mut images = ImageFiles::default();
    for (lib, span) in std::mem::take(&mut reader.libraries) {
        let file = dir.join(&lib);
        let mtl = match std::fs::read(&file) {
            Ok(b) => String::from_utf8_lossy(&b).into_owned(),
            Err(e) => {
                pending.push(
                    Diagnostic::new(
                        codes::MISSING_MATERIAL_LIBRARY,
                        format!("cannot read the material library `{lib}`: {e}"),
                    )
                    .with_help(format!(
                        "put `{lib}` beside the OBJ file ({}); until then its materials get rayshade's default surface",
                        dir.display()
                    )),
                    span,
                    "named here",
                );
                continue;
            }
        };
        let base = unit.add_file(&file, &mtl);
        let mtl_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        read_mtl(
            unit.text_from(base, mtl.len()),
            base,
            &mtl_dir,
            &mut scene,
            &mut pending,
            &mut MtlSink {
                namer: &mut surface_namer,
                found: &mut found,
                textures: &mut textures,
                images: &mut images,
                output_dir: options.output_dir.as_deref().unwrap_or(dir),
                copy: options.output_dir.is_some(),
                texture_format: options.texture_format,
            },
        );
    }

    // Bind the `usemtl` names to the surfaces found. A name no library
    // defines still gets a surface of its own, named after it, with the
    // default surface's values: the `.ray` written keeps the structure and
    // the user fills the surfaces in. Without any `mtllib` that is one
    // warning for the file, else one per name.
    let no_library = reader.libraries_named == 0;
    let mut missing: Vec<(String, Span)> = Vec::new();
    let mut binding_of = Vec::with_capacity(reader.material_uses.len());
    for (name, span) in &reader.material_uses {
        let id = match found.get(name) {
            Some(&s) => s,
            None => {
                missing.push((name.clone(), *span));
                let mut s = Surface::default_surface();
                s.name = Some(surface_namer.name(name, "material").into());
                s.origin = SurfaceOrigin::CopyOf(SurfaceId::DEFAULT);
                s.span = *span;
                let id = SurfaceId(scene.surfaces.len() as u32);
                scene.surfaces.push(s);
                found.insert(name.clone(), id);
                id
            }
        };
        binding_of.push(Binding::Explicit(id));
    }
    if no_library && !missing.is_empty() {
        let (first, span) = &missing[0];
        let list: Vec<&str> = missing.iter().take(8).map(|(n, _)| n.as_str()).collect();
        let more = if missing.len() > 8 {
            format!(" and {} more", missing.len() - 8)
        } else {
            String::new()
        };
        pending.push(
            Diagnostic::new(
                codes::UNDEFINED_MATERIAL,
                format!(
                    "the file uses {} material{} ({}{more}) but names no material library (`mtllib`)",
                    missing.len(),
                    if missing.len() == 1 { "" } else { "s" },
                    list.join(", ")
                ),
            )
            .with_help(format!(
                "each gets a surface of its name with rayshade's default values (white plastic); `{first}` and the others can be edited in the .ray file, or add `mtllib FILE.mtl` to the OBJ file"
            )),
            *span,
            "first used here",
        );
    } else {
        for (name, span) in &missing {
            pending.push(
                Diagnostic::new(
                    codes::UNDEFINED_MATERIAL,
                    format!("material `{name}` is not defined in the material libraries read"),
                )
                .with_help("its faces get a surface of this name with rayshade's default values (white plastic)"),
                *span,
                "used here",
            );
        }
    }
    let mut without_uv = HashMap::new();
    reader.finish(
        &mut scene,
        &binding_of,
        options,
        &textures,
        &mut without_uv,
        &mut pending,
    );
    report_without_uv(&scene, &without_uv, &mut pending);
    crate::converters::import::canonical_order(&mut scene);
    let unit = unit.finish();
    pending.flush(&unit.map, &mut diagnostics);
    scene.source = unit;
    Imported {
        scene,
        diagnostics,
        files: images.files,
    }
}

/// What the leading comment lines of a file `rayshade convert` wrote say
/// (docs/export.md, "OBJ"): the `# rayshade …` line that marks it, and the
/// up axis it was written with (`# rayshade up: y`).
struct Header {
    by_rayshade: Option<Span>,
    up: Option<Up>,
}

impl Header {
    fn read(text: &str) -> Header {
        let mut h = Header {
            by_rayshade: None,
            up: None,
        };
        let mut offset = 0u32;
        for raw in text.split_inclusive('\n') {
            let line = raw.trim_end_matches(['\n', '\r']);
            let start = offset;
            offset += raw.len() as u32;
            if line.trim().is_empty() {
                continue;
            }
            let Some(comment) = line.strip_prefix("# rayshade ") else {
                // The header is the comments before the first statement.
                if line.starts_with('#') {
                    continue;
                }
                break;
            };
            if h.by_rayshade.is_none() {
                h.by_rayshade = Some(Span::new(start, start + line.len() as u32));
            }
            if let Some(axis) = comment.strip_prefix("up: ") {
                h.up = match axis.split_whitespace().next() {
                    Some("y") => Some(Up::Y),
                    Some("z") => Some(Up::Z),
                    _ => h.up,
                };
            }
        }
        h
    }
}

/// One `o`/`g` group's faces.
#[derive(Default)]
struct Group {
    name: String,
    span: Span,
    members: Vec<NodeId>,
    bounds: Aabb,
    /// Polygons (more than three corners) written as triangles, the
    /// triangles they gave, and the first such polygon (reported once per
    /// group, RS958).
    triangulated: (usize, usize, Span),
}

/// A face corner: indices (0-based) into positions, uvs, normals.
#[derive(Clone, Copy)]
pub(crate) struct Corner {
    pub v: u32,
    pub vt: Option<u32>,
    pub vn: Option<u32>,
}

struct ObjReader {
    up: Option<Up>,
    positions: Vec<DVec3>,
    uvs: Vec<DVec2>,
    normals: Vec<DVec3>,
    groups: Vec<Group>,
    group_index: HashMap<String, usize>,
    current_group: Option<usize>,
    ungrouped: Group,
    /// `usemtl` names → index into `material_uses`.
    materials: HashMap<String, u32>,
    /// Each distinct `usemtl` name with its first use.
    material_uses: Vec<(String, Span)>,
    current_material: Option<u32>,
    libraries: Vec<(String, Span)>,
    /// `mtllib` statements seen (read or not).
    libraries_named: usize,
    /// Statement kinds left out (reported once each).
    dropped_kinds: Vec<&'static str>,
    corners: Vec<Corner>,
    scratch: Vec<DVec3>,
    face_nodes: Vec<NodeId>,
    faces: usize,
    smoothing: Smoothing,
    /// Faces that refer to elements defined after them.
    forward: Vec<ForwardFace>,
    /// Scratch: the tokens of the face being read.
    corner_spans: Vec<Span>,
}

/// A face with a forward reference, kept with the state it was read in.
struct ForwardFace {
    corners: Vec<Corner>,
    /// Each corner's token.
    corner_spans: Vec<Span>,
    span: Span,
    group: Option<usize>,
    material: Option<u32>,
    smoothing: u32,
}

/// Smoothing groups (`s N`): the vertex normals of faces that have none,
/// averaged over the faces of the same group around each vertex position.
///
/// Each face corner adds its face's unit normal weighted by the corner's
/// angle (as Blender does: a vertex normal that does not depend on how the
/// faces around it happen to be split into triangles) to the sum of its
/// (group, position); the triangles of faces without `vn` are built with
/// their face normal and get the sums, normalized, once every face is read
/// ([`Smoothing::apply`]). Positions are the same when their coordinates
/// are bit for bit equal, whatever their index: files that repeat a vertex
/// at a uv seam still get one normal there.
#[derive(Default)]
struct Smoothing {
    /// The current group; 0 is `s off` / `s 0`.
    group: u32,
    /// Position bits → the first vertex index with them.
    first_at: HashMap<[u64; 3], u32>,
    /// Vertex index → its canonical index (`u32::MAX`: not looked up yet).
    canonical: Vec<u32>,
    /// (group, canonical vertex) → angle-weighted sum of face normals.
    sums: HashMap<(u32, u32), DVec3>,
    /// Triangles waiting for their normals: node, group, canonical vertex
    /// of each corner (`u32::MAX`: a point added where edges cross, which
    /// keeps the face normal).
    waiting: Vec<(NodeId, u32, [u32; 3])>,
    /// Scratch: the corners of the triangles of one face.
    corner_of: Vec<[u32; 3]>,
}

impl Smoothing {
    fn canonical(&mut self, v: u32, positions: &[DVec3]) -> u32 {
        let i = v as usize;
        if self.canonical.len() <= i {
            self.canonical.resize(positions.len().max(i + 1), u32::MAX);
        }
        if self.canonical[i] == u32::MAX {
            // `+ 0.0` makes −0 and +0 the same point.
            let key = (positions[i] + DVec3::ZERO).to_array().map(f64::to_bits);
            self.canonical[i] = *self.first_at.entry(key).or_insert(v);
        }
        self.canonical[i]
    }

    /// Adds a face's corners (at points `p`) to the sums of its group.
    fn add_face(&mut self, corners: &[Corner], p: &[DVec3], positions: &[DVec3]) {
        let Some(n) = newell_normal(p).try_normalize() else {
            return;
        };
        let k = p.len();
        for (i, c) in corners.iter().enumerate() {
            let a = (p[(i + k - 1) % k] - p[i]).try_normalize();
            let b = (p[(i + 1) % k] - p[i]).try_normalize();
            let (Some(a), Some(b)) = (a, b) else {
                continue;
            };
            let angle = a.dot(b).clamp(-1.0, 1.0).acos();
            let v = self.canonical(c.v, positions);
            *self.sums.entry((self.group, v)).or_insert(DVec3::ZERO) += n * angle;
        }
    }

    /// Gives the waiting triangles their averaged normals.
    fn apply(&mut self, scene: &mut Scene) {
        for &(node, group, corners) in &self.waiting {
            let NodeKind::Triangle(t) = &mut scene.nodes[node.0 as usize].kind else {
                continue;
            };
            let Some(mut normals) = t.normals() else {
                continue;
            };
            for (n, v) in normals.iter_mut().zip(corners) {
                if v == u32::MAX {
                    continue;
                }
                if let Some(s) = self.sums.get(&(group, v)).and_then(|s| s.try_normalize()) {
                    *n = s;
                }
            }
            t.set_normals(normals);
        }
    }
}

/// The whitespace-separated tokens of a line with their offsets.
struct Tokens<'a> {
    line: &'a str,
    at: usize,
    base: u32,
}

impl<'a> Tokens<'a> {
    fn next_token(&mut self) -> Option<(&'a str, Span)> {
        let b = self.line.as_bytes();
        while self.at < b.len() && is_space(b[self.at]) {
            self.at += 1;
        }
        if self.at >= b.len() {
            return None;
        }
        let start = self.at;
        while self.at < b.len() && !is_space(b[self.at]) {
            self.at += 1;
        }
        Some((
            &self.line[start..self.at],
            Span::new(self.base + start as u32, self.base + self.at as u32),
        ))
    }

    /// The next `N` tokens when all are plain decimals (see
    /// [`crate::syntax::number::scan_plain`]), scanned and converted in one pass over the
    /// bytes: splitting the tokens first and parsing them after cost
    /// twice as many instructions per vertex. `None` (with `at` moved
    /// anywhere) when any token is not one.
    fn plain_decimals<const N: usize>(&mut self) -> Option<[f64; N]> {
        let b = self.line.as_bytes();
        let mut i = self.at;
        let mut out = [0.0; N];
        for slot in &mut out {
            while i < b.len() && is_space(b[i]) {
                i += 1;
            }
            let (v, end) = crate::syntax::number::scan_plain(b, i)?;
            if end < b.len() && !is_space(b[end]) {
                return None;
            }
            *slot = v;
            i = end;
        }
        self.at = i;
        Some(out)
    }

    /// The rest of the line, trimmed (names with spaces).
    fn rest(&mut self) -> Option<(&'a str, Span)> {
        let rest = &self.line[self.at..];
        let lead = rest.len() - rest.trim_start().len();
        let t = rest.trim();
        self.at = self.line.len();
        if t.is_empty() {
            return None;
        }
        let start = self.base + (self.line.len() - rest.len() + lead) as u32;
        Some((t, Span::new(start, start + t.len() as u32)))
    }
}

/// `u8::is_ascii_whitespace` (space, tab, LF, FF, CR) as one shift and
/// mask instead of a chain of comparisons.
#[inline]
fn is_space(c: u8) -> bool {
    const MASK: u64 = 1 << b' ' | 1 << b'\t' | 1 << b'\n' | 1 << 0x0c | 1 << b'\r';
    c <= b' ' && (MASK >> c) & 1 == 1
}

/// Parses a number as OBJ and MTL writers write them (`1`, `-0.5`,
/// `1e-3`): the one decimal scanner's field parser.
pub(crate) use crate::syntax::number::parse_field as number;

impl ObjReader {
    fn parse(&mut self, text: &str, scene: &mut Scene, pending: &mut Pending) {
        let bytes = text.as_bytes();
        let mut cursor = 0usize;
        while cursor < bytes.len() {
            // Lines and comments by memchr: `str::split` and `find` cost
            // more per (short) line than the rest of reading a vertex. One
            // search finds the line's end or its comment, whichever comes
            // first (most lines have none).
            let line_start = cursor;
            let stop = memchr::memchr2(b'\n', b'#', &bytes[cursor..]).map(|i| cursor + i);
            let (line, end) = match stop {
                Some(i) if bytes[i] == b'#' => {
                    let end = memchr::memchr(b'\n', &bytes[i..]).map_or(bytes.len(), |k| i + k);
                    (&text[line_start..i], end)
                }
                Some(i) => (text[line_start..i].trim_end_matches('\r'), i),
                None => (text[line_start..].trim_end_matches('\r'), bytes.len()),
            };
            cursor = end + 1;
            let mut toks = Tokens {
                line,
                at: 0,
                base: line_start as u32,
            };
            let Some((keyword, kw_span)) = toks.next_token() else {
                continue;
            };
            let line_span = Span::new(line_start as u32, (line_start + line.len()) as u32);
            match keyword {
                "v" => {
                    let p = self.numbers::<3>(&mut toks, kw_span, "a vertex", pending);
                    let p = p.map_or(DVec3::NAN, |[x, y, z]| self.turn(DVec3::new(x, y, z)));
                    self.positions.push(p);
                }
                "vn" => {
                    let n = self.numbers::<3>(&mut toks, kw_span, "a vertex normal", pending);
                    let n = n.map_or(DVec3::NAN, |[x, y, z]| self.turn(DVec3::new(x, y, z)));
                    self.normals.push(n);
                }
                "vt" => {
                    // `vt u [v [w]]`: v defaults to 0, w is not used.
                    let u = self.numbers::<1>(&mut toks, kw_span, "a texture coordinate", pending);
                    let v = match toks.next_token() {
                        None => Some(0.0),
                        Some((t, s)) => {
                            let v = number(t);
                            if v.is_none() {
                                bad_number(pending, t, s, "a texture coordinate");
                            }
                            v
                        }
                    };
                    self.uvs.push(match (u, v) {
                        (Some([u]), Some(v)) => DVec2::new(u, v),
                        _ => DVec2::NAN,
                    });
                }
                "f" | "fo" => self.face(&mut toks, line_span, scene, pending),
                "o" | "g" => {
                    let name = toks.rest();
                    match name {
                        Some((n, s)) => {
                            // `g a b` puts the faces in several groups; they
                            // go to the first.
                            let n = if keyword == "g" {
                                n.split_whitespace().next().unwrap_or(n)
                            } else {
                                n
                            };
                            let next = self.groups.len();
                            let i = *self.group_index.entry(n.to_string()).or_insert(next);
                            if i == next {
                                self.groups.push(Group {
                                    name: n.to_string(),
                                    span: s,
                                    ..Group::default()
                                });
                            }
                            self.current_group = Some(i);
                        }
                        // A bare `g` returns to the default group.
                        None => self.current_group = None,
                    }
                }
                "usemtl" => match toks.rest() {
                    Some((n, s)) => {
                        let next = self.material_uses.len() as u32;
                        let i = *self.materials.entry(n.to_string()).or_insert(next);
                        if i == next {
                            self.material_uses.push((n.to_string(), s));
                        }
                        self.current_material = Some(i);
                    }
                    None => self.current_material = None,
                },
                "mtllib" => {
                    self.libraries_named += 1;
                    // Several files may follow; names with spaces are rare
                    // and ambiguous, so split on white space.
                    let mut any = false;
                    while let Some((n, s)) = toks.next_token() {
                        any = true;
                        if !self.libraries.iter().any(|(l, _)| l == n) {
                            self.libraries.push((n.to_string(), s));
                        }
                    }
                    if !any {
                        pending.push(
                            Diagnostic::new(codes::MESH_SYNTAX, "`mtllib` without a file name"),
                            kw_span,
                            "here",
                        );
                    }
                }
                "s" => match toks.next_token() {
                    Some(("off", _)) => self.smoothing.group = 0,
                    Some((t, span)) => match t.parse::<u32>() {
                        Ok(g) => self.smoothing.group = g,
                        Err(_) => pending.push(
                            Diagnostic::new(
                                codes::MESH_SYNTAX,
                                format!("`{t}` is not a smoothing group (a whole number or `off`)"),
                            )
                            .with_help("the smoothing group stays as it was"),
                            span,
                            "expected a group number",
                        ),
                    },
                    None => pending.push(
                        Diagnostic::new(codes::MESH_SYNTAX, "`s` without a smoothing group")
                            .with_help("write `s 1` (or another number) to smooth the faces that follow, `s off` to stop"),
                        kw_span,
                        "here",
                    ),
                },
                "l" | "p" | "curv" | "curv2" | "surf" | "cstype" | "deg" | "bmat" | "step"
                | "parm" | "trim" | "hole" | "scrv" | "sp" | "end" | "con" | "mg" | "vp"
                | "lod" | "bevel" | "c_interp" | "d_interp" | "usemap" | "maplib"
                | "shadow_obj" | "trace_obj" | "ctech" | "stech" | "call" | "csh" => {
                    let kind = match keyword {
                        "l" => "lines (`l`)",
                        "p" => "points (`p`)",
                        _ => "free-form curves and surfaces",
                    };
                    if !self.dropped_kinds.contains(&kind) {
                        self.dropped_kinds.push(kind);
                        pending.push(
                            Diagnostic::new(
                                codes::MESH_ELEMENT_DROPPED,
                                format!(
                                    "{kind} are not carried over: rayshade has no such primitive"
                                ),
                            ),
                            line_span,
                            "first one here",
                        );
                    }
                }
                _ => pending.push(
                    Diagnostic::new(
                        codes::MESH_SYNTAX,
                        format!("unknown OBJ statement `{keyword}`; the line is ignored"),
                    ),
                    kw_span,
                    "not an OBJ keyword",
                ),
            }
        }
    }

    /// The up axis turn: a Y-up file's +Y becomes rayshade's +Z.
    fn turn(&self, p: DVec3) -> DVec3 {
        match self.up {
            Some(Up::Y) => DVec3::new(p.x, -p.z, p.y),
            _ => p,
        }
    }

    /// Reads `N` numbers; `None` (reported) when one is missing or bad.
    fn numbers<const N: usize>(
        &self,
        toks: &mut Tokens,
        kw_span: Span,
        what: &str,
        pending: &mut Pending,
    ) -> Option<[f64; N]> {
        let start = toks.at;
        if let Some(out) = toks.plain_decimals::<N>() {
            return Some(out);
        }
        // Anything unusual (exponents, long mantissas, a missing or bad
        // number) is read again token by token, with the diagnostics.
        toks.at = start;
        let mut out = [0.0; N];
        for (i, slot) in out.iter_mut().enumerate() {
            match toks.next_token() {
                Some((t, s)) => match number(t) {
                    Some(v) => *slot = v,
                    None => {
                        bad_number(pending, t, s, what);
                        return None;
                    }
                },
                None => {
                    pending.push(
                        Diagnostic::new(
                            codes::MESH_SYNTAX,
                            format!("{what} needs {N} numbers, this line has {i}"),
                        )
                        .with_help("the element is left out; faces that use it are left out too"),
                        kw_span,
                        "here",
                    );
                    return None;
                }
            }
        }
        Some(out)
    }

    fn face(
        &mut self,
        toks: &mut Tokens,
        line_span: Span,
        scene: &mut Scene,
        pending: &mut Pending,
    ) {
        self.corners.clear();
        let mut ok = true;
        let mut forward = false;
        self.corner_spans.clear();
        while let Some((t, s)) = toks.next_token() {
            self.corner_spans.push(s);
            match self.corner(t, s, pending, &mut forward) {
                Some(c) => self.corners.push(c),
                None => ok = false,
            }
        }
        if !ok {
            return;
        }
        if forward && self.corners.len() >= 3 {
            self.forward.push(ForwardFace {
                corners: self.corners.clone(),
                corner_spans: self.corner_spans.clone(),
                span: line_span,
                group: self.current_group,
                material: self.current_material,
                smoothing: self.smoothing.group,
            });
            return;
        }
        self.build(line_span, scene, pending);
    }

    /// Builds the face of the corners in `self.corners`, in the current
    /// group, material and smoothing group.
    fn build(&mut self, line_span: Span, scene: &mut Scene, pending: &mut Pending) {
        if self.corners.len() < 3 {
            pending.push(
                Diagnostic::new(
                    codes::DEGENERATE_FACE,
                    format!(
                        "a face with {} vertices; a face needs at least 3",
                        self.corners.len()
                    ),
                )
                .with_help("the face is left out"),
                line_span,
                "this face",
            );
            return;
        }
        // Elements that could not be read (reported where they are).
        let bad = self.corners.iter().any(|c| {
            !self.positions[c.v as usize].is_finite()
                || c.vn.is_some_and(|n| !self.normals[n as usize].is_finite())
                || c.vt.is_some_and(|t| !self.uvs[t as usize].is_finite())
        });
        if bad {
            pending.push(
                Diagnostic::new(
                    codes::MESH_INDEX,
                    "the face uses a vertex that could not be read; it is left out",
                ),
                line_span,
                "this face",
            );
            return;
        }
        let surface = match self.current_material {
            Some(m) => Binding::Explicit(SurfaceId(u32::MAX - m)),
            None => Binding::None,
        };
        let mut members = std::mem::take(&mut self.face_nodes);
        let group = self.smoothing.group;
        // Faces with their own normals keep them (and still shape the
        // normals of their smoothed neighbours).
        let smoothed = group != 0 && self.corners.iter().any(|c| c.vn.is_none());
        let mut corner_of = std::mem::take(&mut self.smoothing.corner_of);
        corner_of.clear();
        let built = build_face(
            &self.corners,
            &self.positions,
            &self.normals,
            &self.uvs,
            &mut self.scratch,
            surface,
            line_span,
            scene,
            &mut members,
            smoothed,
            smoothed.then_some(&mut corner_of),
        );
        if group != 0 && built.is_ok() {
            self.smoothing
                .add_face(&self.corners, &self.scratch, &self.positions);
            for (&node, tri) in members.iter().zip(&corner_of) {
                let canon = tri.map(|k| match self.corners.get(k as usize) {
                    Some(c) => self.smoothing.canonical(c.v, &self.positions),
                    None => u32::MAX,
                });
                self.smoothing.waiting.push((node, group, canon));
            }
        }
        self.smoothing.corner_of = corner_of;
        match built {
            Err(reason) => pending.push(
                Diagnostic::new(
                    codes::DEGENERATE_FACE,
                    format!("{reason}; the face is left out"),
                ),
                line_span,
                "this face",
            ),
            Ok(b) if b.approximate => pending.push(approximated_face(), line_span, "this face"),
            Ok(_) => {}
        }
        let group = match self.current_group {
            Some(g) => &mut self.groups[g],
            None => &mut self.ungrouped,
        };
        for c in &self.corners {
            group.bounds.add(self.positions[c.v as usize]);
        }
        if self.corners.len() > 3
            && members
                .first()
                .is_some_and(|&n| matches!(scene.nodes[n.0 as usize].kind, NodeKind::Triangle(_)))
        {
            let t = &mut group.triangulated;
            if t.0 == 0 {
                t.2 = line_span;
            }
            t.0 += 1;
            t.1 += members.len();
        }
        group.members.append(&mut members);
        self.face_nodes = members;
        self.faces += 1;
    }

    /// Builds the faces that refer to elements defined after them, now that
    /// the whole file is read. The OBJ specification says indices refer to
    /// earlier lines, but readers (tobj, assimp, Blender) resolve them
    /// against the whole file, and files that rely on it exist: they are
    /// built, with one note for the file; indices still out of range are
    /// reported and their faces left out.
    fn resolve_forward(&mut self, scene: &mut Scene, pending: &mut Pending) {
        let faces = std::mem::take(&mut self.forward);
        let Some(first) = faces.first() else {
            return;
        };
        pending.push(
            Diagnostic::new(
                codes::MESH_INDEX,
                format!(
                    "{} face{} refer{} to vertices, normals or texture coordinates defined after {}; resolved once the whole file was read",
                    faces.len(),
                    if faces.len() == 1 { "" } else { "s" },
                    if faces.len() == 1 { "s" } else { "" },
                    if faces.len() == 1 { "it" } else { "them" },
                ),
            )
            .with_severity(crate::diagnostic::Severity::Info)
            .with_help("OBJ indices refer to earlier lines; for files every reader takes, put the faces after their vertices"),
            first.span,
            "the first one",
        );
        let (group, material, smoothing) = (
            self.current_group,
            self.current_material,
            self.smoothing.group,
        );
        for f in faces {
            let counts = [
                ("vertex", self.positions.len()),
                ("texture coordinate", self.uvs.len()),
                ("normal", self.normals.len()),
            ];
            let out_of_range = f.corners.iter().enumerate().find_map(|(k, c)| {
                [Some(c.v), c.vt, c.vn]
                    .into_iter()
                    .zip(counts)
                    .find_map(|(i, (what, count))| {
                        i.filter(|&i| i as usize >= count)
                            .map(|i| (k, i, what, count))
                    })
            });
            if let Some((k, i, what, count)) = out_of_range {
                let defined = format!("the file defines {}", how_many(count, what));
                pending.push(
                    Diagnostic::new(
                        codes::MESH_INDEX,
                        format!("{what} index {} is out of range: {defined}", i as u64 + 1),
                    )
                    .with_help("the face is left out"),
                    f.corner_spans.get(k).copied().unwrap_or(f.span),
                    "no such element",
                );
                continue;
            }
            self.current_group = f.group;
            self.current_material = f.material;
            self.smoothing.group = f.smoothing;
            self.corners = f.corners;
            self.build(f.span, scene, pending);
        }
        (
            self.current_group,
            self.current_material,
            self.smoothing.group,
        ) = (group, material, smoothing);
    }

    /// `v`, `v/vt`, `v//vn`, `v/vt/vn`.
    fn corner(
        &self,
        t: &str,
        s: Span,
        pending: &mut Pending,
        forward: &mut bool,
    ) -> Option<Corner> {
        // Split at the slashes by hand: `str::split` costs more than the
        // rest of reading a corner.
        let mut parts: [&str; 3] = [""; 3];
        let (mut count, mut from) = (0usize, 0usize);
        for (i, &c) in t.as_bytes().iter().enumerate() {
            if c == b'/' {
                if count < 3 {
                    parts[count] = &t[from..i];
                }
                count += 1;
                from = i + 1;
            }
        }
        if count < 3 {
            parts[count] = &t[from..];
        }
        let [v, vt, vn] = parts;
        let vt = (!vt.is_empty()).then_some(vt);
        let vn = (!vn.is_empty()).then_some(vn);
        if count > 2 {
            pending.push(
                Diagnostic::new(
                    codes::MESH_SYNTAX,
                    format!("`{t}` is not a face corner (v, v/vt, v//vn or v/vt/vn)"),
                ),
                s,
                "here",
            );
            return None;
        }
        let v = resolve(v, self.positions.len(), "vertex", s, pending, forward)?;
        // An index that is absent stays `None`; a bad one ends the corner.
        let mut optional = |x: Option<&str>, count: usize, what: &str| match x {
            Some(x) => resolve(x, count, what, s, pending, forward).map(Some),
            None => Some(None),
        };
        let vt = optional(vt, self.uvs.len(), "texture coordinate")?;
        let vn = optional(vn, self.normals.len(), "normal")?;
        Some(Corner { v, vt, vn })
    }

    /// Groups → named objects, instanced in the World; faces outside any
    /// group → the World directly. Surfaces are bound from `binding_of`.
    fn finish(
        mut self,
        scene: &mut Scene,
        binding_of: &[Binding],
        options: &ImportOptions,
        textures: &SurfaceTextures,
        without_uv: &mut HashMap<SurfaceId, usize>,
        pending: &mut Pending,
    ) {
        self.smoothing.apply(scene);
        for g in std::iter::once(&self.ungrouped).chain(&self.groups) {
            let (faces, triangles, span) = g.triangulated;
            if faces == 0 {
                continue;
            }
            let whose = if g.name.is_empty() {
                "outside any group".to_string()
            } else {
                format!("of `{}`", g.name)
            };
            pending.push(
                Diagnostic::new(
                    codes::MESH_TRIANGULATED,
                    format!(
                        "{faces} polygon{} {whose} written as {triangles} triangles (rayshade's `poly` is flat and has no vertex normals or uvs)",
                        if faces == 1 { "" } else { "s" }
                    ),
                )
                .with_help("polygons that are planar and have neither `vn` nor `vt`, outside smoothing groups, stay `poly`"),
                span,
                "the first one",
            );
        }
        // Surface placeholders (u32::MAX - use index) → real bindings.
        for node in &mut scene.nodes {
            if let Binding::Explicit(SurfaceId(s)) = node.surface {
                if s as usize >= scene.surfaces.len() {
                    let use_index = (u32::MAX - s) as usize;
                    node.surface = binding_of.get(use_index).copied().unwrap_or_default();
                }
            }
        }
        let mut namer = Namer::default();
        let mut world = Vec::new();
        let mut all = Aabb::default();
        let mut ungrouped = std::mem::take(&mut self.ungrouped);
        let threshold = options.grid_threshold;
        ungrouped.members =
            apply_textures(scene, ungrouped.members, textures, threshold, without_uv);
        if !ungrouped.members.is_empty() {
            all = all.union(&ungrouped.bounds);
            let id = aggregate(
                scene,
                ungrouped.members,
                &ungrouped.bounds,
                options.grid_threshold,
                Binding::None,
                Span::default(),
            );
            world.push(id);
        }
        for mut g in std::mem::take(&mut self.groups) {
            g.members = apply_textures(scene, g.members, textures, threshold, without_uv);
            if g.members.is_empty() {
                continue;
            }
            all = all.union(&g.bounds);
            let root = aggregate(
                scene,
                g.members,
                &g.bounds,
                options.grid_threshold,
                Binding::None,
                g.span,
            );
            let name = namer.name(&g.name, "group");
            let object = define_object(scene, name, root, g.span);
            world.push(push_node(
                scene,
                NodeKind::Instance { object },
                Binding::None,
                g.span,
            ));
        }
        scene.world = world;
        frame_camera(scene, &all);
    }
}

fn bad_number(pending: &mut Pending, t: &str, s: Span, what: &str) {
    pending.push(
        Diagnostic::new(
            codes::MESH_SYNTAX,
            format!("`{t}` is not a number (in {what})"),
        )
        .with_help("the element is left out; faces that use it are left out too"),
        s,
        "expected a number",
    );
}

/// `count` elements of a kind in words: "no vertex", "1 normal",
/// "3 vertices".
fn how_many(count: usize, what: &str) -> String {
    match (count, what) {
        (0, _) => format!("no {what}"),
        (n, _) => crate::diagnostic::counted(n, what),
    }
}

/// `t.parse::<i64>()`, with a fast path for the plain digits of most
/// face indices.
fn whole_number(t: &str) -> Option<i64> {
    let b = t.as_bytes();
    if !b.is_empty() && b.len() <= 18 && b.iter().all(u8::is_ascii_digit) {
        return Some(b.iter().fold(0i64, |n, &c| n * 10 + i64::from(c - b'0')));
    }
    t.parse().ok()
}

/// A 1-based (or negative, relative) OBJ index → 0-based.
/// A positive index past `count` is a forward reference: `Some` of it,
/// unchecked, with `forward` set (the face is built once the whole file
/// has been read, [`ObjReader::resolve_forward`]).
fn resolve(
    t: &str,
    count: usize,
    what: &str,
    s: Span,
    pending: &mut Pending,
    forward: &mut bool,
) -> Option<u32> {
    let Some(i) = whole_number(t) else {
        pending.push(
            Diagnostic::new(codes::MESH_SYNTAX, format!("`{t}` is not a {what} index"))
                .with_help("the face is left out"),
            s,
            "expected a whole number",
        );
        return None;
    };
    let index = if i > 0 {
        i - 1
    } else if i < 0 {
        count as i64 + i
    } else {
        -1
    };
    if i > 0 && index >= count as i64 && index < u32::MAX as i64 {
        *forward = true;
        return Some(index as u32);
    }
    if index < 0 || index >= count as i64 {
        let verb = if count <= 1 { "is" } else { "are" };
        let defined = format!("{} {verb} defined before it", how_many(count, what));
        pending.push(
            Diagnostic::new(
                codes::MESH_INDEX,
                format!("{what} index {i} is out of range: {defined}"),
            )
            .with_help("the face is left out"),
            s,
            "no such element",
        );
        return None;
    }
    Some(index as u32)
}

/// RS915 for a face whose triangles only approximate it.
pub(crate) fn approximated_face() -> Diagnostic {
    Diagnostic::new(
        codes::POLYGON_APPROXIMATED,
        "the edges of this face cross too often or too nearly at one point to be triangulated exactly; its triangles only approximate it",
    )
}

/// A face built by [`build_face`].
#[derive(Default)]
pub(crate) struct Built {
    /// Its triangles only approximate it (a polygon too tangled to
    /// triangulate exactly, RS915).
    pub approximate: bool,
}

/// Builds the nodes of one face into `out`; `Err(reason)` when it gives
/// nothing. `smoothed`: the face is in a smoothing group, so it becomes
/// Phong triangles (never a `poly`) whose normals the caller replaces, and
/// `corner_of` gets, for each triangle pushed, the face corners its points
/// are (`u32::MAX` for a point added where edges cross).
#[allow(clippy::too_many_arguments)]
pub(crate) fn build_face(
    corners: &[Corner],
    positions: &[DVec3],
    normals: &[DVec3],
    uvs: &[DVec2],
    scratch: &mut Vec<DVec3>,
    surface: Binding,
    span: Span,
    scene: &mut Scene,
    out: &mut Vec<NodeId>,
    smoothed: bool,
    mut corner_of: Option<&mut Vec<[u32; 3]>>,
) -> Result<Built, String> {
    let with_normals = corners.iter().all(|c| c.vn.is_some());
    let with_uvs = corners.iter().all(|c| c.vt.is_some());
    scratch.clear();
    scratch.extend(corners.iter().map(|c| positions[c.v as usize]));
    let attrs = |k: usize, face_normal: DVec3| -> (DVec3, DVec2) {
        let c = corners[k.min(corners.len() - 1)];
        let n = match c.vn {
            Some(i) if with_normals => {
                let n = normals[i as usize];
                // rayshade drops a triangle with a zero vertex normal; the
                // face's own normal keeps it.
                if n == DVec3::ZERO {
                    face_normal
                } else {
                    n
                }
            }
            _ => face_normal,
        };
        let uv = match c.vt {
            Some(i) if with_uvs => uvs[i as usize],
            _ => DVec2::ZERO,
        };
        (n, uv)
    };
    let smooth = with_normals || with_uvs || smoothed;
    // A triangle of the face's corners `corner` (flat, or Phong with uvs
    // when the file gives normals or uvs; `n` stands in for missing normals).
    let triangle = |points: [DVec3; 3], corner: [usize; 3], n: DVec3| {
        if smooth {
            let a = corner.map(|i| attrs(i, n));
            Triangle::new(
                points,
                Some(a.map(|x| x.0)),
                with_uvs.then(|| a.map(|x| x.1)),
            )
        } else {
            Triangle::flat(points)
        }
    };
    if corners.len() == 3 {
        let p = [scratch[0], scratch[1], scratch[2]];
        let (n, len) = normalize_like_reference((p[1] - p[0]).cross(p[2] - p[1]));
        if len == 0.0 {
            return Err("the face's three points are collinear".into());
        }
        let tri = triangle(p, [0, 1, 2], n);
        if let Some(c) = corner_of.as_deref_mut() {
            c.push([0, 1, 2]);
        }
        out.push(push_node(scene, NodeKind::Triangle(tri), surface, span));
        return Ok(Built::default());
    }
    let newell = newell_normal(scratch);
    let (n, len) = normalize_like_reference(newell);
    if len == 0.0 {
        return Err("the face's vertices do not span a plane (no area)".into());
    }
    if !smooth && is_planar(scratch, n) {
        out.push(push_node(
            scene,
            NodeKind::Poly(scratch.clone().into_boxed_slice()),
            surface,
            span,
        ));
        return Ok(Built::default());
    }
    let Some(t) = triangulate_polygon(scratch) else {
        return Err("the face cannot be triangulated".into());
    };
    let before = out.len();
    for tri in &t.triangles {
        let p = tri.map(|i| t.points[i as usize]);
        let (fnorm, len) = normalize_like_reference((p[1] - p[0]).cross(p[2] - p[1]));
        if len == 0.0 {
            continue;
        }
        let kind = triangle(p, tri.map(|i| i as usize), fnorm);
        if let Some(c) = corner_of.as_deref_mut() {
            let n = corners.len() as u32;
            c.push(tri.map(|i| if i < n { i } else { u32::MAX }));
        }
        out.push(push_node(scene, NodeKind::Triangle(kind), surface, span));
    }
    if out.len() == before {
        return Err("the face gives no triangle with area".into());
    }
    Ok(Built {
        approximate: t.approximate.is_some(),
    })
}

/// Whether every vertex lies in the plane through the first with normal
/// `n`, within a small fraction of the polygon's size.
fn is_planar(v: &[DVec3], n: DVec3) -> bool {
    let mut b = Aabb::default();
    for &p in v {
        b.add(p);
    }
    let size = b.size().max_element();
    let tol = size * 1e-6;
    v.iter().all(|&p| (p - v[0]).dot(n).abs() <= tol)
}

/// One note per textured surface some of whose faces have no uvs.
fn report_without_uv(scene: &Scene, without_uv: &HashMap<SurfaceId, usize>, pending: &mut Pending) {
    let mut list: Vec<(&SurfaceId, &usize)> = without_uv.iter().collect();
    list.sort();
    for (&surface, &count) in list {
        let s = &scene.surfaces[surface.0 as usize];
        let name = s.name.as_deref().unwrap_or("?");
        pending.push(
            Diagnostic::new(
                codes::MESH_ELEMENT_DROPPED,
                format!(
                    "{count} face{} with material `{name}` {} no texture coordinates (`vt`): its texture is not applied to {}",
                    if count == 1 { "" } else { "s" },
                    if count == 1 { "has" } else { "have" },
                    if count == 1 { "it" } else { "them" },
                ),
            ),
            s.span,
            "material with a texture",
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A whole field the fast path takes.
    fn is_plain_decimal(t: &str) -> bool {
        crate::syntax::number::scan_plain(t.as_bytes(), 0).is_some_and(|(_, end)| end == t.len())
    }

    #[test]
    fn fast_numbers_equal_the_general_parser() {
        for t in [
            "0",
            "-0",
            "1",
            "-0.748828",
            "2.",
            ".5",
            "123456789012345",
            "0.000001",
            "+3.25",
            "999999.999999",
            "1e-3",
            "1234567890123456",
            "-",
            ".",
            "1.2.3",
            "abc",
            "nan",
            "inf",
        ] {
            let general = t.parse::<f64>().ok().filter(|v| v.is_finite());
            assert_eq!(
                number(t).map(f64::to_bits),
                general.map(f64::to_bits),
                "{t}"
            );
        }
        // Every 6-digit fraction as SPD writes them.
        for k in (0..1_000_000u32).step_by(7) {
            let t = format!("-0.{k:06}");
            assert_eq!(number(&t), t.parse().ok(), "{t}");
        }
    }

    /// The counts in the out-of-range messages: "vertices", not "vertexs".
    #[test]
    fn element_counts_read_as_english() {
        assert_eq!(how_many(0, "vertex"), "no vertex");
        assert_eq!(how_many(1, "vertex"), "1 vertex");
        assert_eq!(how_many(55_300, "vertex"), "55300 vertices");
        assert_eq!(how_many(2, "normal"), "2 normals");
        assert_eq!(how_many(3, "texture coordinate"), "3 texture coordinates");
    }

    /// The one-pass scanner of `v`/`vn` lines gives the values of the
    /// token-by-token path or declines (and then that path runs).
    #[test]
    fn plain_decimal_lines_equal_the_token_path() {
        let words = [
            "0",
            "-0",
            "1",
            "-0.748828",
            "2.",
            ".5",
            "+3.25",
            "123456789012345",
            "1234567890123456",
            "1e-3",
            "-",
            ".",
            "+",
            "1.2.3",
            "abc",
            "1x",
            "-.",
        ];
        let seps = [" ", "\t", "  \t ", "\r"];
        let mut k = 0;
        for a in words {
            for b in words {
                for c in ["", "7", "-0.5", "1e2"] {
                    let sep = seps[k % seps.len()];
                    k += 1;
                    let line = format!("{sep}{a}{sep}{b} {c}{sep}");
                    let mut toks = Tokens {
                        line: &line,
                        at: 0,
                        base: 0,
                    };
                    let fast = toks.plain_decimals::<3>();
                    let mut slow = Tokens {
                        line: &line,
                        at: 0,
                        base: 0,
                    };
                    let general: Option<Vec<f64>> = (0..3)
                        .map(|_| slow.next_token().and_then(|(t, _)| number(t)))
                        .collect();
                    match fast {
                        Some(v) => {
                            let general =
                                general.expect("fast path took a line the general one rejects");
                            assert_eq!(
                                v.map(f64::to_bits).to_vec(),
                                general.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                                "{line:?}"
                            );
                            assert_eq!(toks.at, slow.at, "{line:?}");
                        }
                        // Declining is fine only where a plain decimal is missing.
                        None => assert!(
                            general.is_none() || [a, b, c].iter().any(|t| !is_plain_decimal(t)),
                            "{line:?}"
                        ),
                    }
                }
            }
        }
    }
}
