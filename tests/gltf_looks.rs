//! Exports that look like the scene (issue 13): light intensities for
//! viewers and for Blender, the material mapping (no ambient emission,
//! mirrors, glass, highlights), textures baked by default, the scene's
//! extras, and three.js loading every corpus export. The Blender Cycles
//! comparison is `tests/clients/blender_compare.py`, run by `.ci/run`.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

use rayshade::converters::{convert, ConvertOptions, LightsFor};
use rayshade::diagnostic::codes;
use rayshade::load::LoadOptions;

use crate::common::{fresh_dir, root, run_in};
use crate::convert::{corpus, corpus_scenes, errors, load_options};

/// Converts `text` (a scene) to an embedded `.gltf` and returns its JSON
/// and the diagnostics' codes and messages.
fn export(
    dir: &Path,
    name: &str,
    text: &str,
    options: &ConvertOptions,
) -> (serde_json::Value, Vec<(String, String)>) {
    let scene = dir.join(format!("{name}.ray"));
    std::fs::write(&scene, text).unwrap();
    let out = dir.join(format!("{name}.gltf"));
    let options = ConvertOptions {
        embed: true,
        ..options.clone()
    };
    let o = convert(&scene, &out, &options, &LoadOptions::default());
    assert!(errors(&o).is_empty(), "{name}: {:?}", errors(&o));
    let json = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let diags = o
        .diagnostics
        .iter()
        .map(|d| (d.code.code.to_string(), d.message.clone()))
        .collect();
    (json, diags)
}

fn lights(json: &serde_json::Value) -> Vec<serde_json::Value> {
    json["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array()
        .cloned()
        .unwrap_or_default()
}

fn intensity(light: &serde_json::Value) -> f64 {
    light["intensity"].as_f64().unwrap()
}

/// The material called `name`.
fn material_named(json: &serde_json::Value, name: &str) -> serde_json::Value {
    json["materials"]
        .as_array()
        .and_then(|a| a.iter().find(|m| m["name"] == name))
        .cloned()
        .unwrap_or_else(|| panic!("no material {name}"))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

/// A unit square at z = 0 seen from above, lit by one light.
fn square_lit_by(light: &str) -> String {
    format!(
        "eyep 0 0 10\nlookp 0 0 0\nup 0 1 0\nfov 20\n{light}\nsurface grey diffuse 0.5 0.5 0.5\n\
         polygon grey -0.5 -0.5 0  0.5 -0.5 0  0.5 0.5 0  -0.5 0.5 0\n"
    )
}

#[test]
fn directional_lights_give_rayshades_irradiance_in_both_units() {
    let dir = fresh_dir("looks-directional");
    let text = square_lit_by("light 0.8 directional 0 0 1");
    let (viewers, _) = export(&dir, "viewers", &text, &ConvertOptions::default());
    let l = &lights(&viewers)[0];
    assert_eq!(l["type"], "directional");
    // ρ/π · E = kd · C with E = I lux: I = π C.
    assert!(close(intensity(l), PI * 0.8, 1e-6), "{l}");
    let blender = ConvertOptions {
        lights_for: LightsFor::Blender,
        ..ConvertOptions::default()
    };
    let (b, _) = export(&dir, "blender", &text, &blender);
    // Blender's Standard import: W/m² = lux / 683.
    assert!(
        close(intensity(&lights(&b)[0]), PI * 0.8 * 683.0, 1e-6),
        "{}",
        lights(&b)[0]
    );
    assert_eq!(
        b["scenes"][0]["extras"]["rayshade"]["lights_for"],
        "blender"
    );
}

#[test]
fn point_lights_fall_off_to_rayshades_irradiance_where_the_camera_looks() {
    let dir = fresh_dir("looks-point");
    // The light 4 above the square's centre: the candela that give the
    // square, on average over the image, the irradiance π · C.
    let text = square_lit_by("light 1 point 0 0 4");
    let (json, diags) = export(&dir, "point", &text, &ConvertOptions::default());
    let l = &lights(&json)[0];
    assert_eq!(l["type"], "point");
    // ⟨1/d²⟩ over the square, weighted by image area × cos: between the
    // centre's 1/16 and the corner's 1/16.5.
    let i = intensity(l);
    assert!(i > PI * 16.0 && i < PI * 16.5, "{i}");
    // Checked against the mean by a fine grid over the square.
    let (mut num, mut den) = (0.0, 0.0);
    for a in 0..200 {
        for b in 0..200 {
            let (x, y) = (
                -0.5 + (a as f64 + 0.5) / 200.0,
                -0.5 + (b as f64 + 0.5) / 200.0,
            );
            let d2 = x * x + y * y + 16.0;
            let cos_light = 4.0 / d2.sqrt();
            let v2 = x * x + y * y + 100.0;
            // Image area per unit area: cos_view/d_view² over cos³ off axis.
            let w = (10.0 / v2.sqrt()) / v2 / (10.0 / v2.sqrt()).powi(3);
            num += w * cos_light / d2;
            den += w * cos_light;
        }
    }
    assert!(
        close(i, PI / (num / den), 0.02),
        "{i} vs {}",
        PI / (num / den)
    );
    assert!(
        diags
            .iter()
            .any(|(c, m)| c == "RS907" && m.contains("do not fall off")),
        "{diags:?}"
    );
}

#[test]
fn ambient_is_the_environment_not_an_emission() {
    let dir = fresh_dir("looks-ambient");
    let text = square_lit_by("light 1 directional 0 0 1").replace(
        "diffuse 0.5 0.5 0.5",
        "ambient 0.1 0.1 0.1 diffuse 0.5 0.5 0.5",
    );
    let (json, diags) = export(&dir, "ambient", &text, &ConvertOptions::default());
    for m in json["materials"].as_array().unwrap() {
        assert_eq!(
            m["emissiveFactor"],
            serde_json::json!([0.0, 0.0, 0.0]),
            "{m}"
        );
    }
    // The environment that gives diffuse 0.5 the ambient 0.1: 0.2.
    let env = &json["scenes"][0]["extras"]["rayshade"]["environment"];
    for c in env.as_array().unwrap() {
        assert!(close(c.as_f64().unwrap(), 0.2, 1e-9), "{env}");
    }
    assert!(
        diags
            .iter()
            .any(|(c, m)| c == "RS909" && m.contains("`environment`")),
        "{diags:?}"
    );
    // The corpus's csg.ray, which rendered flat and self-lit, has no
    // emission either.
    let out = dir.join("csg.gltf");
    let o = convert(
        &corpus().join("rayshade4-examples/csg.ray"),
        &out,
        &ConvertOptions {
            embed: true,
            ..ConvertOptions::default()
        },
        &LoadOptions::default(),
    );
    assert!(errors(&o).is_empty());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    for m in json["materials"].as_array().unwrap() {
        assert_eq!(
            m["emissiveFactor"],
            serde_json::json!([0.0, 0.0, 0.0]),
            "{m}"
        );
    }
}

#[test]
fn a_mirror_reflects_sharply_and_glass_transmits_with_its_index() {
    let dir = fresh_dir("looks-mirror");
    let text = "eyep 0 -10 3\nlookp 0 0 0\nlight 1 directional 0 -1 1\n\
        surface mirror diffuse 0.2 0.2 0.2 specular 0.8 0.8 0.8 specpow 20 reflect 0.5\n\
        surface glass diffuse 0.08 0.08 0.08 specular 0.2 0.2 0.2 reflect 1 transp 1 body 0.8 0.8 0.8 index 1.3\n\
        sphere mirror 1 -1.5 0 0\nsphere glass 1 1.5 0 0\n";
    let (json, diags) = export(&dir, "mirror", text, &ConvertOptions::default());
    let mat = |name: &str| material_named(&json, name);
    let mirror = mat("mirror");
    let pbr = &mirror["pbrMetallicRoughness"];
    assert_eq!(pbr["roughnessFactor"].as_f64(), Some(0.0), "{mirror}");
    // kr = 0.4 on diffuse 0.2: base 0.6, metallic 2/3.
    assert!(close(
        pbr["metallicFactor"].as_f64().unwrap(),
        2.0 / 3.0,
        1e-6
    ));
    assert!(close(
        pbr["baseColorFactor"][0].as_f64().unwrap(),
        0.6,
        1e-6
    ));
    let glass = mat("glass");
    let ext = &glass["extensions"];
    // Diffuse 0.08 and transmission transp · body = 0.8 share the base
    // colour: 0.88, of which 0.8 / 0.88 is transmitted.
    let t = ext["KHR_materials_transmission"]["transmissionFactor"]
        .as_f64()
        .unwrap();
    assert!(close(t, 0.8 / 0.88, 1e-6), "{glass}");
    let base = glass["pbrMetallicRoughness"]["baseColorFactor"][0]
        .as_f64()
        .unwrap();
    assert!(close(base, 0.88, 1e-6), "{glass}");
    assert!(close(
        ext["KHR_materials_ior"]["ior"].as_f64().unwrap(),
        1.3,
        1e-6
    ));
    // Its mirror 0.2 as the dielectric F0: ((1.3 − 1)/(1.3 + 1))² · colour.
    let f0 = (0.3f64 / 2.3).powi(2);
    let colour = ext["KHR_materials_specular"]["specularColorFactor"][0]
        .as_f64()
        .unwrap();
    assert!(close(colour * f0, 0.2, 1e-5), "{glass}");
    assert_eq!(glass["pbrMetallicRoughness"]["metallicFactor"], 0.0);
    // Each approximation is said: the mirror's highlight, the glass's
    // diffuse and transmission over 1.
    let notes: Vec<&String> = diags
        .iter()
        .filter(|(c, _)| c == "RS921")
        .map(|(_, m)| m)
        .collect();
    assert!(
        notes
            .iter()
            .any(|m| m.contains("`mirror`") && m.contains("becomes a point")),
        "{notes:?}"
    );
    assert!(
        notes
            .iter()
            .any(|m| m.contains("`glass`") && m.contains("becomes a point")),
        "{notes:?}"
    );
    assert!(json["extensionsUsed"]
        .as_array()
        .unwrap()
        .contains(&serde_json::json!("KHR_materials_transmission")));
}

#[test]
fn checker_floors_are_baked_by_default_and_not_with_no_bake() {
    let dir = fresh_dir("looks-bake");
    let scene = corpus().join("rayshade4-examples/glass.ray");
    let out = dir.join("glass.gltf");
    let options = ConvertOptions {
        embed: true,
        ..ConvertOptions::default()
    };
    let o = convert(&scene, &out, &options, &LoadOptions::default());
    assert!(errors(&o).is_empty());
    assert!(!o
        .diagnostics
        .iter()
        .any(|d| d.code == codes::TEXTURE_DROPPED));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(json["images"].as_array().map(|a| a.len()), Some(1));
    assert!(json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .any(|m| !m["pbrMetallicRoughness"]["baseColorTexture"].is_null()));
    // From the command line: --no-bake drops and names the checker, and
    // conflicts with --bake-textures.
    let r = run_in(
        &dir,
        &[
            "convert",
            "--no-bake",
            scene.to_str().unwrap(),
            dir.join("plain.glb").to_str().unwrap(),
        ],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains("RS906") && r.stderr.contains("--no-bake"),
        "{}",
        r.stderr
    );
    let r = run_in(
        &dir,
        &[
            "convert",
            "--no-bake",
            "--bake-textures",
            "64",
            scene.to_str().unwrap(),
            dir.join("both.glb").to_str().unwrap(),
        ],
    );
    assert_eq!(r.status, 2, "{}", r.stderr);
}

#[test]
fn the_scene_extras_hold_background_ambient_and_environment() {
    let dir = fresh_dir("looks-extras");
    let text = "background 0.1 0.3 0.8\nlight 0.5 0.5 0.5 ambient\nlight 1 directional 0 0 1\n\
        surface s ambient 0.2 0.2 0.2 diffuse 0.4 0.4 0.4\nsphere s 1 0 0 0\n";
    let (json, _) = export(&dir, "extras", text, &ConvertOptions::default());
    let rs = &json["scenes"][0]["extras"]["rayshade"];
    assert_eq!(rs["schema"], 1);
    assert_eq!(rs["background"], serde_json::json!([0.1, 0.3, 0.8]));
    assert_eq!(rs["ambient"], serde_json::json!([0.5, 0.5, 0.5]));
    assert_eq!(rs["lights_for"], "viewers");
    assert_eq!(rs["up"], "y");
    // A · ambient / diffuse = 0.5 · 0.2 / 0.4.
    for c in rs["environment"].as_array().unwrap() {
        assert!(close(c.as_f64().unwrap(), 0.25, 1e-9), "{rs}");
    }
    // The CLI writes the other units on request.
    let r = run_in(
        &dir,
        &[
            "convert",
            "--lights-for",
            "blender",
            "extras.ray",
            "blender.gltf",
        ],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("blender.gltf")).unwrap()).unwrap();
    assert_eq!(
        b["scenes"][0]["extras"]["rayshade"]["lights_for"],
        "blender"
    );
    assert!(close(
        intensity(&lights(&b)[0]),
        intensity(&lights(&json)[0]) * 683.0,
        1e-6
    ));
}

fn node_modules() -> PathBuf {
    root().join("tests/tmp/node/node_modules")
}

/// Why three.js cannot be run here, if it cannot: no `node` on PATH, or
/// no three.js where `.ci/run` installs it.
fn three_js_missing() -> Option<String> {
    if !node_modules().join("three/package.json").exists() {
        return Some(format!(
            "three.js is not installed in {} (`npm install --prefix tests/tmp/node three`; .ci/run does)",
            node_modules().display()
        ));
    }
    match Command::new("node").arg("--version").output() {
        Ok(o) if o.status.success() => None,
        _ => Some("there is no `node` on PATH".into()),
    }
}

/// What a `.glb` holds that three.js should show: the cameras, the lights
/// (type as three.js names it, intensity) and the meshes three.js makes
/// (one per primitive of each mesh node under the scene's roots).
struct Written {
    cameras: Vec<(f64, f64)>,
    lights: Vec<(String, f64)>,
    meshes: usize,
}

fn written(json: &serde_json::Value) -> Written {
    let nodes = json["nodes"].as_array().cloned().unwrap_or_default();
    let defs = lights(json);
    let mut w = Written {
        cameras: Vec::new(),
        lights: Vec::new(),
        meshes: 0,
    };
    let mut stack: Vec<u64> = json["scenes"][0]["nodes"]
        .as_array()
        .map(|a| a.iter().filter_map(|n| n.as_u64()).collect())
        .unwrap_or_default();
    while let Some(i) = stack.pop() {
        let node = &nodes[i as usize];
        if let Some(c) = node["camera"].as_u64() {
            let p = &json["cameras"][c as usize]["perspective"];
            let yfov = p["yfov"].as_f64().unwrap_or(f64::NAN).to_degrees();
            w.cameras
                .push((yfov, p["aspectRatio"].as_f64().unwrap_or(f64::NAN)));
        }
        if let Some(l) = node["extensions"]["KHR_lights_punctual"]["light"].as_u64() {
            let def = &defs[l as usize];
            let ty = match def["type"].as_str() {
                Some("point") => "PointLight",
                Some("spot") => "SpotLight",
                Some("directional") => "DirectionalLight",
                other => panic!("light type {other:?}"),
            };
            w.lights.push((ty.to_string(), intensity(def)));
        }
        if let Some(m) = node["mesh"].as_u64() {
            w.meshes += json["meshes"][m as usize]["primitives"]
                .as_array()
                .map_or(0, |p| p.len());
        }
        if let Some(children) = node["children"].as_array() {
            stack.extend(children.iter().filter_map(|c| c.as_u64()));
        }
    }
    w
}

/// What three.js loaded of one file (a line of three_load.mjs), against
/// what the file holds; the differences, one line each.
fn three_js_differences(v: &serde_json::Value, w: &Written) -> Vec<String> {
    let mut out = Vec::new();
    let cameras = v["cameras"].as_array().cloned().unwrap_or_default();
    let loaded: Vec<(f64, f64)> = cameras
        .iter()
        .map(|c| {
            let f = |k: &str| c[k].as_f64().unwrap_or(f64::NAN);
            (f("fov"), f("aspect"))
        })
        .collect();
    let same = |a: &[(f64, f64)], b: &[(f64, f64)]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| close(x.0, y.0, 1e-5) && close(x.1, y.1, 1e-5))
    };
    if w.cameras.len() != 1 || !same(&loaded, &w.cameras) {
        out.push(format!("cameras {loaded:?}, written {:?}", w.cameras));
    }
    let mut lights: Vec<(String, f64, Option<f64>)> = v["lights"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|l| {
            (
                l["type"].as_str().unwrap_or("?").to_string(),
                l["intensity"].as_f64().unwrap_or(f64::NAN),
                l["decay"].as_f64(),
            )
        })
        .collect();
    let mut wl = w.lights.clone();
    let order = |a: &(String, f64), b: &(String, f64)| {
        (a.0.as_str(), a.1)
            .partial_cmp(&(b.0.as_str(), b.1))
            .unwrap()
    };
    wl.sort_by(order);
    lights.sort_by(|a, b| order(&(a.0.clone(), a.1), &(b.0.clone(), b.1)));
    let lights_match = wl.len() == lights.len()
        && wl.iter().zip(&lights).all(|(w, l)| {
            // glTF's point and spot lights fall off with d²: three.js's
            // decay 2 (directional lights have none).
            let decay_ok = w.0 == "DirectionalLight" || l.2 == Some(2.0);
            w.0 == l.0 && close(l.1, w.1, 1e-6) && w.1 > 0.0 && decay_ok
        });
    if wl.is_empty() || !lights_match {
        out.push(format!("lights {lights:?}, written {wl:?}"));
    }
    if v["meshes"].as_u64() != Some(w.meshes as u64) {
        out.push(format!("meshes {}, written {}", v["meshes"], w.meshes));
    }
    // What an app derives from the extras: scene.background and an
    // AmbientLight.
    if v["background"].as_array().map_or(0, |b| b.len()) != 3
        || v["ambient"]["intensity"].as_f64() != Some(PI)
    {
        out.push(format!("extras {} {}", v["background"], v["ambient"]));
    }
    // Every embedded image is a texture three.js made, at its size.
    let images = v["images"].as_u64().unwrap_or(0) as usize;
    if v["textures"].as_array().map_or(0, |t| t.len()) != images {
        out.push(format!("{images} images, textures {}", v["textures"]));
    }
    out
}

#[test]
fn three_js_loads_every_corpus_export_with_its_camera_and_lights() {
    if let Some(why) = three_js_missing() {
        eprintln!("skipped: the three.js check needs node and three.js: {why}");
        return;
    }
    let dir = fresh_dir("looks-three");
    let mut files = Vec::new();
    for scene in corpus_scenes() {
        let stem = scene.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.join(format!("{stem}.glb"));
        let o = convert(
            &scene,
            &out,
            &ConvertOptions::default(),
            &load_options(&scene),
        );
        assert!(errors(&o).is_empty(), "{stem}: {:?}", errors(&o));
        files.push(out);
    }
    let out = Command::new("node")
        .arg(root().join("tests/clients/three_load.mjs"))
        .arg(node_modules())
        .args(&files)
        .output()
        .expect("node runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let mut failures = Vec::new();
    let mut count = 0;
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("one JSON line per file");
        count += 1;
        let file = v["file"].as_str().unwrap_or("?").to_string();
        if v["ok"] != true {
            failures.push(format!("{file}: {}", v["error"]));
            continue;
        }
        let (json, _) = glb_chunks(Path::new(&file));
        for d in three_js_differences(&v, &written(&json)) {
            failures.push(format!("{file}: {d}"));
        }
    }
    assert_eq!(count, files.len(), "{text}");
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The JSON and binary chunks of a `.glb`.
fn glb_chunks(path: &Path) -> (serde_json::Value, Vec<u8>) {
    let bytes = std::fs::read(path).expect("written");
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json = serde_json::from_slice(&bytes[20..20 + len]).expect("JSON chunk");
    (json, bytes[20 + len + 8..].to_vec())
}

/// Decodes a PNG to linear-free channel values in 0..1 (16- or 8-bit, as
/// stored) and its width; rows top first.
fn png_values(bytes: &[u8]) -> (Vec<[f64; 3]>, usize) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).expect("a frame");
    let channels = info.color_type.samples();
    let wide = info.bit_depth == png::BitDepth::Sixteen;
    let value = |i: usize| -> f64 {
        if wide {
            u16::from_be_bytes([buf[2 * i], buf[2 * i + 1]]) as f64 / 65535.0
        } else {
            buf[i] as f64 / 255.0
        }
    };
    let n = (info.width * info.height) as usize;
    let px = (0..n)
        .map(|p| [0, 1, 2].map(|c| value(p * channels + c)))
        .collect();
    (px, info.width as usize)
}

fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// A square polygon filling the view from above, lit straight down by a
/// white light, white and matte: rayshade renders the texture's colour.
fn textured_square(texture: &str) -> String {
    format!(
        "eyep 0 0 10\nlookp 0 0 0\nup 0 1 0\nfov 11.421186\nscreen 32 32\n\
         light 1 directional 0 0 1\n\
         surface matte ambient 0 0 0 diffuse 1 1 1 specular 0 0 0\n\
         polygon matte -1 -1 0  1 -1 0  1 1 0  -1 1 0 {texture}\n"
    )
}

/// Renders `text` with `rayshade render` and bakes it with `rayshade
/// convert`; returns the correlation and mean difference of the render and
/// the baked base colour at each pixel's centre, per channel.
fn render_against_bake(dir: &Path, name: &str, text: &str) -> (f64, f64) {
    let scene = dir.join(format!("{name}.ray"));
    std::fs::write(&scene, text).unwrap();
    let image = dir.join(format!("{name}.png"));
    let r = run_in(
        dir,
        &[
            "render",
            "-q",
            "--png16",
            "-S",
            "3",
            "-O",
            image.to_str().unwrap(),
            scene.to_str().unwrap(),
        ],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    let out = dir.join(format!("{name}.glb"));
    let r = run_in(
        dir,
        &[
            "convert",
            "-q",
            "--bake-textures",
            "128",
            scene.to_str().unwrap(),
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    let (json, bin) = glb_chunks(&out);
    assert_eq!(
        json["images"].as_array().map(|a| a.len()),
        Some(1),
        "{json}"
    );
    let view = &json["bufferViews"][json["images"][0]["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let end = start + view["byteLength"].as_u64().unwrap() as usize;
    let (texels, n) = png_values(&bin[start..end]);
    let (pixels, w) = png_values(&std::fs::read(&image).unwrap());
    let (mut ours, mut baked) = (Vec::new(), Vec::new());
    for (k, px) in pixels.iter().enumerate() {
        // Pixel (i, j) from the top left is centred on screen position
        // (i, j): the square's x = −1 + 2i/w, y = 1 − 2j/w.
        let (i, j) = ((k % w) as f64, (k / w) as f64);
        let (x, y) = (-1.0 + 2.0 * i / w as f64, 1.0 - 2.0 * j / w as f64);
        // The polygon's uvs (x, y), normalised to the unit square; row 0
        // of the image is v = 1.
        let (u, v) = ((x + 1.0) / 2.0, (y + 1.0) / 2.0);
        let col = ((u * n as f64) as usize).min(n - 1);
        let row = n - 1 - ((v * n as f64) as usize).min(n - 1);
        let t = texels[row * n + col];
        for c in 0..3 {
            ours.push(px[c]);
            baked.push(srgb_to_linear(t[c]));
        }
    }
    let diff = ours
        .iter()
        .zip(&baked)
        .map(|(a, b)| (a - b).abs())
        .sum::<f64>()
        / ours.len() as f64;
    (correlation(&ours, &baked), diff)
}

#[test]
fn baked_textures_are_the_ones_rayshade_renders() {
    let dir = fresh_dir("looks-exact-bake");
    // The renderer's noise (marble, wood, fbm through a colormap) and an
    // image through a planar map, as `rayshade render` shows them.
    let image = corpus().join("rayshade4-examples/reference/textures/testimage.mtv");
    let map = corpus().join("rayshade4-examples/planet.map");
    for (name, texture) in [
        ("marble", "texture marble scale 1.5 1.5 1.5".to_string()),
        ("wood", "texture wood scale 4 4 4".to_string()),
        (
            "fbm",
            format!(
                "texture fbm 0 1 0.3 2 6 -0.2 {} scale 1.5 1.5 1.5",
                map.display()
            ),
        ),
        (
            "image",
            format!(
                "texture image {} map planar scale 2 2 1 translate -1 -1 0",
                image.display()
            ),
        ),
    ] {
        // Not equal: the render filters 3 × 3 samples per pixel, the test
        // reads the nearest texel; noise of other tables gives another
        // pattern altogether.
        let (corr, diff) = render_against_bake(&dir, name, &textured_square(&texture));
        assert!(
            corr > 0.9 && diff < 0.06,
            "{name}: correlation {corr}, mean difference {diff}"
        );
        eprintln!("{name}: correlation {corr:.3}, mean difference {diff:.3}");
    }
}

#[test]
fn textures_that_cannot_be_baked_say_why() {
    let dir = fresh_dir("looks-not-baked");
    let cases = [
        (
            "cloud",
            "texture cloud 1 0.5 2 4 0.3 0.7 0.1",
            "transparent",
        ),
        (
            "bump",
            "texture bump 0.5",
            "changes only the shading normal",
        ),
    ];
    for (name, texture, why) in cases {
        let (_, diags) = export(
            &dir,
            name,
            &textured_square(texture),
            &ConvertOptions::default(),
        );
        assert!(
            diags.iter().any(|(c, m)| c == "RS906" && m.contains(why)),
            "{name}: {diags:?}"
        );
    }
}

#[test]
fn a_missing_image_is_left_out_and_the_other_textures_baked() {
    let dir = fresh_dir("looks-missing-image");
    let text = format!(
        "surface blue diffuse 0 0 1\n{}",
        textured_square("texture checker blue texture image no-such-file.mtv")
    );
    let (json, diags) = export(&dir, "missing", &text, &ConvertOptions::default());
    // The front end says it once (RS060: convert goes on without it); the
    // writer does not say it again, and the checker is baked all the same.
    let codes: Vec<&str> = diags.iter().map(|(c, _)| c.as_str()).collect();
    assert!(
        diags
            .iter()
            .any(|(c, m)| c == "RS060" && m.contains("no-such-file.mtv")),
        "{diags:?}"
    );
    assert!(!codes.contains(&"RS906"), "{diags:?}");
    let material = &json["materials"][0];
    assert!(
        material["pbrMetallicRoughness"]["baseColorTexture"].is_object(),
        "{material}"
    );
    let extras = &material["extras"]["rayshade"];
    assert_eq!(extras["textures_baked"], serde_json::json!(["checker"]));
    assert_eq!(extras["textures_dropped"], serde_json::json!(["image"]));
}

#[test]
fn equal_bakes_are_one_image_and_one_material() {
    let dir = fresh_dir("looks-bake-dedup");
    // Checks of side 1: spheres inside checks two apart look the same.
    let text = "surface a diffuse 1 0 0\nsurface b diffuse 0 0 1\n\
        sphere a 0.3 0.5 0.5 0.5 texture checker b\nsphere a 0.3 2.5 0.5 0.5 texture checker b\n";
    let (json, _) = export(&dir, "dedup", text, &ConvertOptions::default());
    assert_eq!(
        json["images"].as_array().map(|a| a.len()),
        Some(1),
        "{}",
        json["images"]
    );
    assert_eq!(json["materials"].as_array().map(|a| a.len()), Some(1));
}

#[test]
fn planes_reach_toward_the_horizon_and_baked_ones_are_a_grid() {
    let dir = fresh_dir("looks-plane");
    // The eye 2 above the plane: the square reaches PLANE_REACH = 20 eye
    // heights around it. The plane is a node of its own (the round trip
    // reads it back as a plane), its mesh named for it.
    let plain = "eyep 0 -10 2\nlookp 0 0 0\nsphere 1 0 0 1\nplane 0 0 0 0 0 1\n";
    let extent = |json: &serde_json::Value, mesh: &str| -> (f64, usize) {
        let m = json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["name"].as_str() == Some(mesh))
            .unwrap_or_else(|| panic!("no mesh {mesh}: {}", json["meshes"]));
        let acc = &json["accessors"][m["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize];
        let (min, max) = (&acc["min"], &acc["max"]);
        let half = (0..3)
            .map(|c| (max[c].as_f64().unwrap() - min[c].as_f64().unwrap()) / 2.0)
            .fold(0.0, f64::max);
        (half, acc["count"].as_u64().unwrap() as usize)
    };
    let (json, _) = export(&dir, "plain", plain, &ConvertOptions::default());
    let (half, vertices) = extent(&json, "plane");
    assert!(half >= 40.0, "half size {half}");
    assert_eq!(vertices, 4);
    // Baked: a grid, its uvs its parameters (the unit square).
    let checker = plain.replace(
        "plane 0 0 0 0 0 1",
        "plane 0 0 0 0 0 1 texture checker 0 0 1",
    );
    let checker = format!(
        "surface blue diffuse 0 0 1\n{}",
        checker.replace("checker 0 0 1", "checker blue")
    );
    let (json, _) = export(&dir, "checker", &checker, &ConvertOptions::default());
    let (half, vertices) = extent(&json, "plane");
    assert!(half >= 40.0, "half size {half}");
    assert_eq!(vertices, 33 * 33);
}

/// The venv's python, with bpy (`.ci/run` makes it).
fn venv_python() -> PathBuf {
    root().join("tests/tmp/venv/bin/python")
}

#[test]
fn blender_renders_the_exports_as_rayshade_renders_the_scenes() {
    let python = venv_python();
    if !python.exists() {
        eprintln!(
            "skipped: the Blender comparison needs the Python venv {} with bpy 5.0.1; .ci/run makes it",
            python.display()
        );
        return;
    }
    let dir = fresh_dir("looks-blender");
    let table = dir.join("table.tsv");
    let out = Command::new(&python)
        .arg(root().join("tests/clients/blender_compare.py"))
        .args(["--rayshade", env!("CARGO_BIN_EXE_rayshade")])
        .arg("--out")
        .arg(&dir)
        .arg("--table")
        .arg(&table)
        .output()
        .expect("the venv's python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    // The per-scene table (shown with --nocapture, and on failure).
    println!("{stdout}");
    let text = std::fs::read_to_string(&table).unwrap_or_else(|e| {
        panic!(
            "no table ({e}): {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    // The criterion, checked here too: for each target, at least 80 % of
    // the scenes within 0.7–1.43 × rayshade's mean luminance and a
    // correlation of at least 0.7, and at least 10 scenes.
    for target in ["viewers", "blender"] {
        let rows: Vec<(f64, f64)> = text
            .lines()
            .skip(1)
            .map(|l| l.split('\t').collect::<Vec<_>>())
            .filter(|f| f[1] == target)
            .map(|f| (f[2].parse().unwrap(), f[3].parse().unwrap()))
            .collect();
        assert!(
            rows.len() >= 10,
            "{target}: {} scenes\n{stdout}",
            rows.len()
        );
        let good = rows
            .iter()
            .filter(|&&(ratio, corr)| (0.7..=1.43).contains(&ratio) && corr >= 0.7)
            .count();
        assert!(
            good as f64 >= 0.8 * rows.len() as f64,
            "--lights-for {target}: {good} of {} scenes within the criterion\n{stdout}",
            rows.len()
        );
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let tail = &stderr[stderr.len().saturating_sub(4000)..];
    assert!(out.status.success(), "{stdout}\n…{tail}");
}

#[test]
fn point_lights_are_raised_when_far_surfaces_would_need_more_than_white() {
    let dir = fresh_dir("looks-gain");
    // A small sphere near the light and a wide white backdrop far behind
    // it (spd/rings in small): rayshade lights both alike; with glTF's
    // falloff the backdrop would need a base colour far above 1.
    let text = "eyep 0 -10 0\nlookp 0 0 0\nup 0 0 1\nfov 60\nlight 1 point 0 -8 0\n\
        surface white diffuse 1 1 1\nsurface red diffuse 0.8 0 0\n\
        polygon white -20 30 -20  20 30 -20  20 30 20  -20 30 20\nsphere red 1 0 -5 0\n";
    let (json, diags) = export(&dir, "gain", text, &ConvertOptions::default());
    let mat = |name: &str| {
        material_named(&json, name)["pbrMetallicRoughness"]["baseColorFactor"][0]
            .as_f64()
            .unwrap()
    };
    // The backdrop stays white at most; the sphere, near the light, is
    // darkened to make up for the raised light.
    assert!(
        mat("white") <= 1.0 && mat("white") > 0.9,
        "{}",
        mat("white")
    );
    assert!(mat("red") < 0.3, "{}", mat("red"));
    // The candela reach the backdrop: I / 38² ≈ π · 1 there.
    let i = intensity(&lights(&json)[0]);
    assert!(i > 0.5 * PI * 38.0 * 38.0, "{i}");
    assert!(
        diags
            .iter()
            .any(|(c, m)| c == "RS907" && m.contains("raised")),
        "{diags:?}"
    );
}

#[test]
fn what_pbr_cannot_hold_is_said() {
    let dir = fresh_dir("looks-said");
    let text = "eyep 0 -10 3\nlookp 0 0 0\nlight 1 directional 0 -1 1 noshadow\n\
        surface bright diffuse 1.5 0.2 0.2 noshadow\n\
        surface thin diffuse 0.1 0.1 0.1 transp 0.8 index 0.9 extinct 2\n\
        sphere bright 1 -1.5 0 0\nsphere thin 1 1.5 0 0\n";
    let (_, diags) = export(&dir, "said", text, &ConvertOptions::default());
    let said = |code: &str, parts: &[&str]| {
        diags
            .iter()
            .any(|(c, m)| c == code && parts.iter().all(|p| m.contains(p)))
    };
    assert!(
        said(
            "RS921",
            &["`bright`", "diffuse colour has channels outside 0–1"]
        ),
        "{diags:?}"
    );
    assert!(said("RS921", &["`bright`", "`noshadow`"]), "{diags:?}");
    assert!(
        said("RS921", &["`thin`", "index of refraction 0.9"]),
        "{diags:?}"
    );
    assert!(said("RS921", &["`thin`", "extinct 2"]), "{diags:?}");
    assert!(said("RS907", &["`noshadow`", "shadow switch"]), "{diags:?}");
}

#[test]
fn smaller_objects_get_smaller_bakes() {
    use rayshade::proc::scene_mesh::{bake_size, MIN_BAKE_SIZE};
    // As large as the scene: the full size; a tenth: 51.2 texels, the
    // next power of two; tiny: the least; never more than asked.
    assert_eq!(bake_size(512, 10.0, 10.0), 512);
    assert_eq!(bake_size(512, 1.0, 10.0), 64);
    assert_eq!(bake_size(512, 1e-3, 10.0), MIN_BAKE_SIZE);
    assert_eq!(bake_size(8, 1.0, 10.0), 8);
    assert_eq!(bake_size(512, 1.0, 0.0), 512);
    assert_eq!(bake_size(512, f64::INFINITY, 10.0), 512);
    // In an export: a small checkered sphere beside a large one.
    let dir = fresh_dir("looks-bake-size");
    let text = "surface a diffuse 1 0 0\nsurface b diffuse 0 0 1\n\
        sphere a 10 0 0 0 texture checker b\nsphere a 0.5 20 0 0 texture checker b scale 0.1 0.1 0.1\n";
    let scene = dir.join("sizes.ray");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("sizes.glb");
    let o = convert(
        &scene,
        &out,
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    assert!(errors(&o).is_empty(), "{:?}", errors(&o));
    let (json, bin) = glb_chunks(&out);
    let mut widths: Vec<usize> = json["images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|img| {
            let view = &json["bufferViews"][img["bufferView"].as_u64().unwrap() as usize];
            let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
            let end = start + view["byteLength"].as_u64().unwrap() as usize;
            png_values(&bin[start..end]).1
        })
        .collect();
    widths.sort_unstable();
    // The scene is 30.5 wide: the big sphere (20) gets 512 · 20 / 30.5 →
    // 512, the small one (1) 512 / 30.5 → 32.
    assert_eq!(widths, [32, 512], "{}", json["images"]);
}
