//! Differential tests against the original rayshade 4.0.6
//! (`../shared/anchor/rayshade`, issue 14 §3), on scenes made by
//! `differential/generate.rs` with a fixed seed:
//!
//! * **acceptance**: the original renders a scene (exit 0) if and only if
//!   our `check` reports no error;
//! * **pixels**: at 32×32 both render the same pixels (the decoded mtv
//!   images are compared);
//! * **round trips**: `.ray → .ray` gives the same model (`check --dump`
//!   without places), and `.ray → .glb → .ray` renders the same image.
//!
//! Every disagreement must be in the tables of `docs/differential.md`
//! (mirrored by the `KNOWN_*` lists below, with their reasons); any other
//! fails the test with the scenes that show it, saved under
//! `tests/tmp/differential/`. `RAYSHADE_DIFF_CASES` and
//! `RAYSHADE_DIFF_SEED` run a longer or another campaign (docs/differential.md).

#[path = "differential/generate.rs"]
mod generate;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use generate::{almost_valid, spheres, valid, Generated, Kinds, Rng};
use serde_json::Value;

use crate::common::{fresh_dir, root, run_in};

/// The original program; the suite runs where `../shared` is (`.ci/run`
/// checks), and its `cpp` comes with build-essential.
fn anchor() -> PathBuf {
    let path = root().join("../shared/anchor/rayshade");
    assert!(path.is_file(), "{} is missing", path.display());
    path
}

fn cases(default: usize) -> usize {
    std::env::var("RAYSHADE_DIFF_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn seed(test: u64) -> u64 {
    let base: u64 = std::env::var("RAYSHADE_DIFF_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(14);
    base.wrapping_mul(1000).wrapping_add(test)
}

/// The original, in `dir`, with a watchdog: its exit status (`None` when
/// killed by a signal, as when it crashes, or after 30 s).
fn original(dir: &Path, args: &[&str]) -> Option<i32> {
    let mut child = Command::new(anchor())
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("run the original rayshade");
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            return status.code();
        }
        if started.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Empties the folder of the scenes a test keeps, before it runs.
fn clear_kept(tests: &[&str]) {
    for t in tests {
        let _ = std::fs::remove_dir_all(root().join("tests/tmp/differential").join(t));
    }
}

/// Keeps a scene that disagreed, for the report and for reproducing it.
fn keep(test: &str, i: usize, g: &Generated) -> PathBuf {
    let dir = root().join("tests/tmp/differential").join(test);
    std::fs::create_dir_all(&dir).expect("folder");
    let path = dir.join(format!("{i:05}.ray"));
    std::fs::write(&path, &g.text).expect("write");
    path
}

/// What every scene of the acceptance and pixel tests may hold.
const EVERY_KIND: Kinds = Kinds {
    textures: true,
    cpp: true,
};

/// The start of a differential test: its fresh folder, its kept scenes
/// of an earlier run (under the names `kept`) cleared, and its generator
/// seeded with seed `k`.
fn start(folder: &str, kept: &[&str], k: u64) -> (PathBuf, Rng) {
    let dir = fresh_dir(folder);
    clear_kept(kept);
    (dir, Rng::new(seed(k)))
}

/// Fails with every disagreement that no known bug explains.
fn assert_explained(unexplained: &[String]) {
    assert!(
        unexplained.is_empty(),
        "{} disagreements:\n{}",
        unexplained.len(),
        unexplained.join("\n")
    );
}

/// A table of counts by key, printed with the test's output.
fn print_table(title: &str, rows: &BTreeMap<String, (usize, usize)>) {
    println!("{title}\n| case | scenes | disagreeing |\n|---|---|---|");
    for (k, (n, bad)) in rows {
        println!("| {k} | {n} | {bad} |");
    }
}

/// Mistakes where the original and `check` disagree, each a documented
/// bug of the original (docs/language.md#cpp-errors, docs/differential.md):
/// it ignores cpp's exit status, so a scene whose preprocessing fails
/// still renders; here it is an error.
const KNOWN_ACCEPTANCE: &[&str] = &["unterminated if", "error directive", "missing include"];

#[test]
fn acceptance_matches_the_original() {
    let (dir, mut rng) = start("differential-acceptance", &["acceptance"], 1);
    let kinds = EVERY_KIND;
    let mut rows: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut unexplained = Vec::new();
    let n = cases(300);
    for i in 0..n {
        let g = if i % 2 == 0 {
            valid(&mut rng, kinds)
        } else {
            almost_valid(&mut rng, kinds)
        };
        std::fs::write(dir.join("scene.ray"), &g.text).expect("write");
        let theirs = original(&dir, &["-q", "-R", "4", "4", "-O", "out.mtv", "scene.ray"]);
        let ours = run_in(&dir, &["check", "-q", "scene.ray"]);
        assert!(
            ours.status == 0 || ours.status == 1,
            "check: {}",
            ours.stderr
        );
        let (they_render, we_accept) = (theirs == Some(0), ours.status == 0);
        let key = g.mistake.unwrap_or("valid").to_string();
        let row = rows.entry(key.clone()).or_default();
        row.0 += 1;
        if they_render != we_accept {
            row.1 += 1;
            if !KNOWN_ACCEPTANCE.contains(&key.as_str()) {
                let path = keep("acceptance", i, &g);
                unexplained.push(format!(
                    "{}: {key}: the original {}, check {}\n{}",
                    path.display(),
                    match theirs {
                        Some(0) => "renders it".to_string(),
                        Some(c) => format!("exits {c}"),
                        None => "crashes".to_string(),
                    },
                    if we_accept {
                        "accepts it"
                    } else {
                        "reports errors"
                    },
                    ours.stderr
                ));
            }
        }
    }
    print_table(&format!("acceptance, {n} scenes, seed {}", seed(1)), &rows);
    assert_explained(&unexplained);
}

/// The pixels of an mtv file.
fn pixels(path: &Path) -> Option<Vec<u8>> {
    let bytes = std::fs::read(path).ok()?;
    rayshade::render::texture::image::parse_mtv(&bytes)
        .ok()
        .map(|i| i.data)
}

/// Features whose renders are known to differ, a scene being excused when
/// it has all the features of one entry; the reasons are in
/// docs/differential.md ("Pixels"):
/// * `grid`: the original finds the hits in a grid voxel by voxel, this
///   renderer in its BVH; rays grazing a member at a voxel's side (shadow
///   rays most) come out differently in a pixel or two, and a random
///   sample drawn in one program and not the other (gloss) then shifts
///   the rest of the image's samples (as rings, balls and shells of the
///   corpus, docs/render.md).
const KNOWN_PIXELS: &[&[&str]] = &[&["grid"]];

/// Renders `scene.ray` in `dir` at 32² with both programs; the number of
/// pixels that differ (`None`: one of them did not render).
fn compare_render(dir: &Path, scene: &str) -> Option<usize> {
    let theirs = original(dir, &["-q", "-R", "32", "32", "-O", "theirs.mtv", scene]);
    let ours = run_in(
        dir,
        &["render", "-q", "-R", "32", "32", "-O", "ours.mtv", scene],
    );
    if theirs != Some(0) || ours.status != 0 {
        return None;
    }
    let (a, b) = (
        pixels(&dir.join("theirs.mtv"))?,
        pixels(&dir.join("ours.mtv"))?,
    );
    if a.len() != b.len() {
        return Some(usize::MAX);
    }
    Some(a.chunks(3).zip(b.chunks(3)).filter(|(p, q)| p != q).count())
}

#[test]
fn pixels_match_the_original() {
    let (dir, mut rng) = start("differential-pixels", &["pixels"], 2);
    let kinds = EVERY_KIND;
    let mut rows: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut unexplained = Vec::new();
    let mut rendered = 0;
    let n = cases(150);
    for i in 0..n {
        let g = valid(&mut rng, kinds);
        std::fs::write(dir.join("scene.ray"), &g.text).expect("write");
        let Some(differ) = compare_render(&dir, "scene.ray") else {
            unexplained.push(format!(
                "{}: not rendered by both",
                keep("pixels", i, &g).display()
            ));
            continue;
        };
        rendered += 1;
        for f in &g.features {
            let row = rows.entry(f.to_string()).or_default();
            row.0 += 1;
            row.1 += usize::from(differ > 0);
        }
        let excused = KNOWN_PIXELS
            .iter()
            .any(|known| known.iter().all(|f| g.features.contains(f)));
        if differ > 0 && !excused {
            let path = keep("pixels", i, &g);
            unexplained.push(format!(
                "{}: {differ} pixels differ ({:?})",
                path.display(),
                g.features
            ));
        }
    }
    print_table(
        &format!(
            "pixels, {rendered} of {n} scenes rendered, seed {}",
            seed(2)
        ),
        &rows,
    );
    assert!(rendered > n / 2, "only {rendered} of {n} rendered");
    assert_explained(&unexplained);
}

/// Scenes the long campaigns found disagreeing, reduced; each was a bug
/// of ours, now fixed (docs/differential.md, "Pixels").
const REDUCED_DISAGREEMENTS: &[(&str, &str)] = &[
    (
        // The intersect's box is empty (its operands lie apart on x): the
        // original makes it an unbounded member of World, out of World's
        // box, which clips the list's plane.
        "an empty CSG intersect beside a list holding a plane",
        "intersect box -0.78 -1.72 1.98 0.11 -1.39 2.71 transform 0.66 0 0 0 1.41 0 0 0 1.03 \
         -0.46 0.1 -0.39 box 0.21 -1.83 -1.77 0.87 -1.26 -1.41 translate 1.43 -0.41 -1.37 end\n\
         list\n cylinder 0.39 1.92 1.6 -1.71 1.49 -0.78 0.88\n plane 0 0 -2.73 0 0 1\nend\n",
    ),
    (
        // A shadow-cache hit on the union blocks light that the walk
        // through its transparent sphere lets pass: the cache carries
        // over from row to row, so rows cannot start with an empty one.
        "a union of a transformed transparent sphere and a box",
        "surface s0 diffuse 0.33 0.21 0.49 specpow 19.14 transp 0.48 index 1.8\n\
         surface s1 specpow 10.33\n\
         list\n  union sphere s0 0.91 0.96 -0.22 -1.83 transform 1.13 0 0 0 0.94 0 0 0 0.81 \
         -0.34 -0.45 0.1 box s1 1.61 -0.78 -1.05 2.37 -0.45 0.11 end\nend\n",
    ),
    (
        // The list's box clips its plane in the full search; from the
        // shadow cache the plane is tested whole: the cache's contents
        // show, as in the case above.
        "a plane clipped by its list's box, above another plane",
        "light 1 point 0 -3 6\nlist\n  plane 0 0 -1 0 0 1\n  sphere 0.6 0 0 0\nend\n\
         plane 0 0 -1.01 0 0 1\n",
    ),
    (
        "a union of a transparent sphere and a torus, rotated",
        "surface s1 transp 0.88 index 1.94\n\
         union sphere s1 1.25 -0.42 -0.94 -1.9 torus 0.98 0.11 -1.92 -0.74 -0.56 1 1 0 end \
         rotate 1 1 0 -68.31\n",
    ),
];

#[test]
fn reduced_disagreements_render_as_the_original() {
    let dir = fresh_dir("differential-reduced");
    let mut wrong = Vec::new();
    for (what, text) in REDUCED_DISAGREEMENTS {
        std::fs::write(dir.join("scene.ray"), text).expect("write");
        match compare_render(&dir, "scene.ray") {
            Some(0) => {}
            Some(n) => wrong.push(format!("{what}: {n} pixels differ")),
            None => wrong.push(format!("{what}: not rendered by both")),
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// A dump without its places (spans, file names), which a round trip
/// cannot keep.
fn model(dir: &Path, scene: &str) -> Value {
    let run = run_in(dir, &["check", "-q", "--dump", scene]);
    assert_eq!(run.status, 0, "{scene}: {}", run.stderr);
    let mut v: Value = serde_json::from_str(&run.stdout).expect("dump JSON");
    strip_places(&mut v);
    v
}

fn strip_places(v: &mut Value) {
    match v {
        Value::Object(map) => {
            // `span`, `end_span`, …: places in the file read.
            map.retain(|key, _| key != "file" && !key.ends_with("span"));
            map.values_mut().for_each(strip_places);
        }
        Value::Array(items) => items.iter_mut().for_each(strip_places),
        _ => {}
    }
}

#[test]
fn round_trips_keep_the_model_and_the_render() {
    let (dir, mut rng) = start(
        "differential-round-trips",
        &["round-trip-ray", "round-trip-glb"],
        3,
    );
    let mut unexplained = Vec::new();
    let n = cases(100);
    for i in 0..n {
        let g = valid(
            &mut rng,
            Kinds {
                textures: true,
                cpp: true,
            },
        );
        std::fs::write(dir.join("a.ray"), &g.text).expect("write");
        let to_ray = run_in(&dir, &["convert", "-q", "--force", "a.ray", "b.ray"]);
        assert_eq!(to_ray.status, 0, "convert a.ray b.ray: {}", to_ray.stderr);
        if model(&dir, "a.ray") != model(&dir, "b.ray") {
            let path = keep("round-trip-ray", i, &g);
            unexplained.push(format!("{}: .ray → .ray changed the model", path.display()));
        }
    }
    // .ray → .glb → .ray on what a glTF file carries exactly: the same
    // pixels as the scene it came from.
    for i in 0..n {
        let g = spheres(&mut rng);
        std::fs::write(dir.join("a.ray"), &g.text).expect("write");
        for (from, to) in [("a.ray", "a.glb"), ("a.glb", "c.ray")] {
            let run = run_in(&dir, &["convert", "-q", "--force", from, to]);
            assert_eq!(run.status, 0, "convert {from} {to}: {}", run.stderr);
        }
        for (scene, image) in [("a.ray", "a.mtv"), ("c.ray", "c.mtv")] {
            let run = run_in(
                &dir,
                &["render", "-q", "-R", "32", "32", "-O", image, scene],
            );
            assert_eq!(run.status, 0, "render {scene}: {}", run.stderr);
        }
        let (a, c) = (pixels(&dir.join("a.mtv")), pixels(&dir.join("c.mtv")));
        if a.is_none() || a != c {
            let path = keep("round-trip-glb", i, &g);
            let differ = match (a, c) {
                (Some(a), Some(c)) => a.chunks(3).zip(c.chunks(3)).filter(|(p, q)| p != q).count(),
                _ => usize::MAX,
            };
            unexplained.push(format!(
                "{}: .ray → .glb → .ray: {differ} pixels differ",
                path.display()
            ));
        }
    }
    assert_explained(&unexplained);
}
