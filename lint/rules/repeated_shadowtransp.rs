//! ## What it does
//! Finds `shadowtransp` written more than once.
//!
//! ## Why is this bad?
//! `shadowtransp` does not switch transparent shadows off: it *toggles*
//! them (docs/language.md#shadowtransp; the guide describes a plain switch). Written
//! twice, it switches them back on, which is never what repeating it
//! means (the `-o` option toggles once more).
//!
//! ## Example
//! ```text
//! shadowtransp
//! /* … much later … */
//! shadowtransp      /* transparent shadows are on again */
//! ```
//!
//! ## What to do
//! Write `shadowtransp` once, to turn transparent shadows off; remove the
//! others.
//!
//! ## Fix safety
//! The fix removes the keywords that cancel out: all of them for an even
//! count, all but the first for an odd one. It is safe: the setting that
//! results is the same.

use crate::diagnostic::Applicability;
use crate::lint::code;
use crate::lint::context::Checker;

pub(crate) fn scene(cx: &mut Checker) {
    let spans = cx.scene.options.shadowtransp.clone();
    if spans.len() < 2 {
        return;
    }
    let on = spans.len() % 2 == 0;
    let mut d = cx.diag(
        code::REPEATED_SHADOWTRANSP,
        format!(
            "`shadowtransp` is written {} times: each one toggles, so transparent shadows end up {}",
            spans.len(),
            if on { "on (as without it)" } else { "off" }
        ),
        spans[1],
        "toggles back",
    );
    d = cx.label(d, spans[0], "first toggle");
    for s in spans.iter().skip(2).take(4) {
        d = cx.label(d, *s, "toggles again");
    }
    d = d.with_help("write `shadowtransp` once to turn transparent shadows off, or not at all");
    let keep = usize::from(!on);
    let edits = spans.iter().skip(keep).map(|s| cx.edit(*s, "")).collect();
    if let Some(fix) = cx.fix(
        if on {
            "Remove every `shadowtransp` (they cancel out)"
        } else {
            "Keep only the first `shadowtransp`"
        },
        Applicability::Safe,
        edits,
    ) {
        d = d.with_fix(fix);
    }
    cx.push(d);
}
