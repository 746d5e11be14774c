//! `rayshade fmt`: idempotent, keeps the scene (the model before and after
//! is the same), keeps comments and directives; the command line's in
//! place, `--check`, `--diff`, folders, stdin and `--expand`.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use rayshade::converters::ray::{format_text, FormatOptions};
use rayshade::diagnostic::Severity;
use rayshade::load::{load_scene_with, LoadOptions};
use rayshade::syntax::preprocess::{FileLoader, FsLoader};

use crate::common::{fresh_dir, root, run_in};
use crate::writer::{corpus_scenes, first_difference, load_options, normalized};

/// Files from memory where given, else from disk (so `#include`s of a
/// formatted file still find their neighbours).
struct Overlay(HashMap<PathBuf, String>);

impl FileLoader for Overlay {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        match self.0.get(path) {
            Some(t) => Ok(t.as_bytes().to_vec()),
            None => FsLoader.load(path),
        }
    }
}

fn model(path: &Path, text: Option<&str>, options: &LoadOptions) -> serde_json::Value {
    let mut files = HashMap::new();
    if let Some(t) = text {
        files.insert(path.to_path_buf(), t.to_string());
    }
    let loaded = load_scene_with(path, &Overlay(files), options).expect("reads");
    let errors: Vec<String> = loaded
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| d.message.clone())
        .collect();
    assert!(
        errors.is_empty(),
        "{}: {errors:?}\n{text:?}",
        path.display()
    );
    normalized(&loaded.scene)
}

/// Formats a file; checks it is a fixed point and keeps the model.
fn check_file(path: &Path, options: &LoadOptions) -> String {
    let text = std::fs::read_to_string(path).expect("reads");
    let once = format_text(&text, &FormatOptions::default());
    let twice = format_text(&once, &FormatOptions::default());
    assert_eq!(once, twice, "{}: fmt is not idempotent", path.display());
    let before = model(path, None, options);
    let after = model(path, Some(&once), options);
    if let Some(d) = first_difference(&before, &after, "") {
        panic!("{}: fmt changed the scene at {d}\n{once}", path.display());
    }
    once
}

#[test]
fn corpus_keeps_its_scenes_and_is_a_fixed_point() {
    for path in corpus_scenes() {
        let out = check_file(&path, &load_options(&path));
        // Every comment survives, character for character.
        let text = std::fs::read_to_string(&path).expect("reads");
        for c in comments(&text) {
            assert!(out.contains(c), "{}: lost comment {c:?}", path.display());
        }
    }
}

/// The `/* */` comments of a text (simple scan; the corpus has no `/*`
/// inside anything else).
fn comments(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("/*") {
        let Some(j) = rest[i..].find("*/") else { break };
        out.push(&rest[i..i + j + 2]);
        rest = &rest[i + j + 2..];
    }
    out
}

fn fixture() -> PathBuf {
    root().join("tests/in/fmt/directives.ray")
}

#[test]
fn directives_macros_and_comments_survive() {
    let path = fixture();
    let out = check_file(&path, &LoadOptions::default());
    for kept in [
        "#ifndef RADIUS\n#define RADIUS 1.5   /* the default */\n#endif\n",
        "#define EXPAND(x) scale x x x\n",
        "#define COUNT 2\n#if COUNT > 1\n#  define BIG\n#endif\n",
        "#include \"directives.inc.ray\"\n",
        "// a line comment\n",
        "surface red diffuse 1 0 0 // trailing line comment\n",
        "list /* after the keyword */\n",
        "    sphere red RADIUS 0 0 0 EXPAND(2)\n",
        "        /* own-line comment inside the grid */\n",
        "        box red -1 -1 -1 1 1 1 translate (x-1 - 2) 0 0\n",
        "#ifdef BIG\n    sphere 3 0 0 5\n#endif\nend rotate 0 0 1 (45 * -1)\n    texture checker red scale 0.5 0.5 0.5\n",
        "difference\n    sphere 1 0 0 0\n    sphere 0.5 0 0 -.5\nend\n",
        "object ball translate 3 -2 0\n",
    ] {
        assert!(out.contains(kept), "missing {kept:?} in\n{out}");
    }
    // With other macros the scene differs, and fmt keeps that one too.
    let mut o = LoadOptions::default();
    assert!(o
        .preprocess
        .apply_cpp_args("-DRADIUS=0.5 -DCOUNT=0")
        .is_empty());
    check_file(&path, &o);
}

#[test]
fn formats_snippets_canonically() {
    let f = |s: &str| format_text(s, &FormatOptions::default());
    assert_eq!(f("sphere   1 0 0 0"), "sphere 1 0 0 0\n");
    assert_eq!(
        f("\n\n\nsphere 1 0\n0 0\n\n\n\nbox 0 0 0 1 1 1\n"),
        "sphere 1 0 0 0\n\nbox 0 0 0 1 1 1\n"
    );
    // Signs glue to their numbers; binary operators are spaced; paths and
    // words with `-` are not split.
    assert_eq!(
        f("translate ( a-1 - 2 ) (- b*3) (a / b) ../maps/x.hf"),
        "translate (a-1 - 2) (-b * 3) (a / b) ../maps/x.hf\n"
    );
    assert_eq!(f("filter box\nsample 3"), "filter box\nsample 3\n");
    assert_eq!(
        f("name box1 box 0 0 0 1 1 1"),
        "name box1 box 0 0 0 1 1 1\n"
    );
    assert_eq!(
        f("list list sphere 1 0 0 0 end end"),
        "list\n    list\n        sphere 1 0 0 0\n    end\nend\n"
    );
    assert_eq!(f("a/*x*/b"), "a /*x*/ b\n");
}

fn rayshade_stdin(dir: &Path, args: &[&str], input: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes())
        .expect("writes");
    let o = child.wait_with_output().expect("finishes");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn command_line() {
    let dir = fresh_dir("fmt-cli");
    std::fs::create_dir_all(dir.join("sub")).expect("mkdir");
    let messy = "sphere   1 0 0 0\nlist sphere 1 0 0 0 end\n";
    let clean = "sphere 1 0 0 0\nlist\n    sphere 1 0 0 0\nend\n";
    std::fs::write(dir.join("a.ray"), messy).expect("write");
    std::fs::write(dir.join("sub/b.ray"), clean).expect("write");
    std::fs::write(dir.join("sub/notes.txt"), messy).expect("write");

    // --check lists what would change, exits 1, changes nothing.
    let r = run_in(&dir, &["fmt", "--check", "."]);
    assert_eq!(r.status, 1, "{}", r.stderr);
    assert!(
        r.stdout.contains("a.ray") && !r.stdout.contains("b.ray"),
        "{}",
        r.stdout
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("a.ray")).expect("read"),
        messy
    );

    // --diff shows a unified diff.
    let r = run_in(&dir, &["fmt", "--diff", "a.ray"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(
        r.stdout
            .starts_with("--- a/a.ray\n+++ b/a.ray\n@@ -1,2 +1,4 @@\n"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("\n-sphere   1 0 0 0\n") && r.stdout.contains("\n+sphere 1 0 0 0\n"),
        "{}",
        r.stdout
    );

    // In place; then --check is clean.
    let r = run_in(&dir, &["fmt", "."]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert_eq!(
        std::fs::read_to_string(dir.join("a.ray")).expect("read"),
        clean
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("sub/notes.txt")).expect("read"),
        messy
    );
    let r = run_in(&dir, &["fmt", "--check", "."]);
    assert_eq!(r.status, 0, "{}{}", r.stdout, r.stderr);

    // Standard input to standard output.
    let (code, out, err) = rayshade_stdin(&dir, &["fmt", "-"], messy);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out, clean);

    // --expand: preprocessed, defaults written, no cpp needed.
    let fixture = fixture();
    let r = run_in(
        &dir,
        &[
            "fmt",
            "--diff",
            "--expand",
            fixture.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(r.stdout.contains("+maxdepth 5\n"), "{}", r.stdout);
    assert!(r.stdout.contains("-#include"), "{}", r.stdout);

    // A missing file: exit 2 with a diagnostic.
    let r = run_in(&dir, &["fmt", "missing.ray"]);
    assert_eq!(r.status, 2);
    assert!(r.stderr.contains("RS090"), "{}", r.stderr);
}
