//! ## What it does
//! Finds `//` comments in files read with the C preprocessor.
//!
//! ## Why is this bad?
//! Rayshade itself only knows `/* … */` comments. A `//` comment works only
//! because a modern cpp strips it; without preprocessing (`-u`), or with a
//! traditional cpp, the line is a syntax error (docs/language.md#comments). Without
//! cpp the front end already reports it as an error (`RS005`).
//!
//! ## Example
//! ```text
//! sphere 1 0 0 0   // the ball
//! ```
//! Use instead: `sphere 1 0 0 0   /* the ball */`.
//!
//! ## Fix safety
//! The fix turns the comment into `/* … */` (unless its text contains
//! `*/`). It is safe.

use crate::diagnostic::counted;
use crate::diagnostic::Applicability;
use crate::lint::code;
use crate::lint::context::Checker;

const MAX_REPORTS: usize = 20;

pub(crate) fn scene(cx: &mut Checker) {
    if !cx.settings.cpp {
        return;
    }
    let comments: Vec<_> = cx
        .scene
        .comments
        .iter()
        .copied()
        .filter(|&s| cx.text(s).starts_with("//"))
        .collect();
    for (i, span) in comments.iter().copied().enumerate() {
        if i >= MAX_REPORTS {
            let d = cx
                .diag(
                    code::SLASH_COMMENT,
                    counted(comments.len() - MAX_REPORTS, "more `//` comment"),
                    span,
                    "the next one",
                )
                .with_help("write `/* … */` comments");
            cx.push(d);
            break;
        }
        let text = cx.text(span);
        let body = text[2..].trim_end_matches('\r').trim();
        let mut d = cx
            .diag(
                code::SLASH_COMMENT,
                "`//` comments only work through the C preprocessor",
                span,
                "`//` comment",
            )
            .with_help(
                "rayshade itself only knows `/* … */`; without cpp (`-u`) this is a syntax error",
            );
        if !body.contains("*/") {
            let replacement = if body.is_empty() {
                "/* */".to_string()
            } else {
                format!("/* {body} */")
            };
            let keep_cr = text.ends_with('\r');
            let span = if keep_cr {
                crate::span::Span::new(span.start, span.end - 1)
            } else {
                span
            };
            if let Some(fix) = cx.fix(
                "Write it as a `/* … */` comment",
                Applicability::Safe,
                vec![cx.edit(span, replacement)],
            ) {
                d = d.with_fix(fix);
            }
        }
        cx.push(d);
    }
}
