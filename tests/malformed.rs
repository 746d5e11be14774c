//! Malformed input through the binary: every case is a small scene (and the
//! files it includes) written to its own folder under `tests/tmp/`, checked
//! with `rayshade check --format json` in that folder. Each case states the
//! exact list of diagnostics it must produce — code, severity and the
//! 1-based `line:column` of the primary place (with the file when it is not
//! the main one) — and the exit status. Every run must end within a second
//! (a hang guard, not a benchmark) and write JSON exactly as
//! `docs/diagnostics.md` documents it. A few cases are also compared with
//! committed snapshots of the human output (`tests/out/malformed/`).

use std::path::Path;
use std::time::Duration;

use serde_json::Value;

use crate::common::{assert_snapshot, fresh_dir, run_in, Run};

/// The main file of every case.
const MAIN: &str = "main.ray";

/// A run slower than this fails the case (after one retry, see [`timed`]).
const LIMIT: Duration = Duration::from_secs(1);

/// The fields of a `--format json` diagnostic, in the documented order.
const FIELDS: [&str; 13] = crate::common::JSON_DIAGNOSTIC_FIELDS;

type Check = fn(&Case, &Run, &[Value]);

struct Case {
    name: &'static str,
    /// `(path relative to the case folder, contents)`; the first is `main.ray`.
    files: Vec<(String, Vec<u8>)>,
    args: Vec<String>,
    /// Every diagnostic in output order, as [`describe`] writes it;
    /// `None`: too many to list, the extra check looks at them.
    expect: Option<Vec<&'static str>>,
    exit: i32,
    /// Also compare the human output (`--color never`) with
    /// `tests/out/malformed/NAME.txt`.
    human: bool,
    /// Positions are logical (`#line` markers): do not look them up in the
    /// files' text.
    logical: bool,
    check: Option<Check>,
}

/// A case whose main file is `text`; no diagnostics, exit 0 until said
/// otherwise.
fn case(name: &'static str, text: impl Into<Vec<u8>>) -> Case {
    Case {
        name,
        files: vec![(MAIN.to_string(), text.into())],
        args: Vec::new(),
        expect: Some(Vec::new()),
        exit: 0,
        human: false,
        logical: false,
        check: None,
    }
}

impl Case {
    fn file(mut self, path: impl Into<String>, text: impl Into<Vec<u8>>) -> Case {
        self.files.push((path.into(), text.into()));
        self
    }
    fn args(mut self, args: &[&str]) -> Case {
        self.args = args.iter().map(|a| a.to_string()).collect();
        self
    }
    /// The diagnostics expected; the exit status follows from their
    /// severities (1 if any is an error) unless [`Case::exit`] says otherwise.
    fn expect(mut self, list: &[&'static str]) -> Case {
        self.expect = Some(list.to_vec());
        self.exit = i32::from(list.iter().any(|d| d.contains(" error ")));
        self
    }
    /// Too many diagnostics to list: the extra check counts them.
    fn many(mut self) -> Case {
        self.expect = None;
        self
    }
    fn exit(mut self, status: i32) -> Case {
        self.exit = status;
        self
    }
    fn human(mut self) -> Case {
        self.human = true;
        self
    }
    fn logical(mut self) -> Case {
        self.logical = true;
        self
    }
    fn check(mut self, f: Check) -> Case {
        self.check = Some(f);
        self
    }
}

/// `CODE severity [file:]line:column`, the file left out when it is the
/// main one, `-` for a diagnostic without a place.
fn describe(d: &Value) -> String {
    let code = d["code"].as_str().unwrap_or("?");
    let severity = d["severity"].as_str().unwrap_or("?");
    let place = match (d["file"].as_str(), d["line"].as_u64(), d["column"].as_u64()) {
        (Some(MAIN), Some(l), Some(c)) => format!("{l}:{c}"),
        (Some(f), Some(l), Some(c)) => format!("{f}:{l}:{c}"),
        _ => "-".to_string(),
    };
    format!("{code} {severity} {place}")
}

/// Runs `rayshade check ARGS` in `dir`; a run that uses more than
/// [`LIMIT`] of CPU time fails. CPU time, not wall time: the machine is
/// shared, and a busy scheduler is not a slow path (a hang is caught by the
/// wall-time watchdog of [`run_in`]).
fn timed(dir: &Path, args: &[&str]) -> Result<Run, String> {
    let run = run_in(dir, args);
    if run.cpu <= LIMIT {
        return Ok(run);
    }
    Err(format!(
        "used {:?} of CPU time (limit {LIMIT:?}; wall {:?})",
        run.cpu, run.elapsed
    ))
}

/// The number of lines of `text` as positions count them.
fn line_count(text: &str) -> usize {
    text.split('\n').count()
}

/// Checks one place (`file, line, column, end_line, end_column` of an
/// object) against the documentation and, when `texts` has the file, against
/// its text.
fn check_place(
    v: &Value,
    what: &str,
    texts: Option<&[(String, String)]>,
    errors: &mut Vec<String>,
) {
    let keys = ["line", "column", "end_line", "end_column"];
    let nums: Vec<Option<u64>> = keys.iter().map(|k| v[*k].as_u64()).collect();
    if nums.iter().all(Option::is_none) {
        for k in keys {
            if !v[k].is_null() {
                errors.push(format!(
                    "{what}: `{k}` is neither a number nor null: {}",
                    v[k]
                ));
            }
        }
        return;
    }
    let [Some(line), Some(column), Some(end_line), Some(end_column)] = nums[..] else {
        errors.push(format!("{what}: some positions are null, some not: {v}"));
        return;
    };
    if line < 1 || column < 1 || end_line < 1 || end_column < 1 {
        errors.push(format!("{what}: positions are 1-based: {v}"));
    }
    if (end_line, end_column) < (line, column) {
        errors.push(format!("{what}: the end is before the start: {v}"));
    }
    let Some(file) = v["file"].as_str() else {
        errors.push(format!("{what}: a place without a file: {v}"));
        return;
    };
    let Some(texts) = texts else { return };
    // `--define` macros are spelled in a made-up `<command line>` file.
    if file.starts_with('<') {
        return;
    }
    let Some((_, text)) = texts.iter().find(|(name, _)| name == file) else {
        errors.push(format!(
            "{what}: file `{file}` is not one of the case's files"
        ));
        return;
    };
    // The place must be in the file: the line exists, the column is at most
    // one past its last character.
    for (l, c) in [(line, column), (end_line, end_column)] {
        let Some(text_line) = text.split('\n').nth(l as usize - 1) else {
            errors.push(format!(
                "{what}: line {l} is past the end of `{file}` ({} lines)",
                line_count(text)
            ));
            continue;
        };
        let chars = text_line.chars().count() as u64;
        if c > chars + 1 {
            errors.push(format!(
                "{what}: column {c} is past the end of line {l} of `{file}` ({chars} characters)"
            ));
        }
    }
}

/// The documented shape of `--format json` output (docs/diagnostics.md).
fn check_json(stdout: &str, list: &[Value], texts: Option<&[(String, String)]>) -> Vec<String> {
    let mut errors = Vec::new();
    // Field order: the pretty printer puts the fields of each top-level
    // object on lines indented by exactly two spaces.
    let top: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("  \"") && !l.starts_with("   "))
        .filter_map(|l| l.trim_start().strip_prefix('"')?.split('"').next())
        .collect();
    let expected: Vec<&str> = FIELDS
        .iter()
        .copied()
        .cycle()
        .take(FIELDS.len() * list.len())
        .collect();
    if top != expected {
        errors.push(format!(
            "fields are not exactly {FIELDS:?} in order: {top:?}"
        ));
    }
    for (i, d) in list.iter().enumerate() {
        let what = format!("diagnostic {i} ({})", describe(d));
        let Some(obj) = d.as_object() else {
            errors.push(format!("{what}: not an object"));
            continue;
        };
        if obj.len() != FIELDS.len() || FIELDS.iter().any(|f| !obj.contains_key(*f)) {
            errors.push(format!(
                "{what}: fields {:?}",
                obj.keys().collect::<Vec<_>>()
            ));
        }
        let code = d["code"].as_str().unwrap_or("");
        match rayshade::diagnostic::codes::find(code) {
            Some(c) if c.code == code && d["name"] == c.name => {}
            _ => errors.push(format!(
                "{what}: `{code}`/{} is not in the code table",
                d["name"]
            )),
        }
        if !matches!(
            d["severity"].as_str(),
            Some("error" | "warning" | "info" | "hint")
        ) {
            errors.push(format!("{what}: severity {}", d["severity"]));
        }
        if !d["message"].as_str().is_some_and(|m| !m.is_empty()) {
            errors.push(format!("{what}: empty message"));
        }
        if !(d["help"].is_null() || d["help"].is_string()) {
            errors.push(format!("{what}: help {}", d["help"]));
        }
        if !(d["fix"].is_null() || d["fix"].is_object()) {
            errors.push(format!("{what}: fix {}", d["fix"]));
        }
        check_place(d, &what, texts, &mut errors);
        let labels = d["labels"].as_array().cloned().unwrap_or_default();
        for (j, l) in labels.iter().enumerate() {
            let lwhat = format!("{what} label {j}");
            if l["primary"] != Value::Bool(j == 0) {
                errors.push(format!("{lwhat}: only the first label is primary: {l}"));
            }
            check_place(l, &lwhat, texts, &mut errors);
        }
        // The top-level place is the primary label's.
        if let Some(first) = labels.first() {
            for k in ["file", "line", "column", "end_line", "end_column"] {
                if first[k] != d[k] {
                    errors.push(format!("{what}: `{k}` differs from the primary label's"));
                }
            }
        } else if !d["line"].is_null() {
            errors.push(format!("{what}: a place but no label"));
        }
        for (j, n) in d["notes"]
            .as_array()
            .cloned()
            .unwrap_or_default()
            .iter()
            .enumerate()
        {
            let nwhat = format!("{what} note {j}");
            if !n["message"].as_str().is_some_and(|m| !m.is_empty()) {
                errors.push(format!("{nwhat}: no message"));
            }
            if !n["file"].is_null() || !n["line"].is_null() {
                check_place(n, &nwhat, texts, &mut errors);
            }
        }
    }
    errors
}

/// Runs one case; returns what is wrong with it and the time of the
/// JSON run.
fn run_case(case: &Case) -> (Vec<String>, Duration) {
    let dir = fresh_dir(&format!("malformed/{}", case.name));
    for (path, text) in &case.files {
        let full = dir.join(path);
        if let Some(parent) = full.parent() {
            std::fs::create_dir_all(parent).expect("case subfolder");
        }
        std::fs::write(&full, text).expect("write case file");
    }
    let mut args = vec!["check", "--format", "json"];
    args.extend(case.args.iter().map(String::as_str));
    args.push(MAIN);
    let mut errors = Vec::new();
    let run = match timed(&dir, &args) {
        Ok(run) => run,
        Err(e) => return (vec![e], LIMIT),
    };
    let list: Vec<Value> = match serde_json::from_str::<Value>(&run.stdout) {
        Ok(Value::Array(list)) => list,
        other => {
            let e = format!("stdout is not a JSON array: {other:?}\n{}", run.stdout);
            return (vec![e], run.cpu);
        }
    };
    let actual: Vec<String> = list.iter().map(describe).collect();
    if case.expect.as_ref().is_some_and(|e| *e != actual) {
        errors.push(format!(
            "diagnostics\n  expected {:?}\n  actual   {actual:?}\n  messages {:?}",
            case.expect,
            list.iter()
                .map(|d| d["message"].as_str().unwrap_or(""))
                .collect::<Vec<_>>()
        ));
    }
    if run.status != case.exit {
        errors.push(format!(
            "exit status {} (expected {})",
            run.status, case.exit
        ));
    }
    if !run.stderr.is_empty() {
        errors.push(format!(
            "JSON mode writes nothing to stderr: {}",
            run.stderr
        ));
    }
    let texts: Vec<(String, String)> = case
        .files
        .iter()
        .map(|(p, t)| (p.clone(), String::from_utf8_lossy(t).into_owned()))
        .collect();
    // Decoded as Latin-1 or CR-heavy files: columns are still in characters
    // of the decoded text, which is what `from_utf8_lossy` approximates for
    // the ASCII files we look up; skip the look-up for logical positions.
    let lookup = (!case.logical).then_some(&texts[..]);
    errors.extend(check_json(&run.stdout, &list, lookup));
    if let Some(check) = case.check {
        // Collected as a panic message so one case cannot hide the others.
        let result =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(case, &run, &list)));
        if let Err(p) = result {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            errors.push(format!("extra check: {msg}"));
        }
    }
    if case.human {
        let mut args = vec!["check", "--color", "never"];
        args.extend(case.args.iter().map(String::as_str));
        args.push(MAIN);
        match timed(&dir, &args) {
            Ok(h) => {
                if h.status != case.exit {
                    errors.push(format!("human run: exit status {}", h.status));
                }
                if !h.stdout.is_empty() {
                    errors.push("human mode writes nothing to stdout".into());
                }
                let snap = format!("tests/out/malformed/{}.txt", case.name);
                // The panic message (printed above the report) has the diff.
                let r = std::panic::catch_unwind(|| assert_snapshot(&snap, &h.stderr));
                if r.is_err() {
                    errors.push(format!("human output differs from {snap}"));
                }
            }
            Err(e) => errors.push(format!("human run {e}")),
        }
    }
    (errors, run.cpu)
}

// ------------------------------------------------------------ extra checks

/// The notes of the first diagnostic, as `message @ file:line:column`.
fn notes(d: &Value) -> Vec<String> {
    d["notes"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|n| {
            let place = match (n["file"].as_str(), n["line"].as_u64(), n["column"].as_u64()) {
                (Some(f), Some(l), Some(c)) => format!("{f}:{l}:{c}"),
                _ => "-".into(),
            };
            format!("{} @ {place}", n["message"].as_str().unwrap_or(""))
        })
        .collect()
}

fn first_defined_here(_: &Case, _: &Run, list: &[Value]) {
    assert_eq!(notes(&list[0]), ["first defined here @ main.ray:1:9"]);
}

fn variable_first_defined_here(_: &Case, _: &Run, list: &[Value]) {
    assert_eq!(notes(&list[0]), ["first defined here @ main.ray:1:8"]);
}

fn included_from(_: &Case, _: &Run, list: &[Value]) {
    assert_eq!(
        notes(&list[0]),
        ["included from main.ray @ main.ray:2:10"],
        "the note points at the `#include` file name"
    );
}

fn included_from_twice(_: &Case, _: &Run, list: &[Value]) {
    assert_eq!(
        notes(&list[0]),
        [
            "included from inc/mid.ray @ inc/mid.ray:3:10",
            "included from main.ray @ main.ray:1:10"
        ]
    );
}

fn in_macro_expansion(_: &Case, _: &Run, list: &[Value]) {
    let d = &list[0];
    // Primary: the whole call `S(1)` on line 2.
    assert_eq!(
        (d["end_line"].as_u64(), d["end_column"].as_u64()),
        (Some(2), Some(5))
    );
    // The note points into the `#define` line: at `sphere` in the body.
    assert_eq!(
        notes(d),
        ["in expansion of macro `S`, defined here @ main.ray:1:14"]
    );
}

fn argument_note(_: &Case, _: &Run, list: &[Value]) {
    assert_eq!(
        notes(&list[0]),
        ["in expansion of macro `F`, defined here @ main.ray:1:9"]
    );
}

fn stringify_note(_: &Case, _: &Run, list: &[Value]) {
    for d in list {
        assert_eq!(
            notes(d),
            ["in expansion of macro `S`, defined here @ main.ray:1:9"]
        );
    }
}

fn nested_macro_expansion(_: &Case, _: &Run, list: &[Value]) {
    // The call is `SCENE` on line 3; the error comes from `BALL` inside it.
    assert_eq!(
        notes(&list[0]),
        [
            "in expansion of macro `BALL`, defined here @ main.ray:1:14",
            "in expansion of macro `SCENE`, defined here @ main.ray:2:9"
        ]
    );
}

fn macro_from_command_line(_: &Case, _: &Run, list: &[Value]) {
    assert_eq!(
        notes(&list[0]),
        ["in expansion of macro `SURF`, defined on the command line @ <command line>:1:14"]
    );
}

fn cycle_notes(_: &Case, _: &Run, list: &[Value]) {
    let d = &list[0];
    let message = d["message"].as_str().unwrap_or("");
    assert!(message.contains("b.ray → main.ray"), "{message}");
    // Every inclusion on the way is named, back to the main file.
    let n = notes(d);
    assert_eq!(
        n.last().map(String::as_str),
        Some("included from main.ray @ main.ray:1:10"),
        "{n:?}"
    );
}

fn too_deep(_: &Case, _: &Run, list: &[Value]) {
    let message = list[0]["message"].as_str().unwrap_or("");
    assert!(message.contains("200 levels"), "{message}");
}

fn garbage_is_capped(_: &Case, run: &Run, list: &[Value]) {
    // The default cap keeps 100 errors; the rest are counted.
    let kept = list.iter().filter(|d| d["code"] == "RS002").count();
    assert_eq!(kept, 100);
    let last = list.last().expect("diagnostics");
    assert_eq!(last["code"], "RS019");
    let total: u64 = last["message"]
        .as_str()
        .and_then(|m| m.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("`N more errors not shown`");
    assert_eq!(total + 100, GARBAGE_LEN as u64, "every bad byte is counted");
    assert!(
        run.stdout.len() < 200_000,
        "{} bytes of JSON",
        run.stdout.len()
    );
}

fn human_stays_small(case: &Case, _: &Run, _: &[Value]) {
    // The human report of a 3 MB line must not print the line: snippets of
    // long lines are cut to a window (also the line before a diagnostic on
    // the next line, the RS003 at the end).
    let dir = crate::common::root()
        .join("tests/tmp/malformed")
        .join(case.name);
    let h = run_in(&dir, &["check", "--color", "never", MAIN]);
    assert!(
        h.stderr.len() < 150_000,
        "{} bytes of human output",
        h.stderr.len()
    );
    assert!(h
        .stderr
        .contains("… and 80 more RS002 (invalid-character) in main.ray"));
    assert!(h.stderr.contains("2999900 more errors not shown"));
}

fn long_word_stays_small(case: &Case, run: &Run, list: &[Value]) {
    assert!(
        run.stdout.len() < 10_000,
        "{} bytes of JSON",
        run.stdout.len()
    );
    let message = list[0]["message"].as_str().unwrap_or("");
    assert!(
        message.starts_with("unknown keyword `aaaa") && message.ends_with("a…`"),
        "{message}"
    );
    // The label keeps the whole extent in JSON.
    assert_eq!(list[0]["end_column"], GARBAGE_LEN as u64 + 1);
    let dir = crate::common::root()
        .join("tests/tmp/malformed")
        .join(case.name);
    let h = run_in(&dir, &["check", "--color", "never", MAIN]);
    assert!(
        h.stderr.len() < 10_000,
        "{} bytes of human output",
        h.stderr.len()
    );
}

fn huge_value_message(_: &Case, _: &Run, list: &[Value]) {
    assert_eq!(list[0]["message"], "`1e308 * 10` is not a finite number");
}

fn only_one_line(_: &Case, run: &Run, _: &[Value]) {
    assert!(run.stdout.len() < 5_000, "{}", run.stdout);
}

// ------------------------------------------------------------ inputs

/// The size of the single-line garbage file.
const GARBAGE_LEN: usize = 3_000_000;

/// 3 MB of characters that are not part of the language, on one line
/// (deterministic: a small linear congruential generator).
fn garbage_line() -> Vec<u8> {
    const BAD: &[u8] = b"{};=\"#@!$&|~?[]`'\\";
    let mut x: u32 = 12345;
    let mut v: Vec<u8> = (0..GARBAGE_LEN)
        .map(|_| {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            BAD[(x >> 16) as usize % BAD.len()]
        })
        .collect();
    // `#` in the first column would be a directive; start with another.
    v[0] = b';';
    v.push(b'\n');
    v
}

/// About 3 MB of valid spheres on one line.
fn sphere_line() -> String {
    let mut s = String::with_capacity(3_100_000);
    let mut i = 0u32;
    while s.len() < 3_000_000 {
        s.push_str(&format!("sphere 1 {} {} {} ", i % 97, i % 89, i % 83));
        i += 1;
    }
    s.push('\n');
    s
}

/// `#define A0 x x`, `#define A1 A0 A0`, …: expanding the last one would
/// produce 2^30 tokens.
fn macro_blowup() -> String {
    let mut s = String::from("#define M0 x x\n");
    for i in 1..30 {
        s.push_str(&format!("#define M{i} M{} M{}\n", i - 1, i - 1));
    }
    s.push_str("sphere 1 0 0 0\nM29\n");
    s
}

/// A chain of include files `d1.ray` … `d250.ray`, each including the next.
fn include_chain(mut c: Case) -> Case {
    for i in 1..=250 {
        c = c.file(
            format!("d{i}.ray"),
            format!("#include \"d{}.ray\"\n", i + 1),
        );
    }
    c.file("d251.ray", "sphere 1 0 0 0\n")
}

fn cases() -> Vec<Case> {
    let nested = format!(
        "{}sphere 1 0 0 0 {}\n",
        "list ".repeat(20_000),
        "end ".repeat(20_000)
    );
    vec![
        // ---- lexing
        case(
            "unterminated-comment",
            "sphere 1 0 0 0\n  /* never closed\nsphere 1 0 0 0\n",
        )
        .expect(&["RS001 error 2:3"])
        .human(),
        case(
            "unterminated-comment-u",
            "sphere 1 0 0 0\n  /* never closed\n",
        )
        .args(&["-u"])
        .expect(&["RS001 error 2:3"]),
        // The reference lexer splits `1.5.3` into `1.5` and `.3`: with two
        // more numbers that is a whole sphere, and only worth a warning.
        case("number-two-dots", "sphere 1.5.3 0 0\n").expect(&["RS003 warning 1:8"]),
        case("number-two-dots-too-many", "sphere 1.5.3 0 0 0\n")
            .expect(&["RS012 error 1:1", "RS003 warning 1:8"]),
        // `0x10` is the number 0 and the word `x10`: the sphere has 1 number.
        case("number-hex", "sphere 0x10 0 0 0\n").expect(&["RS012 error 1:1"]),
        case("number-too-large", "sphere 1e999 0 0 0\n").expect(&["RS004 error 1:8"]),
        case("stray-character", "sphere 1 0 0 0;\nsphere 2 0 0 0 {\n")
            .expect(&["RS002 error 1:15", "RS002 error 2:16"]),
        // No quoted strings in rayshade: both quotes are bad characters.
        case("quote", "outfile \"x.rle\"\nsphere 1 0 0 0\n")
            .expect(&["RS002 error 1:9", "RS002 error 1:15"]),
        case("empty-file", "").expect(&["RS030 warning 1:1"]),
        case("only-comments", "/* a comment */\n/* and\n   another */\n")
            .expect(&["RS030 warning 4:1"]),
        // A binary file is read as empty; "nothing to render" would only
        // repeat that.
        case(
            "binary-garbage",
            b"sphere 1 0 0 0\n\x00\x00\x01\x02garbage\x00\n".to_vec(),
        )
        .expect(&["RS007 error 1:1"]),
        // Latin-1 in a comment: read as Latin-1, one warning at the first
        // byte that is not UTF-8 (column in characters).
        case(
            "latin1-comment",
            b"/* caf\xe9 cr\xe8me */\nsphere 1 0 0 0\n".to_vec(),
        )
        .expect(&["RS008 warning 1:7"])
        .logical(),
        case("crlf", "sphere 1 0 0 0\r\nsphere 2 0 0 0\r\n").expect(&["RS006 info 1:15"]),
        // Without cpp the reference rejects the CR; we read it and warn.
        case("crlf-u", "sphere 1 0 0 0\r\nsphere 2 0 0 0\r\n")
            .args(&["-u"])
            .expect(&["RS006 warning 1:15"]),
        case("slash-comment", "sphere 1 0 0 0 // a comment\n"),
        case("slash-comment-u", "sphere 1 0 0 0 // a comment\n")
            .args(&["-u"])
            .expect(&["RS005 error 1:16"]),
        case("define-u", "#define R 1\nsphere 1 0 0 0\n")
            .args(&["-u"])
            .expect(&["RS009 error 1:1"]),
        // ---- syntax
        case("unknown-keyword", "samples 4\nsphere 1 0 0 0\n")
            .expect(&["RS011 error 1:1"])
            .human(),
        case("missing-arguments", "sphere 1 0 0\nsphere 1 0 0 0\n").expect(&["RS012 error 1:1"]),
        case("too-many-numbers", "sphere 1 0 0 0 0\n").expect(&["RS012 error 1:1"]),
        case("missing-vector", "light 1 point 0 0\nsphere 1 0 0 0\n").expect(&["RS012 error 1:9"]),
        case("paren-not-closed", "sphere (1 + 2 0 0 0\n").expect(&["RS015 error 1:15"]),
        case("paren-not-opened", "sphere 1 + 2) 0 0 0\nsphere 1 0 0 0\n")
            .expect(&["RS015 error 1:13"])
            .human(),
        case("paren-extra-close", "sphere (1)) 0 0 0\n").expect(&["RS015 error 1:11"]),
        case("paren-at-item-start", "sphere 1 0 0 0 )\n").expect(&["RS015 error 1:16"]),
        case(
            "path-in-expression",
            "define a 1\ndefine b 2\nsphere (a/b) 0 0 0\n",
        )
        .expect(&["RS018 error 3:9"]),
        case(
            "csg-three-operands",
            "union sphere 1 0 0 0 sphere 1 1 0 0 sphere 1 2 0 0 end\n",
        )
        .expect(&["RS028 error 1:1"]),
        case("csg-one-operand", "difference\n  sphere 1 0 0 0\nend\n").expect(&["RS028 error 1:1"]),
        case("empty-list", "list end\nsphere 1 0 0 0\n").expect(&["RS029 error 1:1"]),
        case("end-without-aggregate", "sphere 1 0 0 0\nend\n").expect(&["RS014 error 2:1"]),
        case("unclosed-aggregate", "list\n  sphere 1 0 0 0\n").expect(&["RS013 error 1:1"]),
        case(
            "option-in-aggregate",
            "list\n  sphere 1 0 0 0\n  eyep 0 0 0\nend\n",
        )
        .expect(&["RS016 error 3:3"]),
        case("keyword-as-variable", "define scale 2\nsphere 1 0 0 0\n")
            .expect(&["RS017 error 1:8"]),
        case(
            "keyword-as-surface",
            "surface wood diffuse 1 0 0\nsphere 1 0 0 0\n",
        )
        .expect(&["RS017 error 1:9"]),
        // An item keyword on the same line, followed by an object, is meant
        // as the name: one error. On the next line it is the next item, the
        // name is missing (that keeps `name` + newline + `sphere …`
        // readable).
        case("item-keyword-as-name", "name light sphere 1 0 0 0\n")
            .expect(&["RS017 error 1:6"]),
        case("name-missing", "name\nsphere 1 0 0 0\n").expect(&["RS012 error 2:1"]),
        // ---- names
        case("undefined-surface", "sphere shiny 1 0 0 0\n").expect(&["RS020 error 1:8"]),
        case("undefined-object", "object thing\n").expect(&["RS021 error 1:8"]),
        case("undefined-variable", "sphere (r) 0 0 0\n").expect(&["RS022 error 1:9"]),
        case(
            "object-used-before-definition",
            "object later\nname later sphere 1 0 0 0\n",
        )
        .expect(&["RS021 error 1:8"]),
        case(
            "variable-used-before-definition",
            "sphere (r) 0 0 0\ndefine r 1\n",
        )
        .expect(&["RS022 error 1:9"]),
        case(
            "variable-redefined",
            "define r 1\ndefine r 2\nsphere (r) 0 0 0\n",
        )
        .expect(&["RS023 error 2:8"])
        .check(variable_first_defined_here),
        case("predefined-redefined", "define pi 3\nsphere 1 0 0 0\n").expect(&["RS023 error 1:8"]),
        case(
            "surface-redefined",
            "surface a diffuse 1 0 0\nsurface a diffuse 0 1 0\nsphere a 1 0 0 0\n",
        )
        .expect(&["RS024 warning 2:9"])
        .check(first_defined_here)
        .human(),
        case("function-as-variable", "sphere (sin) 0 0 0\n").expect(&["RS026 error 1:9"]),
        case("wrong-argument-count", "sphere (hypot(1)) 0 0 0\n").expect(&["RS027 error 1:9"]),
        // ---- values
        case("nan-from-expression", "sphere (0/0) 0 0 0\n").expect(&["RS032 error 1:9"]),
        case("nan-from-function", "sphere (asin(2)) 0 0 0\n").expect(&["RS032 error 1:9"]),
        case("remainder-by-zero", "sphere (5 % 0) 0 0 0\n").expect(&["RS032 error 1:9"]),
        case("time-in-constant", "sphere (time) 0 0 0\n").expect(&["RS025 error 1:8"]),
        case(
            "linear-in-constant",
            "define t (linear(0, 0, 1, 1))\nsphere (t) 0 0 0\n",
        )
        .expect(&["RS025 error 2:8"]),
        case(
            "degenerate-primitives",
            "sphere 0 0 0 0\nbox 0 0 0 1 1 0\ntriangle 0 0 0 1 1 1 2 2 2\nsphere 1 0 0 0\n",
        )
        .expect(&["RS040 warning 1:1", "RS040 warning 2:1", "RS041 info 3:1"]),
        case("zero-scale", "sphere 1 0 0 0 scale 1 0 1\n").expect(&["RS044 error 1:24"]),
        case(
            "singular-transform",
            "sphere 1 0 0 0 transform 1 0 0 0 1 0 0 0 0\n",
        )
        .expect(&["RS045 error 1:16"]),
        case("eye-at-look", "eyep 1 2 3\nlookp 1 2 3\nsphere 1 0 0 0\n")
            .expect(&["RS051 error 2:1"]),
        case(
            "up-parallel-to-view",
            "eyep 0 -10 0\nup 0 1 0\nsphere 1 0 0 0\n",
        )
        .expect(&["RS050 error 2:1"]),
        case("sample-9", "sample 9\nsphere 1 0 0 0\n").expect(&["RS047 error 1:8"]),
        case(
            "spot-inner-larger",
            "light 1 spot 0 0 10 0 0 0 2 30 10\nsphere 1 0 0 0\n",
        )
        .expect(&["RS048 error 1:29"]),
        case(
            "atmosphere-0",
            "atmosphere 0 fog 1 1 1 1 1 1\nsphere 1 0 0 0\n",
        )
        .expect(&["RS055 error 1:12"]),
        case(
            "heightfield-missing",
            "heightfield nothere.hf\nsphere 1 0 0 0\n",
        )
        .expect(&["RS060 warning 1:13"]),
        // ---- size and depth
        // The reference's hit path holds 32 nodes. World + 30 lists + the
        // sphere fit; counted from the inside, list 19970 (column
        // 5 × 19969 + 1) is the one that overflows it.
        case("nested-lists-20000", nested)
            .expect(&["RS031 error 1:99846"])
            .check(only_one_line),
        case("long-line-of-spheres", sphere_line()),
        case("long-line-of-garbage", garbage_line())
            .many()
            .exit(1)
            .check(garbage_is_capped),
        // The warning on the next line shows the long line as context.
        case(
            "long-line-of-garbage-capped",
            [garbage_line(), b"sphere 1.5.3 0 0\n".to_vec()].concat(),
        )
            .args(&["--max-errors", "3"])
            .expect(&[
                "RS002 error 1:1",
                "RS002 error 1:2",
                "RS002 error 1:3",
                "RS003 warning 2:8",
                "RS019 error -",
            ])
            .check(human_stays_small)
            .human(),
        // One 3 MB word: its messages quote it shortened, and the human
        // report shows the start of its label.
        case("long-word", format!("{}\n", "a".repeat(GARBAGE_LEN)))
            .expect(&["RS011 error 1:1"])
            .check(long_word_stays_small),
        // A 3 MB expression: `1+1+…` is a left-deep tree, and dropping or
        // walking it recursed once per `+` until the stack overflowed.
        case("long-expression", format!("sphere (1{}) 0 0 0\n", "+1".repeat(1_500_000)))
            .expect(&["RS015 error 1:2010"]),
        // Parentheses, signs, powers and calls share one depth limit (200).
        case(
            "nested-parentheses",
            format!("sphere {}1{} 0 0 0\n", "(".repeat(200_000), ")".repeat(200_000)),
        )
        .expect(&["RS015 error 1:208"]),
        case(
            "nested-calls",
            format!("sphere ({}1{}) 0 0 0\n", "sin(".repeat(200_000), ")".repeat(200_001)),
        )
        .expect(&["RS015 error 1:808"]),
        case("nested-signs", format!("sphere ({}1) 0 0 0\n", "-".repeat(1_000_000)))
            .expect(&["RS015 error 1:208"]),
        case("huge-value", "sphere (1e308*10) 0 0 0\n")
            .expect(&["RS032 error 1:9"])
            .check(huge_value_message),
        // Several independent mistakes, one run: each is reported once, at
        // its line. Not reported: `texture wood` after the broken `fov`
        // (the lines after a broken item may continue it, so recovery skips
        // transforms and textures), and `box red` after the broken
        // `surface red` (a failed definition does not cascade into
        // "undefined surface"). `object nothing` + `samples 3` is
        // `object [surface] name`, as the reference's grammar reads it.
        case(
            "many-errors-one-run",
            "sphere 1 0 0\nsurface red diffuse 1 0\nlight 1 pointy 0 0 0\nbox red 0 0 0 1 1 1\n\
             sphere (1 + ) 0 0 0\nlist\n  cone 1 0 0 0 1 0 0\n  sphere 1 0 0 0\nend\neyep 0 0\nfov\n\
             texture wood\nobject nothing\nsamples 3\nsphere 1 0 0 0 translate 1 0\nsphere 1 0 0 0\n\
             torus 1 2 3\n",
        )
        .expect(&[
            "RS012 error 1:1",
            "RS012 error 2:13",
            "RS010 error 3:9",
            "RS010 error 5:13",
            "RS012 error 7:3",
            "RS012 error 10:1",
            "RS012 error 11:1",
            "RS020 error 13:8",
            "RS021 error 14:1",
            "RS010 error 14:9",
            "RS012 error 15:16",
            "RS012 error 17:1",
        ]),
        // ---- preprocessor
        case("include-missing", "sphere 1 0 0 0\n#include \"nope.ray\"\n")
            .expect(&["RS070 error 2:10"]),
        case("include-cycle", "#include \"b.ray\"\nsphere 1 0 0 0\n")
            .file("b.ray", "#include \"main.ray\"\n")
            .expect(&["RS071 error b.ray:1:10"])
            .check(cycle_notes),
        include_chain(case(
            "include-too-deep",
            "#include \"d1.ray\"\nsphere 1 0 0 0\n",
        ))
        .expect(&["RS072 error d199.ray:1:10"])
        .check(too_deep),
        case("macro-blowup", macro_blowup()).expect(&["RS073 error 32:1"]),
        // A macro is not expanded inside its own expansion (cpp), so these
        // stop at once: `R` stays a word, an undefined surface.
        case(
            "recursive-macro",
            "#define R R 1\n#define A B\n#define B A\nsphere R 0 0 0\nsphere 1 A 0 0\n",
        )
        .expect(&["RS020 error 4:8", "RS012 error 5:1"]),
        // A call the preprocessor rejects (reported) leaves its name in the
        // text: the parser passes over it without "unknown keyword", and
        // the item it stands in is dropped without "missing numbers".
        case(
            "macro-wrong-arity",
            "#define B(x, y) sphere x y 0 0\nB(1)\nsphere 1 B(1, 2, 3) 0\nsphere 1 0 0 0\n",
        )
        .expect(&["RS077 error 2:1", "RS077 error 3:10"]),
        case(
            "macro-wrong-arity-nested",
            "#define B(x, y) sphere x y 0 0\n#define S B(1)\nS\nsphere 1 0 0 0\n",
        )
        .expect(&["RS077 error 3:1"]),
        case(
            "macro-unterminated-arguments",
            "#define F(a) a\nlist\n  sphere 1 0 0 0\n  F(\n",
        )
        .expect(&["RS077 error 4:3"]),
        case("macro-blowup-in-item", macro_blowup().replace("M29\n", "sphere 2 0 0 M29\n"))
            .expect(&["RS073 error 32:14"]),
        // An unterminated comment swallows the rest of its file: in an
        // include the scene goes on after it, without the sphere it cut
        // short being reported too.
        case(
            "unterminated-comment-in-include",
            "#include \"inc.ray\"\nsphere 2 0 0 0\n",
        )
        .file("inc.ray", "sphere 1 0 0 /* oops\n")
        .expect(&["RS001 error inc.ray:1:14"]),
        case(
            "unterminated-comment-in-item-u",
            "sphere 1 0 0 0\nsphere 1 0 0 /* oops\n",
        )
        .args(&["-u"])
        .expect(&["RS001 error 2:14"]),
        case("unterminated-conditional", "#if 1\nsphere 1 0 0 0\n").expect(&["RS074 error 1:2"]),
        case("unmatched-endif", "sphere 1 0 0 0\n#endif\n").expect(&["RS075 error 2:2"]),
        case("error-directive", "#error stop here\nsphere 1 0 0 0\n").expect(&["RS079 error 1:2"]),
        case(
            "error-in-include",
            "/* header */\n#include \"bad.inc\"\nsphere 1 0 0 0\n",
        )
        .file("bad.inc", "sphere 1 0 0\n")
        .expect(&["RS012 error bad.inc:1:1"])
        .check(included_from)
        .human(),
        case("error-two-includes-deep", "#include \"inc/mid.ray\"\n")
            .file(
                "inc/mid.ray",
                "/* mid */\nsphere 1 0 0 0\n#include \"leaf.ray\"\n",
            )
            .file("inc/leaf.ray", "\n\nbox 0 0 0 1 1\n")
            .expect(&["RS012 error inc/leaf.ray:3:1"])
            .check(included_from_twice),
        case("error-in-macro", "#define S(r) sphere r 0 0\nS(1)\n")
            .expect(&["RS012 error 2:1"])
            .check(in_macro_expansion)
            .human(),
        // A token from a macro argument is spelled in the call; the note
        // still points at the `#define` (the macro's name there).
        case(
            "error-in-macro-argument",
            "#define F(x) sphere x 1 0 0 0\nF(foo)\n",
        )
        .expect(&["RS020 error 2:1"])
        .check(argument_note),
        // `#x` makes a string: two bad characters, both at the call.
        case(
            "stringified-argument",
            "#define S(x) #x\nsphere S(1) 0 0 0\n",
        )
        .expect(&["RS002 error 2:8", "RS002 error 2:8"])
        .check(stringify_note),
        case(
            "error-in-nested-macro",
            "#define BALL sphere nowhere 1 0 0 0\n#define SCENE BALL\nSCENE\n",
        )
        .expect(&["RS020 error 3:1"])
        .check(nested_macro_expansion),
        case("error-in-command-line-macro", "sphere SURF 1 0 0 0\n")
            .args(&["--define", "SURF=shiny"])
            .expect(&["RS020 error 1:8"])
            .check(macro_from_command_line),
        case(
            "line-marker",
            "sphere 1 0 0 0\n#line 100 \"other.ray\"\nsphere 1 0 0\n",
        )
        .expect(&["RS012 error other.ray:100:1"])
        .logical()
        .human(),
        case(
            "line-marker-number-only",
            "sphere 1 0 0 0\n#line 7\n\nsphere 1 0 0\n",
        )
        .expect(&["RS012 error 8:1"])
        .logical(),
        case("line-marker-u", "# 50 \"gen.ray\" 1\nsphere 1 0 0\n")
            .args(&["-u"])
            .expect(&["RS012 error gen.ray:50:1"])
            .logical(),
        // `-P -D…` changes what the scene means: without it `Z` is not a
        // number, with it the sphere is complete (the value starts with `-`).
        case("cpp-arg-missing", "sphere 1 0 0 Z\n").expect(&["RS012 error 1:1"]),
        case("cpp-arg-given", "sphere 1 0 0 Z\n").args(&["-P", "-DZ=-1"]),
        case("cpp-arg-undefined-again", "sphere 1 0 0 Z\n")
            .args(&["-P", "-DZ=-1 -UZ"])
            .expect(&["RS012 error 1:1"]),
    ]
}

#[test]
fn malformed_inputs() {
    let cases = cases();
    assert!(cases.len() >= 40, "{} cases", cases.len());
    let mut names: Vec<&str> = cases.iter().map(|c| c.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    let mut failures = Vec::new();
    let mut times = Vec::new();
    for case in &cases {
        let (errors, elapsed) = run_case(case);
        times.push((elapsed, case.name));
        if !errors.is_empty() {
            failures.push(format!("{}:\n  {}", case.name, errors.join("\n  ")));
        }
    }
    // Shown with `--nocapture`: where the time goes.
    times.sort_unstable_by(|a, b| b.cmp(a));
    eprintln!(
        "malformed: {} cases, slowest {:?}",
        cases.len(),
        &times[..5]
    );
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// The checker of the JSON shape must be able to fail.
#[test]
fn json_shape_check_rejects_wrong_output() {
    let good = "[\n{\n  \"code\": \"RS030\",\n  \"name\": \"nothing-to-render\",\n  \"severity\": \"warning\",\n  \"message\": \"m\",\n  \"file\": \"main.ray\",\n  \"line\": 1,\n  \"column\": 1,\n  \"end_line\": 1,\n  \"end_column\": 1,\n  \"help\": null,\n  \"labels\": [{\"file\": \"main.ray\", \"line\": 1, \"column\": 1, \"end_line\": 1, \"end_column\": 1, \"message\": null, \"primary\": true}],\n  \"notes\": [],\n  \"fix\": null\n}\n]\n";
    let parse = |s: &str| -> Vec<Value> { serde_json::from_str(s).unwrap() };
    let texts = vec![(MAIN.to_string(), String::new())];
    assert_eq!(
        check_json(good, &parse(good), Some(&texts)),
        Vec::<String>::new()
    );
    for (from, to) in [
        (
            "\"line\": 1,\n  \"column\": 1,",
            "\"column\": 1,\n  \"line\": 1,",
        ),
        ("\"column\": 1,\n", "\"column\": 0,\n"),
        ("RS030", "RS999"),
        ("\"severity\": \"warning\"", "\"severity\": \"bad\""),
        ("\"line\": 1,\n", "\"line\": 2,\n"),
        ("\"primary\": true", "\"primary\": false"),
        ("  \"fix\": null\n", "  \"fix\": null,\n  \"extra\": 1\n"),
    ] {
        let bad = good.replacen(from, to, 1);
        assert_ne!(bad, good);
        assert!(
            !check_json(&bad, &parse(&bad), Some(&texts)).is_empty(),
            "not caught: {from} → {to}"
        );
    }
}
