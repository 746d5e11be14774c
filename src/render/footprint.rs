//! An estimate of the tracer's memory for a scene, from the sizes of the
//! render build's own types ([`super::build`]), without building it.
//!
//! The formula (docs/info.md, "Memory"), with `N` the nodes of the scene
//! model and `size(T)` the size of the build's type `T`:
//!
//! * **nodes**: `(N + 1) · size(RNode)` (one per model node, and the World);
//! * **primitives**: for each primitive the build boxes (torus, blob,
//!   cylinder, cone, triangle, polygon, height field) `size(shape)`, plus a
//!   polygon's projected vertices (16 bytes each), a blob's balls
//!   (`size(Ball)` each) and a height field's samples and min/max pyramid
//!   (`4·n² + 2 · 4 · (n−1)² · 4/3` bytes for an `n × n` field, `n` from the
//!   file's length); `size(Tex)` per texture;
//! * **aggregates**: for each list, grid and the World, `size(Agg)`, plus
//!   per member its entry in the children list (4), its test entry
//!   (`(u32, u32)`, 8), its box (`size(Bounds)`) and test kind
//!   (`size(Fast)`), and for a member without transforms the packed copy
//!   of a triangle (`size(TriTest)`), polygon (`size(PolyTest)`) or sphere
//!   (`size(Sphere)`) that the aggregate keeps for its inline tests;
//! * **bvh**: for an aggregate of more than [`BVH_MIN`] members `m`, the
//!   leaf order (`4·m`) and the 4-wide nodes, as many as the build
//!   reserves: `((2·m / LEAF + 1) / 3 + 1) · size(Wide)`.
//!
//! Instances share their object's nodes, so they cost one node each.
//! **peak** adds what the build of the largest BVH holds for a while on
//! top: its members' build items (`m · ITEM_BYTES`), the binary tree
//! (`(2·m / LEAF + 1) · size(BvhNode)`) and the members' boxes and entries
//! as they are reordered (`m · (size(Bounds) + 8)`). Not counted: image
//! textures' pixels and the per-thread caches of animated transforms.

use std::mem::size_of;

use serde::Serialize;

use super::accel::bvh::{BvhNode, Wide, ITEM_BYTES, LEAF};
use super::build::BVH_MIN;
use super::math::Bounds;
use super::shapes::polygon::{PolyTest, Polygon};
use super::shapes::sphere::Sphere;
use super::shapes::triangle::{TriTest, Triangle};
use super::shapes::{blob, cone, cylinder, heightfield, torus};
use super::texture::Tex;
use super::world::{Agg, Fast, RNode};
use crate::scene::{NodeKind, Scene};

/// The estimate, in bytes, by part.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Footprint {
    pub nodes: u64,
    pub primitives: u64,
    pub aggregates: u64,
    pub bvh: u64,
    /// nodes + primitives + aggregates + bvh: what stays while rendering.
    pub total: u64,
    /// `total` and the largest BVH's build on top: the highest point.
    pub peak: u64,
}

/// Estimates the memory the render build of `scene` takes.
pub fn estimate(scene: &Scene) -> Footprint {
    let mut f = Footprint {
        nodes: (scene.nodes.len() as u64 + 1) * size_of::<RNode>() as u64,
        ..Footprint::default()
    };
    // The most members of a list, grid or the World: its BVH build is the peak.
    let mut largest = scene.world.len();
    for node in &scene.nodes {
        f.primitives += (node.textures.len() * size_of::<Tex>()) as u64;
        f.primitives += primitive_bytes(&node.kind);
        if let NodeKind::Aggregate(a) = &node.kind {
            if !a.kind.is_csg() {
                aggregate_bytes(scene, &a.children, &mut f);
                largest = largest.max(a.children.len());
            }
        }
    }
    aggregate_bytes(scene, &scene.world, &mut f);
    f.total = f.nodes + f.primitives + f.aggregates + f.bvh;
    let building = if largest > BVH_MIN {
        largest * (ITEM_BYTES + size_of::<Bounds>() + 8)
            + (2 * largest / LEAF + 1) * size_of::<BvhNode>()
    } else {
        0
    };
    f.peak = f.total + building as u64;
    f
}

/// The heap a primitive's render shape takes beyond its node.
fn primitive_bytes(kind: &NodeKind) -> u64 {
    (match kind {
        NodeKind::Torus { .. } => size_of::<torus::Torus>(),
        NodeKind::Blob(b) => size_of::<blob::Blob>() + b.balls.len() * size_of::<blob::Ball>(),
        NodeKind::Cylinder { .. } => size_of::<cylinder::Cylinder>(),
        NodeKind::Cone { .. } => size_of::<cone::Cone>(),
        NodeKind::Triangle(_) => size_of::<Triangle>(),
        NodeKind::Poly(v) => size_of::<Polygon>() + 16 * v.len(),
        NodeKind::Heightfield(h) => {
            let samples = h
                .file
                .resolved
                .as_ref()
                .and_then(|p| std::fs::metadata(p).ok())
                .map_or(0, |m| m.len().saturating_sub(4) / 4) as usize;
            let n = (samples as f64).sqrt() as usize;
            let cells = n.saturating_sub(1).pow(2);
            size_of::<heightfield::Heightfield>() + 4 * samples + 8 * cells * 4 / 3
        }
        _ => 0,
    }) as u64
}

/// The heap of a list, grid or the World with these members.
fn aggregate_bytes(scene: &Scene, members: &[crate::scene::NodeId], f: &mut Footprint) {
    let m = members.len();
    let per_member = 4 + 8 + size_of::<Bounds>() + size_of::<Fast>();
    let mut bytes = size_of::<Agg>() + m * per_member;
    for &c in members {
        let child = scene.node(c);
        if !child.transforms.is_empty() {
            continue;
        }
        bytes += match child.kind {
            NodeKind::Triangle(_) => size_of::<TriTest>(),
            NodeKind::Poly(_) => size_of::<PolyTest>(),
            NodeKind::Sphere { .. } => size_of::<Sphere>(),
            _ => 0,
        };
    }
    f.aggregates += bytes as u64;
    if m > BVH_MIN {
        let wide = (2 * m / LEAF + 1) / 3 + 1;
        f.bvh += (4 * m + wide * size_of::<Wide>()) as u64;
    }
}
