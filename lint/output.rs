//! Machine formats of lint results besides the JSON of
//! [`crate::diagnostic::render::json_diagnostics`]: SARIF 2.1.0 (for code
//! scanning tools) and GitHub Actions workflow commands.

use serde_json::{json, Value};

use super::{find_rule, RULES};
use crate::diagnostic::render::{JsonDiagnostic, JsonLocation};
use crate::diagnostic::{codes, Severity};

/// The SARIF level of a severity.
fn level(severity: &str) -> &'static str {
    match Severity::parse(severity) {
        Some(Severity::Error) => "error",
        Some(Severity::Warning) => "warning",
        Some(Severity::Info) => "note",
        _ => "none",
    }
}

/// A file name as a SARIF URI: relative names stay relative (to the
/// working directory, `%SRCROOT%`), absolute ones become `file://` URIs.
fn uri(name: &str) -> String {
    let s = name.replace('\\', "/");
    let escaped: String = s
        .chars()
        .flat_map(|c| match c {
            ' ' => "%20".chars().collect::<Vec<_>>(),
            '#' => "%23".chars().collect(),
            '?' => "%3F".chars().collect(),
            c => vec![c],
        })
        .collect();
    if escaped.starts_with('/') {
        format!("file://{escaped}")
    } else {
        escaped
    }
}

fn region(l: &JsonLocation) -> Option<Value> {
    let (line, column) = (l.line?, l.column?);
    let mut r = json!({ "startLine": line, "startColumn": column });
    if let (Some(el), Some(ec)) = (l.end_line, l.end_column) {
        r["endLine"] = json!(el);
        r["endColumn"] = json!(ec);
    }
    Some(r)
}

fn physical(l: &JsonLocation) -> Option<Value> {
    let file = l.file.as_ref()?;
    let mut p = json!({ "artifactLocation": { "uri": uri(file), "uriBaseId": "%SRCROOT%" } });
    if let Some(r) = region(l) {
        p["region"] = r;
    }
    Some(p)
}

/// The `rules` array of the tool: every lint rule and front-end code, so
/// that results can refer to them by index.
fn rule_descriptors() -> (Vec<Value>, Vec<&'static str>) {
    let mut ids = Vec::new();
    let mut out = Vec::new();
    for c in codes::ALL {
        ids.push(c.code);
        let page = crate::diagnostic::docs::page(c);
        out.push(json!({
            "id": c.code,
            "name": c.name,
            "shortDescription": { "text": c.summary },
            "fullDescription": { "text": section(&page, "What it means") },
            "help": { "text": page, "markdown": page },
            "helpUri": doc_uri(&format!(
                "docs/diagnostics.md#{}",
                crate::diagnostic::docs::anchor(c)
            )),
            "defaultConfiguration": { "level": level(c.severity.as_str()) },
            "properties": { "tags": ["front-end"] },
        }));
    }
    for r in RULES {
        let c = &r.code;
        ids.push(c.code);
        let doc = r.doc();
        out.push(json!({
            "id": c.code,
            "name": c.name,
            "shortDescription": { "text": c.summary },
            "fullDescription": { "text": section(&doc, "What it does") },
            "help": { "text": doc, "markdown": doc },
            "helpUri": doc_uri(&format!("docs/rules/{}.md", c.code)),
            "defaultConfiguration": {
                "level": level(c.severity.as_str()),
                "enabled": r.status == super::Status::Stable,
            },
            "properties": {
                "tags": [super::docs::group_of(c.code)],
                "status": r.status.as_str(),
                "fix": r.fix.as_str(),
            },
        }));
    }
    (out, ids)
}

/// Where a file of this repository (`docs/rules/RS101.md`, `README.md`)
/// is published: under the package's `repository` URL when Cargo.toml
/// names one, else the path relative to the repository's root (which is
/// where SARIF viewers resolve a scanned repository's files).
pub fn doc_uri(path: &str) -> String {
    let repository = env!("CARGO_PKG_REPOSITORY").trim_end_matches('/');
    if repository.is_empty() {
        path.to_string()
    } else {
        format!("{repository}/blob/main/{path}")
    }
}

/// The text under a page's `## {heading}`, on one line.
fn section(doc: &str, heading: &str) -> String {
    let body = doc
        .split(&format!("## {heading}"))
        .nth(1)
        .unwrap_or(doc)
        .split("\n## ")
        .next()
        .unwrap_or("");
    body.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// One SARIF 2.1.0 log with one run holding every result.
pub fn sarif_log(results: &[JsonDiagnostic], version: &str) -> Value {
    let (rules, ids) = rule_descriptors();
    let list: Vec<Value> = results
        .iter()
        .map(|d| {
            let mut r = json!({
                "ruleId": d.code,
                "level": level(d.severity),
                "message": { "text": d.message },
            });
            if let Some(i) = ids.iter().position(|c| *c == d.code) {
                r["ruleIndex"] = json!(i);
            }
            if let Some(p) = physical(&d.location) {
                r["locations"] = json!([{ "physicalLocation": p }]);
            }
            let related: Vec<Value> = d
                .labels
                .iter()
                .skip(1)
                .filter_map(|l| {
                    let p = physical(&l.location)?;
                    Some(json!({
                        "physicalLocation": p,
                        "message": { "text": l.message.clone().unwrap_or_default() },
                    }))
                })
                .chain(d.notes.iter().filter_map(|n| {
                    let p = physical(&n.location)?;
                    Some(json!({ "physicalLocation": p, "message": { "text": n.message } }))
                }))
                .enumerate()
                .map(|(i, mut v)| {
                    v["id"] = json!(i);
                    v
                })
                .collect();
            if !related.is_empty() {
                r["relatedLocations"] = json!(related);
            }
            if let Some(f) = &d.fix {
                let changes: Vec<Value> = f
                    .edits
                    .iter()
                    .filter_map(|e| {
                        let file = e.location.file.as_ref()?;
                        Some(json!({
                            "artifactLocation": { "uri": uri(file), "uriBaseId": "%SRCROOT%" },
                            "replacements": [{
                                "deletedRegion": region(&e.location)?,
                                "insertedContent": { "text": e.replacement },
                            }],
                        }))
                    })
                    .collect();
                r["fixes"] = json!([{
                    "description": { "text": format!("{} ({})", f.title, f.applicability) },
                    "artifactChanges": changes,
                }]);
            }
            let mut props = json!({ "name": d.name });
            if let Some(h) = &d.help {
                props["help"] = json!(h);
            }
            r["properties"] = props;
            r
        })
        .collect();
    json!({
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{
            "tool": {
                "driver": {
                    "name": "rayshade",
                    "informationUri": doc_uri("README.md"),
                    "version": version,
                    "semanticVersion": version,
                    "rules": rules,
                }
            },
            "columnKind": "unicodeCodePoints",
            "results": list,
        }]
    })
}

/// GitHub Actions workflow commands, one line per diagnostic:
/// `::warning file=F,line=L,col=C,endLine=…,endColumn=…,title=RS101 (name)::message`.
pub fn github_lines(results: &[JsonDiagnostic]) -> String {
    let esc_data = |s: &str| {
        s.replace('%', "%25")
            .replace('\r', "%0D")
            .replace('\n', "%0A")
    };
    let esc_prop = |s: &str| esc_data(s).replace(':', "%3A").replace(',', "%2C");
    let mut out = String::new();
    for d in results {
        let kind = match Severity::parse(d.severity) {
            Some(Severity::Error) => "error",
            Some(Severity::Warning) => "warning",
            _ => "notice",
        };
        let mut props = Vec::new();
        if let Some(f) = &d.location.file {
            props.push(format!("file={}", esc_prop(f)));
        }
        if let Some(l) = d.location.line {
            props.push(format!("line={l}"));
        }
        if let Some(c) = d.location.column {
            props.push(format!("col={c}"));
        }
        if let Some(l) = d.location.end_line {
            props.push(format!("endLine={l}"));
        }
        if let Some(c) = d.location.end_column {
            props.push(format!("endColumn={c}"));
        }
        props.push(format!(
            "title={}",
            esc_prop(&format!("{} ({})", d.code, d.name))
        ));
        let mut message = d.message.clone();
        if let Some(h) = &d.help {
            message.push_str("\nhelp: ");
            message.push_str(h);
        }
        out.push_str(&format!(
            "::{kind} {}::{}\n",
            props.join(","),
            esc_data(&message)
        ));
    }
    out
}

/// The documentation `--explain` prints for a lint rule or front-end code.
pub fn explain(key: &str) -> Option<String> {
    if let Some(r) = find_rule(key) {
        // The page as in docs/rules/, without its "generated, do not edit"
        // comment, which is for the file, not for a reader at a terminal.
        let page = super::docs::rule_page(r);
        let text = page
            .lines()
            .filter(|l| !(l.starts_with("<!--") && l.ends_with("-->")))
            .collect::<Vec<_>>()
            .join("\n");
        return Some(text.replace("\n\n\n", "\n\n") + "\n");
    }
    let c = codes::find(key)?;
    Some(crate::diagnostic::docs::page(&c))
}
