//! Converters between `.ray` and other scene formats.
//!
//! A format is a folder with a front end (reading into the one
//! [`crate::scene`] model) and/or a back end (writing it), chosen by file
//! extension ([`Format`]). In: `.ray`, and meshes through the importers
//! ([`import`]: Wavefront OBJ + MTL, glTF 2.0, NFF). Out: glTF 2.0 (`.glb`,
//! `.gltf`) and Wavefront OBJ (`.obj` + `.mtl`).
//!
//! The pipeline is `load or import → proc::scene_mesh::build (tessellation,
//! CSG) → back end → files`, the scene's object graph freed before the back
//! end runs (it writes from the mesh scene and the scene's settings). Back
//! ends return their files in memory; [`convert`]
//! writes each one to a temporary file beside the target and renames them
//! all at the end, so a failed conversion leaves no partial output and the
//! input is never overwritten.

pub mod gltf;
pub mod import;
pub mod material;
pub mod mtv;
pub mod nff;
pub mod obj;
pub mod ray;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use crate::load::{load_scene, LoadOptions};
use crate::proc::scene_mesh::{build, BuildOptions, MeshScene};
use crate::proc::tessellate::Tolerance;
use crate::scene::Scene;

/// A file format, known by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// rayshade's own `.ray`.
    Ray,
    /// glTF 2.0 binary (`.glb`).
    Glb,
    /// glTF 2.0 JSON (`.gltf`, with an external `.bin` or embedded data).
    Gltf,
    /// Wavefront OBJ with an MTL material library.
    Obj,
    /// Eric Haines' Neutral File Format (the SPD's own output); read only.
    Nff,
}

impl Format {
    /// The format of a path, by extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "ray" => Format::Ray,
            "glb" => Format::Glb,
            "gltf" => Format::Gltf,
            "obj" => Format::Obj,
            "nff" => Format::Nff,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Format::Ray => "rayshade (.ray)",
            Format::Glb => "glTF binary (.glb)",
            Format::Gltf => "glTF (.gltf)",
            Format::Obj => "Wavefront OBJ (.obj)",
            Format::Nff => "Neutral File Format (.nff)",
        }
    }

    /// Whether it is a mesh format read by an importer.
    pub fn is_mesh(self) -> bool {
        !matches!(self, Format::Ray)
    }

    /// Whether there is a back end writing this format.
    pub fn can_write(self) -> bool {
        matches!(self, Format::Glb | Format::Gltf | Format::Obj | Format::Ray)
    }
}

/// Which axis is up in the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Up {
    /// glTF's (and most viewers') +Y: rayshade's +Z is turned onto +Y at
    /// the root.
    #[default]
    Y,
    /// Keep rayshade's +Z.
    Z,
}

/// The files a mesh's texture images are written as beside a `.ray`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TextureFormat {
    /// The reference's mtv images (`NAME.mtv`), which the original
    /// rayshade 4.0 reads: PNGs are converted, mtv files kept.
    #[default]
    Mtv,
    /// The images as they are (PNG, which only this renderer reads).
    Png,
}

/// Where a conversion says how far it is (`rayshade convert`'s progress
/// bar on standard error).
pub trait ConvertProgress: Send + Sync {
    /// A stage begins: `what` names it ("tessellating", "writing x.obj");
    /// `total` is its units of work (triangles), 0 when not counted.
    fn stage(&self, what: &str, total: u64);
    /// `n` more units of the current stage are done.
    fn advance(&self, n: u64);
}

/// A shared [`ConvertProgress`] in the options; the default reports
/// nothing.
#[derive(Clone, Default)]
pub struct Progress(Option<Arc<dyn ConvertProgress>>);

impl Progress {
    pub fn new(progress: Arc<dyn ConvertProgress>) -> Progress {
        Progress(Some(progress))
    }
    pub fn stage(&self, what: &str, total: u64) {
        if let Some(p) = &self.0 {
            p.stage(what, total);
        }
    }
    pub fn advance(&self, n: u64) {
        if let Some(p) = &self.0 {
            p.advance(n);
        }
    }
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Progress(reported)"
        } else {
            "Progress(none)"
        })
    }
}

/// What the user asked for.
#[derive(Clone, Debug, Default)]
pub struct ConvertOptions {
    pub tolerance: Tolerance,
    pub up: Up,
    /// `.gltf` only: embed the binary data as a data URI instead of a
    /// `.bin` file beside it.
    pub embed: bool,
    /// Bake procedural textures to square PNG images of this size (checker,
    /// blotch, marble, fbm, wood; bump-like ones change no colour); `None`,
    /// or a texture that cannot be baked: drop them with a diagnostic
    /// naming each.
    pub bake_textures: Option<u32>,
    /// The time to freeze animation at (`None`: the scene's `starttime`).
    pub time: Option<f64>,
    /// Mesh input: the file's up axis when the user gave one (`None`: the
    /// format's own, +Y for glTF, as written for OBJ and NFF).
    pub input_up: Option<Up>,
    /// `.ray` output: write every default explicitly (`--expand`).
    pub expand: bool,
    /// `.ray` output from a mesh: the files its texture images become.
    pub texture_format: TextureFormat,
    /// The input's format when its extension does not say it (standard
    /// input, `--from`); `None`: by extension.
    pub from: Option<Format>,
    /// Where the stages and the written triangles are reported.
    pub progress: Progress,
}

/// A file a back end produced: its path and contents.
pub struct OutputFile {
    pub path: PathBuf,
    pub bytes: Vec<u8>,
}

/// A back end: writes the mesh scene as files (kept in memory).
pub trait Backend {
    fn format(&self) -> Format;
    /// The files to write for `target`: the first is the target itself.
    fn write(
        &self,
        scene: &Scene,
        meshes: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String>;
}

/// The back end of a format, if there is one.
pub fn backend(format: Format) -> Option<Box<dyn Backend>> {
    match format {
        Format::Glb | Format::Gltf => Some(Box::new(gltf::back::GltfWriter { format })),
        Format::Obj => Some(Box::new(obj::back::ObjWriter)),
        Format::Ray | Format::Nff => None,
    }
}

/// Figures of a finished conversion.
#[derive(Clone, Debug, Default)]
pub struct ConvertStats {
    /// Triangles with instances expanded (what a viewer draws).
    pub triangles: usize,
    /// Triangles stored (shared meshes once).
    pub stored_triangles: usize,
    pub nodes: usize,
    pub meshes: usize,
    pub materials: usize,
    /// Bytes written, all files together.
    pub bytes: u64,
    pub files: Vec<PathBuf>,
}

/// The outcome of [`convert`]: diagnostics always, stats when files were
/// written.
pub struct ConvertOutcome {
    pub diagnostics: Diagnostics,
    pub stats: Option<ConvertStats>,
    /// The scene's source (to render diagnostics), when it was read.
    pub source: Option<std::sync::Arc<crate::span::SourceUnit>>,
}

fn fail(diags: &mut Diagnostics, code: crate::diagnostic::Code, msg: String) {
    diags.push(Diagnostic::new(code, msg));
}

/// Why a pair of formats cannot be converted, if it cannot. `from` is
/// the input's format if known, else its extension tells.
pub fn check_pair(
    input: &Path,
    from: Option<Format>,
    output: &Path,
) -> Result<(Format, Format), Box<Diagnostic>> {
    let from = from.or_else(|| Format::from_path(input)).ok_or_else(|| {
        Box::new(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                format!(
                    "cannot tell the format of `{}` from its extension (expected .ray, .obj, .gltf, .glb or .nff)",
                    input.display()
                ),
            )
            .with_help("name the input's format with --from"),
        )
    })?;
    let to = Format::from_path(output).ok_or_else(|| {
        Box::new(Diagnostic::new(
            codes::UNSUPPORTED_CONVERSION,
            format!(
                "cannot tell the format of `{}` from its extension (expected .glb, .gltf, .obj or .ray)",
                output.display()
            ),
        ))
    })?;
    if to == Format::Nff {
        return Err(Box::new(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                "writing NFF is not supported: NFF is read only",
            )
            .with_help("convert to .glb, .gltf or .obj"),
        ));
    }
    Ok((from, to))
}

/// Reads the input: a `.ray` scene through the front end, a mesh through
/// its importer. `Err` holds the diagnostics when nothing could be read.
pub fn read_input(
    input: &Path,
    from: Format,
    options: &ConvertOptions,
    load: &LoadOptions,
) -> (Option<Scene>, Diagnostics) {
    let (scene, diags, _) = read_input_for(input, from, options, load, None);
    (scene, diags)
}

/// [`read_input`] for a `.ray` written into `ray_dir`, when converting to
/// one: a mesh's texture images are named from there, and the images the
/// `.ray` needs beside it (embedded ones) are returned.
fn read_input_for(
    input: &Path,
    from: Format,
    options: &ConvertOptions,
    load: &LoadOptions,
    ray_dir: Option<&Path>,
) -> (Option<Scene>, Diagnostics, Vec<OutputFile>) {
    if from.is_mesh() {
        let import_options = import::ImportOptions {
            up: options.input_up,
            output_dir: ray_dir.map(Path::to_path_buf),
            texture_format: options.texture_format,
            ..import::ImportOptions::default()
        };
        let read = crate::load::read_source(input, load)
            .and_then(|bytes| import::read_mesh_bytes(input, bytes, from, &import_options));
        return match read {
            Ok(i) => (Some(i.scene), i.diagnostics, i.files),
            Err(e) => {
                let mut diags = Diagnostics::new();
                fail(
                    &mut diags,
                    codes::IO_ERROR,
                    format!("cannot read `{}`: {e}", input.display()),
                );
                (None, diags, Vec::new())
            }
        };
    }
    let mut load = load.clone();
    // A height field or image that cannot be read would silently change
    // the export: make it an error.
    load.lower.data_file_severity = Severity::Error;
    match load_scene(input, &load) {
        Ok(l) => (Some(l.scene), l.diagnostics, Vec::new()),
        Err(e) => {
            let mut diags = Diagnostics::new();
            fail(
                &mut diags,
                codes::IO_ERROR,
                format!("cannot read `{}`: {}", input.display(), e.error),
            );
            (None, diags, Vec::new())
        }
    }
}

/// Converts `input` to `output` (format by extension). Loads the scene
/// with data files required, builds the mesh scene, runs the back end and
/// writes its files atomically. Every problem is a diagnostic; nothing is
/// written when an error stops the conversion.
pub fn convert(
    input: &Path,
    output: &Path,
    options: &ConvertOptions,
    load: &LoadOptions,
) -> ConvertOutcome {
    let mut diags = Diagnostics::with_cap(load.max_errors.unwrap_or(Diagnostics::DEFAULT_CAP));
    let (from, to) = match check_pair(input, options.from, output) {
        Ok(p) => p,
        Err(d) => {
            diags.push(*d);
            return ConvertOutcome {
                diagnostics: diags,
                stats: None,
                source: None,
            };
        }
    };
    if let Err(m) = options.tolerance.validate() {
        fail(&mut diags, codes::UNSUPPORTED_CONVERSION, m);
        return ConvertOutcome {
            diagnostics: diags,
            stats: None,
            source: None,
        };
    }
    if same_file(input, output) {
        fail(
            &mut diags,
            codes::IO_ERROR,
            format!(
                "the output `{}` is the input file; not overwriting it",
                output.display()
            ),
        );
        return ConvertOutcome {
            diagnostics: diags,
            stats: None,
            source: None,
        };
    }
    let ray_dir = (to == Format::Ray).then(|| {
        output
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
    });
    options
        .progress
        .stage(&format!("reading {}", input.display()), 0);
    let (scene, read_diags, images) = read_input_for(input, from, options, load, ray_dir);
    diags.extend(read_diags);
    let Some(scene) = scene else {
        return ConvertOutcome {
            diagnostics: diags,
            stats: None,
            source: None,
        };
    };
    let source = Some(scene.source.clone());
    if diags.has_errors() {
        return ConvertOutcome {
            diagnostics: diags,
            stats: None,
            source,
        };
    }
    let outcome = if to == Format::Ray {
        write_ray(&scene, output, options, &mut diags, images)
    } else {
        convert_scene(scene, output, to, options, &mut diags)
    };
    ConvertOutcome {
        diagnostics: diags,
        stats: outcome,
        source,
    }
}

/// Builds the mesh scene with the default CSG kernel.
pub fn mesh_scene(scene: &Scene, options: &ConvertOptions, diags: &mut Diagnostics) -> MeshScene {
    let bo = BuildOptions {
        tolerance: options.tolerance,
        time: options.time,
        bake_textures: options.bake_textures,
        ..BuildOptions::default()
    };
    #[cfg(feature = "csg")]
    {
        let k = crate::csg::manifold::ManifoldKernel;
        build(scene, &bo, Some(&k), diags)
    }
    #[cfg(not(feature = "csg"))]
    {
        build::<crate::csg::NoKernel>(scene, &bo, None, diags)
    }
}

/// The part of [`convert`] after loading: mesh scene, back end, files.
/// Takes the scene to free its object graph once the mesh scene is built:
/// the back ends write from the mesh scene and the scene's settings, and
/// a large mesh's graph would otherwise sit beside the mesh scene and the
/// output file in memory.
pub fn convert_scene(
    mut scene: Scene,
    output: &Path,
    to: Format,
    options: &ConvertOptions,
    diags: &mut Diagnostics,
) -> Option<ConvertStats> {
    if to == Format::Ray {
        return write_ray(&scene, output, options, diags, Vec::new());
    }
    let Some(back) = backend(to) else {
        fail(
            diags,
            codes::UNSUPPORTED_CONVERSION,
            format!("no writer for {}", to.name()),
        );
        return None;
    };
    options.progress.stage("tessellating", 0);
    let meshes = mesh_scene(&scene, options, diags);
    if diags.has_errors() {
        return None;
    }
    scene.clear_object_graph();
    options.progress.stage(
        &format!("writing {}", output.display()),
        if to == Format::Obj {
            // The OBJ writer counts the triangles it writes.
            meshes.expanded_triangles() as u64
        } else {
            0
        },
    );
    let files = match back.write(&scene, &meshes, options, output, diags) {
        Ok(f) => f,
        Err(m) => {
            fail(diags, codes::IO_ERROR, m);
            return None;
        }
    };
    if diags.has_errors() {
        return None;
    }
    options.progress.stage(&saving(&files), 0);
    match write_atomically(&files) {
        Ok(bytes) => Some(ConvertStats {
            triangles: meshes.expanded_triangles(),
            stored_triangles: meshes.stored_triangles(),
            nodes: meshes.nodes.len(),
            meshes: meshes.meshes.len(),
            materials: meshes.materials.len(),
            bytes,
            files: files.iter().map(|f| f.path.clone()).collect(),
        }),
        Err(m) => {
            fail(diags, codes::IO_ERROR, m);
            None
        }
    }
}

/// The `.ray` back end: the scene model written as text, no meshes;
/// `images` (an imported mesh's embedded textures) are written with it.
fn write_ray(
    scene: &Scene,
    output: &Path,
    options: &ConvertOptions,
    diags: &mut Diagnostics,
    images: Vec<OutputFile>,
) -> Option<ConvertStats> {
    let opts = ray::WriteOptions {
        expand: options.expand,
        ..ray::WriteOptions::default()
    };
    options
        .progress
        .stage(&format!("writing {}", output.display()), 0);
    let text = ray::write_scene_reporting(scene, &opts, diags);
    if diags.has_errors() {
        return None;
    }
    let mut files = vec![OutputFile {
        path: output.to_path_buf(),
        bytes: text.into_bytes(),
    }];
    files.extend(images);
    match write_atomically(&files) {
        Ok(bytes) => Some(ConvertStats {
            nodes: scene.nodes.len(),
            bytes,
            files: files.iter().map(|f| f.path.clone()).collect(),
            ..ConvertStats::default()
        }),
        Err(m) => {
            fail(diags, codes::IO_ERROR, m);
            None
        }
    }
}

/// The progress stage of writing `files` to disk.
fn saving(files: &[OutputFile]) -> String {
    let bytes: usize = files.iter().map(|f| f.bytes.len()).sum();
    format!("saving {} MB", bytes.div_ceil(1_000_000))
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Writes every file to a temporary name in its directory, then renames
/// them all; on any failure removes what it wrote. Returns the bytes.
pub fn write_atomically(files: &[OutputFile]) -> Result<u64, String> {
    let mut temps: Vec<(PathBuf, &Path)> = Vec::new();
    let cleanup = |temps: &[(PathBuf, &Path)]| {
        for (t, _) in temps {
            let _ = std::fs::remove_file(t);
        }
    };
    let mut total = 0u64;
    for f in files {
        let dir = f
            .path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = f
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let temp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
        if let Err(e) = std::fs::write(&temp, &f.bytes) {
            cleanup(&temps);
            let _ = std::fs::remove_file(&temp);
            return Err(format!("cannot write `{}`: {e}", f.path.display()));
        }
        total += f.bytes.len() as u64;
        temps.push((temp, &f.path));
    }
    for (i, (t, target)) in temps.iter().enumerate() {
        if let Err(e) = std::fs::rename(t, target) {
            cleanup(&temps[i..]);
            return Err(format!("cannot write `{}`: {e}", target.display()));
        }
    }
    Ok(total)
}
