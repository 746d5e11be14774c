//! Language-server benchmark: how long `rayshade lsp` takes to publish
//! the first diagnostics of the generated 1,000,000-sphere scene
//! (`tests/benches/frontend.rs` makes it), against `rayshade check` of
//! the same file, and how long after a one-line edit the next ones come.
//!
//! Run with `cargo bench --bench lsp`. Target (issue 17): the first
//! diagnostics within 2x `check`'s time (the server is sent the whole
//! text over its standard input, as an editor sends it). `-- --write-docs`
//! writes the table into docs/benchmarks.md (section `lsp`, through
//! `common/report.rs`).

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

#[path = "common/mod.rs"]
mod common;

use common::report::{Report, Row};
use common::scene::generate;

const BIN: &str = env!("CARGO_BIN_EXE_rayshade");

fn send(w: &mut impl Write, message: &impl serde::Serialize) {
    let body = serde_json::to_vec(message).expect("serialize");
    send_body(w, &body);
}

fn send_body(w: &mut impl Write, body: &[u8]) {
    write!(w, "Content-Length: {}\r\n\r\n", body.len()).expect("write");
    w.write_all(body).expect("write");
    w.flush().expect("flush");
}

fn read(r: &mut impl BufRead) -> serde_json::Value {
    let mut length = 0;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).expect("read") == 0 {
            panic!("rayshade lsp closed its output");
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(v) = line.strip_prefix("Content-Length:") {
            length = v.trim().parse().expect("length");
        }
    }
    let mut body = vec![0; length];
    r.read_exact(&mut body).expect("read body");
    serde_json::from_slice(&body).expect("json")
}

/// The didOpen notification, as a client encodes it: the text borrowed,
/// not copied into a `Value` first.
#[derive(serde::Serialize)]
struct DidOpen<'a> {
    jsonrpc: &'a str,
    method: &'a str,
    params: OpenParams<'a>,
}

#[derive(serde::Serialize)]
#[serde(rename_all = "camelCase")]
struct OpenParams<'a> {
    text_document: OpenItem<'a>,
}

#[derive(serde::Serialize)]
#[serde(rename_all = "camelCase")]
struct OpenItem<'a> {
    uri: &'a str,
    language_id: &'a str,
    version: i64,
    text: &'a str,
}

/// What [`lsp_times`] measures, in seconds.
struct LspTimes {
    /// The client's JSON encoding of the didOpen notification.
    encode: f64,
    /// From the start of the encoding to the first diagnostics of the
    /// file (the front end's).
    first: f64,
    /// The same to the complete ones (with lint's).
    complete: f64,
    /// From a one-line edit to the complete diagnostics of the new version.
    edit: f64,
}

fn lsp_times(file: &Path) -> LspTimes {
    let text = std::fs::read_to_string(file).expect("read scene");
    let uri = format!("file://{}", file.display());
    let mut child = Command::new(BIN)
        .arg("lsp")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start rayshade lsp");
    let mut stdin = child.stdin.take().expect("stdin");
    let mut stdout = BufReader::new(child.stdout.take().expect("stdout"));
    use serde_json::json;
    send(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}}),
    );
    read(&mut stdout);
    send(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}),
    );
    let wait_for = |stdout: &mut BufReader<_>, version: i64| loop {
        let m = read(stdout);
        if m["method"] == "textDocument/publishDiagnostics"
            && m["params"]["uri"] == uri.as_str()
            && m["params"]["version"] == version
        {
            return;
        }
    };
    let start = Instant::now();
    let open = DidOpen {
        jsonrpc: "2.0",
        method: "textDocument/didOpen",
        params: OpenParams {
            text_document: OpenItem {
                uri: &uri,
                language_id: "rayshade",
                version: 1,
                text: &text,
            },
        },
    };
    let body = serde_json::to_vec(&open).expect("serialize");
    let encode = start.elapsed().as_secs_f64();
    send_body(&mut stdin, &body);
    drop(body);
    wait_for(&mut stdout, 1);
    let first = start.elapsed().as_secs_f64();
    // Then the complete set, with lint's findings.
    wait_for(&mut stdout, 1);
    let complete = start.elapsed().as_secs_f64();
    let start = Instant::now();
    send(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {
            "textDocument": {"uri": uri, "version": 2},
            "contentChanges": [{"range": {"start": {"line": 6, "character": 0}, "end": {"line": 6, "character": 0}}, "text": "sphere s 1 0 0 0\n"}]}}),
    );
    wait_for(&mut stdout, 2);
    wait_for(&mut stdout, 2);
    // The debounce is part of what the user waits for.
    let edit = start.elapsed().as_secs_f64();
    send(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "id": 2, "method": "shutdown", "params": null}),
    );
    send(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "method": "exit", "params": null}),
    );
    drop(stdin);
    let _ = child.wait();
    LspTimes {
        encode,
        first,
        complete,
        edit,
    }
}

fn check_time(file: &Path) -> f64 {
    let start = Instant::now();
    let status = Command::new(BIN)
        .args(["check", "-q"])
        .arg(file)
        .stderr(Stdio::null())
        .status()
        .expect("run check");
    assert!(status.success(), "check failed on the bench scene");
    start.elapsed().as_secs_f64()
}

fn main() {
    let mut report = Report::start("lsp", "`rayshade check`", "lsp / check");
    report
        .mode("the generated 1,000,000-sphere scene (41 MB), sent whole in `didOpen`, then a one-line `didChange`")
        .statistic("best of 5 alternate rounds of each (`check` a whole process; the server's times from the start of the client's encoding of the message to the diagnostics read)");
    let target = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-data");
    let spheres = target.join("spheres_1000000_v2.ray");
    generate(&spheres, 1_000_000).expect("generate bench scene");
    let spheres = std::fs::canonicalize(&spheres).expect("canonical path");
    // Rounds of each, one after the other, the best of each: the machine's
    // noise falls on both alike.
    let mut check = f64::INFINITY;
    let mut best = LspTimes {
        encode: f64::INFINITY,
        first: f64::INFINITY,
        complete: f64::INFINITY,
        edit: f64::INFINITY,
    };
    for _ in 0..5 {
        check = check.min(check_time(&spheres));
        let t = lsp_times(&spheres);
        best.encode = best.encode.min(t.encode);
        best.first = best.first.min(t.first);
        best.complete = best.complete.min(t.complete);
        best.edit = best.edit.min(t.edit);
    }
    let LspTimes {
        encode,
        first,
        complete,
        edit,
    } = best;
    println!("lsp benchmark: {}", spheres.display());
    println!("  check:                      {check:.3} s");
    println!(
        "  lsp, open to diagnostics:   {first:.3} s ({:.2}x check; target 2x)",
        first / check
    );
    println!(
        "    of which the client's JSON encoding {encode:.3} s; the server's part {:.3} s ({:.2}x check)",
        first - encode,
        (first - encode) / check
    );
    println!(
        "  lsp, open to complete ones: {complete:.3} s ({:.2}x check)",
        complete / check
    );
    println!(
        "  lsp, edit to diagnostics:   {edit:.3} s (with the {} ms debounce)",
        rayshade::lsp::server::DEBOUNCE.as_millis()
    );
    let debounce = rayshade::lsp::server::DEBOUNCE.as_millis();
    report
        .row(
            Row::new("open to the first diagnostics, s", format!("{first:.3}"))
                .baseline(format!("{check:.3}"))
                .ratio(first / check)
                .target("≤ 2× `check` (issue 17)", first <= 2.0 * check),
        )
        .row(Row::new(
            "of which the client's JSON encoding of the didOpen, s",
            format!("{encode:.3}"),
        ))
        .row(
            Row::new(
                "open to the complete ones (lint's too), s",
                format!("{complete:.3}"),
            )
            .baseline(format!("{check:.3}"))
            .ratio(complete / check),
        )
        .row(Row::new(
            format!(
                "a one-line edit to its complete diagnostics (with the {debounce} ms debounce), s"
            ),
            format!("{edit:.3}"),
        ));
    report.finish();
}
