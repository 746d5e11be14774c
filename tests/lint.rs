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

/// Applies the fixes until none is left, as `lint --fix` does
/// ([`fix::until_converged`]: at most `MAX_PASSES` passes), and the result
/// still parses without errors after every pass.
fn converges(code: &str, rel: &str, text: &str, s: &LintSettings) {
    struct InMemory<'a> {
        code: &'a str,
        rel: &'a str,
        current: String,
        hf: Vec<u8>,
        settings: &'a LintSettings,
        passes: usize,
    }
    impl fix::FixTarget for InMemory<'_> {
        fn lint(&mut self) -> Option<LintResult> {
            let loader = MemoryLoader::new()
                .with(self.rel, self.current.clone())
                .with(format!("{FIXTURES}/flat.hf"), self.hf.clone());
            let loaded = load_scene_with(Path::new(self.rel), &loader, &LoadOptions::default())
                .expect("in memory");
            assert!(
                !loaded.diagnostics.has_errors(),
                "{}: after {} fix passes the file has errors:\n{}",
                self.code,
                self.passes,
                self.current
            );
            Some(lint_loaded(loaded, self.settings))
        }
        fn edit(&mut self, path: &Path, _current: &str, new: String, _fixes: usize) -> bool {
            // Only the fixture is edited (not the height field beside it).
            if path != Path::new(self.rel) {
                return false;
            }
            self.passes += 1;
            self.current = new;
            true
        }
    }
    let mut target = InMemory {
        code,
        rel,
        current: text.to_string(),
        hf: std::fs::read(root().join(FIXTURES).join("flat.hf")).unwrap_or_default(),
        settings: s,
        passes: 0,
    };
    let end = fix::until_converged(fix::Level::Unsafe, &mut target).expect("in memory");
    assert!(
        end.converged,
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
/// and nurbtst's RS042 are the front end's, info in lint (the SPD
/// generators redefine surfaces on purpose and write Phong normals against
/// the winding). Checked again: pool.ray's s0–s3, s13, s14 and glass.ray's
/// `white` appear only in their definitions; `--deep` adds no warning on
/// the corpus.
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

/// `RS201`'s search for identical primitives on a scene big enough for
/// its radix sort: exact copies anywhere in the file, a copy within the
/// tolerance, boxes, and two instances of one object in one place (a
/// copy too) are found; after 20 pairs one finding counts the rest.
#[test]
fn identical_primitives_in_a_big_scene() {
    // More nodes than the checker's threshold for a thread of its own.
    const SPHERES: u32 = 12_000;
    let mut text = String::from("surface red diffuse 1 0 0\ngrid 20 20 20\n");
    let mut copies = Vec::new();
    for i in 0..SPHERES {
        let (x, y) = (i % 100, i / 100);
        text.push_str(&format!("sphere red 0.25 {x} {y} 0\n"));
        if i % 250 == 7 {
            copies.push(format!("sphere red 0.25 {x} {y} 0\n"));
        }
    }
    text.push_str("end\n");
    text.push_str(&copies.concat());
    // Within the tolerance of the first sphere; a box and its copy.
    text.push_str("sphere red 0.25 1e-13 0 0\nbox 5 5 5 6 6 6\nbox 5 5 5 6 6 6\n");
    // Two instances of one object in one place are a copy; a third one
    // elsewhere is not.
    text.push_str(
        "name ball sphere 0.5 0 0 9\nobject ball\nobject ball\nobject ball translate 0 0 3\n",
    );
    let loader = MemoryLoader::new().with("big.ray", text.clone());
    let loaded =
        load_scene_with(Path::new("big.ray"), &loader, &LoadOptions::default()).expect("in memory");
    let result = lint_loaded(loaded, &settings(&["RS201".to_string()]));
    let json = json_diagnostics(&result.unit.map, &result.diagnostics, Severity::Hint);
    // 48 sphere copies, the near copy, the box and the instance: 51 pairs, ordered by
    // the first of each pair (the near copy's is the very first sphere),
    // the first 20 reported on the later one of the pair.
    assert_eq!(copies.len(), 48);
    assert_eq!(json.len(), 21, "{json:#?}");
    assert!(
        json.iter()
            .any(|d| d.message == "31 more groups of identical primitives"),
        "{:?}",
        json.iter().map(|d| &d.message).collect::<Vec<_>>()
    );
    let first_copy = SPHERES + 4;
    let pair_lines: Vec<u32> = json
        .iter()
        .filter(|d| d.message.starts_with("two identical"))
        .filter_map(|d| d.location.line)
        .collect();
    let mut want: Vec<u32> = (first_copy..first_copy + 19).collect();
    want.push(first_copy + 48);
    let mut got = pair_lines;
    got.sort_unstable();
    assert_eq!(got, want, "{json:#?}");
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

/// `rayshade lint` as a user drives it: exit codes, `--fail-on`,
/// `--max-warnings`, `rayshade.toml` found by walking up (and a bad one is
/// a usage error), suppressions, folders, `--diff` (writes nothing),
/// `--fix`/`--unsafe-fixes` (write, and converge: a second run has nothing
/// left to fix), the machine formats and `--deep`.
#[test]
fn the_command_as_users_drive_it() {
    use crate::common::{fresh_dir, run_in};
    let dir = fresh_dir("lint-cli");
    let guide =
        std::fs::read_to_string(root().join("tests/fixtures/lint/guide.ray")).expect("guide");
    std::fs::create_dir_all(dir.join("scenes/deeper")).expect("dirs");
    std::fs::write(dir.join("scenes/deeper/guide.ray"), &guide).expect("write");
    std::fs::write(dir.join("clean.ray"), "sphere 1 0 0 0\n").expect("write");

    // Exit codes.
    assert_eq!(run_in(&dir, &["lint", "clean.ray"]).status, 0);
    let r = run_in(&dir, &["lint", "scenes"]);
    assert_eq!(r.status, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("linted 1 file: 0 errors, 6 warnings"),
        "{}",
        r.stderr
    );
    assert_eq!(
        run_in(&dir, &["lint", "--fail-on", "error", "scenes"]).status,
        0
    );
    let r = run_in(
        &dir,
        &["lint", "--fail-on", "never", "--max-warnings", "5", "."],
    );
    assert_eq!(r.status, 1, "more warnings than --max-warnings");
    assert_eq!(run_in(&dir, &["lint", "--fail-on", "bogus", "."]).status, 2);
    assert_eq!(run_in(&dir, &["lint", "--select", "RS999", "."]).status, 2);
    assert_eq!(run_in(&dir, &["lint", "nosuch.ray"]).status, 2);

    // The nearest rayshade.toml, walking up from the file.
    std::fs::write(
        dir.join("scenes/rayshade.toml"),
        "[lint]\nignore = [\"RS1\"]\n",
    )
    .expect("write");
    let r = run_in(&dir, &["lint", "scenes/deeper/guide.ray"]);
    assert!(
        r.stderr.contains("0 errors, 1 warning") && r.stderr.contains("RS202"),
        "{}",
        r.stderr
    );
    assert_eq!(
        run_in(&dir, &["lint", "--isolated", "scenes/deeper/guide.ray"]).status,
        1
    );
    std::fs::write(
        dir.join("scenes/rayshade.toml"),
        "[lint]\nignre = [\"RS1\"]\n",
    )
    .expect("write");
    let r = run_in(&dir, &["lint", "scenes/deeper/guide.ray"]);
    assert_eq!(r.status, 2, "a bad configuration is a usage error");
    assert!(
        r.stderr.contains("unknown key `ignre` in `[lint]`"),
        "{}",
        r.stderr
    );
    std::fs::write(
        dir.join("scenes/rayshade.toml"),
        "[lint]\nfail-on = \"never\"\ndeep = true\n",
    )
    .expect("write");
    let r = run_in(&dir, &["lint", "--format", "json", "scenes"]);
    assert_eq!(r.status, 0, "fail-on from the file");
    assert!(r.stdout.contains("\"RS105\""), "deep from the file");
    std::fs::remove_file(dir.join("scenes/rayshade.toml")).expect("rm");

    // Suppressions: next item, and unused ones reported.
    let suppressed = guide.replace(
        "/* a square cup",
        "/* rayshade: allow(RS103) */ /* rayshade: allow(RS101) */\n/* a square cup",
    );
    std::fs::write(dir.join("suppressed.ray"), &suppressed).expect("write");
    let r = run_in(&dir, &["lint", "--format", "json", "suppressed.ray"]);
    assert!(!r.stdout.contains("\"RS103\""), "{}", r.stdout);
    assert!(r.stdout.contains("\"RS590\""), "the unused allow(RS101)");

    // --diff shows and writes nothing; --fix writes; a re-run converges.
    std::fs::write(dir.join("fixme.ray"), &guide).expect("write");
    let r = run_in(&dir, &["lint", "--diff", "fixme.ray"]);
    assert!(r.stdout.contains("+++ fixme.ray"), "{}", r.stdout);
    assert_eq!(
        std::fs::read_to_string(dir.join("fixme.ray")).expect("read"),
        guide
    );
    let r = run_in(&dir, &["lint", "--fix", "fixme.ray"]);
    assert!(r.stderr.contains("1 fix applied"), "{}", r.stderr);
    let fixed = std::fs::read_to_string(dir.join("fixme.ray")).expect("read");
    assert!(fixed.contains("triangle 4.5 0 0  3.5 1 0  3.5 0 1        /* RS202 */"));
    assert!(fixed.contains("    list\n"), "an unsafe fix was applied");
    let r = run_in(&dir, &["lint", "--unsafe-fixes", "fixme.ray"]);
    assert!(r.stderr.contains("2 fixes applied"), "{}", r.stderr);
    let r = run_in(&dir, &["lint", "--unsafe-fixes", "fixme.ray"]);
    assert!(!r.stderr.contains("applied"), "converged: {}", r.stderr);
    assert!(
        !std::fs::read_dir(&dir)
            .expect("dir")
            .flatten()
            .any(|e| e.file_name().to_string_lossy().contains("rayshade-fix")),
        "no temporary file left"
    );

    // Machine formats.
    let r = run_in(&dir, &["lint", "--format", "sarif", "scenes"]);
    let sarif: serde_json::Value = serde_json::from_str(&r.stdout).expect("SARIF is JSON");
    assert_eq!(sarif["version"], "2.1.0");
    assert_eq!(
        sarif["runs"][0]["results"].as_array().map(Vec::len),
        Some(6)
    );
    let r = run_in(&dir, &["lint", "--format", "github", "scenes"]);
    assert_eq!(
        r.stdout
            .lines()
            .filter(|l| l.starts_with("::warning "))
            .count(),
        6
    );

    // --deep through the command line.
    let r = run_in(&dir, &["lint", "--deep", "--format", "json", "scenes"]);
    let list: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let codes: BTreeSet<String> = list
        .as_array()
        .expect("array")
        .iter()
        .filter_map(|d| d["code"].as_str().map(str::to_string))
        .collect();
    assert!(
        codes.contains("RS105") && codes.contains("RS107"),
        "{codes:?}"
    );
    let r = run_in(&dir, &["lint", "--explain", "RS105"]);
    assert!(r.stdout.contains("--deep"), "{}", r.stdout);
}

/// The number of diagnostics in a JSON array or SARIF log.
fn json_len(stdout: &str) -> usize {
    let v: serde_json::Value = serde_json::from_str(stdout).expect("JSON");
    v.as_array()
        .or_else(|| v["runs"][0]["results"].as_array())
        .map_or(0, Vec::len)
}

/// Issue 12 §4: the SPD's lattice has only notes (7,282 surface
/// redefinitions, info in lint). The error cap kept 2,000 of them, counted
/// the rest as warnings (their severity before lint's), failed the run and
/// cut the JSON at 2,000. Counts, exit status and every machine format
/// must be the same with any `--max-errors`; `check` too.
#[test]
fn counts_do_not_depend_on_the_error_cap() {
    use crate::common::run_in;
    let lattice = corpus().join("spd/lattice.ray");
    let lattice = lattice.to_str().expect("UTF-8 path");
    let dir = root();
    for cap in ["100", "1", "100000"] {
        let r = run_in(&dir, &["lint", "--max-errors", cap, lattice]);
        assert_eq!(r.status, 0, "--max-errors {cap}: {}", r.stderr);
        assert!(
            r.stderr
                .ends_with("linted 1 file: 0 errors, 0 warnings, 7282 notes\n"),
            "--max-errors {cap}: {}",
            &r.stderr[r.stderr.len().saturating_sub(300)..]
        );
        assert!(!r.stderr.contains("RS019"), "nothing was left out");
        for format in ["json", "sarif"] {
            let r = run_in(
                &dir,
                &["lint", "--max-errors", cap, "--format", format, lattice],
            );
            assert_eq!(r.status, 0);
            assert_eq!(json_len(&r.stdout), 7282, "--format {format}");
        }
        let r = run_in(
            &dir,
            &["lint", "--max-errors", cap, "--format", "github", lattice],
        );
        assert_eq!(r.stdout.lines().count(), 7282);
        let r = run_in(&dir, &["check", "--max-errors", cap, lattice]);
        assert_eq!(r.status, 0);
        assert!(r
            .stderr
            .ends_with("checked 1 file: 0 errors, 7282 warnings\n"));
        let r = run_in(
            &dir,
            &["check", "--max-errors", cap, "--format", "json", lattice],
        );
        assert_eq!(json_len(&r.stdout), 7282, "check --max-errors {cap}");
    }
    // The human report shows 20 of a flood of one code, and says so.
    let r = run_in(&dir, &["lint", "--color", "never", lattice]);
    assert!(
        r.stderr
            .contains("… and 7262 more RS024 (surface-redefined)"),
        "{}",
        &r.stderr[r.stderr.len().saturating_sub(400)..]
    );
}

/// What the front end counted but did not keep (a flood past the guard)
/// gets lint's severity for its code, and is still counted.
#[test]
fn counted_front_end_findings_get_lint_severities() {
    use rayshade::diagnostic::codes;
    let path = root().join("tests/fixtures/lint/RS302.ray");
    let mut loaded = load_scene(&path, &LoadOptions::default()).expect("readable");
    let before = loaded.diagnostics.count(Severity::Info);
    loaded
        .diagnostics
        .count_unkept(Some(codes::SURFACE_REDEFINED), Severity::Warning, 5);
    let result = lint_loaded(loaded, &settings(&["RS0".into()]));
    // RS024 is info in lint.
    assert_eq!(result.diagnostics.count(Severity::Warning), 0);
    assert_eq!(result.diagnostics.count(Severity::Info), before + 5);
    let mut loaded = load_scene(&path, &LoadOptions::default()).expect("readable");
    loaded
        .diagnostics
        .count_unkept(Some(codes::SURFACE_REDEFINED), Severity::Warning, 5);
    let result = lint_loaded(loaded, &settings(&["RS3".into()]));
    assert_eq!(result.diagnostics.dropped(), 0, "RS024 is not selected");
}

/// Issue 12 §5: two identical boxes with different surfaces gave seven
/// findings (RS201 and six "lies on a face" copies with one span, none
/// naming the face). One finding per pair, both places labelled, faces
/// named, plurals right.
#[test]
fn one_finding_per_pair_of_primitives() {
    let text = "surface red diffuse 1 0 0\nsurface blue diffuse 0 0 1\n\
                box red 0 0 0 1 1 1\nbox blue 0 0 0 1 1 1\n\
                box red 3 0 0 4 1 1\nbox blue 3 0 0 4 1 2\n\
                sphere red 1 9 9 9\nsphere blue 1 9 9 9\nsphere red 1 9 9 9\n";
    let loader = MemoryLoader::new().with("pair.ray", text);
    let loaded =
        load_scene_with(Path::new("pair.ray"), &loader, &LoadOptions::default()).expect("memory");
    let result = lint_loaded(loaded, &settings(&["RS201".to_string()]));
    let json = json_diagnostics(&result.unit.map, &result.diagnostics, Severity::Hint);
    let found: Vec<(Option<u32>, &str)> = json
        .iter()
        .map(|d| (d.location.line, d.message.as_str()))
        .collect();
    assert_eq!(
        found,
        vec![
            (Some(4), "two identical boxes"),
            (
                Some(6),
                "the −x, +x, −y, +y and bottom (−z) faces of a `box` lie on the same faces of a \
                 `box` with another surface"
            ),
            (Some(9), "3 identical spheres"),
        ]
    );
    let lines = |i: usize| -> Vec<u32> {
        let d = &result.diagnostics.as_slice()[i];
        d.labels
            .iter()
            .map(|l| result.unit.map.files[0].position(l.span.start).line)
            .collect()
    };
    assert_eq!(lines(0), vec![4, 3], "both boxes are labelled");
    assert_eq!(lines(1), vec![6, 5]);
    assert_eq!(lines(2), vec![9, 7, 8]);
}

/// Issue 12 §6: suppressions as users write them. `allow` before either
/// item of a reported pair silences it; at the end of a line it is for
/// that line (not the next item); a misspelled directive is a warning of
/// its own; `--fix` never removes a suppression, and `--unsafe-fixes`
/// removes only the directive of an unused one, keeping the comment's
/// other text.
#[test]
fn suppressions_as_users_write_them() {
    use crate::common::{fresh_dir, run_in};
    let dir = fresh_dir("lint-suppressions");
    let scene = "/* rayshade: allow(RS201) */\n\
                 sphere 1 0 0 0\n\
                 sphere 1 0 0 0\n\
                 sphere 1 3 0 0\n\
                 /* rayshade: allow(RS201) */\n\
                 sphere 1 3 0 0\n\
                 sphere 1 6 0 0\n\
                 sphere 1 6 0 0  /* rayshade: allow(RS201) */\n\
                 sphere 1 9 0 0  /* rayshade: allow(RS201) */\n\
                 sphere 1 12 0 0\n\
                 sphere 1 12 0 0\n\
                 /* rayshade: alow(RS201) */\n\
                 sphere 1 15 0 0\n\
                 sphere 1 15 0 0\n\
                 /* rayshade: allow(RS302) kept for the 1990 version */\n\
                 sphere 1 18 0 0\n";
    std::fs::write(dir.join("s.ray"), scene).expect("write");
    let r = run_in(&dir, &["lint", "--format", "json", "s.ray"]);
    let list: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let found: Vec<(String, u64)> = list
        .as_array()
        .expect("array")
        .iter()
        .map(|d| {
            (
                d["code"].as_str().unwrap_or("").to_string(),
                d["line"].as_u64().unwrap_or(0),
            )
        })
        .collect();
    let want: Vec<(String, u64)> = [
        // The allow on line 9 is for line 9, not for the pair 10-11.
        ("RS590", 9),
        ("RS201", 11),
        // The misspelled one is reported and suppresses nothing.
        ("RS591", 12),
        ("RS201", 14),
        ("RS590", 15),
    ]
    .iter()
    .map(|(c, l)| (c.to_string(), *l))
    .collect();
    assert_eq!(found, want, "{}", r.stdout);

    // --fix: the unused suppressions are not removed (unsafe).
    let r = run_in(&dir, &["lint", "--fix", "s.ray"]);
    assert_eq!(r.status, 1);
    assert_eq!(
        std::fs::read_to_string(dir.join("s.ray")).expect("read"),
        scene
    );
    assert!(
        r.stderr.contains("2 more with --unsafe-fixes"),
        "{}",
        r.stderr
    );
    // --unsafe-fixes: directives go, the author's text stays.
    run_in(&dir, &["lint", "--unsafe-fixes", "s.ray"]);
    let fixed = std::fs::read_to_string(dir.join("s.ray")).expect("read");
    assert!(fixed.contains("sphere 1 9 0 0\n"), "{fixed}");
    assert!(
        fixed.contains("\n/* kept for the 1990 version */\n"),
        "{fixed}"
    );
    assert!(fixed.contains("/* rayshade: alow(RS201) */"), "{fixed}");
    assert_eq!(fixed.matches("rayshade: allow(RS201)").count(), 3);
}

/// Issue 12 §6: a `rayshade.toml` that cannot be used. Unknown tables and
/// keys (`[lnt]` was silently ignored) and TOML syntax errors are errors at
/// file:line:col with a did-you-mean; the run stops with exit 2 before
/// linting; a configuration shared by many files is reported once, and no
/// "linted N files: 0 errors" follows.
#[test]
fn a_bad_configuration_is_located_and_reported_once() {
    use crate::common::{fresh_dir, run_in};
    let dir = fresh_dir("lint-config");
    for name in ["a.ray", "b.ray", "c.ray"] {
        std::fs::write(dir.join(name), "sphere 1 0 0 0\nsphere 1 0 0 0\n").expect("write");
    }
    let cases = [
        (
            "[lnt]\nselect = [\"ALL\"]\n",
            "rayshade.toml:1:2]",
            "unknown table `[lnt]`",
            "did you mean `lint`?",
        ),
        (
            "[lint]\nignore = [\"RS3\"]\nselekt = [\"ALL\"]\n",
            "rayshade.toml:3:1]",
            "unknown key `selekt` in `[lint]`",
            "did you mean `select`?",
        ),
        (
            "[lint]\nselect = [\"ALL\"\n",
            "rayshade.toml:2:16]",
            "this is not valid TOML: unclosed array",
            "",
        ),
        (
            "[lint]\nselect = [\"RS1\", \"RS999\"]\n",
            "rayshade.toml:2:18]",
            "`RS999` is not a known code",
            "",
        ),
    ];
    for (toml, place, message, help) in cases {
        std::fs::write(dir.join("rayshade.toml"), toml).expect("write");
        for format in ["human", "json"] {
            let r = run_in(&dir, &["lint", "--color", "never", "--format", format, "."]);
            assert_eq!(r.status, 2, "{toml}: {}", r.stderr);
            assert_eq!(
                r.stderr.matches("RS091(invalid-config)").count(),
                1,
                "{}",
                r.stderr
            );
            assert!(r.stderr.contains(place), "{toml}: {}", r.stderr);
            assert!(r.stderr.contains(message), "{toml}: {}", r.stderr);
            assert!(r.stderr.contains(help), "{toml}: {}", r.stderr);
            assert!(!r.stderr.contains("linted"), "{}", r.stderr);
            assert!(
                !r.stderr.contains("RS201"),
                "nothing is linted: {}",
                r.stderr
            );
            assert!(r.stdout.is_empty(), "{}", r.stdout);
        }
    }
    std::fs::write(dir.join("rayshade.toml"), "[lint]\nignore = [\"RS2\"]\n").expect("write");
    let r = run_in(&dir, &["lint", "."]);
    assert_eq!(r.status, 0, "{}", r.stderr);
}

/// Issue 12 §8: a folder run checks a file that another file of the run
/// `#include`s through its includer, even when it sorts first (the
/// examples' `*.def.ray`, which only define objects, were reported as
/// "nothing to render"); a file nobody includes is still checked on its
/// own. The examples' folder has no finding left but the real ones: two
/// image files that are not there (the reference stops on them) and the
/// coincident faces of `mtv.ray`'s cut.
#[test]
fn folder_runs_check_included_files_through_their_includers() {
    use crate::common::{fresh_dir, run_in};
    let dir = fresh_dir("lint-folder-includes");
    std::fs::write(
        dir.join("a.def.ray"),
        "name ball sphere 1 0 0 0\nname cube box 0 0 0 1 1 1\n",
    )
    .expect("write");
    std::fs::write(
        dir.join("b.ray"),
        "#include \"a.def.ray\"\nobject ball\nobject cube\n",
    )
    .expect("write");
    std::fs::write(
        dir.join("lonely.def.ray"),
        "name ring torus 1 .2 0 0 0 0 0 1\n",
    )
    .expect("write");
    for command in ["lint", "check"] {
        let r = run_in(&dir, &[command, "--color", "never", "."]);
        assert_eq!(
            r.stderr.matches("RS030(nothing-to-render)").count(),
            1,
            "{}",
            r.stderr
        );
        assert!(r.stderr.contains("lonely.def.ray:1:6]"), "{}", r.stderr);
        assert!(r.stderr.contains(" 3 files: "), "{}", r.stderr);
    }
    std::fs::remove_file(dir.join("lonely.def.ray")).expect("rm");
    assert_eq!(run_in(&dir, &["lint", "."]).status, 0);
    assert_eq!(run_in(&dir, &["check", "."]).status, 0);

    let examples = corpus().join("rayshade4-examples");
    let examples = examples.to_str().expect("UTF-8 path");
    let r = run_in(&root(), &["lint", "--format", "json", examples]);
    let list: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let mut warnings: Vec<(String, String)> = list
        .as_array()
        .expect("array")
        .iter()
        .filter(|d| d["severity"] != "info" && d["severity"] != "hint")
        .map(|d| {
            let file = d["file"].as_str().unwrap_or("");
            let name = Path::new(file)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned());
            (
                name.unwrap_or_default(),
                d["code"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    warnings.sort();
    let want: Vec<(String, String)> = [
        ("ashtray.ray", "RS060"),
        ("mtv.ray", "RS103"),
        ("stripe.ray", "RS060"),
    ]
    .iter()
    .map(|(f, c)| (f.to_string(), c.to_string()))
    .collect();
    assert_eq!(warnings, want, "{}", r.stdout);
    assert_eq!(r.status, 1, "the real findings fail the run");
    let r = run_in(&root(), &["lint", "--ignore", "RS060,RS103", examples]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains("linted 14 files: 0 errors, 0 warnings"),
        "{}",
        r.stderr
    );
    let r = run_in(&root(), &["check", examples]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(!r.stderr.contains("RS030"), "{}", r.stderr);
    assert!(
        r.stderr
            .ends_with("checked 14 files: 0 errors, 2 warnings\n"),
        "{}",
        r.stderr
    );
}

/// A finding's code and its fix's edits (line, column, replacement).
type CodeAndEdits = (String, Vec<(u64, u64, String)>);

/// The codes and fix edits (line, column, replacement) of a lint run on
/// in-memory files, with the rules selected.
fn lint_memory(
    files: &[(&str, &str)],
    preprocess: rayshade::syntax::preprocess::PreprocessOptions,
    select: &[&str],
) -> Vec<CodeAndEdits> {
    let mut loader = MemoryLoader::new();
    for (path, text) in files {
        loader.insert(path, text.as_bytes());
    }
    let options = LoadOptions {
        preprocess,
        ..LoadOptions::default()
    };
    let loaded = load_scene_with(Path::new(files[0].0), &loader, &options).expect("in memory");
    let select: Vec<String> = select.iter().map(|s| s.to_string()).collect();
    let result = lint_loaded(loaded, &settings(&select));
    let json = json_diagnostics(&result.unit.map, &result.diagnostics, Severity::Hint);
    let found = serde_json::to_value(&json).expect("json");
    let found = found.as_array().expect("an array").clone();
    found
        .iter()
        .map(|d| {
            let edits = d["fix"]["edits"]
                .as_array()
                .map(|edits| {
                    edits
                        .iter()
                        .map(|e| {
                            let line = e["line"].as_u64().unwrap_or(0);
                            let column = e["column"].as_u64().unwrap_or(0);
                            (line, column, e["replacement"].as_str().unwrap_or("").into())
                        })
                        .collect()
                })
                .unwrap_or_default();
            (d["code"].as_str().unwrap_or("").to_string(), edits)
        })
        .collect()
}

/// The rules read the items `check` read, under the options it read them
/// with (`-D`, `-u`, `-I`), not a parse of their own text: a grid `check`
/// read as holding one sphere (its other member rejected, whichever option
/// made it so) gets RS307 with its fix, as a clean grid of one does.
#[test]
fn rules_see_the_items_check_read_under_every_option() {
    use rayshade::syntax::preprocess::{MacroOption, PreprocessOptions};
    let grid = |member: &str| {
        format!(
            "eyep 0 -10 0\nlight 1 point 0 -10 10\ngrid 2 2 2\n  sphere 1 0 0 0\n  {member}\nend\n"
        )
    };
    let fixed = vec![(3, 1, "list".to_string())];
    let cpp = PreprocessOptions::default;
    // A macro from `-D` makes the second member a sphere of three numbers.
    let with_macro = PreprocessOptions {
        macros: vec![MacroOption::parse_define("MEMBER=sphere 1 2 0")],
        ..cpp()
    };
    let main = grid("MEMBER");
    let found = lint_memory(&[("m.ray", &main)], with_macro, &["RS307", "RS012"]);
    assert_eq!(
        found,
        vec![("RS307".into(), fixed.clone()), ("RS012".into(), vec![])],
        "-D"
    );
    // Without cpp (`-u`) a `//` line is an error `check -u` reports, and
    // the grid still holds the one sphere before it.
    let no_cpp = PreprocessOptions {
        enabled: false,
        ..cpp()
    };
    let main = grid("sphere 1 2 0 0 // a second one");
    let found = lint_memory(&[("m.ray", &main)], no_cpp, &["RS307", "RS005"]);
    assert_eq!(found, vec![("RS005".into(), vec![])], "-u: two spheres");
    let main = grid("// the second one is gone");
    let no_cpp = PreprocessOptions {
        enabled: false,
        ..cpp()
    };
    let found = lint_memory(&[("m.ray", &main)], no_cpp, &["RS307", "RS005"]);
    assert_eq!(
        found,
        vec![("RS307".into(), fixed.clone()), ("RS005".into(), vec![])],
        "-u"
    );
    // A member from a file found through `-I`, which `check` rejects.
    let with_dir = PreprocessOptions {
        include_dirs: vec!["inc".into()],
        ..cpp()
    };
    let main = grid("#include \"member.ray\"");
    let found = lint_memory(
        &[("m.ray", &main), ("inc/member.ray", "box 0 0 0 1 1\n")],
        with_dir,
        &["RS307", "RS012"],
    );
    assert_eq!(
        found,
        vec![("RS307".into(), fixed.clone()), ("RS012".into(), vec![])],
        "-I"
    );
    // The control: the same grid with nothing rejected.
    let main = grid("");
    let found = lint_memory(&[("m.ray", &main)], cpp(), &["RS307"]);
    assert_eq!(found, vec![("RS307".into(), fixed)], "clean");
}
