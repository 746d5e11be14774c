//! ## What it does
//! Finds surfaces defined with `surface NAME` that nothing uses: no
//! primitive, `object`, `applysurf`, texture (`checker`, `blotch`,
//! `stripe`, `textsurf`) or other surface definition refers to them. Only
//! surfaces defined in the file being linted count (a palette of surfaces
//! in an included file is a library), and a file that renders nothing is
//! not checked. Nor is a surface whose use is in text the front end
//! reported as an error (`sphere red 1 0 0`, a misspelt name whose "did you
//! mean" offers this one): that error is the one problem.
//!
//! ## Why is this bad?
//! An unused surface is dead text, and often a sign of a typo: the object
//! meant to use it got another surface, or the default white plastic
//! (docs/language.md#surface-defaults, docs/language.md#surface-binding). A surface redefined before any use is
//! reported too (the front end's `RS024` reports the redefinition itself).
//!
//! ## Example
//! ```text
//! surface gold ambient .2 .15 0 diffuse .7 .5 0
//! sphere 1 0 0 0      /* meant `sphere gold 1 0 0 0` */
//! ```
//!
//! ## What to do
//! Use the surface where it was meant (`sphere gold 1 0 0 0`), or remove
//! its definition.
//!
//! ## Fix safety
//! No fix.

use crate::diagnostic::counted;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::SurfaceOrigin;

const MAX_REPORTS: usize = 20;

pub(crate) fn scene(cx: &mut Checker) {
    let scene = cx.scene;
    if scene.world.is_empty() {
        return;
    }
    // Bound to nodes or used by their textures (anywhere in the arena):
    // noted in the checker's pass over it.
    let mut used = cx.uses.surfaces.clone();
    let mut mark = |id: crate::scene::SurfaceId| {
        if let Some(u) = used.get_mut(id.0 as usize) {
            *u = true;
        }
    };
    for s in &scene.surfaces {
        if let SurfaceOrigin::CopyOf(o) = s.origin {
            mark(o);
        }
    }
    let mut count = 0;
    for (i, s) in scene.surfaces.iter().enumerate() {
        let Some(name) = &s.name else { continue };
        if used[i] || !cx.in_main_file(s.span) || scene.names_in_errors.contains(&**name) {
            continue;
        }
        count += 1;
        if count > MAX_REPORTS {
            continue;
        }
        let d = cx
            .diag(
                code::UNUSED_SURFACE,
                format!("surface `{name}` is never used"),
                s.span,
                "defined here, never used",
            )
            .with_help(format!(
                "bind it (`sphere {name} …`, `applysurf {name}`) where it was meant, or remove it"
            ));
        cx.push(d);
    }
    if count > MAX_REPORTS {
        let span = scene
            .surfaces
            .iter()
            .find(|s| s.name.is_some())
            .map(|s| s.span);
        if let Some(span) = span {
            let d = cx.diag(
                code::UNUSED_SURFACE,
                counted(count - MAX_REPORTS, "more unused surface"),
                span,
                "the first named surface",
            );
            cx.push(d);
        }
    }
}
