//! ## What it does
//! Only with `--deep`: evaluates each CSG object with the Manifold kernel
//! and reports pieces of the result thinner than 1e-4 of the scene's size —
//! walls left between two operand faces that almost coincide.
//!
//! CSG objects the fast rule `RS103` (coincident-csg-faces) already
//! reported are not reported again; this rule sees what its analysis of
//! planar faces cannot (curved surfaces, rotated and instanced operands,
//! faces that are off by less than the tessellation).
//!
//! ## Why is this bad?
//! Where two operands' surfaces (nearly) coincide, the reference finds both
//! at the same distance and picks one by rounding: the surface renders
//! speckled, or a paper-thin wall stays where a hole was meant (docs/language.md#csg-rules). Exported meshes keep the sliver as degenerate triangles.
//!
//! ## Example
//! ```text
//! difference
//!     box -1 -1 -1  1 1 1
//!     box -1.1 -1.1 -1.1  1.1 1.1 0.99999   /* leaves a 1e-5 lid */
//! end
//! ```
//! Use instead: let the subtracted box clearly poke out
//! (`… 1.1 1.1 1.1`), or clearly stay inside.
//!
//! ## Fix safety
//! No fix: which face should move depends on the intent.

use crate::csg::deep::CsgFinding;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::side;

pub(crate) fn finding(cx: &mut Checker, f: &CsgFinding) {
    if f.slivers.is_empty() || cx.coincident_csg.contains(&f.node) {
        return;
    }
    let kind = cx.scene.node(f.node).kind.name();
    let thinnest = f
        .slivers
        .iter()
        .min_by(|a, b| a.thickness.total_cmp(&b.thickness))
        .copied();
    let Some(s) = thinnest else { return };
    let mut d = cx.diag(
        code::CSG_RESULT_SLIVER,
        format!(
            "the result of this `{kind}` has a piece {:.1e} thick (area {:.4}): its operands' \
             surfaces nearly coincide",
            s.thickness, s.area
        ),
        cx.keyword_span(f.node),
        "this CSG object",
    );
    for (k, o) in f.operands.iter().enumerate() {
        d = cx.label(d, cx.keyword_span(o.node), format!("{} operand", side(k)));
    }
    d = cx.label_csg_ancestors(d, f.node, 4);
    if f.slivers.len() > 1 {
        d = d.with_note(format!("{} such pieces in all", f.slivers.len()), None);
    }
    d = d.with_help(
        "move one of the nearly coincident faces by a clear amount, so that one operand pokes \
         through the other or stays inside it",
    );
    cx.push(d);
}
