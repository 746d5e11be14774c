//! Converters between `.ray` and other scene formats.
//!
//! A format is a folder with a front end ([`Frontend`], reading into the
//! one [`crate::scene`] model) and/or a back end ([`Backend`], writing it),
//! and one line in the format table ([`FORMATS`], in [`formats`]) that
//! names its extensions and both ends; a file's format is its extension's
//! ([`Format::from_path`]). In: `.ray`, and meshes through the importers
//! ([`import`]: Wavefront OBJ + MTL, glTF 2.0, NFF). Out: glTF 2.0 (`.glb`,
//! `.gltf`), Wavefront OBJ (`.obj` + `.mtl`), and the closed solids alone
//! for 3D printing ([`print`]: STL, 3MF).
//!
//! The pipeline is `front end → proc::scene_mesh::build (tessellation,
//! CSG) → back end → files`, the scene's object graph freed before the back
//! end runs when it writes from the mesh scene and the scene's settings
//! alone ([`BackendInput`]; the `.ray` writer builds no meshes). Back
//! ends return their files in memory, except a [`StreamingBackend`]'s main
//! file (OBJ's, which expanding instances can make gigabytes), written as
//! it is made; [`convert`] checks the output before the work and writes
//! the files as one group through [`crate::safe_write`] (temporary files
//! renamed at the end, the main file last: a failed conversion leaves no
//! partial output), never onto an input of the run, and onto an existing
//! `.ray` only with [`ConvertOptions::force`].

pub mod formats;
pub mod gltf;
pub mod import;
pub mod material;
pub mod mtv;
pub mod nff;
pub mod obj;
pub mod print;
pub mod ray;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use crate::load::{LoadOptions, Loaded, WithStdin};
use crate::lower::ImageFiles;
use crate::proc::count::{scene_triangles, TriangleCount};
use crate::proc::scene_mesh::{build, BuildOptions, MeshScene};
use crate::proc::tessellate::Tolerance;
pub use crate::safe_write::OutputFile;
use crate::safe_write::{self, Protection, SceneFiles};
use crate::scene::Scene;
use crate::syntax::preprocess::{FileLoader, FsLoader, ReadError};

pub use formats::{Format, FormatEntry, FORMATS};
pub use import::Imported;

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

/// Whose light units the glTF lights are written for (docs/export.md,
/// "Lights"): the intensities differ by Blender's 683 lm/W.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LightsFor {
    /// glTF viewers that show luminance as it is (three.js, the Khronos
    /// sample viewer, Blender's "Unitless" import): 1 cd/m² is a pixel
    /// value of 1.
    #[default]
    Viewers,
    /// Blender's default ("Standard") glTF import, which turns lux and
    /// candela into W/m² and W at 683 lm/W: 683 cd/m² is a pixel value
    /// of 1.
    Blender,
}

/// The size of baked texture images unless the user gives one.
pub const DEFAULT_BAKE_SIZE: u32 = 512;

/// The files a mesh's texture images are written as beside a `.ray`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TextureFormat {
    /// The reference's mtv images (`NAME.mtv`), which the original
    /// rayshade 4.0 reads: PNGs are converted, mtv files kept.
    #[default]
    Mtv,
    /// The images as they are (PNG or JPEG, which only this renderer
    /// reads).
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
#[derive(Clone, Debug)]
pub struct ConvertOptions {
    pub tolerance: Tolerance,
    pub up: Up,
    /// `.gltf` only: embed the binary data as a data URI instead of a
    /// `.bin` file beside it.
    pub embed: bool,
    /// Bake procedural textures to square PNG images of this size (checker,
    /// blotch, marble, fbm, wood; bump-like ones change no colour); `None`,
    /// or a texture that cannot be baked: drop them with a diagnostic
    /// naming each. Default: [`DEFAULT_BAKE_SIZE`].
    pub bake_textures: Option<u32>,
    /// glTF output: the light units (default: viewers').
    pub lights_for: LightsFor,
    /// The time to freeze animation at (`None`: the scene's `starttime`).
    pub time: Option<f64>,
    /// Mesh input: the file's up axis when the user gave one (`None`: the
    /// format's own, +Y for glTF, as written for OBJ and NFF).
    pub input_up: Option<Up>,
    /// `.ray` output: write every default explicitly (`--expand`).
    pub expand: bool,
    /// `.ray` output from a mesh: the files its texture images become.
    pub texture_format: TextureFormat,
    /// Replace an existing `.ray` output (`--force`); other outputs are
    /// replaced anyway.
    pub force: bool,
    /// The input's format when its extension does not say it (standard
    /// input, `--from`); `None`: by extension.
    pub from: Option<Format>,
    /// Where the stages and the written triangles are reported.
    pub progress: Progress,
    /// `.stl` output: ASCII instead of binary (`--ascii`).
    pub stl_ascii: bool,
    /// `.3mf` output: what one scene unit is (`--unit`).
    pub unit: print::Unit,
}

impl Default for ConvertOptions {
    fn default() -> ConvertOptions {
        ConvertOptions {
            tolerance: Tolerance::default(),
            up: Up::default(),
            embed: false,
            bake_textures: Some(DEFAULT_BAKE_SIZE),
            lights_for: LightsFor::default(),
            time: None,
            input_up: None,
            expand: false,
            texture_format: TextureFormat::default(),
            force: false,
            from: None,
            progress: Progress::default(),
            stl_ascii: false,
            unit: print::Unit::default(),
        }
    }
}

/// What a front end is asked for besides the file: the options of both
/// kinds of reader (each takes its own).
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// A `.ray`'s: the preprocessor (includes, `cpp`), lowering (data
    /// files), the error cap; and what standard input held.
    pub load: LoadOptions,
    /// A mesh's: its up axis, grids, where its images go.
    pub import: import::ImportOptions,
}

/// A front end: reads a file of its format into the one scene model.
pub trait Frontend: Sync {
    /// Reads the scene in `path`, whose bytes `files` serves (the file
    /// system, standard input, memory), with the files it refers to: a
    /// `.ray`'s includes (through the preprocessor, which `options.load`
    /// sets up), a mesh's side files (MTL libraries, buffers, images),
    /// looked up beside it. `Err` only when `path` itself cannot be read;
    /// every other problem is a diagnostic in the outcome.
    fn read(
        &self,
        path: &Path,
        files: &dyn FileLoader,
        options: &ReadOptions,
    ) -> Result<Imported, ReadError>;
}

/// What a back end writes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendInput {
    /// The mesh scene and the scene's settings: the object graph is freed
    /// once the meshes are built.
    Meshes,
    /// The mesh scene, pointing back at the scene's nodes (their spans).
    MeshesAndGraph,
    /// The scene model itself; no meshes are built (the `.ray` writer).
    Scene,
}

/// A back end: writes the mesh scene (or the scene) as files (kept in
/// memory).
pub trait Backend: Sync {
    fn format(&self) -> Format;
    /// What it writes from. By default the meshes alone; a 3D-printing
    /// format's also the object graph, which its diagnostics of the
    /// solids left out point at (RS916).
    fn input(&self) -> BackendInput {
        if self.format().entry().is_print {
            BackendInput::MeshesAndGraph
        } else {
            BackendInput::Meshes
        }
    }
    /// The files to write for `target`: the first is the target itself.
    /// `meshes` is empty when [`Backend::input`] is [`BackendInput::Scene`].
    fn write(
        &self,
        scene: &Scene,
        meshes: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String>;

    /// The back end as a [`StreamingBackend`], if its main file is written
    /// as it is made (`None`: [`Backend::write`] is used).
    fn streaming(&self) -> Option<&dyn StreamingBackend> {
        None
    }
}

/// A back end whose main file can be far larger than the mesh scene (OBJ
/// expands instancing: 7,381 instanced spheres are gigabytes of text), so
/// it writes that file through a stream as it makes it, in bounded
/// memory; the other files are small and returned in memory. It reports
/// each triangle it writes to the options' [`Progress`] (the stage's total
/// is the expanded triangles).
pub trait StreamingBackend: Sync {
    /// The format it writes.
    fn writes(&self) -> Format;

    /// Writes the target's contents to `out`; returns the other files.
    fn write_main(
        &self,
        scene: &Scene,
        meshes: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        out: &mut dyn std::io::Write,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String>;
}

/// A streaming back end is a back end: [`Backend::write`] is its
/// [`StreamingBackend::write_main`] into memory.
impl<T: StreamingBackend> Backend for T {
    fn format(&self) -> Format {
        self.writes()
    }

    /// The whole main file in memory, first, then the others (what
    /// [`convert`] does not do: it streams the main file through
    /// [`StreamingBackend::write_main`]).
    fn write(
        &self,
        scene: &Scene,
        meshes: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String> {
        let mut main = Vec::new();
        let rest = self.write_main(scene, meshes, options, target, &mut main, diags)?;
        let mut files = vec![OutputFile {
            path: target.to_path_buf(),
            bytes: main,
        }];
        files.extend(rest);
        Ok(files)
    }

    fn streaming(&self) -> Option<&dyn StreamingBackend> {
        Some(self)
    }
}

/// Reads a scene file of `format` through its front end, from the file
/// system, or from memory for [`crate::load::STDIN_PATH`] when `options.load.stdin`
/// holds it. `Err` when the file cannot be read, or nothing reads the
/// format.
pub fn read_scene(
    path: &Path,
    format: Format,
    options: &ReadOptions,
) -> Result<Imported, ReadError> {
    let Some(frontend) = format.frontend() else {
        return Err(ReadError {
            path: path.to_path_buf(),
            error: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{} is written only, not read", format.name()),
            ),
        });
    };
    match &options.load.stdin {
        Some(stdin) => frontend.read(
            path,
            &WithStdin {
                stdin,
                files: &FsLoader,
            },
            options,
        ),
        None => frontend.read(path, &FsLoader, options),
    }
}

/// Reads a scene file of any format for the commands that read a scene as
/// they read a `.ray` (`render`): the format by extension, `.ray` when the
/// extension names none that is read; a mesh with the importers' defaults.
pub fn load_any(path: &Path, load: &LoadOptions) -> Result<Loaded, ReadError> {
    let format = Format::from_path(path)
        .filter(|f| f.can_read())
        .unwrap_or(Format::Ray);
    let options = ReadOptions {
        load: load.clone(),
        import: import::ImportOptions::default(),
    };
    read_scene(path, format, &options).map(|read| Loaded {
        unit: read.scene.source.clone(),
        scene: read.scene,
        diagnostics: read.diagnostics,
    })
}

/// The error for an input whose format its extension does not tell.
pub fn unknown_input_format(input: &Path) -> Diagnostic {
    Diagnostic::new(
        codes::UNSUPPORTED_CONVERSION,
        format!(
            "cannot tell the format of `{}` from its extension (expected {})",
            input.display(),
            formats::extensions_list(Format::can_read)
        ),
    )
    .with_help("name the input's format with --from")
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
    let from = from
        .or_else(|| Format::from_path(input))
        .ok_or_else(|| Box::new(unknown_input_format(input)))?;
    let to = Format::from_path(output).ok_or_else(|| {
        Box::new(Diagnostic::new(
            codes::UNSUPPORTED_CONVERSION,
            format!(
                "cannot tell the format of `{}` from its extension (expected {})",
                output.display(),
                formats::extensions_list(Format::can_write)
            ),
        ))
    })?;
    if !from.can_read() {
        return Err(Box::new(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                format!(
                    "reading {} is not supported: it is written only",
                    from.name()
                ),
            )
            .with_help(format!(
                "convert from {}",
                formats::extensions_list(Format::can_read)
            )),
        ));
    }
    if !to.can_write() {
        return Err(Box::new(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                format!("writing {} is not supported: it is read only", to.name()),
            )
            .with_help(format!(
                "convert to {}",
                formats::extensions_list(Format::can_write)
            )),
        ));
    }
    Ok((from, to))
}

/// Reads the input through its format's front end. `None` (with the
/// diagnostics) when nothing could be read.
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
    let mut load = load.clone();
    // A height field that cannot be read would silently change the export:
    // make it an error. A texture's image or colormap only drops the
    // texture (baked textures need them; RS906 says which was dropped); a
    // `.ray` keeps an image's name as written.
    load.lower.data_file_severity = Severity::Error;
    load.lower.texture_file_severity = Some(Severity::Warning);
    load.lower.image_files = ImageFiles::NotRead {
        outcome: match ray_dir {
            Some(_) => "`convert` goes on and writes the texture's file name as it is",
            None => "`convert` goes on without this texture",
        },
    };
    let read = ReadOptions {
        load,
        import: import::ImportOptions {
            up: options.input_up,
            output_dir: ray_dir.map(Path::to_path_buf),
            texture_format: options.texture_format,
            ..import::ImportOptions::default()
        },
    };
    match read_scene(input, from, &read) {
        Ok(r) => (Some(r.scene), r.diagnostics, r.files),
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
    // Before any work: an output that cannot be written fails at once.
    if let Err(e) = safe_write::check(output, &protection(to, options, [input])) {
        diags.push(e.to_diagnostic());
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
    // The scene's includes are inputs too: checked before the work.
    let mut guard = scene_protection(&scene, to, options);
    guard.add_input(input);
    if let Err(e) = safe_write::check(output, &guard) {
        diags.push(e.to_diagnostic());
        return ConvertOutcome {
            diagnostics: diags,
            stats: None,
            source,
        };
    }
    let outcome = write_scene(scene, output, to, options, &mut diags, images);
    ConvertOutcome {
        diagnostics: diags,
        stats: outcome,
        source,
    }
}

/// What the files of a conversion to `to` must not replace: the `inputs`;
/// an existing `.ray` unless `force` (a mesh never goes onto one).
fn protection<'a>(
    to: Format,
    options: &ConvertOptions,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Protection {
    let scenes = if to == Format::Ray {
        SceneFiles::NewUnlessForced {
            force: options.force,
        }
    } else {
        SceneFiles::Never
    };
    Protection::new(scenes).with_inputs(inputs)
}

/// [`protection`] with the files the scene was read from (its includes).
fn scene_protection(scene: &Scene, to: Format, options: &ConvertOptions) -> Protection {
    protection(
        to,
        options,
        scene.source.map.files.iter().map(|f| f.path.as_path()),
    )
}

/// What the mesh builder is asked for a conversion with `options`.
fn build_options(options: &ConvertOptions) -> BuildOptions {
    BuildOptions {
        tolerance: options.tolerance,
        time: options.time,
        bake_textures: options.bake_textures,
        ..BuildOptions::default()
    }
}

/// The triangles [`mesh_scene`] would make (instances expanded), counted
/// without making them; CSG nodes are evaluated with the default kernel.
pub fn count_triangles(scene: &Scene, options: &ConvertOptions) -> TriangleCount {
    let bo = build_options(options);
    #[cfg(feature = "csg")]
    {
        let k = crate::csg::manifold::ManifoldKernel;
        scene_triangles(scene, &bo, Some(&k))
    }
    #[cfg(not(feature = "csg"))]
    {
        scene_triangles::<crate::csg::NoKernel>(scene, &bo, None)
    }
}

/// Builds the mesh scene with the default CSG kernel.
pub fn mesh_scene(scene: &Scene, options: &ConvertOptions, diags: &mut Diagnostics) -> MeshScene {
    let bo = build_options(options);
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
    scene: Scene,
    output: &Path,
    to: Format,
    options: &ConvertOptions,
    diags: &mut Diagnostics,
) -> Option<ConvertStats> {
    write_scene(scene, output, to, options, diags, Vec::new())
}

/// [`convert_scene`] writing `extra` files with the output: the images an
/// imported mesh's `.ray` names beside it.
fn write_scene(
    mut scene: Scene,
    output: &Path,
    to: Format,
    options: &ConvertOptions,
    diags: &mut Diagnostics,
    extra: Vec<OutputFile>,
) -> Option<ConvertStats> {
    let Some(back) = to.backend() else {
        fail(
            diags,
            codes::UNSUPPORTED_CONVERSION,
            format!("no writer for {}", to.name()),
        );
        return None;
    };
    let input = back.input();
    let meshes = if input == BackendInput::Scene {
        MeshScene::default()
    } else {
        options.progress.stage("tessellating", 0);
        let meshes = mesh_scene(&scene, options, diags);
        if diags.has_errors() {
            return None;
        }
        meshes
    };
    if input == BackendInput::Meshes {
        scene.clear_object_graph();
    }
    options.progress.stage(
        &format!("writing {}", output.display()),
        if back.streaming().is_some() {
            // A streaming back end counts the triangles it writes.
            meshes.expanded_triangles() as u64
        } else {
            0
        },
    );
    let protection = scene_protection(&scene, to, options);
    let mut files: Vec<PathBuf> = Vec::new();
    let written = match back.streaming() {
        // The main file streamed into its place as it is made, the files
        // it names beside it (OBJ: the .mtl and baked images).
        Some(streaming) => safe_write::write_streamed_group(output, &protection, |out| {
            let others = streaming.write_main(&scene, &meshes, options, output, out, diags);
            match others {
                Ok(_) if diags.has_errors() => Err(None),
                Ok(mut others) => {
                    others.extend(extra);
                    files.push(output.to_path_buf());
                    files.extend(others.iter().map(|f| f.path.clone()));
                    Ok(others)
                }
                Err(m) => Err(Some(m)),
            }
        }),
        None => match back.write(&scene, &meshes, options, output, diags) {
            Ok(_) if diags.has_errors() => Ok(Err(None)),
            Ok(mut all) => {
                all.extend(extra);
                options.progress.stage(&saving(&all), 0);
                files = all.iter().map(|f| f.path.clone()).collect();
                safe_write::write_group(&all, &protection).map(Ok)
            }
            Err(m) => Ok(Err(Some(m))),
        },
    };
    match written {
        Ok(Err(None)) => None,
        Ok(Err(Some(m))) => {
            fail(diags, codes::IO_ERROR, m);
            None
        }
        Ok(Ok(bytes)) => Some(ConvertStats {
            triangles: meshes.expanded_triangles(),
            stored_triangles: meshes.stored_triangles(),
            nodes: match input {
                BackendInput::Scene => scene.nodes.len(),
                _ => meshes.nodes.len(),
            },
            meshes: meshes.meshes.len(),
            materials: meshes.materials.len(),
            bytes,
            files,
        }),
        Err(e) => {
            diags.push(e.to_diagnostic());
            None
        }
    }
}

/// Files at least this large, made at least twice as large by expanding
/// instancing, get warning RS920.
const EXPANSION_WARNING_BYTES: u64 = 16 << 20;

/// What writing every use of each shared mesh out in full cost, for a
/// format without instancing (OBJ, STL).
pub(crate) struct Expansion {
    /// Bytes of the whole file.
    pub bytes: u64,
    /// Bytes of the nodes that repeat a mesh already written.
    pub repeated_bytes: u64,
    /// Nodes that repeat a mesh, and the meshes they repeat.
    pub repeats: usize,
    pub repeated_meshes: usize,
}

impl Expansion {
    /// Warning RS920 when expanding instances made the `format` file large.
    pub fn warn(&self, ms: &MeshScene, format: &str, diags: &mut Diagnostics) {
        let once = self.bytes - self.repeated_bytes;
        if self.bytes < EXPANSION_WARNING_BYTES || self.repeated_bytes < once {
            return;
        }
        let size = |b: u64| {
            if b >= 1_000_000_000 {
                format!("{:.2} GB", b as f64 / 1e9)
            } else {
                format!("{:.1} MB", b as f64 / 1e6)
            }
        };
        let instead = if format == "OBJ" {
            "convert to .glb, which stores"
        } else {
            "convert to .3mf (or .glb), which store"
        };
        diags.push(
            Diagnostic::new(
                codes::INSTANCING_EXPANDED,
                format!(
                    "{format} has no instancing: {} more copies of {} shared mesh{} are written out, {} triangles in {} ({} with each mesh once)",
                    self.repeats,
                    self.repeated_meshes,
                    if self.repeated_meshes == 1 { "" } else { "es" },
                    ms.expanded_triangles(),
                    size(self.bytes),
                    size(once),
                ),
            )
            .with_help(format!(
                "{instead} each shared mesh once ({} triangles), or loosen --tolerance",
                ms.stored_triangles()
            )),
        );
    }
}

/// The progress stage of writing `files` to disk.
fn saving(files: &[OutputFile]) -> String {
    let bytes: usize = files.iter().map(|f| f.bytes.len()).sum();
    format!("saving {} MB", bytes.div_ceil(1_000_000))
}
