//! ## What it does
//! Finds `heightfield`s written without a surface in a scope where an
//! `applysurf` is in effect.
//!
//! ## Why is this bad?
//! Every primitive written without a surface takes the current `applysurf`
//! surface — except a height field, which stays unbound (docs/language.md#heightfield,
//! a reference quirk). It then shows the surface of an enclosing object or
//! the default white plastic, not the surface applied around it.
//!
//! ## Example
//! ```text
//! applysurf grass
//! heightfield terrain.hf      /* white, not grass */
//! ```
//! Use instead: `heightfield grass terrain.hf`.
//!
//! ## Fix safety
//! No fix is offered yet: writing the surface name in is safe only when the
//! `applysurf` names a surface (not an inline one).

use crate::lint::code;
use crate::lint::context::Checker;
use crate::span::Span;
use crate::syntax::ast;
use crate::syntax::lexer::LexOptions;

pub(crate) fn scene(cx: &mut Checker) {
    // Noted in the checker's pass over the arena.
    if !cx.uses.unbound_heightfield {
        return;
    }
    let mut diags = crate::diagnostic::Diagnostics::new();
    let tree =
        crate::syntax::parser::parse_tree(&cx.scene.source, LexOptions { cpp: true }, &mut diags);
    let mut found = Vec::new();
    scope(&tree.items, &mut found);
    for (hf, applied) in found {
        let mut d = cx.diag(
            code::HEIGHTFIELD_IGNORES_APPLYSURF,
            "this heightfield does not get the `applysurf` surface",
            hf,
            "no surface: stays unbound",
        );
        d = cx.label(
            d,
            applied,
            "this `applysurf` applies to every primitive but height fields",
        );
        d = d.with_help("write the surface after the keyword: `heightfield SURFACE file`");
        cx.push(d);
    }
}

/// Walks one scope (the top level or an aggregate's items); `applysurf` is
/// reset when entering an aggregate (LANGUAGE.md §13).
fn scope(items: &[ast::Item], found: &mut Vec<(Span, Span)>) {
    let mut applied: Option<Span> = None;
    for item in items {
        match &item.kind {
            ast::ItemKind::ApplySurf(_) => applied = Some(item.span),
            ast::ItemKind::Instance(inst) => match &inst.object {
                ast::Object::Primitive(p) => {
                    if let (ast::Shape::Heightfield { .. }, None, Some(a)) =
                        (&p.shape, &p.surface, applied)
                    {
                        found.push((item.span, a));
                    }
                }
                ast::Object::Aggregate(agg) => scope(&agg.items, found),
                ast::Object::Reference { .. } => {}
            },
            _ => {}
        }
    }
}
