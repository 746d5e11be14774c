//! Scenes whose image textures' files are missing (the examples' ashtray
//! and stripe name `/usr/u/utah/img/mandrill.rle`): `convert` and `verify`,
//! which do not use image textures, warn (RS060 with its place and what to
//! do) and go on without the texture; `render` stops, as the reference
//! does.

use std::path::{Path, PathBuf};

use crate::common::{corpus, fresh_dir, root, run_in};

fn examples() -> PathBuf {
    corpus().join("rayshade4-examples")
}

/// The text without its white space: miette wraps help lines (paths too)
/// at the terminal width.
fn squashed(s: &str) -> String {
    s.split_whitespace().collect()
}

fn count(haystack: &str, needle: &str) -> usize {
    haystack.matches(needle).count()
}

#[test]
fn verify_goes_on_without_a_missing_image() {
    let dir = fresh_dir("missing-images-verify");
    let scene = examples().join("ashtray.ray");
    let r = run_in(
        &dir,
        &[
            "verify",
            "-R",
            "16",
            "16",
            "-O",
            "heat.png",
            scene.to_str().expect("utf-8 path"),
        ],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(dir.join("heat.png").is_file(), "the heat map is written");
    assert!(r.stdout.contains("PSNR"), "{}", r.stdout);
    let err = squashed(&r.stderr);
    assert_eq!(count(&r.stderr, "RS060"), 1, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("⚠ cannot find image file `/usr/u/utah/img/mandrill.rle`"),
        "a warning: {}",
        r.stderr
    );
    assert!(
        r.stderr.contains("ashtray.ray:17:16"),
        "located: {}",
        r.stderr
    );
    for said in [
        "nothingisatthisabsolutepath",
        "pointitatthefilewith`--defineIMAGEFILE=PATH`",
        "`verify`goeson:itleavestexturesoutofbothrenders",
    ] {
        assert!(err.contains(said), "help says {said}: {}", r.stderr);
    }
}

#[test]
fn convert_goes_on_without_a_missing_image() {
    let dir = fresh_dir("missing-images-convert");
    // stripe.ray → .glb, from another folder.
    let stripe = examples().join("stripe.ray");
    let r = run_in(
        &dir,
        &["convert", stripe.to_str().expect("utf-8 path"), "x.glb"],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(dir.join("x.glb").is_file());
    assert_eq!(count(&r.stderr, "RS060"), 1, "{}", r.stderr);
    assert!(r.stderr.contains("stripe.ray:22:3"), "{}", r.stderr);
    assert!(
        squashed(&r.stderr).contains("`convert`goesonwithoutthistexture"),
        "{}",
        r.stderr
    );
    // The stripe texture is baked without the image, which is not
    // reported a second time (RS906).
    assert_eq!(count(&r.stderr, "RS906"), 0, "{}", r.stderr);
    let glb = std::fs::read(dir.join("x.glb")).expect("written");
    let json = String::from_utf8_lossy(&glb);
    for kept in [
        r#""textures_baked":["stripe"]"#,
        r#""textures_dropped":["image"]"#,
    ] {
        assert!(json.contains(kept), "{kept}");
    }
    // ashtray.ray → .obj, from the examples' folder with a relative name.
    let out = dir.join("x.obj");
    let r = run_in(
        &examples(),
        &["convert", "ashtray.ray", out.to_str().expect("utf-8 path")],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(out.is_file() && dir.join("x.mtl").is_file());
    assert_eq!(count(&r.stderr, "RS060"), 1, "{}", r.stderr);
    assert!(!r.stderr.contains("()"), "no empty folder: {}", r.stderr);
    // To .ray, the texture is written as it was.
    let r = run_in(
        &dir,
        &["convert", stripe.to_str().expect("utf-8 path"), "x.ray"],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    let written = std::fs::read_to_string(dir.join("x.ray")).expect("written");
    assert!(
        written.contains("/usr/u/utah/img/mandrill.rle"),
        "{written}"
    );
    assert!(
        squashed(&r.stderr).contains("writesthetexture'sfilenameasitis"),
        "{}",
        r.stderr
    );
}

/// `check --format json`'s RS060 help for the fixture, run in `dir` on
/// `scene`.
fn missing_image_help(dir: &Path, scene: &str) -> String {
    let r = run_in(dir, &["check", "--format", "json", scene]);
    assert_eq!(r.status, 0, "a warning only: {}", r.stderr);
    let json: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let found: Vec<&serde_json::Value> = json
        .as_array()
        .expect("an array")
        .iter()
        .filter(|d| d["code"] == "RS060")
        .collect();
    assert_eq!(found.len(), 1, "{}", r.stdout);
    assert_eq!(found[0]["severity"], "warning");
    assert_eq!(
        (&found[0]["line"], &found[0]["column"]),
        (&8.into(), &16.into())
    );
    found[0]["help"].as_str().expect("a help").to_string()
}

#[test]
fn the_help_names_the_folders_it_looked_in() {
    let folder = root().join("tests/in/export");
    let absolute = std::path::absolute(&folder).expect("absolute");
    let absolute = absolute.display();
    // A relative scene name in its own folder: one place, named.
    let help = missing_image_help(&folder, "missing-image.ray");
    assert_eq!(
        help,
        format!(
            "looked in the working directory ({absolute}, the scene's folder), where the reference looks; put the file there or correct the name"
        )
    );
    // From elsewhere: both places.
    let elsewhere = fresh_dir("missing-images-help");
    let scene = folder.join("missing-image.ray");
    let help = missing_image_help(&elsewhere, scene.to_str().expect("utf-8 path"));
    let elsewhere = std::path::absolute(&elsewhere).expect("absolute");
    assert_eq!(
        help,
        format!(
            "looked in the working directory ({}), where the reference looks, and in the scene's folder ({absolute}); put the file in one of them or correct the name",
            elsewhere.display()
        )
    );
}

#[test]
fn render_stops_on_a_missing_image_as_the_reference_does() {
    let folder = root().join("tests/in/export");
    let dir = fresh_dir("missing-images-render");
    let out = dir.join("out.png");
    let r = run_in(
        &folder,
        &[
            "render",
            "-R",
            "8",
            "8",
            "-O",
            out.to_str().expect("utf-8 path"),
            "missing-image.ray",
        ],
    );
    assert_eq!(r.status, 1, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("× cannot find image file `no-such-picture.mtv`"),
        "an error: {}",
        r.stderr
    );
    assert!(!out.exists(), "nothing written");
    // The original program, where it is built: it stops too ("Cannot open
    // image file"), with exit status 1 and no image.
    let anchor = root().join("../shared/anchor/rayshade");
    if anchor.is_file() {
        let mtv = dir.join("anchor.mtv");
        let o = std::process::Command::new(&anchor)
            .args(["-u", "-q", "-R", "8", "8", "-O"])
            .arg(&mtv)
            .arg("missing-image.ray")
            .current_dir(&folder)
            .output()
            .expect("the original runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains("Cannot open image file"), "{err}");
        assert!(!mtv.exists());
    }
}
