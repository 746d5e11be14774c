//! ## What it does
//! Finds objects defined with `name` that no `object` ever instances. Only
//! names defined in the file being linted count (an included file is a
//! library for others), and a file that renders nothing (an include file
//! linted alone) is not checked. Nor is an object whose use is in text the
//! front end reported as an error (an item it rejected, a misspelt name
//! whose "did you mean" offers this one): that error is the one problem.
//!
//! ## Why is this bad?
//! `name` stores an object *without* adding it to the scene (docs/language.md#named-objects): a named object nobody instances is not rendered. Usually an
//! `object NAME` line was forgotten, or the name is misspelled where it is
//! used (then the front end reports `RS021`), or a later `name` replaced
//! this definition before any use.
//!
//! ## Example
//! ```text
//! name table list box 0 0 0 2 1 .1  box 0 0 -1 .1 .1 0 end
//! /* no `object table` anywhere: the table is not in the picture */
//! ```
//!
//! ## What to do
//! Add `object NAME` where it should appear, correct the name where it is
//! used, or remove the definition.
//!
//! ## Fix safety
//! No fix.

use crate::diagnostic::counted;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::ObjectId;

/// Findings per file before they are summed up.
const MAX_REPORTS: usize = 20;

pub(crate) fn scene(cx: &mut Checker) {
    if cx.scene.world.is_empty() {
        return;
    }
    let mut count = 0;
    for (i, o) in cx.scene.objects.iter().enumerate() {
        // Instances anywhere in the arena, noted in the checker's pass.
        if cx.uses.is_instanced(ObjectId(i as u32))
            || !cx.in_main_file(o.name_span)
            || cx.scene.names_in_errors.contains(&*o.name)
        {
            continue;
        }
        count += 1;
        if count > MAX_REPORTS {
            continue;
        }
        let later = cx.scene.objects[i + 1..].iter().find(|p| p.name == o.name);
        let mut d = cx.diag(
            code::UNUSED_OBJECT,
            format!("object `{}` is never used", o.name),
            o.name_span,
            "defined here, never instanced",
        );
        d = match later {
            Some(p) => cx
                .label(d, p.name_span, "redefined here before any use")
                .with_help("later `object` references get the new definition; remove this one"),
            None => d.with_help(format!(
                "`name` does not add the object to the scene; add `object {}` where it should appear, \
                 or remove the definition",
                o.name
            )),
        };
        cx.push(d);
    }
    if count > MAX_REPORTS {
        let span = cx.scene.objects[0].name_span;
        let d = cx
            .diag(
                code::UNUSED_OBJECT,
                counted(count - MAX_REPORTS, "more unused object"),
                span,
                "the first named object",
            )
            .with_help("remove the definitions nobody instances");
        cx.push(d);
    }
}
