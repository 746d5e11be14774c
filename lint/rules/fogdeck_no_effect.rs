//! ## What it does
//! Finds `fogdeck` atmospheric effects.
//!
//! ## Why is this bad?
//! The reference compares the ray's vertical direction with the integer
//! `abs`, so the effect is skipped for every ray that is not exactly
//! vertical: a fog deck has no visible effect (docs/language.md#atmosphere). `rayshade
//! render` does as the reference; a renderer that implements the intended
//! test shows a fog deck, so the scene renders differently there.
//!
//! ## Example
//! ```text
//! atmosphere fogdeck 1 .5 1 1 1 .5 4 .8 .8 .8 3 3 3
//! ```
//! Use `mist` for fog that thins with height.
//!
//! ## What to do
//! Remove the `fogdeck` for the original program, or use `mist` (fog that
//! thins with height) or `fog` instead.
//!
//! ## Fix safety
//! No fix.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::EffectKind;

pub(crate) fn scene(cx: &mut Checker) {
    let spans: Vec<_> = cx
        .scene
        .atmosphere
        .value
        .effects
        .iter()
        .filter(|e| matches!(e.kind, EffectKind::Fogdeck { .. }))
        .map(|e| e.span)
        .collect();
    for s in spans {
        let d = cx
            .diag(
                code::FOGDECK_NO_EFFECT,
                "`fogdeck` has no visible effect in the reference",
                s,
                "skipped for every ray that is not exactly vertical",
            )
            .with_help(
                "the reference tests the ray direction with the integer `abs` (a bug); use `mist` \
                 for fog that depends on height",
            );
        cx.push(d);
    }
}
