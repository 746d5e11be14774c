//! ## What it does
//! Finds variables defined with `define` in the file being linted that no
//! later expression uses.
//!
//! ## Why is this bad?
//! A variable is only ever read inside parentheses, `(r)` (docs/language.md#number-positions): written bare, `sphere r 0 0 0` takes `r` for a surface name. An
//! unused variable is often the sign of such a slip, or of a value that was
//! meant to be used and was typed in again by hand.
//!
//! ## Example
//! ```text
//! define radius 2
//! sphere 1 0 0 0        /* meant `sphere (radius) 0 0 0` */
//! ```
//!
//! ## What to do
//! Use it in parentheses where it was meant, `sphere (radius) 0 0 0`, or
//! remove the `define`.
//!
//! ## Fix safety
//! No fix.

use std::collections::HashSet;

use crate::lint::code;
use crate::lint::context::Checker;
use crate::syntax::lexer::{LexOptions, Lexer};
use crate::syntax::token::TokenKind;

pub(crate) fn scene(cx: &mut Checker) {
    let scene = cx.scene;
    if scene.variables.is_empty() || scene.world.is_empty() {
        return;
    }
    let start = scene
        .variables
        .iter()
        .map(|v| v.span.end)
        .min()
        .unwrap_or(0) as usize;
    let text = &scene.source.text;
    let Some(rest) = text.get(start..) else {
        return;
    };
    let wanted: HashSet<&str> = scene.variables.iter().map(|v| &*v.name).collect();
    // Each identifier after the first definition, with its offset.
    let mut seen: Vec<(u32, &str)> = Vec::new();
    let mut lexer = Lexer::new(rest, LexOptions { cpp: true });
    loop {
        let t = lexer.next_token();
        match t.kind {
            TokenKind::Eof => break,
            TokenKind::Ident => {
                let word = rest.get(t.span.range()).unwrap_or("");
                if wanted.contains(word) {
                    seen.push((t.span.start + start as u32, word));
                }
            }
            _ => {}
        }
    }
    for v in &scene.variables {
        if !cx.in_main_file(v.span) {
            continue;
        }
        let used = seen
            .iter()
            .any(|&(at, w)| w == &*v.name && at >= v.span.end);
        if used {
            continue;
        }
        let d = cx
            .diag(
                code::UNUSED_VARIABLE,
                format!("variable `{}` is never used", v.name),
                v.span,
                "defined here",
            )
            .with_help(format!(
                "use it in parentheses, `({})`: a bare word is a surface name",
                v.name
            ));
        cx.push(d);
    }
}
