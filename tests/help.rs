//! Help that exists (issue 12 §8): a real `--explain` page for every
//! code on `check` and `lint`, whose examples report their code; the
//! language reference users have (`docs/language.md`) cited instead of the
//! implementers' spec; SARIF pointing at this project's docs.

use std::collections::BTreeSet;
use std::path::Path;

use crate::common::{fresh_dir, root, run_in};
use rayshade::diagnostic::codes;
use rayshade::lint::RULES;

/// Every code a user can ask about: the front end's and the lint rules'.
fn every_code() -> Vec<(&'static str, &'static str)> {
    codes::ALL
        .iter()
        .map(|c| (c.code, c.name))
        .chain(RULES.iter().map(|r| (r.code.code, r.code.name)))
        .collect()
}

/// The text of a page's `## heading` section, without the heading.
fn section<'a>(page: &'a str, heading: &str) -> Option<&'a str> {
    let start = page.find(&format!("\n## {heading}\n"))? + heading.len() + 5;
    let rest = &page[start..];
    Some(rest.find("\n## ").map_or(rest, |end| &rest[..end]))
}

#[test]
fn explain_prints_a_real_page_for_every_code_on_check_and_lint() {
    let dir = fresh_dir("help-explain");
    for (code, name) in every_code() {
        for sub in ["check", "lint"] {
            for key in [code, name] {
                let r = run_in(&dir, &[sub, "--explain", key]);
                assert_eq!(r.status, 0, "{sub} --explain {key}: {}", r.stderr);
                let page = &r.stdout;
                assert!(
                    page.starts_with(&format!("# {code} `{name}`\n")),
                    "{sub} --explain {key}: {page}"
                );
                let example = section(page, "Example")
                    .unwrap_or_else(|| panic!("{code}: no `## Example` section:\n{page}"));
                assert!(
                    example.contains("```") && example.trim().len() > 10,
                    "{code}: the example has no code block:\n{page}"
                );
                let what_to_do = section(page, "What to do")
                    .map(str::trim)
                    .filter(|t| t.len() > 10)
                    .is_some()
                    || example.contains("Use instead");
                assert!(
                    what_to_do,
                    "{code}: the page does not say what to do:\n{page}"
                );
                assert!(
                    !page.contains("See docs/diagnostics.md.\n"),
                    "{code}: a pointer instead of a page"
                );
            }
        }
    }
    let r = run_in(&dir, &["check", "--explain", "RS999"]);
    assert_eq!(r.status, 2);
    assert!(r.stderr.contains("docs/diagnostics.md"), "{}", r.stderr);
}

/// The command line an example's fence asks for: the words after the
/// language (`ray`, `obj`), `IN` standing for the example's file;
/// `rayshade check IN` when there are none.
fn example_command(info: &str, file: &str) -> Option<Vec<String>> {
    let mut words = info.split_whitespace();
    let lang = words.next()?;
    if lang != "ray" && lang != "obj" {
        return None;
    }
    let mut args: Vec<String> = words
        .map(|w| {
            if w == "IN" {
                file.to_string()
            } else {
                w.to_string()
            }
        })
        .collect();
    if args.is_empty() {
        args.push("check".into());
    }
    if !args.iter().any(|a| a == file) {
        args.push(file.to_string());
    }
    Some(args)
}

#[test]
fn the_examples_of_the_front_end_pages_report_their_code() {
    let mut run = 0;
    let mut failed = Vec::new();
    for code in codes::ALL {
        let doc = codes::doc_source(code.code).expect("every code has a page");
        let lines: Vec<&str> = doc
            .lines()
            .map(|l| l.strip_prefix(' ').unwrap_or(l))
            .collect();
        let mut i = 0;
        while i < lines.len() {
            let Some(info) = lines[i].strip_prefix("```").filter(|s| !s.is_empty()) else {
                i += 1;
                continue;
            };
            let end = i
                + 1
                + lines[i + 1..]
                    .iter()
                    .position(|l| *l == "```")
                    .expect("closed fence");
            let body = lines[i + 1..end].join("\n") + "\n";
            i = end + 1;
            let ext = if info.starts_with("obj") {
                "obj"
            } else {
                "ray"
            };
            let file = format!("example.{ext}");
            let Some(args) = example_command(info, &file) else {
                continue;
            };
            let dir = fresh_dir(&format!("help-example-{}", code.code));
            std::fs::write(dir.join(&file), &body).expect("write the example");
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let r = run_in(&dir, &args);
            if !(r.stdout.contains(code.code) || r.stderr.contains(code.code)) {
                failed.push(format!(
                    "the example of {} does not report it: rayshade {args:?} on\n{body}\n{}{}",
                    code.code, r.stdout, r.stderr
                ));
            }
            run += 1;
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n\n"));
    assert!(run >= 70, "only {run} examples were run");
}

/// Every file and text a user sees: the docs, the README, the pages of
/// `--explain`, and the string literals of the program (its messages,
/// helps and notes); comments for implementers are left out.
fn user_visible_texts() -> Vec<(String, String)> {
    let root = root();
    let mut texts = Vec::new();
    let mut add_dir = |dir: &Path| {
        for entry in std::fs::read_dir(dir).expect("read docs").flatten() {
            let path = entry.path();
            if path.extension().is_some_and(|e| e == "md") {
                let text = std::fs::read_to_string(&path).expect("read a doc");
                texts.push((path.display().to_string(), text));
            }
        }
    };
    add_dir(&root.join("docs"));
    add_dir(&root.join("docs/rules"));
    texts.push((
        "README.md".into(),
        std::fs::read_to_string(root.join("README.md")).expect("README"),
    ));
    for (code, _) in every_code() {
        let page = rayshade::lint::output::explain(code).expect("a page");
        texts.push((format!("--explain {code}"), page));
    }
    for dir in ["src", "lint", "converters"] {
        rust_strings(&root.join(dir), &mut texts);
    }
    texts
}

/// The parts of Rust files a user can see: lines with string literals
/// (messages, helps, notes), the `///` comments of `src/cli/` (clap's
/// `--help` texts) and lint rules' `//!` pages. Other comments are for
/// implementers and may cite the spec.
fn rust_strings(dir: &Path, texts: &mut Vec<(String, String)>) {
    for entry in std::fs::read_dir(dir).expect("read sources").flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_strings(&path, texts);
            continue;
        }
        if path.extension().map_or(true, |e| e != "rs") {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("read a source");
        let is_rule = path.parent().is_some_and(|p| p.ends_with("lint/rules"));
        let is_cli = path.parent().is_some_and(|p| p.ends_with("src/cli"));
        let visible: String = text
            .lines()
            .filter(|l| {
                let t = l.trim_start();
                (is_rule && t.starts_with("//!"))
                    || (is_cli && t.starts_with("///"))
                    || (!t.starts_with("//") && t.contains('"'))
            })
            .collect::<Vec<_>>()
            .join("\n");
        texts.push((path.display().to_string(), visible));
    }
}

#[test]
fn no_user_visible_text_cites_the_implementers_spec() {
    let mut found = Vec::new();
    for (name, text) in user_visible_texts() {
        // docs/render.md and docs/benchmarks.md are also for implementers
        // of the tracer, who have EXACT.md; nothing users read cites it.
        let exact_ok = name.ends_with("docs/render.md") || name.ends_with("docs/benchmarks.md");
        for (n, line) in text.lines().enumerate() {
            if line.contains("LANGUAGE.md") || (!exact_ok && line.contains("EXACT.md")) {
                found.push(format!("{name}:{}: {}", n + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "users have docs/language.md, not the spec:\n{}",
        found.join("\n")
    );
}

/// The anchors `<a id="…">` of docs/language.md.
fn language_anchors() -> BTreeSet<String> {
    let text = std::fs::read_to_string(root().join("docs/language.md")).expect("docs/language.md");
    text.split("<a id=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .map(str::to_string)
        .collect()
}

#[test]
fn every_cited_language_anchor_exists() {
    let anchors = language_anchors();
    assert!(anchors.len() > 40, "{anchors:?}");
    let mut cited = 0;
    let mut missing = Vec::new();
    for (name, text) in user_visible_texts() {
        for part in text.split("language.md#").skip(1) {
            let anchor: String = part
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_')
                .collect();
            cited += 1;
            if !anchors.contains(&anchor) {
                missing.push(format!("{name}: language.md#{anchor}"));
            }
        }
    }
    assert!(cited > 50, "only {cited} citations of docs/language.md");
    assert!(
        missing.is_empty(),
        "anchors that do not exist:\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_language_reference_covers_every_keyword() {
    let text = std::fs::read_to_string(root().join("docs/language.md")).expect("docs/language.md");
    let index = text
        .split("<a id=\"keyword-index\"></a>")
        .nth(1)
        .expect("a keyword index");
    for kw in rayshade::syntax::token::Keyword::ALL {
        let word = kw.as_str();
        assert!(
            index.contains(&format!("| `{word}` |")),
            "`{word}` is not in the keyword index of docs/language.md"
        );
        let body = &text[..text.len() - index.len()];
        let described = body.match_indices(word).any(|(i, _)| {
            let before = body[..i].chars().next_back();
            let after = body[i + word.len()..].chars().next();
            !before.is_some_and(|c| c.is_ascii_alphanumeric())
                && !after.is_some_and(|c| c.is_ascii_alphanumeric())
        });
        assert!(described, "`{word}` is only in the index");
    }
    for name in ["pi", "dtor", "rtod", "time", "frame", "linear", "hypot"] {
        assert!(text.contains(&format!("`{name}`")), "{name}");
    }
}

#[test]
fn sarif_points_at_this_projects_docs() {
    let dir = fresh_dir("help-sarif");
    std::fs::write(dir.join("s.ray"), "sphere red 1 0 0 0\n").expect("write");
    let r = run_in(&dir, &["check", "--format", "sarif", "s.ray"]);
    assert_eq!(r.status, 1, "{}", r.stderr);
    let log: serde_json::Value = serde_json::from_str(&r.stdout).expect("SARIF is JSON");
    let driver = &log["runs"][0]["tool"]["driver"];
    let info = driver["informationUri"].as_str().expect("informationUri");
    assert!(info.ends_with("README.md"), "{info}");
    let diagnostics_md = std::fs::read_to_string(root().join("docs/diagnostics.md")).expect("md");
    let rules = driver["rules"].as_array().expect("rules");
    assert_eq!(rules.len(), every_code().len());
    for rule in rules {
        let uri = rule["helpUri"].as_str().expect("helpUri");
        assert!(!uri.contains("cek/rayshade4"), "{uri}");
        let (path, anchor) = uri.split_once('#').unwrap_or((uri, ""));
        let path = path.rsplit_once("/blob/main/").map_or(path, |(_, p)| p);
        assert!(root().join(path).is_file(), "{uri}: no such file");
        if !anchor.is_empty() {
            assert!(
                diagnostics_md.contains(&format!("<a id=\"{anchor}\"></a>")),
                "{uri}: no such anchor"
            );
        }
        assert!(rule["help"]["text"]
            .as_str()
            .is_some_and(|t| t.contains("## Example")));
    }
    let results = log["runs"][0]["results"].as_array().expect("results");
    assert_eq!(results[0]["ruleId"], "RS020");
}

#[test]
fn check_writes_sarif_and_github_like_lint() {
    let dir = fresh_dir("help-check-formats");
    std::fs::write(dir.join("s.ray"), "sphere red 1 0 0 0\nsphere 0 3 0 0\n").expect("write");
    let check = run_in(&dir, &["check", "--format", "github", "s.ray"]);
    let lint = run_in(
        &dir,
        &["lint", "--format", "github", "--select", "RS0", "s.ray"],
    );
    assert_eq!(check.status, 1);
    assert!(
        check.stdout.starts_with("::error file=s.ray,line=1,col=8,"),
        "{}",
        check.stdout
    );
    assert!(
        check.stdout.contains("::warning file=s.ray,line=2"),
        "{}",
        check.stdout
    );
    assert_eq!(check.stdout, lint.stdout, "one implementation");
    let sarif = run_in(&dir, &["check", "--format", "sarif", "s.ray"]);
    let log: serde_json::Value = serde_json::from_str(&sarif.stdout).expect("JSON");
    let ids: Vec<&str> = log["runs"][0]["results"]
        .as_array()
        .expect("results")
        .iter()
        .filter_map(|r| r["ruleId"].as_str())
        .collect();
    assert_eq!(ids, ["RS020", "RS040"]);
    assert!(sarif.stderr.is_empty(), "{}", sarif.stderr);
}

/// The keys of the JSON objects of `check --format json`.
fn diagnostic_keys(v: &serde_json::Value) -> Vec<String> {
    v.as_object().expect("an object").keys().cloned().collect()
}

#[test]
fn convert_render_and_verify_write_one_json_report() {
    let dir = fresh_dir("help-json-report");
    std::fs::write(
        dir.join("s.ray"),
        "screen 8 8\nsphere 1 0 0 0\nsphere 0 3 0 0\n",
    )
    .expect("write");
    let check = run_in(&dir, &["check", "--format", "json", "s.ray"]);
    let check: serde_json::Value = serde_json::from_str(&check.stdout).expect("JSON");
    let keys = diagnostic_keys(&check[0]);
    let runs: [(&str, &[&str]); 3] = [
        (
            "convert",
            &["convert", "--format", "json", "s.ray", "s.obj"],
        ),
        (
            "render",
            &["render", "--format", "json", "s.ray", "-O", "s.png"],
        ),
        ("verify", &["verify", "--format", "json", "s.ray"]),
    ];
    for (command, args) in runs {
        let r = run_in(&dir, args);
        assert_eq!(r.status, 0, "{command}: {}", r.stderr);
        let report: serde_json::Value = serde_json::from_str(&r.stdout)
            .unwrap_or_else(|e| panic!("{command}: {e}: {}", r.stdout));
        assert_eq!(report["command"], command);
        assert_eq!(report["exit_code"], 0);
        let diags = report["diagnostics"].as_array().expect("diagnostics");
        assert_eq!(diags.len(), 1, "{command}: {diags:?}");
        assert_eq!(diags[0]["code"], "RS040");
        assert_eq!(
            diagnostic_keys(&diags[0]),
            keys,
            "{command}: the same objects as check's"
        );
        assert!(report["summary"].is_object(), "{command}: {report}");
        assert!(
            !r.stderr.contains("wrote") && !r.stderr.contains("PSNR"),
            "{}",
            r.stderr
        );
    }
    let convert: serde_json::Value =
        serde_json::from_str(&run_in(&dir, runs[0].1).stdout).expect("JSON");
    assert_eq!(convert["summary"]["files"][0], "s.obj");
    assert!(convert["summary"]["triangles"]
        .as_u64()
        .is_some_and(|n| n > 100));
    let verify: serde_json::Value =
        serde_json::from_str(&run_in(&dir, runs[2].1).stdout).expect("JSON");
    assert_eq!(verify["summary"]["pass"], true);
    assert_eq!(verify["summary"]["pixels"], 64);

    // Failures are in the report too, with the exit status.
    let r = run_in(&dir, &["convert", "--format", "json", "s.ray", "s.ply"]);
    assert_eq!(r.status, 2);
    let report: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    assert_eq!(report["exit_code"], 2);
    assert_eq!(report["diagnostics"][0]["code"], "RS900");
    assert!(report["summary"].is_null());
    let r = run_in(
        &dir,
        &["render", "--format", "json", "s.ray", "-O", "nodir/x.png"],
    );
    assert_eq!(r.status, 2);
    let report: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    assert!(report["diagnostics"]
        .as_array()
        .expect("diagnostics")
        .iter()
        .any(|d| d["code"] == "RS090"));
    // The image cannot share standard output with the report.
    let r = run_in(&dir, &["render", "--format", "json", "s.ray", "-O", "-"]);
    assert_eq!(r.status, 2);
    let report: serde_json::Value = serde_json::from_str(&r.stdout).expect("only JSON");
    assert_eq!(report["exit_code"], 2);
}

#[test]
fn every_subcommand_takes_quiet() {
    let dir = fresh_dir("help-quiet");
    for sub in [
        "check", "lint", "convert", "render", "verify", "assemble", "fmt", "info",
    ] {
        let r = run_in(&dir, &[sub, "--help"]);
        assert!(
            r.stdout.contains("-q, --quiet"),
            "{sub} --help:\n{}",
            r.stdout
        );
    }
    std::fs::write(dir.join("a.ray"), "sphere   1 0 0 0\n").expect("write");
    let r = run_in(&dir, &["fmt", "--check", "a.ray"]);
    assert!(
        r.stderr.contains("would reformat 1 of 1 file"),
        "{}",
        r.stderr
    );
    let r = run_in(&dir, &["fmt", "-q", "--check", "a.ray"]);
    assert_eq!(r.status, 1);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
}

#[test]
fn rs019_names_an_option_of_the_subcommand_that_shows_it() {
    let dir = fresh_dir("help-rs019");
    let scene: String = (0..150)
        .map(|i| format!("sphere red{i} 1 0 0 0\n"))
        .collect();
    std::fs::write(dir.join("s.ray"), scene).expect("write");
    let runs: [&[&str]; 5] = [
        &["check", "s.ray"],
        &["lint", "s.ray"],
        &["convert", "s.ray", "s.obj"],
        &["render", "s.ray", "-O", "s.png"],
        &["verify", "s.ray"],
    ];
    for args in runs {
        let r = run_in(&dir, args);
        assert!(r.stderr.contains("RS019"), "{args:?}: {}", r.stderr);
        let help = r
            .stderr
            .split("help:")
            .filter(|h| h.contains("--max-errors"))
            .count();
        assert!(help > 0, "{args:?}: {}", r.stderr);
        let usage = run_in(&dir, &[args[0], "--help"]);
        assert!(
            usage.stdout.contains("--max-errors"),
            "{} has no --max-errors",
            args[0]
        );
        // And it works: the limit raised, everything is shown.
        let mut raised: Vec<&str> = args.to_vec();
        raised.extend(["--max-errors", "1000"]);
        let r = run_in(&dir, &raised);
        assert!(!r.stderr.contains("RS019"), "{raised:?}: {}", r.stderr);
    }
}

/// Runs `rayshade ARGS` in `dir` with standard error on a terminal (a
/// pseudo-terminal of `script`), returning what the terminal showed.
fn on_a_terminal(dir: &Path, args: &[&str]) -> String {
    let command = std::iter::once(env!("CARGO_BIN_EXE_rayshade"))
        .chain(args.iter().copied())
        .map(|a| format!("'{a}'"))
        .collect::<Vec<_>>()
        .join(" ");
    let out = std::process::Command::new("script")
        .args(["-qec", &format!("{command} >/dev/null"), "/dev/null"])
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run script(1) for a pseudo-terminal");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn convert_shows_a_progress_bar_on_a_terminal_only() {
    let dir = fresh_dir("help-progress");
    let scene: String = (0..60)
        .map(|i| format!("sphere 1 {} 0 0\n", 3 * i))
        .collect();
    std::fs::write(dir.join("s.ray"), scene).expect("write");
    let shown = on_a_terminal(&dir, &["convert", "s.ray", "s.obj"]);
    assert!(
        shown.contains("tessellating") && shown.contains("writing s.obj"),
        "{shown:?}"
    );
    assert!(shown.contains("wrote s.obj"), "{shown:?}");
    let quiet = on_a_terminal(&dir, &["convert", "-q", "s.ray", "s.obj"]);
    assert!(
        !quiet.contains("tessellating") && !quiet.contains('\r'),
        "{quiet:?}"
    );
    // Never on a pipe or a file.
    let piped = run_in(&dir, &["convert", "s.ray", "s.obj"]);
    assert_eq!(piped.status, 0);
    assert!(
        !piped.stderr.contains("tessellating") && !piped.stderr.contains('\r'),
        "{:?}",
        piped.stderr
    );
}

/// The formats a command's help names are the format table's: its
/// inputs' help names every extension that is read, `convert`'s output
/// help every one that is written, and none the table lacks. The prose
/// says more about each (a `.bin` beside a `.gltf`, solids only for
/// printing) than a generated list could; this keeps it true.
#[test]
fn help_texts_name_the_formats_of_the_table() {
    use rayshade::converters::formats::{Format, FORMATS};
    let dir = fresh_dir("help_formats");
    let help = |args: &[&str]| {
        let run = run_in(&dir, args);
        assert_eq!(run.status, 0, "{args:?}: {}", run.stderr);
        run.stdout
    };
    // The paragraph of an argument's help, from its name to the next blank line.
    let paragraph = |text: &str, name: &str| -> String {
        let at = text
            .find(&format!("\n  {name}"))
            .unwrap_or_else(|| panic!("no argument {name} in {text}"));
        let rest = &text[at..];
        rest[..rest.find("\n\n").unwrap_or(rest.len())].to_string()
    };
    let extensions = |which: fn(Format) -> bool| -> Vec<String> {
        FORMATS
            .iter()
            .filter(|e| which(e.format))
            .flat_map(|e| e.extensions.iter().map(|x| format!(".{x}")))
            .collect()
    };
    let all = extensions(|_| true);
    let named = |text: &str| -> BTreeSet<String> {
        all.iter()
            .filter(|x| {
                text.match_indices(x.as_str()).any(|(i, _)| {
                    !text[i + x.len()..].starts_with(|c: char| c.is_ascii_alphanumeric())
                })
            })
            .cloned()
            .collect()
    };
    let read: BTreeSet<String> = extensions(Format::can_read).into_iter().collect();
    let written: BTreeSet<String> = extensions(Format::can_write).into_iter().collect();
    for (args, name) in [
        (&["convert", "--help"][..], "<IN>"),
        (&["info", "--help"][..], "<SCENE>"),
        (&["render", "--help"][..], "<SCENE>"),
    ] {
        let text = help(args);
        assert_eq!(named(&paragraph(&text, name)), read, "{args:?} {name}");
    }
    let text = help(&["convert", "--help"]);
    assert_eq!(named(&paragraph(&text, "<OUT>")), written, "convert <OUT>");
}
