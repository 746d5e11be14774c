//! ## What it does
//! Checks that each operand of `union`, `intersect` and `difference`
//! encloses a volume: a closed primitive (sphere, box, torus, blob), a
//! nested CSG object, or an aggregate whose pieces form closed surfaces —
//! triangles and polygons sharing every edge, cylinders and cones whose ends
//! are closed by discs. It reports open pieces at any depth: a `triangle`,
//! `poly`, `plane`, `disc` or `heightfield` operand, an open cylinder or
//! cone, a mesh with holes, a disc that closes nothing. The report points
//! at the open piece and labels the way up: the aggregates it is in, the
//! operand, and the CSG objects that contain that one.
//!
//! ## Why is this bad?
//! CSG decides at each hit whether the ray enters or leaves an operand
//! (docs/language.md#csg-rules). For an open surface there is no inside: the
//! reference guesses from the surface normal, so the result has holes,
//! missing walls or extra surfaces (docs/language.md#csg: results are then only meaningful
//! if the open surfaces together bound a volume). An error deep inside a
//! nested CSG tree spoils every level above it. The reference prints one
//! advisory for an open primitive operand and says nothing about open
//! aggregates; this rule replaces the front end's `RS043` in lint output.
//!
//! ## Example
//! ```text
//! difference
//!     box -1 -1 -1 1 1 1
//!     cylinder 0.5 0 0 -2 0 0 2      /* open tube: no end caps */
//! end
//! ```
//! Use instead:
//! ```text
//! difference
//!     box -1 -1 -1 1 1 1
//!     list
//!         cylinder 0.5 0 0 -2 0 0 2
//!         disc 0.5 0 0 -2 0 0 -1     /* caps, normals pointing out */
//!         disc 0.5 0 0  2 0 0  1
//!     end
//! end
//! ```
//!
//! ## Fix safety
//! No fix: what closes a surface depends on the intent.

use crate::diagnostic::counted;
use crate::lint::analysis::shell::{self, Component, OpenWhy};
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::{a_kind, side};
use crate::scene::{Aggregate, NodeId};

/// Pieces analysed per operand before giving up (a huge mesh operand is
/// left to `--deep`).
const BUDGET: usize = 200_000;

/// Labels shown for aggregates between the operand and the open piece.
const PATH_LABELS: usize = 3;

pub(crate) fn csg(cx: &mut Checker, id: NodeId, agg: &Aggregate) {
    let tol = cx.an.tol;
    let kind = agg.kind.keyword();
    for (k, &child) in agg.children.iter().enumerate() {
        let Some(pieces) = cx.an.pieces(child, BUDGET, true) else {
            continue;
        };
        let comps = shell::analyse(cx.scene, &pieces, tol);
        let open: Vec<&Component> = comps.iter().filter(|c| !c.is_closed(tol)).collect();
        let Some(first) = open.first() else {
            continue;
        };
        let (piece, label, help) = describe(cx, first, &pieces, tol);
        let culprit = pieces[piece].node;
        let culprit_kind = cx.scene.node(culprit).kind.name();
        let message = format!(
            "the {} operand of this `{kind}` does not enclose a volume",
            side(k)
        );
        let mut d = cx.diag(
            code::UNCLOSED_CSG_OPERAND,
            message,
            cx.scene.node(culprit).span,
            label,
        );
        // Down the tree: the aggregates between the operand and the piece.
        let path = &pieces[piece].path;
        let between: Vec<NodeId> = path
            .iter()
            .copied()
            .filter(|&n| n != culprit)
            .filter(|&n| {
                cx.scene.node(n).kind.as_aggregate().is_some()
                    || matches!(
                        cx.scene.node(n).kind,
                        crate::scene::NodeKind::Instance { .. }
                    )
            })
            .collect();
        for &n in between.iter().skip(1).take(PATH_LABELS).rev() {
            let what = cx.scene.node(n).kind.name();
            d = cx.label(d, cx.keyword_span(n), format!("in this `{what}`"));
        }
        if child != culprit {
            let what = cx.scene.node(child).kind.name();
            d = cx.label(
                d,
                cx.keyword_span(child),
                format!("the {} operand, {}", side(k), a_kind(what)),
            );
        }
        d = cx.label(
            d,
            cx.keyword_span(id),
            format!("{} operand of this `{kind}`", side(k)),
        );
        d = cx.label_csg_ancestors(d, id, 4);
        if open.len() > 1 {
            d = d.with_note(
                format!(
                    "{} in this operand besides this {culprit_kind}",
                    counted(open.len() - 1, "more open piece")
                ),
                None,
            );
        }
        d = d.with_help(help);
        cx.push(d);
        cx.open_operands.insert((id, k));
    }
}

/// The piece to point at, its label and what to do.
fn describe(
    cx: &Checker,
    c: &Component,
    pieces: &[crate::lint::analysis::Piece],
    tol: f64,
) -> (usize, String, String) {
    match c {
        Component::Open { piece, why } => match why {
            OpenWhy::Plane => (
                *piece,
                "a `plane` is an open surface".into(),
                "CSG needs closed objects; to cut with a plane, intersect with a large `box` instead"
                    .into(),
            ),
            OpenWhy::Heightfield => (
                *piece,
                "a `heightfield` is an open surface".into(),
                "a height field bounds no volume; keep it out of CSG".into(),
            ),
            OpenWhy::LoneDisc => (
                *piece,
                "this `disc` closes no cylinder or cone end".into(),
                "a disc alone bounds no volume; as an end cap it must have the tube's radius and \
                 centre, its normal along the axis pointing out"
                    .into(),
            ),
        },
        Component::Tube(t) => {
            let ends = t.open_ends(tol);
            let which = match ends.as_slice() {
                [0] => "its base end",
                [1] => "its top end",
                _ => "either end",
            };
            let kind = cx.scene.node(pieces[t.piece].node).kind.name();
            (
                t.piece,
                format!("this `{kind}` is open: no `disc` closes {which}"),
                format!(
                    "cylinders and cones have no end caps (docs/language.md#primitives); group \
                     the `{kind}` with `disc`s of the same radius at its ends, normals pointing \
                     out, in a `list`"
                ),
            )
        }
        Component::Mesh(m) => {
            let at = m.boundary_face.unwrap_or(m.faces[0]);
            if m.faces.len() == 1 {
                let kind = cx.scene.node(pieces[at].node).kind.name();
                (
                    at,
                    format!("{} is an open surface", a_kind(kind)),
                    "CSG needs closed objects: a single face bounds no volume; use a closed mesh \
                     (faces sharing every edge) or a solid primitive"
                        .into(),
                )
            } else {
                (
                    at,
                    format!(
                        "a mesh of {} faces with {} edge{} that only one face uses",
                        m.faces.len(),
                        m.boundary_edges,
                        if m.boundary_edges == 1 { "" } else { "s" }
                    ),
                    "the faces do not close: every edge of a closed mesh is shared by two faces; \
                     add the missing faces"
                        .into(),
                )
            }
        }
        Component::Solid { piece } | Component::Csg { piece } => (
            *piece,
            "open".into(),
            "CSG needs closed objects".into(),
        ),
    }
}
