//! The `lint --deep` library API on fixtures.

use std::path::Path;

use rayshade::csg::deep::{deep_check, to_diagnostics, DeepOptions, Rejection, Status};
use rayshade::diagnostic::codes;
use rayshade::load::{load_scene, LoadOptions};

#[test]
fn deep_findings_per_csg_node() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/in/export/deep.ray");
    let loaded = load_scene(&path, &LoadOptions::default()).expect("readable");
    let scene = &loaded.scene;
    let f = deep_check(scene, &DeepOptions::default()).expect("built with csg");
    assert_eq!(f.len(), 3);
    // The triangle is open: NotManifold, not evaluated.
    assert!(!f[0].evaluated);
    assert_eq!(f[0].operands[0].report.status, Status::NoError);
    assert_eq!(f[0].operands[1].report.status, Status::NotManifold);
    assert_eq!(
        f[0].operands[1].report.rejection,
        Some(Rejection::Kernel(Status::NotManifold))
    );
    assert_eq!(f[0].operands[1].report.edges.boundary, 3);
    // The thin wall: evaluated, one sliver about 1e-5 thick.
    assert!(f[1].evaluated);
    assert_eq!(f[1].slivers.len(), 1, "{:?}", f[1].slivers);
    assert!(f[1].slivers[0].thickness < 1e-4);
    // The torus: genus 1 operand, a half torus left (genus 0).
    assert!(f[2].evaluated);
    assert_eq!(f[2].operands[0].report.genus, 1);
    assert_eq!(f[2].genus, 0);
    assert!(f[2].operands[0].report.signed_volume > 0.0);
    assert!(f[2].slivers.is_empty());
    // Spans point at the operands.
    assert_eq!(
        scene.text(f[0].operands[1].span).split_whitespace().next(),
        Some("triangle")
    );
    let d = to_diagnostics(scene, &f);
    let codes_found: Vec<_> = d.iter().map(|d| d.code.code).collect();
    assert_eq!(
        codes_found,
        vec![codes::CSG_OPERAND_REJECTED.code, codes::CSG_SLIVER.code]
    );
}
