//! The fuzz targets of rayshade's readers (issue 14 §1): one function per
//! front end, each taking the fuzzer's bytes and driving the library the
//! way the command line does (files in a scratch folder, the real file
//! loader), so that what a target finds is what a user would hit.
//!
//! A target must never panic, hang or allocate without bound on any input;
//! what it returns is of no interest. The AFL++ binary (`src/bin/afl.rs`)
//! and the in-process smoke runner (`src/bin/smoke.rs`) both call
//! [`TARGETS`]; [`guard`] holds the memory limit they share.

pub mod guard;
pub mod mutate;

use std::path::{Path, PathBuf};

use rayshade::converters::import::{read_mesh, ImportOptions};
use rayshade::converters::{self, ConvertOptions, Format};
use rayshade::lint::config::{build_settings, read_config, LintSettings, Overrides};
use rayshade::lint::{fix, lint_loaded};
use rayshade::load::{load_scene_with, LoadOptions};
use rayshade::syntax::preprocess::{preprocess, FsLoader, MemoryLoader, PreprocessOptions};

/// A fuzz target: its name (the folder of its seeds under `fuzz/corpus/`
/// and of its dictionary under `fuzz/dict/`) and its function.
pub struct Target {
    pub name: &'static str,
    pub run: fn(&[u8]),
    /// The folder of its seeds under `fuzz/corpus/` (the `.ray` readers
    /// share one).
    pub corpus: &'static str,
    /// The dictionary file under `fuzz/dict/`.
    pub dict: &'static str,
}

/// Every target, one per reader.
pub const TARGETS: &[Target] = &[
    Target {
        name: "ray",
        run: ray,
        corpus: "ray",
        dict: "ray.dict",
    },
    Target {
        name: "ray_raw",
        run: ray_raw,
        corpus: "ray",
        dict: "ray.dict",
    },
    Target {
        name: "includes",
        run: includes,
        corpus: "includes",
        dict: "ray.dict",
    },
    Target {
        name: "obj",
        run: obj,
        corpus: "obj",
        dict: "obj.dict",
    },
    Target {
        name: "mtl",
        run: mtl,
        corpus: "mtl",
        dict: "obj.dict",
    },
    Target {
        name: "gltf",
        run: gltf,
        corpus: "gltf",
        dict: "gltf.dict",
    },
    Target {
        name: "glb",
        run: glb,
        corpus: "glb",
        dict: "gltf.dict",
    },
    Target {
        name: "nff",
        run: nff,
        corpus: "nff",
        dict: "nff.dict",
    },
    Target {
        name: "heightfield",
        run: heightfield,
        corpus: "heightfield",
        dict: "numbers.dict",
    },
    Target {
        name: "mtv",
        run: mtv,
        corpus: "mtv",
        dict: "numbers.dict",
    },
    Target {
        name: "config",
        run: config,
        corpus: "config",
        dict: "config.dict",
    },
    Target {
        name: "lint",
        run: lint,
        corpus: "ray",
        dict: "ray.dict",
    },
    Target {
        name: "export",
        run: export,
        corpus: "ray",
        dict: "ray.dict",
    },
];

pub fn find_target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

/// The most triangles one object becomes in the export target: enough for
/// every primitive, small enough that each input is quick.
pub const EXPORT_TRIANGLE_CAP: usize = 2_000;

/// This process's scratch folder, emptied before each input (inputs name
/// files in it: includes, MTL libraries, buffers, images).
fn scratch() -> PathBuf {
    // In memory where there is a tmpfs: a file system round trip per input
    // would be most of the time.
    let shm = Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let dir = base.join(format!("rayshade-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::create_dir_all(&dir);
    dir
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        let _ = std::fs::create_dir_all(parent);
    }
    let _ = std::fs::write(&path, bytes);
    path
}

/// The files of an input that holds several: split at lines `@@ NAME`
/// (the first part is the main file). Names are kept inside the folder:
/// only letters, digits, `.`, `_` and `/` between names, no `..`.
pub fn split_files(data: &[u8], main: &str) -> Vec<(String, Vec<u8>)> {
    let mut files = vec![(main.to_string(), Vec::new())];
    for line in data.split_inclusive(|&b| b == b'\n') {
        if let Some(name) = line.strip_prefix(b"@@ ") {
            let name: String = String::from_utf8_lossy(name)
                .trim()
                .chars()
                .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '/'))
                .collect();
            let name = name.replace("..", "").trim_start_matches('/').to_string();
            if !name.is_empty() && !name.ends_with('/') {
                files.push((name, Vec::new()));
                continue;
            }
        }
        if let Some(last) = files.last_mut() {
            last.1.extend_from_slice(line);
        }
    }
    files
}

fn write_all(dir: &Path, files: &[(String, Vec<u8>)]) -> PathBuf {
    let mut main = None;
    for (name, bytes) in files {
        let path = write(dir, name, bytes);
        main.get_or_insert(path);
    }
    main.unwrap_or_else(|| dir.join("main"))
}

/// The files of an input (`@@ NAME` lines) in memory, read as the CLI
/// reads a scene; [`includes`] reads them from a folder.
fn load(data: &[u8], cpp: bool) -> Option<rayshade::load::Loaded> {
    let mut memory = MemoryLoader::new();
    for (name, bytes) in split_files(data, "scene.ray") {
        memory.insert(name, bytes);
    }
    let mut options = LoadOptions::default();
    options.preprocess.enabled = cpp;
    load_scene_with(Path::new("scene.ray"), &memory, &options).ok()
}

/// `rayshade check scene.ray`: the preprocessor, the parser, lowering.
pub fn ray(data: &[u8]) {
    load(data, true);
}

/// `rayshade check -u scene.ray`: no preprocessor, line markers only.
pub fn ray_raw(data: &[u8]) {
    load(data, false);
}

/// The preprocessor alone, on a tree of `#include`d files in a folder
/// (`@@ inc/a.h` lines start another file), with `-I inc`.
pub fn includes(data: &[u8]) {
    let dir = scratch();
    let main = write_all(&dir, &split_files(data, "main.ray"));
    let options = PreprocessOptions {
        include_dirs: vec![dir.join("inc")],
        ..PreprocessOptions::default()
    };
    let mut diags = rayshade::diagnostic::Diagnostics::new();
    let _ = preprocess(&main, &FsLoader, &options, &mut diags);
}

fn import(files: &[(String, Vec<u8>)], format: Format) {
    let dir = scratch();
    let main = write_all(&dir, files);
    let _ = read_mesh(&main, format, &ImportOptions::default());
}

/// An OBJ file (and the MTL libraries, images it names after `@@` lines).
pub fn obj(data: &[u8]) {
    import(&split_files(data, "mesh.obj"), Format::Obj);
}

/// An MTL library, read through a fixed OBJ that uses its materials.
pub fn mtl(data: &[u8]) {
    let mut files = split_files(data, "m.mtl");
    let obj = b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nvt 0 0\nvt 1 0\nvt 0 1\n\
        usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1 2 4\nusemtl red\nf 2 3 4\nusemtl m\nf 1 3 4\n";
    files.insert(0, ("mesh.obj".to_string(), obj.to_vec()));
    import(&files, Format::Obj);
}

/// A glTF JSON document (its buffers and images after `@@` lines).
pub fn gltf(data: &[u8]) {
    import(&split_files(data, "model.gltf"), Format::Gltf);
}

/// A GLB container, whole (no `@@` splitting: it is binary).
pub fn glb(data: &[u8]) {
    import(&[("model.glb".to_string(), data.to_vec())], Format::Glb);
}

/// An NFF file.
pub fn nff(data: &[u8]) {
    import(&[("scene.nff".to_string(), data.to_vec())], Format::Nff);
}

/// A height-field file, by the parser and by the export of a scene that
/// names it (which tessellates it, capped).
pub fn heightfield(data: &[u8]) {
    let _ = rayshade::proc::heightfield::parse(data);
    let dir = scratch();
    write(&dir, "h.hf", data);
    let main = write(&dir, "scene.ray", b"heightfield h.hf translate 0 0 1\n");
    let _ = converters::convert(
        &main,
        &dir.join("out.obj"),
        &export_options(),
        &LoadOptions::default(),
    );
}

/// An `.mtv` image, as an image texture reads it.
pub fn mtv(data: &[u8]) {
    let _ = rayshade::render::texture::image::parse_mtv(data);
}

/// A `rayshade.toml`: read, checked and turned into lint settings.
pub fn config(data: &[u8]) {
    let dir = scratch();
    let path = write(&dir, "rayshade.toml", data);
    match read_config(&path) {
        Ok(file) => {
            let _ = build_settings(Some(&file), &Overrides::default());
        }
        Err(failure) => {
            let _ = failure.diagnostics();
        }
    }
}

/// `rayshade lint --unsafe-fixes`: the rules on a parsed scene, then the
/// fixes applied and the result read again, to at most the CLI's passes.
pub fn lint(data: &[u8]) {
    let settings = LintSettings {
        // The first byte's low bit turns on the deep checks (tessellation).
        deep: data.first().is_some_and(|b| b & 1 == 1),
        ..LintSettings::default()
    };
    let mut text = String::from_utf8_lossy(data).into_owned();
    for _ in 0..=fix::MAX_PASSES {
        let Some(loaded) = load(text.as_bytes(), true) else {
            return;
        };
        let result = lint_loaded(loaded, &settings);
        let plan = fix::plan(
            result.diagnostics.as_slice(),
            &result.unit.map,
            fix::Level::Unsafe,
        );
        let Some(edits) = plan.get(Path::new("scene.ray")) else {
            return;
        };
        let new = fix::apply(&text, edits);
        if new == text {
            return;
        }
        text = new;
    }
}

/// `rayshade convert scene.ray out.glb` with a small triangle cap.
pub fn export(data: &[u8]) {
    let dir = scratch();
    let main = write_all(&dir, &split_files(data, "scene.ray"));
    let _ = converters::convert(
        &main,
        &dir.join("out.glb"),
        &export_options(),
        &LoadOptions::default(),
    );
}

/// `--max-triangles` [`EXPORT_TRIANGLE_CAP`], textures baked at 16².
fn export_options() -> ConvertOptions {
    let mut options = ConvertOptions::default();
    options.tolerance.max_triangles = EXPORT_TRIANGLE_CAP;
    options.bake_textures = Some(16);
    options
}
