//! Generated documentation is up to date.

use crate::common::{blessing, root};

#[test]
fn diagnostics_md_is_up_to_date() {
    let path = root().join("docs/diagnostics.md");
    let expected = rayshade::diagnostic::docs::diagnostics_markdown();
    if blessing() {
        std::fs::write(&path, &expected).expect("write docs/diagnostics.md");
        return;
    }
    let actual = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        actual == expected,
        "docs/diagnostics.md is stale: run `RAYSHADE_BLESS=1 cargo test docs`"
    );
}

#[test]
fn every_code_is_documented() {
    let text = rayshade::diagnostic::docs::diagnostics_markdown();
    for code in rayshade::diagnostic::codes::ALL {
        assert!(
            text.contains(code.code) && text.contains(code.name),
            "{}",
            code.code
        );
    }
}

/// The rows of the Markdown tables in `## {section}` of `text` (up to the
/// next `## `).
fn table_rows<'a>(text: &'a str, section: &str) -> Vec<&'a str> {
    let heading = format!("## {section}");
    let start = text
        .lines()
        .position(|l| l.trim_end() == heading)
        .unwrap_or_else(|| panic!("docs/export.md has no `{heading}`"));
    text.lines()
        .skip(start + 1)
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with('|') && !l.starts_with("|---"))
        .collect()
}

/// The `RSnnn` codes named in `line`.
fn codes_in(line: &str) -> Vec<&str> {
    line.match_indices("RS")
        .filter_map(|(i, _)| line.get(i..i + 5))
        .filter(|c| c[2..].bytes().all(|b| b.is_ascii_digit()))
        .collect()
}

/// Every `.rs` file under `dir`, read.
fn sources(dir: &std::path::Path, out: &mut String) {
    for e in std::fs::read_dir(dir).expect("source folder").flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push_str(&std::fs::read_to_string(&p).unwrap_or_default());
        }
    }
}

#[test]
fn export_md_says_what_the_exporter_does() {
    let text = std::fs::read_to_string(root().join("docs/export.md")).expect("docs/export.md");
    let all = rayshade::diagnostic::codes::ALL;
    // Every code it names exists (lint's among them).
    for line in text.lines() {
        for code in codes_in(line) {
            assert!(
                rayshade::lint::find_code(code).is_some(),
                "docs/export.md names {code}, which does not exist: {line}"
            );
        }
    }
    // Its diagnostics table lists every export code (RS900–RS949) with
    // its name and severity.
    let rows = table_rows(&text, "Diagnostics");
    for c in all.iter().filter(|c| ("RS900".."RS950").contains(&c.code)) {
        let row = rows
            .iter()
            .find(|r| r.starts_with(&format!("| {} |", c.code)));
        let row = row.unwrap_or_else(|| panic!("{} is not in docs/export.md's table", c.code));
        let severity = format!("{:?}", c.severity).to_lowercase();
        assert!(
            row.contains(&format!("| {} |", c.name)) && row.contains(&severity),
            "{} {} {severity}: {row}",
            c.code,
            c.name
        );
    }
    // The mapping tables quote each approximation's diagnostic as
    // `RSnnn "words of its message"`: the words are in the exporter's
    // sources, so a changed message changes the table.
    let mut code = String::new();
    for dir in ["converters", "src/proc", "src/render/texture"] {
        sources(&root().join(dir), &mut code);
    }
    let mut quoted = 0;
    for section in ["Lights", "Materials"] {
        for row in table_rows(&text, section) {
            for (i, part) in row.split('"').enumerate() {
                if i % 2 == 1 {
                    quoted += 1;
                    assert!(
                        code.contains(part),
                        "docs/export.md, {section}: \"{part}\" is in no message of the exporter: {row}"
                    );
                }
            }
        }
    }
    assert!(
        quoted >= 10,
        "{quoted} quoted diagnostics in the mapping tables"
    );
}

// The benches' writer of docs/benchmarks.md: its markers and digest.
#[allow(dead_code)]
#[path = "benches/common/report.rs"]
mod bench_report;

/// The `[[bench]]` names of Cargo.toml and their sources.
fn benches() -> Vec<(String, String)> {
    let toml = std::fs::read_to_string(root().join("Cargo.toml")).expect("Cargo.toml");
    let mut out = Vec::new();
    for part in toml.split("[[bench]]").skip(1) {
        let field = |key: &str| {
            part.lines()
                .find_map(|l| {
                    l.strip_prefix(key)?
                        .trim()
                        .strip_prefix('=')?
                        .trim()
                        .strip_prefix('"')?
                        .strip_suffix('"')
                })
                .map(str::to_string)
        };
        let (Some(name), Some(path)) = (field("name"), field("path")) else {
            panic!("a [[bench]] without a name or a path: {part}");
        };
        let source = std::fs::read_to_string(root().join(&path)).expect("a bench's source");
        out.push((name, source));
    }
    out
}

/// Every figure in docs/benchmarks.md comes from a bench run: each
/// generated section belongs to a bench that writes it, names the command,
/// the machine, its load and the commit, and is as the bench wrote it (its
/// digest); every bench has its sections; no table outside them quotes
/// timings or memory by hand.
#[test]
fn benchmarks_md_is_generated_by_the_benches() {
    let text =
        std::fs::read_to_string(root().join("docs/benchmarks.md")).expect("docs/benchmarks.md");
    let benches = benches();
    assert!(
        benches.len() >= 7,
        "{} benches in Cargo.toml",
        benches.len()
    );
    let mut outside = String::new();
    let mut sections = Vec::new();
    let mut rest = text.as_str();
    // Markers are whole lines (the introduction may name them in prose).
    let at_line_start = |s: &str| {
        if s.starts_with("<!-- bench:") {
            Some(0)
        } else {
            s.find("\n<!-- bench:").map(|i| i + 1)
        }
    };
    while let Some(at) = at_line_start(rest) {
        outside.push_str(&rest[..at]);
        let marker = &rest[at..];
        let name = marker["<!-- bench:".len()..]
            .split(':')
            .next()
            .expect("a section name");
        let line_end = marker.find('\n').expect("the begin marker's line");
        let begin = &marker[..line_end];
        assert!(
            begin.starts_with(&bench_report::begin_marker(name)),
            "not a begin marker: {begin}"
        );
        let digest = begin
            .split("digest=")
            .nth(1)
            .and_then(|d| d.strip_suffix(" -->"))
            .unwrap_or_else(|| {
                panic!(
                    "section `{name}` has no digest: regenerate it with its bench's --write-docs"
                )
            });
        let end = bench_report::end_marker(name);
        let body_len = marker[line_end + 1..]
            .find(&end)
            .unwrap_or_else(|| panic!("section `{name}` has no `{end}`"));
        let body = &marker[line_end + 1..line_end + 1 + body_len];
        assert_eq!(
            bench_report::digest(body),
            digest,
            "section `{name}` was edited by hand: regenerate it with its bench's --write-docs"
        );
        // Its bench: the command it names, and that bench writes it.
        let command = body
            .lines()
            .find_map(|l| l.strip_prefix("_Generated by `"))
            .and_then(|l| l.split('`').next())
            .unwrap_or_else(|| panic!("section `{name}` names no command"));
        let bench = command
            .strip_prefix("cargo bench --bench ")
            .and_then(|c| c.split_whitespace().next())
            .unwrap_or_else(|| panic!("section `{name}`: `{command}` is not a bench"));
        let source = benches
            .iter()
            .find(|(b, _)| b == bench)
            .map(|(_, s)| s)
            .unwrap_or_else(|| panic!("section `{name}`: no bench `{bench}` in Cargo.toml"));
        assert!(
            source.contains(&format!("Report::start(\"{name}\"")),
            "section `{name}`: tests/benches/{bench}.rs does not write it"
        );
        assert!(
            command.contains(bench_report::WRITE_FLAG),
            "section `{name}`: `{command}` cannot have written it"
        );
        // The machine, its load, the date and the commit.
        let machine = body
            .lines()
            .find(|l| l.starts_with("- **Machine**: "))
            .unwrap_or_else(|| panic!("section `{name}` has no machine line"));
        assert!(
            machine.contains(" cores); load average ")
                && machine.contains(" at the start, ")
                && machine.contains(" at the end."),
            "section `{name}`: {machine}"
        );
        let when = body
            .lines()
            .find_map(|l| l.strip_prefix("- **When**: "))
            .unwrap_or_else(|| panic!("section `{name}` has no date and commit"));
        let commit = when.split('`').nth(1).unwrap_or("");
        let hash = commit.strip_suffix("+dirty").unwrap_or(commit);
        assert!(
            when.contains(" UTC, commit `")
                && hash.len() >= 7
                && hash.bytes().all(|b| b.is_ascii_hexdigit()),
            "section `{name}`: {when}"
        );
        assert!(
            body.lines()
                .any(|l| l.starts_with("| measurement | ours |")),
            "section `{name}` has no table"
        );
        sections.push(name.to_string());
        rest = &marker[line_end + 1 + body_len + end.len()..];
    }
    outside.push_str(rest);
    // Every section a bench writes is in the doc.
    for (bench, source) in &benches {
        let written: Vec<&str> = source
            .split("Report::start(\"")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .collect();
        assert!(!written.is_empty(), "bench `{bench}` writes no section");
        for name in written {
            assert!(
                sections.iter().any(|s| s == name),
                "docs/benchmarks.md has no section `{name}` (bench `{bench}`)"
            );
        }
    }
    // Tables outside the sections hold no hand-copied figures.
    for row in outside.lines().filter(|l| l.starts_with('|')) {
        let figure = row.split(['|', ' ', '(', ')', ',']).any(|w| {
            [w.strip_suffix("ms"), w.strip_suffix('s')]
                .into_iter()
                .flatten()
                .any(|n| n.starts_with(|c: char| c.is_ascii_digit()) && n.parse::<f64>().is_ok())
        }) || [" s |", " ms ", " MiB", "MB/s"]
            .iter()
            .any(|u| row.contains(u));
        assert!(
            !figure,
            "docs/benchmarks.md: a table outside the generated sections quotes a figure: {row}"
        );
    }
}
