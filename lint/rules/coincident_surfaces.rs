//! ## What it does
//! Looks at everything the World renders outside CSG objects (named objects
//! followed into every instance, transforms applied) for two kinds of
//! coincident surfaces: identical primitives (spheres with the same centre
//! and radius, boxes with the same corners), and planar faces that lie in
//! one plane, overlap, and carry different surfaces — two solids whose
//! faces are flush and face the same way, or a polygon, triangle, disc or
//! plane lying on another face. Distances are compared with a tolerance
//! relative to the scene's size; both places are labelled.
//!
//! ## Why is this bad?
//! Where two surfaces coincide, which one a ray hits first is decided by
//! rounding, pixel by pixel: the image shows a speckled mix of both
//! surfaces ("z-fighting"). An identical copy of a primitive doubles its
//! cost and, with different surfaces, speckles the same way. Faces that
//! touch back to back (a box standing on another) are hidden and not
//! reported, nor are coincident faces with the same surface.
//!
//! ## Example
//! ```text
//! box red   0 0 0  1 1 1
//! poly blue 0 0 1  1 0 1  1 1 1  0 1 1    /* a label on the box top */
//! ```
//! Use instead: lift the label a little off the face (`z = 1.001`).
//!
//! ## Fix safety
//! No fix: which surface should win is a choice.

use crate::lint::analysis::faces::{self, Face};
use std::hash::{Hash, Hasher};

use crate::lint::analysis::similarity_scale;
use crate::lint::analysis::solid::axis_aligned;
use crate::lint::checker::Checker;
use crate::lint::code;
use crate::lint::rules::a_kind;
use crate::scene::{Binding, NodeId, NodeKind, SurfaceId};

/// Primitives followed into instances before giving up.
const BUDGET: usize = 4_000_000;
/// Faces compared.
const FACE_BUDGET: usize = 1_000_000;
/// Findings per kind per file.
const MAX_REPORTS: usize = 20;

pub(crate) fn world(cx: &mut Checker) {
    let tol = cx.an.tol;
    // Copies are exact or nearly so: a fine quantum relative to the scene,
    // checked again relative to the objects' own size below.
    let quantum = (cx.an.size * 1e-9).max(1e-12);
    let q = |v: f64| (v / quantum).round() as i64;
    // (kind, quantized parameters) → primitive, with its path's surface.
    let mut keys: Vec<([i64; 7], NodeId, Option<SurfaceId>)> = Vec::new();
    let mut faces_list: Vec<Face> = Vec::new();
    let mut owners: Vec<(NodeId, Option<SurfaceId>, bool)> = Vec::new();
    let mut count = 0usize;
    let world = cx.scene.world.clone();
    for &top in &world {
        let scene = cx.scene;
        let ok = cx.an.visit(top, true, &mut |node, xf, path| {
            count += 1;
            if count > BUDGET {
                return false;
            }
            let surface = path
                .iter()
                .rev()
                .find_map(|&n| match scene.node(n).surface {
                    Binding::None => None,
                    Binding::Explicit(s) | Binding::Applied(s) => Some(s),
                });
            let textured = path.iter().any(|&n| !scene.node(n).textures.is_empty());
            match &scene.node(node).kind {
                NodeKind::Sphere { radius, center } => {
                    if let Some(s) = similarity_scale(xf) {
                        let c = xf.point(*center);
                        keys.push((
                            [0, q(c.x), q(c.y), q(c.z), q(radius.abs() * s), 0, 0],
                            node,
                            surface,
                        ));
                    }
                }
                NodeKind::Box { corner1, corner2 } => {
                    if axis_aligned(xf) {
                        let (a, b) = (xf.point(*corner1), xf.point(*corner2));
                        let (lo, hi) = (a.min(b), a.max(b));
                        keys.push((
                            [1, q(lo.x), q(lo.y), q(lo.z), q(hi.x), q(hi.y), q(hi.z)],
                            node,
                            surface,
                        ));
                    }
                    if faces_list.len() < FACE_BUDGET {
                        faces::faces_of(&scene.node(node).kind, xf, owners.len(), &mut faces_list);
                        owners.push((node, surface, textured));
                    }
                }
                k @ (NodeKind::Poly(_)
                | NodeKind::Triangle(_)
                | NodeKind::Disc { .. }
                | NodeKind::Plane { .. })
                    if faces_list.len() < FACE_BUDGET =>
                {
                    faces::faces_of(k, xf, owners.len(), &mut faces_list);
                    owners.push((node, surface, textured));
                }
                _ => {}
            }
            true
        });
        if !ok && count > BUDGET {
            break;
        }
    }
    duplicates(cx, keys);
    flush_faces(cx, &faces_list, &owners, tol);
}

fn duplicates(cx: &mut Checker, keys: Vec<([i64; 7], NodeId, Option<SurfaceId>)>) {
    // Sorting a million 7-number keys cost more than the parse: hash them,
    // and sort and compare the keys only of those whose hashes collide.
    let hash = |k: &[i64; 7]| {
        let mut h = crate::lint::analysis::FastHasher::default();
        k.hash(&mut h);
        h.finish()
    };
    let mut seen: crate::lint::analysis::FastMap<u64, u32> = Default::default();
    seen.reserve(keys.len());
    let mut hashed: Vec<(u64, u32)> = Vec::new();
    for (i, k) in keys.iter().enumerate() {
        let h = hash(&k.0);
        match seen.entry(h) {
            std::collections::hash_map::Entry::Vacant(v) => {
                v.insert(i as u32);
            }
            std::collections::hash_map::Entry::Occupied(o) => {
                if *o.get() != u32::MAX {
                    hashed.push((h, *o.get()));
                }
                hashed.push((h, i as u32));
                // Marks the first one as taken.
                let mut o = o;
                o.insert(u32::MAX);
            }
        }
    }
    drop(seen);
    hashed.sort_unstable();
    // Groups of equal keys, as (key index, its copy), in source order.
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < hashed.len() {
        let mut j = i + 1;
        while j < hashed.len() && hashed[j].0 == hashed[i].0 {
            j += 1;
        }
        if j - i > 1 {
            let mut run: Vec<usize> = hashed[i..j].iter().map(|h| h.1 as usize).collect();
            run.sort_unstable_by(|&a, &b| {
                keys[a].0.cmp(&keys[b].0).then(keys[a].1.cmp(&keys[b].1))
            });
            let mut a = 0;
            while a < run.len() {
                let mut b = a + 1;
                while b < run.len() && keys[run[b]].0 == keys[run[a]].0 {
                    b += 1;
                }
                // Instances of one node are the same node, not a copy.
                let first = keys[run[a]].1;
                if let Some(&dup) = run[a + 1..b]
                    .iter()
                    .find(|&&k| keys[k].1 != first && same_size(cx, first, keys[k].1))
                {
                    pairs.push((run[a], dup));
                }
                a = b;
            }
        }
        i = j;
    }
    pairs.sort_unstable_by_key(|&(a, _)| keys[a].1);
    let mut reported = 0usize;
    let mut more = 0usize;
    for &(ka, kd) in &pairs {
        let first = keys[ka].1;
        let dup = &keys[kd];
        {
            if reported < MAX_REPORTS {
                reported += 1;
                let kind = cx.scene.node(first).kind.name();
                let (a, b) = if first < dup.1 {
                    (first, dup.1)
                } else {
                    (dup.1, first)
                };
                let differ = keys[ka].2 != dup.2;
                let mut d = cx.diag(
                    code::COINCIDENT_SURFACES,
                    format!("two identical {}s", kind),
                    cx.scene.node(b).span,
                    format!("this `{kind}` is in the same place as…"),
                );
                d = cx.label(d, cx.scene.node(a).span, format!("…this `{kind}`"));
                d = d.with_help(if differ {
                    "the two have different surfaces and render as a speckled mix; remove one"
                } else {
                    "the copy adds nothing but cost; remove one"
                });
                cx.push(d);
            } else {
                more += 1;
            }
        }
    }
    if more > 0 {
        let d = cx
            .diag(
                code::COINCIDENT_SURFACES,
                format!("{more} more pairs of identical primitives"),
                cx.keyword_span(keys[0].1),
                "in this scene",
            )
            .with_help("remove the copies");
        cx.push(d);
    }
}

fn flush_faces(
    cx: &mut Checker,
    list: &[Face],
    owners: &[(NodeId, Option<SurfaceId>, bool)],
    tol: f64,
) {
    if list.len() < 2 {
        return;
    }
    let solid = |n: NodeId| matches!(cx.scene.node(n).kind, NodeKind::Box { .. });
    let pairs = faces::coincident(list, tol, cx.an.min_area(), |a, b| {
        let (oa, ob) = (&owners[a.tag], &owners[b.tag]);
        if oa.0 == ob.0 {
            return false;
        }
        let differ = oa.1 != ob.1 || oa.2 || ob.2;
        // Two solids touching back to back hide the shared face.
        differ && (!(solid(oa.0) && solid(ob.0)) || a.normal.dot(b.normal) > 0.0)
    });
    for p in pairs.iter().take(MAX_REPORTS) {
        let (na, nb) = (owners[list[p.a].tag].0, owners[list[p.b].tag].0);
        let (a, b) = if na < nb { (na, nb) } else { (nb, na) };
        let (ka, kb) = (cx.scene.node(a).kind.name(), cx.scene.node(b).kind.name());
        let mut d = cx.diag(
            code::COINCIDENT_SURFACES,
            format!(
                "{} lies on a face of {} with another surface",
                a_kind(kb),
                a_kind(ka)
            ),
            cx.scene.node(b).span,
            "this face…",
        );
        d = cx.label(
            d,
            cx.scene.node(a).span,
            format!(
                "…coincides with a face of this one over an area of {}",
                area_text(p.area)
            ),
        );
        d = d.with_help(
            "coincident faces with different surfaces render as a speckled mix (z-fighting); move \
             one a little off the other",
        );
        cx.push(d);
    }
    if pairs.len() > MAX_REPORTS {
        let first = owners[list[pairs[MAX_REPORTS].a].tag].0;
        let d = cx
            .diag(
                code::COINCIDENT_SURFACES,
                format!(
                    "{} more coincident faces with different surfaces",
                    pairs.len() - MAX_REPORTS
                ),
                cx.keyword_span(first),
                "the first of them",
            )
            .with_help("move the faces apart");
        cx.push(d);
    }
}

/// An area with three significant digits.
fn area_text(a: f64) -> String {
    if !a.is_finite() {
        return "the whole face".into();
    }
    let digits = (2 - a.abs().log10().floor() as i32).max(0) as usize;
    format!("{a:.digits$}")
}

/// True if two primitives with equal quantized keys are also equal relative
/// to their own size (tiny objects in a big scene are not copies just
/// because both are small).
fn same_size(cx: &Checker, a: NodeId, b: NodeId) -> bool {
    let ba = crate::lint::analysis::primitive_bounds(&cx.scene.node(a).kind);
    let bb = crate::lint::analysis::primitive_bounds(&cx.scene.node(b).kind);
    match (ba, bb) {
        (Some(x), Some(y)) => {
            let size = x.diagonal().max(y.diagonal());
            (x.min - y.min).length() <= size * 1e-6 && (x.max - y.max).length() <= size * 1e-6
        }
        _ => false,
    }
}
