//! One problem, one diagnostic: a corpus of typical mistakes under
//! `tests/in/recovery/`. Each file states in its header comment the exact
//! diagnostics it must produce, in order, one `expect: CODE severity
//! line:column` line each: the first is the real mistake, and nothing
//! follows from it. For every file:
//! - `check --format json` gives exactly those;
//! - the human report is the snapshot `tests/out/recovery/NAME.txt`;
//! - `lint`, `convert`, `render` and `verify`, which read scenes through
//!   the same front end, show the same diagnostics (no cascade of their
//!   own, such as an "unused surface" for the surface of a rejected item)
//!   and fail.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{assert_snapshot, fresh_dir, root, run_in};

fn corpus() -> Vec<PathBuf> {
    let dir = root().join("tests/in/recovery");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/in/recovery")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ray"))
        .collect();
    files.sort();
    files
}

/// The `expect:` lines of a file's header.
fn expected(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("corpus file");
    text.lines()
        .filter_map(|l| l.split_once("expect:"))
        .map(|(_, e)| e.trim().trim_end_matches("*/").trim().to_string())
        .collect()
}

/// `CODE severity line:column` of each diagnostic of a JSON report.
fn described(json: &str) -> Result<Vec<String>, String> {
    let list: Vec<Value> =
        serde_json::from_str(json).map_err(|e| format!("not a JSON array ({e}): {json}"))?;
    Ok(list
        .iter()
        .map(|d| {
            format!(
                "{} {} {}:{}",
                d["code"].as_str().unwrap_or("?"),
                d["severity"].as_str().unwrap_or("?"),
                d["line"],
                d["column"]
            )
        })
        .collect())
}

/// The diagnostic headers of a human report: `RS013(unclosed-aggregate)`
/// and the `╭─[file:line:column]` of its snippet, in order.
fn headers(stderr: &str) -> Vec<String> {
    stderr
        .lines()
        .filter(|l| {
            let t = l.trim_start();
            (t.starts_with("RS") && t.contains('(')) || t.starts_with("╭─[")
        })
        .map(|l| l.trim().to_string())
        .collect()
}

/// What is wrong with one corpus file.
fn check_case(path: &Path, out: &Path) -> Vec<String> {
    let dir = path.parent().expect("folder");
    let file = path.file_name().and_then(|f| f.to_str()).expect("name");
    let name = file.trim_end_matches(".ray");
    let mut errors = Vec::new();
    let expect = expected(path);
    if expect.is_empty() {
        errors.push("no `expect:` line in the header".to_string());
    }
    let mut compare = |what: &str, stdout: &str| match described(stdout) {
        Ok(actual) if actual != expect => errors.push(format!(
            "{what}: expected {expect:?}\n    actual {actual:?}"
        )),
        Ok(_) => {}
        Err(e) => errors.push(format!("{what}: {e}")),
    };
    let json = run_in(dir, &["check", "--format", "json", file]);
    compare("check", &json.stdout);
    let lint = run_in(dir, &["lint", "--format", "json", file]);
    compare("lint", &lint.stdout);
    let human = run_in(dir, &["check", "--color", "never", file]);
    if json.status != 1 || human.status != 1 {
        errors.push(format!(
            "check exits with {} and {}, not 1",
            json.status, human.status
        ));
    }
    let snapshot = format!("tests/out/recovery/{name}.txt");
    if std::panic::catch_unwind(|| assert_snapshot(&snapshot, &human.stderr)).is_err() {
        errors.push(format!("the report differs from {snapshot}"));
    }
    if lint.status != 1 {
        errors.push(format!("lint exits with {}", lint.status));
    }
    let reference = headers(&human.stderr);
    let obj = out.join(format!("{name}.obj"));
    let png = out.join(format!("{name}.png"));
    let others = [
        (
            "convert",
            vec![
                "convert",
                "--color",
                "never",
                file,
                obj.to_str().expect("path"),
            ],
        ),
        (
            "render",
            vec![
                "render",
                "--color",
                "never",
                file,
                "-O",
                png.to_str().expect("path"),
            ],
        ),
        ("verify", vec!["verify", "--color", "never", file]),
    ];
    for (what, args) in others {
        let run = run_in(dir, &args);
        if run.status == 0 {
            errors.push(format!("{what} succeeds"));
        }
        let shown = headers(&run.stderr);
        if shown != reference {
            errors.push(format!(
                "{what} shows {shown:?}\n    check shows {reference:?}"
            ));
        }
    }
    if obj.exists() || png.exists() {
        errors.push("an output was written for a scene with errors".to_string());
    }
    errors
}

#[test]
fn typical_mistakes_give_one_diagnostic_each() {
    let files = corpus();
    assert!(files.len() >= 20, "{} corpus files", files.len());
    let out = fresh_dir("recovery");
    let failures: Vec<String> = files
        .iter()
        .filter_map(|path| {
            let errors = check_case(path, &out);
            (!errors.is_empty()).then(|| {
                format!(
                    "{}:\n  {}",
                    path.file_name().and_then(|f| f.to_str()).unwrap_or("?"),
                    errors.join("\n  ")
                )
            })
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} files:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}

/// The header parser and the comparison must be able to fail.
#[test]
fn expectations_are_read_from_the_header() {
    let path = root().join("tests/in/recovery/two-missing-ends.ray");
    assert_eq!(expected(&path), ["RS013 error 6:3", "RS013 error 9:3"]);
    let json = r#"[{"code": "RS013", "severity": "error", "line": 6, "column": 3}]"#;
    assert_eq!(described(json), Ok(vec!["RS013 error 6:3".to_string()]));
    assert!(described("not json").is_err());
    assert_eq!(
        headers("RS013(unclosed-aggregate)\n\n  × x\n   ╭─[a.ray:6:3]\n"),
        ["RS013(unclosed-aggregate)", "╭─[a.ray:6:3]"]
    );
}
