//! The shared corpus through the binary: the 14 rayshade 4.0 examples (two
//! of them include files) and the 13 SPD scenes.
//!
//! * `rayshade check` of each exits 0 with no error; the warnings and
//!   advisories per file are a snapshot (`tests/out/corpus/warnings.txt`).
//! * `rayshade check --dump` of a handful is compared in full with committed
//!   JSON (`tests/out/dump/*.json`).
//! * For every file, the dump's counts (primitives by kind, lights, named
//!   surfaces, named objects, world members, transforms, textures) are
//!   verified against a second, independent method: a small keyword
//!   counter over the text (its own tiny preprocessor for the four cpp
//!   scenes, comments skipped, rayshade's word rule), with the documented
//!   adjustments (a `cone` with equal radii is a cylinder; primitives the
//!   reference drops as degenerate are in `dropped`, not in the graph;
//!   named objects are not world members). For the SPD scenes both are also
//!   checked against the table in `spd/README.md`, and for the examples the
//!   kinds of primitive against those the original program intersected
//!   (`rayshade4-examples/reference/stats.json`). The counts of every file
//!   are a snapshot too (`tests/out/corpus/counts.txt`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{assert_snapshot, corpus, root, run_in};

const EXAMPLES: &str = "rayshade4-examples";
const SPD: &str = "spd";

/// Include files, not scenes: they only define named objects.
const INCLUDE_FILES: [&str; 2] = ["ashtray.def.ray", "glass.def.ray"];

/// Scenes whose dump is a committed snapshot: CSG, animation, a busy
/// example with grids and textures, an `#include`, macros and a colormap, a
/// height field, and SPD's coverage scene.
const FULL_DUMPS: [&str; 7] = [
    "rayshade4-examples/csg.ray",
    "rayshade4-examples/coin.ray",
    "rayshade4-examples/mtv.ray",
    "rayshade4-examples/glass.ray",
    "rayshade4-examples/planet.ray",
    "spd/sombrero.ray",
    "spd/sample.ray",
];

/// `../shared/corpus/DIR/*.ray`, sorted, as paths relative to the crate
/// root (the form diagnostics and dumps then show).
fn scenes(dir: &str) -> Vec<String> {
    let full = corpus().join(dir);
    let mut names: Vec<String> = std::fs::read_dir(&full)
        .unwrap_or_else(|e| panic!("{}: {e}; ../shared must be beside the repo", full.display()))
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ray"))
        .collect();
    names.sort();
    names.into_iter().map(|n| format!("{dir}/{n}")).collect()
}

fn all_scenes() -> Vec<String> {
    let mut v = scenes(EXAMPLES);
    v.extend(scenes(SPD));
    v
}

/// The path of a corpus file relative to the crate root.
fn rel(scene: &str) -> String {
    format!("../shared/corpus/{scene}")
}

fn file_name(scene: &str) -> &str {
    scene.rsplit('/').next().unwrap_or(scene)
}

#[test]
fn corpus_is_all_there() {
    let examples = scenes(EXAMPLES);
    let spd = scenes(SPD);
    assert_eq!(examples.len(), 14, "{examples:?}");
    assert_eq!(spd.len(), 13, "{spd:?}");
}

// ------------------------------------------------------------ check

#[test]
fn every_scene_checks_without_errors() {
    let mut report = String::new();
    let mut failures = Vec::new();
    for scene in all_scenes() {
        let path = rel(&scene);
        // A high cap so that lattice's 7282 warnings are all kept and counted.
        let run = run_in(
            &root(),
            &["check", "--format", "json", "--max-errors", "1000", &path],
        );
        let list: Vec<Value> = serde_json::from_str(&run.stdout).expect("a JSON array");
        let errors: Vec<&Value> = list.iter().filter(|d| d["severity"] == "error").collect();
        if run.status != 0 || !errors.is_empty() {
            failures.push(format!("{scene}: exit {}, errors {errors:?}", run.status));
        }
        // Every diagnostic is in the scene's own files.
        for d in &list {
            let file = d["file"].as_str().unwrap_or("");
            assert!(file.starts_with("../shared/corpus/"), "{scene}: {d}");
        }
        report.push_str(&summarize(&scene, &list));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_snapshot("tests/out/corpus/warnings.txt", &report);
}

/// One block per file: each code with its count, and the first three
/// places and messages.
fn summarize(scene: &str, list: &[Value]) -> String {
    let mut by_code: BTreeMap<String, Vec<&Value>> = BTreeMap::new();
    for d in list {
        let key = format!(
            "{} {}",
            d["code"].as_str().unwrap_or("?"),
            d["severity"].as_str().unwrap_or("?")
        );
        by_code.entry(key).or_default().push(d);
    }
    let mut s = format!("{scene}: {} diagnostics\n", list.len());
    for (code, ds) in by_code {
        s.push_str(&format!("  {code} × {}\n", ds.len()));
        for d in ds.iter().take(3) {
            let file = d["file"]
                .as_str()
                .unwrap_or("")
                .trim_start_matches("../shared/corpus/");
            s.push_str(&format!(
                "    {file}:{}:{} {}\n",
                d["line"],
                d["column"],
                d["message"].as_str().unwrap_or("")
            ));
        }
    }
    s
}

#[test]
fn include_files_only_warn_that_nothing_is_rendered() {
    for name in INCLUDE_FILES {
        let path = rel(&format!("{EXAMPLES}/{name}"));
        let run = run_in(&root(), &["check", "--format", "json", &path]);
        assert_eq!(run.status, 0, "{name}");
        let list: Vec<Value> = serde_json::from_str(&run.stdout).expect("JSON");
        let codes: Vec<&str> = list.iter().filter_map(|d| d["code"].as_str()).collect();
        assert_eq!(codes, ["RS030"], "{name}");
        assert_eq!(list[0]["severity"], "warning");
    }
}

#[test]
fn lattice_warns_for_every_surface_redefinition() {
    // spd/README.md: "lattice gives 7282 "Redefinition of "txtNNN" surface."
    // warnings (8281 definitions − 999 names)". Taken from the text.
    let readme = std::fs::read_to_string(corpus().join("spd/README.md")).expect("README");
    let n: usize = readme
        .split("lattice gives ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("the README's lattice figure");
    let run = run_in(
        &root(),
        &[
            "check",
            "--format",
            "json",
            "--max-errors",
            "1000",
            &rel("spd/lattice.ray"),
        ],
    );
    let list: Vec<Value> = serde_json::from_str(&run.stdout).expect("JSON");
    assert_eq!(list.len(), n);
    assert!(list
        .iter()
        .all(|d| d["code"] == "RS024" && d["severity"] == "warning"));
    // Each one says where the name was first defined.
    assert!(list.iter().all(
        |d| d["notes"][0]["message"] == "first defined here" && d["notes"][0]["line"].is_u64()
    ));
}

// ------------------------------------------------------------ dumps

fn dump(scene: &str) -> (String, Value) {
    let run = run_in(&root(), &["check", "-q", "--dump", &rel(scene)]);
    assert_eq!(run.status, 0, "{scene}: {}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).unwrap_or_else(|e| panic!("{scene}: {e}"));
    (run.stdout, v)
}

#[test]
fn full_dumps_match_the_snapshots() {
    for scene in FULL_DUMPS {
        let (text, v) = dump(scene);
        assert_eq!(v["format"], "rayshade-scene");
        assert_eq!(v["version"], 1);
        assert_eq!(v["file"], rel(scene));
        let name = file_name(scene).trim_end_matches(".ray");
        assert_snapshot(&format!("tests/out/dump/{name}.json"), &text);
    }
}

/// The transforms and textures of a dump: on nodes, on textures, and the
/// ignored ones after `eyep`.
fn dump_transforms_and_textures(v: &Value) -> (usize, usize) {
    let len = |x: &Value| x.as_array().map_or(0, Vec::len);
    let mut transforms = len(&v["scene"]["camera"]["eyep_transforms"]);
    let mut textures = 0;
    for n in v["scene"]["nodes"].as_array().into_iter().flatten() {
        transforms += len(&n["transforms"]);
        for t in n["textures"].as_array().into_iter().flatten() {
            textures += 1;
            transforms += len(&t["transforms"]);
        }
    }
    (transforms, textures)
}

/// What the dump says, in the counter's terms.
#[derive(Debug, Default, PartialEq, Eq)]
struct Counts {
    /// Primitive kind → number written (dropped ones included).
    prims: BTreeMap<String, usize>,
    lights: usize,
    named_surfaces: usize,
    named_objects: usize,
    world: usize,
    transforms: usize,
    textures: usize,
}

fn counts_of_dump(v: &Value) -> Counts {
    let c = &v["counts"];
    let n = |x: &Value| x.as_u64().expect("a count") as usize;
    let mut prims: BTreeMap<String, usize> = c["primitives"]
        .as_object()
        .expect("primitives")
        .iter()
        .map(|(k, v)| (k.clone(), n(v)))
        .collect();
    // Dropped primitives were written but are not in the graph.
    for d in v["scene"]["dropped"].as_array().into_iter().flatten() {
        *prims
            .entry(d["kind"].as_str().expect("kind").to_string())
            .or_default() += 1;
    }
    assert_eq!(
        v["scene"]["dropped"].as_array().map_or(0, Vec::len),
        n(&c["dropped"])
    );
    let (transforms, textures) = dump_transforms_and_textures(v);
    Counts {
        prims,
        lights: n(&c["lights"]),
        named_surfaces: n(&c["named_surfaces"]),
        named_objects: n(&c["named_objects"]),
        world: n(&c["world"]),
        transforms,
        textures,
    }
}

#[test]
fn dump_counts_agree_with_a_keyword_count() {
    let mut table = String::from(
        "# file: primitives | lights | named surfaces | named objects | world | transforms | textures\n",
    );
    let mut failures = Vec::new();
    for scene in all_scenes() {
        let (_, v) = dump(&scene);
        let from_dump = counts_of_dump(&v);
        let counted = count_keywords(&corpus().join(&scene));
        if from_dump != counted {
            failures.push(format!(
                "{scene}:\n  dump    {from_dump:?}\n  counted {counted:?}"
            ));
        }
        // The envelope's own figures are consistent with the scene.
        let c = &v["counts"];
        let s = &v["scene"];
        let len = |x: &Value| x.as_array().map_or(0, Vec::len);
        assert_eq!(
            c["nodes"].as_u64(),
            Some(len(&s["nodes"]) as u64),
            "{scene}"
        );
        assert_eq!(
            c["world"].as_u64(),
            Some(len(&s["world"]) as u64),
            "{scene}"
        );
        assert_eq!(
            c["lights"].as_u64(),
            Some(len(&s["lights"]) as u64),
            "{scene}"
        );
        assert_eq!(
            c["surfaces"].as_u64(),
            Some(len(&s["surfaces"]) as u64 - 1),
            "{scene}"
        );
        let prims: Vec<String> = from_dump
            .prims
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        table.push_str(&format!(
            "{}: {} | {} | {} | {} | {} | {} | {}\n",
            scene,
            prims.join(", "),
            from_dump.lights,
            from_dump.named_surfaces,
            from_dump.named_objects,
            from_dump.world,
            from_dump.transforms,
            from_dump.textures
        ));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_snapshot("tests/out/corpus/counts.txt", &table);
}

// ------------------------------------------------------------ SPD README

/// One row of the table in `spd/README.md`.
#[derive(Debug)]
struct ReadmeRow {
    bytes: usize,
    lines: usize,
    sphere: usize,
    polygon: usize,
    triangle: usize,
    cylinder_form: usize,
    true_cone: usize,
    torus: usize,
    heightfield: usize,
    surfaces: usize,
    lights: usize,
    reflect: usize,
    transp: usize,
    transforms: usize,
}

/// The leading integer of a cell (`8281 (999 distinct names)` → 8281).
fn lead(cell: &str) -> usize {
    let digits: String = cell
        .trim()
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits
        .parse()
        .unwrap_or_else(|_| panic!("no number in `{cell}`"))
}

fn readme_table() -> BTreeMap<String, ReadmeRow> {
    let text = std::fs::read_to_string(corpus().join("spd/README.md")).expect("spd/README.md");
    let mut rows = BTreeMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | file | command | size | bytes | lines | sphere | polygon | triangle |
        //   cone cyl / true | torus | hf | surface defs | lights | reflect / transp | transforms |
        if cells.len() != 17 || !cells[1].contains(".ray") {
            continue;
        }
        let file = cells[1].split_whitespace().next().unwrap_or("").to_string();
        let pair = |c: &str| -> (usize, usize) {
            let (a, b) = c.split_once('/').unwrap_or((c, "0"));
            (lead(a), lead(b))
        };
        let (cylinder_form, true_cone) = pair(cells[9]);
        let (reflect, transp) = pair(cells[14]);
        rows.insert(
            file,
            ReadmeRow {
                bytes: lead(cells[4]),
                lines: lead(cells[5]),
                sphere: lead(cells[6]),
                polygon: lead(cells[7]),
                triangle: lead(cells[8]),
                cylinder_form,
                true_cone,
                torus: lead(cells[10]),
                heightfield: lead(cells[11]),
                surfaces: lead(cells[12]),
                lights: lead(cells[13]),
                reflect,
                transp,
                transforms: lead(cells[15]),
            },
        );
    }
    rows
}

#[test]
fn spd_counts_agree_with_the_readme() {
    let table = readme_table();
    assert_eq!(table.len(), 13, "{:?}", table.keys().collect::<Vec<_>>());
    let mut failures = Vec::new();
    for scene in scenes(SPD) {
        let name = file_name(&scene);
        let row = table
            .get(name)
            .unwrap_or_else(|| panic!("{name} in the README table"));
        let path = corpus().join(&scene);
        let text = std::fs::read_to_string(&path).expect("scene");
        let (_, v) = dump(&scene);
        let d = counts_of_dump(&v);
        let p = |k: &str| d.prims.get(k).copied().unwrap_or(0);
        let words = words_of(&text);
        let kw = |k: &str| words.iter().filter(|w| w.as_str() == k).count();
        let checks: [(&str, usize, usize); 14] = [
            ("bytes", row.bytes, text.len()),
            ("lines", row.lines, text.lines().count()),
            ("sphere", row.sphere, p("sphere")),
            ("polygon", row.polygon, p("poly")),
            ("triangle", row.triangle, p("triangle")),
            ("cone: cylinder-form", row.cylinder_form, p("cylinder")),
            ("cone: true cone", row.true_cone, p("cone")),
            ("torus", row.torus, p("torus")),
            ("heightfield", row.heightfield, p("heightfield")),
            ("surface defs", row.surfaces, d.named_surfaces),
            ("lights", row.lights, d.lights),
            // Keyword occurrences, as the README counts them.
            ("reflect", row.reflect, kw("reflect")),
            ("transp", row.transp, kw("transp")),
            ("transform keywords", row.transforms, d.transforms),
        ];
        for (what, readme, ours) in checks {
            if readme != ours {
                failures.push(format!("{name} {what}: README {readme}, ours {ours}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ------------------------------------------------------------ reference stats

#[test]
fn example_primitive_kinds_are_those_the_reference_intersected() {
    let path = corpus().join("rayshade4-examples/reference/stats.json");
    let stats: Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("stats.json")).expect("JSON");
    let mut checked = 0;
    for run in stats.as_array().expect("array") {
        if run["mode"] != "native" || run["ok"] != true {
            continue;
        }
        let name = run["scene"].as_str().expect("scene");
        // The reference's class names, lower case, in our kind names.
        let theirs: Vec<String> = run["stats"]["per_prim"]
            .as_object()
            .expect("per_prim")
            .keys()
            .map(|k| match k.as_str() {
                "Polygon" => "poly".to_string(),
                other => other.to_lowercase(),
            })
            .collect();
        let (_, v) = dump(&format!("{EXAMPLES}/{name}"));
        let mut ours: Vec<String> = v["counts"]["primitives"]
            .as_object()
            .expect("primitives")
            .keys()
            .cloned()
            .collect();
        let mut theirs = theirs;
        ours.sort();
        theirs.sort();
        assert_eq!(
            ours, theirs,
            "{name}: our kinds vs the ones the reference intersected"
        );
        checked += 1;
    }
    assert_eq!(checked, 12, "every complete example scene");
}

// ------------------------------------------------------------ the second method

/// Strips `/* */` comments (not nested, as cpp and rayshade do), keeping
/// line ends so lines still count.
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("/*") {
        out.push_str(&rest[..i]);
        out.push(' ');
        let after = &rest[i + 2..];
        let end = after.find("*/").expect("closed comments in the corpus");
        out.extend(after[..end].chars().filter(|&c| c == '\n'));
        rest = &after[end + 2..];
    }
    out.push_str(rest);
    out
}

/// A tiny preprocessor, enough for the corpus: `#include "…"` (relative to
/// the including file), `#define NAME body`, `#define NAME(x) body`,
/// `#ifdef`/`#ifndef`/`#else`/`#endif`, and substitution of C identifiers.
fn mini_cpp(
    path: &Path,
    defines: &mut BTreeMap<String, (Option<String>, String)>,
    out: &mut String,
) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut active: Vec<bool> = Vec::new();
    for line in strip_comments(&text).lines() {
        let on = active.iter().all(|&a| a);
        let t = line.trim_start();
        if let Some(d) = t.strip_prefix('#') {
            let mut words = d.split_whitespace();
            let directive = words.next().unwrap_or("");
            let arg = words.next().unwrap_or("");
            match directive {
                "ifdef" => active.push(defines.contains_key(arg)),
                "ifndef" => active.push(!defines.contains_key(arg)),
                "else" => {
                    let top = active.last_mut().expect("#else inside #if");
                    *top = !*top;
                }
                "endif" => {
                    active.pop().expect("#endif closes an #if");
                }
                "define" if on => {
                    let rest = d.trim_start()["define".len()..].trim_start();
                    let name_end = rest
                        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                        .unwrap_or(rest.len());
                    let name = rest[..name_end].to_string();
                    let after = &rest[name_end..];
                    if let Some(params) = after.strip_prefix('(') {
                        let close = params.find(')').expect("parameter list");
                        let param = params[..close].trim().to_string();
                        defines.insert(name, (Some(param), params[close + 1..].trim().to_string()));
                    } else {
                        defines.insert(name, (None, after.trim().to_string()));
                    }
                }
                "include" if on => {
                    let file = arg.trim_matches('"');
                    let dir = path.parent().unwrap_or(Path::new("."));
                    mini_cpp(&dir.join(file), defines, out);
                }
                "define" | "include" => {}
                other => panic!("the mini preprocessor does not know #{other}"),
            }
            out.push('\n');
            continue;
        }
        if on {
            out.push_str(&substitute(line, defines));
        }
        out.push('\n');
    }
}

/// Replaces macro names (C identifiers, as cpp tokenizes) in one line.
fn substitute(line: &str, defines: &BTreeMap<String, (Option<String>, String)>) -> String {
    let b = line.as_bytes();
    let mut out = String::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let word = &line[start..i];
            match defines.get(word) {
                Some((None, body)) => out.push_str(&substitute(body, defines)),
                Some((Some(param), body)) if line[i..].starts_with('(') => {
                    let close = line[i..].find(')').expect("macro call") + i;
                    let arg = line[i + 1..close].trim();
                    let expanded: Vec<&str> = body
                        .split_whitespace()
                        .map(|w| if w == param { arg } else { w })
                        .collect();
                    out.push_str(&expanded.join(" "));
                    i = close + 1;
                }
                _ => out.push_str(word),
            }
        } else if c.is_ascii_digit() {
            // A pp-number: digits, letters, dots (no macro inside).
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'.' || b[i] == b'_') {
                i += 1;
            }
            out.push_str(&line[start..i]);
        } else {
            let ch = line[i..].chars().next().expect("a character");
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Word(String),
    Num(f64),
    Other,
}

/// Rayshade's tokens, roughly: words (a letter, then letters, digits, `.`,
/// `_`, `-`), paths (words with `/`, not keywords), numbers (with a sign
/// folded in when one precedes a number directly or after blanks, as the
/// parser reads them outside parentheses), anything else.
fn tokens(text: &str) -> Vec<Tok> {
    let b = text.as_bytes();
    let word_char = |c: u8| c.is_ascii_alphanumeric() || matches!(c, b'.' | b'_' | b'-');
    let mut out = Vec::new();
    let mut i = 0;
    let mut sign: Option<f64> = None;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if c.is_ascii_alphabetic() {
            while i < b.len() && (word_char(b[i]) || b[i] == b'/') {
                i += 1;
            }
            let w = &text[start..i];
            out.push(if w.contains('/') {
                Tok::Other
            } else {
                Tok::Word(w.to_string())
            });
            sign = None;
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if j < b.len() && b[j].is_ascii_digit() {
                    i = j;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let v: f64 = text[start..i].parse().unwrap_or(f64::NAN);
            out.push(Tok::Num(sign.take().unwrap_or(1.0) * v));
        } else if c == b'/' || c == b'.' {
            // A path (`/usr/…`, `./x`): up to the next blank.
            while i < b.len() && !b[i].is_ascii_whitespace() {
                i += 1;
            }
            out.push(Tok::Other);
            sign = None;
        } else {
            i += 1;
            sign = match c {
                b'-' => Some(-1.0),
                b'+' => Some(1.0),
                _ => None,
            };
            if sign.is_none() {
                out.push(Tok::Other);
            }
        }
    }
    out
}

fn words_of(text: &str) -> Vec<String> {
    tokens(&strip_comments(text))
        .into_iter()
        .filter_map(|t| match t {
            Tok::Word(w) => Some(w),
            _ => None,
        })
        .collect()
}

const PRIMITIVES: [&str; 13] = [
    "sphere",
    "box",
    "torus",
    "blob",
    "cylinder",
    "cone",
    "disc",
    "plane",
    "triangle",
    "triangleuv",
    "poly",
    "polygon",
    "heightfield",
];
const AGGREGATES: [&str; 5] = ["list", "grid", "union", "intersect", "difference"];
const TRANSFORMS: [&str; 4] = ["translate", "scale", "rotate", "transform"];

/// The second method: counts over the preprocessed, comment-free text.
fn count_keywords(path: &Path) -> Counts {
    let mut defines = BTreeMap::new();
    let mut text = String::new();
    mini_cpp(path, &mut defines, &mut text);
    let toks = tokens(&text);
    let word = |i: usize| match toks.get(i) {
        Some(Tok::Word(w)) => Some(w.as_str()),
        _ => None,
    };
    let mut c = Counts::default();
    let mut depth = 0usize;
    // `name X` was read and its object has not started yet.
    let mut naming = false;
    for i in 0..toks.len() {
        let Some(w) = word(i) else { continue };
        let starts_object = PRIMITIVES.contains(&w) || AGGREGATES.contains(&w) || w == "object";
        // `filter box` is an option, not a primitive.
        let starts_object =
            starts_object && !(w == "box" && word(i.wrapping_sub(1)) == Some("filter"));
        if starts_object {
            if depth == 0 && !naming {
                c.world += 1;
            }
            naming = false;
        }
        if PRIMITIVES.contains(&w) && starts_object {
            let kind = match w {
                "polygon" => "poly",
                "cone" if cone_is_cylinder(&toks[i + 1..]) => "cylinder",
                other => other,
            };
            *c.prims.entry(kind.to_string()).or_default() += 1;
        }
        match w {
            _ if AGGREGATES.contains(&w) => depth += 1,
            "end" => depth -= 1,
            "name" => {
                c.named_objects += 1;
                naming = true;
            }
            "surface" => c.named_surfaces += 1,
            "light" => {
                // `light I ambient` sets the ambient light; it is no source.
                let kind = toks[i + 1..].iter().find(|t| !matches!(t, Tok::Num(_)));
                if kind != Some(&Tok::Word("ambient".into())) {
                    c.lights += 1;
                }
            }
            "texture" => c.textures += 1,
            _ if TRANSFORMS.contains(&w) => c.transforms += 1,
            _ => {}
        }
    }
    assert_eq!(depth, 0, "{}: aggregates balance", path.display());
    c
}

/// `cone [surface] r1 base r2 top`: equal radii (within the reference's
/// 1e-5) make it a cylinder.
fn cone_is_cylinder(after: &[Tok]) -> bool {
    let mut it = after.iter().peekable();
    if let Some(Tok::Word(w)) = it.peek() {
        // Only a surface name precedes the numbers in the corpus; a
        // component list would need a real parser.
        assert!(
            !["ambient", "diffuse", "specular", "specpow", "reflect", "transp", "body", "index"]
                .contains(&w.as_str()),
            "inline surface after `cone`: extend the counter"
        );
        it.next();
    }
    let nums: Vec<f64> = it
        .take(8)
        .map(|t| match t {
            Tok::Num(v) => *v,
            other => panic!("`cone` numbers expected, found {other:?}"),
        })
        .collect();
    (nums[0] - nums[4]).abs() < 1e-5
}

#[test]
fn the_counter_counts() {
    // The second method must be able to disagree: check it on text whose
    // figures are known.
    let dir = crate::common::fresh_dir("corpus-counter");
    let inc = dir.join("inc.ray");
    std::fs::write(&inc, "name n list cone 1 0 0 0 1 0 0 1 end\n").unwrap();
    let main = dir.join("main.ray");
    std::fs::write(
        &main,
        "#define R 2\n#define T(x) translate x x x\n#include \"inc.ray\"\n\
         /* sphere in a comment */ filter box\nlight 1 ambient\nlight 1 1 1 point 0 0 1\n\
         surface s diffuse 1 0 0\nsphere s R 0 0 0 T(1) texture checker s scale 1 1 1\n\
         cone 1 0 0 0 0.5 0 0 1\nobject n\npolygon 0 0 0 1 0 0 0 1 0\nheightfield dir/sphere.hf\n",
    )
    .unwrap();
    let c = count_keywords(&main);
    let prims: Vec<(&str, usize)> = c.prims.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    assert_eq!(
        prims,
        [
            ("cone", 1),
            ("cylinder", 1),
            ("heightfield", 1),
            ("poly", 1),
            ("sphere", 1)
        ]
    );
    assert_eq!((c.lights, c.named_surfaces, c.named_objects), (1, 1, 1));
    assert_eq!((c.world, c.transforms, c.textures), (5, 2, 1));
    // And through the front end the same file gives the same figures.
    let scene: PathBuf = main.strip_prefix(root()).unwrap().to_path_buf();
    let run = run_in(
        &root(),
        &["check", "-q", "--dump", &scene.to_string_lossy()],
    );
    let v: Value = serde_json::from_str(&run.stdout).expect("dump");
    assert_eq!(counts_of_dump(&v), c);
}
