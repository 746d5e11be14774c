//! The whole language: the lexer's reserved words are exactly the 108 of
//! `spec/KEYWORDS.txt`, and a scene that uses every one of them in a valid
//! place (`tests/in/language/all-keywords.ray`) checks clean, with the
//! model the spec says (aliases, "last wins"/"first wins", binding by
//! LANGUAGE.md §13, the reference's defaults).

use std::collections::BTreeSet;

use serde_json::Value;

use crate::common::{assert_snapshot, root, run_in};

const SCENE: &str = "tests/in/language/all-keywords.ray";

fn spec_keywords() -> BTreeSet<String> {
    let path = root().join("../shared/spec/KEYWORDS.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect()
}

#[test]
fn the_lexer_knows_exactly_the_specs_keywords() {
    use rayshade::syntax::token::Keyword;
    let spec = spec_keywords();
    assert_eq!(spec.len(), 108);
    let ours: BTreeSet<String> = Keyword::ALL
        .iter()
        .map(|k| k.as_str().to_string())
        .collect();
    assert_eq!(ours, spec);
    for word in &spec {
        let k = Keyword::from_word(word.as_bytes()).unwrap_or_else(|| panic!("`{word}`"));
        assert_eq!(k.as_str(), word);
    }
    // Longer or misspelt words are names (LANGUAGE.md §2.5, §7, §4.3).
    for word in [
        "spheres",
        "samples",
        "rotd",
        "Sphere",
        "sphere1",
        "cyl",
        "x-1",
        "planet.map",
    ] {
        assert_eq!(Keyword::from_word(word.as_bytes()), None, "`{word}`");
    }
}

/// The words of a scene outside comments (letters first, then letters,
/// digits, `.`, `_`, `-`).
fn words(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = text;
    let mut code = String::new();
    while let Some(i) = rest.find("/*") {
        code.push_str(&rest[..i]);
        code.push(' ');
        rest = rest[i..].split_once("*/").map_or("", |(_, after)| after);
    }
    code.push_str(rest);
    for w in code.split(|c: char| !(c.is_ascii_alphanumeric() || "._-".contains(c))) {
        if w.starts_with(|c: char| c.is_ascii_alphabetic()) {
            out.insert(w.to_string());
        }
    }
    out
}

#[test]
fn a_scene_with_every_keyword_checks_clean() {
    let text = std::fs::read_to_string(root().join(SCENE)).expect("scene");
    let missing: Vec<String> = spec_keywords().difference(&words(&text)).cloned().collect();
    assert!(
        missing.is_empty(),
        "keywords not used in {SCENE}: {missing:?}"
    );
    // Its data files (height field, colormap, mtv image) are beside it:
    // found in the working directory when run in its folder, and in the
    // scene's folder when run from the crate root.
    for dir in [root(), root().join("tests/in/language")] {
        let scene = if dir == root() {
            SCENE
        } else {
            "all-keywords.ray"
        };
        let run = run_in(&dir, &["check", "--format", "json", scene]);
        assert_eq!(run.status, 0, "{}", run.stdout);
        let list: Vec<Value> = serde_json::from_str(&run.stdout).expect("JSON");
        let found: Vec<String> = list
            .iter()
            .map(|d| {
                format!(
                    "{} {}:{}",
                    d["code"].as_str().unwrap_or(""),
                    d["line"],
                    d["column"]
                )
            })
            .collect();
        // Only what `print` writes.
        assert_eq!(found, ["RS033 46:7"], "{}", run.stdout);
        assert_eq!(list[0]["message"], "print: 2.000000");
    }
}

fn dump() -> Value {
    let run = run_in(&root(), &["check", "-q", "--dump", SCENE]);
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert_snapshot("tests/out/dump/all-keywords.json", &run.stdout);
    serde_json::from_str(&run.stdout).expect("dump")
}

/// `"file:line:column"` → `line:column`.
fn at(span: &Value) -> String {
    let s = span.as_str().unwrap_or_else(|| panic!("a span: {span}"));
    let mut parts = s.rsplitn(3, ':');
    let col = parts.next().unwrap_or("");
    let line = parts.next().unwrap_or("");
    format!("{line}:{col}")
}

#[test]
fn the_model_of_every_keyword() {
    let v = dump();
    let s = &v["scene"];
    let counts = &v["counts"];
    // Twelve kinds of primitive; `poly` and `polygon` are one kind, the cone
    // has two radii, the spheres are the plain one, the named list's and
    // two in each CSG object.
    assert_eq!(
        counts["primitives"],
        serde_json::json!({
            "blob": 1, "box": 1, "cone": 1, "cylinder": 1, "disc": 1, "heightfield": 1,
            "plane": 1, "poly": 2, "sphere": 8, "torus": 1, "triangle": 1, "triangleuv": 1
        })
    );
    assert_eq!(
        counts["lights"], 5,
        "`light … ambient` is not a light source"
    );
    assert_eq!(counts["named_surfaces"], 3);
    assert_eq!(counts["named_objects"], 1);
    // 13 primitives, grid, union, intersect, difference and the instance;
    // the named list is not in the world.
    assert_eq!(counts["world"], 18);

    // Options: `resolution` is `screen` and the last one wins; `window`,
    // `outfile` and the report file are first-wins and given once.
    let o = &s["options"];
    assert_eq!(o["screen"]["value"], serde_json::json!({"x": 80, "y": 60}));
    assert_eq!(at(&o["screen"]["span"]), "14:1");
    assert_eq!(at(&o["screen"]["overridden"][0]), "13:1");
    assert_eq!(o["window"]["value"], serde_json::json!([0, 63, 0, 47]));
    assert_eq!(
        (o["samples"]["value"].clone(), o["jitter"]["value"].clone()),
        (3.into(), true.into())
    );
    assert_eq!(
        o["filter"]["value"],
        serde_json::json!({"kind": "box", "width": null})
    );
    assert_eq!(o["maxdepth"]["value"], 4);
    assert_eq!(o["outfile"]["value"]["written"], "out.rle");
    let report = &o["report"]["value"];
    assert_eq!(
        (
            &report["verbose"],
            &report["quiet"],
            &report["frequency"],
            &report["file"]["written"]
        ),
        (&true.into(), &true.into(), &10.into(), &"report.txt".into())
    );
    assert_eq!(o["shadowtransp"].as_array().map(Vec::len), Some(1));
    let c = &s["camera"];
    assert_eq!(
        c["fov"]["value"],
        serde_json::json!({"horizontal": 45.0, "vertical": 40.0})
    );
    assert_eq!(
        (
            &c["aperture"]["value"],
            &c["focaldist"]["value"],
            &c["eyesep"]["value"]
        ),
        (&0.1.into(), &10.0.into(), &0.5.into())
    );
    assert_eq!(s["animation"]["frames"]["value"], 2);
    assert_eq!(s["animation"]["shutter"]["value"], 0.5);

    // Lights in order; `light 0.2 ambient` is the ambient setting.
    let kinds: Vec<&str> = s["lights"]
        .as_array()
        .expect("lights")
        .iter()
        .filter_map(|l| l["kind"]["type"].as_str())
        .collect();
    assert_eq!(kinds, ["point", "directional", "extended", "spot", "area"]);
    assert_eq!(s["lights"][1]["noshadow"], true);
    assert_eq!(
        s["lights"][3]["kind"]["angles"],
        serde_json::json!({"inner": 10.0, "outer": 20.0})
    );
    assert_eq!(
        s["ambient"]["value"],
        serde_json::json!({"r": 0.2, "g": 0.2, "b": 0.2})
    );
    let effects: Vec<&str> = s["atmosphere"]["value"]["effects"]
        .as_array()
        .expect("effects")
        .iter()
        .filter_map(|e| e["kind"]["type"].as_str())
        .collect();
    assert_eq!(effects, ["fog", "mist", "fogdeck"], "stored as written");

    // Surfaces: the default, three named, and the `applysurf cursurf …`
    // copy of the default (cursurf with nothing applied = the default).
    let surf = |i: usize| &s["surfaces"][i];
    assert_eq!(surf(0)["origin"], serde_json::json!({"from": "default"}));
    assert_eq!(surf(1)["name"], "red");
    assert_eq!(surf(1)["specpow"], 20.0);
    // The aliases set the same components.
    assert_eq!(surf(2)["name"], "glassy");
    assert_eq!(
        (
            &surf(2)["reflect"],
            &surf(2)["transp"],
            &surf(2)["translucency"]
        ),
        (&0.1.into(), &0.5.into(), &0.1.into())
    );
    assert_eq!(surf(2)["noshadow"], true);
    // A new surface starts from the reference's values, not zeros (§10.2).
    assert_eq!(
        (&surf(2)["specpow"], &surf(2)["extinct"]),
        (&15.0.into(), &1.0.into())
    );
    assert_eq!(
        surf(3)["origin"],
        serde_json::json!({"from": "copy_of", "surface": 1})
    );
    assert_eq!(
        surf(3)["diffuse"],
        serde_json::json!({"r": 0.0, "g": 0.8, "b": 0.0})
    );
    assert_eq!(
        surf(3)["ambient"],
        surf(1)["ambient"],
        "the rest copied from red"
    );
    assert_eq!(
        surf(4)["origin"],
        serde_json::json!({"from": "copy_of", "surface": 0})
    );
    assert_eq!(
        surf(4)["ambient"],
        serde_json::json!({"r": 0.05, "g": 0.05, "b": 0.05})
    );

    // Binding (§13): explicit surfaces, `applysurf` for the rest at top
    // level (aggregates take it at their `end`), nothing inside aggregates,
    // and a height field only takes an explicit one.
    let nodes = s["nodes"].as_array().expect("nodes");
    let binding = |i: usize| nodes[i]["surface"].clone();
    let world: Vec<usize> = s["world"]
        .as_array()
        .expect("world")
        .iter()
        .map(|w| w.as_u64().expect("id") as usize)
        .collect();
    for &w in &world {
        let kind = nodes[w]["kind"]["type"].as_str().unwrap_or("");
        let expected = match kind {
            "sphere" => serde_json::json!({"how": "explicit", "surface": 1}),
            "heightfield" => serde_json::json!({"how": "explicit", "surface": 2}),
            "instance" => serde_json::json!({"how": "explicit", "surface": 3}),
            _ => serde_json::json!({"how": "applied", "surface": 4}),
        };
        assert_eq!(binding(w), expected, "world node {w} ({kind})");
        for c in nodes[w]["kind"]["children"]
            .as_array()
            .into_iter()
            .flatten()
        {
            let c = c.as_u64().expect("id") as usize;
            assert!(binding(c).is_null(), "member {c} of {kind} is unbound");
        }
    }
    // The instance: four transforms (the rotation animated), sixteen
    // textures in order, `texture wood scale …` keeping its own scale.
    let inst = &nodes[*world.last().expect("world")];
    assert_eq!(inst["kind"]["type"], "instance");
    let steps: Vec<&str> = inst["transforms"]
        .as_array()
        .expect("transforms")
        .iter()
        .filter_map(|t| t["type"].as_str())
        .collect();
    assert_eq!(steps, ["translate", "scale", "rotate", "matrix"]);
    assert!(
        inst["transforms"][2]["degrees"].is_u64(),
        "an expression id: {}",
        inst["transforms"][2]
    );
    let textures: Vec<&str> = inst["textures"]
        .as_array()
        .expect("textures")
        .iter()
        .filter_map(|t| t["kind"]["type"].as_str())
        .collect();
    assert_eq!(
        textures,
        [
            "checker", "blotch", "bump", "marble", "fbm", "fbmbump", "wood", "gloss", "cloud",
            "sky", "stripe", "windy", "mount", "image", "image", "image"
        ]
    );
    assert_eq!(inst["textures"][6]["transforms"][0]["type"], "scale");
    let image = &inst["textures"][13]["kind"];
    assert_eq!(
        (
            &image["component"],
            &image["range_hi"],
            &image["range_lo"],
            &image["smooth"]
        ),
        (&"diffuse".into(), &1.0.into(), &0.0.into(), &true.into())
    );
    assert_eq!(image["mapping"]["kind"], "planar");
    assert_eq!(inst["textures"][14]["kind"]["textsurf"], 1);
    assert_eq!(inst["textures"][15]["kind"]["mapping"]["kind"], "spherical");
    // Every data file was found.
    let text = serde_json::to_string(&v).expect("JSON");
    for f in ["hf.dat", "cmap.txt", "img.mtv"] {
        assert!(
            text.contains(&format!("tests/in/language/{f}\"")),
            "{f} resolved"
        );
    }
}
