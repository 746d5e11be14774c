//! CSG results against the analytic CSG: for the examples (csg.ray,
//! solids.ray, the guide's square cup and box-minus-union) the Manifold
//! volume of each top-level solid matches a Monte-Carlo estimate from
//! point membership of the analytic primitives within 2 %.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use glam::DVec3;
use rayshade::converters::{mesh_scene, ConvertOptions};
use rayshade::csg::manifold::ManifoldKernel;
use rayshade::csg::{check_operand, CsgKernel};
use rayshade::diagnostic::{codes, Diagnostics};
use rayshade::lint::config::{build_settings, Overrides};
use rayshade::lint::lint_loaded;
use rayshade::load::{load_scene, LoadOptions};
use rayshade::proc::mesh::Aabb;
use rayshade::proc::scene_mesh::MeshScene;
use rayshade::proc::tessellate::{blob_field, canonical_frame};
use rayshade::scene::transform::Xform;
use rayshade::scene::{AggregateKind, NodeId, NodeKind, Scene};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
}

fn xform(scene: &Scene, id: NodeId) -> Xform {
    Xform::compose(&scene.node(id).transforms, &scene.exprs, 0.0, 0.0).unwrap()
}

/// Whether `p` (in the node's coordinates, before its own transforms) is
/// inside the analytic solid of node `id`. Open primitives enclose
/// nothing, except that a cylinder or cone counts as its finite solid (it
/// is capped by discs in the examples).
fn inside(scene: &Scene, id: NodeId, p: DVec3) -> bool {
    let node = scene.node(id);
    match &node.kind {
        NodeKind::Sphere { radius, center } => (p - *center).length() < *radius,
        NodeKind::Box { corner1, corner2 } => {
            let (lo, hi) = (corner1.min(*corner2), corner1.max(*corner2));
            p.cmpgt(lo).all() && p.cmplt(hi).all()
        }
        NodeKind::Torus {
            major,
            minor,
            center,
            axis,
        } => {
            let f = canonical_frame(*center, *axis, 1.0, 1.0).inverse().unwrap();
            let q = f.point(p);
            let rho = (q.x * q.x + q.y * q.y).sqrt();
            (rho - major).powi(2) + q.z * q.z < minor * minor
        }
        NodeKind::Blob(b) => blob_field(b, p).0 > b.threshold,
        NodeKind::Cylinder { radius, base, top } => in_cone(p, *base, *radius, *top, *radius),
        NodeKind::Cone {
            base_radius,
            base,
            top_radius,
            top,
        } => in_cone(p, *base, *base_radius, *top, *top_radius),
        NodeKind::Aggregate(a) => {
            let child = |k: usize| {
                let c = a.children[k];
                inside(scene, c, xform(scene, c).inv.point(p))
            };
            match a.kind {
                AggregateKind::List | AggregateKind::Grid { .. } | AggregateKind::Union => {
                    (0..a.children.len()).any(child)
                }
                AggregateKind::Intersect => child(0) && child(1),
                AggregateKind::Difference => child(0) && !child(1),
            }
        }
        NodeKind::Instance { object } => {
            let root = scene.object(*object).root;
            inside(scene, root, xform(scene, root).inv.point(p))
        }
        _ => false,
    }
}

fn in_cone(p: DVec3, b: DVec3, rb: f64, t: DVec3, rt: f64) -> bool {
    let axis = t - b;
    let len = axis.length();
    let a = axis / len;
    let s = (p - b).dot(a);
    if s < 0.0 || s > len {
        return false;
    }
    let r = rb + (rt - rb) * s / len;
    (p - b - a * s).length() < r
}

/// A deterministic Monte-Carlo volume of `inside` over a box.
fn monte_carlo(b: Aabb, samples: usize, mut inside: impl FnMut(DVec3) -> bool) -> f64 {
    let mut state = 0x2545F4914F6CDD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let size = b.size();
    let mut hits = 0usize;
    for _ in 0..samples {
        let p = b.min + DVec3::new(next() * size.x, next() * size.y, next() * size.z);
        if inside(p) {
            hits += 1;
        }
    }
    hits as f64 / samples as f64 * size.x * size.y * size.z
}

/// Checks every top-level solid of a scene (CSG results and closed
/// primitives); returns how many were checked.
fn check_scene(path: &Path) -> usize {
    let loaded = load_scene(path, &LoadOptions::default()).expect("readable");
    assert!(
        !loaded.diagnostics.has_errors(),
        "{:?}",
        loaded.diagnostics.as_slice()
    );
    let scene = &loaded.scene;
    let mut diags = Diagnostics::new();
    let ms: MeshScene = mesh_scene(scene, &ConvertOptions::default(), &mut diags);
    for d in diags.iter() {
        assert_ne!(d.code, codes::CSG_OPERAND_REJECTED, "{}", d.message);
    }
    let k = ManifoldKernel;
    let mut checked = 0;
    ms.walk(|_, node, world| {
        let (Some(m), Some(src)) = (node.mesh, node.source) else {
            return;
        };
        let kind = &scene.node(src).kind;
        let is_solid =
            matches!(kind, NodeKind::Aggregate(a) if a.kind.is_csg()) || kind.is_closed_primitive();
        if !is_solid {
            return;
        }
        // The leaf's mesh in world coordinates, and the scene node's world
        // map (the leaf may carry a recentring offset).
        let mut mesh = ms.meshes[m as usize].mesh.clone();
        let inv = world.inverse().unwrap();
        mesh.transform(world, &inv);
        let (solid, report) = check_operand(&k, &mesh);
        let solid = solid.unwrap_or_else(|| panic!("{}: {report:?}", path.display()));
        let volume = k.volume(&solid);
        let mut b = mesh.bounds();
        let pad = b.size() * 0.05;
        b.min -= pad;
        b.max += pad;
        // World → the scene node's own coordinates: find its world map by
        // walking the scene graph from the world list.
        let to_local = world_of(scene, src).expect("reachable").inv;
        let mc = monte_carlo(b, 400_000, |p| inside(scene, src, to_local.point(p)));
        let rel = (volume - mc).abs() / mc;
        assert!(
            rel < 0.02,
            "{} {}: Manifold {volume} vs Monte Carlo {mc}",
            path.display(),
            kind.name()
        );
        checked += 1;
    });
    checked
}

/// The world map of a scene node reached from the world list (first path).
fn world_of(scene: &Scene, target: NodeId) -> Option<Xform> {
    fn go(scene: &Scene, id: NodeId, parent: Xform, target: NodeId) -> Option<Xform> {
        let x = xform(scene, id).then(&parent);
        if id == target {
            return Some(x);
        }
        match &scene.node(id).kind {
            NodeKind::Aggregate(a) => a.children.iter().find_map(|&c| go(scene, c, x, target)),
            NodeKind::Instance { object } => go(scene, scene.object(*object).root, x, target),
            _ => None,
        }
    }
    scene
        .world
        .iter()
        .find_map(|&w| go(scene, w, Xform::IDENTITY, target))
}

#[test]
fn csg_ray_matches_monte_carlo() {
    let n = check_scene(&example("../shared/corpus/rayshade4-examples/csg.ray"));
    assert_eq!(n, 1, "the wood block");
}

#[test]
fn solids_ray_matches_monte_carlo() {
    let n = check_scene(&example("../shared/corpus/rayshade4-examples/solids.ray"));
    assert!(n >= 1);
}

#[test]
fn square_cup_matches_monte_carlo() {
    assert_eq!(check_scene(&example("tests/in/export/square-cup.ray")), 1);
}

#[test]
fn box_minus_union_matches_monte_carlo() {
    assert_eq!(
        check_scene(&example("tests/in/export/box-minus-union.ray")),
        2
    );
}

#[test]
fn overlapping_list_operand_is_reported() {
    let loaded = load_scene(
        &example("tests/in/export/box-minus-union.ray"),
        &LoadOptions::default(),
    )
    .expect("readable");
    let mut diags = Diagnostics::new();
    let _ = mesh_scene(&loaded.scene, &ConvertOptions::default(), &mut diags);
    let hits: Vec<_> = diags
        .iter()
        .filter(|d| d.code == codes::OVERLAPPING_OPERAND_PIECES)
        .collect();
    assert_eq!(hits.len(), 1, "only the `list` version");
    assert_eq!(hits[0].primary().map(|s| s.file.0), Some(0));
}

/// The two members a diagnostic names, as (file, byte offset) of each,
/// from its labels `at` and `at + 1`.
fn member_pair(d: &rayshade::diagnostic::Diagnostic, at: usize) -> MemberPair {
    let place = |l: &rayshade::diagnostic::Label| (l.span.file.0, l.span.start);
    (place(&d.labels[at]), place(&d.labels[at + 1]))
}

/// The pairs of members lint's RS102 names for `path` (its primary label
/// and the next).
fn lint_pairs(path: &Path) -> BTreeSet<MemberPair> {
    let settings = build_settings(
        None,
        &Overrides {
            select: Some(vec!["RS102".into()]),
            ..Overrides::default()
        },
    )
    .expect("RS102 exists");
    let loaded = load_scene(path, &LoadOptions::default()).expect("readable");
    lint_loaded(loaded, &settings)
        .diagnostics
        .iter()
        .filter(|d| d.code.code == "RS102")
        .map(|d| member_pair(d, 0))
        .collect()
}

/// Convert's RS911 warnings for `path`.
fn convert_overlaps(path: &Path) -> Vec<rayshade::diagnostic::Diagnostic> {
    let loaded = load_scene(path, &LoadOptions::default()).expect("readable");
    let mut diags = Diagnostics::new();
    let _ = mesh_scene(&loaded.scene, &ConvertOptions::default(), &mut diags);
    diags
        .iter()
        .filter(|d| d.code == codes::OVERLAPPING_OPERAND_PIECES)
        .cloned()
        .collect()
}

/// The pairs of members convert's RS911 names for `path` (after the
/// operand's label).
fn convert_pairs(path: &Path) -> BTreeSet<MemberPair> {
    convert_overlaps(path)
        .iter()
        .map(|d| {
            assert_eq!(d.labels.len(), 3, "operand and both members: {d:?}");
            member_pair(d, 1)
        })
        .collect()
}

type MemberPair = ((u32, u32), (u32, u32));

#[test]
fn lint_and_convert_agree_on_overlapping_list_operands() {
    // The examples' csg.ray: `s1`'s two cylinders overlap, but `s3`'s box
    // subtracts the whole overlap; the reference shows no internal
    // surface, so neither lint nor convert reports one.
    let csg = example("../shared/corpus/rayshade4-examples/csg.ray");
    let (lint, convert) = (lint_pairs(&csg), convert_overlaps(&csg));
    assert!(lint.is_empty(), "{lint:?}");
    assert!(convert.is_empty(), "{convert:?}");
    // The guide's box minus a list of two spheres: both report the list
    // version (second object), with the same two spheres.
    let guide = example("tests/in/export/box-minus-union.ray");
    let (lint, convert) = (lint_pairs(&guide), convert_pairs(&guide));
    assert_eq!(lint.len(), 1);
    assert_eq!(lint, convert);
    // The rule's fixture: two that show, and overlaps the cutter never
    // reaches or removes whole, which neither reports.
    let fixture = example("tests/fixtures/lint/RS102.ray");
    let (lint, convert) = (lint_pairs(&fixture), convert_pairs(&fixture));
    assert_eq!(lint.len(), 2, "{lint:?}");
    assert_eq!(lint, convert);
}

#[test]
fn an_undecided_overlap_is_still_reported_by_convert() {
    // Tori are not modelled by lint's analysis: lint stays silent rather
    // than guess, convert says what it measured and that it is not decided.
    let path = example("tests/in/export/overlap-undecided.ray");
    let lint = lint_pairs(&path);
    assert!(lint.is_empty(), "{lint:?}");
    let hits = convert_overlaps(&path);
    assert_eq!(hits.len(), 1, "{hits:?}");
    assert!(
        hits[0].message.contains("not decided"),
        "{}",
        hits[0].message
    );
    assert_eq!(
        hits[0].labels.len(),
        1,
        "the operand only: no pair is known"
    );
}

#[test]
fn the_cup_keeps_both_surfaces() {
    let loaded = load_scene(
        &example("tests/in/export/square-cup.ray"),
        &LoadOptions::default(),
    )
    .expect("readable");
    let mut diags = Diagnostics::new();
    let ms = mesh_scene(&loaded.scene, &ConvertOptions::default(), &mut diags);
    let mesh = ms
        .meshes
        .iter()
        .find(|m| m.name == "difference")
        .expect("the cup");
    let mut surfaces: Vec<u32> = mesh
        .mesh
        .tri_source
        .iter()
        .map(|&s| {
            ms.materials[mesh.mesh.sources[s as usize].material as usize]
                .surface
                .0
        })
        .collect();
    surfaces.sort();
    surfaces.dedup();
    assert_eq!(
        surfaces.len(),
        2,
        "outer and inner walls keep their surfaces"
    );
}
