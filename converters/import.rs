//! What the mesh readers (OBJ, glTF, NFF) share: the source unit of the
//! files read, names the original rayshade accepts, and the grid that
//! large meshes are wrapped in.
//!
//! Each reader is a front end into the one [`crate::scene`] model: it
//! builds a [`Scene`] whose spans point into the mesh file (and its MTL
//! libraries), so diagnostics show the mesh file's line and column, and
//! every consumer (check, lint, render, export, the `.ray` writer) works on
//! imported scenes as on `.ray` ones.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;

use super::Format;
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::names::{clean_name, NameTarget};
use crate::proc::mesh::Aabb;
use crate::scene::expr::{ANum, AVec3};
use crate::scene::texture::{ImageComponent, ImageTexture, Texture, TextureKind};
use crate::scene::{
    Aggregate, AggregateKind, Binding, FileRef, NamedObject, Node, NodeId, NodeKind, ObjectId,
    Scene, SurfaceId, Transform, TransformOp,
};
use crate::span::{FileId, Segment, SourceFile, SourceMap, SourceUnit, Span};
use crate::syntax::preprocess::{FileLoader, ReadError};

/// What the user asked of an import.
#[derive(Clone, Debug)]
pub struct ImportOptions {
    /// Which axis is up in the file, when the user said (`None`: the
    /// format's convention: +Y for glTF, turned onto rayshade's +Z; OBJ
    /// and NFF coordinates are kept as they are).
    pub up: Option<super::Up>,
    /// Aggregates of at least this many primitives become a `grid`.
    pub grid_threshold: usize,
    /// Where the `.ray` will be written, when converting to one: texture
    /// file names are written relative to it, and images the mesh file
    /// embeds (or whose names rayshade cannot write) are written into it.
    /// `None`: names relative to the mesh file's folder, embedded images
    /// left out (with a diagnostic).
    pub output_dir: Option<PathBuf>,
    /// The files texture images are written as into `output_dir` (PNGs
    /// converted to mtv by default, for the original rayshade).
    pub texture_format: super::TextureFormat,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            up: None,
            grid_threshold: GRID_THRESHOLD,
            output_dir: None,
            texture_format: super::TextureFormat::default(),
        }
    }
}

/// A `list` makes the original rayshade test every member against every
/// ray; from this many members on a `grid` is much faster.
pub const GRID_THRESHOLD: usize = 64;

/// Most voxels per axis of a generated grid (rayshade allocates nx·ny·nz
/// cells up front).
const GRID_MAX_AXIS: f64 = 128.0;

/// The outcome of reading a scene file through a front end (a mesh's, or
/// the `.ray` one's).
pub struct Imported {
    pub scene: Scene,
    pub diagnostics: Diagnostics,
    /// Images to write into [`ImportOptions::output_dir`] with the `.ray`
    /// (the scene's image textures name them).
    pub files: Vec<super::OutputFile>,
}

/// Reads a mesh file from disk into a scene through its format's front
/// end. `Err` when the file itself cannot be read or `format` is no mesh
/// format; everything else is a diagnostic.
pub fn read_mesh(
    path: &Path,
    format: Format,
    options: &ImportOptions,
) -> Result<Imported, std::io::Error> {
    if !format.is_mesh() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} is not a mesh format that is read", format.name()),
        ));
    }
    let options = super::ReadOptions {
        import: options.clone(),
        ..super::ReadOptions::default()
    };
    super::read_scene(path, format, &options).map_err(|e| e.error)
}

/// The front end of a mesh format: its reader, given the main file's
/// bytes (it reads its side files, MTL libraries, buffers, images, beside
/// the file).
pub struct MeshReader(pub fn(&Path, Vec<u8>, &ImportOptions) -> Imported);

impl super::Frontend for MeshReader {
    fn read(
        &self,
        path: &Path,
        files: &dyn FileLoader,
        options: &super::ReadOptions,
    ) -> Result<Imported, ReadError> {
        let bytes = files.load(path).map_err(|error| ReadError {
            path: path.to_path_buf(),
            error,
        })?;
        Ok((self.0)(path, bytes, &options.import))
    }
}

/// A text file's bytes as UTF-8, or as Latin-1 when they are not (with a
/// warning), so that byte offsets stay meaningful either way.
pub fn decode_text(path: &Path, bytes: Vec<u8>, diags: &mut Diagnostics) -> String {
    match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => {
            diags.push(
                Diagnostic::new(
                    codes::NOT_UTF8,
                    format!("`{}` is not valid UTF-8; read as Latin-1", path.display()),
                )
                .with_severity(crate::diagnostic::Severity::Warning),
            );
            e.into_bytes().into_iter().map(char::from).collect()
        }
    }
}

/// Builds the source unit of an import: the main file first, then any
/// file it refers to (MTL libraries), one after the other in the unit's
/// text, each mapped to its own file.
pub struct UnitBuilder {
    text: String,
    files: Vec<(PathBuf, Arc<str>, u32, u32)>,
}

impl UnitBuilder {
    /// Starts with the main file's text: its spans are offsets into it.
    pub fn new(path: &Path, text: String) -> UnitBuilder {
        let len = text.len() as u32;
        UnitBuilder {
            text,
            files: vec![(path.to_path_buf(), display_name(path), 0, len)],
        }
    }

    /// The main file's text.
    pub fn main_text(&self) -> &str {
        &self.text[..self.files[0].3 as usize]
    }

    /// Appends another file; returns the offset of its first byte in the
    /// unit (add it to offsets within the file to get spans).
    pub fn add_file(&mut self, path: &Path, text: &str) -> u32 {
        if !self.text.ends_with('\n') && !self.text.is_empty() {
            self.text.push('\n');
        }
        let start = self.text.len() as u32;
        self.text.push_str(text);
        self.files.push((
            path.to_path_buf(),
            display_name(path),
            start,
            text.len() as u32,
        ));
        start
    }

    /// The text of the unit from `start` (a file added by [`Self::add_file`]).
    pub fn text_from(&self, start: u32, len: usize) -> &str {
        &self.text[start as usize..start as usize + len]
    }

    pub fn finish(self) -> Arc<SourceUnit> {
        let text = crate::span::SharedText::from(self.text);
        let mut map = SourceMap::new();
        for (i, (path, name, start, len)) in self.files.into_iter().enumerate() {
            // The main file's text is the whole unit text (shared, not
            // copied: a mesh file can be large); offsets past its end belong
            // to the files added after it and are never resolved to it.
            let file_text: crate::span::SharedText = if i == 0 {
                text.clone()
            } else {
                text[start as usize..(start + len) as usize].into()
            };
            let file: FileId = map.add_file(SourceFile::new(path, name, file_text));
            map.push_segment(Segment {
                out_start: start,
                file,
                file_start: 0,
                file_len: len,
                exact: true,
                expansion: None,
            });
        }
        map.output_len = text.len() as u32;
        Arc::new(SourceUnit { text, map })
    }
}

fn display_name(path: &Path) -> Arc<str> {
    path.display().to_string().into()
}

/// Names as the original rayshade reads them: one word (a letter, then
/// letters, digits, `.`, `_`, `-`) that is not a keyword, unique within
/// its namespace.
#[derive(Default)]
pub struct Namer {
    used: HashSet<String>,
}

impl Namer {
    /// A fresh name made from `wanted` (`fallback` when it has no usable
    /// characters).
    pub fn name(&mut self, wanted: &str, fallback: &str) -> String {
        // Nothing of the wanted name left but `_`: the fallback instead.
        let source = if wanted.chars().any(|c| c != '_' && NameTarget::Ray.keeps(c)) {
            wanted
        } else {
            fallback
        };
        let base = clean_name(source, NameTarget::Ray);
        let mut name = base.clone();
        let mut k = 2;
        while !self.used.insert(name.clone()) {
            name = format!("{base}_{k}");
            k += 1;
        }
        name
    }
}

/// Adds a node to the arena.
pub fn push_node(scene: &mut Scene, kind: NodeKind, surface: Binding, span: Span) -> NodeId {
    let id = NodeId(scene.nodes.len() as u32);
    scene.nodes.push(Node {
        kind,
        surface,
        transforms: Box::new([]),
        textures: Box::new([]),
        span,
    });
    id
}

/// Grid voxel counts for `count` primitives in `bounds`: about one voxel
/// per primitive, split along the axes in proportion to the extents.
pub fn grid_size(count: usize, bounds: &Aabb) -> (i32, i32, i32) {
    let size = if bounds.is_empty() {
        DVec3::ONE
    } else {
        bounds.size()
    };
    let longest = size.max_element();
    if !(longest.is_finite() && longest > 0.0) {
        return (1, 1, 1);
    }
    let voxels = (count as f64).clamp(1.0, GRID_MAX_AXIS.powi(3));
    // Relative extents, each at least a hundredth of the longest so a flat
    // mesh still gets a few cells across its thin side.
    let rel = (size / longest).max(DVec3::splat(0.01));
    let k = (voxels / (rel.x * rel.y * rel.z)).cbrt();
    let axis = |r: f64| (k * r).round().clamp(1.0, GRID_MAX_AXIS) as i32;
    (axis(rel.x), axis(rel.y), axis(rel.z))
}

/// Wraps primitives in an aggregate: a `grid` from `threshold` members on
/// (sized by [`grid_size`]), a `list` below. One member is returned as it
/// is.
pub fn aggregate(
    scene: &mut Scene,
    children: Vec<NodeId>,
    bounds: &Aabb,
    threshold: usize,
    surface: Binding,
    span: Span,
) -> NodeId {
    if children.len() == 1 && surface.is_none() {
        return children[0];
    }
    let kind = if children.len() >= threshold {
        let (nx, ny, nz) = grid_size(children.len(), bounds);
        AggregateKind::Grid { nx, ny, nz }
    } else {
        AggregateKind::List
    };
    push_node(
        scene,
        NodeKind::Aggregate(Box::new(Aggregate {
            kind,
            children,
            end_span: span,
        })),
        surface,
        span,
    )
}

/// Defines a named object and returns its id.
pub fn define_object(scene: &mut Scene, name: String, root: NodeId, span: Span) -> ObjectId {
    let id = ObjectId(scene.objects.len() as u32);
    scene.objects.push(NamedObject {
        name: name.into(),
        root,
        span,
        name_span: span,
    });
    id
}

/// Points the camera at the whole scene from the front, a little from
/// above and the side (−Y looking at +Y, +Z up, as rayshade's default
/// camera does), far enough for the 45° default field of view, when the
/// file had no camera of its own.
pub fn frame_camera(scene: &mut Scene, bounds: &Aabb) {
    if bounds.is_empty() || scene.camera.eye.is_set() {
        return;
    }
    let center = bounds.center();
    let radius = (bounds.size().length() / 2.0).max(1e-6);
    if !(center.is_finite() && radius.is_finite()) {
        return;
    }
    // Distance at which a sphere of `radius` fills a 45° field of view.
    let distance = radius / (22.5f64.to_radians()).sin() * 1.05;
    let dir = DVec3::new(0.35, -1.0, 0.45).normalize();
    let span = Span::default();
    scene.camera.eye.set(center + dir * distance, span);
    scene.camera.look.set(center, span);
    scene.camera.up.set(DVec3::Z, span);
}

/// Gives the scene-level elements (settings, lights, surfaces, named
/// objects, World members) empty spans. The `.ray` writer keeps elements
/// with spans in the order of their text; a mesh file's order (materials
/// in an MTL read after the OBJ, a light after the geometry) is not one a
/// `.ray` file can have, as a surface must be defined before its use. With
/// empty spans the writer uses its canonical order (settings, lights,
/// surfaces, named objects, World). Primitives keep the span of their face,
/// so what export and lint say about one points at the mesh file's line.
pub fn canonical_order(scene: &mut Scene) {
    let at = Span::default();
    let reset = |span: &mut Option<Span>| {
        if span.is_some() {
            *span = Some(at);
        }
    };
    reset(&mut scene.camera.eye.span);
    reset(&mut scene.camera.look.span);
    reset(&mut scene.camera.up.span);
    reset(&mut scene.camera.fov.span);
    reset(&mut scene.options.screen.span);
    reset(&mut scene.options.background.span);
    for l in &mut scene.lights {
        l.span = at;
    }
    for s in scene.surfaces.iter_mut().skip(1) {
        s.span = at;
    }
    for o in &mut scene.objects {
        o.span = at;
        o.name_span = at;
    }
    for i in 0..scene.world.len() {
        let id = scene.world[i];
        scene.nodes[id.0 as usize].span = at;
    }
}

/// A diagnostic located at a span of the unit, pushed.
pub fn report(diags: &mut Diagnostics, map: &SourceMap, d: Diagnostic, span: Span, label: &str) {
    let label = (!label.is_empty()).then(|| label.to_string());
    diags.push(Locator::new(map).label(d, span, label));
}

/// Diagnostics whose places are unit spans, kept until the unit is
/// finished (the source map only exists then).
#[derive(Default)]
pub struct Pending {
    list: Vec<(Diagnostic, Option<(Span, String)>)>,
    /// Errors beyond this many are counted, not kept.
    errors: usize,
}

impl Pending {
    pub fn push(&mut self, d: Diagnostic, span: Span, label: impl Into<String>) {
        if d.severity == crate::diagnostic::Severity::Error {
            self.errors += 1;
        }
        self.list.push((d, Some((span, label.into()))));
    }

    pub fn push_unlocated(&mut self, d: Diagnostic) {
        self.list.push((d, None));
    }

    pub fn error_count(&self) -> usize {
        self.errors
    }

    /// Resolves every place through the finished unit.
    pub fn flush(self, map: &SourceMap, diags: &mut Diagnostics) {
        for (d, place) in self.list {
            match place {
                Some((span, label)) => report(diags, map, d, span, &label),
                None => diags.push(d),
            }
        }
    }
}

/// The image textures of imported surfaces (rayshade's textures belong to
/// objects, so each is put on the faces of its surface by
/// [`apply_textures`]).
pub type SurfaceTextures = HashMap<SurfaceId, Vec<Texture>>;

/// The image formats rayshade's `image` texture reads here: PNG, JPEG
/// and the reference's mtv; anything else is named for the diagnostic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Jpeg,
    Mtv,
    Other(&'static str),
}

impl ImageFormat {
    /// PNG and JPEG: what becomes an mtv file for the original rayshade,
    /// which reads only mtv.
    pub fn converts_to_mtv(self) -> bool {
        matches!(self, ImageFormat::Png | ImageFormat::Jpeg)
    }

    /// The file extension an image of this format is written with.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Jpeg => "jpg",
            ImageFormat::Mtv => "mtv",
            _ => "png",
        }
    }
}

/// The format of an image's bytes, by signature.
pub fn image_format(b: &[u8]) -> ImageFormat {
    use crate::render::texture::image::{mtv_header, JPEG_SIGNATURE, PNG_SIGNATURE};
    if b.starts_with(PNG_SIGNATURE) {
        return ImageFormat::Png;
    }
    if b.starts_with(JPEG_SIGNATURE) {
        return ImageFormat::Jpeg;
    }
    for (sig, name) in [
        (&b"GIF8"[..], "GIF"),
        (b"BM", "BMP"),
        (b"RIFF", "WebP"),
        (b"DDS ", "DDS"),
        (b"\xabKTX", "KTX"),
        (b"II*\0", "TIFF"),
        (b"MM\0*", "TIFF"),
        (b"\x52\xcc", "Utah RLE"),
        (b"8BPS", "Photoshop"),
    ] {
        if b.starts_with(sig) {
            return ImageFormat::Other(name);
        }
    }
    if b.starts_with(&[0, 0, 2, 0]) || b.starts_with(&[0, 0, 10, 0]) {
        return ImageFormat::Other("TGA");
    }
    // mtv: "W H\n" then W·H·3 bytes.
    if let Ok(h) = mtv_header(b) {
        let pixels = h.width.checked_mul(h.height).and_then(|n| n.checked_mul(3));
        if pixels.is_some_and(|n| b.len() - h.pixels_at >= n) {
            return ImageFormat::Mtv;
        }
    }
    ImageFormat::Other("an unknown format")
}

/// An `image` texture with `map uv` for `component`. Meshes' v runs up
/// the image (OBJ's `vt`; the glTF reader turns glTF's v over on reading)
/// while rayshade reads row ⌊v·height⌋ counting from the top (EXACT.md
/// §6.9), so the texture turns v over: `scale 1 -1 1 translate 0 1 0`
/// (rayshade looks up the inverse transform of (u, v, 0), here (u, 1 − v)).
/// `uv_scale` and `uv_offset` (MTL `-s`, `-o`) apply to (u, v) before the
/// turn.
pub fn image_texture(
    file: FileRef,
    component: ImageComponent,
    uv_scale: [f64; 2],
    uv_offset: [f64; 2],
) -> Texture {
    let v3 = |x: f64, y: f64, z: f64| AVec3([ANum::Const(x), ANum::Const(y), ANum::Const(z)]);
    let op = |op| Transform {
        op,
        span: Span::default(),
    };
    let mut transforms = vec![
        op(TransformOp::Scale {
            by: v3(1.0, -1.0, 1.0),
        }),
        op(TransformOp::Translate {
            by: v3(0.0, 1.0, 0.0),
        }),
    ];
    // Looked up at T⁻¹(u, v): T = turn, then the inverse of (s·uv + o).
    if uv_offset != [0.0, 0.0] {
        transforms.push(op(TransformOp::Translate {
            by: v3(-uv_offset[0], -uv_offset[1], 0.0),
        }));
    }
    if uv_scale != [1.0, 1.0] {
        transforms.push(op(TransformOp::Scale {
            by: v3(1.0 / uv_scale[0], 1.0 / uv_scale[1], 1.0),
        }));
    }
    Texture {
        kind: TextureKind::Image(Box::new(ImageTexture::new(file, component))),
        transforms: transforms.into_boxed_slice(),
        span: Span::default(),
    }
}

/// The name a `.ray` in `out_dir` gives the file `target` by: the path
/// relative to `out_dir` (through `..` where needed), or `target` itself
/// when the two share no root. Both are made absolute first.
pub fn relative_name(target: &Path, out_dir: &Path) -> String {
    let abs = |p: &Path| {
        std::fs::canonicalize(p).unwrap_or_else(|_| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                std::env::current_dir().unwrap_or_default().join(p)
            }
        })
    };
    let (t, o) = (abs(target), abs(out_dir));
    let tc: Vec<_> = t.components().collect();
    let oc: Vec<_> = o.components().collect();
    let common = tc.iter().zip(&oc).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return t.display().to_string();
    }
    let mut parts: Vec<String> = vec!["..".to_string(); oc.len() - common];
    parts.extend(
        tc[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

/// Image files an import adds beside the `.ray`, under names rayshade can
/// write (one word, unique).
#[derive(Default)]
pub struct ImageFiles {
    pub files: Vec<super::OutputFile>,
    used: HashSet<String>,
    /// Texture files already written, by the file they were made from (a
    /// PNG two materials use becomes one mtv file).
    by_source: HashMap<PathBuf, FileRef>,
}

/// A texture image [`ImageFiles::add_texture`] wrote beside the `.ray`.
pub struct AddedTexture {
    pub file: FileRef,
    /// What converting it to mtv lost (see [`super::mtv::Converted`]);
    /// empty for an exact picture, a copy, or a file already added.
    pub notes: Vec<String>,
}

impl ImageFiles {
    /// Adds an image to write into `out_dir` as `prefix_stem.ext`
    /// (`stem.ext` without a prefix; sanitized, unique); returns its file
    /// reference.
    pub fn add(
        &mut self,
        out_dir: &Path,
        prefix: &str,
        stem: &str,
        ext: &str,
        bytes: Vec<u8>,
    ) -> FileRef {
        let joined = if prefix.is_empty() {
            stem.to_string()
        } else {
            format!("{prefix}_{stem}")
        };
        let mut base = clean_name(&joined, NameTarget::Ray);
        if base.is_empty() {
            base = "image".into();
        }
        let mut name = format!("{base}.{ext}");
        let mut k = 2;
        while !self.used.insert(name.clone()) {
            name = format!("{base}_{k}.{ext}");
            k += 1;
        }
        let path = out_dir.join(&name);
        self.files.push(super::OutputFile {
            path: path.clone(),
            bytes,
        });
        FileRef {
            written: name.into(),
            resolved: Some(path),
            span: Span::default(),
        }
    }

    /// Adds a texture image (PNG, JPEG or mtv bytes) to write into
    /// `out_dir` in `format`: a PNG or JPEG becomes `prefix_stem.mtv` for
    /// [`TextureFormat::Mtv`], anything else is copied as it is. `source`, the file the bytes were
    /// read from, makes a second use of it return the first file. `Err`:
    /// the PNG or JPEG cannot be decoded.
    ///
    /// [`TextureFormat::Mtv`]: super::TextureFormat::Mtv
    pub fn add_texture(
        &mut self,
        out_dir: &Path,
        prefix: &str,
        stem: &str,
        bytes: Vec<u8>,
        source: Option<&Path>,
        format: super::TextureFormat,
    ) -> Result<AddedTexture, String> {
        if let Some(file) = source.and_then(|s| self.by_source.get(s)) {
            return Ok(AddedTexture {
                file: file.clone(),
                notes: Vec::new(),
            });
        }
        let kind = image_format(&bytes);
        let (ext, bytes, notes) = match (kind, format) {
            (ImageFormat::Png | ImageFormat::Jpeg, super::TextureFormat::Mtv) => {
                // By `kind`, read from the signature once above.
                let c = match kind {
                    ImageFormat::Jpeg => super::mtv::from_jpeg(&bytes)?,
                    _ => super::mtv::from_png(&bytes)?,
                };
                ("mtv", c.bytes, c.notes)
            }
            _ => (kind.extension(), bytes, Vec::new()),
        };
        let file = self.add(out_dir, prefix, stem, ext, bytes);
        if let Some(s) = source {
            self.by_source.insert(s.to_path_buf(), file.clone());
        }
        Ok(AddedTexture { file, notes })
    }
}

/// The RS960 note saying what converting `name` to the mtv file
/// `written` lost.
pub fn conversion_note(name: &str, written: &str, notes: &[String]) -> Diagnostic {
    Diagnostic::new(
        codes::TEXTURE_CONVERTED,
        format!(
            "texture `{name}` is written as the mtv image `{written}` for the original rayshade: {}",
            notes.join("; ")
        ),
    )
    .with_help("use `--texture-format png` to keep the PNG (only this renderer reads it)")
}

/// The faces of `members` whose surface has textures and that have uvs
/// go into one aggregate per surface carrying its textures; the others
/// are kept as they are. Faces of a textured surface without uvs stay
/// untextured (`map uv` needs a `triangleuv`) and are counted per surface
/// in `without_uv`.
pub fn apply_textures(
    scene: &mut Scene,
    members: Vec<NodeId>,
    textures: &SurfaceTextures,
    threshold: usize,
    without_uv: &mut HashMap<SurfaceId, usize>,
) -> Vec<NodeId> {
    if textures.is_empty() {
        return members;
    }
    let mut kept = Vec::with_capacity(members.len());
    let mut textured: Vec<(SurfaceId, Vec<NodeId>, Aabb)> = Vec::new();
    for id in members {
        let node = scene.node(id);
        let surface = match node.surface {
            Binding::Explicit(s) if textures.contains_key(&s) => s,
            _ => {
                kept.push(id);
                continue;
            }
        };
        let NodeKind::Triangle(t) = &node.kind else {
            *without_uv.entry(surface).or_default() += 1;
            kept.push(id);
            continue;
        };
        if !t.has_uvs() {
            *without_uv.entry(surface).or_default() += 1;
            kept.push(id);
            continue;
        }
        let points = t.points();
        let slot = match textured.iter().position(|(s, _, _)| *s == surface) {
            Some(i) => i,
            None => {
                textured.push((surface, Vec::new(), Aabb::default()));
                textured.len() - 1
            }
        };
        textured[slot].1.push(id);
        points.iter().for_each(|&p| textured[slot].2.add(p));
    }
    for (surface, children, bounds) in textured {
        let id = if children.len() == 1 {
            // One face: wrapped, so the texture is the aggregate's and the
            // face keeps its own surface.
            push_node(
                scene,
                NodeKind::Aggregate(Box::new(Aggregate {
                    kind: AggregateKind::List,
                    children,
                    end_span: Span::default(),
                })),
                Binding::None,
                Span::default(),
            )
        } else {
            aggregate(
                scene,
                children,
                &bounds,
                threshold,
                Binding::None,
                Span::default(),
            )
        };
        if let Some(list) = textures.get(&surface) {
            scene.nodes[id.0 as usize].textures = list.clone().into_boxed_slice();
        }
        kept.push(id);
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_words_and_unique() {
        let mut n = Namer::default();
        assert_eq!(n.name("Cube.001", "o"), "Cube.001");
        assert_eq!(n.name("Cube.001", "o"), "Cube.001_2");
        assert_eq!(n.name("sphere", "o"), "sphere_");
        assert_eq!(n.name("12 pieces", "o"), "n12_pieces");
        assert_eq!(n.name("  ", "mesh"), "mesh");
        assert_eq!(n.name("pi", "o"), "pi_");
    }

    #[test]
    fn grid_follows_the_extents() {
        let mut b = Aabb::default();
        b.add(DVec3::ZERO);
        b.add(DVec3::new(10.0, 10.0, 10.0));
        assert_eq!(grid_size(1000, &b), (10, 10, 10));
        let mut flat = Aabb::default();
        flat.add(DVec3::ZERO);
        flat.add(DVec3::new(100.0, 100.0, 0.0));
        let (x, y, z) = grid_size(10_000, &flat);
        assert!(x == y && x > 50 && z == 1, "{x} {y} {z}");
        assert_eq!(grid_size(100_000_000, &b), (128, 128, 128));
    }
}
