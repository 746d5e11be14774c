//! Exports as solids (issue 13): every closed primitive and CSG result is
//! watertight as written, for real clients (trimesh and manifold3d, in the
//! venv `.ci/run` makes, through `tests/solids_clients.py`); the issue's
//! chess-piece operand is welded and evaluated; the OBJ writer shares
//! positions, writes an `o` per object, streams, and warns when expanding
//! instances makes it large.

use std::path::{Path, PathBuf};
use std::process::Command;

use rayshade::converters::{convert, mesh_scene, ConvertOptions};
use rayshade::diagnostic::{codes, Diagnostics};
use rayshade::load::{load_scene, LoadOptions};
use rayshade::proc::tessellate::{Chord, Tolerance};
use rayshade::scene::transform::Xform;
use rayshade::scene::{NodeId, NodeKind, Scene};

use crate::convert::{corpus, errors, load_options};

use std::f64::consts::PI;

pub(crate) fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/in/solids")
        .join(name)
}

pub(crate) fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tmp/solids");
    std::fs::create_dir_all(&d).expect("tests/tmp is writable");
    d.join(name)
}

/// The fixtures and their analytic volumes (the formulas are in each
/// file's comment); `None`: no closed form (a blob).
pub(crate) fn fixtures() -> Vec<(&'static str, Option<f64>)> {
    let sphere = |r: f64| 4.0 / 3.0 * PI * r * r * r;
    let torus = |big: f64, r: f64| 2.0 * PI * PI * big * r * r;
    vec![
        ("sphere", Some(sphere(1.5))),
        ("ellipsoid", Some(2.0 * sphere(1.0))),
        ("box", Some(48.0 + 1.0)),
        ("torus", Some(torus(2.0, 0.5))),
        ("blob", None),
        ("box-minus-sphere", Some(64.0 - sphere(1.0))),
        ("hemisphere", Some(sphere(1.0) / 2.0)),
        ("two-spheres", Some(2.0 * sphere(1.0) - 5.0 * PI / 12.0)),
        ("half-torus", Some(torus(2.0, 0.5) / 2.0)),
        ("chess-piece", Some(chess_piece_volume())),
        ("instances", Some(9.0 * (1.0 - PI / 48.0))),
        ("two-surfaces", Some(8.0 - PI / 6.0)),
    ]
}

/// Half of a cylinder of radius 25, height 4, and a frustum from radius
/// 25 to 22 over 11.
fn chess_piece_volume() -> f64 {
    let cylinder = PI * 25.0 * 25.0 * 4.0;
    let frustum = PI * 11.0 / 3.0 * (25.0 * 25.0 + 25.0 * 22.0 + 22.0 * 22.0);
    (cylinder + frustum) / 2.0
}

fn xform(scene: &Scene, id: NodeId) -> Xform {
    Xform::compose(&scene.node(id).transforms, &scene.exprs, 0.0, 0.0).expect("transforms")
}

/// The analytic volume of a scene made only of spheres, boxes and tori
/// (each under its transforms); `None` when it has anything else.
pub(crate) fn closed_volume(scene: &Scene) -> Option<f64> {
    fn go(scene: &Scene, id: NodeId, parent: &Xform) -> Option<f64> {
        let x = xform(scene, id).then(parent);
        let det = x.fwd.determinant().abs();
        match &scene.node(id).kind {
            NodeKind::Sphere { radius, .. } => Some(4.0 / 3.0 * PI * radius.powi(3) * det),
            NodeKind::Box { corner1, corner2 } => {
                Some((*corner2 - *corner1).abs().element_product() * det)
            }
            NodeKind::Torus { major, minor, .. } => {
                Some(2.0 * PI * PI * major * minor * minor * det)
            }
            NodeKind::Aggregate(a) if !a.kind.is_csg() => {
                a.children.iter().map(|&c| go(scene, c, &x)).sum()
            }
            NodeKind::Instance { object } => go(scene, scene.object(*object).root, &x),
            _ => None,
        }
    }
    scene
        .world
        .iter()
        .map(|&w| go(scene, w, &Xform::IDENTITY))
        .sum()
}

pub(crate) fn load(path: &Path) -> Scene {
    load_scene(path, &load_options(path)).expect("reads").scene
}

/// Whether the scene has a CSG aggregate.
pub(crate) fn has_csg(scene: &Scene) -> bool {
    scene
        .nodes
        .iter()
        .any(|n| matches!(&n.kind, NodeKind::Aggregate(a) if a.kind.is_csg()))
}

/// Converts, requiring no errors and no rejected CSG operand.
fn export(input: &Path, output: &Path) {
    export_with(input, output, &ConvertOptions::default());
}

/// [`export`] with these options; returns the diagnostics.
pub(crate) fn export_with(input: &Path, output: &Path, options: &ConvertOptions) -> Diagnostics {
    let o = convert(input, output, options, &load_options(input));
    assert!(
        errors(&o).is_empty(),
        "{}: {:?}",
        input.display(),
        errors(&o)
    );
    let rejected: Vec<String> = o
        .diagnostics
        .iter()
        .filter(|d| d.code == codes::CSG_OPERAND_REJECTED)
        .map(|d| d.message.clone())
        .collect();
    assert!(rejected.is_empty(), "{}: {rejected:?}", input.display());
    assert!(o.stats.is_some(), "{}: written", input.display());
    o.diagnostics
}

/// Runs tests/solids_clients.py on the checks; fails with the failing
/// lines.
pub(crate) fn run_clients(python: &Path, checks: &[serde_json::Value], manifest: &Path) {
    std::fs::write(manifest, serde_json::to_string_pretty(checks).unwrap()).unwrap();
    let out = Command::new(python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/solids_clients.py"))
        .arg(manifest)
        .output()
        .expect("python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let failures: Vec<&str> = stdout
        .lines()
        .filter(|l| !l.contains("\"problems\": []"))
        .collect();
    assert!(
        out.status.success() && failures.is_empty() && stdout.lines().count() >= checks.len(),
        "{failures:#?}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The venv's Python (`.ci/run` makes it with trimesh and manifold3d).
fn venv_python() -> PathBuf {
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tmp/venv/bin/python");
    assert!(
        python.exists(),
        "the Python venv with trimesh and manifold3d is not there: run .ci/run (it makes tests/tmp/venv)"
    );
    python
}

#[test]
fn closed_exports_are_solids_to_trimesh_and_manifold3d() {
    let mut checks = Vec::new();
    for (name, volume) in fixtures() {
        let input = fixture(&format!("{name}.ray"));
        for ext in ["obj", "glb"] {
            let out = tmp(&format!("{name}.{ext}"));
            export(&input, &out);
            // OBJ faces share their positions, so trimesh sees a closed
            // mesh as it loads it, as long as one `usemtl` covers it
            // (trimesh splits the faces at each one). A smooth glTF mesh
            // without uvs has one vertex per position too.
            let smooth = ["sphere", "ellipsoid", "torus", "blob"].contains(&name);
            let as_loaded = match ext {
                "obj" => name != "two-surfaces",
                _ => smooth,
            };
            checks.push(serde_json::json!({
                "file": out, "volume": volume, "meshes": null, "as_loaded": as_loaded,
            }));
        }
    }
    // Corpus scenes made only of closed solids, whole; OBJ only where the
    // expanded file stays small (shells is 5,761 spheres).
    for (scene, obj) in [
        ("rayshade4-examples/planet.ray", true),
        ("spd/shells.ray", false),
    ] {
        let input = corpus().join(scene);
        let volume = closed_volume(&load(&input)).expect("only spheres, boxes and tori");
        let stem = input.file_stem().unwrap().to_string_lossy().into_owned();
        for ext in ["glb", "obj"].into_iter().filter(|e| *e == "glb" || obj) {
            let out = tmp(&format!("corpus-{stem}.{ext}"));
            export(&input, &out);
            checks.push(serde_json::json!({
                "file": out, "volume": volume, "meshes": null, "as_loaded": false,
            }));
        }
    }
    // Every CSG result of the corpus, each on its own.
    let mut csg_scenes = 0;
    for input in crate::convert::corpus_scenes() {
        if !has_csg(&load(&input)) {
            continue;
        }
        csg_scenes += 1;
        let stem = input.file_stem().unwrap().to_string_lossy().into_owned();
        let out = tmp(&format!("corpus-csg-{stem}.glb"));
        export(&input, &out);
        checks.push(serde_json::json!({
            "file": out, "volume": null, "meshes": ["union", "intersect", "difference"],
            "as_loaded": false,
        }));
    }
    assert!(csg_scenes >= 5, "the corpus has CSG in {csg_scenes} scenes");
    run_clients(&venv_python(), &checks, &tmp("manifest.json"));
}

#[test]
fn the_issues_chess_piece_operand_is_welded_and_evaluated() {
    let input = fixture("chess-piece.ray");
    let scene = load(&input);
    let mut diags = Diagnostics::new();
    let ms = mesh_scene(&scene, &ConvertOptions::default(), &mut diags);
    let rejected: Vec<_> = diags
        .iter()
        .filter(|d| d.code == codes::CSG_OPERAND_REJECTED)
        .map(|d| d.message.clone())
        .collect();
    assert!(rejected.is_empty(), "{rejected:?}");
    assert_eq!(ms.csg.len(), 1);
    let record = &ms.csg[0];
    assert!(record.evaluated);
    // The list is one closed shell once welded, with no open edges.
    assert_eq!(record.operands[0].shells, 1);
    assert_eq!(record.operands[0].edges.boundary, 0);
    let v = chess_piece_volume();
    assert!(
        (record.volume - v).abs() < 0.01 * v,
        "{} against {v}",
        record.volume
    );
    // What is written is the result, not the operands.
    let result = ms.nodes.iter().find(|n| n.label == "difference").unwrap();
    assert!(!result.csg_unevaluated);
}

#[test]
fn welding_joins_seams_within_the_tolerance_only() {
    use glam::{DVec2, DVec3};
    use rayshade::proc::mesh::{Mesh, Provenance};
    let mut m = Mesh::with_source(Provenance {
        node: NodeId(0),
        material: 0,
    });
    // Two triangles sharing an edge whose ends differ by 1e-14 in one
    // copy, and a third vertex 1e-6 away from a corner (a real feature at
    // this size).
    let p = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(10.0, 0.0, 0.0),
        DVec3::new(0.0, 10.0, 0.0),
        DVec3::new(1e-14, 0.0, 0.0),
        DVec3::new(10.0, 1e-14, 0.0),
        DVec3::new(0.0, -10.0, 0.0),
        DVec3::new(1e-6, 10.0, 0.0),
    ];
    for q in p {
        m.vertex(q, DVec3::Z, DVec2::ZERO);
    }
    m.tri(0, 1, 2);
    m.tri(3, 5, 4);
    m.tri(0, 2, 6);
    assert_eq!(m.edge_report().boundary, 7);
    let moved = rayshade::csg::weld_operand(&mut m);
    assert_eq!(moved, 2, "the two 1e-14 copies");
    assert_eq!(m.positions[3], m.positions[0]);
    assert_eq!(m.positions[4], m.positions[1]);
    assert_ne!(m.positions[6], m.positions[2]);
    // The shared edge is closed now; the sliver kept its area.
    assert_eq!(m.edge_report().boundary, 5);
    assert_eq!(m.triangle_count(), 3);
}

/// The `v`, `vt`, `vn` and `o` lines of an OBJ file.
fn obj_counts(path: &Path) -> [usize; 4] {
    let text = std::fs::read_to_string(path).expect("written");
    let count = |p: &str| text.lines().filter(|l| l.starts_with(p)).count();
    [count("v "), count("vt "), count("vn "), count("o ")]
}

#[test]
fn obj_faces_share_positions_and_objects_are_named() {
    // A sphere of n columns and m rows: n·(m − 1) + 2 distinct points,
    // seam and poles once; the same number of distinct normals; no uvs
    // (nothing in the file would use them).
    let out = tmp("shared-sphere.obj");
    export(&fixture("sphere.ray"), &out);
    let text = std::fs::read_to_string(&out).unwrap();
    let [v, vt, vn, o] = obj_counts(&out);
    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
    assert_eq!(faces, 2400);
    // 2 n (m − 1) triangles with m = n / 2: n = 50.
    assert_eq!(v, 50 * 24 + 2);
    assert_eq!((vt, vn, o), (0, v, 1));
    // The box: 8 corners, 6 normals.
    let out = tmp("shared-box.obj");
    export(&fixture("box.ray"), &out);
    // Both boxes are in the World's one mesh of merged primitives.
    assert_eq!(obj_counts(&out), [16, 0, 12, 1]);
    // A named object's instances are objects of their own, numbered.
    let out = tmp("shared-instances.obj");
    export(&fixture("instances.ray"), &out);
    let text = std::fs::read_to_string(&out).unwrap();
    let objects: Vec<&str> = text.lines().filter(|l| l.starts_with("o ")).collect();
    assert_eq!(objects, ["o rounded_1", "o rounded_2"]);
    // With a baked texture, uvs are written and used.
    let dir = tmp("baked");
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("checker.ray");
    std::fs::write(
        &input,
        "surface red diffuse 1 0 0\nsphere 1 0 0 0 texture checker red\n",
    )
    .unwrap();
    let options = ConvertOptions {
        bake_textures: Some(16),
        ..ConvertOptions::default()
    };
    let out = dir.join("checker.obj");
    let o = convert(&input, &out, &options, &LoadOptions::default());
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    let [_, vt, _, _] = obj_counts(&out);
    assert!(vt > 0);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text
        .lines()
        .any(|l| l.starts_with("f ") && !l.contains("//")));
}

#[test]
fn an_obj_that_cannot_be_finished_leaves_nothing() {
    // The `.mtl` cannot be renamed into place (a folder has its name): the
    // streamed `.obj` must not appear, nor any temporary file.
    let dir = tmp("all-or-nothing");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("ball.mtl")).unwrap();
    std::fs::write(dir.join("ball.mtl/keep"), "a folder in the way").unwrap();
    let o = convert(
        &fixture("sphere.ray"),
        &dir.join("ball.obj"),
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    assert!(o.stats.is_none());
    assert!(!errors(&o).is_empty());
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["ball.mtl"], "{left:?}");
}

#[test]
fn expanding_many_instances_into_an_obj_warns_with_the_size() {
    let dir = tmp("expansion");
    std::fs::create_dir_all(&dir).unwrap();
    // 16 spheres of 16,512 triangles share one mesh: about 27 MB.
    let mut text = String::new();
    for i in 0..16 {
        text += &format!("sphere 1 {} 0 0\n", 3 * i);
    }
    let input = dir.join("many.ray");
    std::fs::write(&input, &text).unwrap();
    let options = ConvertOptions {
        tolerance: Tolerance {
            chord: Chord::Relative(0.0003),
            ..Tolerance::default()
        },
        ..ConvertOptions::default()
    };
    let out = dir.join("many.obj");
    let o = convert(&input, &out, &options, &LoadOptions::default());
    let warning: Vec<&String> = o
        .diagnostics
        .iter()
        .filter(|d| d.code == codes::INSTANCING_EXPANDED)
        .map(|d| &d.message)
        .collect();
    assert_eq!(
        warning.len(),
        1,
        "{:?}",
        o.diagnostics.iter().collect::<Vec<_>>()
    );
    let bytes = std::fs::metadata(&out).unwrap().len();
    let mb = format!("{:.1} MB", bytes as f64 / 1e6);
    assert!(
        warning[0].contains("15 more copies of 1 shared mesh "),
        "{}",
        warning[0]
    );
    assert!(warning[0].contains(&mb), "{} should say {mb}", warning[0]);
    // The examples' ten balls make a small file: no warning.
    let o = convert(
        &corpus().join("rayshade4-examples/balls.ray"),
        &dir.join("balls.obj"),
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    assert!(o.stats.is_some());
    assert!(!o
        .diagnostics
        .iter()
        .any(|d| d.code == codes::INSTANCING_EXPANDED));
}

/// The glTF JSON chunk of a `.glb`.
fn glb_json(path: &Path) -> serde_json::Value {
    let bytes = std::fs::read(path).expect("written");
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).expect("JSON chunk")
}

#[test]
fn gltf_writes_what_is_used_once() {
    let dir = tmp("used-once");
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("spheres.ray");
    std::fs::write(
        &input,
        "surface red diffuse 1 0 0\nsurface blue diffuse 0 0 1\n\
         sphere red 1 0 0 0\nsphere blue 1 3 0 0\nsphere red 2 6 0 0 texture checker blue\n\
         box red 8 0 0 9 1 1\nbox blue 10 0 0 11 1 1\n",
    )
    .unwrap();
    let semantics = |j: &serde_json::Value| -> Vec<Vec<String>> {
        j["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|m| m["primitives"].as_array().unwrap().clone())
            .map(|p| {
                p["attributes"]
                    .as_object()
                    .unwrap()
                    .keys()
                    .cloned()
                    .collect()
            })
            .collect()
    };
    // Textures dropped: no uvs anywhere; the one unit sphere of three
    // materials is stored once, and so are the equal normals of the two
    // boxes; two views in all (vec3 attributes, indices).
    let out = dir.join("spheres.glb");
    let no_bake = ConvertOptions {
        bake_textures: None,
        ..ConvertOptions::default()
    };
    let o = convert(&input, &out, &no_bake, &LoadOptions::default());
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    let j = glb_json(&out);
    assert!(semantics(&j).iter().all(|s| s == &["NORMAL", "POSITION"]));
    let spheres: Vec<&serde_json::Value> = j["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| m["name"] == "sphere")
        .collect();
    assert_eq!(spheres.len(), 3, "one mesh per material");
    let position = |m: &serde_json::Value| m["primitives"][0]["attributes"]["POSITION"].clone();
    assert!(spheres.iter().all(|m| position(m) == position(spheres[0])));
    let boxes = j["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "World primitives")
        .unwrap();
    let normals: Vec<&serde_json::Value> = boxes["primitives"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| &p["attributes"]["NORMAL"])
        .collect();
    assert_eq!(normals.len(), 2);
    assert_eq!(normals[0], normals[1]);
    assert_ne!(
        boxes["primitives"][0]["attributes"]["POSITION"],
        boxes["primitives"][1]["attributes"]["POSITION"]
    );
    assert_eq!(j["bufferViews"].as_array().unwrap().len(), 2);
    // Baked: the textured sphere's primitive has its uvs, and only it.
    let options = ConvertOptions {
        bake_textures: Some(8),
        ..ConvertOptions::default()
    };
    let out = dir.join("baked.glb");
    let o = convert(&input, &out, &options, &LoadOptions::default());
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    let with_uvs = semantics(&glb_json(&out))
        .iter()
        .filter(|s| s.contains(&"TEXCOORD_0".to_string()))
        .count();
    assert_eq!(with_uvs, 1);
}
