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
