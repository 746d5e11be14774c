//! Round trips (issue 13): `.ray → .glb → .ray` gives the scene back (the
//! camera, lights, background, ambient, render settings and surfaces
//! exactly, spheres and untextured planes as themselves), `.ray → .obj →
//! .ray` keeps the up axis and the surfaces, and what a file cannot give
//! back is said (RS961), as is a `rayshade` value that cannot be used
//! (RS962).

use std::path::{Path, PathBuf};

use rayshade::diagnostic::Diagnostics;
use rayshade::render::output::{psnr, read_png_rgb8};
use rayshade::scene::{LightKind, NodeKind, Scene};
use serde_json::Value;

use crate::common::{corpus, fresh_dir, run_in};
use crate::import::import;

/// `rayshade ARGS` in `dir`, which must succeed.
fn ok(dir: &Path, args: &[&str]) -> String {
    let r = run_in(dir, args);
    assert_eq!(r.status, 0, "rayshade {args:?}: {}", r.stderr);
    r.stderr
}

/// `rayshade convert -q --up z FROM TO` in `dir`, which must succeed: the
/// file's coordinates kept, +Z up.
fn convert_up_z(dir: &Path, from: &str, to: &Path) {
    ok(
        dir,
        &["convert", "-q", "--up", "z", from, &to.to_string_lossy()],
    );
}

/// The folder of a corpus scene and the options it converts and renders
/// with (ashtray and stripe name their image by a macro, as their
/// reference renders did).
fn scene_args(name: &str) -> (PathBuf, Vec<String>) {
    let path = corpus().join(format!("{name}.ray"));
    let dir = path.parent().expect("folder").to_path_buf();
    let defines = match name {
        "rayshade4-examples/ashtray" | "rayshade4-examples/stripe" => vec![
            "--define".to_string(),
            "IMAGEFILE=reference/textures/testimage.mtv".to_string(),
        ],
        _ => Vec::new(),
    };
    (dir, defines)
}

fn args<'a>(fixed: &[&'a str], extra: &'a [String], tail: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = fixed.to_vec();
    v.extend(extra.iter().map(String::as_str));
    v.extend_from_slice(tail);
    v
}

/// `.ray → OUT → .ray` with `rayshade convert` as a user runs it; returns
/// the `.ray` read back and the reader's diagnostics (stderr).
fn round_trip(name: &str, out: &Path, mesh_ext: &str, extra: &[&str]) -> (PathBuf, String) {
    let (dir, defines) = scene_args(name);
    let stem = Path::new(name).file_name().expect("name").to_string_lossy();
    let mesh = out.join(format!("{stem}.{mesh_ext}"));
    let back = out.join(format!("{stem}.back.ray"));
    let input = format!("{stem}.ray");
    let mesh_s = mesh.to_string_lossy().into_owned();
    let mut a = args(&["convert", "-q"], &defines, &[&input, &mesh_s]);
    a.extend_from_slice(extra);
    ok(&dir, &a);
    let back_s = back.to_string_lossy().into_owned();
    let stderr = ok(out, &["convert", &mesh_s, &back_s]);
    (back, stderr)
}

/// Renders a scene with `rayshade render` at `size`² (run in `dir`).
fn render(dir: &Path, scene: &str, defines: &[String], png: &Path, size: u32) -> Vec<u8> {
    let s = size.to_string();
    let png_s = png.to_string_lossy().into_owned();
    let a = args(
        &["render", "-q", "-R", &s, &s, "-O", &png_s],
        defines,
        &[scene],
    );
    ok(dir, &a);
    read_png_rgb8(png).expect("a PNG").2
}

/// The PSNR of the round trip of corpus scene `name` against the scene's
/// own render, both by `rayshade render` at `size`².
fn round_trip_psnr(name: &str, back: &Path, out: &Path, size: u32) -> f64 {
    let (dir, defines) = scene_args(name);
    let stem = Path::new(name).file_name().expect("name").to_string_lossy();
    let original = render(
        &dir,
        &format!("{stem}.ray"),
        &defines,
        &out.join(format!("{stem}.png")),
        size,
    );
    let again = render(
        out,
        &back.to_string_lossy(),
        &[],
        &out.join(format!("{stem}.back.png")),
        size,
    );
    psnr(&original, &again).0
}

#[test]
fn teapot_glb_round_trip_renders_as_the_original() {
    let out = fresh_dir("roundtrip-teapot");
    let (back, _) = round_trip("spd/teapot", &out, "glb", &[]);
    // The original's own render and the reference's, at the reference's
    // size and options (-R 256 256).
    let db = round_trip_psnr("spd/teapot", &back, &out, 256);
    let reference = read_png_rgb8(&corpus().join("spd/reference/teapot.256.png"))
        .expect("reference")
        .2;
    let again = read_png_rgb8(&out.join("teapot.back.png")).expect("png").2;
    let against_reference = psnr(&reference, &again).0;
    eprintln!("teapot .ray → .glb → .ray: {db:.2} dB against the original's render, {against_reference:.2} dB against the reference image");
    assert!(db >= 30.0, "{db:.2} dB");
    assert!(against_reference >= 30.0, "{against_reference:.2} dB");
}

/// `rayshade check --dump` of a scene, as JSON.
fn dump(dir: &Path, scene: &str, defines: &[String]) -> Value {
    let a = args(&["check", "--dump"], defines, &[scene]);
    let r = run_in(dir, &a);
    assert!(r.status <= 1, "check --dump {scene}: {}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).expect("dump JSON");
    v["scene"].clone()
}

/// `v` without the places (`span`, `overridden`) and the surface fields
/// that say where a surface came from rather than what it is.
fn values(v: &Value) -> Value {
    match v {
        Value::Object(o) => Value::Object(
            o.iter()
                .filter(|(k, _)| !matches!(k.as_str(), "span" | "overridden" | "origin" | "name"))
                .map(|(k, x)| (k.clone(), values(x)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(values).collect()),
        x => x.clone(),
    }
}

/// Whether two JSON values are equal, numbers to within 1e-9 relative.
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0)
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(v, w)| same(v, w))
        }
        (x, y) => x == y,
    }
}

/// The original's surface a surface read back stands for: by name (`s2`,
/// also for `s2_2`, a second material of it), `default` for the default
/// surface, `surface_N` for the unnamed surface N.
fn original_surface<'a>(original: &'a [Value], name: &str) -> Option<&'a Value> {
    let by_name = |n: &str| original.iter().find(|s| s["name"] == n);
    if let Some(s) = by_name(name) {
        return Some(s);
    }
    if name == "default" {
        return original.first();
    }
    if let Some(i) = name
        .strip_prefix("surface_")
        .and_then(|i| i.parse::<usize>().ok())
    {
        return original.get(i);
    }
    let base = name.rsplit_once('_').map(|(b, _)| b)?;
    original_surface(original, base)
}

/// The optical values of a dumped surface (translucency's colour and
/// exponent only when it is translucent).
fn optics(s: &Value) -> Value {
    let mut v = values(s);
    if s["translucency"].as_f64() == Some(0.0) {
        if let Some(o) = v.as_object_mut() {
            o.remove("translu_color");
            o.remove("translu_exponent");
        }
    }
    v
}

/// The settings of two dumps that the round trip must keep, each that
/// differs as `what: original ≠ back`.
fn settings_differences(a: &Value, b: &Value) -> Vec<String> {
    let mut bad = Vec::new();
    let mut check = |what: &str, x: &Value, y: &Value| {
        if !same(&values(x), &values(y)) {
            bad.push(format!("{what}: {} ≠ {}", values(x), values(y)));
        }
    };
    for (section, keys) in [
        (
            "camera",
            &[
                "eye",
                "look",
                "up",
                "fov",
                "aperture",
                "focaldist",
                "eyesep",
            ][..],
        ),
        (
            "options",
            &[
                "screen",
                "window",
                "crop",
                "samples",
                "jitter",
                "filter",
                "contrast",
                "cutoff",
                "maxdepth",
                "background",
            ][..],
        ),
        (
            "animation",
            &["frames", "starttime", "shutter", "framelength"][..],
        ),
    ] {
        for k in keys {
            check(
                &format!("{section}.{k}"),
                &a[section][k]["value"],
                &b[section][k]["value"],
            );
        }
    }
    check(
        "shadow transparency",
        &Value::Bool(a["options"]["shadowtransp"].as_array().map_or(0, Vec::len) % 2 == 0),
        &Value::Bool(b["options"]["shadowtransp"].as_array().map_or(0, Vec::len) % 2 == 0),
    );
    check("ambient", &a["ambient"]["value"], &b["ambient"]["value"]);
    check(
        "atmosphere",
        &a["atmosphere"]["value"],
        &b["atmosphere"]["value"],
    );
    check("lights", &a["lights"], &b["lights"]);
    let original = a["surfaces"].as_array().cloned().unwrap_or_default();
    for s in b["surfaces"].as_array().into_iter().flatten().skip(1) {
        let name = s["name"].as_str().unwrap_or("?");
        match original_surface(&original, name) {
            Some(o) => check(&format!("surface {name}"), &optics(o), &optics(s)),
            None => check(
                &format!("surface {name} (not in the original)"),
                &Value::Null,
                s,
            ),
        }
    }
    bad
}

/// Corpus scenes for the round trip, with the least PSNR each must keep
/// (at 96², against the scene's own render). Where the floor is low, the
/// reason is what the file cannot hold: a procedural texture baked into
/// an image on a finite square (the checker and marble planes), one
/// dropped (image, stripe and colormap textures), a tessellated curved
/// surface. The figures measured are in docs/import.md, "Round trips".
const CORPUS_ROUND_TRIPS: &[(&str, f64)] = &[
    ("spd/teapot", 60.0),
    ("spd/jacks", 40.0),
    ("spd/sombrero", 60.0),
    ("spd/sample", 28.0),
    ("spd/tetra", 60.0),
    ("rayshade4-examples/balls", 32.0),
    ("rayshade4-examples/csg", 32.0),
    ("rayshade4-examples/coin", 0.0),
    ("rayshade4-examples/pool", 20.0),
    ("rayshade4-examples/solids", 18.0),
    ("rayshade4-examples/glass", 15.0),
    ("rayshade4-examples/blob", 17.0),
    ("rayshade4-examples/boxball", 9.0),
    ("rayshade4-examples/mtv", 9.0),
    ("rayshade4-examples/planet", 13.0),
    ("rayshade4-examples/ashtray", 13.0),
    ("rayshade4-examples/stripe", 16.0),
];

#[test]
fn corpus_glb_round_trips_keep_the_scene_and_report_psnr() {
    let out = fresh_dir("roundtrip-corpus");
    let mut table = String::from("scene\tPSNR dB (96², against the original's render)\n");
    let mut failures = Vec::new();
    for &(name, floor) in CORPUS_ROUND_TRIPS {
        let (back, _) = round_trip(name, &out, "glb", &[]);
        let (dir, defines) = scene_args(name);
        let stem = Path::new(name).file_name().expect("name").to_string_lossy();
        let a = dump(&dir, &format!("{stem}.ray"), &defines);
        let b = dump(&out, &back.to_string_lossy(), &[]);
        for d in settings_differences(&a, &b) {
            failures.push(format!("{name}: {d}"));
        }
        // coin is an animation of 32 frames: its settings are compared,
        // its pictures are not.
        if floor > 0.0 {
            let db = round_trip_psnr(name, &back, &out, 96);
            table += &format!("{name}\t{db:.2}\n");
            if db < floor {
                failures.push(format!("{name}: {db:.2} dB, below {floor}"));
            }
        }
    }
    eprintln!("{table}");
    std::fs::write(out.join("psnr.tsv"), &table).expect("write psnr.tsv");
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A small scene: a sphere and a plane at the World level, a textured
/// sphere, a plane inside a list (which rayshade clips to the list's box),
/// a checkered plane, every kind of light, and settings.
const PRIMITIVES: &str = "\
eyep 0 -12 4
lookp 0 0 0.5
up 0 0 1
fov 40 30
screen 160 120
aperture 0.1
focaldist 11
sample 2 nojitter
maxdepth 4
contrast 0.1 0.1 0.2
cutoff 0.01
background 0.2 0.3 0.4
light 0.3 ambient
light 0.5 point 5 -5 8
light 0.4 0.3 0.2 directional 1 -1 2
light 0.6 spot 0 -6 9 0 0 0 4 10 20
light 0.2 extended 0.5 -4 2 6 noshadow
light 0.3 area -1 -1 7 1 -1 7 2 -1 1 7 2
atmosphere fog 0.5 0.5 0.5 20 20 20
surface red diffuse 0.8 0.1 0.1 specular 0.3 0.3 0.3 specpow 20 reflect 0.2
surface glass diffuse 0 0 0 transp 0.9 index 1.5 body 0.9 1 0.9 extinct 0.8 translu 0.3 0.5 0.5 0.5 8
surface dull ambient 0.1 0.1 0.1 diffuse 0.5 0.5 0.5 noshadow
sphere red 1 -2 0 1
sphere glass 0.8 0 0 0.8 scale 1 1 1.5
plane dull 0 0 0 0 0 1
sphere red 0.7 2 0 0.7 texture checker dull scale 0.2 0.2 0.2
list
    sphere dull 0.5 0 2 0.5
    plane dull 0 4 0 0 -1 0
end
plane dull 0 0 -1 0 0 1 texture checker red
";

#[test]
fn glb_round_trip_restores_settings_lights_and_primitives() {
    let out = fresh_dir("roundtrip-primitives");
    let scene = out.join("primitives.ray");
    std::fs::write(&scene, PRIMITIVES).expect("write scene");
    for up in ["y", "z"] {
        let glb = format!("primitives-{up}.glb");
        ok(&out, &["convert", "-q", "--up", up, "primitives.ray", &glb]);
        let back = format!("primitives-{up}.ray");
        ok(&out, &["convert", "-q", &glb, &back]);
        let a = dump(&out, "primitives.ray", &[]);
        let b = dump(&out, &back, &[]);
        let bad = settings_differences(&a, &b);
        assert!(bad.is_empty(), "--up {up}: {bad:#?}");
        let (read, _) = import(&out.join(&glb), None);
        // Untextured spheres are spheres again; the textured one is a
        // mesh (its baked image needs the mesh's uvs).
        let count = |s: &Scene, kind: &str| {
            s.primitive_counts()
                .iter()
                .find(|(k, _)| *k == kind)
                .map_or(0, |(_, n)| *n)
        };
        assert_eq!(count(&read, "sphere"), 3, "--up {up}");
        assert_eq!(count(&read, "plane"), 2, "--up {up}");
        // The plane of the World is at the World level, the one of the
        // list inside it (rayshade clips it to the list's box).
        let top_planes = read
            .world
            .iter()
            .filter(|&&id| matches!(read.node(id).kind, NodeKind::Plane { .. }))
            .count();
        assert_eq!(top_planes, 1, "--up {up}");
        // Every light kind with all its numbers.
        let kinds: Vec<&str> = read.lights.iter().map(|l| l.kind.name()).collect();
        assert_eq!(kinds, ["point", "directional", "spot", "extended", "area"]);
        assert!(read.lights[3].noshadow);
        if let LightKind::Area {
            u_samples,
            v_samples,
            ..
        } = read.lights[4].kind
        {
            assert_eq!((u_samples, v_samples), (2, 2));
        }
    }
    // The round trip renders as the scene (the checkered plane is a
    // finite square in the file; the camera sees only its middle).
    let original = render(&out, "primitives.ray", &[], &out.join("a.png"), 80);
    let again = render(&out, "primitives-y.ray", &[], &out.join("b.png"), 80);
    let db = psnr(&original, &again).0;
    eprintln!("primitives .ray → .glb → .ray: {db:.2} dB");
    assert!(db >= 25.0, "{db:.2} dB");
}

/// (code, the text of its first label) of every diagnostic; the message
/// follows the label's text after a tab.
fn labelled(scene: &Scene, d: &Diagnostics) -> Vec<(String, String)> {
    d.iter()
        .map(|d| {
            let text = d.labels.first().map_or(String::new(), |l| {
                let file = scene.source.map.file(l.span.file);
                file.text
                    .get(l.span.start as usize..l.span.end as usize)
                    .unwrap_or("")
                    .to_string()
            });
            (d.code.code.to_string(), format!("{text}\t{}", d.message))
        })
        .collect()
}

fn has(got: &[(String, String)], code: &str, text_starts: &str) -> bool {
    got.iter()
        .any(|(c, t)| c == code && t.starts_with(text_starts))
}

#[test]
fn what_a_file_cannot_give_back_is_said_where_it_is() {
    let out = fresh_dir("roundtrip-not-read-back");
    // Procedural textures dropped (--no-bake) and baked; a CSG object whose
    // operand Manifold rejects (an open cylinder).
    std::fs::write(
        out.join("lost.ray"),
        "surface red diffuse 1 0 0\n\
         sphere 1 0 0 0 texture checker red\n\
         difference sphere 1 3 0 0 cylinder 0.5 3 0 -2 3 0 2 end\n",
    )
    .expect("write");
    ok(
        &out,
        &[
            "convert",
            "-q",
            "--no-bake",
            "lost.ray",
            "dropped.gltf",
            "--embed",
        ],
    );
    let (scene, d) = import(&out.join("dropped.gltf"), None);
    let got = labelled(&scene, &d);
    assert!(
        got.iter()
            .any(|(c, t)| c == "RS961" && t.starts_with('[') && t.contains("`checker`")),
        "{got:?}"
    );
    let csg = got
        .iter()
        .filter(|(c, t)| c == "RS961" && t.starts_with("true"))
        .count();
    assert_eq!(csg, 1, "csg_unevaluated, said once: {got:?}");
    ok(
        &out,
        &["convert", "-q", "lost.ray", "baked.gltf", "--embed"],
    );
    let (scene, d) = import(&out.join("baked.gltf"), None);
    let got = labelled(&scene, &d);
    assert!(
        got.iter()
            .any(|(c, t)| c == "RS961" && t.contains("checker")),
        "{got:?}"
    );
    // OBJ: no camera, lights or background; the textures on the surface.
    ok(
        &out,
        &["convert", "-q", "--no-bake", "lost.ray", "lost.obj"],
    );
    let (scene, d) = import(&out.join("lost.obj"), None);
    let got = labelled(&scene, &d);
    assert!(has(&got, "RS961", "# rayshade 0"), "{got:?}");
    assert!(
        has(&got, "RS961", "rayshade textures dropped: checker"),
        "{got:?}"
    );
}

/// The embedded `.gltf` of a small scene, as JSON to edit.
fn gltf_json(out: &Path) -> Value {
    std::fs::write(
        out.join("small.ray"),
        "eyep 0 -8 2\nlookp 0 0 0\nbackground 0.5 0.5 0.5\nsample 2\n\
         light 1 point 3 -3 3\nsurface red diffuse 0.8 0.1 0.1\nsphere red 1 0 0 0\n",
    )
    .expect("write");
    ok(
        out,
        &["convert", "-q", "small.ray", "small.gltf", "--embed"],
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("small.gltf")).expect("read"))
        .expect("JSON")
}

fn edited(out: &Path, name: &str, json: &Value) -> (Scene, Vec<(String, String)>) {
    let path = out.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(json).expect("JSON")).expect("write");
    let (scene, d) = import(&path, None);
    let got = labelled(&scene, &d);
    (scene, got)
}

#[test]
fn rayshade_values_that_cannot_be_used_are_reported_at_their_place() {
    let out = fresh_dir("roundtrip-ignored");
    let json = gltf_json(&out);
    let (scene, got) = edited(&out, "as-written.gltf", &json);
    assert!(got.iter().all(|(c, _)| c != "RS962"), "{got:?}");
    assert_eq!(scene.options.background.value.r, 0.5);
    assert_eq!(scene.camera.eye.value, glam::DVec3::new(0.0, -8.0, 2.0));

    // A value of the wrong form: that value is not used, the rest is.
    let mut bad = json.clone();
    bad["cameras"][0]["extras"]["rayshade"]["fov"] = Value::String("wide".into());
    bad["materials"][0]["extras"]["rayshade"]["diffuse"] = serde_json::json!([1, 2]);
    let (scene, got) = edited(&out, "bad-values.gltf", &bad);
    assert!(has(&got, "RS962", "\"wide\""), "{got:?}");
    assert!(has(&got, "RS962", "["), "{got:?}");
    assert_eq!(scene.camera.eye.value, glam::DVec3::new(0.0, -8.0, 2.0));
    // The material falls back to its PBR values.
    let red = scene
        .surfaces
        .iter()
        .find(|s| s.name.as_deref() == Some("red"));
    assert!(red.is_some_and(|s| s.diffuse.r > 0.5 && s.diffuse.g < 0.2));

    // A newer schema: no extras are used.
    let mut newer = json.clone();
    newer["scenes"][0]["extras"]["rayshade"]["schema"] = serde_json::json!(99);
    let (scene, got) = edited(&out, "newer.gltf", &newer);
    assert!(has(&got, "RS962", "99"), "{got:?}");
    assert_eq!(scene.options.background.value.r, 0.0);

    // A mesh that is no longer the sphere its node says it was made from:
    // the mesh is read.
    let mut remade = json.clone();
    let sphere = remade["nodes"]
        .as_array_mut()
        .expect("nodes")
        .iter_mut()
        .find(|n| n["extras"]["rayshade"]["primitive"]["type"] == "sphere")
        .expect("a sphere node");
    sphere["extras"]["rayshade"]["primitive"]["radius"] = serde_json::json!(3.0);
    let (scene, got) = edited(&out, "remade.gltf", &remade);
    assert!(has(&got, "RS962", ""), "{got:?}");
    assert!(scene.primitive_counts().iter().all(|(k, _)| *k != "sphere"));

    // A light moved in another program: its place is the file's.
    let mut moved = json.clone();
    let nodes = moved["nodes"].as_array_mut().expect("nodes");
    let light = nodes
        .iter_mut()
        .find(|n| n.get("extensions").is_some())
        .expect("a light node");
    light["translation"] = serde_json::json!([10.0, 0.0, 0.0]);
    let (scene, got) = edited(&out, "moved.gltf", &moved);
    assert!(got.iter().any(|(c, _)| c == "RS962"), "{got:?}");
    match scene.lights[0].kind {
        LightKind::Point { position } => assert!((position.x - 10.0).abs() < 1e-6, "{position}"),
        ref k => panic!("{k:?}"),
    }
}

/// Whether the reader said that `what` was edited after the export
/// (RS962), so it is read from standard glTF.
fn edited_at(got: &[(String, String)], what: &str) -> bool {
    got.iter()
        .any(|(c, t)| c == "RS962" && t.contains(what) && t.contains("no longer where"))
}

#[test]
fn edited_primitives_and_the_default_light_are_read_from_the_file() {
    let out = fresh_dir("roundtrip-edited");
    // No light: the writer adds the reference's default light. The plane
    // makes the scene large (its square reaches far), so a tolerance that
    // grew with the scene would miss a small turn of the light.
    std::fs::write(
        out.join("nolight.ray"),
        "eyep 0 -8 2\nlookp 0 0 0\nsurface red diffuse 0.8 0.1 0.1\n\
         sphere red 1 0 0 0\nplane red 0 0 -1 0 0 1\n",
    )
    .expect("write");
    ok(
        &out,
        &["convert", "-q", "nolight.ray", "nolight.gltf", "--embed"],
    );
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("nolight.gltf")).expect("read"))
            .expect("JSON");
    let count = |s: &Scene, kind: &str| {
        s.primitive_counts()
            .iter()
            .find(|(k, _)| *k == kind)
            .map_or(0, |(_, n)| *n)
    };
    // As written: the sphere and the plane are themselves, and the default
    // light is not read back.
    let (scene, got) = edited(&out, "as-written.gltf", &json);
    assert!(got.iter().all(|(c, _)| c != "RS962"), "{got:?}");
    assert!(scene.lights.is_empty(), "{:?}", scene.lights);
    assert_eq!((count(&scene, "sphere"), count(&scene, "plane")), (1, 1));

    let node_index = |json: &Value, find: &dyn Fn(&Value) -> bool| {
        json["nodes"]
            .as_array()
            .expect("nodes")
            .iter()
            .position(find)
            .expect("the node")
    };
    // A plane whose mesh no longer lies on the plane its extras name: the
    // mesh is read, and that is said at the node's mesh.
    let mut remade = json.clone();
    let plane = node_index(&remade, &|n| {
        n["extras"]["rayshade"]["primitive"]["type"] == "plane"
    });
    remade["nodes"][plane]["extras"]["rayshade"]["primitive"]["point"] =
        serde_json::json!([0.0, 0.0, 2.0]);
    let (scene, got) = edited(&out, "plane-remade.gltf", &remade);
    assert!(
        edited_at(&got, &format!("the mesh of node {plane}")),
        "{got:?}"
    );
    assert_eq!((count(&scene, "sphere"), count(&scene, "plane")), (1, 0));

    // The default light turned by 0.3° in another program: a light of the
    // file's, said to be edited.
    let mut turned = json.clone();
    let light = node_index(&turned, &|n| n.get("extensions").is_some());
    let r = &turned["nodes"][light]["rotation"];
    let q: Vec<f64> = (0..4).map(|i| r[i].as_f64().expect("a number")).collect();
    let q = glam::DQuat::from_xyzw(q[0], q[1], q[2], q[3])
        * glam::DQuat::from_rotation_x(0.3_f64.to_radians());
    turned["nodes"][light]["rotation"] = serde_json::json!([q.x, q.y, q.z, q.w]);
    let (scene, got) = edited(&out, "light-turned.gltf", &turned);
    assert!(edited_at(&got, "the default light"), "{got:?}");
    assert_eq!(scene.lights.len(), 1, "{:?}", scene.lights);
    assert!(matches!(
        scene.lights[0].kind,
        LightKind::Directional { .. }
    ));
}

#[test]
fn gltf_from_other_tools_inverts_the_writers_lights_and_materials() {
    let out = fresh_dir("roundtrip-foreign");
    let json = gltf_json(&out);
    // Without any extras, as another tool would write the same scene.
    fn strip(v: &mut Value) {
        match v {
            Value::Object(o) => {
                o.remove("extras");
                o.values_mut().for_each(strip);
            }
            Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut plain = json.clone();
    strip(&mut plain);
    let (scene, _) = edited(&out, "plain.gltf", &plain);
    // The camera from the node, the light from candela at the scene's
    // centre (the writer chose them for what the camera sees).
    assert!((scene.camera.eye.value - glam::DVec3::new(0.0, -8.0, 2.0)).length() < 1e-4);
    let c = scene.lights[0].color.r;
    assert!(c > 0.3 && c < 3.0, "light {c}");
    // The writer's base colour is the diffuse colour fitted to what the
    // camera sees (0.8 0.1 0.1 in the scene).
    let red = &scene.surfaces[1];
    assert!(
        (red.diffuse.r - 0.8).abs() < 0.1 && red.diffuse.g < 0.15,
        "{red:?}"
    );
    // A directional light of π lux is rayshade's light 1.
    let mut sun = plain.clone();
    sun["extensions"]["KHR_lights_punctual"]["lights"][0] = serde_json::json!({
        "type": "directional", "intensity": std::f64::consts::PI, "color": [1.0, 0.5, 0.25]
    });
    let (scene, _) = edited(&out, "sun.gltf", &sun);
    let c = scene.lights[0].color;
    assert!(
        (c.r - 1.0).abs() < 1e-6 && (c.g - 0.5).abs() < 1e-6,
        "{c:?}"
    );
}

/// The bounds of the vertices of an OBJ file.
fn obj_bounds(path: &Path) -> ([f64; 3], [f64; 3]) {
    let text = std::fs::read_to_string(path).expect("read obj");
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("v ") {
            for (i, x) in rest.split_whitespace().take(3).enumerate() {
                let x: f64 = x.parse().expect("number");
                lo[i] = lo[i].min(x);
                hi[i] = hi[i].max(x);
            }
        }
    }
    (lo, hi)
}

#[test]
fn obj_round_trip_keeps_the_up_axis_and_the_surfaces() {
    let out = fresh_dir("roundtrip-obj");
    let (back, stderr) = round_trip("spd/teapot", &out, "obj", &[]);
    assert!(stderr.contains("RS961"), "{stderr}");
    // The scene's bounds, as `rayshade convert --up z` writes them.
    let (dir, _) = scene_args("spd/teapot");
    let original = out.join("original.obj");
    convert_up_z(&dir, "teapot.ray", &original);
    let again = out.join("again.obj");
    convert_up_z(&out, &back.to_string_lossy(), &again);
    let (a, b) = (obj_bounds(&original), obj_bounds(&again));
    for i in 0..3 {
        assert!(
            (a.0[i] - b.0[i]).abs() < 1e-6 && (a.1[i] - b.1[i]).abs() < 1e-6,
            "{a:?} {b:?}"
        );
    }
    // The teapot stands on z = 0, as in the scene, not on its side.
    assert!(b.0[2].abs() < 1e-6 && b.1[2] > 3.0, "{b:?}");
    // `--up z` keeps the file's coordinates: then +Y is up.
    let turned = out.join("turned.ray");
    convert_up_z(&out, "teapot.obj", &turned);
    let turned_obj = out.join("turned.obj");
    convert_up_z(&out, "turned.ray", &turned_obj);
    let t = obj_bounds(&turned_obj);
    assert!(t.1[1] > 3.0 && t.0[1].abs() < 1e-6, "{t:?}");
    // OBJ holds no camera or lights: with the scene's own settings put
    // back, the round trip renders as the scene (the surfaces are exact,
    // from the MTL's `# rayshade:` lines).
    let settings: String = std::fs::read_to_string(corpus().join("spd/teapot.ray"))
        .expect("read")
        .lines()
        .take_while(|l| !l.starts_with("surface"))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = std::fs::read_to_string(&back).expect("read back");
    let with_settings = out.join("with-settings.ray");
    std::fs::write(&with_settings, text + &settings).expect("write");
    let (scene, _) = import(&out.join("teapot.obj"), None);
    let txt001 = scene
        .surfaces
        .iter()
        .find(|s| s.name.as_deref() == Some("txt001"));
    assert!(
        txt001.is_some_and(|s| s.reflect == 0.5 && s.specpow == 4.81884),
        "{txt001:?}"
    );
    let db = {
        let original = render(&dir, "teapot.ray", &[], &out.join("a.png"), 128);
        let again = render(&out, "with-settings.ray", &[], &out.join("b.png"), 128);
        psnr(&original, &again).0
    };
    eprintln!("teapot .ray → .obj → .ray: {db:.2} dB");
    assert!(db >= 30.0, "{db:.2} dB");
}

#[test]
fn obj_files_from_other_tools_keep_their_coordinates() {
    let out = fresh_dir("roundtrip-obj-foreign");
    // Our own file with its header line taken out reads as written.
    let (dir, _) = scene_args("spd/teapot");
    let obj = out.join("teapot.obj");
    ok(
        &dir,
        &["convert", "-q", "teapot.ray", &obj.to_string_lossy()],
    );
    let text = std::fs::read_to_string(&obj).expect("read");
    let foreign: String = text
        .lines()
        .filter(|l| !l.starts_with("# rayshade"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(out.join("foreign.obj"), foreign).expect("write");
    let (scene, d) = import(&out.join("foreign.obj"), None);
    assert!(labelled(&scene, &d).iter().all(|(c, _)| c != "RS961"));
    let mut top = f64::NEG_INFINITY;
    scene.walk(|_, n, _| {
        if let NodeKind::Triangle(t) = &n.kind {
            for p in t.points() {
                top = top.max(p.y);
            }
        }
    });
    assert!(top > 3.0, "+Y stays +Y: {top}");
}
