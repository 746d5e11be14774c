//! ## What it does
//! Finds viewing, image and animation options written more than once with
//! different values, where the last one wins (`eyep`, `lookp`, `up`, `fov`,
//! `screen`, `sample`, `maxdepth`, `background`, `frames`, …), and says
//! which one takes effect.
//!
//! ## Why is this bad?
//! Options may appear anywhere and repeat; normally the last occurrence
//! wins (docs/language.md#reading-order), so an `eyep` near the top of a file can be
//! silently replaced by one at the end — a classic when scenes are pasted
//! together. (Options where the *first* one wins, `window` and `outfile`,
//! are reported by the front end: `RS056`, `RS053`.)
//!
//! ## Example
//! ```text
//! eyep 0 -10 2
//! /* … */
//! eyep 5 -5 5      /* this one is used */
//! ```
//!
//! ## What to do
//! Keep one occurrence: remove the earlier one, or move the setting you
//! mean to the end of the file.
//!
//! ## Fix safety
//! No fix.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::span::Span;

pub(crate) fn scene(cx: &mut Checker) {
    let s = cx.scene;
    let (c, o, a) = (&s.camera, &s.options, &s.animation);
    let all: Vec<(&str, Option<Span>, &[Span])> = vec![
        ("eyep", c.eye.span, &c.eye.overridden),
        ("lookp", c.look.span, &c.look.overridden),
        ("up", c.up.span, &c.up.overridden),
        ("fov", c.fov.span, &c.fov.overridden),
        ("aperture", c.aperture.span, &c.aperture.overridden),
        ("focaldist", c.focaldist.span, &c.focaldist.overridden),
        ("eyesep", c.eyesep.span, &c.eyesep.overridden),
        ("screen", o.screen.span, &o.screen.overridden),
        ("crop", o.crop.span, &o.crop.overridden),
        ("sample", o.samples.span, &o.samples.overridden),
        ("filter", o.filter.span, &o.filter.overridden),
        ("contrast", o.contrast.span, &o.contrast.overridden),
        ("cutoff", o.cutoff.span, &o.cutoff.overridden),
        ("maxdepth", o.maxdepth.span, &o.maxdepth.overridden),
        ("background", o.background.span, &o.background.overridden),
        ("frames", a.frames.span, &a.frames.overridden),
        ("starttime", a.starttime.span, &a.starttime.overridden),
        ("shutter", a.shutter.span, &a.shutter.overridden),
        ("framelength", a.framelength.span, &a.framelength.overridden),
        ("light … ambient", s.ambient.span, &s.ambient.overridden),
        ("atmosphere", s.atmosphere.span, &s.atmosphere.overridden),
    ];
    let norm = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
    for (what, winner, old) in all {
        let Some(winner) = winner else { continue };
        let wt = norm(cx.text(winner));
        for &o in old {
            if norm(cx.text(o)) == wt {
                continue;
            }
            let mut d = cx.diag(
                code::OVERRIDDEN_SETTING,
                format!("this `{what}` is overridden by a later one"),
                o,
                "has no effect",
            );
            d = cx.label(d, winner, "the last one wins");
            d = d.with_help("remove the one that is not meant, so the file says what is used");
            cx.push(d);
        }
    }
}
