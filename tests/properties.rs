//! Property tests of the whole front end (`load_scene_with` on in-memory
//! files): random token soup made of rayshade's own vocabulary (keywords,
//! names, numbers, punctuation, comments, `#` directives, line ends) and
//! random bytes, with the preprocessor on and off. Whatever the input:
//!
//! * nothing panics, including rendering the diagnostics (human and JSON)
//!   and writing the `--dump` JSON;
//! * every diagnostic's places (labels, notes, fix edits) are real
//!   positions in the text of a file of the unit;
//! * the source map's segments are contiguous, cover the output text, and
//!   exact segments copy their file byte for byte;
//! * the scene model keeps its documented invariants (`src/scene/mod.rs`):
//!   `surfaces[0]` is the default surface, every id is in range, CSG has two
//!   operands and aggregates at least one, the object graph is acyclic (so
//!   `Scene::walk` terminates), spans lie in the unit text.
//!
//! Case counts keep the suite to a few seconds in release; set
//! `PROPTEST_CASES` to run more.

use std::path::Path;
use std::sync::OnceLock;

use proptest::prelude::*;
use proptest::test_runner::Config;
use rayshade::diagnostic::render::{json_diagnostics, render_human, HumanOptions};
use rayshade::diagnostic::{Diagnostics, Severity};
use rayshade::load::{load_scene_with, LoadOptions, Loaded};
use rayshade::scene::{
    ANum, AVec3, AnimExpr, NodeKind, Scene, SurfaceId, SurfaceOrigin, TextureKind, Transform,
    TransformOp,
};
use rayshade::span::{FileSpan, SourceMap, Span};
use rayshade::syntax::preprocess::{MemoryLoader, PreprocessOptions};

use crate::common::root;

/// The 108 reserved words, from the language spec (not from the lexer).
fn keywords() -> &'static [String] {
    static WORDS: OnceLock<Vec<String>> = OnceLock::new();
    WORDS.get_or_init(|| {
        let path = root().join("../shared/spec/KEYWORDS.txt");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let words: Vec<String> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(str::to_string)
            .collect();
        assert_eq!(words.len(), 108, "KEYWORDS.txt lists the 108 words");
        words
    })
}

const NAMES: &[&str] = &[
    "a",
    "red",
    "s1",
    "x-1",
    "planet.map",
    "dir/file.ray",
    "./hf.dat",
    "pi",
    "time",
    "frame",
    "sin",
    "hypot",
    "linear",
    "rtod",
    "A",
    "F",
    "obj",
    "glass",
    "txt001",
    "e",
];

const NUMBERS: &[&str] = &[
    "0",
    "1",
    "2",
    "-1",
    "+3",
    "2.5",
    ".5",
    "1.",
    "1e5",
    "2.5E-3",
    "1e999",
    "1.5.3",
    "0x10",
    "3-2",
    "1e",
    "00",
    "4294967296",
    "-0",
    "1e-400",
];

const PUNCT: &[&str] = &[
    "(", ")", "(", ")", ",", "+", "-", "*", "/", "%", "^", "{", ";", "\"", "#", "=", "'", "\\",
];

const COMMENTS: &[&str] = &["/* c */", "/*", "*/", "// line", "/* a\nb */", "/**/"];

/// Directives (each on its own line) and macro uses.
const CPP: &[&str] = &[
    "\n#define A sphere 1 0 0 0\n",
    "\n#define B A A\n",
    "\n#define F(x) x x\n",
    "\n#define G(x, y) x ## y #x\n",
    "\n#define V(...) __VA_ARGS__\n",
    "\n#undef A\n",
    "\n#include \"inc.ray\"\n",
    "\n#include \"main.ray\"\n",
    "\n#include <nope.ray>\n",
    "\n#if 1\n",
    "\n#if (2 + 3) * 4 > A\n",
    "\n#if 1 / 0\n",
    "\n#ifdef A\n",
    "\n#ifndef A\n",
    "\n#elif 0\n",
    "\n#else\n",
    "\n#endif\n",
    "\n#line 10 \"x.ray\"\n",
    "\n#line 0\n",
    "\n# 5 \"y.ray\" 1\n",
    "\n#error e\n",
    "\n#warning w\n",
    "\n#pragma once\n",
    "\n#\n",
    "\n#bogus\n",
    "A",
    "B",
    "F(",
    "F(1)",
    "G(a, b)",
    "V(1, 2)",
    "__LINE__",
    "__FILE__",
];

const SPACE: &[&str] = &[" ", " ", " ", "\n", "\t", "\r\n", "", "\u{e9}", "\u{1F600}"];

fn pick(list: &'static [&'static str]) -> impl Strategy<Value = String> {
    prop::sample::select(list).prop_map(str::to_string)
}

fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::sample::select(keywords()).prop_map(|k| k.clone()),
        2 => pick(NAMES),
        4 => pick(NUMBERS),
        2 => pick(PUNCT),
        1 => pick(COMMENTS),
        2 => pick(CPP),
    ]
}

/// Tokens joined by random white space (or none).
fn soup(max: usize) -> impl Strategy<Value = String> {
    prop::collection::vec((token(), pick(SPACE)), 0..max).prop_map(|v| {
        let mut s = String::new();
        for (t, sep) in v {
            s.push_str(&t);
            s.push_str(&sep);
        }
        s
    })
}

/// Random bytes, mostly printable ASCII (so some of them lex), sometimes
/// anything.
fn bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..300),
        prop::collection::vec(
            prop_oneof![
                8 => 0x20u8..0x7f,
                2 => Just(b'\n'),
                1 => Just(b'\r'),
                1 => Just(b'\t'),
                1 => any::<u8>(),
            ],
            0..600
        ),
    ]
}

/// Loads `main.ray` (and `inc.ray`) from memory.
fn load(main: &[u8], inc: &[u8], cpp: bool) -> Loaded {
    let loader = MemoryLoader::new()
        .with("main.ray", main.to_vec())
        .with("inc.ray", inc.to_vec());
    let options = LoadOptions {
        preprocess: PreprocessOptions {
            enabled: cpp,
            ..PreprocessOptions::default()
        },
        ..LoadOptions::default()
    };
    load_scene_with(Path::new("main.ray"), &loader, &options).expect("main.ray is in memory")
}

// ------------------------------------------------------------ invariants

fn check_file_span(map: &SourceMap, span: FileSpan, what: &str) -> Result<(), String> {
    let Some(file) = map.files.get(span.file.0 as usize) else {
        return Err(format!(
            "{what}: file {} of {}",
            span.file.0,
            map.files.len()
        ));
    };
    let text = &file.text;
    let (s, e) = (span.start as usize, span.end as usize);
    if s > e || e > text.len() {
        return Err(format!(
            "{what}: {s}..{e} outside `{}` ({} bytes)",
            file.name,
            text.len()
        ));
    }
    if !text.is_char_boundary(s) || !text.is_char_boundary(e) {
        return Err(format!(
            "{what}: {s}..{e} splits a character of `{}`",
            file.name
        ));
    }
    // And it turns into a 1-based position.
    let p = file.position(span.start);
    if p.column < 1 {
        return Err(format!("{what}: column {}", p.column));
    }
    Ok(())
}

fn check_diagnostics(l: &Loaded) -> Result<(), String> {
    let map = &l.unit.map;
    for (i, d) in l.diagnostics.iter().enumerate() {
        let what = format!("diagnostic {i} {} `{}`", d.code.code, d.message);
        for (j, label) in d.labels.iter().enumerate() {
            check_file_span(map, label.span, &format!("{what} label {j}"))?;
            if label.primary != (j == 0) {
                return Err(format!("{what}: label {j} primary = {}", label.primary));
            }
        }
        for (j, note) in d.notes.iter().enumerate() {
            if let Some(span) = note.span {
                check_file_span(map, span, &format!("{what} note {j}"))?;
            }
        }
        for (j, edit) in d.fix.iter().flat_map(|f| f.edits.iter()).enumerate() {
            check_file_span(map, edit.span, &format!("{what} edit {j}"))?;
        }
    }
    // The renderers take whatever the stages produced (sorted, as the
    // command line does).
    let mut sorted = copy_of(&l.diagnostics);
    sorted.sort();
    let _ = render_human(map, &sorted, &HumanOptions::plain());
    let json = json_diagnostics(map, &sorted, Severity::Hint);
    serde_json::to_string(&json).map_err(|e| format!("JSON diagnostics: {e}"))?;
    Ok(())
}

/// A copy of a diagnostics list (it is not `Clone`).
fn copy_of(d: &Diagnostics) -> Diagnostics {
    let mut out = Diagnostics::with_cap(usize::MAX / 64);
    for x in d.iter() {
        out.push(x.clone());
    }
    out
}

fn check_source_map(text: &str, map: &SourceMap) -> Result<(), String> {
    if map.output_len as usize != text.len() {
        return Err(format!(
            "output_len {} for {} bytes of text",
            map.output_len,
            text.len()
        ));
    }
    if map.segments.is_empty() {
        return Err("no segments".into());
    }
    if map.segments[0].out_start != 0 {
        return Err(format!(
            "first segment starts at {}",
            map.segments[0].out_start
        ));
    }
    for (i, s) in map.segments.iter().enumerate() {
        let end = map
            .segments
            .get(i + 1)
            .map_or(map.output_len, |n| n.out_start);
        if end < s.out_start || (end == s.out_start && i + 1 < map.segments.len()) {
            return Err(format!(
                "segment {i} ({s:?}) is empty or out of order; next at {end}"
            ));
        }
        let Some(file) = map.files.get(s.file.0 as usize) else {
            return Err(format!("segment {i}: file {}", s.file.0));
        };
        let (fs, fl) = (s.file_start as usize, s.file_len as usize);
        if fs + fl > file.text.len() {
            return Err(format!("segment {i}: {fs}+{fl} past `{}`", file.name));
        }
        if let Some(e) = s.expansion {
            if e.0 as usize >= map.expansions.len() {
                return Err(format!("segment {i}: expansion {}", e.0));
            }
        }
        if s.exact {
            let out = &text.as_bytes()[s.out_start as usize..end as usize];
            let src = &file.text.as_bytes()[fs..fs + fl];
            if out != src {
                return Err(format!(
                    "segment {i} is exact but its output {:?} is not its spelling {:?}",
                    String::from_utf8_lossy(out),
                    String::from_utf8_lossy(src)
                ));
            }
        }
    }
    for (i, e) in map.expansions.iter().enumerate() {
        // A parent is made before its children: the chains end.
        if e.parent.is_some_and(|p| p.0 as usize >= i) {
            return Err(format!("expansion {i} has parent {:?}", e.parent));
        }
        check_file_span(map, e.call_site, &format!("expansion {i} call site"))?;
        if let Some(d) = e.definition {
            check_file_span(map, d, &format!("expansion {i} definition"))?;
        }
    }
    for (i, f) in map.files.iter().enumerate() {
        if let Some(from) = f.included_from {
            if from.file.0 as usize >= i {
                return Err(format!(
                    "file {i} included from a later file {}",
                    from.file.0
                ));
            }
            check_file_span(map, from, &format!("file {i} included_from"))?;
        }
    }
    Ok(())
}

/// Checks the ids of the scene and returns, per node, the nodes it leads to
/// (children, or the root of the instanced object).
fn check_ids(s: &Scene) -> Result<Vec<Vec<usize>>, String> {
    let nodes = s.nodes.len();
    let surf = |id: SurfaceId, what: &str| -> Result<(), String> {
        if (id.0 as usize) < s.surfaces.len() {
            Ok(())
        } else {
            Err(format!("{what}: surface {} of {}", id.0, s.surfaces.len()))
        }
    };
    let exprs = s.exprs.nodes.len();
    let anum = |n: ANum, what: &str| -> Result<(), String> {
        match n {
            ANum::Anim(id) if id.0 as usize >= exprs => {
                Err(format!("{what}: expression {} of {exprs}", id.0))
            }
            _ => Ok(()),
        }
    };
    let avec = |v: AVec3, what: &str| v.0.iter().try_for_each(|n| anum(*n, what));
    let transforms = |ts: &[Transform], what: &str| -> Result<(), String> {
        for t in ts {
            match &t.op {
                TransformOp::Translate { by } | TransformOp::Scale { by } => avec(*by, what)?,
                TransformOp::Rotate { axis, degrees } => {
                    avec(*axis, what)?;
                    anum(*degrees, what)?;
                }
                TransformOp::Matrix { rows, translate } => {
                    for r in rows.iter() {
                        avec(*r, what)?;
                    }
                    avec(*translate, what)?;
                }
            }
        }
        Ok(())
    };

    let first = s.surfaces.first().ok_or("no surfaces")?;
    if first.name.is_some() || first.origin != SurfaceOrigin::Default {
        return Err(format!("surfaces[0] is not the default surface: {first:?}"));
    }
    if *first != rayshade::scene::Surface::default_surface() {
        return Err("surfaces[0] differs from Surface::default_surface()".into());
    }
    for (i, x) in s.surfaces.iter().enumerate().skip(1) {
        match x.origin {
            SurfaceOrigin::Default => return Err(format!("surface {i} claims to be the default")),
            SurfaceOrigin::CopyOf(id) if id.0 as usize >= i => {
                return Err(format!("surface {i} copies a later surface {}", id.0))
            }
            _ => {}
        }
    }
    for (i, e) in s.exprs.nodes.iter().enumerate() {
        let ids: Vec<u32> = match e {
            AnimExpr::Neg(a) | AnimExpr::Call(_, a) => vec![a.0],
            AnimExpr::Binary(_, a, b) => vec![a.0, b.0],
            AnimExpr::Linear(v) => v.iter().map(|x| x.0).collect(),
            _ => vec![],
        };
        // Built bottom-up: operands come first, so evaluation ends.
        if ids.iter().any(|&id| id as usize >= i) {
            return Err(format!("expression {i} ({e:?}) refers forward"));
        }
    }
    let mut edges = vec![Vec::new(); nodes];
    for (i, n) in s.nodes.iter().enumerate() {
        let what = format!("node {i} ({})", n.kind.name());
        if let Some(id) = n.surface.surface() {
            surf(id, &what)?;
        }
        transforms(&n.transforms, &what)?;
        for t in n.textures.iter() {
            transforms(&t.transforms, &what)?;
            match &t.kind {
                TextureKind::Checker { surface }
                | TextureKind::Blotch { surface, .. }
                | TextureKind::Stripe { surface, .. } => surf(*surface, &what)?,
                TextureKind::Image(img) => {
                    if let Some(id) = img.textsurf {
                        surf(id, &what)?;
                    }
                }
                _ => {}
            }
        }
        match &n.kind {
            NodeKind::Aggregate(a) => {
                if a.children.is_empty() {
                    return Err(format!("{what}: an aggregate without children"));
                }
                if a.kind.is_csg() && a.children.len() != 2 {
                    return Err(format!("{what}: CSG with {} operands", a.children.len()));
                }
                for c in &a.children {
                    if c.0 as usize >= nodes {
                        return Err(format!("{what}: child {} of {nodes}", c.0));
                    }
                    edges[i].push(c.0 as usize);
                }
            }
            NodeKind::Instance { object } => {
                let Some(o) = s.objects.get(object.0 as usize) else {
                    return Err(format!(
                        "{what}: object {} of {}",
                        object.0,
                        s.objects.len()
                    ));
                };
                edges[i].push(o.root.0 as usize);
            }
            NodeKind::Poly(v) if v.len() < 3 => {
                return Err(format!("{what}: a polygon of {} vertices", v.len()))
            }
            _ => {}
        }
    }
    for (i, w) in s.world.iter().enumerate() {
        if w.0 as usize >= nodes {
            return Err(format!("world[{i}] = {} of {nodes}", w.0));
        }
    }
    for (i, o) in s.objects.iter().enumerate() {
        if o.root.0 as usize >= nodes {
            return Err(format!(
                "object {i} `{}` root {} of {nodes}",
                o.name, o.root.0
            ));
        }
    }
    for (i, v) in s.variables.iter().enumerate() {
        anum(v.value, &format!("variable {i}"))?;
    }
    Ok(edges)
}

/// The graph is acyclic (an iterative depth-first search with colours);
/// returns the number of visits `Scene::walk` makes, saturated.
fn check_acyclic(s: &Scene, edges: &[Vec<usize>]) -> Result<u64, String> {
    #[derive(Clone, Copy, PartialEq)]
    enum Colour {
        White,
        Grey,
        Black,
    }
    let mut colour = vec![Colour::White; edges.len()];
    // Number of walk visits of the subgraph under each node.
    let mut visits = vec![0u64; edges.len()];
    let roots: Vec<usize> = s
        .world
        .iter()
        .map(|w| w.0 as usize)
        .chain(s.objects.iter().map(|o| o.root.0 as usize))
        .collect();
    for root in roots.iter().copied() {
        if colour[root] != Colour::White {
            continue;
        }
        let mut stack = vec![(root, 0usize)];
        colour[root] = Colour::Grey;
        while let Some(top) = stack.last_mut() {
            let (n, next) = *top;
            if let Some(&c) = edges[n].get(next) {
                top.1 += 1;
                match colour[c] {
                    Colour::Grey => return Err(format!("cycle through node {c}")),
                    Colour::White => {
                        colour[c] = Colour::Grey;
                        stack.push((c, 0));
                    }
                    Colour::Black => {}
                }
            } else {
                colour[n] = Colour::Black;
                visits[n] = edges[n]
                    .iter()
                    .fold(1u64, |acc, &c| acc.saturating_add(visits[c]));
                stack.pop();
            }
        }
    }
    Ok(s.world
        .iter()
        .fold(0u64, |acc, w| acc.saturating_add(visits[w.0 as usize])))
}

fn check_spans(s: &Scene) -> Result<(), String> {
    let len = s.source.text.len() as u32;
    let ok = |sp: Span| sp.start <= sp.end && sp.end <= len;
    for (i, n) in s.nodes.iter().enumerate() {
        if !ok(n.span) {
            return Err(format!("node {i} span {:?} outside {len} bytes", n.span));
        }
    }
    for (i, x) in s.surfaces.iter().enumerate() {
        if !ok(x.span) {
            return Err(format!("surface {i} span {:?}", x.span));
        }
    }
    for (i, x) in s.lights.iter().enumerate() {
        if !ok(x.span) {
            return Err(format!("light {i} span {:?}", x.span));
        }
    }
    for (i, o) in s.objects.iter().enumerate() {
        if !ok(o.span) || !ok(o.name_span) {
            return Err(format!("object {i} spans {:?} {:?}", o.span, o.name_span));
        }
    }
    for c in &s.comments {
        if !ok(*c) {
            return Err(format!("comment span {c:?}"));
        }
    }
    Ok(())
}

fn check_scene(l: &Loaded) -> Result<(), String> {
    let s = &l.scene;
    let edges = check_ids(s)?;
    let visits = check_acyclic(s, &edges)?;
    check_spans(s)?;
    // Without errors every node is in the graph (the documented exception
    // is for rejected aggregates, which are errors).
    if !l.diagnostics.has_errors() {
        let mut reached = vec![false; s.nodes.len()];
        let mut stack: Vec<usize> = s
            .world
            .iter()
            .map(|w| w.0 as usize)
            .chain(s.objects.iter().map(|o| o.root.0 as usize))
            .collect();
        while let Some(n) = stack.pop() {
            if !std::mem::replace(&mut reached[n], true) {
                stack.extend(edges[n].iter().copied());
            }
        }
        if let Some(i) = reached.iter().position(|r| !r) {
            return Err(format!("node {i} is unreachable in a scene without errors"));
        }
    }
    // `walk` terminates and visits what the graph says (when that is a
    // sane number: instancing can multiply it).
    if visits <= 1_000_000 {
        let mut n = 0u64;
        s.walk(|_, _, _| n += 1);
        if n != visits {
            return Err(format!(
                "walk visited {n} nodes, the graph has {visits} paths"
            ));
        }
    }
    let mut dump = Vec::new();
    rayshade::scene::dump::write_dump(s, &mut dump).map_err(|e| format!("dump: {e}"))?;
    serde_json::from_slice::<serde_json::Value>(&dump).map_err(|e| format!("dump JSON: {e}"))?;
    Ok(())
}

fn check_all(main: &[u8], inc: &[u8], cpp: bool) -> Result<(), TestCaseError> {
    let l = load(main, inc, cpp);
    let run = || -> Result<(), String> {
        check_source_map(&l.unit.text, &l.unit.map)?;
        check_diagnostics(&l)?;
        check_scene(&l)
    };
    run().map_err(|e| TestCaseError::fail(format!("cpp {cpp}: {e}")))
}

pub fn config(cases: u32) -> Config {
    Config {
        // PROPTEST_CASES, if set, wins (Config::default reads it).
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            Config::default().cases
        } else {
            cases
        },
        // No regression files in the tree; a failure prints its input.
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(400))]

    #[test]
    fn token_soup(main in soup(120), inc in soup(30), cpp in any::<bool>()) {
        check_all(main.as_bytes(), inc.as_bytes(), cpp)?;
    }

    #[test]
    fn random_bytes(main in bytes(), inc in bytes(), cpp in any::<bool>()) {
        check_all(&main, &inc, cpp)?;
    }

    /// Long soups of objects only (fewer options and lights), so the object
    /// graph, naming and CSG get deep and varied.
    #[test]
    fn object_soup(
        words in prop::collection::vec(
            prop::sample::select(&[
                "list", "grid 2 2 2", "union", "intersect", "difference", "end", "end",
                "name a", "name b", "object a", "object b", "object red a",
                "sphere 1 0 0 0", "box 0 0 0 1 1 1", "sphere 0 0 0 0", "plane 0 0 0 0 0 1",
                "surface red diffuse 1 0 0", "applysurf red", "sphere red 1 0 0 0",
                "translate 1 0 0", "scale 0 1 1", "rotate 0 0 1 (time)",
                "texture checker red", "texture stripe red 0.1 0.1 map planar",
                "define t (linear(0, 0, 1, frame))", "translate (t) 0 0",
                "cone 1 0 0 0 1 0 0 1", "poly 0 0 0 1 0 0 0 1 0", "triangle 0 0 0 1 0 0 1 1 0",
            ][..]),
            0..80,
        ),
        cpp in any::<bool>(),
    ) {
        let text = words.join("\n");
        check_all(text.as_bytes(), b"", cpp)?;
    }
}

/// Pieces repeated many times (deep nesting, long chains, huge tokens):
/// what a small soup cannot reach.
const PREFIXES: &[&str] = &[
    "",
    "sphere ",
    "sphere (",
    "define v (",
    "#if ",
    "#define F(x) x\n",
    "name a ",
    "list ",
    "sphere 1 0 0 0 translate (",
    "light ",
    "texture image ",
];
const PIECES: &[&str] = &[
    "(",
    ")",
    "+1",
    "*2",
    "-",
    "^2",
    "sin(",
    "F(",
    "list ",
    "end ",
    "union ",
    "object a ",
    "name a list sphere 1 0 0 0 end ",
    "sphere 1 0 0 0 ",
    "a",
    "1",
    "1.",
    "#if 1\n",
    "#endif\n",
    "#define A A A\n",
    "#include \"main.ray\"\n",
    "/*",
    "*/",
    "\"",
    "\u{e9}",
    "\r\n",
    "\n",
    "translate 1 0 0 ",
    "texture wood ",
    "surface s ",
    "applysurf s ",
    "define x (1)\n",
    "a/",
    "#line 5\n",
    "time",
    ",",
    "grid 1 1 1 ",
];

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn repeated_pieces(
        prefix in pick(PREFIXES),
        piece in pick(PIECES),
        n in 1usize..60_000,
        suffix in pick(PREFIXES),
        cpp in any::<bool>(),
    ) {
        let text = format!("{prefix}{}{suffix}\n", piece.repeat(n));
        // No timing assertion (speed lives in benchmarks): a quadratic
        // path shows up as this test taking minutes, which CI reports.
        check_all(text.as_bytes(), b"", cpp)?;
    }
}

/// The invariant checks can fail: a scene broken by hand is caught.
#[test]
fn invariant_checks_catch_broken_scenes() {
    let mut l = load(
        b"name a list sphere 1 0 0 0 end\nobject a\nunion sphere 1 0 0 0 box 0 0 0 1 1 1 end\n",
        b"",
        true,
    );
    assert!(check_scene(&l).is_ok(), "{:?}", check_scene(&l));
    assert!(check_source_map(&l.unit.text, &l.unit.map).is_ok());
    // A CSG node with one operand.
    let csg = l
        .scene
        .nodes
        .iter()
        .position(|n| n.kind.as_aggregate().is_some_and(|a| a.kind.is_csg()))
        .unwrap();
    if let NodeKind::Aggregate(a) = &mut l.scene.nodes[csg].kind {
        a.children.pop();
    }
    assert!(check_scene(&l).unwrap_err().contains("CSG with 1 operands"));
    // A cycle: the list of object `a` contains the instance of `a`.
    let mut l = load(b"name a list sphere 1 0 0 0 end\nobject a\n", b"", true);
    let inst = l
        .scene
        .nodes
        .iter()
        .position(|n| matches!(n.kind, NodeKind::Instance { .. }))
        .unwrap() as u32;
    let list = l.scene.objects[0].root.0 as usize;
    if let NodeKind::Aggregate(a) = &mut l.scene.nodes[list].kind {
        a.children.push(rayshade::scene::NodeId(inst));
    }
    assert!(check_ids(&l.scene)
        .and_then(|e| check_acyclic(&l.scene, &e))
        .unwrap_err()
        .contains("cycle"));
    // A surface id out of range.
    let mut l = load(
        b"surface red diffuse 1 0 0\nsphere red 1 0 0 0\n",
        b"",
        true,
    );
    l.scene.surfaces.pop();
    assert!(check_scene(&l).unwrap_err().contains("surface 1 of 1"));
    // Source maps: a good one, then one with a hole at the start, one whose
    // exact segment does not copy its file, one shorter than the text.
    let text = "sphere 1 0 0 0\n";
    let good = rayshade::span::SourceUnit::from_text("a.ray", text);
    assert_eq!(check_source_map(text, &good.map), Ok(()));
    let mut hole = rayshade::span::SourceUnit::from_text("a.ray", text).map;
    hole.segments[0].out_start = 1;
    assert!(check_source_map(text, &hole).is_err());
    let other = "sphere 2 0 0 0\n";
    assert!(check_source_map(other, &good.map)
        .unwrap_err()
        .contains("exact"));
    let mut short = rayshade::span::SourceUnit::from_text("a.ray", text).map;
    short.output_len -= 1;
    assert!(check_source_map(text, &short).is_err());
    // A diagnostic outside its file.
    let mut l = load(b"sphere 1 0 0\n", b"", true);
    assert_eq!(check_diagnostics(&l), Ok(()));
    let mut broken = copy_of(&l.diagnostics).into_vec();
    broken[0].labels[0].span.end = 1000;
    l.diagnostics = Diagnostics::new();
    for d in broken {
        l.diagnostics.push(d);
    }
    assert!(check_diagnostics(&l).unwrap_err().contains("outside"));
}
