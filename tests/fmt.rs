//! `rayshade fmt`: idempotent, keeps the scene (the model before and after
//! is the same), keeps comments where they are and directives; refuses a
//! file that does not parse; macro items, line endings; the command line's
//! in place, `--check`, `--diff`, folders, stdin and `--expand`.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use rayshade::converters::ray::{format_source, format_text, FormatOptions};
use rayshade::diagnostic::Severity;
use rayshade::load::{load_scene_with, LoadOptions};
use rayshade::syntax::preprocess::{FileLoader, FsLoader, MacroOption};

use crate::common::{corpus, fresh_dir, root, run_in};
use crate::writer::{first_difference, load_options, normalized};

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

fn overlay(path: &Path, text: Option<&str>) -> Overlay {
    let mut files = HashMap::new();
    if let Some(t) = text {
        files.insert(path.to_path_buf(), t.to_string());
    }
    Overlay(files)
}

fn model(path: &Path, text: Option<&str>, options: &LoadOptions) -> serde_json::Value {
    let loaded = load_scene_with(path, &overlay(path, text), options).expect("reads");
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

/// `text` formatted as `rayshade fmt` formats the file at `path` (macro
/// calls known from reading it), or `None` if it does not parse.
fn fmt_source(path: &Path, text: &str, options: &LoadOptions) -> Option<String> {
    format_source(
        path,
        &overlay(path, Some(text)),
        &options.preprocess,
        &FormatOptions::default(),
    )
    .expect("reads")
    .formatted
}

/// Formats a file; checks it is a fixed point and keeps the model.
fn check_file(path: &Path, options: &LoadOptions) -> String {
    let text = std::fs::read_to_string(path).expect("reads");
    let once = fmt_source(path, &text, options).expect("parses");
    let twice = fmt_source(path, &once, options).expect("parses");
    assert_eq!(once, twice, "{}: fmt is not idempotent", path.display());
    let before = model(path, None, options);
    let after = model(path, Some(&once), options);
    if let Some(d) = first_difference(&before, &after, "") {
        panic!("{}: fmt changed the scene at {d}\n{once}", path.display());
    }
    once
}

/// Where a comment sits on its lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    /// Nothing but blanks before it on its first line.
    OwnLine,
    /// Text before it, nothing after it on its last line.
    Trailing,
    /// Text before and after it.
    Inline,
}

/// The comments of a text with their places (a plain scan, independent of
/// the formatter's lexer; the corpus has no `/*` or `//` inside anything
/// else), CRLF read as LF.
fn comment_places(text: &str) -> Vec<(String, Place)> {
    let text = text.replace("\r\n", "\n");
    let mut out = Vec::new();
    let mut pos = 0;
    while pos < text.len() {
        let rest = &text[pos..];
        let (start, len) = match (rest.find("/*"), rest.find("//")) {
            (Some(b), Some(l)) if l < b => (l, rest[l..].find('\n').unwrap_or(rest.len() - l)),
            (Some(b), _) => (b, rest[b..].find("*/").map_or(rest.len() - b, |e| e + 2)),
            (None, Some(l)) => (l, rest[l..].find('\n').unwrap_or(rest.len() - l)),
            (None, None) => break,
        };
        let (start, end) = (pos + start, pos + start + len);
        let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[end..].find('\n').map_or(text.len(), |i| end + i);
        let before = !text[line_start..start].trim().is_empty();
        let after = !text[end..line_end].trim().is_empty();
        let place = match (before, after) {
            (false, _) => Place::OwnLine,
            (true, false) => Place::Trailing,
            (true, true) => Place::Inline,
        };
        out.push((text[start..end].trim_end().to_string(), place));
        pos = end;
    }
    out
}

/// What is wrong with the comments of `after`, formatted from `before`:
/// every comment must be there, in the same order, between the same text
/// (all but white space is the same, in the same order), on a line of its
/// own if it was, at the end of its line if it was; an inline comment may
/// end its line (when an item starts after it).
fn comments_out_of_place(before: &str, after: &str) -> Option<String> {
    let squeeze = |t: &str| -> String { t.chars().filter(|c| !c.is_whitespace()).collect() };
    if squeeze(before) != squeeze(after) {
        return Some("more than white space changed".into());
    }
    let (b, a) = (comment_places(before), comment_places(after));
    if b.len() != a.len() {
        return Some(format!("{} comments before, {} after", b.len(), a.len()));
    }
    for ((text_b, place_b), (text_a, place_a)) in b.iter().zip(&a) {
        if text_b != text_a {
            return Some(format!("{text_b:?} became {text_a:?}"));
        }
        let kept = place_b == place_a || (*place_b == Place::Inline && *place_a == Place::Trailing);
        if !kept {
            return Some(format!("{text_b:?} was {place_b:?}, is {place_a:?}"));
        }
    }
    None
}

/// The corpus formatted by the command line in a copy: every file is a
/// fixed point afterwards (`--check` finds nothing), reads to the same
/// scene model as the original, and keeps its comments in place.
#[test]
fn corpus_copy_formatted_is_stable_same_scene_comments_in_place() {
    let dir = fresh_dir("fmt-corpus");
    let mut pairs = Vec::new();
    for folder in ["rayshade4-examples", "spd"] {
        std::fs::create_dir_all(dir.join(folder)).expect("mkdir");
        for entry in std::fs::read_dir(corpus().join(folder))
            .expect("corpus")
            .flatten()
        {
            let from = entry.path();
            let ext = from.extension().and_then(|e| e.to_str()).unwrap_or("");
            if !matches!(ext, "ray" | "map" | "tga") {
                continue;
            }
            let to = dir.join(folder).join(entry.file_name());
            std::fs::write(&to, std::fs::read(&from).expect("read")).expect("copy");
            if ext == "ray" {
                pairs.push((from, to));
            }
        }
    }
    pairs.sort();
    assert!(pairs.len() > 20, "the corpus is there");
    let r = run_in(&dir, &["fmt", "."]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    // (a) Idempotent: formatting the output changes nothing.
    let r = run_in(&dir, &["fmt", "--check", "."]);
    assert_eq!(r.status, 0, "not a fixed point: {}{}", r.stdout, r.stderr);
    for (original, formatted) in &pairs {
        let name = original.display().to_string();
        let options = load_options(original);
        // (b) The same scene model.
        let before = model(original, None, &options);
        let after = model(formatted, None, &options);
        if let Some(d) = first_difference(&before, &after, "") {
            panic!("{name}: fmt changed the scene at {d}");
        }
        // (c) Comments survive in place.
        let old = std::fs::read_to_string(original).expect("read");
        let new = std::fs::read_to_string(formatted).expect("read");
        if let Some(problem) = comments_out_of_place(&old, &new) {
            panic!("{name}: {problem}");
        }
    }
}

#[test]
fn the_comment_check_catches_packed_and_moved_comments() {
    // planet.ray's per-argument comments, packed onto one line as fmt did.
    let before = "texture fbm 0. /* offset */\n 1. /* scale */\n";
    let packed = "texture fbm 0. /* offset */ 1. /* scale */\n";
    assert!(comments_out_of_place(before, packed).is_some());
    let moved = "/* offset */\ntexture fbm 0. 1. /* scale */\n";
    assert!(comments_out_of_place(before, moved).is_some());
    let kept = "texture fbm 0. /* offset */\n    1. /* scale */\n";
    assert_eq!(comments_out_of_place(before, kept), None);
    let own = "sphere 1 0 0 0\n/* own */ box 0 0 0 1 1 1\n";
    assert!(comments_out_of_place(own, "sphere 1 0 0 0 /* own */\nbox 0 0 0 1 1 1\n").is_some());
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
    assert_eq!(r.stdout, "would reformat ./a.ray\n");
    assert!(
        r.stderr.contains("would reformat 1 of 2 files"),
        "{}",
        r.stderr
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("a.ray")).expect("read"),
        messy
    );

    // --diff shows a unified diff with lint's headers, changes nothing and
    // exits 1 as something would change.
    let r = run_in(&dir, &["fmt", "--diff", "a.ray"]);
    assert_eq!(r.status, 1, "{}", r.stderr);
    assert!(
        r.stdout
            .starts_with("--- a.ray\n+++ a.ray\n@@ -1,2 +1,4 @@\n"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("\n-sphere   1 0 0 0\n") && r.stdout.contains("\n+sphere 1 0 0 0\n"),
        "{}",
        r.stdout
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("a.ray")).expect("read"),
        messy
    );
    let r = run_in(&dir, &["fmt", "--diff", "sub/b.ray"]);
    assert_eq!((r.status, r.stdout.as_str()), (0, ""), "{}", r.stderr);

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
    assert_eq!(r.status, 1, "{}", r.stderr);
    assert!(r.stdout.contains("+maxdepth 5\n"), "{}", r.stdout);
    assert!(r.stdout.contains("-#include"), "{}", r.stdout);

    // A missing file: exit 2 with a diagnostic.
    let r = run_in(&dir, &["fmt", "missing.ray"]);
    assert_eq!(r.status, 2);
    assert!(r.stderr.contains("RS090"), "{}", r.stderr);
}

/// A file that does not parse is left alone in every mode (exit 1, the
/// errors shown), as rustfmt does: the unclosed `(` once made fmt join
/// three items on one line. Errors of meaning (an undefined surface) do not
/// stop it.
#[test]
fn refuses_a_file_that_does_not_parse() {
    let dir = fresh_dir("fmt-refuse");
    let broken = "sphere 1 0 0 0\nsphere 1 (2 0 0\nbox 0 0 0 1 1 1\nsphere 2 0 0 0\n";
    std::fs::write(dir.join("broken.ray"), broken).expect("write");
    for args in [
        &["fmt", "broken.ray"][..],
        &["fmt", "--check", "broken.ray"],
        &["fmt", "--diff", "broken.ray"],
        &["fmt", "--expand", "broken.ray"],
    ] {
        let r = run_in(&dir, args);
        assert_eq!(r.status, 1, "{args:?}: {}", r.stderr);
        assert_eq!(r.stdout, "", "{args:?}");
        assert!(
            r.stderr.contains("RS015") && r.stderr.contains("broken.ray:2:13"),
            "{args:?}: {}",
            r.stderr
        );
        assert!(
            r.stderr.contains("RS975") && r.stderr.contains("left as it is"),
            "{args:?}: {}",
            r.stderr
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("broken.ray")).expect("read"),
            broken
        );
    }
    // In a folder the others are formatted, an error of meaning included.
    std::fs::write(dir.join("messy.ray"), "sphere   1 0 0 0\n").expect("write");
    std::fs::write(dir.join("meaning.ray"), "sphere   nosuch 1 0 0 0\n").expect("write");
    let r = run_in(&dir, &["fmt", "."]);
    assert_eq!(r.status, 1, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("reformatted 2 of 3 files; 1 not formatted (errors)"),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains("RS020"), "{}", r.stderr);
    for (file, text) in [
        ("broken.ray", broken),
        ("messy.ray", "sphere 1 0 0 0\n"),
        ("meaning.ray", "sphere nosuch 1 0 0 0\n"),
    ] {
        assert_eq!(std::fs::read_to_string(dir.join(file)).expect("read"), text);
    }
    // Standard input: nothing on standard output.
    let (code, out, err) = rayshade_stdin(&dir, &["fmt", "-"], broken);
    assert_eq!((code, out.as_str()), (1, ""), "{err}");
    assert!(err.contains("RS015"), "{err}");
    // Other syntax errors: an unclosed aggregate, a stray `end`, an include
    // that is not there, an unterminated comment.
    for (text, code) in [
        ("list\nsphere 1 0 0 0\n", "RS013"),
        ("sphere 1 0 0 0\nend\n", "RS014"),
        ("#include \"nowhere.ray\"\nsphere 1 0 0 0\n", "RS070"),
        ("sphere 1 0 0 0 /* open\n", "RS001"),
    ] {
        let path = dir.join("other.ray");
        let outcome = format_source(
            &path,
            &overlay(&path, Some(text)),
            &Default::default(),
            &FormatOptions::default(),
        )
        .expect("reads");
        assert!(outcome.formatted.is_none(), "{text:?}");
        assert!(
            outcome.diagnostics.iter().any(|d| d.code.code == code),
            "{text:?}"
        );
    }
}

/// A comment at the end of a line stays there, and what followed it on the
/// next line goes on a continuation line (planet.ray's per-argument
/// comments were packed onto one line).
#[test]
fn trailing_comments_stay_at_the_end_of_their_lines() {
    let planet = corpus().join("rayshade4-examples/planet.ray");
    let out = check_file(&planet, &load_options(&planet));
    let expected = "sphere ambient .06 .05 .04 diffuse .9 .85 .8 1.0 0 0 0
    texture fbm 0. /* offset */
        1. /* scale */
        0.3 /* h */
        LACUNARITY /* lambda */
        OCTAVES /* octaves */
        -.2 /* thresh */
        planet.map /* mapname */
        EXPAND(0.7)
";
    assert!(out.ends_with(expected), "{out}");
    let f = |s: &str| format_text(s, &FormatOptions::default());
    for (input, formatted) in [
        // After `name NAME`, the object keeps its line.
        (
            "name s1 /* outer */\nlist\nsphere 1 0 0 0\nend\n",
            "name s1 /* outer */\nlist\n    sphere 1 0 0 0\nend\n",
        ),
        (
            "surface red // red\n diffuse 1 0 0\n",
            "surface red // red\n    diffuse 1 0 0\n",
        ),
        // Inline comments stay inline; one before an item ends its line.
        ("sphere /* r */ 1 0 0 0\n", "sphere /* r */ 1 0 0 0\n"),
        (
            "sphere 1 0 0 0 /* a */ box 0 0 0 1 1 1\n",
            "sphere 1 0 0 0 /* a */\nbox 0 0 0 1 1 1\n",
        ),
        // A comment on its own line is indented like the line after it;
        // before `end`, like the members.
        (
            "surface red\n/* the colour */\ndiffuse 1 0 0\n",
            "surface red\n    /* the colour */\n    diffuse 1 0 0\n",
        ),
        (
            "list\nsphere 1 0 0 0\n\n  /* last */\nend\n",
            "list\n    sphere 1 0 0 0\n\n    /* last */\nend\n",
        ),
        (
            "/* a */ /* b */\nsphere 1 0 0 0 /* c */\n",
            "/* a */ /* b */\nsphere 1 0 0 0 /* c */\n",
        ),
    ] {
        assert_eq!(f(input), formatted, "{input:?}");
        assert_eq!(f(formatted), formatted, "{formatted:?}");
        assert_eq!(comments_out_of_place(input, formatted), None, "{input:?}");
    }
}

/// A macro call that expands to an item (or opens or ends an aggregate)
/// stays on its own line: what the macros are is read from the file, its
/// includes and the command line, as rayshade reads it.
#[test]
fn macro_calls_used_as_items_stay_on_their_own_lines() {
    let dir = fresh_dir("fmt-macros");
    std::fs::write(
        dir.join("balls.inc.ray"),
        "#define BALL(x) sphere 1 x 0 0\n#define GROUP list\n#define DONE end\n",
    )
    .expect("write");
    let text = "#include \"balls.inc.ray\"
#define TWO BALL(7) BALL(8)
BALL(1) BALL(2)
list
BALL(3)
BALL(4)
end
GROUP sphere 1 0 0 0 BALL(5) DONE
TWO sphere 1 0 0 0 scale 2 2 2 OUTER
";
    let expected = "#include \"balls.inc.ray\"
#define TWO BALL(7) BALL(8)
BALL(1)
BALL(2)
list
    BALL(3)
    BALL(4)
end
GROUP
    sphere 1 0 0 0
    BALL(5)
DONE
TWO
sphere 1 0 0 0 scale 2 2 2
OUTER
";
    let path = dir.join("main.ray");
    std::fs::write(&path, text).expect("write");
    let mut options = LoadOptions::default();
    options
        .preprocess
        .macros
        .push(MacroOption::parse_define("OUTER=box 0 0 0 1 1 1"));
    assert_eq!(check_file(&path, &options), expected);
    // The command line reads the macros the same way.
    let r = run_in(
        &dir,
        &["fmt", "--define", "OUTER=box 0 0 0 1 1 1", "main.ray"],
    );
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert_eq!(std::fs::read_to_string(&path).expect("read"), expected);
}

/// CRLF files stay CRLF; a file with mixed endings gets its first line's
/// ending throughout (rustfmt's `newline_style = "Auto"`), one without any
/// line ending gets LF.
#[test]
fn line_endings_follow_the_first_line() {
    let f = |s: &str| format_text(s, &FormatOptions::default());
    for (input, formatted) in [
        (
            "sphere   1 0 0 0\r\nlist sphere 1 0 0 0 end\r\n",
            "sphere 1 0 0 0\r\nlist\r\n    sphere 1 0 0 0\r\nend\r\n",
        ),
        (
            "#define A \\\r\n  1\r\nsphere A 0 0 0 // r\r\n",
            "#define A \\\r\n  1\r\nsphere A 0 0 0 // r\r\n",
        ),
        (
            "sphere 1 0 0 0\r\n/* a\nb */\nbox 0 0 0 1 1 1\n",
            "sphere 1 0 0 0\r\n/* a\r\nb */\r\nbox 0 0 0 1 1 1\r\n",
        ),
        (
            "/* a\nb */\r\nsphere 1 0 0 0\r\n",
            "/* a\nb */\nsphere 1 0 0 0\n",
        ),
        ("sphere 1 0 0 0", "sphere 1 0 0 0\n"),
    ] {
        assert_eq!(f(input), formatted, "{input:?}");
        assert_eq!(f(formatted), formatted, "{formatted:?}");
    }
    // In place: stays CRLF, the same scene, and --check is clean after.
    let dir = fresh_dir("fmt-crlf");
    let path = dir.join("crlf.ray");
    let text = "surface red diffuse 1 0 0\r\nlist sphere red 1 0 0 0   /* one */\r\n box red 0 0 0 1 1 1 end\r\n";
    std::fs::write(&path, text).expect("write");
    let once = check_file(&path, &LoadOptions::default());
    let r = run_in(&dir, &["fmt", "crlf.ray"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    let written = std::fs::read_to_string(&path).expect("read");
    assert_eq!(written, once);
    assert_eq!(
        written,
        "surface red diffuse 1 0 0\r\nlist\r\n    sphere red 1 0 0 0 /* one */\r\n    box red 0 0 0 1 1 1\r\nend\r\n"
    );
    assert_eq!(run_in(&dir, &["fmt", "--check", "crlf.ray"]).status, 0);
}

/// `fmt --diff` and `lint --diff` write the same headers (the path as
/// given) and both exit 1 when they show a change.
#[test]
fn diff_headers_are_the_same_as_lints() {
    let dir = fresh_dir("fmt-diff-headers");
    let fixture = root().join("tests/fixtures/lint/RS202.ray");
    std::fs::write(
        dir.join("pyramid.ray"),
        std::fs::read(fixture).expect("read"),
    )
    .expect("write");
    let lint = run_in(&dir, &["lint", "--diff", "pyramid.ray"]);
    let fmt = run_in(&dir, &["fmt", "--diff", "pyramid.ray"]);
    let headers = |out: &str| out.lines().take(2).map(str::to_string).collect::<Vec<_>>();
    assert_eq!(
        headers(&lint.stdout),
        ["--- pyramid.ray", "+++ pyramid.ray"]
    );
    assert_eq!(headers(&fmt.stdout), headers(&lint.stdout));
    assert_eq!(
        (lint.status, fmt.status),
        (1, 1),
        "{}{}",
        lint.stderr,
        fmt.stderr
    );
}

// ------------------------------------------------------------ properties

/// Items of a generated scene, as tokens (a macro call or a parenthesised
/// expression is one token).
const ITEMS: &[&[&str]] = &[
    &["sphere", "1", "0", "0", "0"],
    &["sphere", "red", "1", "-2", "0", "0"],
    &["box", "0", "0", "0", "1", "1", "1"],
    &["sphere", "1", "0", "0", "0", "translate", "1", "-2", "3"],
    &[
        "sphere", "1", "0", "0", "0", "texture", "marble", "scale", "2", "2", "2",
    ],
    &["sphere", "1", "0", "0", "0", "EXPAND(2)"],
    &["sphere", "R", "0", "0", "(R * -2)"],
    &[
        "surface", "s", "diffuse", "1", "0", "0", "specular", ".5", ".5", ".5",
    ],
    &["BALL(1)"],
    &["A"],
    &["name", "n", "sphere", "1", "0", "0", "0"],
];

/// Items that only the top level takes.
const TOP_ITEMS: &[&[&str]] = &[
    &["light", "1", "point", "0", "0", "5"],
    &["eyep", "0", "-10", "0"],
    &["screen", "64", "48"],
    &["define", "k", "(1 + 2)"],
];

/// Aggregate heads and the `end`s that close them.
const OPENS: &[(&[&str], &[&str])] = &[
    (&["list"], &["end"]),
    (
        &["grid", "2", "2", "2"],
        &["end", "translate", "1", "0", "0"],
    ),
    (&["GROUP"], &["DONE"]),
    (&["name", "g", "list"], &["end"]),
];

/// What may stand between two tokens: white space, comments of each kind.
const GAPS: &[&str] = &[
    " ",
    " ",
    " ",
    "  ",
    "\t",
    "\n",
    "\n",
    "\n\n",
    "\n\n\n",
    " /* c */ ",
    "/* d */",
    " /* e */\n",
    "\n/* own */\n",
    "\n  /* a */ /* b */\n",
    " // line\n",
    "\n// own line\n",
    " /* two\n lines */ ",
    "\n#if 1\n",
];

const PRELUDE: &str = "#define BALL(x) sphere 1 x 0 0
#define A sphere 2 0 0 0
#define R 1.5
#define EXPAND(x) scale x x x
#define GROUP list
#define DONE end
surface red diffuse 1 0 0
";

/// A scene made of [`ITEMS`] in nested [`OPENS`], every token separated by
/// a random [`GAPS`] entry; an `#if 1` gap gets its `#endif` at the next
/// item start. `ending` 1 makes it CRLF, 2 makes only the first line CRLF.
fn scene(choices: &[(usize, usize)], ending: usize) -> String {
    let mut tokens: Vec<&str> = Vec::new();
    let mut open: Vec<&[&str]> = Vec::new();
    for &(what, _) in choices {
        match what % 4 {
            0 if !open.is_empty() => {
                tokens.push("\u{0}");
                tokens.extend(open.pop().into_iter().flatten());
            }
            1 if open.len() < 3 => {
                let (head, end) = OPENS[what / 4 % OPENS.len()];
                tokens.push("\u{0}");
                tokens.extend(head);
                tokens.push("\u{0}");
                tokens.extend(ITEMS[what % ITEMS.len()]);
                open.push(end);
            }
            2 if open.is_empty() => {
                tokens.push("\u{0}");
                tokens.extend(TOP_ITEMS[what / 4 % TOP_ITEMS.len()]);
            }
            _ => {
                tokens.push("\u{0}");
                tokens.extend(ITEMS[what / 4 % ITEMS.len()]);
            }
        }
    }
    while let Some(end) = open.pop() {
        tokens.push("\u{0}");
        tokens.extend(end);
    }
    let mut text = PRELUDE.to_string();
    let mut gaps = choices.iter().map(|c| c.1).cycle();
    let mut in_if = false;
    for t in tokens {
        if t == "\u{0}" {
            // An item starts: close an open `#if`.
            if in_if {
                text.push_str("\n#endif\n");
                in_if = false;
            }
            continue;
        }
        text.push_str(t);
        let gap = GAPS[gaps.next().unwrap_or(0) % GAPS.len()];
        if gap == "\n#if 1\n" {
            if in_if {
                text.push(' ');
                continue;
            }
            in_if = true;
        }
        text.push_str(gap);
    }
    if in_if {
        text.push_str("\n#endif\n");
    }
    match ending {
        1 => text.replace('\n', "\r\n"),
        2 => text.replacen('\n', "\r\n", 1),
        _ => text,
    }
}

/// The model of `text` as `main.ray`, errors or not (only white space
/// differs between the two texts compared, so their errors are the same).
fn model_of(text: &str) -> serde_json::Value {
    let path = Path::new("main.ray");
    let loaded = load_scene_with(path, &overlay(path, Some(text)), &LoadOptions::default())
        .expect("in memory");
    normalized(&loaded.scene)
}

proptest::proptest! {
    #![proptest_config(crate::properties::config(200))]

    /// Any generated scene: fmt accepts it, its output is a fixed point,
    /// reads to the same model, keeps every comment in place, and has the
    /// first line's ending throughout.
    #[test]
    fn generated_scenes_keep_their_model_and_comments(
        choices in proptest::collection::vec((0usize..1000, 0usize..1000), 1..40),
        ending in 0usize..3,
    ) {
        let text = scene(&choices, ending);
        let path = Path::new("main.ray");
        let options = LoadOptions::default();
        let once = fmt_source(path, &text, &options);
        proptest::prop_assert!(once.is_some(), "refused:\n{text}");
        let once = once.unwrap_or_default();
        let twice = fmt_source(path, &once, &options).unwrap_or_default();
        proptest::prop_assert_eq!(&once, &twice, "not idempotent:\n{}", text);
        if let Some(d) = first_difference(&model_of(&text), &model_of(&once), "") {
            proptest::prop_assert!(false, "the scene changed at {d}:\n{text}\n---\n{once}");
        }
        if let Some(problem) = comments_out_of_place(&text, &once) {
            proptest::prop_assert!(false, "{problem}:\n{text}\n---\n{once}");
        }
        let crlf = ending == 1 || ending == 2;
        let lone_lf = once.replace("\r\n", "").contains('\n');
        proptest::prop_assert_eq!(lone_lf, !crlf, "line endings:\n{}", once);
        proptest::prop_assert_eq!(once.contains("\r\n"), crlf, "line endings:\n{}", once);
    }
}
