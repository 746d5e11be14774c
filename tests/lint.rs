//! The linter's rules on their fixtures, the guide's examples, the corpus,
//! and the generated rule pages.
//!
//! Every rule has `tests/fixtures/lint/<CODE>.ray`: lines that must be
//! reported end in `/* CODE */`, lines that must stay silent in `/* ok */`.
//! Each fixture is linted with only its rule selected (a first line
//! `/* select: A B */` selects more), the lines of the findings' primary
//! labels must be exactly the marked ones, and the human (no colour, width
//! 80) and JSON output plus the diff of all fixes are snapshots under
//! `tests/out/lint/`. Applying the fixes again and again must converge and
//! leave a file that still parses.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use rayshade::diagnostic::render::{json_diagnostics, render_human, HumanOptions};
use rayshade::diagnostic::Severity;
use rayshade::lint::config::{build_settings, Overrides};
use rayshade::lint::{fix, lint_loaded, LintResult, LintSettings, RULES};
use rayshade::load::{load_scene, load_scene_with, LoadOptions};
use rayshade::syntax::preprocess::MemoryLoader;

use crate::common::{assert_snapshot, blessing, corpus, root};

const FIXTURES: &str = "tests/fixtures/lint";

fn settings(select: &[String]) -> LintSettings {
    let o = Overrides {
        select: Some(select.to_vec()),
        ..Overrides::default()
    };
    build_settings(None, &o).expect("valid selection")
}

fn lint_path(path: &Path, s: &LintSettings) -> LintResult {
    let loaded = load_scene(path, &LoadOptions::default()).expect("fixture readable");
    lint_loaded(loaded, s)
}

/// The selection of a fixture: its code, or the `/* select: … */` line.
fn selection(code: &str, text: &str) -> Vec<String> {
    match text
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("/* select:"))
    {
        Some(rest) => rest
            .trim_end_matches("*/")
            .split_whitespace()
            .map(str::to_string)
            .collect(),
        None => vec![code.to_string()],
    }
}

fn marked(text: &str, marker: &str) -> BTreeSet<u32> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.contains(marker))
        .map(|(i, _)| i as u32 + 1)
        .collect()
}

fn fixture(code: &str) {
    let rel = format!("{FIXTURES}/{code}.ray");
    let path = PathBuf::from(&rel);
    let text = std::fs::read_to_string(root().join(&rel)).expect("fixture");
    let mut select = selection(code, &text);
    // `--deep` on the select line turns the Manifold rules on.
    let deep = select.iter().any(|s| s == "--deep");
    select.retain(|s| s != "--deep");
    let mut s = settings(&select);
    s.deep = deep;
    let result = lint_path(&path, &s);
    let map = &result.unit.map;
    let json = json_diagnostics(map, &result.diagnostics, Severity::Hint);
    let hits: BTreeSet<u32> = json
        .iter()
        .filter(|d| d.code == code)
        .filter_map(|d| d.location.line)
        .collect();
    let expected = marked(&text, &format!("/* {code} */"));
    let ok = marked(&text, "/* ok");
    assert!(!expected.is_empty(), "{code}: the fixture marks no hit");
    assert!(!ok.is_empty(), "{code}: the fixture marks no silent line");
    let human = render_human(map, &result.diagnostics, &HumanOptions::plain());
    assert_eq!(
        hits, expected,
        "{code}: reported lines (left) differ from the marked ones (right)\n{human}"
    );
    assert!(
        hits.is_disjoint(&ok),
        "{code}: a line marked ok is reported"
    );
    // Front-end errors would mean a broken fixture.
    assert!(
        !result
            .diagnostics
            .iter()
            .any(|d| d.severity == Severity::Error && d.code.code.starts_with("RS0")),
        "{code}: the fixture has front-end errors\n{human}"
    );
    // The diff of every fix (safe and unsafe), one pass.
    let plan = fix::plan(result.diagnostics.as_slice(), map, fix::Level::Unsafe);
    let mut diffs = String::new();
    for (p, edits) in &plan {
        let f = map.files.iter().find(|f| &f.path == p).expect("file");
        diffs.push_str(&fix::unified_diff(
            &f.name,
            &f.text,
            &fix::apply(&f.text, edits),
        ));
    }
    let mut snapshot = human;
    snapshot.push_str("--- fixes\n");
    snapshot.push_str(if diffs.is_empty() { "(none)\n" } else { &diffs });
    assert_snapshot(&format!("tests/out/lint/{code}.txt"), &snapshot);
    let mut j = serde_json::to_string_pretty(&json).expect("json");
    j.push('\n');
    assert_snapshot(&format!("tests/out/lint/{code}.json"), &j);
    converges(code, &rel, &text, &s);
}

/// Applies the fixes until none is left: at most `MAX_PASSES` passes, and
/// the result still parses without errors.
fn converges(code: &str, rel: &str, text: &str, s: &LintSettings) {
    let mut current = text.to_string();
    let hf = std::fs::read(root().join(FIXTURES).join("flat.hf")).unwrap_or_default();
    for pass in 0..=fix::MAX_PASSES {
        let loader = MemoryLoader::new()
            .with(rel, current.clone())
            .with(format!("{FIXTURES}/flat.hf"), hf.clone());
        let loaded =
            load_scene_with(Path::new(rel), &loader, &LoadOptions::default()).expect("in memory");
        assert!(
            !loaded.diagnostics.has_errors(),
            "{code}: after {pass} fix passes the file has errors:\n{current}"
        );
        let result = lint_loaded(loaded, s);
        let plan = fix::plan(
            result.diagnostics.as_slice(),
            &result.unit.map,
            fix::Level::Unsafe,
        );
        let Some(edits) = plan.values().next() else {
            return;
        };
        let next = fix::apply(&current, edits);
        if next == current {
            return;
        }
        current = next;
    }
    panic!(
        "{code}: fixes did not converge in {} passes",
        fix::MAX_PASSES
    );
}

#[test]
fn every_rule_has_a_fixture_and_passes_it() {
    let mut failures = Vec::new();
    for r in RULES {
        let code = r.code.code;
        let result = std::panic::catch_unwind(|| fixture(code));
        if let Err(e) = result {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failures.push(format!("{code}: {msg}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// The rayshade guide's examples are reported at the right lines and their
/// corrected versions are silent (all rules on).
#[test]
fn guide_examples_and_their_fixes() {
    let s = settings(&["ALL".to_string()]);
    let r = lint_path(Path::new("tests/fixtures/lint/guide.ray"), &s);
    let text =
        std::fs::read_to_string(root().join("tests/fixtures/lint/guide.ray")).expect("guide");
    let json = json_diagnostics(&r.unit.map, &r.diagnostics, Severity::Hint);
    let found: BTreeSet<(u32, String)> = json
        .iter()
        .filter_map(|d| Some((d.location.line?, d.code.to_string())))
        .collect();
    let mut expected = BTreeSet::new();
    for (i, l) in text.lines().enumerate() {
        if let Some(at) = l.find("/* RS") {
            expected.insert((i as u32 + 1, l[at + 3..at + 8].to_string()));
        }
    }
    assert_eq!(
        found,
        expected,
        "{}",
        render_human(&r.unit.map, &r.diagnostics, &HumanOptions::plain())
    );
    let fixed = lint_path(Path::new("tests/fixtures/lint/guide-fixed.ray"), &s);
    assert!(
        fixed.diagnostics.as_slice().is_empty(),
        "{}",
        render_human(&fixed.unit.map, &fixed.diagnostics, &HumanOptions::plain())
    );
}

/// With `--deep` the guide's examples get the Manifold kernel's verdicts
/// too: the pyramid with a reversed face is rejected as an operand (RS105,
/// which the fast rules only see as RS202), the operands RS101 already
/// reported are not reported again, and every CSG object gets its RS107
/// hint. The corrected versions get hints only.
#[test]
fn guide_examples_deep() {
    let mut s = settings(&["ALL".to_string()]);
    s.deep = true;
    let path = Path::new("tests/fixtures/lint/guide.ray");
    let text = std::fs::read_to_string(root().join(path)).expect("guide");
    let r = lint_path(path, &s);
    let human = render_human(&r.unit.map, &r.diagnostics, &HumanOptions::plain());
    let json = json_diagnostics(&r.unit.map, &r.diagnostics, Severity::Hint);
    let found: BTreeSet<(u32, String)> = json
        .iter()
        .filter(|d| d.code != "RS107")
        .filter_map(|d| Some((d.location.line?, d.code.to_string())))
        .collect();
    let mut expected = BTreeSet::new();
    let lines: Vec<&str> = text.lines().collect();
    for (i, l) in lines.iter().enumerate() {
        if let Some(at) = l.find("/* RS") {
            expected.insert((i as u32 + 1, l[at + 3..at + 8].to_string()));
        }
    }
    let pyramid = lines
        .iter()
        .position(|l| l.contains("pyramid"))
        .expect("pyramid example");
    let list = pyramid
        + lines[pyramid..]
            .iter()
            .position(|l| l.trim() == "list")
            .expect("its list");
    expected.insert((list as u32 + 1, "RS105".to_string()));
    assert_eq!(found, expected, "{human}");
    let csg_objects = |t: &str| {
        t.lines()
            .filter(|l| matches!(l.trim(), "union" | "intersect" | "difference"))
            .count()
    };
    let hints = json.iter().filter(|d| d.code == "RS107").count();
    assert_eq!(hints, csg_objects(&text), "{human}");

    let fixed_path = Path::new("tests/fixtures/lint/guide-fixed.ray");
    let fixed_text = std::fs::read_to_string(root().join(fixed_path)).expect("guide-fixed");
    let fixed = lint_path(fixed_path, &s);
    let human = render_human(&fixed.unit.map, &fixed.diagnostics, &HumanOptions::plain());
    assert!(
        fixed.diagnostics.iter().all(|d| d.code.code == "RS107"),
        "{human}"
    );
    assert_eq!(
        fixed.diagnostics.as_slice().len(),
        csg_objects(&fixed_text),
        "{human}"
    );
}

/// Lint reports no error on the corpus; the counts per file and code are
/// a snapshot.
///
/// Checked by hand (see the report in the lint branch): `mtv.ray`'s
/// RS103 — the `difference` of two boxes whose y extents are both −1…1,
/// so the side faces coincide — is real; csg.ray's RS302 (`lgreen`) and
/// pool/mtv's unused surfaces are defined and never used; lattice's RS024
/// and nurbtst's RS042 are the front end's (the SPD generators redefine
/// surfaces on purpose and write Phong normals against the winding).
#[test]
fn corpus_has_no_lint_errors() {
    let s = settings(&["ALL".to_string()]);
    let base = corpus();
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in ["rayshade4-examples", "spd"] {
        let Ok(entries) = std::fs::read_dir(base.join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "ray") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 25, "corpus missing: {}", base.display());
    let mut table = String::from("# file: code count …\n");
    let mut errors = Vec::new();
    for f in &files {
        let r = lint_path(f, &s);
        let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
        for d in r.diagnostics.iter() {
            *counts.entry(d.code.code).or_default() += 1;
            if d.severity == Severity::Error {
                errors.push(format!("{}: {} {}", f.display(), d.code.code, d.message));
            }
        }
        let name = f.strip_prefix(&base).unwrap_or(f).display().to_string();
        let list: Vec<String> = counts.iter().map(|(c, n)| format!("{c} {n}")).collect();
        table.push_str(&format!("{name}: {}\n", list.join(", ")));
    }
    assert!(
        errors.is_empty(),
        "lint errors on the corpus:\n{}",
        errors.join("\n")
    );
    assert_snapshot("tests/out/lint/corpus.txt", &table);
}

/// `docs/rules/` is generated from the rules' doc comments.
#[test]
fn rule_docs_are_up_to_date() {
    let dir = root().join("docs/rules");
    let pages = rayshade::lint::docs::rule_pages();
    if blessing() {
        std::fs::create_dir_all(&dir).expect("docs/rules");
        for (name, text) in &pages {
            std::fs::write(dir.join(name), text).expect("write page");
        }
    }
    let mut stale = Vec::new();
    for (name, text) in &pages {
        let actual = std::fs::read_to_string(dir.join(name)).unwrap_or_default();
        if &actual != text {
            stale.push(name.clone());
        }
    }
    // No page for a rule that is gone.
    if let Ok(entries) = std::fs::read_dir(&dir) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if !pages.iter().any(|(p, _)| *p == n) {
                stale.push(format!("{n} (no such rule)"));
            }
        }
    }
    assert!(
        stale.is_empty(),
        "docs/rules is stale ({}): run `RAYSHADE_BLESS=1 cargo test docs`",
        stale.join(", ")
    );
}

#[test]
fn every_rule_documents_itself() {
    for r in RULES {
        let doc = r.doc();
        for section in [
            "## What it does",
            "## Why is this bad?",
            "## Example",
            "## Fix safety",
        ] {
            assert!(doc.contains(section), "{}: no `{section}`", r.code.code);
        }
        assert!(r
            .code
            .name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b == b'-'));
    }
    let mut codes: Vec<_> = RULES.iter().map(|r| r.code.code).collect();
    let n = codes.len();
    codes.sort();
    codes.dedup();
    assert_eq!(codes.len(), n, "codes are unique");
}
