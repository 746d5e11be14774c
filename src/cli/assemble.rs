//! `rayshade assemble`: the tiles of `render --tile I/N` stitched into the
//! whole image ([`rayshade::render::tile`], docs/distributed.md).

use std::path::PathBuf;

use clap::Args;
use rayshade::diagnostic::{codes, Diagnostic};
use rayshade::render::output::{encode_samples, Format, Samples};
use rayshade::render::tile::{self, TileFile};
use rayshade::safe_write::{self, Protection, SceneFiles};

use super::render::{check_outputs, image_format};
use super::report::{RunOutput, SummaryFormat};
use super::{ColorChoice, EXIT_FAILURE, EXIT_OK};

/// Stitch the tiles of `render --tile I/N` into the whole image.
///
/// Each tile is the PNG that `rayshade render … --tile I/N -O FILE.png`
/// wrote, in any order. The tiles must describe one image (the same scene
/// text, options, size, number of bands, frame and random stream: each
/// tile's PNG says which) and hold each band once; then the image is the
/// one a single `rayshade render` with the same options gives, pixel for
/// pixel. The format follows the output's extension: .png (8 or 16 bits,
/// as the tiles), .ppm or .mtv (8-bit tiles). The output never replaces a
/// tile or a .ray file; it is written to a temporary name and renamed.
/// Exit status: 0 written, 2 a tile missing, repeated, of another image or
/// unreadable (RS093–RS097, RS090), or an output that cannot be written.
#[derive(Args, Debug, Clone)]
pub struct AssembleArgs {
    /// The tiles (PNG files written by `render --tile`), in any order.
    #[arg(value_name = "TILE", required = true)]
    pub tiles: Vec<PathBuf>,

    /// The image to write (.png, .ppm or .mtv).
    #[arg(short = 'O', long = "output", value_name = "FILE", required = true)]
    pub output: PathBuf,

    /// Quiet: no summary line.
    #[arg(short = 'q', long)]
    pub quiet: bool,

    /// When to colour diagnostics.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    /// How to write diagnostics and the summary: `human` to standard
    /// error; `json` (one object, see docs/diagnostics.md) to standard
    /// output.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Human)]
    pub format: SummaryFormat,
}

/// The summary of `--format json`.
#[derive(serde::Serialize)]
struct JsonSummary {
    file: String,
    width: usize,
    height: usize,
    bands: usize,
    frame: i32,
    /// `exact` (the reference's random stream) or `fast`.
    stream: String,
    scene: String,
}

/// `rayshade assemble`.
pub fn run(args: &AssembleArgs) -> u8 {
    let human = super::stderr_human(args.color.for_stderr(), super::shown_severity(args.quiet));
    let mut out = RunOutput::new("assemble", args.format, human);
    let protection =
        Protection::new(SceneFiles::Never).with_inputs(args.tiles.iter().map(|p| p.as_path()));
    if args.output.as_os_str() == "-" {
        out.diagnostic(
            Diagnostic::new(
                codes::INVALID_OPTION,
                "assemble writes a file, not standard output",
            )
            .with_help("name the image with -O, e.g. `-O image.png`"),
        );
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    let format = match image_format(&args.output, false, &mut out) {
        Ok(f) => f,
        Err(code) => return out.finish::<JsonSummary>(code, None),
    };
    if let Err(code) = check_outputs([args.output.as_path()], &protection, &mut out) {
        return out.finish::<JsonSummary>(code, None);
    }
    let mut tiles: Vec<TileFile> = Vec::with_capacity(args.tiles.len());
    let mut failed = false;
    for path in &args.tiles {
        let name = path.display().to_string();
        match std::fs::read(path) {
            Ok(bytes) => match tile::read_tile(&name, &bytes) {
                Ok(t) => tiles.push(t),
                Err(d) => {
                    out.diagnostic(*d);
                    failed = true;
                }
            },
            Err(e) => {
                out.diagnostic(
                    Diagnostic::new(codes::IO_ERROR, format!("cannot read `{name}`: {e}"))
                        .with_help("check the tile's path; a failed render leaves no tile"),
                );
                failed = true;
            }
        }
    }
    if failed {
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    let image = match tile::assemble(&tiles) {
        Ok(i) => i,
        Err(problems) => {
            for d in problems {
                out.diagnostic(d);
            }
            return out.finish::<JsonSummary>(EXIT_FAILURE, None);
        }
    };
    // PNG keeps the tiles' depth; the 8-bit formats need 8-bit tiles.
    let format = match (format, &image.samples) {
        (Format::Png, Samples::Sixteen(_)) => Format::Png16,
        (f, _) => f,
    };
    let bytes = match encode_samples(image.width, image.height, &image.samples, format, &[]) {
        Ok(b) => b,
        Err(e) => {
            out.diagnostic(
                Diagnostic::new(
                    codes::INVALID_OPTION,
                    format!("cannot write `{}`: {e}", args.output.display()),
                )
                .with_help("16-bit tiles (--png16) assemble into a .png"),
            );
            return out.finish::<JsonSummary>(EXIT_FAILURE, None);
        }
    };
    if let Err(e) = safe_write::write(&args.output, &bytes, &protection) {
        out.diagnostic(e.to_diagnostic());
        return out.finish::<JsonSummary>(EXIT_FAILURE, None);
    }
    let info = &image.info;
    if !args.quiet {
        let fast = if info.stream == "fast" {
            "; --fast's random stream: the image `render --fast` gives"
        } else {
            ""
        };
        out.note(&format!(
            "wrote {} ({}×{} {}, {} bands of {}, frame {}{fast})\n",
            args.output.display(),
            image.width,
            image.height,
            format.name(),
            info.bands,
            info.scene_name,
            info.frame
        ));
    }
    let summary = JsonSummary {
        file: args.output.display().to_string(),
        width: image.width,
        height: image.height,
        bands: info.bands,
        frame: info.frame,
        stream: info.stream.clone(),
        scene: info.scene_name.clone(),
    };
    out.finish(EXIT_OK, Some(summary))
}
