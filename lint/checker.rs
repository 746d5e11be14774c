//! The checker: walks the scene once and calls the enabled rules.
//!
//! Rules never walk the scene themselves (ruff's design, STYLE.md §2): the
//! checker visits every reachable node of the arena once, in arena order
//! (children before their aggregates, so nested CSG is analysed before the
//! CSG that contains it), then the World list as an aggregate of its own,
//! then the scene-wide items (camera, options, lights, names, text). For
//! each it calls the hooks of the rules that are enabled. Shared analyses
//! come from [`Analysis`]; reporting helpers build [`Diagnostic`]s with
//! labels resolved through the unit's source map, and fixes whose edits are
//! only offered on text the user wrote verbatim (not produced by a macro).

use super::analysis::Analysis;
use super::context::Checker;
use super::{code, rules, LintSettings};
use crate::diagnostic::{Code, Diagnostic};
use crate::parallel::{self, worth_splitting, Work};
use crate::scene::{NodeId, Scene};

/// Runs the enabled rules; returns their findings.
///
/// In a big scene the walk of `RS201` (every primitive the World renders,
/// with its transform) is most of the work, and reads only the scene and
/// its transforms: it runs on a second thread while the other rules run
/// here. Its findings are put where they would be without the thread (after
/// the World's other hooks), so the output does not depend on it.
pub(crate) fn run(scene: &Scene, enabled: &[bool], settings: &LintSettings) -> Vec<Diagnostic> {
    let on = |code: &Code| {
        super::RULES
            .iter()
            .zip(enabled)
            .any(|(r, &on)| on && r.code.code == code.code)
    };
    let threaded =
        on(&code::COINCIDENT_SURFACES) && worth_splitting(Work::Nodes(scene.nodes.len()));
    let text_on = rules::TEXT_RULES.map(|c| on(&c));
    // The scans of the text (tens of megabytes in a big scene) need nothing
    // else: they run while the scene is analysed, which the other rules
    // wait for.
    let text_apart = worth_splitting(Work::TextBytes(scene.source.text.len()));
    let text = || rules::text_findings(scene, text_on);
    let (text, (walk, cx)) = parallel::join(text_apart, text, || {
        let an = Analysis::new(scene);
        // Started before the checker's own set-up (reachability, CSG
        // parents), which it does not need.
        let walk = threaded.then(|| {
            let transforms = an.transforms();
            let scale = rules::coincident_surfaces::Scale::of(&an);
            move || rules::coincident_surfaces::gather(&transforms, scale)
        });
        let rules = || rules_on_this_thread(scene, an, enabled, settings, threaded);
        match walk {
            Some(walk) => {
                let (walk, cx) = parallel::join(true, walk, rules);
                (Some(walk), cx)
            }
            None => (None, rules()),
        }
    });
    let (mut cx, world_end) = cx;
    rules::scene_hooks(&mut cx, text);
    if let Some(found) = walk {
        let later = cx.out.split_off(world_end);
        rules::coincident_surfaces::report(&mut cx, found);
        cx.out.extend(later);
    }
    cx.out
}

/// The rules' pass over the arena and their World and deep hooks: all but
/// the scene hooks, which need the text findings. Returns the checker and
/// where the World hooks' findings end.
fn rules_on_this_thread<'s>(
    scene: &'s Scene,
    an: Analysis<'s>,
    enabled: &'s [bool],
    settings: &'s LintSettings,
    threaded: bool,
) -> (Checker<'s>, usize) {
    let mut cx = Checker::new(scene, an, enabled, settings);
    // The one pass over the arena: what every node uses, and the hooks of
    // the reachable ones.
    for (i, node) in scene.nodes.iter().enumerate() {
        cx.uses.note(node);
        if !cx.reachable[i] {
            continue;
        }
        let id = NodeId(i as u32);
        rules::node_hooks(&mut cx, id, node);
    }
    rules::world_hooks(&mut cx, !threaded);
    let world_end = cx.out.len();
    rules::deep_hooks(&mut cx);
    (cx, world_end)
}
