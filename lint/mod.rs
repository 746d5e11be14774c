//! The linter: rules that find what makes rayshade scenes render wrong.
//!
//! * The rule table is [`RULES`]: one [`Rule`] per code, with its kebab-case
//!   name, default severity, status and fix availability. Codes are grouped
//!   by hundreds: `RS1xx` CSG, `RS2xx` geometry, `RS3xx` names and
//!   structure, `RS4xx` view, options and the reference's quirks, `RS5xx`
//!   files and text (see `docs/rules/index.md`, generated from this table).
//! * Each rule is one file under `lint/rules/`, whose `//!` doc comment
//!   (`## What it does`, `## Why is this bad?`, `## Example`, `## Fix
//!   safety`) is the rule's documentation: `rayshade lint --explain` prints
//!   it and `docs/rules/<CODE>.md` is generated from it ([`docs`]).
//! * Rules do not walk the scene: [`checker`] walks it once and calls the
//!   enabled rules' hooks. Shared analyses (transforms, bounds, the scene's
//!   size, planar faces, meshes) live in [`analysis`].
//! * [`lint_loaded`] runs the rules on a loaded scene and merges their
//!   findings with the front end's (`RS0xx`), then applies the selection,
//!   severity overrides ([`config`]) and inline suppressions ([`suppress`]).
//!   Fixes are text edits on the original files ([`fix`]).

pub mod analysis;
pub(crate) mod checker;
pub mod config;
pub(crate) mod context;
pub mod docs;
pub mod fix;
pub mod output;
pub mod rules;
pub mod suppress;

use crate::diagnostic::{codes, Code, Diagnostic, Diagnostics, Severity};
use crate::load::Loaded;
use crate::parallel::{self, Work};

pub use config::{LintSettings, Selection};

/// Whether a rule is ready for everyone (ruff's stable/preview/deprecated).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Enabled by default.
    Stable,
    /// Only run when selected explicitly (by its code, name or `--preview`).
    Preview,
    /// Kept so that configurations naming it still work; does nothing.
    Deprecated,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Stable => "stable",
            Status::Preview => "preview",
            Status::Deprecated => "deprecated",
        }
    }
}

/// Whether a rule's findings come with fixes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixAvailability {
    None,
    Sometimes,
    Always,
}

impl FixAvailability {
    pub fn as_str(self) -> &'static str {
        match self {
            FixAvailability::None => "no",
            FixAvailability::Sometimes => "sometimes",
            FixAvailability::Always => "always",
        }
    }
}

/// One lint rule: its code (number, name, default severity, summary), its
/// status, whether it offers fixes, and its source file (whose `//!` doc
/// comment is the rule's documentation).
#[derive(Clone, Copy, Debug)]
pub struct Rule {
    pub code: Code,
    pub status: Status,
    pub fix: FixAvailability,
    /// Front-end codes whose findings this rule reports better: they are left
    /// out of lint output while this rule is enabled.
    pub supersedes: &'static [Code],
    /// The rule's source text (`include_str!`), for its documentation.
    source: &'static str,
}

impl Rule {
    /// The rule's documentation: the `//!` comment at the top of its file,
    /// without the comment markers.
    pub fn doc(&self) -> String {
        let mut out = String::new();
        for line in self.source.lines() {
            let Some(rest) = line.strip_prefix("//!") else {
                break;
            };
            out.push_str(rest.strip_prefix(' ').unwrap_or(rest));
            out.push('\n');
        }
        out
    }
}

macro_rules! rules {
    ($( $ident:ident = $code:literal, $name:literal, $sev:ident, $status:ident, $fix:ident, $file:literal,
        [$($sup:ident),*], $summary:literal; )*) => {
        /// The codes of the lint rules, as [`Code`]s for diagnostics.
        pub mod code {
            use crate::diagnostic::{Code, Severity};
            $( pub const $ident: Code = Code { code: $code, name: $name, severity: Severity::$sev, summary: $summary }; )*
        }
        /// Every lint rule, in code order.
        pub const RULES: &[Rule] = &[$(
            Rule {
                code: code::$ident,
                status: Status::$status,
                fix: FixAvailability::$fix,
                supersedes: &[$(codes::$sup),*],
                source: include_str!(concat!("rules/", $file, ".rs")),
            }
        ),*];
    };
}

rules! {
    // ---- RS1xx: constructive solid geometry (LANGUAGE.md §12.5, §17.9)
    UNCLOSED_CSG_OPERAND = "RS101", "unclosed-csg-operand", Warning, Stable, None,
        "unclosed_csg_operand", [OPEN_CSG_OPERAND],
        "a CSG operand that does not enclose a volume, at any depth of the tree";
    OVERLAPPING_AGGREGATE_OPERAND = "RS102", "overlapping-aggregate-operand", Warning, Stable, Sometimes,
        "overlapping_aggregate_operand", [],
        "a `list` or `grid` of overlapping solids used as a CSG operand (internal surfaces)";
    COINCIDENT_CSG_FACES = "RS103", "coincident-csg-faces", Warning, Stable, Sometimes,
        "coincident_csg_faces", [],
        "coplanar overlapping faces of the two operands of a CSG object (speckles)";
    DISJOINT_CSG_OPERANDS = "RS104", "disjoint-csg-operands", Warning, Stable, None,
        "disjoint_csg_operands", [],
        "an `intersect` of operands that do not meet, or a `difference` that removes nothing";
    REJECTED_CSG_OPERAND = "RS105", "rejected-csg-operand", Warning, Stable, None,
        "rejected_csg_operand", [],
        "(--deep) a CSG operand the Manifold kernel does not accept as a closed, outward solid";
    CSG_RESULT_SLIVER = "RS106", "csg-result-sliver", Warning, Stable, None,
        "csg_result_sliver", [],
        "(--deep) a near-zero-thickness piece in the result of a CSG object";
    CSG_KERNEL_REPORT = "RS107", "csg-kernel-report", Hint, Stable, None,
        "csg_kernel_report", [],
        "(--deep) the Manifold kernel's status, genus and volume of a CSG object's operands";

    // ---- RS2xx: geometry
    COINCIDENT_SURFACES = "RS201", "coincident-surfaces", Warning, Stable, None,
        "coincident_surfaces", [],
        "identical primitives, or coplanar overlapping faces with different surfaces (z-fighting)";
    INCONSISTENT_WINDING = "RS202", "inconsistent-winding", Warning, Stable, Always,
        "inconsistent_winding", [],
        "faces of a closed mesh whose vertex order disagrees with their neighbours'";
    INSIDE_OUT_MESH = "RS203", "inside-out-mesh", Warning, Stable, Always,
        "inside_out_mesh", [],
        "a closed mesh whose faces all point inward (negative volume)";
    MIXED_PHONG_NORMALS = "RS204", "mixed-phong-normals", Warning, Stable, None,
        "mixed_phong_normals", [],
        "a Phong triangle whose vertex normals point to different sides of it";
    DEGENERATE_GEOMETRY = "RS205", "degenerate-geometry", Warning, Stable, Sometimes,
        "degenerate_geometry", [],
        "geometry the reference keeps but that cannot render as meant";
    NON_PLANAR_POLYGON = "RS206", "non-planar-polygon", Warning, Stable, None,
        "non_planar_polygon", [],
        "a `poly` whose vertices do not lie in one plane";

    // ---- RS3xx: names and structure
    UNUSED_OBJECT = "RS301", "unused-object", Warning, Stable, None,
        "unused_object", [],
        "a named object that is never instanced";
    UNUSED_SURFACE = "RS302", "unused-surface", Info, Stable, None,
        "unused_surface", [],
        "a named surface that is never used";
    UNUSED_VARIABLE = "RS303", "unused-variable", Info, Stable, None,
        "unused_variable", [],
        "a `define`d variable that is never used";
    OBJECT_REDEFINED = "RS304", "object-redefined", Info, Stable, None,
        "object_redefined", [],
        "a `name` given again (later `object`s get the new one)";
    KEYWORD_LIKE_NAME = "RS305", "keyword-like-name", Warning, Stable, None,
        "keyword_like_name", [],
        "a name that looks like a keyword or a predefined symbol";
    OVERSIZED_GRID = "RS306", "oversized-grid", Warning, Stable, None,
        "oversized_grid", [],
        "a `grid` with far more voxels than objects (memory and time)";
    SINGLE_OBJECT_GRID = "RS307", "single-object-grid", Info, Stable, Always,
        "single_object_grid", [],
        "a `grid` holding one object";
    HEIGHTFIELD_IGNORES_APPLYSURF = "RS308", "heightfield-ignores-applysurf", Warning, Stable, None,
        "heightfield_ignores_applysurf", [],
        "a `heightfield` without a surface where `applysurf` is in effect (it is not applied)";

    // ---- RS4xx: view, options and the reference's quirks (LANGUAGE.md §6-§11, §20)
    FOV_OUT_OF_RANGE = "RS401", "fov-out-of-range", Error, Stable, None,
        "fov_out_of_range", [],
        "a field of view outside (0°, 180°)";
    SPOT_WITHOUT_ANGLES = "RS402", "spot-without-angles", Warning, Stable, Always,
        "spot_without_angles", [],
        "a spot light without its cone angles (the reference gives no light)";
    REPEATED_SHADOWTRANSP = "RS403", "repeated-shadowtransp", Warning, Stable, Always,
        "repeated_shadowtransp", [],
        "`shadowtransp` written more than once (each one toggles)";
    PLANAR_MAP_ORIGIN_IGNORED = "RS404", "planar-map-origin-ignored", Warning, Stable, None,
        "planar_map_origin_ignored", [],
        "a `map planar` origin, which the reference ignores";
    FOGDECK_NO_EFFECT = "RS405", "fogdeck-no-effect", Warning, Stable, None,
        "fogdeck_no_effect", [],
        "a `fogdeck`, which has no visible effect in the reference";
    ANIMATED_TEXTURE_TRANSFORM_ORDER = "RS406", "animated-texture-transform-order", Warning, Stable, None,
        "animated_texture_transform_order", [],
        "texture transforms with a time-varying step, which the reference applies in reverse";
    CHECKER_ON_INTEGER_PLANE = "RS407", "checker-on-integer-plane", Warning, Stable, None,
        "checker_on_integer_plane", [],
        "a flat surface lying on a cell boundary of its `checker` texture (it flickers)";
    OVERRIDDEN_SETTING = "RS408", "overridden-setting", Info, Stable, None,
        "overridden_setting", [],
        "a viewing or image option given again with another value (the last one wins)";

    // ---- RS5xx: files and text (LANGUAGE.md §2-§3)
    SLASH_COMMENT = "RS501", "slash-comment", Info, Stable, Always,
        "slash_comment", [],
        "a `//` comment, which only works through the C preprocessor";
    NUMBERS_RUN_TOGETHER = "RS502", "numbers-run-together", Warning, Stable, Always,
        "numbers_run_together", [],
        "`3-2` outside parentheses: two numbers, not a subtraction";
    MACRO_SPLITS_IDENTIFIER = "RS503", "macro-splits-identifier", Warning, Stable, None,
        "macro_splits_identifier", [],
        "a macro named like a part of a rayshade identifier (`planet.map`, `my-surf`)";
    UNUSED_SUPPRESSION = "RS590", "unused-suppression", Warning, Stable, Always,
        "unused_suppression", [],
        "a `rayshade: allow(...)` comment that suppresses nothing";
    INVALID_SUPPRESSION = "RS591", "invalid-suppression", Warning, Stable, None,
        "invalid_suppression", [],
        "a comment that looks like a suppression but is not one (`rayshade: alow(RS101)`)";
}

/// Front-end codes whose severity lint changes by default (a configuration
/// or `--severity` can set them back). Surface redefinition is a warning in
/// the reference and in `check`, but generated scenes (the SPD's) redefine
/// on purpose, so for lint it is information, like `RS304` for objects.
pub const FRONT_END_SEVERITY: &[(Code, Severity)] = &[(codes::SURFACE_REDEFINED, Severity::Info)];

/// The rule with this code (`RS101`) or name (`unclosed-csg-operand`).
pub fn find_rule(key: &str) -> Option<&'static Rule> {
    RULES
        .iter()
        .find(|r| r.code.code.eq_ignore_ascii_case(key) || r.code.name == key)
}

/// A lint rule's or a front-end code by number or name.
pub fn find_code(key: &str) -> Option<Code> {
    find_rule(key).map(|r| r.code).or_else(|| codes::find(key))
}

/// Index of a rule in [`RULES`].
pub(crate) fn rule_index(code: &Code) -> Option<usize> {
    RULES.iter().position(|r| r.code.code == code.code)
}

/// What a lint run found in one unit.
pub struct LintResult {
    /// The unit the diagnostics' labels point into.
    pub unit: std::sync::Arc<crate::span::SourceUnit>,
    /// Front-end and rule diagnostics after selection, severity overrides
    /// and suppressions, sorted by place.
    pub diagnostics: Diagnostics,
}

/// Lints a loaded scene: runs the enabled rules and merges their findings
/// with the front end's diagnostics.
pub fn lint_loaded(loaded: Loaded, settings: &LintSettings) -> LintResult {
    lint_loaded_keeping_scene(loaded, settings).0
}

/// [`lint_loaded`], giving the scene back too (the language server keeps
/// it for hovers and completions).
pub fn lint_loaded_keeping_scene(
    loaded: Loaded,
    settings: &LintSettings,
) -> (LintResult, crate::scene::Scene) {
    let Loaded {
        unit,
        scene,
        diagnostics,
    } = loaded;
    let enabled: Vec<bool> = RULES.iter().map(|r| settings.enabled(r)).collect();
    // The suppression comments are read from the files' text (tens of
    // megabytes in a big scene, with none): alongside the rules.
    let text = unit.map.files.iter().map(|f| f.text.len()).sum::<usize>();
    let (found, suppressions) = parallel::join(
        parallel::worth_splitting(Work::TextBytes(text)),
        || checker::run(&scene, &enabled, settings),
        || suppress::Suppressions::read(&unit.map, &scene),
    );
    // Front-end findings a rule reports better are left out while it runs.
    let superseded: Vec<&'static str> = RULES
        .iter()
        .zip(&enabled)
        .filter(|(_, on)| **on)
        .flat_map(|(r, _)| r.supersedes.iter().map(|c| c.code))
        .collect();
    let cap = diagnostics.cap();
    let (front_end, unkept) = diagnostics.into_parts();
    let mut all: Vec<Diagnostic> = Vec::new();
    for d in front_end {
        if superseded.contains(&d.code.code) {
            continue;
        }
        if let Some(d) = settings.apply_front_end(d) {
            all.push(d);
        }
    }
    for d in found {
        all.push(settings.apply_rule(d));
    }
    let mut kept = suppressions.apply(all, &unit.map);
    if enabled[rule_index(&code::UNUSED_SUPPRESSION).unwrap_or(0)] {
        for d in suppressions.unused(&unit.map, settings) {
            kept.push(settings.apply_rule(d));
        }
    }
    if enabled[rule_index(&code::INVALID_SUPPRESSION).unwrap_or(0)] {
        for d in suppressions.invalid() {
            kept.push(settings.apply_rule(d));
        }
    }
    let mut out = Diagnostics::with_cap(cap);
    for d in kept {
        out.push(d);
    }
    // What the front end only counted is counted with the severity lint
    // gives it (it has no place, so no suppression applies to it).
    for u in unkept {
        let severity = match u.code {
            Some(c) if superseded.contains(&c.code) => None,
            Some(c) => settings.front_end_severity(&c, u.severity),
            None => Some(u.severity),
        };
        if let Some(severity) = severity {
            out.count_unkept(u.code, severity, u.count);
        }
    }
    out.sort();
    let result = LintResult {
        unit,
        diagnostics: out,
    };
    (result, scene)
}
