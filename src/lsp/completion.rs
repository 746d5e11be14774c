//! Completion: the keywords (the parser's table), with a snippet of each
//! one's arguments made from docs/language.md's grammar, and the surface
//! and object names defined before the cursor.

use std::sync::OnceLock;

use lsp_types::{CompletionItem, CompletionItemKind, InsertTextFormat};

use crate::syntax::token::Keyword;

use super::diagnostics::Analysis;
use super::hover::grammar;
use super::symbols::{file_ids, unit_offset, NameKind};

/// Keywords after which a surface name may come.
const BEFORE_SURFACE: &[&str] = &[
    "sphere",
    "box",
    "torus",
    "blob",
    "cylinder",
    "cone",
    "disc",
    "plane",
    "triangle",
    "triangleuv",
    "poly",
    "polygon",
    "applysurf",
    "checker",
    "textsurf",
    "blotch",
    "stripe",
];

/// What to offer at a cursor whose line reads `line_before` up to it.
pub fn complete(
    analysis: Option<&Analysis>,
    path: &std::path::Path,
    offset: u32,
    line_before: &str,
    snippets: bool,
) -> Vec<CompletionItem> {
    let mut words = line_before.split_whitespace().rev();
    let typing = !line_before.ends_with(char::is_whitespace);
    if typing {
        words.next();
    }
    let previous = words.next().unwrap_or("");
    let mut items = Vec::new();
    if let Some(analysis) = analysis {
        let index = analysis.index();
        let map = &analysis.unit.map;
        let before = unit_offset(map, &file_ids(map, path), offset);
        let mut names = |kind: NameKind, rank: &str| {
            for name in index.defined_before(kind, before) {
                items.push(CompletionItem {
                    label: name.to_string(),
                    kind: Some(match kind {
                        NameKind::Surface => CompletionItemKind::STRUCT,
                        _ => CompletionItemKind::CLASS,
                    }),
                    detail: Some(kind.as_str().to_string()),
                    sort_text: Some(format!("{rank}{name}")),
                    ..CompletionItem::default()
                });
            }
        };
        match previous {
            "object" => {
                names(NameKind::Object, "0");
                names(NameKind::Surface, "1");
            }
            p if BEFORE_SURFACE.contains(&p) => names(NameKind::Surface, "0"),
            _ => {
                names(NameKind::Surface, "2");
                names(NameKind::Object, "2");
            }
        }
    }
    let rank = if previous == "object" || BEFORE_SURFACE.contains(&previous) {
        "3"
    } else {
        "1"
    };
    for (k, (detail, snippet)) in Keyword::ALL.iter().zip(keyword_arguments()) {
        let word = k.as_str();
        let snippet = snippet.clone().filter(|_| snippets);
        items.push(CompletionItem {
            label: word.to_string(),
            kind: Some(CompletionItemKind::KEYWORD),
            detail: detail.clone(),
            sort_text: Some(format!("{rank}{word}")),
            insert_text_format: snippet.as_ref().map(|_| InsertTextFormat::SNIPPET),
            insert_text: snippet,
            ..CompletionItem::default()
        });
    }
    items
}

/// The argument line and the snippet of each keyword of
/// [`Keyword::ALL`], in its order: read from the grammar once, not on
/// every completion.
fn keyword_arguments() -> &'static [(Option<String>, Option<String>)] {
    static ARGUMENTS: OnceLock<Vec<(Option<String>, Option<String>)>> = OnceLock::new();
    ARGUMENTS.get_or_init(|| {
        Keyword::ALL
            .iter()
            .map(|k| (argument_line(k.as_str()), snippet(k.as_str())))
            .collect()
    })
}

/// The words after `"word"` in its first production of "Grammar at a
/// glance", up to the end of its alternative.
fn argument_words(word: &str) -> Option<Vec<&'static str>> {
    let block = grammar()?;
    let quoted = format!("\"{word}\"");
    let at = block.find(&quoted)?;
    let mut out = Vec::new();
    let mut depth = 0i32;
    for w in block[at + quoted.len()..].split_whitespace() {
        match w {
            "[" | "{" | "(" => depth += 1,
            "]" | "}" | ")" if depth == 0 => break,
            "]" | "}" | ")" => depth -= 1,
            "|" | ";" if depth == 0 => break,
            _ => {}
        }
        out.push(w);
        if w.ends_with(';') && depth == 0 {
            out.pop();
            out.push(w.trim_end_matches(';'));
            break;
        }
    }
    Some(out)
}

/// The arguments as the grammar writes them: `[ surface ] number vec`.
fn argument_line(word: &str) -> Option<String> {
    let words = argument_words(word)?;
    (!words.is_empty()).then(|| format!("{word} {}", words.join(" ")))
}

/// A snippet of the keyword and its required arguments: a vector is
/// three placeholders, optional and repeated parts are left out, and a
/// choice of words is a choice placeholder.
pub fn snippet(word: &str) -> Option<String> {
    let words = argument_words(word)?;
    let mut out = word.to_string();
    let mut n = 0;
    let mut depth = 0;
    let mut choice: Option<Vec<String>> = None;
    let next = |label: &str, n: &mut usize, out: &mut String| {
        *n += 1;
        out.push_str(&format!(" ${{{n}:{label}}}"));
    };
    for w in words {
        match w {
            "(" if depth == 0 && choice.is_none() => choice = Some(Vec::new()),
            ")" if choice.is_some() => {
                let options = choice.take().unwrap_or_default();
                if !options.is_empty() {
                    n += 1;
                    out.push_str(&format!(" ${{{n}|{}|}}", options.join(",")));
                }
            }
            "[" | "{" => depth += 1,
            "]" | "}" => depth -= 1,
            _ if depth > 0 => {}
            "|" => {}
            w if choice.is_some() => {
                if let Some(options) = choice.as_mut() {
                    options.push(w.trim_matches('"').to_string());
                }
            }
            "vec" => {
                for axis in ["x", "y", "z"] {
                    next(axis, &mut n, &mut out);
                }
            }
            w if w.starts_with('"') => out.push_str(&format!(" {}", w.trim_matches('"'))),
            w => next(w, &mut n, &mut out),
        }
    }
    if n == 0 {
        return None;
    }
    out.push_str("$0");
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snippets_follow_the_grammar() {
        assert_eq!(
            snippet("sphere").as_deref(),
            Some("sphere ${1:number} ${2:x} ${3:y} ${4:z}$0")
        );
        assert_eq!(
            snippet("grid").as_deref(),
            Some("grid ${1:integer} ${2:integer} ${3:integer}$0")
        );
        assert_eq!(
            snippet("filter").as_deref(),
            Some("filter ${1|box,gauss|}$0")
        );
        assert_eq!(snippet("end"), None);
        assert_eq!(
            argument_line("sphere").as_deref(),
            Some("sphere [ surface ] number vec")
        );
    }
}
