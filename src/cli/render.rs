//! `rayshade render`: the reference tracer on the command line, with
//! rayshade's own options (LANGUAGE.md §18) and long forms, and the
//! drop-in mode (`rayshade [options] [scene.ray]`, no subcommand) that
//! behaves as the original program: the scene from standard input when
//! none is named, the image on standard output in mtv format unless `-O`
//! names a file, statistics on standard error.
//!
//! Every message goes through [`RunOutput`], so that `--format json` holds
//! every diagnostic, the refusals of [`rayshade::safe_write`] too.
//!
//! Values given here are "protected": they win over the scene file's
//! (`-R` over `screen`, `-S` over `sample`, …). Toggles (`-j`, `-o`, `-s`,
//! `-g`) flip the setting each time they are given, as in rayshade.

use std::io::{self, IsTerminal};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use clap::{ArgAction, ArgMatches, Args};
use rayshade::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use rayshade::load::{LoadOptions, Loaded};
use rayshade::lower::ImageFiles;
use rayshade::render::camera::Eye;
use rayshade::render::output::{encode_with_text, numbered, Format};
use rayshade::render::tile::{self, Band, TileInfo};
use rayshade::render::{frame_count, render, Mode, Progress, RenderOptions};
use rayshade::safe_write::{self, OutputFile, Protection, SceneFiles};
use rayshade::syntax::preprocess::ReadError;

use super::input::{is_stdin, read_stdin, scene_path, ErrorCapArgs, InputArgs};
use super::report::{RunOutput, SummaryFormat};
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

/// Render a scene as the original rayshade 4.0.6 does, pixel for pixel.
///
/// The image format follows the output file's extension: `.png` (8 bits
/// per channel, `--png16` for 16), `.ppm`, or `.mtv` (the original's
/// format, also for a name without extension); any other extension is
/// refused before rendering. Several frames (`-N`, `frames`) go to
/// numbered files (`out.0000.png` …). The image never replaces a .ray file
/// or an input of the run; a file is written to a temporary name and
/// renamed (keeping its permissions; a symbolic link stays a link), a pipe
/// or device is written as it is. Exit status: 0 rendered, 1 errors in
/// the scene, 2 bad usage (an option out of range, a window outside the
/// screen) or a file that cannot be read or written.
#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// The scene file: .ray, or a mesh (.obj, .gltf, .glb, .nff); `-`
    /// reads a .ray scene from standard input (then name the image with
    /// -O).
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,

    /// Output file (`-` = standard output, mtv format). The format follows
    /// the extension: .png, .ppm, .mtv (none: mtv); others are refused. Never
    /// a .ray file or a file the scene is read from; an existing file is
    /// replaced keeping its permissions, a link's target is written.
    /// Default: the scene's `outfile`, else SCENE with the extension `.png`
    /// in the current folder.
    #[arg(short = 'O', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// Resolution, at least 1 by 1 (protected over `screen`).
    #[arg(short = 'R', long, num_args = 2, value_names = ["X", "Y"], value_parser = parse_size)]
    pub resolution: Option<Vec<i32>>,

    /// Samples per pixel side, 1 to 8 (protected over `sample`).
    #[arg(short = 'S', long, value_name = "N", value_parser = clap::value_parser!(i32).range(1..=8))]
    pub samples: Option<i32>,

    /// Toggle jitter (protected over `sample … jitter|nojitter`).
    #[arg(short = 'j', long = "toggle-jitter", action = ArgAction::Count)]
    pub jitter: u8,

    /// Maximum ray depth (protected over `maxdepth`).
    #[arg(short = 'D', long = "depth", value_name = "N")]
    pub depth: Option<i32>,

    /// Cutoff: minimum contribution for secondary rays (protected).
    #[arg(short = 'C', long, num_args = 3, value_names = ["R", "G", "B"], allow_negative_numbers = true)]
    pub cutoff: Option<Vec<f64>>,

    /// Adaptive supersampling contrast thresholds (protected).
    #[arg(short = 'T', long, num_args = 3, value_names = ["R", "G", "B"], allow_negative_numbers = true)]
    pub contrast: Option<Vec<f64>>,

    /// Window: columns x0…x1, rows y0…y1 counted from the top, within the
    /// screen (protected).
    #[arg(short = 'W', long, num_args = 4, value_names = ["X0", "X1", "Y0", "Y1"], allow_negative_numbers = true)]
    pub window: Option<Vec<i32>>,

    /// Crop of the window: left right bottom top in 0…1 (protected).
    #[arg(short = 'X', long, num_args = 4, value_names = ["L", "R", "B", "T"], allow_negative_numbers = true)]
    pub crop: Option<Vec<f64>>,

    /// Progress report frequency in rows (protected over `report`).
    #[arg(short = 'F', long = "report-freq", value_name = "N")]
    pub freq: Option<i32>,

    /// Gamma, a positive number: each channel is raised to 1/G before
    /// quantisation.
    #[arg(short = 'G', long, value_name = "G", allow_negative_numbers = true, value_parser = parse_gamma)]
    pub gamma: Option<f64>,

    /// Number of frames (protected over `frames`).
    #[arg(short = 'N', long, value_name = "N")]
    pub frames: Option<i32>,

    /// First frame number.
    #[arg(
        short = 'A',
        long = "first-frame",
        value_name = "N",
        default_value_t = 0
    )]
    pub first_frame: i32,

    /// Render the left eye of a stereo pair.
    #[arg(short = 'l', long, conflicts_with = "right")]
    pub left: bool,

    /// Render the right eye of a stereo pair.
    #[arg(short = 'r', long)]
    pub right: bool,

    /// Eye separation for stereo (protected over `eyesep`).
    #[arg(
        short = 'E',
        long = "eyesep",
        value_name = "SEP",
        allow_negative_numbers = true
    )]
    pub eyesep: Option<f64>,

    /// No shadows.
    #[arg(short = 'n', long = "no-shadows")]
    pub no_shadows: bool,

    /// Toggle shadows through transparent objects (combines with
    /// `shadowtransp`).
    #[arg(short = 'o', long = "toggle-shadowtransp", action = ArgAction::Count)]
    pub shadowtransp: u8,

    /// Toggle the shadow cache.
    #[arg(short = 's', long = "toggle-cache", action = ArgAction::Count)]
    pub cache: u8,

    /// Toggle the Gaussian filter (a `filter` in the file overrides it).
    #[arg(short = 'g', long = "toggle-gauss", action = ArgAction::Count)]
    pub gauss: u8,

    /// Flip triangle and polygon normals.
    #[arg(short = 'f', long)]
    pub flip: bool,

    /// Preview: no shadows, depth 0, one jittered sample.
    #[arg(short = 'p', long)]
    pub preview: bool,

    /// Quiet: no progress bar, no advisories.
    #[arg(short = 'q', long)]
    pub quiet: bool,

    /// Verbose: print the statistics (as --stats) and settings.
    #[arg(short = 'v', long)]
    pub verbose: bool,

    /// Write the verbose report to FILE (the original's -V).
    #[arg(short = 'V', long = "report-file", value_name = "FILE")]
    pub report_file: Option<PathBuf>,

    /// Print rayshade-style statistics on standard error.
    #[arg(long)]
    pub stats: bool,

    /// Always use the reference's sequential procedure (exact; one core
    /// where the default would already be exact and parallel).
    #[arg(long, conflicts_with = "fast")]
    pub exact: bool,

    /// Render in parallel even where the exact random stream needs the
    /// sequential procedure (same sampling, other noise; docs/render.md).
    #[arg(long)]
    pub fast: bool,

    /// 16-bit PNG output.
    #[arg(long)]
    pub png16: bool,

    /// Render band I of N of the image's rows (1 at the top), each pixel
    /// as the whole render has it, into a PNG that describes the tile;
    /// `rayshade assemble` stitches the N tiles into the image
    /// (docs/distributed.md). With `sample` 2 to 8, or something that
    /// draws random numbers while tracing, add --fast or --exact (RS093).
    #[arg(long, value_name = "I/N", value_parser = Band::parse)]
    pub tile: Option<Band>,

    /// For the benches (tests/benches/render.rs): print the seconds of
    /// each phase (load, build, trace, encode, write) on standard error.
    #[arg(long, hide = true)]
    pub phase_times: bool,

    /// Number of threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,

    /// Options of the original's Utah-RLE output, accepted and ignored:
    /// `-a` alpha, `-e` exponential, `-m` sample map, `-c` continue.
    #[arg(short = 'a', hide = true, action = ArgAction::Count)]
    pub rle_alpha: u8,
    #[arg(short = 'e', hide = true)]
    pub rle_exp: bool,
    #[arg(short = 'm', hide = true)]
    pub rle_map: bool,
    #[arg(short = 'c', hide = true)]
    pub rle_continue: bool,

    /// When to colour diagnostics.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    /// How to write diagnostics and the summary: `human` to standard
    /// error; `json` (one object, see docs/diagnostics.md) to standard
    /// output, which then cannot hold the image (name a file with -O).
    #[arg(long, value_enum, default_value_t = SummaryFormat::Human)]
    pub format: SummaryFormat,

    #[command(flatten)]
    pub errors: ErrorCapArgs,

    /// Render again, and rewrite the image, on every change of the scene
    /// or of a file it includes, until Ctrl-C (one status line per run on
    /// standard error). Needs an image file, not standard output.
    #[arg(long)]
    pub watch: bool,

    #[command(flatten)]
    pub input: InputArgs,
}

/// The summary of `--format json`: the files written, how they were named,
/// and the run's figures.
#[derive(serde::Serialize)]
struct JsonSummary {
    files: Vec<String>,
    /// Who named the image's file: `option` (-O), `outfile` (the
    /// scene's), `scene` (no -O: named after the scene, in the current
    /// folder).
    named_by: &'static str,
    /// The image format (`PNG`, `PPM`, `mtv`).
    image_format: &'static str,
    frames: usize,
    width: usize,
    height: usize,
    seconds: f64,
    /// Whether the reference's random stream was reproduced (not `--fast`).
    exact: bool,
    /// With `--tile I/N`: `I/N`, and the rows of the image it holds
    /// (`first..end`).
    #[serde(skip_serializing_if = "Option::is_none")]
    tile: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rows: Option<[usize; 2]>,
    eye_rays: u64,
    shadow_rays: u64,
    reflected_rays: u64,
    refracted_rays: u64,
    supersampled_pixels: u64,
}

impl JsonSummary {
    fn of(
        r: &rayshade::render::Rendered,
        files: &[(PathBuf, usize)],
        named: Named,
        format: Format,
        band: Option<Band>,
    ) -> JsonSummary {
        let first = r.frames.first();
        JsonSummary {
            files: files.iter().map(|(p, _)| p.display().to_string()).collect(),
            named_by: named.json_name(),
            image_format: format.name(),
            frames: r.frames.len(),
            width: first.map_or(0, |f| f.width),
            height: first.map_or(0, |f| f.height),
            seconds: r.seconds,
            exact: r.exact,
            tile: band.map(|b| b.to_string()),
            rows: band.map(|_| [r.rows.start, r.rows.end]),
            eye_rays: r.stats.eye_rays,
            shadow_rays: r.stats.shadow_rays,
            reflected_rays: r.stats.reflected_rays,
            refracted_rays: r.stats.refracted_rays,
            supersampled_pixels: r.stats.supersampled,
        }
    }
}

/// A progress bar with ETA on standard error.
struct Bar {
    bar: Option<indicatif::ProgressBar>,
    done: AtomicU64,
}

impl Progress for Bar {
    fn start(&self, rows: u64) {
        if let Some(b) = &self.bar {
            b.set_length(rows);
        }
    }
    fn rows(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
        if let Some(b) = &self.bar {
            b.inc(n);
        }
    }
}

/// `-R`: a number of pixels, at least 1.
pub(super) fn parse_size(s: &str) -> Result<i32, String> {
    match s.parse::<i32>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(_) => Err("a resolution is at least 1 pixel".into()),
        Err(_) => Err(format!("`{s}` is not a whole number of pixels")),
    }
}

/// `-G`: a positive, finite number.
fn parse_gamma(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(g) if g > 0.0 && g.is_finite() => Ok(g),
        Ok(_) => Err(format!(
            "the gamma must be a positive number (1 leaves the colours as computed), not `{s}`"
        )),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

fn triple(v: &Option<Vec<f64>>) -> Option<[f64; 3]> {
    v.as_ref().map(|v| [v[0], v[1], v[2]])
}

/// The library options from the arguments.
fn render_options(a: &RenderArgs) -> RenderOptions {
    RenderOptions {
        resolution: a.resolution.as_ref().map(|v| (v[0], v[1])),
        samples: a.samples,
        jitter_toggles: a.jitter as u32,
        preview: a.preview,
        maxdepth: a.depth,
        cutoff: triple(&a.cutoff),
        contrast: triple(&a.contrast),
        window: a.window.as_ref().map(|v| [v[0], v[1], v[2], v[3]]),
        crop: a.crop.as_ref().map(|v| [v[0], v[1], v[2], v[3]]),
        gamma: a.gamma,
        no_shadows: a.no_shadows,
        shadowtransp_toggles: a.shadowtransp as u32,
        cache_toggles: a.cache as u32,
        gauss_toggles: a.gauss as u32,
        flip: a.flip,
        eye: if a.left {
            Eye::Left
        } else if a.right {
            Eye::Right
        } else {
            Eye::Center
        },
        eyesep: a.eyesep,
        frames: a.frames,
        first_frame: a.first_frame,
        tile: a.tile,
        mode: if a.exact {
            Mode::Exact
        } else if a.fast {
            Mode::Fast
        } else {
            Mode::Auto
        },
    }
}

/// `rayshade render`.
pub fn run(args: &RenderArgs, matches: &ArgMatches) -> u8 {
    if !args.watch {
        return run_mode(args, matches, false);
    }
    if args.output.as_deref().is_some_and(is_stdin) {
        super::report::eprint_safe(
            "error: render --watch rewrites an image file: name one with -O, not `-`\n",
        );
        return EXIT_FAILURE;
    }
    let preprocess = args.input.to_options(matches).preprocess;
    super::watch::watch(
        "render",
        std::slice::from_ref(&args.scene),
        &preprocess,
        || run_mode(args, matches, false),
    )
}

/// The drop-in mode: the command line is the original program's
/// (`rayshade [options] [scene.ray]`, see `super::route`) and is run as
/// such: no scene is standard input, `-V FILE` the verbose report file.
pub fn dropin(args: &[std::ffi::OsString]) -> u8 {
    // After `augment_args`, which sets the about texts of `render`.
    let cmd = <RenderArgs as Args>::augment_args(
        clap::Command::new("rayshade").disable_version_flag(true),
    )
    .about("The drop-in renderer: rayshade 4.0.6's own command line")
    .long_about(
        "The drop-in renderer: rayshade 4.0.6's own command line, for what was written for \
         the original program.\n\n\
         The scene comes from standard input when none is named. The image goes to standard \
         output in mtv format unless -O names a file, whose extension picks the format \
         (.png, .ppm, .mtv). Statistics go to standard error, or with -V FILE to FILE. Exit \
         status: 0 rendered, 1 errors in the scene, 2 bad usage or a file that cannot be read \
         or written.",
    )
    .after_help(
        "Examples:\n  rayshade -R 256 256 balls.ray > balls.mtv\n  \
         rayshade -q -S 3 -O balls.png balls.ray\n  \
         rayshade -V report.txt < balls.ray > balls.mtv\n\n\
         The subcommands (check, lint, render, convert, verify, fmt …): rayshade --help",
    )
    .mut_arg("watch", |a| a.hide(true))
    .mut_arg("scene", |a| {
        a.required(false)
            .default_value("-")
            .help("The scene file: .ray, or a mesh (.obj, .gltf, .glb, .nff); `-` or none: standard input")
    });
    let matches = match cmd.try_get_matches_from(args) {
        Ok(m) => m,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                EXIT_FAILURE
            } else {
                EXIT_OK
            };
        }
    };
    match <RenderArgs as clap::FromArgMatches>::from_arg_matches(&matches) {
        Ok(mut parsed) => {
            // The original's -N, whatever its value, renders one frame,
            // frame -A ("Rendering 0 frames" with -v; tests/farm.rs
            // compares): the drop-in does as it does. `render -N` renders
            // the N frames LANGUAGE.md §8 describes.
            if parsed.frames.is_some() {
                parsed.frames = Some(1);
            }
            run_mode(&parsed, &matches, true)
        }
        Err(e) => {
            let _ = e.print();
            EXIT_FAILURE
        }
    }
}

/// The command line's input options applied and the scene (or mesh) read
/// for tracing, data files required (image files as `image_files` says);
/// diagnostics sorted. `Err` is the exit status after the failure was
/// printed (bad options, unreadable file).
pub(super) fn load_for_tracing(
    input_args: &InputArgs,
    scene: &Path,
    matches: &ArgMatches,
    max_errors: u32,
    out: &mut RunOutput,
    image_files: ImageFiles,
) -> Result<Loaded, u8> {
    let input = input_args.to_options(matches);
    if input.has_errors() {
        let mut d = Diagnostics::new();
        for x in input.diagnostics {
            d.push(x);
        }
        out.diagnostics(&Default::default(), &d, None);
        return Err(EXIT_FAILURE);
    }
    let mut options = LoadOptions {
        preprocess: input.preprocess,
        max_errors: Some(max_errors as usize),
        ..LoadOptions::default()
    };
    options.lower.item_parts = false;
    options.lower.data_file_severity = Severity::Error;
    options.lower.image_files = image_files;
    if let Err(d) = read_stdin([scene], &mut options) {
        let mut failure = Diagnostics::new();
        failure.push(*d);
        out.diagnostics(&Default::default(), &failure, None);
        return Err(EXIT_FAILURE);
    }
    let mut loaded = match load_input(&scene_path(scene), &options) {
        Ok(l) => l,
        Err(e) => {
            out.error(
                codes::IO_ERROR,
                format!("cannot read `{}`: {}", e.path.display(), e.error),
            );
            return Err(EXIT_FAILURE);
        }
    };
    for d in input.diagnostics {
        loaded.diagnostics.push(d);
    }
    loaded.diagnostics.sort();
    Ok(loaded)
}

/// Reads the scene: a `.ray` file through the front end, a mesh (`.obj`,
/// `.gltf`, `.glb`, `.nff`) through its importer, which frames a camera
/// on the mesh when the file has none (and without lights the reference's
/// default light applies).
fn load_input(path: &Path, options: &LoadOptions) -> Result<Loaded, ReadError> {
    rayshade::converters::load_any(path, options)
}

/// Who named the image's file, for the summary.
#[derive(Clone, Copy)]
enum Named {
    ByOption,
    ByOutfile,
    AfterScene,
}

impl Named {
    /// Its name in the JSON summary.
    fn json_name(self) -> &'static str {
        match self {
            Named::ByOption => "option",
            Named::ByOutfile => "outfile",
            Named::AfterScene => "scene",
        }
    }

    /// Its words in the summary line.
    fn why(self) -> &'static str {
        match self {
            Named::ByOption => "",
            Named::ByOutfile => "; named by the scene's `outfile`",
            Named::AfterScene => "; no -O given: named after the scene, in the current folder",
        }
    }
}

/// Where the image goes.
enum Sink {
    Stdout,
    File(PathBuf, Named),
}

/// The files the frames go to, in order, with the frames they hold: one
/// file for one frame, and in the drop-in mode (which keeps the last
/// frame, as the original truncates its file at every frame); else one
/// numbered file per frame (`out.0003.png`).
fn frame_files(path: &Path, first: i32, count: i32, dropin: bool) -> Vec<(PathBuf, usize)> {
    if count == 1 || dropin {
        vec![(path.to_path_buf(), count.max(1) as usize - 1)]
    } else {
        (0..count)
            .map(|i| (numbered(path, first + i), i as usize))
            .collect()
    }
}

/// The image format of `path` by its extension; reports why not (a usage
/// error: the exit status).
pub(super) fn image_format(path: &Path, sixteen: bool, out: &mut RunOutput) -> Result<Format, u8> {
    Format::from_path(path, sixteen).ok_or_else(|| {
        out.diagnostic(
            Diagnostic::new(
                codes::INVALID_OPTION,
                format!(
                    "`{}` does not name an image format by its extension; nothing rendered",
                    path.display()
                ),
            )
            .with_help(format!(
                "use {} (e.g. `{}`)",
                Format::EXTENSIONS,
                path.with_extension("png").display()
            )),
        );
        EXIT_FAILURE
    })
}

/// Checks that every path can be written under `protection`, before the
/// work; reports the first problem (then the exit status is 2).
pub(super) fn check_outputs<'a>(
    paths: impl IntoIterator<Item = &'a Path>,
    protection: &Protection,
    out: &mut RunOutput,
) -> Result<(), u8> {
    for p in paths {
        if let Err(e) = safe_write::check(p, protection) {
            out.diagnostic(e.to_diagnostic());
            return Err(EXIT_FAILURE);
        }
    }
    Ok(())
}

/// What an image must not be written onto: a `.ray`, the run's inputs.
pub(super) fn image_protection(loaded: &Loaded) -> Protection {
    Protection::new(SceneFiles::Never)
        .with_inputs(loaded.unit.map.files.iter().map(|f| f.path.as_path()))
}

/// The `-O` file, the scene's `outfile`, SCENE.png (render) or standard
/// output (drop-in); `None` for a scene from standard input that nothing
/// names an image for (it has no name to give one).
fn sink(args: &RenderArgs, loaded: &Loaded, dropin: bool) -> Option<Sink> {
    let outfile = loaded.scene.options.outfile.value.as_ref();
    Some(match (&args.output, outfile) {
        (Some(p), _) if p.as_os_str() == "-" => Sink::Stdout,
        (Some(p), _) => Sink::File(p.clone(), Named::ByOption),
        (None, Some(f)) => Sink::File(PathBuf::from(&*f.written), Named::ByOutfile),
        (None, None) if dropin => Sink::Stdout,
        (None, None) if is_stdin(&args.scene) => return None,
        (None, None) => Sink::File(
            Path::new(args.scene.file_name().unwrap_or_default()).with_extension("png"),
            Named::AfterScene,
        ),
    })
}

/// The checks before the scene is read: the `-O` file (its place and its
/// format) and the report file; standard output cannot hold both the image
/// and the JSON report.
fn check_before_loading(args: &RenderArgs, out: &mut RunOutput) -> Result<(), u8> {
    let early = Protection::new(SceneFiles::Never).with_inputs([args.scene.as_path()]);
    if let Some(band) = args.tile {
        let png = args.output.as_deref().is_some_and(|p| {
            p.as_os_str() != "-" && matches!(Format::from_path(p, false), Some(Format::Png))
        });
        if !png {
            out.diagnostic(
                Diagnostic::new(
                    codes::INVALID_OPTION,
                    format!(
                        "--tile {band} writes a PNG file that describes the tile; nothing rendered"
                    ),
                )
                .with_help(format!("name it with -O, e.g. `-O tile{}.png`", band.index)),
            );
            return Err(EXIT_FAILURE);
        }
    }
    match args.output.as_deref() {
        Some(p) if p.as_os_str() != "-" => {
            check_outputs([p], &early, out)?;
            image_format(p, args.png16, out)?;
        }
        // `-O -`.
        Some(_) if out.is_json() => {
            refuse_stdout_image(out);
            return Err(EXIT_FAILURE);
        }
        _ => {}
    }
    let early = early.writing(safe_write::Output::Report);
    check_outputs(args.report_file.iter().map(|p| p.as_path()), &early, out)
}

/// `--format json` with the image on standard output.
pub(super) fn refuse_stdout_image(out: &mut RunOutput) {
    out.diagnostic(
        Diagnostic::new(
            codes::IO_ERROR,
            "--format json writes its report to standard output, where the image would go",
        )
        .with_help("name the image file with -O"),
    );
}

/// Seconds per phase of one run, for `--phase-times`.
struct PhaseTimes {
    last: Instant,
    line: String,
}

impl PhaseTimes {
    fn new() -> PhaseTimes {
        PhaseTimes {
            last: Instant::now(),
            line: String::from("phases:"),
        }
    }

    /// Ends the phase `name` now; `part` of it (seconds) is reported
    /// first, as the phase `part_name`.
    fn mark_parts(&mut self, part_name: &str, part: f64, name: &str) {
        let now = Instant::now();
        let s = now.duration_since(self.last).as_secs_f64();
        self.last = now;
        if !part_name.is_empty() {
            self.record(part_name, part);
        }
        self.record(name, s - part);
    }

    /// Ends the phase `name` now.
    fn mark(&mut self, name: &str) {
        self.mark_parts("", 0.0, name);
    }

    fn record(&mut self, name: &str, seconds: f64) {
        self.line.push_str(&format!(" {name} {seconds:.6}"));
    }
}

fn run_mode(args: &RenderArgs, matches: &ArgMatches, dropin: bool) -> u8 {
    let mut phases = PhaseTimes::new();
    let human = super::stderr_human(args.color.for_stderr(), super::shown_severity(args.quiet));
    let mut out = RunOutput::new("render", args.format, human);
    super::interrupt::doing(format!("rendering {}", scene_path(&args.scene).display()));
    if let Some(n) = args.threads {
        // Only fails if a pool exists already; the default one is then used.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global();
    }
    // Before reading the scene: an -O that cannot be written fails at once.
    if let Err(code) = check_before_loading(args, &mut out) {
        return out.finish::<JsonSummary>(code, None);
    }
    // The reference stops on an image it cannot open: so does render.
    let loaded = match load_for_tracing(
        &args.input,
        &args.scene,
        matches,
        args.errors.max_errors,
        &mut out,
        ImageFiles::Read,
    ) {
        Ok(l) => l,
        Err(code) => return out.finish::<JsonSummary>(code, None),
    };
    phases.mark("load");
    let scene_name = args.scene.display().to_string();
    if loaded.diagnostics.has_errors() {
        out.diagnostics(&loaded.unit.map, &loaded.diagnostics, Some(&scene_name));
        return out.finish::<JsonSummary>(EXIT_ERRORS, None);
    }
    if !args.quiet || out.is_json() {
        out.diagnostics(&loaded.unit.map, &loaded.diagnostics, Some(&scene_name));
    }
    let scene = &loaded.scene;
    let protection = image_protection(&loaded);
    let opts = render_options(args);
    let Some(sink) = sink(args, &loaded, dropin) else {
        out.error(
            codes::INVALID_OPTION,
            "the scene comes from standard input: name the image with -O FILE \
             (`-O -` writes mtv to standard output)",
        );
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    };
    // The files and their format, checked before the render.
    let (files, format) = match &sink {
        Sink::Stdout if out.is_json() => {
            refuse_stdout_image(&mut out);
            return out.finish::<JsonSummary>(EXIT_FAILURE, None);
        }
        Sink::Stdout => (Vec::new(), Format::Mtv),
        Sink::File(p, _) => {
            let format = match image_format(p, args.png16, &mut out) {
                Ok(f) => f,
                Err(code) => return out.finish::<JsonSummary>(code, None),
            };
            let files = frame_files(p, opts.first_frame, frame_count(scene, &opts), dropin);
            if let Err(code) =
                check_outputs(files.iter().map(|f| f.0.as_path()), &protection, &mut out)
            {
                return out.finish::<JsonSummary>(code, None);
            }
            (files, format)
        }
    };
    let show_bar = !args.quiet && io::stderr().is_terminal();
    let bar = Bar {
        bar: show_bar.then(|| {
            let b = indicatif::ProgressBar::new(0);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} rows (ETA {eta})",
            ) {
                b.set_style(style);
            }
            b
        }),
        done: AtomicU64::new(0),
    };
    let rendered = match render(scene, &opts, &bar) {
        Ok(r) => r,
        Err(e) => {
            if let Some(b) = &bar.bar {
                b.abandon();
            }
            let mut d = Diagnostic::new(e.code.unwrap_or(codes::INVALID_OPTION), e.message.clone());
            if let Some(help) = &e.help {
                d = d.with_help(help.clone());
            }
            out.diagnostic(d);
            let code = if e.usage { EXIT_FAILURE } else { EXIT_ERRORS };
            return out.finish::<JsonSummary>(code, None);
        }
    };
    if let Some(b) = &bar.bar {
        b.finish_and_clear();
    }
    phases.mark_parts("build", rendered.build_seconds, "trace");
    let outputs = match &sink {
        // Every frame, one after another.
        Sink::Stdout => vec![(PathBuf::from("-"), (0..rendered.frames.len()).collect())],
        Sink::File(..) => files.iter().map(|(p, i)| (p.clone(), vec![*i])).collect(),
    };
    let describe = args.tile.map(|band| TileDescriber {
        band,
        scene_name: args.scene.display().to_string(),
        scene: scene_digest(&loaded, &scene_path(&args.scene)),
        settings: pixel_settings(&opts),
        depth: if format == Format::Png16 { 16 } else { 8 },
    });
    if let Err(code) = write_frames(
        &rendered,
        &outputs,
        format,
        describe.as_ref(),
        &protection,
        &mut out,
        &mut phases,
    ) {
        return out.finish::<JsonSummary>(code, None);
    }
    if args.phase_times {
        eprintln!("{}", phases.line);
    }
    if let (Sink::File(_, named), false, false) = (&sink, dropin, args.quiet) {
        out.note(&summary(&files, &rendered, format, *named));
    }
    if args.stats || args.verbose || dropin || args.report_file.is_some() {
        let mut report = rendered.stats.report(rendered.seconds);
        if !rendered.exact {
            report.push_str("(--fast: the random stream is not the reference's)\n");
        }
        match &args.report_file {
            Some(f) => {
                let protection = protection.clone().writing(safe_write::Output::Report);
                if let Err(e) = safe_write::write(f, report.as_bytes(), &protection) {
                    out.diagnostic(e.to_diagnostic());
                    return out.finish::<JsonSummary>(EXIT_FAILURE, None);
                }
            }
            None => {
                if !(dropin && args.quiet) || args.stats {
                    out.note(&report);
                }
            }
        }
    }
    // The image is on standard output only without --format json.
    let json = match &sink {
        Sink::File(_, named) => Some(JsonSummary::of(
            &rendered, &files, *named, format, args.tile,
        )),
        Sink::Stdout => None,
    };
    out.finish(EXIT_OK, json)
}

/// Encodes the frames and writes them as one group: each output with the
/// frames (by index) it holds, one after another.
fn write_frames(
    rendered: &rayshade::render::Rendered,
    outputs: &[(PathBuf, Vec<usize>)],
    format: Format,
    describe: Option<&TileDescriber>,
    protection: &Protection,
    out: &mut RunOutput,
    phases: &mut PhaseTimes,
) -> Result<(), u8> {
    let mut files = Vec::with_capacity(outputs.len());
    for (path, frames) in outputs {
        let mut bytes = Vec::new();
        for &i in frames {
            let Some(frame) = rendered.frames.get(i) else {
                continue;
            };
            let text: Vec<(String, String)> = describe
                .map(|d| d.info(rendered, frame.number).text_chunk())
                .into_iter()
                .collect();
            match encode_with_text(frame, format, rendered.gamma, &text) {
                Ok(b) => bytes.extend(b),
                Err(e) => {
                    out.error(codes::IO_ERROR, format!("cannot encode the image: {e}"));
                    return Err(EXIT_FAILURE);
                }
            }
        }
        files.push(OutputFile {
            path: path.clone(),
            bytes,
        });
    }
    phases.mark("encode");
    safe_write::write_group(&files, protection).map_err(|e| {
        out.diagnostic(e.to_diagnostic());
        EXIT_FAILURE
    })?;
    phases.mark("write");
    Ok(())
}

/// What a tile's PNG says about it ([`tile::TileInfo`]), but the frame.
struct TileDescriber {
    band: Band,
    scene_name: String,
    scene: String,
    settings: String,
    depth: u8,
}

impl TileDescriber {
    fn info(&self, rendered: &rayshade::render::Rendered, frame: i32) -> TileInfo {
        TileInfo {
            layout: tile::LAYOUT,
            rayshade: env!("CARGO_PKG_VERSION").to_string(),
            scene_name: self.scene_name.clone(),
            scene: self.scene.clone(),
            settings: self.settings.clone(),
            width: rendered.window.0,
            height: rendered.window.1,
            band: self.band.index,
            bands: self.band.count,
            rows: [rendered.rows.start, rendered.rows.end],
            frame,
            stream: if rendered.exact { "exact" } else { "fast" }.to_string(),
            depth: self.depth,
        }
    }
}

/// The scene as rendered, for a tile's description: its text after
/// preprocessing (includes, macros and `-P`/`--define` applied), and a
/// mesh file's own bytes (its importer's text may not hold them all).
/// Data files (height fields, image textures) are not in it.
fn scene_digest(loaded: &Loaded, path: &Path) -> String {
    use rayshade::converters::Format as SceneFormat;
    let mesh = match SceneFormat::from_path(path) {
        Some(f) if f.is_mesh() => std::fs::read(path).unwrap_or_default(),
        _ => Vec::new(),
    };
    tile::digest([loaded.unit.text.as_bytes(), mesh.as_slice()])
}

/// The settings that decide a tile's pixels, one per line, as text: the
/// library options (every field, so that a new one counts too) without
/// what only picks the rows or the frames. The stream (`--exact`/`--fast`)
/// is the tile's `stream`: the two exact procedures give the same pixels.
fn pixel_settings(opts: &RenderOptions) -> String {
    let mut o = opts.clone();
    o.tile = None;
    o.frames = None;
    o.mode = Mode::Auto;
    // `RenderOptions { a: x, b: Some((1, 2)) }` → `a: x` and `b: Some((1, 2))`
    // on lines of their own: the fields split at the commas outside brackets.
    let debug = format!("{o:?}");
    let inner = debug
        .split_once("{ ")
        .and_then(|(_, rest)| rest.strip_suffix(" }"))
        .unwrap_or(&debug);
    let mut fields = vec![String::new()];
    let mut depth = 0i32;
    let mut chars = inner.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            ',' if depth == 0 && chars.peek() == Some(&' ') => {
                chars.next();
                fields.push(String::new());
                continue;
            }
            _ => {}
        }
        if let Some(last) = fields.last_mut() {
            last.push(c);
        }
    }
    fields.join("\n")
}

/// `wrote balls.png (256×256 PNG; …)`: where the image went.
fn summary(
    files: &[(PathBuf, usize)],
    rendered: &rayshade::render::Rendered,
    format: Format,
    named: Named,
) -> String {
    let (w, h) = rendered
        .frames
        .first()
        .map(|f| (f.width, f.height))
        .unwrap_or_default();
    let names = match files {
        [] => String::new(),
        [one] => one.0.display().to_string(),
        [first, .., last] => format!(
            "{} frames, {} to {}",
            files.len(),
            first.0.display(),
            last.0.display()
        ),
    };
    format!("wrote {names} ({w}×{h} {}{})\n", format.name(), named.why())
}
