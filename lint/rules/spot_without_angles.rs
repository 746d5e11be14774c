//! ## What it does
//! Finds `light … spot pos at coef` without the optional `inner outer`
//! cone angles.
//!
//! ## Why is this bad?
//! The guide says that without angles a spot light has no cone limit. The
//! reference stores both angles as 0° instead, and its cut-off then rejects
//! every point not exactly on the axis: the light gives no light at all
//! (docs/language.md#spot, a reference bug, which `rayshade render`
//! reproduces). Scenes that rely on either reading render differently in the
//! two.
//!
//! ## Example
//! ```text
//! light 1 spot 0 0 10  0 0 0  20
//! ```
//! Use instead (no cone limit, as the guide means):
//! ```text
//! light 1 spot 0 0 10  0 0 0  20 180 180
//! ```
//!
//! ## Fix safety
//! The fix appends `180 180` after the exponent: the cut-off is skipped for
//! an inner angle of 90° or more (docs/language.md#spot), which is the guide's behaviour. It is
//! unsafe: the reference then renders light where it rendered none.

use crate::diagnostic::Applicability;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::LightKind;
use crate::span::Span;
use crate::syntax::parts::PartsOf;

pub(crate) fn scene(cx: &mut Checker) {
    let spots: Vec<Span> = cx
        .scene
        .lights
        .iter()
        .filter(|l| matches!(l.kind, LightKind::Spot { angles: None, .. }))
        .map(|l| l.span)
        .collect();
    for span in spots {
        let mut d = cx
            .diag(
                code::SPOT_WITHOUT_ANGLES,
                "a spot light without cone angles gives no light in the reference",
                span,
                "no `inner outer` angles",
            )
            .with_help(
                "the reference stores 0° for both angles and lights nothing; the guide means no cone \
                 limit: write the angles, e.g. `180 180` for no limit",
            );
        let coef = cx
            .parts(span.start, PartsOf::SpotCoef)
            .and_then(|parts| parts.first().map(|part| part.span));
        if let Some(coef) = coef {
            if let Some(fix) = cx.fix(
                "Add the angles `180 180` (no cone limit)",
                Applicability::Unsafe,
                vec![cx.edit(Span::point(coef.end), " 180 180")],
            ) {
                d = d.with_fix(fix);
            }
        }
        cx.push(d);
    }
}
