//! Hover: a keyword's syntax and meaning from docs/language.md, a
//! diagnostic code's page (`--explain`'s text), a named object's bounds
//! and counts, a surface's or macro's definition.
//!
//! docs/language.md is embedded (`include_str!`) and read through its
//! keyword index (`| \`kw\` | [label](#anchor) … |`): the hover shows the
//! keyword's productions from "Grammar at a glance" and, from each linked
//! section, the table rows about it (or the section's first paragraph).

use std::sync::OnceLock;

use lsp_types::{Hover, HoverContents, MarkupContent, MarkupKind};

use crate::lint::analysis::Analysis as SceneAnalysis;
use crate::lint::output::explain;
use crate::scene::geometry::NodeKind;
use crate::scene::{NodeId, Scene};
use crate::syntax::token::Keyword;

use super::diagnostics::Analysis;
use super::symbols::{NameKind, Written};

/// The language reference, as the binary ships it.
pub const LANGUAGE_MD: &str = include_str!("../../docs/language.md");

/// The most a keyword hover shows of a section, in lines.
const SECTION_LINES: usize = 14;

pub fn markdown(text: String) -> Hover {
    Hover {
        contents: HoverContents::Markup(MarkupContent {
            kind: MarkupKind::Markdown,
            value: text,
        }),
        range: None,
    }
}

/// The hover text of a keyword, from docs/language.md.
pub fn keyword_doc(word: &str) -> Option<String> {
    Keyword::from_word(word.as_bytes())?;
    let mut out = format!("**`{word}`** (keyword)\n");
    let productions = grammar_productions(word);
    if !productions.is_empty() {
        out.push_str("\n```\n");
        out.push_str(&productions.join("\n"));
        out.push_str("\n```\n");
    }
    for (label, anchor) in index_entries(word) {
        let section = section_text(anchor, word);
        if !section.is_empty() {
            out.push_str(&format!(
                "\n*{label}* (`#{anchor}` in docs/language.md)\n\n{section}\n"
            ));
        }
    }
    Some(out)
}

/// The sections the keyword index links for `word`: (label, anchor).
fn index_entries(word: &str) -> Vec<(&'static str, &'static str)> {
    let start = format!("| `{word}` |");
    // The tables before the index have rows that start the same way.
    let index = LANGUAGE_MD
        .find("## Keyword index")
        .map_or("", |at| &LANGUAGE_MD[at..]);
    let Some(line) = index.lines().find(|l| l.starts_with(&start)) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut rest = &line[start.len()..];
    while let Some(open) = rest.find('[') {
        let Some(close) = rest[open..].find("](#") else {
            break;
        };
        let label = &rest[open + 1..open + close];
        let after = &rest[open + close + 3..];
        let Some(end) = after.find(')') else { break };
        out.push((label, &after[..end]));
        rest = &after[end..];
    }
    out
}

/// The code block of docs/language.md's "Grammar at a glance", found
/// once.
pub fn grammar() -> Option<&'static str> {
    static GRAMMAR: OnceLock<Option<&'static str>> = OnceLock::new();
    *GRAMMAR.get_or_init(|| {
        let start = LANGUAGE_MD.find("## Grammar at a glance")?;
        let block = &LANGUAGE_MD[start..];
        let block = &block[block.find("```\n")? + 4..];
        Some(&block[..block.find("```")?])
    })
}

/// The productions of "Grammar at a glance" that mention `"word"`.
fn grammar_productions(word: &str) -> Vec<String> {
    let Some(block) = grammar() else {
        return Vec::new();
    };
    let quoted = format!("\"{word}\"");
    let mut out = Vec::new();
    let mut current = String::new();
    for line in block.lines() {
        if !current.is_empty() || line.contains(" = ") {
            current.push_str(line);
            current.push('\n');
        }
        if line.trim_end().ends_with(';') {
            out.extend(alternatives_with(&current, &quoted));
            current.clear();
        }
    }
    out
}

/// The lines of a production that mention `quoted`, each with the
/// production's name: `primitive = "sphere" [ surface ] number vec`.
fn alternatives_with(production: &str, quoted: &str) -> Vec<String> {
    let Some((name, _)) = production.split_once(" = ") else {
        return Vec::new();
    };
    production
        .lines()
        .filter(|l| l.contains(quoted))
        .map(|l| {
            let body = l.split_once(" = ").map_or(l, |(_, b)| b).trim();
            let body = body.strip_prefix('|').unwrap_or(body).trim();
            format!(
                "{} = {}",
                name.trim(),
                body.trim_end_matches(';').trim_end()
            )
        })
        .collect()
}

/// From the section at `anchor`: the header and rows of its tables that
/// are about `word`, or else its first paragraph.
fn section_text(anchor: &str, word: &str) -> String {
    let marker = format!("<a id=\"{anchor}\"></a>");
    let Some(at) = LANGUAGE_MD.find(&marker) else {
        return String::new();
    };
    let body = &LANGUAGE_MD[at + marker.len()..];
    let lines: Vec<&str> = body
        .lines()
        .skip_while(|l| l.trim().is_empty() || l.starts_with('#'))
        .take_while(|l| !l.starts_with("<a id=") && !l.starts_with('#'))
        .collect();
    let code = format!("`{word}`");
    let mut out: Vec<&str> = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let first_cell = line.split('|').nth(1).unwrap_or("");
        if line.starts_with('|') && first_cell.contains(&code) {
            // The table's header: the first row of its block.
            let top = lines[..i]
                .iter()
                .rposition(|l| !l.starts_with('|'))
                .map_or(0, |p| p + 1);
            if out.is_empty() && top + 1 < i {
                out.push(lines[top]);
                out.push(lines[top + 1]);
            }
            out.push(line);
        }
    }
    if out.is_empty() {
        out = lines
            .iter()
            .take_while(|l| !l.trim().is_empty())
            .take(SECTION_LINES)
            .copied()
            .collect();
    }
    out.truncate(SECTION_LINES);
    out.join("\n")
}

/// The page of a diagnostic code or rule (`RS101`), as `--explain` has it.
pub fn code_doc(word: &str) -> Option<String> {
    let looks_like_code =
        word.len() == 5 && word.starts_with("RS") && word[2..].bytes().all(|b| b.is_ascii_digit());
    if !looks_like_code {
        return None;
    }
    explain(word)
}

/// Hover text for a name written at the cursor.
pub fn name_doc(analysis: &Analysis, written: &Written) -> String {
    let index = analysis.index();
    let name = index.name(written.name);
    let uses = index
        .uses
        .iter()
        .filter(|u| u.kind == written.kind && u.name == written.name)
        .count();
    let mut out = format!("**{} `{name}`**", written.kind.as_str());
    if let (NameKind::Object, Some(scene)) = (written.kind, &analysis.scene) {
        if let Some(text) = object_doc(scene, name, written.unit_start) {
            out.push_str(&text);
        }
    }
    let (noun, verb) = match written.kind {
        NameKind::Macro => ("call", "expanded"),
        NameKind::Object => ("instance", "written"),
        _ => ("use", "written"),
    };
    let plural = if uses == 1 { "" } else { "s" };
    out.push_str(&format!("\n\n{uses} {noun}{plural} {verb} in this scene"));
    if let Some(d) = index
        .definitions
        .iter()
        .find(|d| d.written.kind == written.kind && d.written.name == written.name)
    {
        let file = analysis.unit.map.files.get(d.item.file.0 as usize);
        if let Some(text) =
            file.and_then(|f| f.text.get(d.item.start as usize..d.item.end as usize))
        {
            let first: String = text
                .lines()
                .next()
                .unwrap_or("")
                .chars()
                .take(120)
                .collect();
            out.push_str(&format!("\n\n```rayshade\n{first}\n```"));
        }
    }
    out
}

/// Bounds and counts of the named object `name` in effect at unit
/// offset `at` (the last definition before it, or the first one).
fn object_doc(scene: &Scene, name: &str, at: u32) -> Option<String> {
    let objects = scene.objects.iter().filter(|o| &*o.name == name);
    let object = objects
        .clone()
        .rfind(|o| o.name_span.start <= at)
        .or_else(|| objects.clone().next())?;
    let root = object.root;
    let kind = scene.nodes.get(root.0 as usize)?.kind.name();
    let counts = count(scene, root);
    let mut out = format!(" ({kind})\n\n");
    out.push_str(&format!(
        "{} primitive{} written, {} object instance{}; {} primitive{} with instances expanded",
        counts.primitives,
        if counts.primitives == 1 { "" } else { "s" },
        counts.instances,
        if counts.instances == 1 { "" } else { "s" },
        counts.expanded,
        if counts.expanded == 1 { "" } else { "s" },
    ));
    let mut analysis = SceneAnalysis::new(scene);
    match analysis.bounds(root) {
        Some(b) if b.is_finite() && !b.is_empty() => {
            let v = |p: glam::DVec3| format!("{:.4} {:.4} {:.4}", p.x, p.y, p.z);
            out.push_str(&format!(
                "\n\nbounds (own transforms applied): min `{}`, max `{}`; size `{}`",
                v(b.min),
                v(b.max),
                v(b.size())
            ));
        }
        _ => {
            out.push_str("\n\nbounds: unbounded or unknown (a plane, a height field, or animated)")
        }
    }
    Some(out)
}

#[derive(Default)]
struct Counts {
    primitives: u64,
    instances: u64,
    expanded: u64,
}

/// Counts the primitives and instances under a node, without recursion
/// (deep trees), expanding instances with a multiplier.
fn count(scene: &Scene, root: NodeId) -> Counts {
    let mut counts = Counts::default();
    let mut stack: Vec<(NodeId, u64, bool)> = vec![(root, 1, true)];
    // Instances nest at most this deep in expansion (a cycle cannot be
    // written: a name is defined before use, but stay safe).
    let mut steps = 0usize;
    while let Some((id, times, written)) = stack.pop() {
        steps += 1;
        if steps > 50_000_000 {
            break;
        }
        let Some(node) = scene.nodes.get(id.0 as usize) else {
            continue;
        };
        match &node.kind {
            NodeKind::Aggregate(a) => {
                stack.extend(a.children.iter().map(|&c| (c, times, written)));
            }
            NodeKind::Instance { object } => {
                if written {
                    counts.instances += 1;
                }
                if let Some(o) = scene.objects.get(object.0 as usize) {
                    stack.push((o.root, times, false));
                }
            }
            _ => {
                if written {
                    counts.primitives += 1;
                }
                counts.expanded = counts.expanded.saturating_add(times);
            }
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keyword_hover_has_grammar_and_table_row() {
        let doc = keyword_doc("sphere").unwrap();
        assert!(
            doc.contains("primitive = \"sphere\" [ surface ] number vec\n"),
            "{doc}"
        );
        assert!(
            doc.contains("| `sphere` | `radius centre` | yes |"),
            "{doc}"
        );
        let doc = keyword_doc("eyep").unwrap();
        assert!(doc.contains("the eye position"), "{doc}");
        assert!(keyword_doc("spheres").is_none());
    }

    #[test]
    fn every_keyword_has_some_documentation() {
        for k in Keyword::ALL {
            let doc = keyword_doc(k.as_str()).unwrap();
            assert!(
                doc.lines().count() > 2,
                "no text for `{}`: {doc}",
                k.as_str()
            );
        }
    }

    #[test]
    fn code_pages() {
        assert!(code_doc("RS101").unwrap().contains("unclosed-csg-operand"));
        assert!(code_doc("RS012").is_some());
        assert!(code_doc("sphere").is_none());
    }
}
