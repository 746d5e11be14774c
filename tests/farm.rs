//! Rendering across machines (issue 17 §4, docs/distributed.md): tiles
//! rendered as separate processes by GNU parallel (Debian `parallel`, the
//! job runner of docs/distributed.md), stitched by `rayshade assemble`, and
//! compared pixel for pixel with a single render; and the refusals of
//! missing, repeated and foreign tiles.

use std::path::{Path, PathBuf};
use std::process::Command;

use rayshade::render::output::read_png_rgb8;

use crate::cli_stdin::anchor;

fn examples() -> PathBuf {
    super::common::corpus().join("rayshade4-examples")
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rayshade")
}

/// `rayshade ARGS` in `dir`; (exit status, standard error).
fn rayshade(dir: &Path, args: &[&str]) -> (i32, String) {
    let o = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .output()
        .expect("runs rayshade");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `parallel rayshade render SCENE OPTS --tile {}/N -O OUT/t{}.png ::: 1 … N`
/// in the scene's folder (its data files are found from there).
fn parallel_tiles(scene: &Path, opts: &[&str], n: usize, out: &Path) {
    let dir = scene.parent().expect("scene folder");
    let mut cmd = Command::new("parallel");
    cmd.args(["--will-cite", "--halt", "now,fail=1", bin(), "render", "-q"])
        .arg(scene)
        .args(opts)
        .arg("--tile")
        .arg(format!("{{}}/{n}"))
        .arg("-O")
        .arg(out.join("t{}.png"))
        .arg(":::")
        .args((1..=n).map(|i| i.to_string()))
        .current_dir(dir);
    let o = cmd
        .output()
        .expect("GNU parallel (Debian `parallel`) is installed: .ci/run installs it");
    assert!(
        o.status.success(),
        "parallel failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn tiles(out: &Path, n: usize) -> Vec<String> {
    (1..=n)
        .map(|i| out.join(format!("t{i}.png")).display().to_string())
        .collect()
}

/// Decoded RGB8 pixels and size.
fn pixels(p: &Path) -> (usize, usize, Vec<u8>) {
    read_png_rgb8(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Renders SCENE with `opts` as N tiles through GNU parallel, assembles
/// them (tiles passed in reverse order), and compares the pixels with the
/// single render made with `single` options.
fn tiles_match_single(name: &str, scene: &Path, opts: &[&str], single: &[&str], n: usize) {
    let out = super::common::fresh_dir(&format!("farm-{name}"));
    parallel_tiles(scene, opts, n, &out);
    let dir = scene.parent().expect("scene folder");
    let image = out.join("assembled.png");
    let mut args = vec!["assemble".to_string(), "-q".to_string()];
    args.extend(tiles(&out, n).into_iter().rev());
    args.extend(["-O".to_string(), image.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (status, err) = rayshade(dir, &args);
    assert_eq!(status, 0, "{name}: assemble: {err}");
    let whole = out.join("single.png");
    let mut args = vec!["render", "-q"];
    let scene_s = scene.display().to_string();
    let whole_s = whole.display().to_string();
    args.push(&scene_s);
    args.extend(single);
    args.extend(["-O", &whole_s]);
    let (status, err) = rayshade(dir, &args);
    assert_eq!(status, 0, "{name}: render: {err}");
    let (w, h, a) = pixels(&image);
    let (w1, h1, b) = pixels(&whole);
    assert_eq!((w, h), (w1, h1), "{name}: size");
    // Each tile holds its band only: the test compares stitched bands.
    let mut rows = 0;
    for t in tiles(&out, n) {
        let (tw, th, _) = pixels(Path::new(&t));
        assert_eq!(tw, w);
        assert!(th < h, "{name}: a tile holds {th} of {h} rows");
        rows += th;
    }
    assert_eq!(rows, h, "{name}: the bands cover the image once");
    let differ = a.chunks(3).zip(b.chunks(3)).filter(|(x, y)| x != y).count();
    assert_eq!(
        differ, 0,
        "{name}: {differ} pixels differ from the single render"
    );
    // Not a uniform picture: the scene is there.
    assert!(
        a.chunks(3).any(|p| p != &a[..3]),
        "{name}: a blank image proves nothing"
    );
}

/// `sample 1 nojitter` (an SPD scene): every row's stream position is
/// known, tiles are exact without any flag.
#[test]
fn tiles_of_an_unsupersampled_scene_are_the_single_render() {
    let scene = super::common::corpus().join("spd/tetra.ray");
    tiles_match_single("tetra", &scene, &["-R", "64", "48"], &["-R", "64", "48"], 4);
}

/// `sample 1` with jitter (boxball), and a depth-of-field camera with
/// `-S 1`: the jitter and lens draws are at known positions, tiles exact.
#[test]
fn tiles_with_jitter_and_depth_of_field_are_the_single_render() {
    let scene = examples().join("boxball.ray");
    tiles_match_single(
        "boxball",
        &scene,
        &["-R", "48", "40"],
        &["-R", "48", "40"],
        4,
    );
    let out = super::common::fresh_dir("farm-dof-scene");
    let dof = out.join("dof.ray");
    std::fs::write(
        &dof,
        "eyep 0 -10 2\nlookp 0 0 0\naperture 0.4\nfocaldist 10\nsample 1 jitter\n\
         light 1 point 5 -5 10\n\
         surface red diffuse 0.8 0.1 0.1 specular 0.5 0.5 0.5 specpow 20\n\
         surface grey diffuse 0.5 0.5 0.5\n\
         sphere red 1 0 0 0\nsphere red 0.8 2 4 0\nsphere red 0.6 -2 -4 0\n\
         plane grey 0 0 -1 0 0 1\n",
    )
    .expect("write scene");
    tiles_match_single("dof", &dof, &["-R", "40", "40"], &["-R", "40", "40"], 4);
}

/// Adaptive supersampling (`sample 3 jitter`, balls): `--fast` tiles are
/// `render --fast`'s image, `--exact` tiles the reference's (the default
/// render); glass adds refraction and a Gaussian filter is not needed.
#[test]
fn supersampled_tiles_are_the_single_render_of_their_stream() {
    let scene = examples().join("balls.ray");
    let size = ["-R", "40", "40"];
    tiles_match_single(
        "balls-fast",
        &scene,
        &["-R", "40", "40", "--fast"],
        &["-R", "40", "40", "--fast"],
        4,
    );
    tiles_match_single(
        "balls-exact",
        &scene,
        &["-R", "40", "40", "--exact"],
        &size,
        4,
    );
    tiles_match_single(
        "glass-exact",
        &examples().join("glass.ray"),
        &["-R", "32", "24", "--exact", "-S", "2"],
        &["-R", "32", "24", "-S", "2"],
        3,
    );
}

/// Tiles of an animation's frames (coin, `-A 3 -N 2`): each tile writes
/// numbered frames, and the tiles of frame 4 assemble into the single
/// render's frame 4 (its stream continues from frame 3's whole frame).
#[test]
fn tiles_of_animation_frames_are_the_single_render() {
    let scene = examples().join("coin.ray");
    let dir = scene.parent().expect("folder");
    let out = super::common::fresh_dir("farm-coin");
    let opts = ["-R", "24", "24", "-A", "3", "-N", "2", "--exact"];
    let scene_s = scene.display().to_string();
    for i in 1..=3 {
        let t = out.join(format!("t{i}.png")).display().to_string();
        let tile = format!("{i}/3");
        let mut args = vec!["render", "-q", &scene_s];
        args.extend(opts);
        args.extend(["--tile", &tile, "-O", &t]);
        let (status, err) = rayshade(dir, &args);
        assert_eq!(status, 0, "{err}");
    }
    let image = out.join("frame4.png").display().to_string();
    let frame = |i: usize| out.join(format!("t{i}.0004.png")).display().to_string();
    let (f1, f2, f3) = (frame(1), frame(2), frame(3));
    let (status, err) = rayshade(dir, &["assemble", "-q", &f3, &f1, &f2, "-O", &image]);
    assert_eq!(status, 0, "{err}");
    let whole = out.join("coin.png").display().to_string();
    let mut args = vec!["render", "-q", &scene_s];
    args.extend(&opts[..7]);
    args.extend(["-O", &whole]);
    let (status, err) = rayshade(dir, &args);
    assert_eq!(status, 0, "{err}");
    let single = pixels(&out.join("coin.0004.png"));
    assert_eq!(pixels(Path::new(&image)), single);
    assert_ne!(single, pixels(&out.join("coin.0003.png")), "the coin moves");
    // Frames 3 and 4 are not one image.
    let mixed = out.join("t1.0003.png").display().to_string();
    let (status, err) = rayshade(dir, &["assemble", &mixed, &f2, &f3, "-O", &image]);
    assert_eq!(status, 2);
    assert!(err.contains("RS095") && err.contains("frame"), "{err}");
}

/// Missing, repeated, foreign and non-tiles are refused with their code
/// and exit status 2, and nothing is written; so are tiles of a scene
/// whose exact stream cannot be split, without --fast or --exact.
#[test]
fn assemble_refuses_incomplete_or_foreign_tiles() {
    let scene = super::common::corpus().join("spd/tetra.ray");
    let dir = scene.parent().expect("folder").to_path_buf();
    let out = super::common::fresh_dir("farm-refusals");
    let size = ["-R", "40", "32"];
    parallel_tiles(&scene, &size, 4, &out);
    let t = tiles(&out, 4);
    let image = out.join("image.png");
    let image_s = image.display().to_string();
    let assemble = |files: &[&str]| {
        let mut args = vec!["assemble"];
        args.extend(files);
        args.extend(["-O", &image_s]);
        let r = rayshade(&dir, &args);
        assert!(!image.exists(), "nothing written on a refusal: {}", r.1);
        r
    };
    // A band missing.
    let (status, err) = assemble(&[&t[0], &t[1], &t[3]]);
    assert_eq!(status, 2);
    assert!(
        err.contains("RS097") && err.contains("band 3 of 4"),
        "{err}"
    );
    // A band twice.
    let (status, err) = assemble(&[&t[0], &t[1], &t[1], &t[2], &t[3]]);
    assert_eq!(status, 2);
    assert!(err.contains("RS096"), "{err}");
    // A tile of another scene, with the same options.
    let other = out.join("other3.png").display().to_string();
    let balls = super::common::corpus().join("spd/balls.ray");
    let balls_s = balls.display().to_string();
    let mut args = vec!["render", "-q", &balls_s];
    args.extend(size);
    args.extend(["--tile", "3/4", "-O", &other]);
    assert_eq!(rayshade(&dir, &args).0, 0);
    let (status, err) = assemble(&[&t[0], &t[1], &other, &t[3]]);
    assert_eq!(status, 2);
    assert!(err.contains("RS095") && err.contains("scene"), "{err}");
    // Another number of bands.
    let five = out.join("five.png").display().to_string();
    let scene_s = scene.display().to_string();
    let mut args = vec!["render", "-q", &scene_s];
    args.extend(size);
    args.extend(["--tile", "3/5", "-O", &five]);
    assert_eq!(rayshade(&dir, &args).0, 0);
    let (status, err) = assemble(&[&t[0], &t[1], &five, &t[3]]);
    assert_eq!(status, 2);
    assert!(
        err.contains("RS095") && err.contains("number of bands"),
        "{err}"
    );
    // Other options (gamma).
    let gamma = out.join("gamma.png").display().to_string();
    let mut args = vec!["render", "-q", &scene_s, "-G", "2.2"];
    args.extend(size);
    args.extend(["--tile", "3/4", "-O", &gamma]);
    assert_eq!(rayshade(&dir, &args).0, 0);
    let (status, err) = assemble(&[&t[0], &t[1], &gamma, &t[3]]);
    assert_eq!(status, 2);
    assert!(err.contains("RS095") && err.contains("gamma"), "{err}");
    // A whole image is no tile.
    let whole = out.join("whole.png").display().to_string();
    let mut args = vec!["render", "-q", &scene_s];
    args.extend(size);
    args.extend(["-O", &whole]);
    assert_eq!(rayshade(&dir, &args).0, 0);
    let (status, err) = assemble(&[&whole, &t[1], &t[2], &t[3]]);
    assert_eq!(status, 2);
    assert!(err.contains("RS094"), "{err}");
    // A tile that is not there.
    let gone = out.join("t9.png").display().to_string();
    let (status, err) = assemble(&[&t[0], &t[1], &gone, &t[3]]);
    assert_eq!(status, 2);
    assert!(err.contains("RS090"), "{err}");
    // The output never replaces a tile.
    let mut args = vec!["assemble"];
    args.extend(t.iter().map(String::as_str));
    args.extend(["-O", &t[0]]);
    let (status, _) = rayshade(&dir, &args);
    assert_eq!(status, 2);
    assert!(pixels(Path::new(&t[0])).1 < 32, "t1.png is still a tile");
    // The complete set assembles.
    let (status, err) = assemble_ok(&dir, &t, &image_s);
    assert_eq!(status, 0, "{err}");

    // Adaptive supersampling without --fast/--exact: RS093, no tile.
    let balls = examples().join("balls.ray").display().to_string();
    let tile = out.join("b2.png");
    let tile_s = tile.display().to_string();
    let (status, err) = rayshade(
        &dir,
        &[
            "render", "-q", &balls, "-R", "16", "16", "--tile", "2/4", "-O", &tile_s,
        ],
    );
    assert_eq!(status, 2);
    assert!(err.contains("RS093") && err.contains("--fast"), "{err}");
    assert!(!tile.exists());
    // One sample, but a CSG object of transparent and opaque parts: the
    // shadow cache carries over from row to row, so no split either.
    let glass = out.join("glass_union.ray");
    std::fs::write(
        &glass,
        "surface s0 transp 0.9 index 1.5\nsurface s1 diffuse 0.8 0.2 0.2\n\
         union sphere s0 1 0 0 0 box s1 0.5 -0.5 -0.5 2 0.5 0.5 end\n",
    )
    .expect("write");
    let glass_s = glass.display().to_string();
    let (status, err) = rayshade(
        &dir,
        &[
            "render", "-q", &glass_s, "-S", "1", "-R", "16", "16", "--tile", "2/4", "-O", &tile_s,
        ],
    );
    assert_eq!(status, 2, "{err}");
    assert!(
        err.contains("RS093") && err.contains("shadow cache"),
        "{err}"
    );
    assert!(!tile.exists());
    // A tile is a PNG file; more bands than rows.
    let mtv = out.join("t.mtv").display().to_string();
    let (status, err) = rayshade(
        &dir,
        &["render", "-q", &scene_s, "--tile", "1/2", "-O", &mtv],
    );
    assert_eq!(status, 2, "{err}");
    let (status, err) = rayshade(
        &dir,
        &[
            "render", "-q", &scene_s, "-R", "8", "4", "--tile", "1/5", "-O", &tile_s,
        ],
    );
    assert_eq!(status, 2);
    assert!(err.contains("at most 4 bands"), "{err}");
}

fn assemble_ok(dir: &Path, tiles: &[String], image: &str) -> (i32, String) {
    let mut args = vec!["assemble", "-q"];
    args.extend(tiles.iter().map(String::as_str));
    args.extend(["-O", image]);
    rayshade(dir, &args)
}

/// `-A first` and the frames' times are the original's: the drop-in's
/// frames on standard output (coin, 32 frames from frame 5) are its bytes;
/// its `-N`, whatever the count, renders the one frame `-A` names, and so
/// does the drop-in's; `render -A 5 -N 2` writes frames 5 and 6 as the
/// original's first two frames from 5.
#[test]
fn first_frame_and_frame_count_are_the_originals() {
    let Some(anchor) = anchor() else {
        eprintln!("the original rayshade cannot run here (no ../shared/anchor or no cpp); skipped");
        return;
    };
    let dir = examples();
    let run = |program: &Path, args: &[&str]| {
        let o = Command::new(program)
            .args(args)
            .current_dir(&dir)
            .output()
            .expect("runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o.stdout
    };
    let frame_bytes = 16 * 16 * 3 + "16 16\n".len();
    for args in [
        &["-q", "-R", "16", "16", "-A", "5", "coin.ray"][..],
        &["-q", "-R", "16", "16", "-A", "5", "-N", "3", "coin.ray"],
        &["-q", "-R", "16", "16", "-N", "7", "coin.ray"],
    ] {
        let original = run(&anchor, args);
        let ours = run(Path::new(bin()), args);
        assert_eq!(ours.len(), original.len(), "{args:?}: frames");
        assert!(ours == original, "{args:?}: the original's bytes");
        if args.contains(&"-N") {
            assert_eq!(original.len(), frame_bytes, "{args:?}: one frame");
        } else {
            assert_eq!(original.len(), 32 * frame_bytes);
        }
    }
    let from5 = run(&anchor, &["-q", "-R", "16", "16", "-A", "5", "coin.ray"]);
    let out = super::common::fresh_dir("farm-frames");
    let png = out.join("c.mtv").display().to_string();
    run(
        Path::new(bin()),
        &[
            "render", "-q", "-R", "16", "16", "-A", "5", "-N", "2", "coin.ray", "-O", &png,
        ],
    );
    let mut ours = std::fs::read(out.join("c.0005.mtv")).expect("frame 5");
    ours.extend(std::fs::read(out.join("c.0006.mtv")).expect("frame 6"));
    assert!(ours == from5[..2 * frame_bytes], "frames 5 and 6");
}
