//! ## What it does
//! Only with `--deep`: for each CSG object, a hint with what the Manifold
//! kernel says about each operand — its status, genus (number of handles:
//! 0 for a sphere, 1 for a torus), signed volume (positive when the faces
//! point outward) and number of shells — and about the result: its genus
//! and volume, or why it could not be evaluated.
//!
//! ## Why is this bad?
//! It is not: it is the evidence behind `RS105` and `RS106`, and a way to
//! check that a CSG object is what was meant (a `difference` whose result
//! has the volume of its left operand removes nothing; a genus that is not
//! the expected number of holes means operands touch where they should
//! not). Hints do not fail a run and are hidden by `--quiet`.
//!
//! ## Example
//! ```text
//! difference
//!     torus 2 0.5 0 0 0  0 0 1
//!     box -3 -3 -1  0 3 1
//! end
//! ```
//! reports a left operand of genus 1, volume ≈ 9.87, and a result of genus
//! 0 (half a torus), volume ≈ 4.93.
//!
//! ## What to do
//! Nothing: read the figures to check that the CSG object is what was
//! meant. Hide hints with `--quiet` or `--ignore RS107`.
//!
//! ## Fix safety
//! No fix: nothing is wrong.

use crate::csg::deep::{BoolOp, CsgFinding, OperandFinding};
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::side;

fn operand(o: &OperandFinding) -> String {
    let r = &o.report;
    format!(
        "{}, genus {}, signed volume {:.4}, {} shell{}, {} triangles",
        r.status.as_str(),
        r.genus,
        r.signed_volume,
        r.shells,
        if r.shells == 1 { "" } else { "s" },
        r.triangles
    )
}

pub(crate) fn finding(cx: &mut Checker, f: &CsgFinding) {
    let kind = match f.op {
        BoolOp::Union => "union",
        BoolOp::Intersect => "intersect",
        BoolOp::Difference => "difference",
    };
    let message = if f.evaluated {
        format!(
            "Manifold: this `{kind}` evaluates to genus {}, volume {:.4}",
            f.genus, f.volume
        )
    } else {
        format!("Manifold: this `{kind}` cannot be evaluated (an operand is rejected)")
    };
    let mut d = cx.diag(
        code::CSG_KERNEL_REPORT,
        message,
        cx.keyword_span(f.node),
        "this CSG object",
    );
    for (k, o) in f.operands.iter().enumerate() {
        d = cx.label(
            d,
            cx.keyword_span(o.node),
            format!("{} operand: {}", side(k), operand(o)),
        );
    }
    cx.push(d);
}
