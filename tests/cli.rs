//! The `rayshade` binary: exit codes, options, output formats.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::{assert_snapshot, corpus, on_a_terminal, root};

/// Runs `rayshade ARGS` in the crate root (so paths in messages are the
/// relative ones given), with colour-related variables cleared.
fn rayshade(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(args)
        .current_dir(root())
        .env_remove("NO_COLOR")
        .env_remove("CLICOLOR_FORCE")
        .output()
        .expect("run rayshade")
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exit status")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const CLEAN: &str = "tests/in/check/clean.ray";
const ERRORS: &str = "tests/in/check/errors.ray";
const CPP: &str = "tests/in/check/cpp.ray";

#[test]
fn usage_errors_exit_2() {
    for args in [
        &[][..],
        &["check"],
        &["check", "--bogus", CLEAN],
        &["check", "--format", "xml", CLEAN],
        &["check", "--max-errors", "0", CLEAN],
        &["check", "--max-errors", "many", CLEAN],
        &["check", "--dump", "--format", "json", CLEAN],
        &["check", "--color", "sometimes", CLEAN],
        &["frobnicate", CLEAN],
    ] {
        let o = rayshade(args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).is_empty(), "{args:?} says why");
    }
}

#[test]
fn help_and_version_exit_0() {
    let o = rayshade(&["check", "--help"]);
    assert_eq!(code(&o), 0);
    let help = stdout(&o);
    for option in [
        "--define",
        "--undefine",
        "--include-dir",
        "--cpp-args",
        "--no-cpp",
    ] {
        assert!(help.contains(option), "{option} in help:\n{help}");
    }
    assert!(!help.contains("-D,"), "-D is rayshade's ray depth:\n{help}");
    assert_eq!(code(&rayshade(&["--version"])), 0);
}

#[test]
fn missing_file_is_rs090_exit_2() {
    let o = rayshade(&["check", "tests/in/check/no-such-file.ray"]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(err.contains("RS090"), "{err}");
    assert!(err.contains("tests/in/check/no-such-file.ray"), "{err}");
    assert!(err.contains("help:"), "{err}");
    // Still checks the other files.
    let o = rayshade(&["check", "nope.ray", CLEAN]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("checked 2 files: 1 error, 0 warnings"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn missing_file_in_json() {
    let o = rayshade(&["check", "--format", "json", "nope.ray"]);
    assert_eq!(code(&o), 2);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON on stdout");
    let d = &v[0];
    assert_eq!(d["code"], "RS090");
    assert_eq!(d["name"], "io-error");
    assert_eq!(d["severity"], "error");
    assert_eq!(d["file"], "nope.ray");
    assert!(d["line"].is_null() && d["column"].is_null());
    assert!(
        stderr(&o).is_empty(),
        "no summary in JSON mode: {}",
        stderr(&o)
    );
}

#[test]
fn clean_file_exits_0() {
    let o = rayshade(&["check", "--color", "never", CLEAN]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(stderr(&o), "checked 1 file: 0 errors, 0 warnings\n");
    assert!(stdout(&o).is_empty());
    let o = rayshade(&["check", "-q", CLEAN]);
    assert_eq!(code(&o), 0);
    assert!(stderr(&o).is_empty(), "quiet: {}", stderr(&o));
}

#[test]
fn file_with_errors_exits_1() {
    let o = rayshade(&["check", "--color", "never", ERRORS]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("[tests/in/check/errors.ray:"), "{err}");
    assert!(
        err.lines()
            .last()
            .is_some_and(|l| l.starts_with("checked 1 file: ")),
        "{err}"
    );
}

#[test]
fn human_snapshot() {
    let o = rayshade(&["check", "--color", "never", ERRORS]);
    assert_snapshot("tests/out/check/errors.txt", &stderr(&o));
}

#[test]
fn human_snapshot_of_include_and_macro() {
    let o = rayshade(&[
        "check",
        "--color",
        "never",
        "tests/in/check/include/main.ray",
    ]);
    assert_eq!(code(&o), 1);
    let err = stderr(&o);
    assert!(
        err.contains("[tests/in/check/include/defs.ray:2:8]"),
        "{err}"
    );
    assert!(
        err.contains("included from tests/in/check/include/main.ray"),
        "{err}"
    );
    assert_snapshot("tests/out/check/include.txt", &err);
}

#[test]
fn json_format_has_the_fields() {
    let o = rayshade(&["check", "--format", "json", ERRORS, CLEAN]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON on stdout");
    let list = v.as_array().expect("an array");
    assert!(!list.is_empty());
    for d in list {
        for field in crate::common::JSON_DIAGNOSTIC_FIELDS {
            assert!(d.get(field).is_some(), "{field} missing in {d}");
        }
        assert!(
            d["code"].as_str().is_some_and(|c| c.starts_with("RS")),
            "{d}"
        );
        assert_eq!(d["file"], ERRORS, "{d}");
        assert!(
            d["line"].as_u64().is_some_and(|l| (1..=5).contains(&l)),
            "{d}"
        );
        assert!(d["column"].as_u64().is_some_and(|c| c >= 1), "{d}");
    }
    assert!(list.iter().any(|d| d["severity"] == "error"));
}

#[test]
fn json_with_no_diagnostics_is_an_empty_array() {
    let o = rayshade(&["check", "--format", "json", CLEAN]);
    assert_eq!(code(&o), 0);
    assert_eq!(stdout(&o), "[]\n");
}

#[test]
fn cpp_args_accept_values_starting_with_a_dash() {
    for args in [
        &["check", CPP, "-P", "-DRADIUS=2"][..],
        &["check", "-P", "-DRADIUS=2", CPP],
        &["check", "-P-DRADIUS=2", CPP],
        &["check", "--cpp-args", "-DRADIUS=2 -UOTHER -Iinc", CPP],
        &[
            "check",
            CPP,
            "--define",
            "RADIUS=2",
            "--undefine",
            "RADIUS",
            "-I",
            "tests",
        ],
    ] {
        let o = rayshade(args);
        assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("RS082"), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn unknown_cpp_args_warn() {
    let o = rayshade(&["check", "--color", "never", CLEAN, "-P", "-C -traditional"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.matches("RS082").count(), 2, "{err}");
    assert!(err.contains("`-traditional`"), "{err}");
    assert!(
        err.ends_with("checked 1 file: 0 errors, 2 warnings\n"),
        "{err}"
    );
}

#[test]
fn bad_macro_names_are_usage_errors() {
    for args in [
        &["check", CLEAN, "--define", "1X=2"][..],
        &["check", CLEAN, "--define", "=2"],
        &["check", CLEAN, "--undefine", "A-B"],
    ] {
        let o = rayshade(args);
        assert_eq!(code(&o), 2, "{args:?}");
        assert!(stderr(&o).contains("RS082"), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn no_cpp_is_accepted() {
    let o = rayshade(&["check", "-u", CLEAN]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = rayshade(&["check", "--no-cpp", CLEAN]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

#[test]
fn color_never_is_deterministic_and_plain() {
    let args = ["check", "--color", "never", ERRORS, "nope.ray", CLEAN];
    let a = rayshade(&args);
    let b = rayshade(&args);
    assert_eq!(stderr(&a), stderr(&b));
    assert!(!stderr(&a).contains('\u{1b}'), "{}", stderr(&a));
    // Not a terminal: `auto` means no colour, and lines fit 80 columns.
    let auto = rayshade(&["check", ERRORS]);
    assert!(!stderr(&auto).contains('\u{1b}'));
    for line in stderr(&auto).lines() {
        assert!(line.chars().count() <= 80, "{line:?}");
    }
    let always = rayshade(&["check", "--color", "always", "nope.ray"]);
    assert!(stderr(&always).contains('\u{1b}'), "{}", stderr(&always));
}

#[test]
fn folders_are_searched_recursively_in_order() {
    let o = rayshade(&["check", "--format", "json", "tests/in/check/nested"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = rayshade(&["check", "--dump", "tests/in/check/nested"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON array of dumps");
    let files: Vec<&str> = v
        .as_array()
        .expect("array")
        .iter()
        .filter_map(|d| d["file"].as_str())
        .collect();
    assert_eq!(
        files,
        [
            "tests/in/check/nested/a.ray",
            "tests/in/check/nested/deeper/b.ray"
        ]
    );
    assert!(stderr(&o).contains("checked 2 files"), "{}", stderr(&o));
}

#[test]
fn empty_folder_warns() {
    let dir = root().join("tests/tmp/empty-folder");
    std::fs::create_dir_all(&dir).expect("temp folder");
    let o = rayshade(&["check", "tests/tmp/empty-folder"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("no `.ray` files"), "{}", stderr(&o));
}

#[test]
fn dump_of_one_file_is_an_object() {
    let o = rayshade(&["check", "--dump", CLEAN]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON dump");
    assert_eq!(v["format"], "rayshade-scene");
    assert!(v["version"].as_u64().is_some());
    assert_eq!(v["file"], CLEAN);
    assert!(v["counts"].is_object() && v["scene"].is_object());
    let o = rayshade(&["check", "--dump", CLEAN, CPP]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON array");
    assert_eq!(v.as_array().map(Vec::len), Some(2));
}

#[test]
fn corpus_example_checks() {
    let scene = corpus().join("rayshade4-examples/csg.ray");
    assert!(
        Path::new(&scene).exists(),
        "../shared/corpus is beside the repo"
    );
    let o = rayshade(&["check", "-q", &scene.to_string_lossy()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

#[test]
fn unwritable_stdout_is_rs090_exit_2() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full (Linux)");
    let o = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(["check", "--format", "json", CLEAN])
        .current_dir(root())
        .stdout(full)
        .output()
        .expect("run rayshade");
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("RS090"), "{}", stderr(&o));
}

const MANY: &str = "tests/in/check/many-errors.ray";

#[test]
fn floods_are_collapsed() {
    let o = rayshade(&["check", "--color", "never", MANY]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.matches("RS021(undefined-object)").count(), 20, "{err}");
    assert!(
        err.contains("… and 5 more RS021 (undefined-object) in tests/in/check/many-errors.ray"),
        "{err}"
    );
    assert!(
        err.ends_with("checked 1 file: 25 errors, 0 warnings\n"),
        "{err}"
    );
}

#[test]
fn max_errors_caps_each_file() {
    let o = rayshade(&["check", "--color", "never", "--max-errors", "3", MANY, MANY]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.matches("RS021(undefined-object)").count(), 6, "{err}");
    assert_eq!(err.matches("22 more errors not shown").count(), 2, "{err}");
    assert!(
        err.ends_with("checked 2 files: 50 errors, 0 warnings\n"),
        "{err}"
    );
    let o = rayshade(&["check", "--format", "json", "--max-errors", "3", MANY]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    let list = v.as_array().expect("array");
    assert_eq!(list.len(), 4);
    assert_eq!(list[3]["code"], "RS019");
    assert_eq!(list[3]["file"], MANY);
}

/// The radius of the sphere in `cpp.ray` (`sphere red RADIUS 0 0 0`, RADIUS
/// 1 unless defined) as `check --dump` shows it.
fn cpp_radius(args: &[&str]) -> f64 {
    let mut all = vec!["check", "--dump", CPP];
    all.extend_from_slice(args);
    let o = rayshade(&all);
    assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("dump");
    v["scene"]["nodes"][0]["kind"]["radius"]
        .as_f64()
        .expect("a sphere")
}

#[test]
fn macros_reach_the_scene_in_command_line_order() {
    assert_eq!(cpp_radius(&[]), 1.0);
    assert_eq!(cpp_radius(&["-P", "-DRADIUS=2"]), 2.0);
    assert_eq!(cpp_radius(&["-P-DRADIUS=3"]), 3.0);
    assert_eq!(cpp_radius(&["--define", "RADIUS=4"]), 4.0);
    assert_eq!(cpp_radius(&["--define", "RADIUS=4", "-P", "-URADIUS"]), 1.0);
    assert_eq!(cpp_radius(&["-P", "-URADIUS", "--define", "RADIUS=5"]), 5.0);
    assert_eq!(
        cpp_radius(&[
            "--define",
            "RADIUS=6",
            "--undefine",
            "RADIUS",
            "-P",
            "-DRADIUS=7"
        ]),
        7.0
    );
}

#[test]
fn no_cpp_rejects_directives() {
    let o = rayshade(&["check", "--color", "never", "-u", CPP]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("RS009"), "{}", stderr(&o));
}

#[test]
fn colour_only_on_a_terminal() {
    let bin = env!("CARGO_BIN_EXE_rayshade");
    let auto = on_a_terminal(&format!("'{bin}' check {ERRORS}"), false);
    assert!(auto.contains("RS0"), "{auto}");
    assert!(auto.contains("\u{1b}["), "a terminal gets colour:\n{auto}");
    let no_color = on_a_terminal(&format!("'{bin}' check {ERRORS}"), true);
    assert!(
        no_color.contains("RS0") && !no_color.contains('\u{1b}'),
        "{no_color}"
    );
    let never = on_a_terminal(&format!("'{bin}' check --color never {ERRORS}"), false);
    assert!(
        never.contains("RS0") && !never.contains('\u{1b}'),
        "{never}"
    );
    // JSON is never coloured, even on a terminal.
    let json = on_a_terminal(&format!("'{bin}' check --format json {ERRORS}"), false);
    assert!(
        json.contains("\"code\"") && !json.contains('\u{1b}'),
        "{json}"
    );
    // And a pipe gets none (the test harness's own stderr is one).
    let piped = rayshade(&["check", ERRORS]);
    assert!(!stderr(&piped).contains('\u{1b}'));
}

#[test]
fn a_closed_stdout_is_not_an_error() {
    // `rayshade check --format json … | head`: more JSON than a pipe holds,
    // and nobody reading it. The run stops quietly with the scene's status.
    let dir = root().join("tests/tmp/closed-stdout");
    std::fs::create_dir_all(&dir).expect("temp folder");
    std::fs::write(dir.join("bad.ray"), ";".repeat(5000)).expect("write");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args([
            "check",
            "--format",
            "json",
            "--max-errors",
            "5000",
            "bad.ray",
        ])
        .current_dir(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run rayshade");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait");
    let err = stderr(&o);
    assert!(!err.contains("RS090"), "{err}");
    assert_eq!(code(&o), 1, "errors in the scene, nothing else: {err}");
}

#[test]
fn exit_status_is_the_worst_of_all_files() {
    // 0: clean and warnings only; 1: an error in any scene; 2: a file that
    // cannot be read wins over scene errors.
    // An include file: only the RS030 warning.
    let warn = "../shared/corpus/rayshade4-examples/glass.def.ray";
    assert_eq!(code(&rayshade(&["check", "-q", CLEAN, warn])), 0);
    assert_eq!(code(&rayshade(&["check", "-q", CLEAN, ERRORS, CLEAN])), 1);
    assert_eq!(code(&rayshade(&["check", "-q", ERRORS, "nope.ray"])), 2);
    assert_eq!(code(&rayshade(&["check", "-q", "nope.ray", ERRORS])), 2);
    // `--dump` keeps the status and still prints the model of a scene with
    // errors.
    let o = rayshade(&["check", "--dump", ERRORS]);
    assert_eq!(code(&o), 1);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("dump");
    assert_eq!(v["format"], "rayshade-scene");
}

/// A missing `#include` is one error, in `check` and in `lint`: the
/// surface, object and variable the file would have defined are not also
/// reported as undefined (RS020-RS022); a note on the error counts them.
/// With the file there (and defining nothing) they are reported.
#[test]
fn a_missing_include_is_one_error_not_a_cascade() {
    let dir = crate::common::fresh_dir("missing-include");
    let scene = "#include \"defs.ray\"\neyep 0 -10 0\nlight 1 point 0 -10 10\n\
                 sphere red 1 0 0 0\nobject lamp\nsphere 1 (offset) 0 0\n";
    std::fs::write(dir.join("main.ray"), scene).expect("write scene");
    let main = "tests/tmp/missing-include/main.ray";
    let front_end = |command: &str| {
        let o = rayshade(&[command, "--format", "json", main]);
        let found: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        let found = found.as_array().expect("an array").clone();
        let codes: Vec<String> = found
            .iter()
            .filter_map(|d| d["code"].as_str())
            .filter(|c| c.starts_with("RS0"))
            .map(str::to_string)
            .collect();
        (code(&o), codes, found)
    };
    for command in ["check", "lint"] {
        let (status, codes, found) = front_end(command);
        assert_eq!(status, 1, "{command}");
        assert_eq!(codes, ["RS070"], "{command}: {found:?}");
        let notes = found[0]["notes"].to_string();
        assert!(
            notes.contains("3 undefined names not reported"),
            "{command}: {notes}"
        );
    }
    std::fs::write(dir.join("defs.ray"), "/* nothing yet */\n").expect("write include");
    for command in ["check", "lint"] {
        let (_, codes, found) = front_end(command);
        assert_eq!(codes, ["RS020", "RS021", "RS022"], "{command}: {found:?}");
    }
}
