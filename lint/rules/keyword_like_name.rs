//! ## What it does
//! Finds surface, object and variable names that look like a keyword or a
//! predefined symbol: a keyword with other capitals (`Sphere`), a spelling
//! from the documentation that the program does not know (`samples`,
//! `rotd`), or a predefined constant or function (`pi`, `time`, `sin`) used
//! as a surface or object name.
//!
//! ## Why is this bad?
//! Case matters and keywords are lower case (docs/language.md#characters): `Sphere`
//! is a name, not the primitive. The quick reference's `samples` and
//! `rotd` do not exist (docs/language.md#predefined-names, docs/language.md#sample). Surface, object and variable names live
//! in separate namespaces (docs/language.md#namespaces), so `surface pi …` is legal, but a reader
//! of `(pi)` or `object time` is easily misled.
//!
//! ## Example
//! ```text
//! surface Sphere diffuse 1 0 0
//! surface pi diffuse 0 0 1
//! ```
//!
//! ## What to do
//! Rename it to something that does not look like a keyword or a
//! predefined name (`red-sphere`, `radius`).
//!
//! ## Fix safety
//! No fix.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::span::Span;
use crate::syntax::token::Keyword;

/// Spellings the documentation uses that the program does not know.
const DOC_ONLY: &[(&str, &str)] = &[
    ("samples", "the keyword is `sample`"),
    ("rotd", "the radians-to-degrees constant is `rtod`"),
];

fn why(name: &str, namespace: &str) -> Option<String> {
    let lower = name.to_ascii_lowercase();
    if lower != name && Keyword::from_word(lower.as_bytes()).is_some() {
        return Some(format!(
            "`{name}` differs from the keyword `{lower}` only in case; keywords are lower case"
        ));
    }
    if let Some((_, hint)) = DOC_ONLY.iter().find(|(w, _)| *w == name) {
        return Some(format!("`{name}` is not a keyword: {hint}"));
    }
    if namespace != "variable" && crate::names::is_predefined(name) {
        return Some(format!(
            "`{name}` is also a predefined symbol (inside parentheses it means that, not this {namespace})"
        ));
    }
    None
}

pub(crate) fn scene(cx: &mut Checker) {
    let mut found: Vec<(Span, String, String)> = Vec::new();
    for s in &cx.scene.surfaces {
        if let Some(name) = &s.name {
            if let Some(w) = why(name, "surface") {
                found.push((
                    s.span,
                    format!("surface name `{name}` looks like a keyword"),
                    w,
                ));
            }
        }
    }
    for o in &cx.scene.objects {
        if let Some(w) = why(&o.name, "object") {
            found.push((
                o.name_span,
                format!("object name `{}` looks like a keyword", o.name),
                w,
            ));
        }
    }
    for v in &cx.scene.variables {
        if let Some(w) = why(&v.name, "variable") {
            found.push((
                v.span,
                format!("variable name `{}` looks like a keyword", v.name),
                w,
            ));
        }
    }
    for (span, message, label) in found {
        let d = cx
            .diag(code::KEYWORD_LIKE_NAME, message, span, label)
            .with_help(
                "choose a name that cannot be mistaken for a keyword or a predefined symbol",
            );
        cx.push(d);
    }
}
