//! ## What it does
//! Checks the orientation of closed meshes made of `triangle`s and `poly`s
//! that are members of one `list`, `grid` or the World: every edge shared
//! by two faces must be used once in each direction. Faces whose vertex
//! order disagrees with their neighbours' are reported, pointing at one of
//! them, with the number of such faces. Disc caps of closed cylinders and
//! cones whose normal points into the tube are reported too.
//!
//! ## Why is this bad?
//! The vertex order says which side of a face is outside: the normal is
//! `(p2 − p1) × (p3 − p2)`, counter-clockwise vertices face the viewer
//! (docs/language.md#primitives). Lighting is two-sided, so a reversed face looks
//! right in a plain render, but CSG (docs/language.md#csg-rules: "entering" is decided by the
//! normal), refraction (entering and leaving a transparent object) and
//! every exporter that culls back faces see the face turned the wrong way.
//! The rayshade guide's example is a pyramid of four triangles with one in
//! the wrong vertex order. Reported as a warning in CSG operands and on
//! transparent surfaces, as info elsewhere.
//!
//! ## Example
//! ```text
//! list
//!     triangle 0 0 0  0 1 0  1 0 0
//!     triangle 0 0 0  1 0 0  0 0 1
//!     triangle 0 0 0  0 0 1  0 1 0
//!     triangle 1 0 0  0 0 1  0 1 0     /* reversed */
//! end
//! ```
//! Use instead: `triangle 1 0 0  0 1 0  0 0 1`.
//!
//! ## Fix safety
//! The fix reverses the vertex order of each reversed flat triangle or
//! polygon (keeping the first vertex), or negates a reversed cap's normal;
//! the text between vertices is kept. It is safe: the plain render does not
//! change, and CSG and refraction become right. Phong triangles are not
//! fixed (the reference orients them by their first vertex normal).

use crate::diagnostic::{Applicability, Edit, Severity};
use crate::lint::analysis::shell::{self, Component, Mesh, Tube};
use crate::lint::analysis::{Local, Piece};
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::inside_out_mesh;
use crate::scene::transform::Affine;
use crate::scene::{Binding, NodeId, NodeKind};
use crate::syntax::parts::PartsOf;

/// Faces analysed per aggregate.
const BUDGET: usize = 500_000;

/// Analyses the face members of one aggregate (or of the World).
pub(crate) fn members(cx: &mut Checker, children: &[NodeId]) {
    let mut pieces = Vec::new();
    for &c in children {
        if !super::is_face_member(&cx.scene.node(c).kind) {
            continue;
        }
        let xf = match cx.an.local(c) {
            Local::Identity => Affine::IDENTITY,
            Local::Fixed(a) => a,
            Local::Animated => continue,
        };
        pieces.push(Piece {
            node: c,
            xf,
            path: Box::new([c]),
        });
        if pieces.len() > BUDGET {
            return;
        }
    }
    if pieces.len() < 2 {
        return;
    }
    let tol = cx.an.tol;
    let comps = shell::analyse(cx.scene, &pieces, tol);
    for c in &comps {
        match c {
            Component::Mesh(m) if m.is_closed() && m.orientable => {
                if m.inside_out {
                    if cx.enabled(&code::INSIDE_OUT_MESH) {
                        inside_out_mesh::report(cx, m, &pieces);
                    }
                } else if !m.reversed.is_empty() && cx.enabled(&code::INCONSISTENT_WINDING) {
                    report_mesh(cx, m, &pieces);
                }
            }
            Component::Tube(t) if cx.enabled(&code::INCONSISTENT_WINDING) => {
                report_caps(cx, t, &pieces)
            }
            _ => {}
        }
    }
}

/// Warning where the orientation matters for the image (CSG, transparent
/// surfaces), info elsewhere.
pub(crate) fn severity_for(cx: &Checker, nodes: &[NodeId]) -> Severity {
    let matters = nodes.iter().any(|&n| {
        cx.under_csg.get(n.0 as usize).copied().unwrap_or(false)
            || match cx.scene.node(n).surface {
                Binding::Explicit(s) | Binding::Applied(s) => cx.scene.surface(s).transp > 0.0,
                Binding::None => false,
            }
    });
    if matters {
        Severity::Warning
    } else {
        Severity::Info
    }
}

fn report_mesh(cx: &mut Checker, m: &Mesh, pieces: &[Piece]) {
    let nodes: Vec<NodeId> = m.reversed.iter().map(|&i| pieces[i].node).collect();
    let first = nodes[0];
    let kind = cx.scene.node(first).kind.name();
    let n = nodes.len();
    let mut d = cx.diag(
        code::INCONSISTENT_WINDING,
        format!(
            "{n} of the {} faces of this closed mesh {} the wrong way",
            m.faces.len(),
            if n == 1 { "is wound" } else { "are wound" }
        ),
        cx.scene.node(first).span,
        format!("this `{kind}`'s vertex order disagrees with its neighbours'"),
    );
    // A neighbour that is right, for comparison.
    if let Some(&ok) = m.faces.iter().find(|f| !m.reversed.contains(f)) {
        d = cx.label(
            d,
            cx.scene.node(pieces[ok].node).span,
            "wound the other way, like the rest",
        );
    }
    for &other in nodes.iter().skip(1).take(3) {
        d = cx.label(d, cx.scene.node(other).span, "also reversed");
    }
    d = d.with_severity(severity_for(cx, &nodes)).with_help(
        "in a closed mesh every shared edge is used once in each direction; list these \
             vertices in the opposite order (counter-clockwise seen from outside)",
    );
    let edits: Vec<Option<Edit>> = nodes.iter().flat_map(|&id| reverse_edits(cx, id)).collect();
    if let Some(fix) = cx.fix(
        if n == 1 {
            "Reverse the face's vertex order".to_string()
        } else {
            format!("Reverse the vertex order of {n} faces")
        },
        Applicability::Safe,
        edits,
    ) {
        d = d.with_fix(fix);
    }
    cx.push(d);
}

fn report_caps(cx: &mut Checker, t: &Tube, pieces: &[Piece]) {
    for e in &t.ends {
        let (Some(cap), true) = (e.cap, e.cap_reversed) else {
            continue;
        };
        let disc = pieces[cap].node;
        let tube = pieces[t.piece].node;
        let mut d = cx.diag(
            code::INCONSISTENT_WINDING,
            "this end cap's normal points into the tube it closes",
            cx.scene.node(disc).span,
            "normal points inward",
        );
        d = cx.label(d, cx.keyword_span(tube), "the tube it closes");
        d = d
            .with_severity(severity_for(cx, &[disc]))
            .with_help("a cap's normal must point out of the closed cylinder or cone; negate it");
        if let Some(fix) = negate_normal(cx, disc) {
            d = d.with_fix(fix);
        }
        cx.push(d);
    }
}

/// Edits that reverse a flat triangle's or a polygon's vertex order,
/// keeping the first vertex and the text between vertices. Empty (one
/// `None`) when not possible.
pub(crate) fn reverse_edits(cx: &Checker, id: NodeId) -> Vec<Option<Edit>> {
    let node = cx.scene.node(id);
    if matches!(&node.kind, NodeKind::Triangle(t) if t.has_normals()) {
        return vec![None];
    }
    let Some(groups) = cx.parts(node.span.start, PartsOf::Vertices) else {
        return vec![None];
    };
    let n = groups.len();
    (1..n)
        .filter(|&i| i != n - i)
        .map(|i| cx.edit(groups[i].span, cx.text(groups[n - i].span)))
        .collect()
}

fn negate_normal(cx: &Checker, disc: NodeId) -> Option<crate::diagnostic::Fix> {
    let node = cx.scene.node(disc);
    // The values are the node's: a literal's is what was written.
    let NodeKind::Disc { normal, .. } = &node.kind else {
        return None;
    };
    let written = cx.parts(node.span.start, PartsOf::DiscNormal)?;
    let edits = written
        .iter()
        .zip(normal.to_array())
        .map(|(part, v)| {
            part.literal
                .then(|| cx.edit(part.span, crate::lint::rules::number_text(-v)))
                .flatten()
        })
        .collect();
    cx.fix("Negate the cap's normal", Applicability::Safe, edits)
}
