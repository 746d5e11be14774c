//! `rayshade verify SCENE`: the scene rendered analytically and from its
//! tessellation with the same camera; a difference heat map and the PSNR
//! (see docs/render.md, "Verification").

use std::path::{Path, PathBuf};

use clap::{ArgMatches, Args};
use rayshade::converters::{mesh_scene, ConvertOptions};
use rayshade::diagnostic::codes;
use rayshade::lower::ImageFiles;
use rayshade::render::output::{encode, Format};
use rayshade::render::verify::verify;
use rayshade::render::{NoProgress, RenderOptions};
use rayshade::safe_write::{self, OutputFile, Protection, SceneFiles};

use super::input::{is_stdin, scene_path, ErrorCapArgs, InputArgs};
use super::report::{RunOutput, SummaryFormat};
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

/// Render a scene analytically and from its tessellated export, and
/// compare: a difference heat map (PNG) and the PSNR.
///
/// The tessellation is the one `rayshade convert` writes (same tolerance
/// options, CSG evaluated). Both renders use the scene's camera, lights,
/// surfaces and options; textures are left out of both (so a missing
/// image file is only a warning), and infinite planes stay infinite
/// unless --cut-planes.
///
/// Exit status: 0 the PSNR is at least --min-psnr, 1 it is below (or the
/// scene has errors), 2 bad usage or a file that cannot be read or written.
#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// The scene file (.ray); `-` reads it from standard input (then name
    /// the heat map with -O).
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,

    /// The heat map to write (PNG; the format follows the extension as for
    /// `render -O`, never onto a .ray file or an input). Default: SCENE
    /// with the extension `.verify.png`, in the current folder.
    #[arg(short = 'O', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// Also write the analytic render to FILE.
    #[arg(long, value_name = "FILE")]
    pub analytic: Option<PathBuf>,

    /// Also write the render of the tessellation to FILE.
    #[arg(long, value_name = "FILE")]
    pub tessellated: Option<PathBuf>,

    /// Resolution of both renders (default: the scene's `screen`).
    #[arg(short = 'R', long, num_args = 2, value_names = ["X", "Y"],
          value_parser = super::render::parse_size)]
    pub resolution: Option<Vec<i32>>,

    /// Samples per pixel side, 1 to 8 (default: the scene's `sample`).
    #[arg(short = 'S', long, value_name = "N", value_parser = clap::value_parser!(i32).range(1..=8))]
    pub samples: Option<i32>,

    /// Fail (exit status 1) when the PSNR is below DB.
    #[arg(long, value_name = "DB", default_value_t = 30.0)]
    pub min_psnr: f64,

    #[command(flatten)]
    pub tessellation: super::convert::TessellationArgs,

    /// Render infinite planes as the squares export cuts them to (by
    /// default they stay infinite in both renders).
    #[arg(long)]
    pub cut_planes: bool,

    /// Number of threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,

    /// Show only errors and warnings, and no summary.
    #[arg(short, long)]
    pub quiet: bool,

    /// When to colour diagnostics.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    /// How to write diagnostics and the result: `human` (the PSNR line on
    /// standard output, the rest on standard error); `json` (one object,
    /// see docs/diagnostics.md) to standard output.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Human)]
    pub format: SummaryFormat,

    #[command(flatten)]
    pub errors: ErrorCapArgs,

    #[command(flatten)]
    pub input: InputArgs,
}

/// The result of `--format json`.
#[derive(serde::Serialize)]
struct JsonSummary {
    /// `null` when the two renders are identical (an infinite PSNR).
    psnr: Option<f64>,
    min_psnr: f64,
    pass: bool,
    pixels: usize,
    differing_pixels: usize,
    /// The largest channel difference, 0 to 255.
    max_difference: u8,
    triangles: usize,
    /// Infinite planes kept analytic in the tessellated render.
    analytic_planes: usize,
    /// Objects whose textures were left out of both renders.
    untextured_objects: usize,
    /// The heat map, then `--analytic` and `--tessellated` if given.
    files: Vec<String>,
}

/// Checks the images' paths and formats before the scene is read (the
/// scene itself is an input); reports the first problem. Standard output
/// cannot hold an image and the JSON report.
fn check_images(
    outputs: &[&PathBuf],
    scene: &Path,
    out: &mut RunOutput,
) -> Result<Vec<Format>, u8> {
    let early = Protection::new(SceneFiles::Never).with_inputs([scene]);
    let mut formats = Vec::with_capacity(outputs.len());
    for p in outputs {
        if out.is_json() && p.as_os_str() == "-" {
            super::render::refuse_stdout_image(out);
            return Err(EXIT_FAILURE);
        }
        super::render::check_outputs([p.as_path()], &early, out)?;
        formats.push(super::render::image_format(p, false, out)?);
    }
    Ok(formats)
}

/// Runs `rayshade verify`; returns the exit status.
pub fn run(args: &VerifyArgs, matches: &ArgMatches) -> u8 {
    let human = super::stderr_human(args.color.for_stderr(), super::shown_severity(args.quiet));
    let mut out = RunOutput::new("verify", args.format, human);
    if !args.min_psnr.is_finite() && args.min_psnr != f64::INFINITY {
        out.error(codes::INVALID_OPTION, "--min-psnr must be a number of dB");
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    let tolerance = match args.tessellation.tolerance() {
        Ok(t) => t,
        Err(e) => {
            out.error(codes::INVALID_OPTION, e);
            return out.finish::<JsonSummary>(EXIT_FAILURE, None);
        }
    };
    if args.output.is_none() && is_stdin(&args.scene) {
        out.error(
            codes::INVALID_OPTION,
            "the scene comes from standard input: name the heat map with -O FILE",
        );
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    if let Some(n) = args.threads {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global();
    }
    super::interrupt::doing(format!("verifying {}", scene_path(&args.scene).display()));
    let output = args.output.clone().unwrap_or_else(|| {
        Path::new(args.scene.file_name().unwrap_or_default()).with_extension("verify.png")
    });
    let outputs: Vec<&PathBuf> = [
        Some(&output),
        args.analytic.as_ref(),
        args.tessellated.as_ref(),
    ]
    .into_iter()
    .flatten()
    .collect();
    // Before reading the scene: formats and places.
    let formats = match check_images(&outputs, &args.scene, &mut out) {
        Ok(f) => f,
        Err(code) => return out.finish::<JsonSummary>(code, None),
    };
    let loaded = super::render::load_for_tracing(
        &args.input,
        &args.scene,
        matches,
        args.errors.max_errors,
        &mut out,
        ImageFiles::NotRead {
            outcome: "`verify` goes on: it leaves textures out of both renders",
        },
    );
    let mut loaded = match loaded {
        Ok(l) => l,
        Err(code) => return out.finish::<JsonSummary>(code, None),
    };
    let scene_name = args.scene.display().to_string();
    if loaded.diagnostics.has_errors() {
        out.diagnostics(&loaded.unit.map, &loaded.diagnostics, Some(&scene_name));
        return out.finish::<JsonSummary>(EXIT_ERRORS, None);
    }
    // The scene's includes are inputs too.
    let protection = super::render::image_protection(&loaded);
    if let Err(code) =
        super::render::check_outputs(outputs.iter().map(|p| p.as_path()), &protection, &mut out)
    {
        return out.finish::<JsonSummary>(code, None);
    }
    let convert = ConvertOptions {
        tolerance,
        ..ConvertOptions::default()
    };
    let mesh = mesh_scene(&loaded.scene, &convert, &mut loaded.diagnostics);
    loaded.diagnostics.sort();
    out.diagnostics(&loaded.unit.map, &loaded.diagnostics, Some(&scene_name));
    if loaded.diagnostics.has_errors() {
        return out.finish::<JsonSummary>(EXIT_ERRORS, None);
    }
    let opts = RenderOptions {
        resolution: args.resolution.as_ref().map(|v| (v[0], v[1])),
        samples: args.samples,
        ..RenderOptions::default()
    };
    let v = match verify(&loaded.scene, &mesh, &opts, args.cut_planes, &NoProgress) {
        Ok(v) => v,
        Err(e) => {
            out.error(codes::INVALID_OPTION, e.to_string());
            let code = if e.usage { EXIT_FAILURE } else { EXIT_ERRORS };
            return out.finish::<JsonSummary>(code, None);
        }
    };
    let mut images = vec![(v.heat_map(), 1.0)];
    if args.analytic.is_some() {
        images.push((v.analytic.clone(), v.gamma));
    }
    if args.tessellated.is_some() {
        images.push((v.tessellated.clone(), v.gamma));
    }
    let mut files = Vec::with_capacity(images.len());
    for ((path, format), (frame, gamma)) in outputs.iter().zip(&formats).zip(&images) {
        match encode(frame, *format, *gamma) {
            Ok(bytes) => files.push(OutputFile {
                path: path.to_path_buf(),
                bytes,
            }),
            Err(e) => {
                out.error(codes::IO_ERROR, format!("cannot encode the image: {e}"));
                return out.finish::<JsonSummary>(EXIT_FAILURE, None);
            }
        }
    }
    if let Err(e) = safe_write::write_group(&files, &protection) {
        out.diagnostic(e.to_diagnostic());
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    let pixels = v.analytic.width * v.analytic.height;
    let pass = v.psnr >= args.min_psnr;
    let code = if pass { EXIT_OK } else { EXIT_ERRORS };
    if out.is_json() {
        let summary = JsonSummary {
            psnr: v.psnr.is_finite().then_some(v.psnr),
            min_psnr: args.min_psnr,
            pass,
            pixels,
            differing_pixels: v.differing,
            max_difference: v.max_error,
            triangles: v.triangles,
            analytic_planes: v.planes,
            untextured_objects: v.textured_nodes,
            files: outputs.iter().map(|p| p.display().to_string()).collect(),
        };
        return out.finish(code, Some(summary));
    }
    let db = if v.psnr.is_infinite() {
        "∞".to_string()
    } else {
        format!("{:.2}", v.psnr)
    };
    println!(
        "PSNR {db} dB ({} of {pixels} pixels differ, largest difference {}/255; {} triangles){}",
        v.differing,
        v.max_error,
        v.triangles,
        if pass { "" } else { " — below --min-psnr" }
    );
    if !args.quiet {
        if v.planes > 0 {
            out.note(&format!(
                "note: {} infinite plane(s) kept analytic in the tessellated render (--cut-planes: as exported)\n",
                v.planes
            ));
        }
        if v.textured_nodes > 0 {
            out.note(&format!(
                "note: textures of {} object(s) were left out of both renders\n",
                v.textured_nodes
            ));
        }
        out.note(&format!("heat map written to `{}`\n", output.display()));
    }
    code
}
