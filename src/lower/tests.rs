//! Tests of the lowering, end to end through the parser on small inline
//! scenes, plus the corpus.

use std::sync::Arc;

use super::*;
use crate::diagnostic::Diagnostic;
use crate::scene::{NodeKind, Scene};

struct Out {
    unit: Arc<SourceUnit>,
    scene: Scene,
    diags: Vec<Diagnostic>,
}

fn lower_with(text: &str, options: &LowerOptions) -> Out {
    let unit = Arc::new(SourceUnit::from_text("t.ray", text));
    let mut diags = Diagnostics::new();
    let scene = lower_unit(unit.clone(), LexOptions::default(), options, &mut diags);
    Out {
        unit,
        scene,
        diags: diags.into_vec(),
    }
}

fn lower(text: &str) -> Out {
    lower_with(text, &LowerOptions::default())
}

impl Out {
    /// `CODE@line:col` of every diagnostic, in order.
    fn found(&self) -> Vec<String> {
        self.diags
            .iter()
            .map(|d| match d.primary() {
                Some(s) => {
                    let p = self.unit.map.position(s);
                    format!("{}@{}:{}", d.code.code, p.line, p.column)
                }
                None => d.code.code.to_string(),
            })
            .collect()
    }

    fn codes(&self) -> Vec<&'static str> {
        self.diags.iter().map(|d| d.code.code).collect()
    }

    fn errors(&self) -> Vec<String> {
        self.diags
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .map(|d| format!("{}: {}", d.code.code, d.message))
            .collect()
    }

    fn first(&self, code: &str) -> &Diagnostic {
        self.diags
            .iter()
            .find(|d| d.code.code == code)
            .unwrap_or_else(|| panic!("no {code} in {:?}", self.found()))
    }

    fn world_kinds(&self) -> Vec<&'static str> {
        self.scene
            .world
            .iter()
            .map(|&id| self.scene.node(id).kind.name())
            .collect()
    }

    fn count(&self, kind: &str) -> usize {
        self.scene
            .primitive_counts()
            .into_iter()
            .find(|(k, _)| *k == kind)
            .map_or(0, |(_, n)| n)
    }
}

const SPHERE: &str = "sphere 1 0 0 0\n";

#[test]
fn smoke() {
    let o = lower(SPHERE);
    assert!(o.diags.is_empty(), "{:?}", o.found());
    assert_eq!(o.world_kinds(), vec!["sphere"]);
    match o.scene.node(o.scene.world[0]).kind {
        NodeKind::Sphere { radius, center } => {
            assert_eq!(radius, 1.0);
            assert_eq!(center, glam::DVec3::ZERO);
        }
        _ => panic!(),
    }
}

/// Prints every diagnostic of the corpus (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn sweep_corpus() {
    for dir in ["../shared/corpus/rayshade4-examples", "../shared/corpus/spd"] {
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
        entries.sort();
        for path in entries {
            if path.extension().and_then(|e| e.to_str()) != Some("ray") {
                continue;
            }
            let loaded = crate::load::load_scene(&path, &Default::default()).unwrap();
            let mut counts = std::collections::BTreeMap::new();
            for d in loaded.diagnostics.iter() {
                *counts.entry((d.code.code, d.severity.as_str(), d.message.clone())).or_insert(0) += 1;
            }
            println!("== {} prims={:?} lights={} world={}", path.display(), loaded.scene.primitive_counts(), loaded.scene.lights.len(), loaded.scene.world.len());
            for ((c, s, m), n) in counts.iter().take(12) {
                println!("   {n:5} {c} {s} {m}");
            }
        }
    }
}
