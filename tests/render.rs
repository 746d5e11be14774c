//! The tracer against the original rayshade 4.0.6: every scene of
//! `shared/corpus/rayshade4-examples/reference/` and the 13 SPD scenes of
//! `shared/corpus/spd/reference/`, rendered at 256×256 as the reference
//! was, compared by PSNR and by the number of differing pixels. The
//! per-scene table is kept in `docs/render.md` (checked here; rewrite it
//! with `RAYSHADE_BLESS=1 cargo test --release render`).
//!
//! Debug builds render a small subset (the full set takes a few seconds in
//! release, minutes without optimisation).

use std::path::{Path, PathBuf};

use rayshade::diagnostic::Severity;
use rayshade::load::{load_scene_with, LoadOptions};
use rayshade::render::output::{psnr, read_png_rgb8};
use rayshade::render::{render, Mode, NoProgress, RenderOptions};
use rayshade::syntax::preprocess::{FileLoader, FsLoader, MacroOption};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus")
}

/// Reads the main file through `rewrite` (the SPD grid wrapping), other
/// files from disk.
struct Rewriting<'a> {
    main: PathBuf,
    rewrite: &'a dyn Fn(String) -> String,
}

impl FileLoader for Rewriting<'_> {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        let bytes = FsLoader.load(path)?;
        if path == self.main {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            return Ok((self.rewrite)(text).into_bytes());
        }
        Ok(bytes)
    }
}

/// Whether the built-in preprocessor expands macros yet (it is developed
/// on another branch; the four scenes that need it are rendered once it
/// does).
fn preprocessor_works() -> bool {
    let dir = std::env::temp_dir().join(format!("rs-pp-probe-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join("probe.ray");
    if std::fs::write(&p, "#define R 2\nsphere R 0 0 0\n").is_err() {
        return false;
    }
    let ok = match load_scene_with(&p, &FsLoader, &LoadOptions::default()) {
        Ok(l) => {
            !l.diagnostics.has_errors()
                && l.scene.nodes.iter().any(
                    |n| matches!(n.kind, rayshade::scene::NodeKind::Sphere { radius, .. } if radius == 2.0),
                )
        }
        Err(_) => false,
    };
    let _ = std::fs::remove_dir_all(&dir);
    ok
}

struct Case {
    name: &'static str,
    scene: PathBuf,
    macros: Vec<(String, String)>,
    grid: bool,
    /// Reference PNGs, one per frame.
    references: Vec<PathBuf>,
}

/// (worst PSNR over the frames, differing pixels summed over the frames).
fn run(case: &Case) -> (f64, usize) {
    let mut lo = LoadOptions::default();
    lo.lower.data_file_severity = Severity::Error;
    for (k, v) in &case.macros {
        lo.preprocess.macros.push(MacroOption::Define {
            name: k.clone(),
            value: Some(v.clone()),
        });
    }
    let wrap = |text: String| -> String {
        // As the SPD references were made: everything from the first
        // `surface` on inside one `grid 22 22 22 … end`.
        match text.find("\nsurface") {
            Some(i) => format!("{}\ngrid 22 22 22{}\nend\n", &text[..i], &text[i..]),
            None => text,
        }
    };
    let ident = |t: String| t;
    let loader = Rewriting {
        main: case.scene.clone(),
        rewrite: if case.grid { &wrap } else { &ident },
    };
    let loaded = load_scene_with(&case.scene, &loader, &lo).expect("scene readable");
    assert!(
        !loaded.diagnostics.has_errors(),
        "{}: {:?}",
        case.name,
        loaded
            .diagnostics
            .iter()
            .map(|d| d.message.clone())
            .collect::<Vec<_>>()
    );
    let opts = RenderOptions {
        resolution: Some((256, 256)),
        mode: Mode::Auto,
        ..Default::default()
    };
    let r = render(&loaded.scene, &opts, &NoProgress).expect("renders");
    assert_eq!(r.frames.len(), case.references.len(), "{}", case.name);
    let mut worst = f64::INFINITY;
    let mut differ = 0;
    for (f, reference) in r.frames.iter().zip(&case.references) {
        let (w, h, refpx) = read_png_rgb8(reference).expect("reference png");
        assert_eq!((f.width, f.height), (w, h), "{}", case.name);
        let (p, d) = psnr(&f.to_rgb8(1.0), &refpx);
        worst = worst.min(p);
        differ += d;
    }
    (worst, differ)
}

fn example_cases(with_cpp: bool) -> Vec<Case> {
    let dir = shared().join("rayshade4-examples");
    let refs = dir.join("reference");
    let image = refs.join("textures/testimage.mtv");
    let mut out = Vec::new();
    for name in [
        "ashtray", "balls", "blob", "boxball", "coin", "csg", "glass", "mtv", "planet", "pool",
        "solids", "stripe",
    ] {
        let needs_cpp = matches!(name, "ashtray" | "glass" | "planet" | "stripe");
        if needs_cpp && !with_cpp {
            continue;
        }
        let macros = if matches!(name, "ashtray" | "stripe") {
            vec![("IMAGEFILE".to_string(), image.display().to_string())]
        } else {
            Vec::new()
        };
        let references = if name == "coin" {
            (0..32)
                .map(|i| refs.join(format!("coin.256.frames/frame{i:03}.png")))
                .collect()
        } else {
            vec![refs.join(format!("{name}.256.png"))]
        };
        out.push(Case {
            name,
            scene: dir.join(format!("{name}.ray")),
            macros,
            grid: false,
            references,
        });
    }
    out
}

fn spd_cases() -> Vec<Case> {
    let dir = shared().join("spd");
    [
        "balls", "gears", "mount", "rings", "teapot", "tetra", "tree", "lattice", "shells",
        "jacks", "sombrero", "sample", "nurbtst",
    ]
    .into_iter()
    .map(|name| Case {
        name,
        scene: dir.join(format!("{name}.ray")),
        macros: Vec::new(),
        grid: true,
        references: vec![dir.join(format!("reference/{name}.256.png"))],
    })
    .collect()
}

fn fmt_psnr(p: f64) -> String {
    if p.is_infinite() {
        "∞".into()
    } else {
        format!("{p:.2}")
    }
}

fn check_set(title: &str, cases: &[Case]) -> Vec<String> {
    let mut rows = Vec::new();
    let mut values = Vec::new();
    for c in cases {
        let (p, d) = run(c);
        assert!(p >= 30.0, "{}: PSNR {p:.2} dB below 30", c.name);
        values.push(p);
        let frames = if c.references.len() > 1 {
            format!(" ({} frames)", c.references.len())
        } else {
            String::new()
        };
        rows.push(format!(
            "| {title} | {}{frames} | {} | {d} | {} |",
            c.name,
            fmt_psnr(p),
            if d == 0 { "yes" } else { "no" }
        ));
    }
    values.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    if !values.is_empty() {
        let median = values[values.len() / 2];
        assert!(median >= 40.0, "{title}: median PSNR {median:.2} below 40");
    }
    rows
}

const BEGIN: &str = "<!-- BEGIN render-table (generated by tests/render.rs) -->";
const END: &str = "<!-- END render-table -->";

fn check_table(section: &str, rows: &[String]) {
    let doc_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/render.md");
    let doc = std::fs::read_to_string(&doc_path).unwrap_or_default();
    let begin = format!("{BEGIN} {section}");
    let table = format!(
        "{begin}\n| set | scene | PSNR (dB) | differing pixels | identical |\n|---|---|---:|---:|---|\n{}\n{END}",
        rows.join("\n")
    );
    let current = doc
        .find(&begin)
        .and_then(|s| doc[s..].find(END).map(|e| (s, s + e + END.len())));
    if std::env::var_os("RAYSHADE_BLESS").is_some() {
        let new = match current {
            Some((s, e)) => format!("{}{table}{}", &doc[..s], &doc[e..]),
            None => format!("{doc}\n{table}\n"),
        };
        std::fs::write(&doc_path, new).expect("write docs/render.md");
        return;
    }
    let found = current.map(|(s, e)| &doc[s..e]);
    assert_eq!(
        found,
        Some(table.as_str()),
        "docs/render.md is out of date: rerun with RAYSHADE_BLESS=1"
    );
}

#[test]
fn examples_match_the_reference() {
    let cpp = preprocessor_works();
    let mut cases = example_cases(cpp);
    if cfg!(debug_assertions) {
        cases.retain(|c| matches!(c.name, "boxball" | "csg" | "balls"));
    }
    let rows = check_set("examples", &cases);
    // The table is complete only in release builds with the preprocessor.
    if !cfg!(debug_assertions) && cpp {
        check_table("examples", &rows);
    }
}

#[test]
fn spd_scenes_match_the_reference() {
    let mut cases = spd_cases();
    if cfg!(debug_assertions) {
        cases.retain(|c| matches!(c.name, "jacks" | "sombrero" | "tetra"));
    }
    let rows = check_set("spd", &cases);
    if !cfg!(debug_assertions) {
        check_table("spd", &rows);
    }
}

// ------------------------------------------------------------ the command

fn rayshade() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_rayshade"))
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/tmp")
        .join(format!("render-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

#[test]
fn render_command_writes_png_ppm_and_mtv() {
    let dir = scratch("formats");
    let scene = shared().join("rayshade4-examples/balls.ray");
    for (name, magic) in [
        ("a.png", &b"\x89PNG"[..]),
        ("a.ppm", &b"P6\n16 12\n255\n"[..]),
        ("a.mtv", &b"16 12\n"[..]),
    ] {
        let out = dir.join(name);
        let st = rayshade()
            .args(["render", "-q", "-R", "16", "12", "-O"])
            .arg(&out)
            .arg(&scene)
            .status()
            .expect("runs");
        assert!(st.success(), "{name}");
        let bytes = std::fs::read(&out).expect("output written");
        assert!(bytes.starts_with(magic), "{name}");
        if name == "a.mtv" {
            assert_eq!(bytes.len(), 6 + 16 * 12 * 3);
        }
    }
    let png = read_png_rgb8(&dir.join("a.png")).expect("png");
    assert_eq!((png.0, png.1), (16, 12));
    // The PNG and the mtv hold the same pixels.
    let mtv = std::fs::read(dir.join("a.mtv")).expect("mtv");
    assert_eq!(&mtv[6..], &png.2[..]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dropin_mode_writes_mtv_to_stdout_and_statistics_to_stderr() {
    let scene = shared().join("rayshade4-examples/boxball.ray");
    let out = rayshade()
        .args(["-R", "8", "6"])
        .arg(&scene)
        .output()
        .expect("runs");
    assert!(out.status.success());
    assert!(out.stdout.starts_with(b"8 6\n"));
    assert_eq!(out.stdout.len(), 4 + 8 * 6 * 3);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("Eye rays:"), "{err}");
}

#[test]
fn bad_input_fails_cleanly_without_output() {
    let dir = scratch("bad");
    let bad = dir.join("bad.ray");
    std::fs::write(&bad, "sphere 1 0 0 0\nfrobnicate 3\n").expect("write");
    let out = dir.join("bad.png");
    let r = rayshade()
        .args(["render", "-q", "-O"])
        .arg(&out)
        .arg(&bad)
        .output()
        .expect("runs");
    assert_eq!(r.status.code(), Some(1));
    assert!(!out.exists());
    // An unsupported sample count is a usage error, not a panic.
    let good = shared().join("rayshade4-examples/balls.ray");
    let r = rayshade()
        .args(["render", "-q", "-S", "9", "-O"])
        .arg(&out)
        .arg(&good)
        .output()
        .expect("runs");
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("samples"));
    assert!(!out.exists());
    // No such scene.
    let r = rayshade()
        .args(["render", "-q"])
        .arg(dir.join("none.ray"))
        .output()
        .expect("runs");
    assert_eq!(r.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frames_go_to_numbered_files() {
    let dir = scratch("frames");
    let out = dir.join("coin.png");
    let st = rayshade()
        .args(["render", "-q", "-R", "8", "8", "-N", "2", "-A", "3", "-O"])
        .arg(&out)
        .arg(shared().join("rayshade4-examples/coin.ray"))
        .status()
        .expect("runs");
    assert!(st.success());
    assert!(dir.join("coin.0003.png").exists());
    assert!(dir.join("coin.0004.png").exists());
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

// ------------------------------------------------------------ verify

/// Loads a scene file for verification tests.
fn load_plain(path: &Path) -> rayshade::load::Loaded {
    let mut lo = LoadOptions::default();
    lo.lower.data_file_severity = Severity::Error;
    let loaded = rayshade::load::load_scene(path, &lo).expect("reads");
    assert!(!loaded.diagnostics.has_errors(), "{}", path.display());
    loaded
}

fn verify_at(
    scene: &rayshade::scene::Scene,
    mesh: &rayshade::proc::scene_mesh::MeshScene,
    size: i32,
) -> rayshade::render::verify::Verification {
    let opts = RenderOptions {
        resolution: Some((size, size)),
        ..Default::default()
    };
    rayshade::render::verify::verify(scene, mesh, &opts, false, &NoProgress).expect("renders")
}

/// Example scenes made of curved primitives, CSG and glass render from
/// their tessellation close to the analytic render; the same mesh
/// perturbed (every vertex moved by 2% of the scene's size along its
/// normal, alternately in and out) is caught.
#[test]
fn verify_gives_high_psnr_and_catches_a_perturbed_mesh() {
    use rayshade::converters::{mesh_scene, ConvertOptions};
    for (name, min) in [("balls", 35.0), ("csg", 33.0), ("glass", 35.0)] {
        let loaded = load_plain(&shared().join(format!("rayshade4-examples/{name}.ray")));
        let mut diags = rayshade::diagnostic::Diagnostics::new();
        let mut mesh = mesh_scene(&loaded.scene, &ConvertOptions::default(), &mut diags);
        let v = verify_at(&loaded.scene, &mesh, 96);
        eprintln!(
            "{name}: {:.2} dB, {} px differ, {} triangles",
            v.psnr, v.differing, v.triangles
        );
        assert!(v.triangles > 100, "{name}: {}", v.triangles);
        assert!(v.psnr >= min, "{name}: {:.2} dB", v.psnr);
        let size = mesh.world_bounds.size().length();
        for m in &mut mesh.meshes {
            let mesh = &mut m.mesh;
            for i in 0..mesh.positions.len() {
                let s = if i % 2 == 0 { 0.02 } else { -0.02 };
                mesh.positions[i] += mesh.normals[i] * (s * size);
            }
        }
        let bad = verify_at(&loaded.scene, &mesh, 96);
        eprintln!("{name} perturbed: {:.2} dB", bad.psnr);
        assert!(
            bad.psnr < v.psnr - 6.0 && bad.psnr < 30.0,
            "{name}: {:.2} dB perturbed vs {:.2} dB",
            bad.psnr,
            v.psnr
        );
        let heat = bad.heat_map();
        assert_eq!((heat.width, heat.height), (96, 96));
        assert!(bad.differing > v.differing);
    }
}

#[test]
fn verify_command_writes_the_heat_map_and_fails_below_the_threshold() {
    let dir = scratch("verify");
    let scene = shared().join("rayshade4-examples/balls.ray");
    let heat = dir.join("heat.png");
    let analytic = dir.join("a.png");
    let out = rayshade()
        .args(["verify", "-q", "-R", "32", "32", "-O"])
        .arg(&heat)
        .arg("--analytic")
        .arg(&analytic)
        .arg(&scene)
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.starts_with("PSNR "), "{text}");
    let png = read_png_rgb8(&heat).expect("heat map");
    assert_eq!((png.0, png.1), (32, 32));
    assert!(read_png_rgb8(&analytic).is_ok());
    // An impossible threshold fails with status 1 and says so.
    let out = rayshade()
        .args(["verify", "-q", "-R", "16", "16", "--min-psnr", "1000", "-O"])
        .arg(dir.join("h2.png"))
        .arg(&scene)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("below --min-psnr"));
    // A missing folder: status 2, nothing written.
    let out = rayshade()
        .args(["verify", "-q", "-R", "16", "16", "-O"])
        .arg(dir.join("no/such/h.png"))
        .arg(&scene)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `rayshade render` reads meshes through the importers: a scene exported
/// to `.glb` renders close to the scene itself (its camera, lights and
/// surfaces come back from the glTF file; only the tessellation differs),
/// and an `.obj` without a camera gets one framed on the mesh.
#[test]
fn render_reads_glb_and_obj_through_the_importers() {
    let dir = scratch("meshes");
    let scene = shared().join("rayshade4-examples/csg.ray");
    let glb = dir.join("csg.glb");
    let st = rayshade()
        .args(["convert", "-q"])
        .arg(&scene)
        .arg(&glb)
        .status()
        .expect("runs");
    assert!(st.success(), "convert csg.ray");
    let render_to = |input: &Path, out: &Path| {
        let st = rayshade()
            .args(["render", "-q", "-R", "64", "64", "-O"])
            .arg(out)
            .arg(input)
            .status()
            .expect("runs");
        assert!(st.success(), "render {}", input.display());
        read_png_rgb8(out).expect("png written")
    };
    let analytic = render_to(&scene, &dir.join("analytic.png"));
    let from_glb = render_to(&glb, &dir.join("glb.png"));
    let (db, _) = psnr(&analytic.2, &from_glb.2);
    assert!(db > 30.0, "csg.ray against its .glb: {db:.1} dB");

    let obj = render_to(&shared().join("spd/tetra.obj"), &dir.join("tetra.png"));
    // Framed: the mesh covers a good part of the picture, not a few pixels
    // or all of it.
    let background = &obj.2[..3];
    let covered = obj.2.chunks(3).filter(|p| *p != background).count();
    let all = obj.0 * obj.1;
    assert!(
        covered * 10 > all && covered < all,
        "{covered} of {all} pixels show the mesh"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A height field as a big-endian workstation wrote it renders as its
/// little-endian twin (both are read by `proc::heightfield`, whose byte
/// order is the one whose N matches the file size), and the little-endian
/// one as the original renders it. Before, `check` and `convert` accepted
/// the big-endian file and `render` failed with `BadSize(268435456)`.
#[test]
fn a_big_endian_height_field_renders_as_its_little_endian_twin() {
    let dir = scratch("heightfield-order");
    let n = 16i32;
    let samples: Vec<f32> = (0..n * n)
        .map(|k| {
            let (x, y) = ((k % n) as f32 / 15.0 - 0.5, (k / n) as f32 / 15.0 - 0.5);
            // A bump with a hole of missing samples in one corner.
            if x > 0.3 && y > 0.3 {
                -1000.0
            } else {
                0.4 * (-8.0 * (x * x + y * y)).exp()
            }
        })
        .collect();
    for (name, big) in [("le.hf", false), ("be.hf", true)] {
        let word = |b: [u8; 4]| if big { [b[3], b[2], b[1], b[0]] } else { b };
        let mut bytes = word(n.to_le_bytes()).to_vec();
        for s in &samples {
            bytes.extend(word(s.to_le_bytes()));
        }
        std::fs::write(dir.join(name), bytes).expect("write the field");
        let scene = format!(
            "eyep 0.5 -1.5 1.5\nlookp 0.5 0.5 0\nlight 1 directional 1 -1 1\n\
             heightfield {name}\n"
        );
        std::fs::write(dir.join(name.replace(".hf", ".ray")), scene).expect("write the scene");
    }
    let render_to = |scene: &str, out: &str| {
        let run = rayshade()
            .args(["render", "-q", "-R", "32", "32", "-O", out, scene])
            .current_dir(&dir)
            .output()
            .expect("runs");
        assert!(
            run.status.success(),
            "render {scene}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        std::fs::read(dir.join(out)).expect("image written")
    };
    let little = render_to("le.ray", "le.mtv");
    let big = render_to("be.ray", "be.mtv");
    assert!(little == big, "the two byte orders render different images");
    // Something of the field is in the picture, not only background.
    let pixels: std::collections::HashSet<&[u8]> = little[6..].chunks(3).collect();
    assert!(pixels.len() > 10, "{} colours", pixels.len());

    if let Some(anchor) = crate::cli_stdin::anchor() {
        let original = std::process::Command::new(&anchor)
            .args(["-q", "-R", "32", "32", "le.ray"])
            .current_dir(&dir)
            .output()
            .expect("run the original");
        assert!(original.status.success(), "the original failed");
        assert!(original.stdout == little, "ours and the original's differ");
    } else {
        eprintln!("the original rayshade cannot run here (no ../shared/anchor or no cpp); skipped");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The header of an mtv image texture is read as the original reads it
/// (a line with two integers; the rest of the line ignored; the pixels
/// right after the newline even where they are white space or digits):
/// rendered by both programs, each variant gives the same image, and a
/// header the original refuses is refused by `render` (RS061) and warned
/// about by `check`.
#[test]
fn mtv_texture_headers_read_as_the_original_reads_them() {
    let dir = crate::common::fresh_dir("render_mtv_headers");
    let cases: [(&str, &[u8], &[u8], bool); 10] = [
        ("plain", b"2 1\n", b"\x40\x40\x40", true),
        ("space_pixel", b"2 1\n", b"\x20\x20\x20", true),
        ("newline_pixel", b"2 1\n", b"\x0a\x0a\x0a", true),
        ("digit_pixel", b"2 1\n", b"\x35\x35\x35", true),
        ("tab_space_newline_pixel", b"2 1\n", b"\x09\x20\x0a", true),
        ("trailing_space", b"2 1 \n", b"\x40\x40\x40", true),
        ("crlf", b"2 1\r\n", b"\x40\x40\x40", true),
        ("leading_space_and_tab", b" 2\t1\n", b"\x40\x40\x40", true),
        ("words_after", b"2 1 rgb image\n", b"\x40\x40\x40", true),
        ("two_lines", b"2\n1\n", b"\x40\x40\x40", false),
    ];
    let oracle = crate::cli_stdin::anchor();
    if oracle.is_none() {
        eprintln!("the original rayshade cannot run here (no ../shared/anchor or no cpp); only our side is checked");
    }
    for (name, header, first_pixel, valid) in cases {
        let mut image = header.to_vec();
        image.extend_from_slice(first_pixel);
        image.extend_from_slice(b"\xc8\x00\x00");
        std::fs::write(dir.join(format!("{name}.mtv")), &image).expect("write");
        let scene = format!(
            "screen 8 8\neyep 0.5 0.5 5\nlookp 0.5 0.5 0\nup 0 1 0\nfov 10\nlight 1 ambient\n\
             surface s ambient 1 1 1 diffuse 0 0 0 specular 0 0 0\n\
             plane s 0 0 0 0 0 1 texture image {name}.mtv map planar\n"
        );
        let ray = format!("{name}.ray");
        std::fs::write(dir.join(&ray), scene).expect("write");
        let ours = crate::common::run_in(&dir, &["render", "-q", "-O", "-", &ray]);
        let check = crate::common::run_in(&dir, &["check", &ray]);
        assert_eq!(ours.status == 0, valid, "{name}: render: {}", ours.stderr);
        // `check` warns (RS061 is a warning: the file is the renderer's
        // business), `render` refuses.
        assert_eq!(
            check.stderr.contains("RS061"),
            !valid,
            "{name}: check: {}",
            check.stderr
        );
        if !valid {
            assert!(ours.stderr.contains("RS061"), "{name}: {}", ours.stderr);
        } else {
            // The first pixel is in the picture: the texture was read from
            // the byte after the newline.
            let at = ours
                .stdout_bytes
                .iter()
                .position(|&b| b == b'\n')
                .expect("an mtv header")
                + 1;
            let px: Vec<&[u8]> = ours.stdout_bytes[at..].chunks(3).collect();
            assert!(px.contains(&first_pixel), "{name}: first pixel not seen");
        }
        if let Some(anchor) = &oracle {
            let original = std::process::Command::new(anchor)
                .args(["-q", &ray])
                .current_dir(&dir)
                .output()
                .expect("run the original");
            // The original reports a bad header on stderr and, like us,
            // writes no image (exit 1 here, 0 or 1 by version): compare
            // what each accepted.
            let original_ok =
                !String::from_utf8_lossy(&original.stderr).contains("Cannot read header");
            assert_eq!(
                original_ok, valid,
                "{name}: the original disagrees with the table"
            );
            if valid {
                assert!(
                    original.stdout == ours.stdout_bytes,
                    "{name}: ours and the original's images differ"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
