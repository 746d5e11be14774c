//! The `.ray` writer: every corpus scene read, written and read again gives
//! the same scene model (the `--dump` JSON without spans), plain and with
//! `--expand`; the written text needs no preprocessor; numbers survive
//! exactly; random scenes round-trip (property test).

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rayshade::converters::ray::{write_scene, write_scene_reporting, WriteOptions};
use rayshade::diagnostic::{Diagnostics, Severity};
use rayshade::load::{load_scene, load_scene_with, LoadOptions};
use rayshade::scene::Scene;
use rayshade::syntax::preprocess::MemoryLoader;
use serde_json::Value;

use crate::common::corpus;

/// Every `.ray` scene of the corpus (both folders), include files excluded.
pub fn corpus_scenes() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["rayshade4-examples", "spd"] {
        let mut names: Vec<PathBuf> = std::fs::read_dir(corpus().join(dir))
            .expect("../shared/corpus beside the repo")
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                let n = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                n.ends_with(".ray") && !n.ends_with(".def.ray")
            })
            .collect();
        names.sort();
        out.extend(names);
    }
    out
}

/// How the corpus scenes are read: the two scenes with an external image
/// get the test image (`-P -DIMAGEFILE=…`).
pub fn load_options(path: &Path) -> LoadOptions {
    let mut o = LoadOptions::default();
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name == "ashtray.ray" || name == "stripe.ray" {
        let image = corpus()
            .join("rayshade4-examples/reference/textures/testimage.mtv")
            .canonicalize()
            .expect("test image");
        let rest = o
            .preprocess
            .apply_cpp_args(&format!("-DIMAGEFILE={}", image.display()));
        assert!(rest.is_empty());
    }
    o
}

/// The model as JSON without what is not the scene: spans (positions of
/// the text), the spans of overridden settings and ignored `eyep`
/// transforms, resolved data-file paths, and the list of dropped
/// degenerate objects (the model keeps no parameters for them, so the
/// writer cannot write them; it says so, RS974).
pub fn normalized(scene: &Scene) -> Value {
    let mut v = serde_json::to_value(scene).expect("scene serializes");
    strip(&mut v);
    if let Some(o) = v.as_object_mut() {
        o.remove("dropped");
        if let Some(cam) = o.get_mut("camera").and_then(Value::as_object_mut) {
            cam.remove("eyep_transforms");
        }
        // Each `shadowtransp` toggles: the count is the meaning.
        if let Some(opts) = o.get_mut("options").and_then(Value::as_object_mut) {
            if let Some(list) = opts.get("shadowtransp").and_then(Value::as_array) {
                let n = list.len();
                opts.insert("shadowtransp".into(), Value::from(n));
            }
        }
    }
    v
}

fn strip(v: &mut Value) {
    match v {
        Value::Object(map) => {
            map.retain(|k, _| {
                k != "span" && !k.ends_with("_span") && k != "overridden" && k != "resolved"
            });
            for (_, x) in map.iter_mut() {
                strip(x);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(strip),
        _ => {}
    }
}

/// Reads `text` as if it were the file at `path` (same directory for data
/// files), with cpp as the reference runs it.
pub fn reread(path: &Path, text: &str) -> (Scene, Diagnostics) {
    let loader = MemoryLoader::new().with(path, text.as_bytes().to_vec());
    let loaded =
        load_scene_with(path, &loader, &LoadOptions::default()).expect("in-memory file reads");
    (loaded.scene, loaded.diagnostics)
}

fn errors(d: &Diagnostics) -> Vec<String> {
    d.iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| format!("{}: {}", d.code.code, d.message))
        .collect()
}

/// The first place two JSON values differ, as a path.
pub fn first_difference(a: &Value, b: &Value, path: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, va) in x {
                match y.get(k) {
                    Some(vb) => {
                        if let Some(d) = first_difference(va, vb, &format!("{path}.{k}")) {
                            return Some(d);
                        }
                    }
                    None => return Some(format!("{path}.{k}: only before")),
                }
            }
            y.keys()
                .find(|k| !x.contains_key(*k))
                .map(|k| format!("{path}.{k}: only after"))
        }
        (Value::Array(x), Value::Array(y)) => {
            for (i, (va, vb)) in x.iter().zip(y).enumerate() {
                if let Some(d) = first_difference(va, vb, &format!("{path}[{i}]")) {
                    return Some(d);
                }
            }
            (x.len() != y.len())
                .then(|| format!("{path}: {} items before, {} after", x.len(), y.len()))
        }
        _ => (a != b).then(|| format!("{path}: {a} before, {b} after")),
    }
}

/// Writes, reads back and compares; returns the written text.
pub fn assert_round_trip(path: &Path, scene: &Scene, options: &WriteOptions) -> String {
    let mut diags = Diagnostics::new();
    let text = write_scene_reporting(scene, options, &mut diags);
    assert!(
        errors(&diags).is_empty(),
        "{}: writer errors {:?}",
        path.display(),
        errors(&diags)
    );
    let (again, d) = reread(path, &text);
    assert!(
        errors(&d).is_empty(),
        "{}: the written text has errors {:?}\n{text}",
        path.display(),
        errors(&d)
    );
    let (a, b) = (normalized(scene), normalized(&again));
    if let Some(diff) = first_difference(&a, &b, "") {
        panic!(
            "{} (expand: {}): the model changed at {diff}\n--- written\n{}",
            path.display(),
            options.expand,
            text.chars().take(4000).collect::<String>()
        );
    }
    text
}

#[test]
fn corpus_round_trips() {
    let scenes = corpus_scenes();
    assert_eq!(scenes.len(), 25, "{scenes:?}");
    for path in scenes {
        let loaded = load_scene(&path, &load_options(&path)).expect("corpus file reads");
        assert!(
            errors(&loaded.diagnostics).is_empty(),
            "{}: {:?}",
            path.display(),
            errors(&loaded.diagnostics)
        );
        for expand in [false, true] {
            let options = WriteOptions {
                expand,
                ..WriteOptions::default()
            };
            let text = assert_round_trip(&path, &loaded.scene, &options);
            // What the writer writes needs no cpp: no directives, no
            // `//` comments.
            assert!(
                !text
                    .lines()
                    .any(|l| l.trim_start().starts_with('#') || l.contains("//")),
                "{}",
                path.display()
            );
            // Writing is a fixed point: the re-read scene writes the same text.
            let (again, _) = reread(&path, &text);
            assert_eq!(
                write_scene(&again, &options),
                text,
                "{}: writing is not stable",
                path.display()
            );
        }
    }
}

#[test]
fn expand_writes_the_defaults() {
    let path = corpus().join("rayshade4-examples/boxball.ray");
    let scene = load_scene(&path, &LoadOptions::default())
        .expect("reads")
        .scene;
    let plain = write_scene(&scene, &WriteOptions::default());
    let expanded = write_scene(
        &scene,
        &WriteOptions {
            expand: true,
            ..WriteOptions::default()
        },
    );
    for item in [
        "maxdepth 5",
        "contrast 0.2 0.15 0.3",
        "framelength 1",
        "cutoff 0.002",
    ] {
        assert!(expanded.contains(item), "{item}\n{expanded}");
        assert!(!plain.contains(item), "{item}\n{plain}");
    }
}

/// Reads a snippet (written to an in-memory file).
fn scene_of(text: &str) -> Scene {
    let path = Path::new("snippet.ray");
    let (scene, d) = reread(path, text);
    assert!(errors(&d).is_empty(), "{text}: {:?}", errors(&d));
    scene
}

fn round_trip_snippet(text: &str) -> String {
    let scene = scene_of(text);
    assert_round_trip(Path::new("snippet.ray"), &scene, &WriteOptions::default());
    assert_round_trip(
        Path::new("snippet.ray"),
        &scene,
        &WriteOptions {
            expand: true,
            ..WriteOptions::default()
        },
    );
    write_scene(&scene, &WriteOptions::default())
}

#[test]
fn numbers_survive_exactly() {
    let text = round_trip_snippet(
        "sphere 0.1 1e-7 1e300 -0\n\
         sphere 0.30000000000000004 2.5e-3 -1.7976931348623157e308 123456789.123\n\
         sphere 1 .5 5. 0.000001\n",
    );
    for s in [
        "0.1 1e-7 1e300 -0",
        "0.30000000000000004",
        "-1.7976931348623157e308",
        "1e-6",
    ] {
        assert!(text.contains(s), "{s}\n{text}");
    }
}

#[test]
fn lexical_pitfalls_are_avoided() {
    // A name with a hyphen, a variable divided by another (written with
    // spaces: `a/b` would be one path word), negative constants under `^`.
    let text = round_trip_snippet(
        "define a 2\n\
         define b (2 * time)\n\
         define x-1 (b / 2)\n\
         surface my-red diffuse 1 0 0\n\
         sphere my-red 1 0 0 0 translate (x-1 - 1) (-2 ^ b) ((-2) ^ b)\n\
         sphere my-red 1 0 0 0 rotate 0 0 1 (linear(0, 0, 30, 360) % 7) scale 1 (hypot(b, 2)) (sin(-b))\n",
    );
    assert!(text.contains("(x-1 - 1)"), "{text}");
    assert!(text.contains("(b / 2)"), "{text}");
    assert!(text.contains("(-2) ^ b"), "{text}");
    assert!(
        text.contains("-(2 ^ b)") || text.contains("-2 ^ b"),
        "{text}"
    );
}

#[test]
fn surfaces_bindings_and_scopes_survive() {
    round_trip_snippet(
        "surface red diffuse 1 0 0\n\
         surface dull red specular 0 0 0\n\
         surface blank\n\
         applysurf red\n\
         sphere 1 0 0 0\n\
         sphere cursurf 1 0 0 0\n\
         sphere cursurf diffuse 0 1 0 1 2 0 0\n\
         heightfield ../shared/corpus/spd/nothing.hf\n\
         list\n\
             sphere 1 0 0 0\n\
             surface inner red reflect 0.5\n\
             applysurf diffuse 0 0 1\n\
             sphere 1 0 0 0\n\
             name ball sphere inner 1 0 0 0\n\
             object ball translate 1 0 0\n\
         end scale 2 2 2\n\
         applysurf specular 1 1 1 noshadow\n\
         object red ball\n\
         object diffuse 0 0 1 ball texture checker red scale 2 2 2\n\
         union sphere 1 0 0 0 box 0 0 0 1 1 1 end\n\
         sphere red diffuse 1 0 0 1 0 0 0\n\
         sphere translu 0.5 1 1 1 20 transp 0.5 index 1.33 extinct 0.9 body 0.9 0.9 1 1 0 0 0\n",
    );
}

#[test]
fn options_lights_and_textures_survive() {
    round_trip_snippet(
        "eyep 0 -20 5\nlookp 0 0 1\nup 0 0 1\nfov 50 30\naperture 0.1\nfocaldist 12\neyesep 0.3\n\
         screen 320 240\nwindow 0 100 0 100\ncrop 0 1 0 0.5\nsample 4 nojitter\nfilter gauss 2\n\
         contrast 0.1 0.1 0.1\ncutoff 0.01 0.02 0.03\nmaxdepth 7\nbackground 0.1 0.2 0.3\n\
         outfile out.rle\nreport verbose quiet 5 log.txt\nshadowtransp\nshadowtransp\nshadowtransp\n\
         frames 10\nstarttime 1\nshutter 0.5\nframelength 2\n\
         light 0.3 ambient\nlight 1 0.5 0.5 point 1 2 3\nlight 1 directional 1 -1 1 noshadow\n\
         light 1 extended 0.5 0 0 10\nlight 1 spot 0 0 10 0 0 0 2 10 20\nlight 1 spot 0 0 10 0 0 0 2\n\
         light 1 area 0 0 10 1 0 10 3 0 1 10 4\n\
         atmosphere 1.5 fog 0.5 0.5 0.5 1 1 1 mist 1 1 1 2 2 2 0 3\n\
         print (2 * pi)\n\
         surface white diffuse 1 1 1\n\
         sphere 1 0 0 0\n\
             texture blotch 0.5 white texture bump 0.2 texture marble texture fbm 0 1 0.5 2 6 0\n\
             texture fbmbump 0 1 0.5 2 6 texture wood scale 0.1 0.1 0.1 texture gloss 0.7\n\
             texture cloud 1 0.5 2 6 0.1 0.9 1 texture sky 1 0.5 2 6 0.1 0.9\n\
             texture stripe white 0.1 0.2 map cylindrical 0 0 0 0 0 1 1 0 0\n\
             texture windy 1 2 3 4 5 6 7 8\n\
             texture image planet.map component diffuse range 0.8 0.1 smooth tile 2 3 map planar\n\
             texture image planet.map textsurf white map spherical 0 0 0 0 0 1 1 0 0\n\
         plane 0 0 0 0 0 1 transform 1 0 0 0 1 0 0 0 1 1 2 3 transform 2 0 0 0 2 0 0 0 2\n\
         grid 2 3 4 cone 1 0 0 0 0.5 0 0 1 cone 1 0 0 0 1 0 0 1 end\n\
         difference torus 2 0.5 0 0 0 0 0 1 disc 1 0 0 0 0 0 1 end\n\
         intersect blob 0.5 1 1 0 0 0 1 1 0.5 0 0 sphere 1 0 0 0 end\n\
         list triangle 0 0 0 1 0 0 0 1 0 triangle 0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1\n\
         triangleuv 0 0 0 0 0 1 0 0 1 0 0 0 0 1 1 0 0 1 0 0 1 0 1 1 poly 0 0 0 1 0 0 1 1 0 0 1 0\n\
         cylinder 1 0 0 0 0 0 1 end\n",
    );
}

#[test]
fn reports_what_cannot_be_written() {
    let mut scene = scene_of("surface red diffuse 1 0 0\nsphere red 1 0 0 0\nsphere 0 0 0 0\n");
    scene.surfaces[1].name = Some("my red".into());
    if let rayshade::scene::NodeKind::Sphere { radius, .. } = &mut scene.nodes[0].kind {
        *radius = f64::INFINITY;
    }
    let mut d = Diagnostics::new();
    let text = write_scene_reporting(&scene, &WriteOptions::default(), &mut d);
    let codes: Vec<&str> = d.iter().map(|d| d.code.code).collect();
    assert!(codes.contains(&"RS970"), "{codes:?}");
    assert!(codes.contains(&"RS971"), "{codes:?}");
    assert!(codes.contains(&"RS974"), "{codes:?}");
    assert!(text.contains("surface my_red"), "{text}");
}

// ---------------------------------------------------------------- property

fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-1000i32..1000).prop_map(f64::from),
        (-1e6f64..1e6),
        (1e-9f64..1e-3),
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
    ]
}

fn pos() -> impl Strategy<Value = f64> {
    prop_oneof![(0.001f64..1e4), (1e-5f64..1e-3), Just(1.0)]
}

fn vec3() -> impl Strategy<Value = String> {
    (num(), num(), num()).prop_map(|(a, b, c)| {
        let f = rayshade::converters::ray::lexical::number;
        format!("{} {} {}", f(a), f(b), f(c))
    })
}

/// A plane's normal: long enough not to be dropped as degenerate (a list
/// holding only a dropped plane is an empty list, an error).
fn normal() -> impl Strategy<Value = String> {
    (-1e6f64..1e6, -1e6f64..1e6, -1e6f64..1e6)
        .prop_filter("not degenerate", |(a, b, c)| {
            a.abs().max(b.abs()).max(c.abs()) > 1e-3
        })
        .prop_map(|(a, b, c)| {
            let f = rayshade::converters::ray::lexical::number;
            format!("{} {} {}", f(a), f(b), f(c))
        })
}

/// A random valid item: primitives with random numbers and surfaces,
/// transforms with animated expressions, nested lists.
fn item() -> impl Strategy<Value = String> {
    let f = rayshade::converters::ray::lexical::number;
    let leaf = prop_oneof![
        (pos(), vec3()).prop_map(move |(r, c)| format!("sphere {} {c}", f(r))),
        (pos(), vec3(), 0u8..3).prop_map(move |(r, c, s)| {
            let surf = ["", "red ", "diffuse 0.5 0.5 0.1 "][s as usize];
            format!("sphere {surf}{} {c} translate (time * {}) 0 0", f(r), f(r))
        }),
        (vec3(), num()).prop_map(move |(c, a)| format!(
            "box 0 0 0 1 1 1 translate {c} rotate 0 0 1 {} scale 2 2 2",
            f(a)
        )),
        (vec3(), normal()).prop_map(|(a, b)| format!("plane {a} {b} translate 0 0 1")),
        (num()).prop_map(move |a| format!(
            "sphere 1 0 0 0 texture checker red translate ({} + linear(0, 0, 1, time)) 0 0",
            f(a)
        )),
    ];
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop::collection::vec(inner, 1..4)
            .prop_map(|items| format!("list\n{}\nend", items.join("\n")))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn random_scenes_round_trip(items in prop::collection::vec(item(), 1..6), look in (-100f64..100.0)) {
        let text = format!(
            "surface red diffuse 1 0 0\neyep 1e3 -1e3 1e3\nlookp {look} 0 1\n{}\n",
            items.join("\n")
        );
        let scene = scene_of(&text);
        // Planes whose normal is zero and the like are dropped: only
        // compare scenes that read without dropping.
        prop_assume!(scene.dropped.is_empty());
        assert_round_trip(Path::new("snippet.ray"), &scene, &WriteOptions::default());
    }
}
