//! ## What it does
//! Finds closed, consistently wound meshes of `triangle`s and `poly`s (the
//! members of one `list`, `grid` or the World) whose faces all point
//! inward: the signed volume they enclose is negative.
//!
//! ## Why is this bad?
//! Every face is clockwise seen from outside, so the object is inside out:
//! CSG treats its outside as its inside (docs/language.md#csg-rules), a transparent
//! object refracts as if the ray were leaving where it enters, and
//! exporters that cull back faces show the far side. An edge-orientation
//! check alone cannot see this — each edge is used once in each direction —
//! only the sign of the volume can. Reported as a warning in CSG operands
//! and on transparent surfaces, as info elsewhere.
//!
//! ## Example
//! ```text
//! list    /* a tetrahedron, every face clockwise from outside */
//!     triangle 0 0 0  1 0 0  0 1 0
//!     triangle 0 0 0  0 0 1  1 0 0
//!     triangle 0 0 0  0 1 0  0 0 1
//!     triangle 1 0 0  0 0 1  0 1 0
//! end
//! ```
//!
//! ## What to do
//! Reverse the order of the vertices of every face (or let the exporter
//! write counter-clockwise faces, seen from outside).
//!
//! ## Fix safety
//! The fix reverses the vertex order of every face (keeping each first
//! vertex). It is safe: the plain render does not change.

use crate::diagnostic::{Applicability, Edit};
use crate::lint::analysis::shell::Mesh;
use crate::lint::analysis::Piece;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::inconsistent_winding::{reverse_edits, severity_for};
use crate::scene::NodeId;

/// Reports one inside-out mesh (called by the winding analysis, which
/// finds both).
pub(crate) fn report(cx: &mut Checker, m: &Mesh, pieces: &[Piece]) {
    let nodes: Vec<NodeId> = m.faces.iter().map(|&i| pieces[i].node).collect();
    let first = nodes[0];
    let mut d = cx.diag(
        code::INSIDE_OUT_MESH,
        format!(
            "this closed mesh of {} faces is inside out: every face points inward",
            nodes.len()
        ),
        cx.scene.node(first).span,
        "clockwise seen from outside, like every face of the mesh",
    );
    if let Some(&last) = nodes.last() {
        if last != first {
            d = cx.label(d, cx.scene.node(last).span, "the mesh's last face");
        }
    }
    d = d
        .with_severity(severity_for(cx, &nodes))
        .with_note(
            format!(
                "the faces enclose a volume of {:.6} with inward normals",
                m.volume
            ),
            None,
        )
        .with_help("list every face's vertices counter-clockwise as seen from outside");
    let edits: Vec<Option<Edit>> = nodes.iter().flat_map(|&id| reverse_edits(cx, id)).collect();
    if let Some(fix) = cx.fix(
        format!("Reverse the vertex order of all {} faces", nodes.len()),
        Applicability::Safe,
        edits,
    ) {
        d = d.with_fix(fix);
    }
    cx.push(d);
}
