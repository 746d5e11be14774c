//! `rayshade info` (issue 17 §2): counts checked against facts found
//! another way: the triangles `convert` writes into an OBJ file (counted in
//! the file, `f` lines), the instances a hand-counted scene holds, the
//! bounds of known primitives, the JSON schema's fields.

use std::path::Path;

use crate::common::{corpus, fresh_dir, run_in};

fn info_json(dir: &Path, args: &[&str]) -> serde_json::Value {
    let mut all = vec!["info", "--format", "json"];
    all.extend_from_slice(args);
    let r = run_in(dir, &all);
    assert_eq!(r.status, 0, "info {args:?}: {}", r.stderr);
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}", r.stdout))
}

/// Triangles in an OBJ file: each `f` line is one triangle (the writer
/// writes triangles only; checked by counting the vertex references).
fn obj_triangles(path: &Path) -> u64 {
    let text = std::fs::read_to_string(path).expect("read the OBJ");
    let mut n = 0;
    for line in text.lines().filter(|l| l.starts_with("f ")) {
        assert_eq!(line.split_whitespace().count(), 4, "not a triangle: {line}");
        n += 1;
    }
    n
}

#[test]
fn triangles_equal_what_convert_writes_into_the_obj() {
    let dir = fresh_dir("info_obj");
    let examples = corpus().join("rayshade4-examples");
    let spd = corpus().join("spd");
    // Spheres, boxes, textured (baked) planes, cones to a point and open
    // cylinders, blobs, CSG, instanced objects, polygons, a height field.
    let scenes = [
        examples.join("pool.ray"),
        examples.join("solids.ray"),
        examples.join("blob.ray"),
        examples.join("csg.ray"),
        examples.join("glass.ray"),
        examples.join("ashtray.ray"),
        spd.join("gears.ray"),
        spd.join("jacks.ray"),
        spd.join("mount.ray"),
        spd.join("tetra.ray"),
    ];
    for scene in &scenes {
        let s = scene.to_str().expect("utf-8 path");
        for tolerance in ["0.2%", "1%"] {
            let info = info_json(&dir, &["--tolerance", tolerance, s]);
            let obj = dir.join("out.obj");
            let r = run_in(
                &dir,
                &["convert", "-q", "--tolerance", tolerance, s, "out.obj"],
            );
            assert_eq!(r.status, 0, "convert {s}: {}", r.stderr);
            let written = obj_triangles(&obj);
            assert!(written > 0, "{s}: nothing written");
            assert_eq!(
                info["triangles"]["count"].as_u64(),
                Some(written),
                "{s} at {tolerance}: info's count against the OBJ's faces"
            );
            assert_eq!(info["triangles"]["tolerance"], tolerance);
        }
    }
}

#[test]
fn instanced_counts_and_objects_of_a_nested_scene() {
    let dir = fresh_dir("info_nested");
    // `leaf` (2 primitives) is used 3 times by `pair`... counted by hand:
    // pair = leaf, leaf, box; the World holds pair twice and leaf once.
    std::fs::write(
        dir.join("nested.ray"),
        "surface red diffuse 1 0 0\n\
         surface unused diffuse 0 1 0\n\
         name leaf list sphere red 1 0 0 0 box -1 -1 -1 1 1 1 end\n\
         name pair list object leaf translate 3 0 0 object leaf translate -3 0 0 box 0 0 0 1 1 1 end\n\
         object pair\n\
         object pair translate 0 10 0\n\
         object leaf translate 0 0 20\n\
         light 1 point 0 0 100\n",
    )
    .expect("write the scene");
    let info = info_json(&dir, &["nested.ray"]);
    assert_eq!(info["schema"], 1);
    assert_eq!(info["format"], "ray");
    // Defined: 1 sphere, 2 boxes (leaf's and pair's).
    assert_eq!(info["primitives"]["sphere"]["defined"], 1);
    assert_eq!(info["primitives"]["box"]["defined"], 2);
    // Instanced: leaf is reached 2·2 + 1 = 5 times; pair twice.
    assert_eq!(info["primitives"]["sphere"]["instanced"], 5);
    assert_eq!(info["primitives"]["box"]["instanced"], 5 + 2);
    assert_eq!(info["totals"]["primitives"]["instanced"], 12);
    // `object` nodes: 2 in pair, 3 in the World; expanded 2·2 + 3 = 7.
    assert_eq!(info["instances"]["defined"], 5);
    assert_eq!(info["instances"]["instanced"], 7);
    let objects = info["objects"].as_array().expect("objects");
    assert_eq!(objects.len(), 2);
    assert_eq!(objects[0]["name"], "leaf");
    assert_eq!(objects[0]["references"], 3);
    assert_eq!(objects[0]["instances"], 5);
    assert_eq!(objects[0]["primitives"], 2);
    assert_eq!(objects[0]["line"], 3);
    assert_eq!(objects[1]["name"], "pair");
    assert_eq!(objects[1]["references"], 2);
    assert_eq!(objects[1]["instances"], 2);
    assert_eq!(objects[1]["primitives"], 5);
    // Surfaces: red used, unused not.
    let named = info["surfaces"]["named"].as_array().expect("surfaces");
    assert_eq!(named.len(), 2);
    assert_eq!(named[0]["name"], "red");
    assert_eq!(named[0]["used"], true);
    assert_eq!(named[1]["used"], false);
    assert_eq!(info["surfaces"]["unused"], 1);
    assert_eq!(info["lights"][0]["kind"], "point");
    // Bounds: leaf spans [-1, 1]³; at x ± 3 it reaches −4 … 4, pair's box
    // 0 … 1 moved by y 10 reaches y 11, the last leaf z 19 … 21.
    assert_eq!(info["bounds"]["min"], serde_json::json!([-4.0, -1.0, -1.0]));
    assert_eq!(info["bounds"]["max"], serde_json::json!([4.0, 11.0, 21.0]));
    // The count agrees with the OBJ export of instances expanded.
    let r = run_in(&dir, &["convert", "-q", "nested.ray", "out.obj"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert_eq!(
        info["triangles"]["count"].as_u64(),
        Some(obj_triangles(&dir.join("out.obj")))
    );
    assert!(info["memory"]["tracer_bytes"].as_u64().unwrap_or(0) > 0);
}

#[test]
fn mesh_inputs_are_read_as_convert_reads_them() {
    let dir = fresh_dir("info_mesh");
    let spd = corpus().join("spd");
    for mesh in ["tetra.obj", "gears.obj"] {
        let path = spd.join(mesh);
        let s = path.to_str().expect("utf-8");
        let info = info_json(&dir, &[s]);
        assert_eq!(info["format"], "obj");
        // Every face of the OBJ is a triangle or polygon of the scene.
        let faces = std::fs::read_to_string(&path)
            .expect("read")
            .lines()
            .filter(|l| l.starts_with("f "))
            .count() as u64;
        let prims = info["totals"]["primitives"]["defined"].as_u64();
        assert_eq!(prims, Some(faces), "{mesh}");
        // Through glTF too: the same triangles.
        let r = run_in(&dir, &["convert", "-q", s, "m.glb"]);
        assert_eq!(r.status, 0, "{}", r.stderr);
        let glb = info_json(&dir, &["m.glb"]);
        assert_eq!(glb["format"], "glb");
        assert_eq!(glb["triangles"]["count"], info["triangles"]["count"]);
    }
}

#[test]
fn human_tables_and_errors() {
    let dir = fresh_dir("info_human");
    let pool = corpus().join("rayshade4-examples/pool.ray");
    let r = run_in(&dir, &["info", pool.to_str().expect("utf-8")]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    for heading in [
        "OVERVIEW",
        "PRIMITIVES",
        "AGGREGATES",
        "TEXTURES",
        "NAMED OBJECTS",
        "SURFACES",
        "LIGHTS",
        "CAMERA AND IMAGE",
        "GEOMETRY",
    ] {
        assert!(r.stdout.contains(heading), "{heading}: {}", r.stdout);
    }
    assert!(r.stdout.contains("tracer memory (estimate)"));
    // A scene with errors: diagnostics, exit 1, no report.
    std::fs::write(dir.join("bad.ray"), "sphere 1 0 0\n").expect("write");
    let r = run_in(&dir, &["info", "bad.ray"]);
    assert_eq!(r.status, 1, "{}", r.stderr);
    assert!(r.stdout.is_empty());
    assert!(r.stderr.contains("RS0"), "{}", r.stderr);
    // Not a scene format.
    let r = run_in(&dir, &["info", "x.txt"]);
    assert_eq!(r.status, 2);
}
