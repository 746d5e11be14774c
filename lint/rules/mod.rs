//! The rules, one per file, and the hooks the checker calls.
//!
//! Each file starts with the rule's documentation (`//!`: what it does, why
//! it is bad, an example, fix safety) and has `pub(crate)` check functions
//! taking the [`Checker`]. This module is the dispatch table (ruff's
//! `checkers/ast/analyze`): it says which rules look at which part of the
//! scene and calls them only when they are enabled.

pub(crate) mod animated_texture_transform_order;
pub(crate) mod checker_on_integer_plane;
pub(crate) mod coincident_csg_faces;
pub(crate) mod coincident_surfaces;
pub(crate) mod csg_kernel_report;
pub(crate) mod csg_result_sliver;
pub(crate) mod degenerate_geometry;
pub(crate) mod disjoint_csg_operands;
pub(crate) mod fogdeck_no_effect;
pub(crate) mod fov_out_of_range;
pub(crate) mod heightfield_ignores_applysurf;
pub(crate) mod inconsistent_winding;
pub(crate) mod inside_out_mesh;
pub(crate) mod invalid_suppression;
pub(crate) mod keyword_like_name;
pub(crate) mod macro_splits_identifier;
pub(crate) mod mixed_phong_normals;
pub(crate) mod non_planar_polygon;
pub(crate) mod numbers_run_together;
pub(crate) mod object_redefined;
pub(crate) mod overlapping_aggregate_operand;
pub(crate) mod overridden_setting;
pub(crate) mod oversized_grid;
pub(crate) mod planar_map_origin_ignored;
pub(crate) mod rejected_csg_operand;
pub(crate) mod repeated_shadowtransp;
pub(crate) mod single_object_grid;
pub(crate) mod slash_comment;
pub(crate) mod spot_without_angles;
pub(crate) mod unclosed_csg_operand;
pub(crate) mod unused_object;
pub(crate) mod unused_suppression;
pub(crate) mod unused_surface;
pub(crate) mod unused_variable;

use super::code as c;
use super::context::Checker;
use crate::scene::{AggregateKind, Node, NodeId, NodeKind};

/// Hooks for one reachable node of the arena.
pub(crate) fn node_hooks(cx: &mut Checker, id: NodeId, node: &Node) {
    match &node.kind {
        NodeKind::Aggregate(agg) if agg.kind.is_csg() => {
            if cx.enabled(&c::UNCLOSED_CSG_OPERAND) {
                unclosed_csg_operand::csg(cx, id, agg);
            }
            if cx.enabled(&c::OVERLAPPING_AGGREGATE_OPERAND) {
                overlapping_aggregate_operand::csg(cx, id, agg);
            }
            if cx.enabled(&c::COINCIDENT_CSG_FACES) {
                coincident_csg_faces::csg(cx, id, agg);
            }
            if cx.enabled(&c::DISJOINT_CSG_OPERANDS) {
                disjoint_csg_operands::csg(cx, id, agg);
            }
        }
        NodeKind::Aggregate(agg) => {
            if let AggregateKind::Grid { .. } = agg.kind {
                if cx.enabled(&c::OVERSIZED_GRID) {
                    oversized_grid::grid(cx, id, node, agg);
                }
                if cx.enabled(&c::SINGLE_OBJECT_GRID) {
                    single_object_grid::grid(cx, id, node, agg);
                }
            }
            if (cx.enabled(&c::INCONSISTENT_WINDING) || cx.enabled(&c::INSIDE_OUT_MESH))
                && cx.has_face_members(Some(id))
            {
                inconsistent_winding::members(cx, &agg.children);
            }
        }
        _ => {
            if cx.enabled(&c::DEGENERATE_GEOMETRY) {
                degenerate_geometry::node(cx, id, node);
            }
            // Kind first: these run for every primitive of a big scene.
            if matches!(node.kind, NodeKind::Poly(_)) && cx.enabled(&c::NON_PLANAR_POLYGON) {
                non_planar_polygon::node(cx, node);
            }
            if matches!(node.kind, NodeKind::Triangle(_)) && cx.enabled(&c::MIXED_PHONG_NORMALS) {
                mixed_phong_normals::node(cx, node);
            }
        }
    }
    if !node.textures.is_empty() {
        if cx.enabled(&c::PLANAR_MAP_ORIGIN_IGNORED) {
            planar_map_origin_ignored::node(cx, node);
        }
        if cx.enabled(&c::ANIMATED_TEXTURE_TRANSFORM_ORDER) {
            animated_texture_transform_order::node(cx, node);
        }
        if cx.enabled(&c::CHECKER_ON_INTEGER_PLANE) {
            checker_on_integer_plane::node(cx, id, node);
        }
    }
    if !node.transforms.is_empty() && cx.enabled(&c::DEGENERATE_GEOMETRY) {
        degenerate_geometry::transforms(cx, id, node);
    }
}

/// Hooks for the World list (an aggregate without a node). `RS201` runs
/// here unless `coincident_surfaces` is false (the checker runs its walk on
/// a thread of its own and reports it later).
pub(crate) fn world_hooks(cx: &mut Checker, coincident_surfaces: bool) {
    let world = cx.scene.world.clone();
    if (cx.enabled(&c::INCONSISTENT_WINDING) || cx.enabled(&c::INSIDE_OUT_MESH))
        && cx.has_face_members(None)
    {
        inconsistent_winding::members(cx, &world);
    }
    if coincident_surfaces && cx.enabled(&c::COINCIDENT_SURFACES) {
        coincident_surfaces::world(cx);
    }
}

/// The `--deep` rules: one Manifold evaluation of every CSG object, after
/// the fast rules (which they do not repeat).
pub(crate) fn deep_hooks(cx: &mut Checker) {
    let on = [
        c::REJECTED_CSG_OPERAND,
        c::CSG_RESULT_SLIVER,
        c::CSG_KERNEL_REPORT,
    ]
    .map(|code| cx.enabled(&code));
    if !cx.settings.deep || !on.iter().any(|&b| b) || !cx.has_csg() {
        return;
    }
    let options = crate::csg::deep::DeepOptions::default();
    let Some(findings) = crate::csg::deep::deep_check(cx.scene, &options) else {
        cx.deep_unavailable();
        return;
    };
    let unevaluated: std::collections::HashSet<NodeId> = findings
        .iter()
        .filter(|f| !f.evaluated)
        .map(|f| f.node)
        .collect();
    for f in &findings {
        if on[0] {
            rejected_csg_operand::finding(cx, f, &unevaluated);
        }
        if on[1] {
            csg_result_sliver::finding(cx, f);
        }
        if on[2] {
            csg_kernel_report::finding(cx, f);
        }
    }
}

/// What the rules on the text of the files find from the text alone
/// (`None`: the rule is off); see [`text_findings`].
pub(crate) struct TextFound {
    numbers_run_together: Option<Vec<u32>>,
    macro_splits_identifier: Option<Vec<crate::diagnostic::Diagnostic>>,
}

/// Runs the scans of `RS502` and `RS503` (`on`: whether each is enabled).
/// They read only the text, so that the checker can run them on a thread
/// of their own while the scene is analysed; [`scene_hooks`] reports them.
pub(crate) fn text_findings(scene: &crate::scene::Scene, on: [bool; 2]) -> TextFound {
    TextFound {
        numbers_run_together: on[0].then(|| numbers_run_together::find(scene)),
        macro_splits_identifier: on[1].then(|| macro_splits_identifier::find(&scene.source.map)),
    }
}

/// The codes of the rules [`text_findings`] runs, in its order.
pub(crate) const TEXT_RULES: [crate::diagnostic::Code; 2] =
    [c::NUMBERS_RUN_TOGETHER, c::MACRO_SPLITS_IDENTIFIER];

/// A rule's code and its scene hook.
type SceneHook = (crate::diagnostic::Code, fn(&mut Checker));

/// The rules with a scene hook, in the order they report.
const SCENE_RULES: [SceneHook; 12] = [
    (c::FOV_OUT_OF_RANGE, fov_out_of_range::scene),
    (c::SPOT_WITHOUT_ANGLES, spot_without_angles::scene),
    (c::REPEATED_SHADOWTRANSP, repeated_shadowtransp::scene),
    (c::FOGDECK_NO_EFFECT, fogdeck_no_effect::scene),
    (c::OVERRIDDEN_SETTING, overridden_setting::scene),
    (c::UNUSED_OBJECT, unused_object::scene),
    (c::UNUSED_SURFACE, unused_surface::scene),
    (c::UNUSED_VARIABLE, unused_variable::scene),
    (c::OBJECT_REDEFINED, object_redefined::scene),
    (c::KEYWORD_LIKE_NAME, keyword_like_name::scene),
    (
        c::HEIGHTFIELD_IGNORES_APPLYSURF,
        heightfield_ignores_applysurf::scene,
    ),
    (c::SLASH_COMMENT, slash_comment::scene),
];

/// Hooks for everything that is not an object: camera, options, lights,
/// atmosphere, names, the text of the files (`text`: what
/// [`text_findings`] found).
pub(crate) fn scene_hooks(cx: &mut Checker, text: TextFound) {
    for (code, hook) in SCENE_RULES {
        if cx.enabled(&code) {
            hook(cx);
        }
    }
    if let Some(found) = text.numbers_run_together {
        numbers_run_together::report(cx, &found);
    }
    for d in text.macro_splits_identifier.into_iter().flatten() {
        cx.push(d);
    }
}

pub(crate) use super::context::{is_face_member, side};

/// `a sphere`, `an object`: the kind with its article.
pub(crate) fn a_kind(kind: &str) -> String {
    let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} `{kind}`")
}

/// Shortest decimal text for a number, as a fix writes it.
pub(crate) fn number_text(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        return format!("{}", v as i64);
    }
    let s = format!("{v}");
    if s.contains('e') {
        return format!("{v:.6}");
    }
    s
}
