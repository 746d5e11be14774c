//! ## What it does
//! Finds faces of the two operands of a CSG object that lie in one plane
//! and overlap: box faces, polygons, triangles, discs and planes, at any
//! depth of the operands (except what an inner `difference` subtracts),
//! within a tolerance relative to the scene's size.
//! In a `union` only faces that look the same way and carry different
//! surfaces are reported (elsewhere a shared plane is invisible there).
//! Each pair of primitives is one finding, naming the faces.
//!
//! ## Why is this bad?
//! Where two surfaces coincide, the hits on both are at the same distance
//! and floating-point noise decides which one CSG sees first (docs/language.md#csg-rules: coincident surfaces of the two operands
//! render speckled). The guide's square cup — a box minus a smaller box whose top
//! is level with the outer top — renders with a speckled film over the
//! opening.
//!
//! ## Example
//! ```text
//! difference
//!     box -1 -1 -1  1 1 1
//!     box -.8 -.8 -.8  .8 .8 1     /* top level with the outer top */
//! end
//! ```
//! Use instead (the inner box pokes out of the top):
//! ```text
//! difference
//!     box -1 -1 -1  1 1 1
//!     box -.8 -.8 -.8  .8 .8 1.1
//! end
//! ```
//!
//! ## Fix safety
//! For a `difference` whose second operand is a box (without rotation)
//! with the coincident face, the fix moves that face outward by a small
//! step (1% of the box, at least 100 times the tolerance). It is unsafe:
//! the geometry changes, if only by a little.

use crate::diagnostic::{counted, Applicability};
use crate::lint::analysis::faces::{self, Face, Which};
use crate::lint::analysis::solid::axis_aligned;
use crate::lint::analysis::{Local, Piece};
use crate::lint::code;
use crate::lint::context::Checker;
use crate::lint::rules::{a_kind, number_text};
use crate::scene::{Aggregate, AggregateKind, Binding, NodeId, NodeKind, SurfaceId};

const BUDGET: usize = 50_000;
/// Pairs reported per CSG object.
const MAX_REPORTS: usize = 4;

pub(crate) fn csg(cx: &mut Checker, id: NodeId, agg: &Aggregate) {
    let tol = cx.an.tol;
    let mut pieces: Vec<(usize, Piece)> = Vec::new();
    for (k, &child) in agg.children.iter().enumerate() {
        let Some(p) = cx.an.pieces(child, BUDGET, false) else {
            return;
        };
        // Faces of what an inner `difference` subtracts bound the result
        // only where they cut it: leave them out rather than guess.
        pieces.extend(
            p.into_iter()
                .filter(|p| !subtracted(cx, &p.path))
                .map(|p| (k, p)),
        );
    }
    let mut list: Vec<Face> = Vec::new();
    for (i, (_, p)) in pieces.iter().enumerate() {
        faces::faces_of(&cx.scene.node(p.node).kind, &p.xf, i, &mut list);
    }
    if list.is_empty() {
        return;
    }
    let union = agg.kind == AggregateKind::Union;
    let surfaces: Vec<Option<(SurfaceId, bool)>> = pieces
        .iter()
        .map(|(_, p)| effective_surface(cx, &p.path))
        .collect();
    let pairs = faces::coincident(&list, tol, cx.an.min_area(), |a, b| {
        let (ka, kb) = (pieces[a.tag].0, pieces[b.tag].0);
        if ka == kb {
            return false;
        }
        if union {
            a.normal.dot(b.normal) > 0.0 && surfaces[a.tag] != surfaces[b.tag]
        } else {
            true
        }
    });
    // One finding per pair of primitives (left, right), naming its faces.
    struct FacePair<'f> {
        left: usize,
        right: usize,
        faces_left: Vec<Which>,
        faces_right: Vec<&'f Face>,
        same_side: usize,
        back_to_back: usize,
    }
    let mut grouped: Vec<FacePair> = Vec::new();
    for pair in &pairs {
        // `fa` from the left operand.
        let (fa, fb) = if pieces[list[pair.a].tag].0 == 0 {
            (&list[pair.a], &list[pair.b])
        } else {
            (&list[pair.b], &list[pair.a])
        };
        let at = match grouped
            .iter()
            .position(|g| g.left == fa.tag && g.right == fb.tag)
        {
            Some(i) => i,
            None => {
                grouped.push(FacePair {
                    left: fa.tag,
                    right: fb.tag,
                    faces_left: Vec::new(),
                    faces_right: Vec::new(),
                    same_side: 0,
                    back_to_back: 0,
                });
                grouped.len() - 1
            }
        };
        let g = &mut grouped[at];
        if !g.faces_left.contains(&fa.which) {
            g.faces_left.push(fa.which);
        }
        if !g.faces_right.iter().any(|f| f.which == fb.which) {
            g.faces_right.push(fb);
        }
        if pair.same_side {
            g.same_side += 1;
        } else {
            g.back_to_back += 1;
        }
    }
    let op = agg.kind.keyword();
    for g in grouped.iter_mut().take(MAX_REPORTS) {
        g.faces_left.sort_by_key(|w| w.order());
        g.faces_right.sort_by_key(|f| f.which.order());
        let right_which: Vec<Which> = g.faces_right.iter().map(|f| f.which).collect();
        let (na, nb) = (pieces[g.left].1.node, pieces[g.right].1.node);
        let how = match (g.same_side, g.back_to_back) {
            (_, 0) => "facing the same way",
            (0, _) => "back to back",
            _ => "some facing the same way, some back to back",
        };
        let verb = if faces::are_several(&right_which) {
            "lie"
        } else {
            "lies"
        };
        let mut d = cx.diag(
            code::COINCIDENT_CSG_FACES,
            format!("the operands of this `{op}` have coincident faces ({how})"),
            cx.scene.node(nb).span,
            format!(
                "{} in the right operand…",
                faces::describe_of(&right_which, &a_kind(cx.scene.node(nb).kind.name()))
            ),
        );
        d = cx.label(
            d,
            cx.scene.node(na).span,
            format!(
                "…{verb} in the plane of {} in the left operand",
                faces::describe_of(&g.faces_left, &a_kind(cx.scene.node(na).kind.name()))
            ),
        );
        d = cx.label(d, cx.keyword_span(id), format!("in this `{op}`"));
        d = d.with_help(
            "coincident surfaces of CSG operands render speckled (docs/language.md#csg-rules); \
             move one face a little so that one operand clearly pokes through the other",
        );
        if agg.kind == AggregateKind::Difference {
            let fixes: Vec<_> = g
                .faces_right
                .iter()
                .filter_map(|f| nudge(cx, &pieces[g.right].1, f, tol))
                .collect();
            if let Some(fix) = merge_fixes(fixes) {
                d = d.with_fix(fix);
            }
        }
        cx.push(d);
        cx.coincident_csg.insert(id);
    }
    if grouped.len() > MAX_REPORTS {
        let d = cx
            .diag(
                code::COINCIDENT_CSG_FACES,
                format!(
                    "{} of primitives with coincident faces between the operands of this `{op}`",
                    counted(grouped.len() - MAX_REPORTS, "more pair")
                ),
                cx.keyword_span(id),
                "in this CSG object",
            )
            .with_help(
                "move one operand's faces a little so that one clearly pokes through the other",
            );
        cx.push(d);
    }
}

/// One fix of the nudges of several faces of a box.
fn merge_fixes(mut fixes: Vec<crate::diagnostic::Fix>) -> Option<crate::diagnostic::Fix> {
    let mut fix = fixes.pop()?;
    if !fixes.is_empty() {
        fix.title = "Move the faces so that they poke out".into();
        for f in fixes {
            fix.edits.extend(f.edits);
        }
        fix.edits.sort_by_key(|e| e.span.start);
    }
    Some(fix)
}

/// True if the path goes through the right operand of a `difference`.
fn subtracted(cx: &Checker, path: &[NodeId]) -> bool {
    path.windows(2).any(|w| {
        matches!(&cx.scene.node(w[0]).kind, NodeKind::Aggregate(a)
            if a.kind == AggregateKind::Difference && a.children.get(1) == Some(&w[1]))
    })
}

/// The surface a primitive shows (the innermost binding on its path) and
/// whether a texture on the path may change it.
fn effective_surface(cx: &Checker, path: &[NodeId]) -> Option<(SurfaceId, bool)> {
    let textured = path.iter().any(|&n| !cx.scene.node(n).textures.is_empty());
    path.iter()
        .rev()
        .find_map(|&n| match cx.scene.node(n).surface {
            Binding::None => None,
            Binding::Explicit(s) | Binding::Applied(s) => Some((s, textured)),
        })
}

/// Moves a box face of the subtracted operand outward.
fn nudge(cx: &Checker, piece: &Piece, face: &Face, tol: f64) -> Option<crate::diagnostic::Fix> {
    let Which::BoxFace(which) = face.which else {
        return None;
    };
    let node = cx.scene.node(piece.node);
    let NodeKind::Box { corner1, corner2 } = &node.kind else {
        return None;
    };
    // Only a box whose own and enclosing transforms keep axes (the face's
    // direction in the box's coordinates is then its direction here).
    if !axis_aligned(&piece.xf)
        || !matches!(cx.an.local(piece.node), Local::Identity | Local::Fixed(_))
    {
        return None;
    }
    let axis = (which / 2) as usize;
    let max_side = which % 2 == 1;
    let c1 = corner1.to_array()[axis];
    let c2 = corner2.to_array()[axis];
    let extent = (c1 - c2).abs();
    let scale = piece.xf.m[axis][axis].abs();
    let raw = (extent * 0.01).max(100.0 * tol / scale.max(1e-300));
    let step = 10f64.powf(raw.log10().ceil());
    // Which written number is the face: the larger (or smaller) coordinate.
    let first_is_face = if max_side { c1 >= c2 } else { c1 <= c2 };
    let index = if first_is_face { axis } else { 3 + axis };
    let corners = cx.parts(node.span.start, crate::syntax::parts::PartsOf::BoxCorners)?;
    let expr = corners.get(index).filter(|part| part.literal)?;
    let old = if index < 3 { c1 } else { c2 };
    // Outward in the box's own coordinates; a mirror flips it.
    let sign = if max_side { 1.0 } else { -1.0 };
    let new = old + sign * step;
    let axis_name = ["x", "y", "z"][axis];
    cx.fix(
        format!(
            "Move the face to {axis_name} = {} so that it pokes out",
            number_text(new)
        ),
        Applicability::Unsafe,
        vec![cx.edit(expr.span, number_text(new))],
    )
}
