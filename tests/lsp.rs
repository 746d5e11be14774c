//! `rayshade lsp` at the protocol level: the tests start the server and
//! speak JSON-RPC to it over its standard input and output, as an editor
//! does (initialize, didOpen, diagnostics, every request, shutdown).
//! The diagnostics are compared with what `rayshade lint --format json`
//! reports for the same files.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

use serde_json::{json, Value};

use super::common::fresh_dir;

/// How long to wait for one message before the test fails (a guard
/// against a hung server, not a speed target).
const PATIENCE: Duration = Duration::from_secs(120);

/// The fixture: errors, lint findings with safe and unsafe fixes, an
/// included file with its own finding, a macro.
const SCENE: &str = "\
#include \"parts.ray\"
#define SIZE 2
eyep 0 -10 3
lookp 0 0 0
light 1 point 10 -10 10
surface red diffuse .8 .1 .1
surface unused diffuse 0 1 0
name ball sphere red SIZE 0 0 0
object ball
object bal translate 1 0 0
sphere red 1 2 0 0
sphere red 1 2 0 0
box blue 0 0 0 1 1 1 // a blue box
light 1 spot 0 0 10  0 0 0  20
/* RS403 is about shadowtransp */
";

const PARTS: &str = "\
surface blue diffuse .1 .1 .8
sphere blue -1 5 5 5
";

struct Server {
    child: Child,
    stdin: ChildStdin,
    messages: Receiver<Value>,
    /// Notifications received while waiting for something else.
    backlog: Vec<Value>,
    next_id: i64,
}

fn read_message(reader: &mut impl BufRead) -> Option<Value> {
    let mut length = None;
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(v) = line.strip_prefix("Content-Length:") {
            length = v.trim().parse::<usize>().ok();
        }
    }
    let mut body = vec![0; length?];
    reader.read_exact(&mut body).ok()?;
    serde_json::from_slice(&body).ok()
}

impl Server {
    fn start(dir: &Path) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
            .arg("lsp")
            .current_dir(dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start rayshade lsp");
        let stdin = child.stdin.take().expect("stdin");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, messages) = channel();
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            while let Some(m) = read_message(&mut reader) {
                if tx.send(m).is_err() {
                    break;
                }
            }
        });
        let mut server = Server {
            child,
            stdin,
            messages,
            backlog: Vec::new(),
            next_id: 1,
        };
        let init = server.request(
            "initialize",
            json!({
                "processId": null,
                "rootUri": null,
                "capabilities": {"textDocument": {"completion": {"completionItem": {"snippetSupport": true}}}},
            }),
        );
        let caps = &init["result"]["capabilities"];
        for cap in [
            "hoverProvider",
            "definitionProvider",
            "referencesProvider",
            "documentSymbolProvider",
            "completionProvider",
            "documentFormattingProvider",
            "codeActionProvider",
        ] {
            assert!(!caps[cap].is_null(), "no {cap} in {caps}");
        }
        server.notify("initialized", json!({}));
        server
    }

    fn send(&mut self, message: Value) {
        let body = serde_json::to_vec(&message).unwrap();
        write!(self.stdin, "Content-Length: {}\r\n\r\n", body.len()).unwrap();
        self.stdin.write_all(&body).unwrap();
        self.stdin.flush().unwrap();
    }

    fn notify(&mut self, method: &str, params: Value) {
        self.send(json!({"jsonrpc": "2.0", "method": method, "params": params}));
    }

    fn next(&mut self) -> Value {
        self.messages
            .recv_timeout(PATIENCE)
            .expect("rayshade lsp sent nothing in time")
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        self.send(json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        loop {
            let m = self.next();
            if m["id"] == json!(id) {
                return m;
            }
            self.backlog.push(m);
        }
    }

    /// The next diagnostics published for `uri` that `wanted` accepts.
    fn diagnostics(&mut self, uri: &str, wanted: impl Fn(&Value) -> bool) -> Vec<Value> {
        let is = |m: &Value| {
            m["method"] == "textDocument/publishDiagnostics"
                && m["params"]["uri"] == uri
                && wanted(&m["params"])
        };
        if let Some(i) = self.backlog.iter().position(is) {
            let m = self.backlog.remove(i);
            return m["params"]["diagnostics"]
                .as_array()
                .cloned()
                .unwrap_or_default();
        }
        loop {
            let m = self.next();
            if is(&m) {
                return m["params"]["diagnostics"]
                    .as_array()
                    .cloned()
                    .unwrap_or_default();
            }
            self.backlog.push(m);
        }
    }

    fn open(&mut self, uri: &str, text: &str) {
        self.notify(
            "textDocument/didOpen",
            json!({"textDocument": {"uri": uri, "languageId": "rayshade", "version": 1, "text": text}}),
        );
    }

    fn finish(mut self) {
        let r = self.request("shutdown", Value::Null);
        assert!(r["error"].is_null(), "{r}");
        self.notify("exit", Value::Null);
        for _ in 0..1200 {
            if let Some(status) = self.child.try_wait().unwrap() {
                assert!(status.success(), "rayshade lsp exited with {status}");
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        panic!("rayshade lsp did not exit after `exit`");
    }
}

fn uri(path: &Path) -> String {
    format!("file://{}", std::fs::canonicalize(path).unwrap().display())
}

fn fixture(name: &str) -> std::path::PathBuf {
    let dir = fresh_dir(name);
    std::fs::write(dir.join("scene.ray"), SCENE).unwrap();
    std::fs::write(dir.join("parts.ray"), PARTS).unwrap();
    dir
}

/// Whether published diagnostics are the complete ones (lint's RS201 for
/// the two identical spheres of [`SCENE`] is among them).
fn has_lint(params: &Value) -> bool {
    params["diagnostics"]
        .as_array()
        .is_some_and(|l| l.iter().any(|d| d["code"] == "RS201"))
}

fn position(uri: &str, line: u32, character: u32) -> Value {
    json!({"textDocument": {"uri": uri}, "position": {"line": line, "character": character}})
}

/// (file name, code, severity, start line, start column, end line, end
/// column), 0-based, from the LSP diagnostics.
fn lsp_keys(file: &str, list: &[Value]) -> BTreeSet<Key> {
    let severity = |n: u64| ["", "error", "warning", "info", "hint"][n as usize].to_string();
    list.iter()
        .map(|d| {
            let r = &d["range"];
            (
                file.to_string(),
                d["code"].as_str().unwrap().to_string(),
                severity(d["severity"].as_u64().unwrap()),
                r["start"]["line"].as_u64().unwrap(),
                r["start"]["character"].as_u64().unwrap(),
                r["end"]["line"].as_u64().unwrap(),
                r["end"]["character"].as_u64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn diagnostics_are_lints_in_every_file() {
    let dir = fixture("lsp_diagnostics");
    let scene = uri(&dir.join("scene.ray"));
    let parts = uri(&dir.join("parts.ray"));
    let mut server = Server::start(&dir);
    server.open(&scene, SCENE);
    // The front end's findings come first, then everything with lint's.
    let early = server.diagnostics(&scene, |_| true);
    let early: BTreeSet<&str> = early.iter().map(|d| d["code"].as_str().unwrap()).collect();
    assert!(early.contains("RS021"), "{early:?}");
    let in_scene = server.diagnostics(&scene, has_lint);
    let in_parts = server.diagnostics(&parts, |_| true);

    let from_cli = cli_keys(&dir, "scene.ray");
    let mut from_lsp = lsp_keys("scene.ray", &in_scene);
    from_lsp.extend(lsp_keys("parts.ray", &in_parts));
    assert_eq!(from_lsp, from_cli);
    let codes: BTreeSet<&str> = from_cli.iter().map(|k| k.1.as_str()).collect();
    for code in ["RS021", "RS201", "RS302", "RS402", "RS501", "RS040"] {
        assert!(codes.contains(code), "{code} missing from {codes:?}");
    }

    // The other sphere of RS201 and RS040's `#include` are related places.
    let rs201 = in_scene.iter().find(|d| d["code"] == "RS201").unwrap();
    let related = rs201["relatedInformation"].as_array().unwrap();
    assert_eq!(related[0]["location"]["range"]["start"]["line"], 10);
    assert!(rs201["message"].as_str().unwrap().contains("help: "));
    let rs040 = &in_parts[0];
    let include = &rs040["relatedInformation"][0];
    assert_eq!(include["location"]["uri"], scene.as_str());
    assert!(include["message"]
        .as_str()
        .unwrap()
        .contains("included from"));
    // Never-used names are marked for the editor to grey out.
    let rs302 = in_scene.iter().find(|d| d["code"] == "RS302").unwrap();
    assert_eq!(rs302["tags"], json!([1]));
    server.finish();
}

/// The diagnostics of `lint --format json MAIN` run in `dir`, in every
/// file of the unit, as [`lsp_keys`] gives them.
fn cli_keys(dir: &Path, main: &str) -> BTreeSet<Key> {
    let out = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(["lint", "--format", "json", main])
        .current_dir(dir)
        .output()
        .unwrap();
    let cli: Vec<Value> = serde_json::from_slice(&out.stdout).unwrap();
    cli.iter()
        .map(|d| {
            let n = |k: &str| d[k].as_u64().unwrap() - 1;
            (
                d["file"].as_str().unwrap().to_string(),
                d["code"].as_str().unwrap().to_string(),
                d["severity"].as_str().unwrap().to_string(),
                n("line"),
                n("column"),
                n("end_line"),
                n("end_column"),
            )
        })
        .collect()
}

type Key = (String, String, String, u64, u64, u64, u64);

/// The keys of one file.
fn in_file(keys: BTreeSet<Key>, file: &str) -> BTreeSet<Key> {
    keys.into_iter().filter(|k| k.0 == file).collect()
}

/// A document too large for serde_json's way (the server decodes its
/// text itself, src/lsp/transport.rs), with every escape JSON has in its
/// comments, opened and then replaced whole: its diagnostics are lint's.
#[test]
fn large_documents_read_as_small_ones() {
    let dir = fixture("lsp_large");
    let scene = uri(&dir.join("scene.ray"));
    let pad = "/* \t \"quoted\" back\\slash é ü → \u{1F600} \u{1} */\n".repeat(3000);
    let text = format!("{pad}{SCENE}");
    assert!(text.len() > 100_000);
    std::fs::write(dir.join("scene.ray"), &text).unwrap();
    let mut server = Server::start(&dir);
    server.open(&scene, &text);
    let opened = lsp_keys("scene.ray", &server.diagnostics(&scene, has_lint));
    assert!(
        opened.iter().any(|k| k.1 == "RS021" && k.3 >= 3000),
        "{opened:?}"
    );
    assert_eq!(opened, in_file(cli_keys(&dir, "scene.ray"), "scene.ray"));

    let text = format!("{pad}{SCENE}sphere 1 0 0 0 bogus\n");
    std::fs::write(dir.join("scene.ray"), &text).unwrap();
    server.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": scene, "version": 2}, "contentChanges": [{"text": text}]}),
    );
    let changed = lsp_keys(
        "scene.ray",
        &server.diagnostics(&scene, |p| p["version"] == 2 && has_lint(p)),
    );
    assert_ne!(changed, opened);
    assert_eq!(changed, in_file(cli_keys(&dir, "scene.ray"), "scene.ray"));
    server.finish();
}

/// Waits a moment and says whether diagnostics of `uri` were published
/// meanwhile (a guard for "nothing happened", with a request's round trip
/// to be sure the server has read what was sent before).
fn published_meanwhile(server: &mut Server, uri: &str) -> bool {
    std::thread::sleep(Duration::from_millis(500));
    server.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": uri}}),
    );
    std::thread::sleep(Duration::from_millis(500));
    while let Ok(m) = server.messages.try_recv() {
        server.backlog.push(m);
    }
    let published = server
        .backlog
        .iter()
        .any(|m| m["method"] == "textDocument/publishDiagnostics" && m["params"]["uri"] == uri);
    server.backlog.clear();
    published
}

/// A save reads the unit again only when something it read changed: an
/// unopened include, a data file, not the saved text itself.
#[test]
fn a_save_reads_again_only_what_changed() {
    let dir = fixture("lsp_saves");
    let scene = uri(&dir.join("scene.ray"));
    let parts = uri(&dir.join("parts.ray"));
    let mut server = Server::start(&dir);
    server.open(&scene, SCENE);
    server.diagnostics(&scene, has_lint);
    server.diagnostics(&parts, |_| true);
    let save = |server: &mut Server, uri: &str| {
        server.notify(
            "textDocument/didSave",
            json!({"textDocument": {"uri": uri}}),
        );
    };
    published_meanwhile(&mut server, &scene);
    save(&mut server, &scene);
    assert!(
        !published_meanwhile(&mut server, &scene),
        "read again after a save"
    );

    // The unopened include changes on disk: the save reads it.
    std::fs::write(dir.join("parts.ray"), format!("{PARTS}sphere blue 1 0 0\n")).unwrap();
    save(&mut server, &scene);
    let now = server.diagnostics(&parts, |p| {
        p["diagnostics"]
            .as_array()
            .is_some_and(|l| l.iter().any(|d| d["severity"] == 1))
    });
    assert!(!now.is_empty());

    // A data file that was missing appears.
    let text = "heightfield field.hf\n";
    std::fs::write(dir.join("hf.ray"), text).unwrap();
    let hf = uri(&dir.join("hf.ray"));
    server.open(&hf, text);
    let missing = server.diagnostics(&hf, |p| {
        p["diagnostics"]
            .as_array()
            .is_some_and(|l| l.iter().any(|d| d["code"] == "RS060"))
    });
    assert!(!missing.is_empty());
    published_meanwhile(&mut server, &hf);
    save(&mut server, &hf);
    assert!(
        !published_meanwhile(&mut server, &hf),
        "read again after a save"
    );
    let mut field = 2i32.to_le_bytes().to_vec();
    field.extend_from_slice(&[0; 16]);
    std::fs::write(dir.join("field.hf"), field).unwrap();
    save(&mut server, &hf);
    let found = server.diagnostics(&hf, |p| {
        p["diagnostics"]
            .as_array()
            .is_some_and(|l| !l.iter().any(|d| d["code"] == "RS060"))
    });
    assert!(found.iter().all(|d| d["code"] != "RS060"));
    server.finish();
}

/// A message longer than `MAX_LSP_MESSAGE` ends the server, saying why.
#[test]
fn an_oversized_message_ends_the_server() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .arg("lsp")
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start rayshade lsp");
    let mut stdin = child.stdin.take().unwrap();
    write!(stdin, "Content-Length: {}\r\n\r\n{{", u64::MAX / 2).unwrap();
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("the limit is"), "{stderr}");
}

#[test]
fn edits_and_rayshade_toml_are_followed() {
    let dir = fixture("lsp_changes");
    std::fs::write(dir.join("rayshade.toml"), "[lint]\nignore = [\"RS302\"]\n").unwrap();
    let scene = uri(&dir.join("scene.ray"));
    let mut server = Server::start(&dir);
    server.open(&scene, SCENE);
    let first = server.diagnostics(&scene, |p| p["version"] == 1);
    let codes: Vec<&str> = first.iter().map(|d| d["code"].as_str().unwrap()).collect();
    assert!(codes.contains(&"RS021"), "{codes:?}");
    assert!(
        !codes.contains(&"RS302"),
        "rayshade.toml ignores RS302: {codes:?}"
    );

    // `bal` → `ball` (line 9, column 9), incrementally.
    server.notify(
        "textDocument/didChange",
        json!({
            "textDocument": {"uri": scene, "version": 2},
            "contentChanges": [{"range": {"start": {"line": 9, "character": 10}, "end": {"line": 9, "character": 10}}, "text": "l"}],
        }),
    );
    let second = server.diagnostics(&scene, |p| p["version"] == 2 && has_lint(p));
    let codes: Vec<&str> = second.iter().map(|d| d["code"].as_str().unwrap()).collect();
    assert!(
        !codes.contains(&"RS021"),
        "the object is defined now: {codes:?}"
    );
    assert!(codes.contains(&"RS201"), "{codes:?}");

    // Two quick edits: a syntax error, then more text; the diagnostics
    // come for the last version (debounced) and show the error.
    for (version, text) in [(3, "sphere 1 0 0\n"), (4, "sphere 1 0 0\nbox\n")] {
        server.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": scene, "version": version}, "contentChanges": [{"text": text}]}),
        );
    }
    let last = server.diagnostics(&scene, |p| p["version"] == 4);
    assert!(
        last.iter().any(|d| d["severity"] == 1),
        "no error for `sphere 1 0 0`: {last:?}"
    );
    server.finish();
}

#[test]
fn every_request_is_answered() {
    let dir = fixture("lsp_requests");
    let scene = uri(&dir.join("scene.ray"));
    let parts = uri(&dir.join("parts.ray"));
    let mut server = Server::start(&dir);
    server.open(&scene, SCENE);
    server.diagnostics(&scene, has_lint);

    // Hover: a keyword from docs/language.md, a named object's bounds, a
    // code's page.
    let hover = |server: &mut Server, line, character| {
        let r = server.request("textDocument/hover", position(&scene, line, character));
        r["result"]["contents"]["value"]
            .as_str()
            .unwrap_or("")
            .to_string()
    };
    let sphere = hover(&mut server, 10, 2);
    assert!(
        sphere.contains("primitive = \"sphere\" [ surface ] number vec"),
        "{sphere}"
    );
    assert!(
        sphere.contains("| `sphere` | `radius centre` | yes |"),
        "{sphere}"
    );
    let ball = hover(&mut server, 8, 8);
    assert!(ball.contains("object `ball`"), "{ball}");
    assert!(
        ball.contains("min `-2.0000 -2.0000 -2.0000`, max `2.0000 2.0000 2.0000`"),
        "{ball}"
    );
    assert!(ball.contains("1 primitive written"), "{ball}");
    let page = hover(&mut server, 14, 5);
    assert!(page.contains("repeated-shadowtransp"), "{page}");

    // Definition: a surface in the included file, a macro, the include.
    let definition = |server: &mut Server, line, character| {
        server.request("textDocument/definition", position(&scene, line, character))["result"]
            .clone()
    };
    let blue = definition(&mut server, 12, 5);
    assert_eq!(blue[0]["uri"], parts.as_str());
    assert_eq!(
        blue[0]["range"]["start"],
        json!({"line": 0, "character": 8})
    );
    let size = definition(&mut server, 7, 22);
    assert_eq!(size[0]["uri"], scene.as_str());
    assert_eq!(
        size[0]["range"]["start"],
        json!({"line": 1, "character": 8})
    );
    let include = definition(&mut server, 0, 12);
    assert_eq!(include[0]["uri"], parts.as_str());
    let ball = definition(&mut server, 8, 9);
    assert_eq!(
        ball[0]["range"]["start"],
        json!({"line": 7, "character": 5})
    );

    // References of `red`, with its definition: four places.
    let mut params = position(&scene, 5, 9);
    params["context"] = json!({"includeDeclaration": true});
    let refs = server.request("textDocument/references", params);
    let lines: Vec<u64> = refs["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["range"]["start"]["line"].as_u64().unwrap())
        .collect();
    assert_eq!(lines, [5, 7, 10, 11]);
    // References of `blue` cross into the included file.
    let mut params = position(&parts, 0, 9);
    params["context"] = json!({"includeDeclaration": false});
    let refs = server.request("textDocument/references", params);
    let places: Vec<(String, u64)> = refs["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            (
                l["uri"].as_str().unwrap().to_string(),
                l["range"]["start"]["line"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(places, [(parts.clone(), 1), (scene.clone(), 12)]);

    // The outline.
    let symbols = server.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": scene}}),
    );
    let names: Vec<&str> = symbols["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "SIZE",
            "camera",
            "light point",
            "red",
            "unused",
            "ball",
            "light spot"
        ]
    );

    // Completion after `sphere `: surfaces defined so far come first; the
    // keywords have snippets.
    let items =
        server.request("textDocument/completion", position(&scene, 11, 7))["result"].clone();
    let items = items.as_array().unwrap();
    let mut sorted: Vec<&Value> = items.iter().collect();
    sorted.sort_by_key(|i| i["sortText"].as_str().unwrap_or("").to_string());
    let first: Vec<&str> = sorted[..3]
        .iter()
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert_eq!(first, ["blue", "red", "unused"]);
    let sphere = items.iter().find(|i| i["label"] == "sphere").unwrap();
    assert_eq!(
        sphere["insertText"],
        "sphere ${1:number} ${2:x} ${3:y} ${4:z}$0"
    );
    assert_eq!(sphere["insertTextFormat"], 2);
    assert_eq!(items.iter().filter(|i| i["kind"] == 14).count(), 108);

    // Code actions: the safe fix of RS501, the unsafe one of RS402, a
    // suppression comment, all safe fixes at once.
    let actions = |server: &mut Server, line| {
        let params = json!({
            "textDocument": {"uri": scene},
            "range": {"start": {"line": line, "character": 0}, "end": {"line": line, "character": 0}},
            "context": {"diagnostics": []},
        });
        server.request("textDocument/codeAction", params)["result"].clone()
    };
    let on_box = actions(&mut server, 12);
    let titles: Vec<&str> = on_box
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["title"].as_str().unwrap())
        .collect();
    assert!(
        titles
            .iter()
            .any(|t| t.starts_with("Fix RS501") && t.ends_with("(safe)")),
        "{titles:?}"
    );
    assert!(
        titles.contains(&"Suppress RS501 on this line"),
        "{titles:?}"
    );
    assert!(
        titles.iter().any(|t| t.starts_with("Apply 1 safe fix")),
        "{titles:?}"
    );
    let fix = &on_box.as_array().unwrap()[0];
    assert_eq!(fix["isPreferred"], true);
    let edit = &fix["edit"]["changes"][scene.as_str()][0];
    assert_eq!(edit["newText"], "/* a blue box */");
    let on_spot = actions(&mut server, 13);
    let unsafe_fix = on_spot
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["title"].as_str().unwrap().starts_with("Fix RS402"))
        .unwrap();
    assert!(
        unsafe_fix["title"].as_str().unwrap().contains("unsafe"),
        "{unsafe_fix}"
    );
    assert!(unsafe_fix["isPreferred"].is_null());
    let suppress = on_spot
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["title"] == "Suppress RS402 on this line")
        .unwrap();
    assert_eq!(
        suppress["edit"]["changes"][scene.as_str()][0]["newText"],
        " /* rayshade: allow(RS402) */"
    );
    // Front-end errors cannot be suppressed.
    let on_error = actions(&mut server, 9);
    assert!(on_error
        .as_array()
        .unwrap()
        .iter()
        .all(|a| !a["title"].as_str().unwrap().contains("RS021")));
    server.finish();
}

#[test]
fn formatting_goes_through_fmt() {
    let dir = fresh_dir("lsp_format");
    let path = dir.join("messy.ray");
    let messy = "sphere   1 0 0 0\nlist\nbox 0 0 0 1 1 1\nend\n";
    std::fs::write(&path, messy).unwrap();
    let broken = dir.join("broken.ray");
    std::fs::write(&broken, "sphere 1 0 0\nlist\n").unwrap();
    let (messy_uri, broken_uri) = (uri(&path), uri(&broken));
    let mut server = Server::start(&dir);
    server.open(&messy_uri, messy);
    server.open(&broken_uri, "sphere 1 0 0\nlist\n");
    let options = json!({"tabSize": 4, "insertSpaces": true});
    let r = server.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": messy_uri}, "options": options}),
    );
    let fmt = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(["fmt", "-"])
        .current_dir(&dir)
        .stdin(std::fs::File::open(&path).unwrap())
        .output()
        .unwrap();
    let expected = String::from_utf8(fmt.stdout).unwrap();
    assert_ne!(expected, messy);
    assert_eq!(r["result"][0]["newText"], expected.as_str());
    let r = server.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": broken_uri}, "options": options}),
    );
    let message = r["error"]["message"].as_str().unwrap_or("");
    assert!(message.contains("does not parse"), "{r}");
    // The file on disk is left alone: the server only proposes edits.
    assert_eq!(std::fs::read_to_string(&path).unwrap(), messy);
    server.finish();
}

/// A real client: Neovim's built-in LSP client, headless, driven by
/// tests/clients/nvim_lsp.lua, which writes what it got as JSON.
#[test]
fn neovim_client() {
    let dir = fixture("lsp_nvim");
    let out = dir.join("nvim.json");
    let script = super::common::root().join("tests/clients/nvim_lsp.lua");
    let run = Command::new("nvim")
        .args(["--headless", "-u", "NONE", "-i", "NONE", "-n"])
        .arg("-c")
        .arg(format!("luafile {}", script.display()))
        .env("RAYSHADE_BIN", env!("CARGO_BIN_EXE_rayshade"))
        .env("RAYSHADE_SCENE", dir.join("scene.ray"))
        .env("RAYSHADE_OUT", &out)
        .env("XDG_STATE_HOME", &dir)
        .env("XDG_DATA_HOME", &dir)
        .current_dir(&dir)
        .stdin(Stdio::null())
        .output()
        .expect("nvim (Debian neovim) is not installed; .ci/run installs it");
    let text = std::fs::read_to_string(&out).unwrap_or_else(|e| {
        panic!(
            "nvim wrote no {}: {e}\nstdout: {}\nstderr: {}",
            out.display(),
            String::from_utf8_lossy(&run.stdout),
            String::from_utf8_lossy(&run.stderr)
        )
    });
    let got: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(got["problems"], json!([]), "{got:#}");

    let codes: BTreeSet<&str> = got["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["code"].as_str().unwrap())
        .collect();
    for code in ["RS021", "RS201", "RS302", "RS402", "RS501"] {
        assert!(codes.contains(code), "{code} not in {codes:?}");
    }
    let undefined = got["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "RS021")
        .unwrap();
    assert_eq!(
        (undefined["line"].as_u64(), undefined["col"].as_u64()),
        (Some(9), Some(7))
    );
    // vim.diagnostic.severity.ERROR is 1.
    assert_eq!(undefined["severity"], 1);

    let hover = got["hover_keyword"].as_str().unwrap();
    assert!(hover.contains("primitive = \"sphere\""), "{hover}");
    let hover = got["hover_object"].as_str().unwrap();
    assert!(hover.contains("max `2.0000 2.0000 2.0000`"), "{hover}");
    let definition = &got["definition"][0];
    assert!(
        definition["uri"].as_str().unwrap().ends_with("/parts.ray"),
        "{definition}"
    );
    assert_eq!(
        definition["range"]["start"],
        json!({"line": 0, "character": 8})
    );
    let lines: Vec<u64> = got["references"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["range"]["start"]["line"].as_u64().unwrap())
        .collect();
    assert_eq!(lines, [5, 7, 10, 11]);
    assert_eq!(
        got["symbols"],
        json!([
            "SIZE",
            "camera",
            "light point",
            "red",
            "unused",
            "ball",
            "light spot"
        ])
    );
    assert_eq!(got["completion"], json!(["blue", "red", "unused"]));
    assert_eq!(
        got["completion_snippet"],
        "sphere ${1:number} ${2:x} ${3:y} ${4:z}$0"
    );
    let titles = got["code_actions"].as_array().unwrap();
    assert!(
        titles[0].as_str().unwrap().starts_with("Fix RS501"),
        "{titles:?}"
    );
    assert_eq!(got["after_action"], "box blue 0 0 0 1 1 1 /* a blue box */");
    // Formatted by `fmt` (the spot light's double spaces), with the fix.
    let formatted = got["formatted"].as_str().unwrap();
    assert!(
        formatted.contains("\nlight 1 spot 0 0 10 0 0 0 20\n"),
        "{formatted}"
    );
    assert!(formatted.contains("/* a blue box */"), "{formatted}");
}
