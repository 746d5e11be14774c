//! Golden outputs of the back ends: what the glTF (its JSON; the binary
//! buffer is left out, its length is in the JSON), OBJ + MTL and `.ray`
//! writers make of a handful of corpus scenes, committed in
//! `tests/golden/` so that a change in a writer shows as a diff to review.
//! `RAYSHADE_BLESS=1 cargo test --release --test main golden` rewrites
//! them.
//!
//! The scenes: `csg` (CSG of named objects, three lights), `coin` (an
//! animated instance, a named surface), `balls` (point lights, a bump
//! texture, surfaces), `mtv` (instances of one object under transforms,
//! glass, a baked checker), `solids` (an extended light, baked marble and
//! checker textures). Tessellation is coarse (5 %, 45°) to keep each file
//! small; the version, which the files name, is replaced by `<version>`.

use std::path::{Path, PathBuf};

use rayshade::converters::{convert, ConvertOptions};
use rayshade::load::LoadOptions;
use rayshade::proc::tessellate::{Chord, Tolerance};

use super::common::{assert_snapshot, corpus, fresh_dir, root};

/// The corpus scenes, by name in `rayshade4-examples`.
const SCENES: &[&str] = &["csg", "coin", "balls", "mtv", "solids"];

/// What every golden conversion is asked for: coarse, small baked images.
fn options() -> ConvertOptions {
    ConvertOptions {
        tolerance: Tolerance {
            chord: Chord::Relative(0.05),
            angle_degrees: 45.0,
            ..Tolerance::default()
        },
        bake_textures: Some(16),
        ..ConvertOptions::default()
    }
}

/// A fresh folder for one writer's outputs.
fn out_dir(writer: &str) -> PathBuf {
    fresh_dir(&format!("golden-{writer}"))
}

/// Converts the corpus scene `name` to `output`, with no error.
fn convert_scene(name: &str, output: &Path) {
    let input = corpus().join(format!("rayshade4-examples/{name}.ray"));
    let o = convert(&input, output, &options(), &LoadOptions::default());
    let errors = super::convert::errors(&o);
    assert!(
        errors.is_empty(),
        "{name} → {}: {errors:?}",
        output.display()
    );
    assert!(o.stats.is_some(), "{name}: nothing written");
}

/// A written file as text with what differs between runs and machines
/// replaced: the version, the folders the files were read from and
/// written to.
fn stable_text(path: &Path, dirs: &[&Path]) -> String {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut text = text.replace(
        &format!("rayshade {}", env!("CARGO_PKG_VERSION")),
        "rayshade <version>",
    );
    for dir in dirs {
        text = text.replace(&dir.display().to_string(), "<dir>");
    }
    text
}

/// Converts every scene to `.{ext}` and compares the files written, by
/// their extensions, with their snapshots (`{scene}.{snapshot}`); `check`
/// is asked first about the main file's text.
fn compare_writer(ext: &str, written: &[(&str, &str)], check: impl Fn(&str, &str)) {
    let dir = out_dir(ext);
    for name in SCENES {
        convert_scene(name, &dir.join(format!("{name}.{ext}")));
        for (i, (file_ext, snapshot)) in written.iter().enumerate() {
            let text = stable_text(&dir.join(format!("{name}.{file_ext}")), &[&dir, &corpus()]);
            if i == 0 {
                check(name, &text);
            }
            assert_snapshot(&format!("tests/golden/{name}.{snapshot}"), &text);
        }
    }
}

#[test]
fn golden_gltf_json() {
    compare_writer("gltf", &[("gltf", "gltf.json")], |name, json| {
        // The buffer is beside it (not embedded): the JSON alone is
        // compared, and it is JSON.
        let value: serde_json::Value = serde_json::from_str(json).expect("the .gltf is JSON");
        assert_eq!(
            value["buffers"][0]["uri"],
            format!("{name}.bin"),
            "{name}: the binary data is in the .bin beside it"
        );
    });
}

#[test]
fn golden_obj_and_mtl() {
    compare_writer("obj", &[("obj", "obj"), ("mtl", "mtl")], |name, obj| {
        assert!(
            obj.lines().any(|l| l == format!("mtllib {name}.mtl")),
            "{name}: the OBJ names its MTL"
        );
    });
}

#[test]
fn golden_ray_writer() {
    compare_writer("ray", &[("ray", "ray")], |name, ray| {
        assert!(!ray.is_empty(), "{name}: an empty .ray");
    });
}

/// The snapshots are there and each is small enough to review in a diff.
#[test]
fn golden_files_are_small() {
    for name in SCENES {
        for ext in ["gltf.json", "obj", "mtl", "ray"] {
            let path = root().join(format!("tests/golden/{name}.{ext}"));
            let len = std::fs::metadata(&path)
                .unwrap_or_else(|e| panic!("{}: {e}; bless the goldens", path.display()))
                .len();
            assert!(
                len < 200_000,
                "{}: {len} bytes; cut the scene",
                path.display()
            );
        }
    }
}
