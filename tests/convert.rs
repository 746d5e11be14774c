//! `rayshade convert` end to end: every corpus scene to .glb (checked by
//! the Khronos glTF-Validator) and .obj, both loaded by assimp; format
//! pairs; atomic output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rayshade::converters::{convert, ConvertOptions, ConvertOutcome};
use rayshade::diagnostic::Severity;
use rayshade::load::LoadOptions;
use rayshade::proc::tessellate::{Chord, Tolerance};

pub fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus")
}

pub fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tmp/convert");
    std::fs::create_dir_all(&d).expect("tests/tmp is writable");
    d.join(name)
}

/// Every `.ray` scene of the corpus (the `.def.ray` include files aside).
pub fn corpus_scenes() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["rayshade4-examples", "spd"] {
        let mut v: Vec<PathBuf> = std::fs::read_dir(corpus().join(dir))
            .expect("corpus")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|e| e == "ray")
                    && !p.to_string_lossy().ends_with(".def.ray")
            })
            .collect();
        v.sort();
        out.extend(v);
    }
    out
}

pub fn run(input: &Path, output: &Path) -> ConvertOutcome {
    convert(
        input,
        output,
        &ConvertOptions::default(),
        &load_options(input),
    )
}

/// A coarse tolerance (5 %, 60°) for the OBJ files of the corpus test:
/// OBJ expands instances, and at the default tolerance the SPD scenes
/// make files of gigabytes.
pub fn run_coarse(input: &Path, output: &Path) -> ConvertOutcome {
    let options = ConvertOptions {
        tolerance: Tolerance {
            chord: Chord::Relative(0.05),
            angle_degrees: 60.0,
            ..Tolerance::default()
        },
        ..ConvertOptions::default()
    };
    convert(input, output, &options, &load_options(input))
}

/// The load options the reference renders used (reference/README.md):
/// ashtray and stripe name their image with `-DIMAGEFILE=…`, pointing at
/// the stand-in `textures/testimage.mtv` (the original mandrill.rle is
/// not available).
pub fn load_options(scene: &Path) -> LoadOptions {
    let mut o = LoadOptions::default();
    let stem = scene.file_stem().unwrap_or_default().to_string_lossy();
    if stem == "ashtray" || stem == "stripe" {
        let image = corpus().join("rayshade4-examples/reference/textures/testimage.mtv");
        let rest = o
            .preprocess
            .apply_cpp_args(&format!("-DIMAGEFILE={}", image.display()));
        assert!(rest.is_empty());
    }
    o
}

pub fn errors(o: &ConvertOutcome) -> Vec<String> {
    o.diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| format!("{} {}", d.code.code, d.message))
        .collect()
}

#[test]
fn a_small_scene_converts_to_every_format() {
    let input = corpus().join("rayshade4-examples/boxball.ray");
    for ext in ["glb", "gltf", "obj"] {
        let out = tmp(&format!("boxball.{ext}"));
        let o = run(&input, &out);
        assert!(errors(&o).is_empty(), "{ext}: {:?}", errors(&o));
        let stats = o.stats.expect("written");
        assert!(stats.triangles > 0);
        assert!(out.exists());
    }
}

#[test]
fn unsupported_pairs_say_not_yet() {
    let input = corpus().join("rayshade4-examples/boxball.ray");
    // .ray → .ray is the writer's (tests/writer.rs); it is no refusal (a
    // new file: an existing .ray needs `force`, tests/safe_write.rs).
    let _ = std::fs::remove_file(tmp("again.ray"));
    let o = run(&input, &tmp("again.ray"));
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    assert!(tmp("again.ray").exists());
    // Meshes are read (tests/import.rs); NFF is read only.
    let o = run(&corpus().join("spd/teapot.obj"), &tmp("teapot.nff"));
    let e = errors(&o);
    assert!(e.len() == 1 && e[0].contains("read only"), "{e:?}");
    assert!(!tmp("teapot.nff").exists());
}

/// Where `.ci/run` installs the validator; `None` if it is not there.
fn validator_modules() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tmp/node/node_modules")
}

/// Runs `tests/SCRIPT` under node on `files`, with the node modules of
/// [`validator_modules`]; fails with `missing` unless `package` is there.
fn node_script(script: &str, package: &str, missing: &str, files: &[PathBuf]) -> Output {
    let modules = validator_modules();
    assert!(modules.join(package).exists(), "{missing}");
    Command::new("node")
        .arg(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests")
                .join(script),
        )
        .arg(&modules)
        .args(files)
        .output()
        .expect("node runs")
}

/// The validator's verdict per file: (file, errors, warnings, messages).
fn validate(files: &[PathBuf]) -> Vec<(String, i64, i64, Vec<String>)> {
    let out = node_script(
        "gltf_validate.js",
        "gltf-validator",
        "the glTF validator is not installed: run `npm install --prefix tests/tmp/node gltf-validator` (.ci/run does)",
        files,
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("validator JSON");
            (
                v["file"].as_str().unwrap_or("").to_string(),
                v["errors"].as_i64().unwrap_or(-1),
                v["warnings"].as_i64().unwrap_or(-1),
                v["messages"]
                    .as_array()
                    .map(|a| {
                        a.iter()
                            .map(|m| m.as_str().unwrap_or("").to_string())
                            .collect()
                    })
                    .unwrap_or_default(),
            )
        })
        .collect()
}

/// What `gltf-transform dedup` + `prune` (npm `@gltf-transform/cli`,
/// through `tests/gltf_transform.js`) save on each file: a failure for
/// each file where it is `limit` (a fraction) or more, that is, where the
/// writer stored duplicates or unused data.
pub fn dedup_prune_savings(files: &[PathBuf], limit: f64) -> Vec<String> {
    let out = node_script(
        "gltf_transform.js",
        "@gltf-transform/functions",
        "gltf-transform is not installed: run `npm install --prefix tests/tmp/node @gltf-transform/cli` (.ci/run does)",
        files,
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("gltf_transform.js JSON"))
        .collect();
    let mut failures = Vec::new();
    if !out.status.success() || lines.len() != files.len() {
        failures.push(format!(
            "gltf_transform.js failed: {lines:?} {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    for v in lines {
        let (bytes, after) = (
            v["bytes"].as_f64().unwrap_or(0.0),
            v["after"].as_f64().unwrap_or(0.0),
        );
        let saved = (bytes - after) / bytes.max(1.0);
        if saved >= limit {
            failures.push(format!(
                "{}: gltf-transform dedup + prune save {:.1} % ({bytes} → {after} bytes)",
                v["file"],
                saved * 100.0
            ));
        }
    }
    failures
}

/// `assimp info` loads the file (exit 0, and it reports some meshes).
fn assimp_loads(file: &Path) -> Result<(), String> {
    let out = Command::new("assimp")
        .arg("info")
        .arg(file)
        .output()
        .map_err(|e| format!("assimp (Debian assimp-utils) is not installed: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() || !text.contains("Meshes:") {
        return Err(format!(
            "{}: assimp failed: {}{}",
            file.display(),
            text,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(())
}

#[test]
fn the_whole_corpus_converts_validates_and_loads() {
    let mut glbs = Vec::new();
    let mut table = String::from(
        "scene\ttriangles\tstored triangles\tnodes\tmeshes\tmaterials\tglb bytes\tcoarse obj bytes\n",
    );
    let mut failures = Vec::new();
    let scenes = corpus_scenes();
    assert_eq!(scenes.len(), 25, "12 examples and 13 SPD scenes");
    for scene in scenes {
        let stem = scene.file_stem().unwrap().to_string_lossy().into_owned();
        let glb = tmp(&format!("corpus-{stem}.glb"));
        let o = run(&scene, &glb);
        if !errors(&o).is_empty() || o.stats.is_none() {
            failures.push(format!("{stem}: {:?}", errors(&o)));
            continue;
        }
        let s = o.stats.unwrap();
        let obj = tmp(&format!("corpus-{stem}.obj"));
        let oo = run_coarse(&scene, &obj);
        let obj_bytes = oo.stats.as_ref().map(|s| s.bytes).unwrap_or(0);
        if let Err(e) = assimp_loads(&glb) {
            failures.push(e);
        }
        if let Err(e) = assimp_loads(&obj) {
            failures.push(e);
        }
        table += &format!(
            "{stem}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n",
            s.triangles, s.stored_triangles, s.nodes, s.meshes, s.materials, s.bytes, obj_bytes
        );
        glbs.push(glb);
    }
    std::fs::write(tmp("corpus.tsv"), &table).expect("write table");
    for (file, e, w, messages) in validate(&glbs) {
        // UNUSED_OBJECT is an info: a written accessor nothing reads.
        let unused = messages.iter().any(|m| m.contains("UNUSED_OBJECT"));
        if e != 0 || w != 0 || unused {
            failures.push(format!("{file}: {e} errors, {w} warnings: {messages:#?}"));
        }
    }
    failures.extend(dedup_prune_savings(&glbs, 0.05));
    assert!(failures.is_empty(), "{failures:#?}");
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/in/export")
        .join(name)
}

fn gltf_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("written")).expect("JSON")
}

#[test]
fn fixtures_validate() {
    let mut files = Vec::new();
    for name in [
        "instances",
        "transforms",
        "empty",
        "square-cup",
        "box-minus-union",
        "deep",
    ] {
        let out = tmp(&format!("fixture-{name}.glb"));
        let o = run(&fixture(&format!("{name}.ray")), &out);
        assert!(errors(&o).is_empty(), "{name}: {:?}", errors(&o));
        files.push(out);
    }
    for (file, e, w, messages) in validate(&files) {
        assert!(e == 0 && w == 0, "{file}: {messages:#?}");
    }
}

#[test]
fn a_named_object_is_one_mesh_referenced_by_many_nodes() {
    let out = tmp("instances.gltf");
    let o = run(&fixture("instances.ray"), &out);
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    let json = gltf_json(&out);
    let nodes = json["nodes"].as_array().unwrap();
    let named: Vec<_> = nodes.iter().filter(|n| n["name"] == "thing").collect();
    assert_eq!(
        named.len(),
        4,
        "one node per instance, named after the object"
    );
    let mut meshes: Vec<u64> = nodes.iter().filter_map(|n| n["mesh"].as_u64()).collect();
    meshes.sort();
    meshes.dedup();
    // The list's merged primitives: one mesh for the three plain instances,
    // one for the red instance (another material).
    assert_eq!(json["meshes"].as_array().unwrap().len(), 2);
    assert_eq!(meshes.len(), 2);
}

#[test]
fn shear_is_baked_and_far_geometry_recentred() {
    let out = tmp("transforms.gltf");
    let o = run(&fixture("transforms.ray"), &out);
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    let json = gltf_json(&out);
    // No node holds a matrix (TRS only), and the far box sits in a node
    // translated by about a million while its positions stay small.
    let nodes = json["nodes"].as_array().unwrap();
    assert!(nodes.iter().all(|n| n.get("matrix").is_none()));
    let far = nodes
        .iter()
        .find(|n| n["translation"][0].as_f64().unwrap_or(0.0) > 999_999.0)
        .expect("a recentred node");
    let mesh = far["mesh"].as_u64().expect("with a mesh") as usize;
    let pos = json["meshes"][mesh]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    let max = json["accessors"][pos]["max"][0].as_f64().unwrap();
    assert!(max.abs() < 10.0, "{max}");
}

#[test]
fn height_fields_leave_out_missing_samples() {
    // 3 × 3 samples, the centre one missing: every cell touches it.
    let n = 3i32;
    let mut bytes = n.to_le_bytes().to_vec();
    for k in 0..9 {
        let h: f32 = if k == 4 { -1000.0 } else { 0.1 * k as f32 };
        bytes.extend(h.to_le_bytes());
    }
    let hf = tmp("hole.hf");
    std::fs::write(&hf, &bytes).unwrap();
    let scene = tmp("hole.ray");
    std::fs::write(&scene, format!("heightfield {}\n", hf.display())).unwrap();
    let loaded = rayshade::load::load_scene(&scene, &LoadOptions::default()).unwrap();
    let mut d = rayshade::diagnostic::Diagnostics::new();
    let ms = rayshade::converters::mesh_scene(&loaded.scene, &ConvertOptions::default(), &mut d);
    // 8 triangles in 4 cells; those with the centre as a corner go: of each
    // cell's two triangles, the one without it stays only if it avoids
    // (1, 1): cells (0,0) and (1,1) keep one each.
    assert_eq!(ms.stored_triangles(), 2);
    assert!(d
        .iter()
        .any(|x| x.code == rayshade::diagnostic::codes::NOT_CARRIED_OVER
            && x.message.contains("1 height field samples")));
    let out = tmp("hole.glb");
    let o = run(&scene, &out);
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    for (file, e, w, m) in validate(&[out]) {
        assert!(e == 0 && w == 0, "{file}: {m:#?}");
    }
}

#[test]
fn textures_bake_to_png() {
    let input = corpus().join("rayshade4-examples/solids.ray");
    let options = ConvertOptions {
        bake_textures: Some(64),
        ..ConvertOptions::default()
    };
    let out = tmp("solids-baked.glb");
    let o = convert(&input, &out, &options, &LoadOptions::default());
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    assert!(
        !o.diagnostics
            .iter()
            .any(|d| d.code == rayshade::diagnostic::codes::TEXTURE_DROPPED),
        "marble and checker bake"
    );
    for (file, e, w, m) in validate(std::slice::from_ref(&out)) {
        assert!(e == 0 && w == 0, "{file}: {m:#?}");
    }
    // The OBJ gets the image beside it, named in the MTL.
    let obj = tmp("solids-baked.obj");
    let o = convert(&input, &obj, &options, &LoadOptions::default());
    assert!(errors(&o).is_empty());
    let mtl = std::fs::read_to_string(tmp("solids-baked.mtl")).unwrap();
    let png_name = mtl
        .lines()
        .find_map(|l| l.strip_prefix("map_Kd "))
        .expect("a baked map");
    let png = std::fs::read(tmp(png_name)).expect("the image");
    assert_eq!(&png[1..4], b"PNG");
    assert!(assimp_loads(&obj).is_ok());
    // Without baking (--no-bake) the same textures are dropped, each named.
    let plain = ConvertOptions {
        bake_textures: None,
        ..ConvertOptions::default()
    };
    // The glTF and the OBJ writers name them: both back ends find the textures in
    // the mesh scene, the scene's object graph being freed before writing.
    for output in ["solids-plain.glb", "solids-plain.obj"] {
        let o = convert(&input, &tmp(output), &plain, &LoadOptions::default());
        let dropped: Vec<_> = o
            .diagnostics
            .iter()
            .filter(|d| d.code == rayshade::diagnostic::codes::TEXTURE_DROPPED)
            .map(|d| d.message.clone())
            .collect();
        assert_eq!(dropped.len(), 2, "{output}: {dropped:?}");
        assert!(
            dropped[0].contains("`marble`") && dropped[1].contains("`checker`"),
            "{output}: {dropped:?}"
        );
    }
}

#[test]
fn checker_baking_shows_both_surfaces() {
    use rayshade::proc::bake::bake;
    use rayshade::render::texture::bake::BakeTextures;
    use rayshade::scene::transform::Xform;
    let scene_path = tmp("checker.ray");
    std::fs::write(
        &scene_path,
        "surface red diffuse 1 0 0\nsurface blue diffuse 0 0 1\nplane red 0 0 0 0 0 1 texture checker blue\n",
    )
    .unwrap();
    let loaded = rayshade::load::load_scene(&scene_path, &LoadOptions::default()).unwrap();
    let scene = &loaded.scene;
    let id = scene.world[0];
    let kind = &scene.node(id).kind;
    let mut t = rayshade::proc::tessellate::tessellate(
        kind,
        &Tolerance::default(),
        &rayshade::proc::tessellate::Context {
            scale: 1.0,
            plane_cut: Some(rayshade::proc::tessellate::PlaneCut {
                bounds: rayshade::proc::mesh::Aabb {
                    min: glam::DVec3::splat(-2.0),
                    max: glam::DVec3::splat(2.0),
                },
                eye: None,
            }),
            source: rayshade::proc::mesh::Provenance {
                node: id,
                material: 0,
            },
        },
    )
    .unwrap();
    let surface = scene.surface(scene.node(id).surface.surface().unwrap());
    let mut textures = BakeTextures::new(scene);
    textures.node_textures(scene, id).unwrap();
    assert!(textures.prepare_primitive(scene, id));
    let img = bake(
        scene,
        id,
        &mut t.mesh,
        &Xform::IDENTITY,
        &[(id, Xform::IDENTITY)],
        surface,
        16,
        &textures,
        0.0,
    )
    .unwrap();
    let reds = img
        .rgba
        .chunks(4)
        .filter(|p| p[0] > 200 && p[2] < 50)
        .count();
    let blues = img
        .rgba
        .chunks(4)
        .filter(|p| p[2] > 200 && p[0] < 50)
        .count();
    // A square of side ≈ 4.4 over unit checks: both colours, about equally.
    assert!(reds > 60 && blues > 60, "{reds} {blues}");
}

/// The summary counts in words a reader expects: `1 node`, `1 mesh`, never
/// `1 nodes`.
#[test]
fn the_summary_counts_in_singular_and_plural() {
    let dir = crate::common::fresh_dir("convert-summary");
    std::fs::write(dir.join("one.ray"), "sphere 1 0 0 0\n").expect("write scene");
    let r = crate::common::run_in(&dir, &["convert", "one.ray", "one.glb"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains("1 node, 1 mesh, 1 material,"),
        "summary: {}",
        r.stderr
    );
    std::fs::write(
        dir.join("two.ray"),
        "surface a diffuse 1 0 0\nsurface b diffuse 0 1 0\nsphere a 1 0 0 0\nbox b 2 2 2 3 3 3\n",
    )
    .expect("write scene");
    let r = crate::common::run_in(&dir, &["convert", "two.ray", "two.glb"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains(" meshes, 2 materials,"),
        "summary: {}",
        r.stderr
    );
}
