//! ## What it does
//! Only with `--deep` (or `deep = true` in `rayshade.toml`): tessellates
//! each CSG object's operands and hands them to the Manifold kernel, the
//! engine `rayshade convert` uses to evaluate CSG. It reports an operand the
//! kernel does not accept as a closed, outward-facing solid: a mesh with
//! holes or edges shared by more than two faces (`NotManifold`), one whose
//! faces all point inward (negative signed volume), or one with nothing in
//! it. The report gives the kernel's status, the open and misoriented edge
//! counts, the number of shells and the signed volume, with labels up the
//! tree of enclosing CSG objects.
//!
//! Operands the fast rule `RS101` (unclosed-csg-operand) already reported
//! are not reported again; this rule finds what its analysis cannot see
//! (transformed instances, meshes closed only up to tessellation, operands
//! too large for its budget).
//!
//! ## Why is this bad?
//! The reference decides at each hit whether a ray enters or leaves an
//! operand (docs/language.md#csg-rules); for a surface that is not a closed, outward
//! solid the answer is a guess and the image has holes or stray walls. An
//! exporter cannot evaluate the boolean at all: `convert` keeps such an
//! object unevaluated (`RS903`).
//!
//! ## Example
//! ```text
//! name wedge list                      /* three faces of a tetrahedron */
//!     triangle 0 0 0  1 0 0  0 1 0
//!     triangle 0 0 0  0 1 0  0 0 1
//!     triangle 0 0 0  0 0 1  1 0 0
//! end
//! difference
//!     box -1 -1 -1 1 1 1
//!     object wedge scale 2 2 2         /* open: the fourth face is missing */
//! end
//! ```
//! Use instead: close the mesh (add `triangle 1 0 0  0 0 1  0 1 0`).
//!
//! ## Fix safety
//! No fix: what closes a surface depends on the intent.

use std::collections::HashSet;

use crate::csg::deep::{CsgFinding, Rejection};
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::{a_kind, side};
use crate::scene::{NodeId, NodeKind};

/// Reports the rejected operands of one CSG object. `unevaluated` holds the
/// CSG objects the kernel could not evaluate: an operand that is one of
/// them is rejected because of its own operand, which is reported (with
/// labels up to here) instead.
pub(crate) fn finding(cx: &mut Checker, f: &CsgFinding, unevaluated: &HashSet<NodeId>) {
    let kind = cx.scene.node(f.node).kind.name();
    for (k, o) in f.operands.iter().enumerate() {
        let Some(rej) = &o.report.rejection else {
            continue;
        };
        if cx.open_operands.contains(&(f.node, k)) {
            continue;
        }
        let mut inner = o.node;
        for _ in 0..64 {
            match cx.scene.node(inner).kind {
                NodeKind::Instance { object } => inner = cx.scene.object(object).root,
                _ => break,
            }
        }
        if unevaluated.contains(&inner) {
            continue;
        }
        let what = match rej {
            Rejection::Kernel(s) => format!("Manifold rejects it ({})", s.as_str()),
            Rejection::InsideOut { .. } => "its faces point inward".to_string(),
            Rejection::Empty => "it has no surface".to_string(),
        };
        let r = &o.report;
        let mut d = cx.diag(
            code::REJECTED_CSG_OPERAND,
            format!(
                "the {} operand of this `{kind}` is not a closed, outward solid: {what}",
                side(k)
            ),
            cx.keyword_span(o.node),
            format!(
                "{}: {} open edges, {} shared by more than two faces, {} misoriented, {} shell{}, \
                 signed volume {:.6}",
                a_kind(cx.scene.node(o.node).kind.name()),
                r.edges.boundary,
                r.edges.non_manifold,
                r.edges.misoriented,
                r.shells,
                if r.shells == 1 { "" } else { "s" },
                r.signed_volume
            ),
        );
        d = cx.label(
            d,
            cx.keyword_span(f.node),
            format!("{} operand of this `{kind}`", side(k)),
        );
        d = cx.label_csg_ancestors(d, f.node, 4);
        d = d.with_help(match rej {
            Rejection::InsideOut { .. } => {
                "reverse the vertex order of every face of this operand (RS203 does it for a mesh)"
            }
            _ if r.edges.misoriented > 0 && r.edges.boundary == 0 => {
                "make the faces' vertex orders agree: each shared edge must be used once in each \
                 direction (RS202 fixes a mesh with --fix)"
            }
            _ => "close the operand's surface: every edge must be shared by exactly two faces",
        });
        cx.push(d);
    }
}
