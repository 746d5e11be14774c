//! `rayshade convert IN OUT`: a scene to glTF (`.glb`, `.gltf`) or OBJ,
//! picked by the output's extension (see docs/export.md); a mesh (OBJ,
//! glTF, NFF) into a scene (docs/import.md).

use std::io::{self, IsTerminal};
use std::path::PathBuf;
use std::sync::Arc;

use clap::{ArgMatches, Args, ValueEnum};
use rayshade::converters::print::Unit;
use rayshade::converters::{
    convert, ConvertOptions, ConvertProgress, ConvertStats, Format, LightsFor, Progress,
    TextureFormat, Up, DEFAULT_BAKE_SIZE, FORMATS,
};
use rayshade::diagnostic::{codes, counted, Diagnostic, Diagnostics, Severity};
use rayshade::load::LoadOptions;
use rayshade::proc::tessellate::{Chord, Tolerance};
use rayshade::span::SourceMap;

use super::input::{is_stdin, read_stdin, scene_path, ErrorCapArgs, InputArgs};
use super::report::{RunOutput, SummaryFormat};
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

/// Which axis is up in the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UpAxis {
    /// Turn rayshade's +Z onto +Y (glTF's convention, most viewers').
    Y,
    /// Keep rayshade's +Z up.
    Z,
}

/// What one scene unit is in a 3MF file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitArg {
    /// Micrometres.
    Um,
    /// Millimetres.
    Mm,
    /// Centimetres.
    Cm,
    /// Metres.
    M,
    /// Inches.
    #[value(name = "in")]
    Inch,
    /// Feet.
    Ft,
}

impl UnitArg {
    fn unit(self) -> Unit {
        match self {
            UnitArg::Um => Unit::Micron,
            UnitArg::Mm => Unit::Millimeter,
            UnitArg::Cm => Unit::Centimeter,
            UnitArg::M => Unit::Meter,
            UnitArg::Inch => Unit::Inch,
            UnitArg::Ft => Unit::Foot,
        }
    }
}

/// The client whose light units the glTF lights are written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LightsForArg {
    /// glTF viewers that show luminance as it is: three.js, the Khronos
    /// sample viewer, Blender's "Unitless" glTF import.
    Viewers,
    /// Blender's default ("Standard") glTF import (683 lm/W).
    Blender,
}

/// The format of the input, when its extension does not tell it: one of
/// the formats the table says are read (`--from ray`, `obj`, …, each by
/// its first extension).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InputFormat(Format);

impl InputFormat {
    pub(super) fn format(self) -> Format {
        self.0
    }
}

impl ValueEnum for InputFormat {
    fn value_variants<'a>() -> &'a [Self] {
        static READ: std::sync::OnceLock<Vec<InputFormat>> = std::sync::OnceLock::new();
        READ.get_or_init(|| {
            FORMATS
                .iter()
                .filter(|e| e.format.can_read())
                .map(|e| InputFormat(e.format))
                .collect()
        })
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.extension()).help(self.0.name()))
    }
}

/// The files a mesh's texture images become beside a `.ray`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TextureFileFormat {
    /// mtv images (`NAME.mtv`), which the original rayshade 4.0 reads: PNGs
    /// are converted (alpha and 16-bit samples are noted and dropped).
    Mtv,
    /// The PNG files as they are (only this renderer reads them).
    Png,
}

/// Convert a scene: to glTF 2.0 (.glb, .gltf), Wavefront OBJ, STL, 3MF or
/// .ray; meshes (.obj, .gltf, .glb, .nff) to .ray.
///
/// The output format is chosen by OUT's extension. Every primitive is
/// tessellated, CSG is evaluated with the Manifold library, and whatever
/// cannot be carried over is reported (image textures are not exported,
/// so a missing image file is only a warning). Nothing is written when the
/// conversion fails, and no input of the run is ever overwritten. An
/// existing .ray is replaced only with --force; other outputs (.glb, .gltf,
/// .bin, .obj, .mtl, images) are replaced. OUT is checked before the work.
///
/// Exit status: 0 written, 1 the scene has errors, 2 bad usage or a file
/// that cannot be read or written.
#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// The scene to read: .ray, or a mesh (.obj, .gltf, .glb, .nff); `-`
    /// reads standard input (a .ray scene unless --from says otherwise;
    /// files it names are found from the current folder).
    #[arg(value_name = "IN")]
    pub input: PathBuf,

    /// The file to write: .glb, .gltf (with a .bin beside it, or --embed),
    /// .obj (with a .mtl beside it), .stl or .3mf (the closed solids only,
    /// for 3D printing) or .ray. Existing files are replaced, an existing
    /// .ray only with --force; an input of the run never.
    #[arg(value_name = "OUT")]
    pub output: PathBuf,

    /// Replace OUT if it is an existing .ray file (a scene is never
    /// replaced without it).
    #[arg(long)]
    pub force: bool,

    #[command(flatten)]
    pub tessellation: TessellationArgs,

    /// Up axis of the mesh side: of the output for .ray → mesh; of the
    /// input when reading a mesh (default: the format's convention, +Y for
    /// glTF, coordinates as written for OBJ and NFF), and of the output too
    /// for mesh → mesh.
    #[arg(long, value_enum, default_value_t = UpAxis::Y)]
    pub up: UpAxis,

    /// .gltf only: embed the binary data instead of writing a .bin file.
    #[arg(long)]
    pub embed: bool,

    /// .stl only: write ASCII STL (one `solid` per top-level solid)
    /// instead of binary.
    #[arg(long)]
    pub ascii: bool,

    /// .3mf only: what one scene unit is (the file's unit; nothing is
    /// scaled).
    #[arg(long, value_enum, value_name = "UNIT", default_value_t = UnitArg::Mm)]
    pub unit: UnitArg,

    /// The size N of the N×N PNG image textures are baked into, with the
    /// renderer's own textures, for an object as large as the scene
    /// (smaller ones get fewer texels, at least 16). Cloud and sky, which
    /// make surfaces transparent, are reported and dropped.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_BAKE_SIZE,
          value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub bake_textures: u32,

    /// Do not bake textures: every texture is reported and dropped.
    #[arg(long, conflicts_with = "bake_textures")]
    pub no_bake: bool,

    /// glTF output: whose light units to write the light intensities in.
    /// Only the intensities differ: Blender's Standard import divides them
    /// by 683 lm/W (docs/export.md, "Lights").
    #[arg(long, value_enum, value_name = "CLIENT", default_value_t = LightsForArg::Viewers)]
    pub lights_for: LightsForArg,

    /// The time at which animated transforms are evaluated (default: the
    /// scene's starttime).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub time: Option<f64>,

    /// .ray output: write every setting and surface component, defaults
    /// included.
    #[arg(long)]
    pub expand: bool,

    /// Mesh → .ray: write texture images as mtv files beside the .ray
    /// (the original rayshade reads only mtv or Utah RLE), or keep PNGs.
    #[arg(long, value_enum, value_name = "FORMAT", default_value_t = TextureFileFormat::Mtv)]
    pub texture_format: TextureFileFormat,

    /// The input's format, whatever its extension (default: by extension;
    /// `ray` for standard input).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub from: Option<InputFormat>,

    /// When to colour diagnostics.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    /// Show only errors and warnings, no progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,

    /// How to write diagnostics and the summary: `human` to standard
    /// error; `json` (one object, see docs/diagnostics.md) to standard
    /// output.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Human)]
    pub format: SummaryFormat,

    #[command(flatten)]
    pub errors: ErrorCapArgs,

    #[command(flatten)]
    pub input_args: InputArgs,
}

/// The summary of `--format json`: the files written and their figures
/// (the triangle, mesh and material counts are 0 for `.ray` output).
#[derive(serde::Serialize)]
struct JsonSummary {
    files: Vec<String>,
    triangles: usize,
    stored_triangles: usize,
    nodes: usize,
    meshes: usize,
    materials: usize,
    bytes: u64,
}

impl JsonSummary {
    fn of(s: &ConvertStats) -> JsonSummary {
        JsonSummary {
            files: s.files.iter().map(|f| f.display().to_string()).collect(),
            triangles: s.triangles,
            stored_triangles: s.stored_triangles,
            nodes: s.nodes,
            meshes: s.meshes,
            materials: s.materials,
            bytes: s.bytes,
        }
    }
}

/// The progress bar on standard error: a spinner with the stage and the
/// time taken, and a bar where the stage counts its work (the triangles
/// of an OBJ file).
struct Bar(indicatif::ProgressBar);

impl Bar {
    /// A bar when standard error is a terminal and `-q` was not given.
    fn for_stderr(quiet: bool) -> Option<Arc<Bar>> {
        if quiet || !io::stderr().is_terminal() {
            return None;
        }
        let bar = indicatif::ProgressBar::new_spinner();
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        Some(Arc::new(Bar(bar)))
    }
}

impl ConvertProgress for Bar {
    fn stage(&self, what: &str, total: u64) {
        let template = if total > 0 {
            "{spinner} [{elapsed_precise}] {msg} {bar:40} {percent}% (ETA {eta})"
        } else {
            "{spinner} [{elapsed_precise}] {msg}"
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
            self.0.set_style(style);
        }
        self.0.set_length(total);
        self.0.set_position(0);
        self.0.set_message(what.to_string());
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
}

/// The export tolerance, as `convert` and `info` take it.
#[derive(Args, Debug)]
pub struct TessellationArgs {
    /// Largest distance between mesh and surface: a length in scene units
    /// (`0.01`) or a percentage of each object's size (`0.5%`).
    #[arg(long, value_name = "T", default_value = "0.2%", value_parser = parse_chord)]
    pub tolerance: Chord,

    /// Largest angle in degrees between neighbouring facets of a curved
    /// surface.
    #[arg(long, value_name = "DEG", default_value_t = 15.0)]
    pub angle: f64,

    /// Most triangles one object may become; an object that would need
    /// more is left out with an error.
    #[arg(long, value_name = "N", default_value_t = rayshade::limits::MAX_TRIANGLES as u64,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub max_triangles: u64,
}

impl TessellationArgs {
    /// The tolerance these options give, or why it is not one.
    pub fn tolerance(&self) -> Result<Tolerance, String> {
        let tolerance = Tolerance {
            chord: self.tolerance,
            angle_degrees: self.angle,
            max_triangles: self.max_triangles.min(usize::MAX as u64) as usize,
        };
        tolerance.validate().map(|()| tolerance)
    }
}

pub(super) fn parse_chord(s: &str) -> Result<Chord, String> {
    Tolerance::parse_chord(s)
        .ok_or_else(|| format!("`{s}` is not a positive length or percentage (e.g. 0.01 or 0.5%)"))
}

/// Runs `rayshade convert`; returns the exit status.
pub fn run(args: &ConvertArgs, matches: &ArgMatches) -> u8 {
    let input = args.input_args.to_options(matches);
    let min_severity = super::shown_severity(args.quiet);
    let human = super::stderr_human(args.color.for_stderr(), min_severity);
    let mut out = RunOutput::new("convert", args.format, human);
    let mut usage = Diagnostics::new();
    let usage_error = input.has_errors();
    for d in input.diagnostics {
        usage.push(d);
    }
    if args.embed && Format::from_path(&args.output) != Some(Format::Gltf) {
        usage.push(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                "--embed only applies to .gltf output; ignored",
            )
            .with_severity(Severity::Warning),
        );
    }
    for d in print_usage(args, matches) {
        usage.push(d);
    }
    let tolerance = args.tessellation.tolerance().unwrap_or_else(|m| {
        usage.push(Diagnostic::new(codes::UNSUPPORTED_CONVERSION, m));
        Tolerance::default()
    });
    out.diagnostics(&SourceMap::new(), &usage, None);
    if usage_error || usage.has_errors() {
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    let bar = Bar::for_stderr(args.quiet);
    let options = ConvertOptions {
        tolerance,
        up: match args.up {
            UpAxis::Y => Up::Y,
            UpAxis::Z => Up::Z,
        },
        embed: args.embed,
        bake_textures: (!args.no_bake).then_some(args.bake_textures),
        lights_for: match args.lights_for {
            LightsForArg::Viewers => LightsFor::Viewers,
            LightsForArg::Blender => LightsFor::Blender,
        },
        time: args.time,
        // A mesh file's own convention unless the user said which axis is
        // up (glTF +Y; OBJ and NFF as written).
        input_up: (matches.value_source("up") == Some(clap::parser::ValueSource::CommandLine))
            .then_some(match args.up {
                UpAxis::Y => Up::Y,
                UpAxis::Z => Up::Z,
            }),
        expand: args.expand,
        texture_format: match args.texture_format {
            TextureFileFormat::Mtv => TextureFormat::Mtv,
            TextureFileFormat::Png => TextureFormat::Png,
        },
        force: args.force,
        stl_ascii: args.ascii,
        unit: args.unit.unit(),
        from: args
            .from
            .map(InputFormat::format)
            .or(is_stdin(&args.input).then_some(Format::Ray)),
        progress: match &bar {
            Some(b) => Progress::new(b.clone()),
            None => Progress::default(),
        },
    };
    let mut load = LoadOptions {
        preprocess: input.preprocess,
        max_errors: args.errors.cap(),
        ..LoadOptions::default()
    };
    load.lower.item_parts = false;
    if let Err(d) = read_stdin([args.input.as_path()], &mut load) {
        let mut failure = Diagnostics::new();
        failure.push(*d);
        out.diagnostics(&SourceMap::new(), &failure, None);
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    let in_path = scene_path(&args.input);
    super::interrupt::doing(format!(
        "converting {} to {}",
        in_path.display(),
        args.output.display()
    ));
    let mut outcome = convert(&in_path, &args.output, &options, &load);
    if let Some(b) = &bar {
        b.0.finish_and_clear();
    }
    outcome.diagnostics.sort();
    let empty = SourceMap::new();
    let map = outcome.source.as_ref().map(|u| &u.map).unwrap_or(&empty);
    let file = args.input.display().to_string();
    out.diagnostics(map, &outcome.diagnostics, Some(&file));
    let code = exit_code(&outcome.stats, &outcome.diagnostics);
    match &outcome.stats {
        Some(s) => {
            if !args.quiet && Format::from_path(&args.output) == Some(Format::Ray) {
                // With the images an imported mesh embeds, written beside.
                let files: Vec<String> = s.files.iter().map(|f| f.display().to_string()).collect();
                out.note(&format!(
                    "wrote {}: {}, {} bytes; {}\n",
                    files.join(", "),
                    counted(s.nodes, "node"),
                    s.bytes,
                    counted(outcome.diagnostics.warning_count(), "warning")
                ));
            } else if !args.quiet {
                let files: Vec<String> = s.files.iter().map(|f| f.display().to_string()).collect();
                out.note(&format!(
                    "wrote {}: {} ({} stored), {}, {}, {}, {} bytes; {}\n",
                    files.join(", "),
                    counted(s.triangles, "triangle"),
                    s.stored_triangles,
                    counted(s.nodes, "node"),
                    counted(s.meshes, "mesh"),
                    counted(s.materials, "material"),
                    s.bytes,
                    counted(outcome.diagnostics.warning_count(), "warning")
                ));
            }
        }
        None => {
            if !args.quiet {
                out.note(&format!(
                    "nothing written: {}\n",
                    counted(outcome.diagnostics.error_count(), "error")
                ));
            }
        }
    }
    out.finish(code, outcome.stats.as_ref().map(JsonSummary::of))
}

/// The usage errors of the 3D-printing options: `--ascii` applies to
/// .stl only, `--unit` to .3mf only; `--up` to neither (a warning: STL
/// and 3MF keep the scene's +Z up).
fn print_usage(args: &ConvertArgs, matches: &ArgMatches) -> Vec<Diagnostic> {
    let to = Format::from_path(&args.output);
    let given = |id: &str| matches.value_source(id) == Some(clap::parser::ValueSource::CommandLine);
    let mut found = Vec::new();
    let out = args.output.display();
    if args.ascii && to != Some(Format::Stl) {
        found.push(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                format!("--ascii only applies to .stl output, not to `{out}`"),
            )
            .with_help("leave out --ascii, or write a .stl file"),
        );
    }
    if given("unit") && to != Some(Format::ThreeMf) {
        found.push(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                format!("--unit only applies to .3mf output, not to `{out}` (STL has no units; the other formats keep scene units)"),
            )
            .with_help("leave out --unit, or write a .3mf file"),
        );
    }
    if given("up") && to.is_some_and(Format::is_print) {
        found.push(
            Diagnostic::new(
                codes::UNSUPPORTED_CONVERSION,
                "--up does not apply to .stl and .3mf output: they keep the scene's +Z up, as slicers expect; ignored",
            )
            .with_severity(Severity::Warning),
        );
    }
    found
}

/// 0 written; 2 nothing written for a usage or I/O problem; 1 nothing
/// written because the scene has errors.
fn exit_code(stats: &Option<ConvertStats>, diags: &Diagnostics) -> u8 {
    if stats.is_some() {
        return EXIT_OK;
    }
    let usage_or_io = diags.iter().any(|d| {
        d.severity == Severity::Error
            && (d.code == codes::UNSUPPORTED_CONVERSION || d.code == codes::IO_ERROR)
    });
    if usage_or_io {
        EXIT_FAILURE
    } else {
        EXIT_ERRORS
    }
}
