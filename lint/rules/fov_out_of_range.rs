//! ## What it does
//! Checks that the horizontal and vertical fields of view are inside
//! (0°, 180°), the vertical one also when it is derived from the screen's
//! shape (`vfov = hfov · yres / xres`, docs/language.md#viewing).
//!
//! ## Why is this bad?
//! The image plane's half-width is `D · tan(fov / 2)` (docs/language.md#camera): at 180° it
//! is infinite, beyond it the image flips, at 0 or below it collapses. The
//! reference accepts any number and renders garbage. The derived vertical
//! angle is a linear ratio of angles, so a wide `fov` on a tall screen
//! exceeds 180° although the horizontal angle looks fine.
//!
//! ## Example
//! ```text
//! screen 200 400
//! fov 100          /* vertical: 100 · 400 / 200 = 200° */
//! ```
//! Use instead: `fov 100 60`, or a smaller horizontal angle.
//!
//! ## Fix safety
//! No fix.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::number_text;

fn bad(a: f64) -> bool {
    !(a > 0.0 && a < 180.0)
}

pub(crate) fn scene(cx: &mut Checker) {
    let cam = &cx.scene.camera;
    let Some(span) = cam.fov.span else { return };
    let fov = cam.fov.value;
    let screen = cx.scene.options.screen.value;
    let mut problems = Vec::new();
    if bad(fov.horizontal) {
        problems.push(format!(
            "horizontal field of view {}° is not between 0° and 180°",
            number_text(fov.horizontal)
        ));
    }
    match fov.vertical {
        Some(v) if bad(v) => problems.push(format!(
            "vertical field of view {}° is not between 0° and 180°",
            number_text(v)
        )),
        None if !bad(fov.horizontal) && screen.x > 0 => {
            let v = fov.horizontal * screen.y as f64 / screen.x as f64;
            if bad(v) {
                problems.push(format!(
                    "the derived vertical field of view {}° · {} / {} = {}° is not below 180°",
                    number_text(fov.horizontal),
                    screen.y,
                    screen.x,
                    number_text((v * 1000.0).round() / 1000.0)
                ));
            }
        }
        _ => {}
    }
    for p in problems {
        let mut d = cx.diag(code::FOV_OUT_OF_RANGE, p, span, "field of view");
        if let Some(s) = cx.scene.options.screen.span {
            d = cx.label(d, s, "the screen's shape");
        }
        d = d.with_help(
            "the image plane's half-size is tan(fov / 2): angles must be inside (0°, 180°); give \
             the vertical angle explicitly (`fov H V`) for tall screens",
        );
        cx.push(d);
    }
}
