//! `rayshade info SCENE`: what a scene holds, as a table or as JSON
//! (docs/info.md). The scene is read as `convert` reads it (a `.ray`
//! through the front end, a mesh through its importer); nothing is
//! rendered, tessellated or written.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

use clap::{ArgMatches, Args, ValueEnum};
use rayshade::converters::{count_triangles, read_input, ConvertOptions, Format};
use rayshade::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use rayshade::info::{scene_info, vec3, Count, SceneInfo};
use rayshade::load::LoadOptions;
use rayshade::proc::tessellate::{Chord, Tolerance};
use rayshade::span::SourceMap;

use super::convert::{InputFormat, TessellationArgs};
use super::input::{is_stdin, read_stdin, scene_path, InputArgs};
use super::{ColorChoice, EXIT_ERRORS, EXIT_FAILURE, EXIT_OK};

/// How `info` writes what it found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InfoFormat {
    /// Tables on standard output.
    Human,
    /// One JSON object on standard output (schema in docs/info.md).
    Json,
}

/// Show what a scene holds: primitives, aggregates, CSG, textures, named
/// objects and their instances, surfaces, lights, camera, image settings,
/// world bounds, the triangles an export would write and the renderer's
/// memory.
///
/// Reads a .ray scene, or a mesh (.obj, .gltf, .glb, .nff) as `convert`
/// reads it. Counts are given as defined (each node of the scene once) and
/// instanced (instances expanded). Triangles are counted at the export
/// tolerance (--tolerance, --angle, --max-triangles, as `convert` takes
/// them) without tessellating: each primitive's count comes from the
/// tessellator's own formula; only CSG results are computed. Nothing is
/// written. Exit status: 0 shown, 1 the scene has errors (they are shown
/// instead), 2 bad usage or a file that cannot be read.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// The scene: .ray, or a mesh (.obj, .gltf, .glb, .nff); `-` reads
    /// standard input (a .ray scene unless --from says otherwise).
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,

    /// How to write the report: tables, or one JSON object.
    #[arg(long, value_enum, default_value_t = InfoFormat::Human)]
    pub format: InfoFormat,

    #[command(flatten)]
    pub tessellation: TessellationArgs,

    /// The input's format, whatever its extension (default: by extension;
    /// `ray` for standard input).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub from: Option<InputFormat>,

    /// When to colour diagnostics.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,

    /// Show only the scene's errors, not its warnings.
    #[arg(short, long)]
    pub quiet: bool,

    #[command(flatten)]
    pub input: InputArgs,
}

/// Runs `rayshade info`; returns the exit status.
pub fn run(args: &InfoArgs, matches: &ArgMatches) -> u8 {
    let input = args.input.to_options(matches);
    let shown = if args.quiet {
        Severity::Error
    } else {
        Severity::Warning
    };
    let human = super::stderr_human(args.color.for_stderr(), shown);
    let usage_error = input.has_errors();
    let mut usage = Diagnostics::new();
    for d in input.diagnostics {
        usage.push(d);
    }
    let tolerance = args.tessellation.tolerance().unwrap_or_else(|m| {
        usage.push(Diagnostic::new(codes::UNSUPPORTED_CONVERSION, m));
        Tolerance::default()
    });
    let from = args
        .from
        .map(InputFormat::format)
        .or(is_stdin(&args.scene).then_some(Format::Ray))
        .or_else(|| Format::from_path(&args.scene));
    let from = match from {
        Some(f) if f.can_read() => Some(f),
        _ => {
            usage.push(rayshade::converters::unknown_input_format(&args.scene));
            None
        }
    };
    print_diagnostics(&SourceMap::new(), &usage, &human);
    let Some(from) = from.filter(|_| !usage_error && !usage.has_errors()) else {
        return EXIT_FAILURE;
    };
    let mut load = LoadOptions {
        preprocess: input.preprocess,
        ..LoadOptions::default()
    };
    load.lower.item_parts = false;
    if let Err(d) = read_stdin([args.scene.as_path()], &mut load) {
        let mut failure = Diagnostics::new();
        failure.push(*d);
        print_diagnostics(&SourceMap::new(), &failure, &human);
        return EXIT_FAILURE;
    }
    let path = scene_path(&args.scene);
    let options = ConvertOptions {
        tolerance,
        from: Some(from),
        ..ConvertOptions::default()
    };
    let (scene, mut diags) = read_input(&path, from, &options, &load);
    diags.sort();
    let empty = SourceMap::new();
    let map = scene.as_ref().map_or(&empty, |s| &s.source.map);
    print_diagnostics(map, &diags, &human);
    let Some(scene) = scene else {
        return EXIT_FAILURE;
    };
    if diags.has_errors() {
        return EXIT_ERRORS;
    }
    let tolerance_text = match args.tessellation.tolerance {
        Chord::Absolute(a) => format!("{a}"),
        Chord::Relative(r) => format!("{}%", r * 100.0),
    };
    let format_name = from.extension();
    let file = args.scene.display().to_string();
    // The triangles on one thread, the rest on another.
    let (triangles, mut info) = rayon::join(
        || count_triangles(&scene, &options),
        || {
            scene_info(
                &scene,
                &file,
                format_name,
                (&tolerance_text, args.tessellation.angle),
            )
        },
    );
    info.set_triangles(triangles);
    let text = match args.format {
        InfoFormat::Json => match serde_json::to_string_pretty(&info) {
            Ok(t) => t + "\n",
            Err(e) => {
                super::report::eprint_safe(&format!("error: cannot write the report: {e}\n"));
                return EXIT_FAILURE;
            }
        },
        InfoFormat::Human => tables(&info),
    };
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => EXIT_OK,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => EXIT_OK,
        Err(e) => {
            super::report::eprint_safe(&format!("error: cannot write to standard output: {e}\n"));
            EXIT_FAILURE
        }
    }
}

fn print_diagnostics(
    map: &SourceMap,
    diags: &Diagnostics,
    human: &rayshade::diagnostic::render::HumanOptions,
) {
    if diags.iter().next().is_some() {
        super::report::eprint_safe(&rayshade::diagnostic::render::render_human(
            map, diags, human,
        ));
    }
}

/// A vector for a table: at most 6 decimals, trailing zeros dropped (the
/// JSON report has the exact values).
fn vec3_short(v: [f64; 3]) -> String {
    v.iter()
        .map(|x| {
            let t = format!("{x:.6}");
            let t = t.trim_end_matches('0').trim_end_matches('.');
            if t == "-0" {
                "0".to_string()
            } else {
                t.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A number with thousands separators (`1,000,000`).
fn grouped(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Bytes in KiB, MiB or GiB.
fn bytes(n: u64) -> String {
    let n = n as f64;
    if n >= (1u64 << 30) as f64 {
        format!("{:.2} GiB", n / (1u64 << 30) as f64)
    } else if n >= (1u64 << 20) as f64 {
        format!("{:.1} MiB", n / (1u64 << 20) as f64)
    } else {
        format!("{:.1} KiB", n / 1024.0)
    }
}

/// A table: a heading, column titles and rows, columns padded to their
/// widest cell (numbers right-aligned).
fn table(out: &mut String, heading: &str, titles: &[&str], rows: &[Vec<String>]) {
    let _ = writeln!(out, "{heading}");
    if rows.is_empty() {
        let _ = writeln!(out, "  (none)\n");
        return;
    }
    let mut widths: Vec<usize> = titles.iter().map(|t| t.chars().count()).collect();
    for r in rows {
        for (w, c) in widths.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| -> String {
        let mut l = String::from(" ");
        for (i, (c, w)) in cells.iter().zip(&widths).enumerate() {
            let numeric =
                i > 0 && !c.is_empty() && c.chars().all(|ch| ch.is_ascii_digit() || ch == ',');
            if numeric {
                let _ = write!(l, " {c:>w$}");
            } else {
                let _ = write!(l, " {c:<w$}");
            }
        }
        l.trim_end().to_string()
    };
    if titles.iter().any(|t| !t.is_empty()) {
        let titles: Vec<String> = titles.iter().map(|t| t.to_string()).collect();
        let _ = writeln!(out, "{}", line(&titles));
    }
    for r in rows {
        let _ = writeln!(out, "{}", line(r));
    }
    out.push('\n');
}

/// A row of a count: its name, defined and instanced.
fn count_row(name: &str, c: &Count) -> Vec<String> {
    vec![name.to_string(), grouped(c.defined), grouped(c.instanced)]
}

fn count_rows<'a>(counts: impl IntoIterator<Item = (&'a String, &'a Count)>) -> Vec<Vec<String>> {
    counts.into_iter().map(|(k, c)| count_row(k, c)).collect()
}

/// The human report: one table per part, as `gltf-transform inspect`.
fn tables(info: &SceneInfo) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{} ({})\n", info.file, info.format);
    let t = &info.totals;
    let overview = vec![
        count_row("primitives", &t.primitives),
        count_row("aggregates", &t.aggregates),
        count_row("csg", &info.csg),
        count_row("instances", &t.instances),
        count_row("textures", &t.textures),
        vec![
            "named objects".into(),
            grouped(info.objects.len() as u64),
            String::new(),
        ],
        vec![
            "surfaces".into(),
            grouped(info.surfaces.total),
            String::new(),
        ],
        vec![
            "lights".into(),
            grouped(info.lights.len() as u64),
            String::new(),
        ],
    ];
    table(
        &mut out,
        "OVERVIEW",
        &["", "defined", "instanced"],
        &overview,
    );
    table(
        &mut out,
        "PRIMITIVES",
        &["kind", "defined", "instanced"],
        &count_rows(&info.primitives),
    );
    table(
        &mut out,
        "AGGREGATES",
        &["kind", "defined", "instanced"],
        &count_rows(&info.aggregates),
    );
    table(
        &mut out,
        "TEXTURES",
        &["kind", "defined", "instanced"],
        &count_rows(&info.textures),
    );
    let objects: Vec<Vec<String>> = info
        .objects
        .iter()
        .map(|o| {
            vec![
                o.name.clone(),
                grouped(o.references),
                grouped(o.instances),
                grouped(o.primitives),
                grouped(o.primitives.saturating_mul(o.instances)),
                format!("{}:{}", o.file, o.line),
            ]
        })
        .collect();
    table(
        &mut out,
        "NAMED OBJECTS",
        &[
            "name",
            "references",
            "instances",
            "primitives",
            "instanced primitives",
            "defined at",
        ],
        &objects,
    );
    let s = &info.surfaces;
    let mut surfaces: Vec<Vec<String>> = s
        .named
        .iter()
        .map(|n| {
            vec![
                n.name.clone(),
                if n.used { "used" } else { "unused" }.into(),
                vec3(n.diffuse),
            ]
        })
        .collect();
    if s.inline > 0 {
        surfaces.push(vec![
            format!("({} inline)", grouped(s.inline)),
            String::new(),
            String::new(),
        ]);
    }
    table(
        &mut out,
        &format!("SURFACES ({} unused)", grouped(s.unused)),
        &["name", "use", "diffuse"],
        &surfaces,
    );
    let lights: Vec<Vec<String>> = info
        .lights
        .iter()
        .map(|l| {
            vec![
                l.kind.clone(),
                vec3(l.color),
                if l.noshadow { "noshadow" } else { "" }.into(),
            ]
        })
        .collect();
    table(&mut out, "LIGHTS", &["kind", "color", ""], &lights);
    let c = &info.camera;
    let i = &info.image;
    let mut view = vec![
        vec!["eye".into(), vec3(c.eye)],
        vec!["look".into(), vec3(c.look)],
        vec!["up".into(), vec3(c.up)],
        vec![
            "fov".into(),
            match c.vfov {
                Some(v) => format!("{} {}", c.fov, v),
                None => format!("{}", c.fov),
            },
        ],
        vec!["aperture".into(), format!("{}", c.aperture)],
        vec!["screen".into(), format!("{} × {}", i.width, i.height)],
        vec!["samples".into(), i.samples.to_string()],
        vec!["maxdepth".into(), i.maxdepth.to_string()],
        vec!["frames".into(), i.frames.to_string()],
        vec!["background".into(), vec3(i.background)],
        vec!["ambient".into(), vec3(i.ambient)],
    ];
    if let Some(f) = &i.outfile {
        view.push(vec!["outfile".into(), f.clone()]);
    }
    table(&mut out, "CAMERA AND IMAGE", &["", ""], &view);
    let mut geometry = match &info.bounds {
        Some(b) => vec![
            vec!["bounds min".into(), vec3_short(b.min)],
            vec!["bounds max".into(), vec3_short(b.max)],
            vec!["size".into(), vec3_short(b.size)],
        ],
        None => vec![vec!["bounds".into(), "none (nothing bounded)".into()]],
    };
    let tr = &info.triangles;
    geometry.push(vec![
        format!("triangles at {}, {}°", tr.tolerance, tr.angle),
        grouped(tr.count),
    ]);
    if tr.left_out > 0 {
        geometry.push(vec!["left out by convert".into(), grouped(tr.left_out)]);
    }
    if tr.csg_evaluated > 0 {
        geometry.push(vec!["csg evaluated".into(), grouped(tr.csg_evaluated)]);
    }
    let m = &info.memory;
    geometry.push(vec![
        "tracer memory (estimate)".into(),
        format!(
            "{}, {} at the peak",
            bytes(m.tracer_bytes),
            bytes(m.peak_bytes)
        ),
    ]);
    table(&mut out, "GEOMETRY", &["", ""], &geometry);
    out
}
