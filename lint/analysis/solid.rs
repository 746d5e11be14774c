//! Exact tests between simple solids: do two overlap with a positive
//! volume, and does a solid contain a box.
//!
//! Only what can be decided exactly is decided: spheres (under a
//! similarity), axis-aligned boxes, closed cylinders (a tube capped at both
//! ends, under a similarity). Anything else is [`Solid::Other`] and never
//! "definitely overlaps" — rules built on these tests stay silent rather
//! than guess.

use glam::{DVec2, DVec3};

use super::shell::{self, Component};
use super::{similarity_scale, Aabb, Analysis, Local, Piece};
use crate::scene::transform::Affine;
use crate::scene::{AggregateKind, NodeId, NodeKind, Scene};

#[derive(Clone, Debug, PartialEq)]
pub enum Solid {
    Sphere {
        center: DVec3,
        radius: f64,
    },
    Box(Aabb),
    /// A closed cylinder from `a` to `b`.
    Cylinder {
        a: DVec3,
        b: DVec3,
        radius: f64,
    },
    /// Something closed whose shape is not modelled; its bounds if known.
    Other(Option<Aabb>),
}

impl Solid {
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Solid::Sphere { center, radius } => Some(Aabb {
                min: *center - DVec3::splat(*radius),
                max: *center + DVec3::splat(*radius),
            }),
            Solid::Box(b) => Some(*b),
            Solid::Cylinder { a, b, radius } => {
                let k = super::analytic_bounds(&NodeKind::Cylinder {
                    radius: *radius,
                    base: *a,
                    top: *b,
                })?;
                Some(k)
            }
            Solid::Other(b) => *b,
        }
    }
}

/// True if the map keeps axes parallel to axes (scales and translations,
/// no rotation).
pub fn axis_aligned(xf: &Affine) -> bool {
    let m = &xf.m;
    m[0][1] == 0.0
        && m[0][2] == 0.0
        && m[1][0] == 0.0
        && m[1][2] == 0.0
        && m[2][0] == 0.0
        && m[2][1] == 0.0
}

/// The solid a closed component stands for, in the pieces' frame.
pub fn of_component(scene: &Scene, c: &Component, pieces: &[Piece]) -> Solid {
    match c {
        Component::Solid { piece } => {
            let p = &pieces[*piece];
            match &scene.node(p.node).kind {
                NodeKind::Sphere { radius, center } => match similarity_scale(&p.xf) {
                    Some(s) => Solid::Sphere {
                        center: p.xf.point(*center),
                        radius: radius.abs() * s,
                    },
                    None => Solid::Other(bounds_of(scene, p)),
                },
                NodeKind::Box { corner1, corner2 } if axis_aligned(&p.xf) => {
                    Solid::Box(Aabb::of_points([
                        p.xf.point(*corner1),
                        p.xf.point(*corner2),
                    ]))
                }
                _ => Solid::Other(bounds_of(scene, p)),
            }
        }
        Component::Tube(t) if !t.unknown && t.ends.iter().all(|e| e.cap.is_some()) => {
            let p = &pieces[t.piece];
            match (&scene.node(p.node).kind, similarity_scale(&p.xf)) {
                (NodeKind::Cylinder { radius, base, top }, Some(s)) => Solid::Cylinder {
                    a: p.xf.point(*base),
                    b: p.xf.point(*top),
                    radius: radius.abs() * s,
                },
                _ => Solid::Other(bounds_of(scene, p)),
            }
        }
        _ => {
            let mut b = Aabb::EMPTY;
            for i in c.pieces() {
                match bounds_of(scene, &pieces[i]) {
                    Some(x) => b = b.union(&x),
                    None => return Solid::Other(None),
                }
            }
            Solid::Other(Some(b))
        }
    }
}

fn bounds_of(scene: &Scene, p: &Piece) -> Option<Aabb> {
    super::analytic_bounds(&scene.node(p.node).kind).map(|b| b.transformed(&p.xf))
}

/// Distance from a point to an axis-aligned box (0 inside).
fn point_box_distance(p: DVec3, b: &Aabb) -> f64 {
    let d = (b.min - p).max(p - b.max).max(DVec3::ZERO);
    d.length()
}

/// Distance from a point to a solid finite cylinder (0 inside).
fn point_cylinder_distance(p: DVec3, a: DVec3, b: DVec3, r: f64) -> f64 {
    let axis = b - a;
    let len = axis.length();
    if len == 0.0 {
        return (p - a).length();
    }
    let u = axis / len;
    let t = (p - a).dot(u);
    let radial = ((p - a) - u * t).length();
    let axial_excess = if t < 0.0 {
        -t
    } else if t > len {
        t - len
    } else {
        0.0
    };
    let radial_excess = (radial - r).max(0.0);
    (axial_excess * axial_excess + radial_excess * radial_excess).sqrt()
}

/// The axis a cylinder is parallel to, if it is one of x, y, z.
fn cylinder_axis(a: DVec3, b: DVec3) -> Option<usize> {
    let d = b - a;
    let n = d.length();
    if n == 0.0 {
        return None;
    }
    let d = d / n;
    (0..3).find(|&i| d.to_array()[i].abs() > 1.0 - 1e-12)
}

/// Whether two solids overlap with a positive volume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Overlap {
    /// They do; a box around the overlap.
    Region(Aabb),
    /// They do not (they may touch).
    Apart,
    /// Not decided: a shape or a placement the tests do not model.
    Unknown,
}

/// Decides whether the two solids overlap with a positive volume, exactly
/// for spheres, boxes and cylinders (parallel cylinders, and cylinders
/// along an axis against boxes); other pairs are apart only when their
/// bounds are.
pub fn overlap(x: &Solid, y: &Solid, tol: f64) -> Overlap {
    use Solid as S;
    let bounds = x.bounds().zip(y.bounds());
    if bounds.is_some_and(|(a, b)| !a.overlaps_volume(&b, tol)) {
        return Overlap::Apart;
    }
    let yes = match (x, y) {
        (
            S::Sphere {
                center: c1,
                radius: r1,
            },
            S::Sphere {
                center: c2,
                radius: r2,
            },
        ) => (*c1 - *c2).length() < r1 + r2 - tol,
        (S::Box(a), S::Box(b)) => a.overlaps_volume(b, tol),
        (S::Sphere { center, radius }, S::Box(b)) | (S::Box(b), S::Sphere { center, radius }) => {
            point_box_distance(*center, b) < radius - tol
        }
        (S::Sphere { center, radius }, S::Cylinder { a, b, radius: r })
        | (S::Cylinder { a, b, radius: r }, S::Sphere { center, radius }) => {
            point_cylinder_distance(*center, *a, *b, *r) < radius - tol
        }
        (
            S::Cylinder {
                a: a1,
                b: b1,
                radius: r1,
            },
            S::Cylinder {
                a: a2,
                b: b2,
                radius: r2,
            },
        ) => {
            // Parallel axes only: the distance between the lines and the
            // overlap of the axial ranges decide.
            let (d1, d2) = (*b1 - *a1, *b2 - *a2);
            let (l1, l2) = (d1.length(), d2.length());
            if l1 == 0.0 || l2 == 0.0 {
                // No volume.
                return Overlap::Apart;
            }
            let u = d1 / l1;
            if u.cross(d2 / l2).length() > 1e-9 {
                return Overlap::Unknown;
            }
            let off = *a2 - *a1;
            let dist = (off - u * off.dot(u)).length();
            let (s0, s1) = (off.dot(u), (*b2 - *a1).dot(u));
            let (lo, hi) = (s0.min(s1).max(0.0), s0.max(s1).min(l1));
            dist < r1 + r2 - tol && hi - lo > tol
        }
        (S::Box(bx), S::Cylinder { a, b, radius }) | (S::Cylinder { a, b, radius }, S::Box(bx)) => {
            let Some(axis) = cylinder_axis(*a, *b) else {
                return Overlap::Unknown;
            };
            let (lo, hi) = (a.min(*b).to_array()[axis], a.max(*b).to_array()[axis]);
            let (bl, bh) = (bx.min.to_array()[axis], bx.max.to_array()[axis]);
            if hi.min(bh) - lo.max(bl) <= tol {
                return Overlap::Apart;
            }
            let drop = |v: DVec3| super::faces::project(v, axis);
            let c: DVec2 = drop(*a);
            let (rmin, rmax) = (drop(bx.min), drop(bx.max));
            let d = (rmin - c).max(c - rmax).max(DVec2::ZERO).length();
            d < radius - tol
        }
        _ => return Overlap::Unknown,
    };
    match bounds {
        _ if !yes => Overlap::Apart,
        Some((a, b)) => Overlap::Region(a.intersection(&b)),
        None => Overlap::Unknown,
    }
}

/// True if the solid of `id` (placed with `outer`) certainly contains the
/// box `region`. Conservative: false when unsure.
pub fn contains(
    an: &Analysis,
    id: NodeId,
    outer: Affine,
    region: &Aabb,
    tol: f64,
    depth: usize,
) -> bool {
    if depth > 32 {
        return false;
    }
    let xf = match an.local(id) {
        Local::Identity => outer,
        Local::Fixed(own) => own.then(&outer),
        Local::Animated => return false,
    };
    let scene = an.scene;
    let corners = region.corners();
    match &scene.node(id).kind {
        NodeKind::Instance { object } => {
            contains(an, scene.object(*object).root, xf, region, tol, depth + 1)
        }
        NodeKind::Box { corner1, corner2 } if axis_aligned(&xf) => {
            Aabb::of_points([xf.point(*corner1), xf.point(*corner2)]).contains(region, tol)
        }
        NodeKind::Sphere { radius, center } => match similarity_scale(&xf) {
            Some(s) => {
                let c = xf.point(*center);
                let r = radius.abs() * s;
                corners.iter().all(|p| (*p - c).length() <= r + tol)
            }
            None => false,
        },
        NodeKind::Aggregate(agg) => match agg.kind {
            AggregateKind::Intersect => agg
                .children
                .iter()
                .all(|&c| contains(an, c, xf, region, tol, depth + 1)),
            AggregateKind::Difference => {
                let (Some(&a), Some(&b)) = (agg.children.first(), agg.children.get(1)) else {
                    return false;
                };
                contains(an, a, xf, region, tol, depth + 1)
                    && an
                        .bounds_of_node_in(b, &xf)
                        .is_some_and(|bb| bb.apart(region, tol))
            }
            _ => {
                if agg
                    .children
                    .iter()
                    .any(|&c| contains(an, c, xf, region, tol, depth + 1))
                {
                    return true;
                }
                // Closed tubes made of several members of this aggregate.
                let pieces: Vec<Piece> = agg
                    .children
                    .iter()
                    .filter_map(|&c| {
                        let k = &scene.node(c).kind;
                        if !matches!(k, NodeKind::Cylinder { .. } | NodeKind::Disc { .. }) {
                            return None;
                        }
                        let own = an.local(c).affine()?;
                        Some(Piece {
                            node: c,
                            xf: own.then(&xf),
                            path: Box::new([c]),
                        })
                    })
                    .collect();
                if pieces.is_empty() {
                    return false;
                }
                shell::analyse(scene, &pieces, an.tol).iter().any(|c| {
                    matches!(
                        of_component(scene, c, &pieces),
                        Solid::Cylinder { a, b, radius }
                            if corners.iter().all(|p| point_cylinder_distance(*p, a, b, radius) <= tol)
                    )
                })
            }
        },
        _ => false,
    }
}

impl Analysis<'_> {
    /// Bounds of a node placed with `outer` (after its own transform).
    pub fn bounds_of_node_in(&self, id: NodeId, outer: &Affine) -> Option<Aabb> {
        let mut b = Aabb::EMPTY;
        let ok = self.visit(id, false, &mut |n, xf, _| match super::analytic_bounds(
            &self.scene.node(n).kind,
        ) {
            Some(x) => {
                b = b.union(&x.transformed(&xf.then(outer)));
                true
            }
            None => false,
        });
        ok.then_some(b)
    }
}

/// Pieces of an operand looked at before giving up.
const LIST_BUDGET: usize = 20_000;

/// Two members of a `list` or `grid` operand of a `difference` or
/// `intersect` whose solids overlap where the other operand reaches: the
/// list's own surfaces inside each other, which CSG takes for boundaries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ListOverlap {
    /// The `list` or `grid` (the operand, followed through instances).
    pub root: NodeId,
    /// The primitives of the first such pair.
    pub first: NodeId,
    pub second: NodeId,
    /// Such pairs in the operand.
    pub pairs: usize,
}

/// What [`visible_list_overlap`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OperandOverlap {
    /// Members overlap where the CSG shows it.
    Shows(ListOverlap),
    /// No overlap shows: none, or only where the other operand does not
    /// reach, or only what a `difference` removes; or the CSG is a
    /// `union`, or the operand is not a `list` or `grid`.
    Hidden,
    /// Some members might overlap where it shows, but their shapes or
    /// placements are not modelled (see [`overlap`]), or the operand is
    /// animated or too big to look at.
    Unknown,
}

/// Whether operand `k` of the CSG node `id` is a `list` or `grid` of
/// overlapping solids whose overlap shows in the result: one the other
/// operand reaches, and, in a `difference`, one it does not remove
/// completely. Rayshade renders a `union` of such a list as the list's
/// union (its hits are walked in order) and an overlap the other operand
/// never reaches stays inside the solid, so neither shows. This is
/// lint's RS102 and what `convert` asks before it says its export (the
/// operand's union) differs from what rayshade shows (RS911): one
/// analysis, one answer. Only spheres, axis-aligned boxes and capped
/// cylinders are decided exactly; a pair of other members whose bounds
/// meet where the CSG reaches makes the answer [`OperandOverlap::Unknown`]
/// unless another pair shows.
pub fn visible_list_overlap(an: &mut Analysis, id: NodeId, k: usize) -> OperandOverlap {
    let scene = an.scene;
    let Some(agg) = scene.node(id).kind.as_aggregate() else {
        return OperandOverlap::Hidden;
    };
    if !matches!(
        agg.kind,
        AggregateKind::Difference | AggregateKind::Intersect
    ) {
        return OperandOverlap::Hidden;
    }
    let tol = an.tol;
    let (Some(&child), Some(&other)) = (agg.children.get(k), agg.children.get(1 - k)) else {
        return OperandOverlap::Hidden;
    };
    let (root, kind) = super::resolve(scene, child);
    if !kind
        .as_aggregate()
        .is_some_and(|inner| matches!(inner.kind, AggregateKind::List | AggregateKind::Grid { .. }))
    {
        return OperandOverlap::Hidden;
    }
    let Some(pieces) = an.pieces(child, LIST_BUDGET, true) else {
        return OperandOverlap::Unknown;
    };
    let comps = shell::analyse(scene, &pieces, tol);
    // Open members too: they bound no volume of their own, but what they
    // do inside another member is not decided either.
    let solids: Vec<Solid> = comps
        .iter()
        .map(|c| of_component(scene, c, &pieces))
        .collect();
    let other_bounds = an.bounds(other);
    let an = &*an;
    // Where an overlap shows in the result.
    let shows = |region: &Aabb| {
        let reached = match other_bounds {
            // Unbounded or unknown: the other operand may reach it.
            None => true,
            Some(ob) => !region.apart(&ob, tol),
        };
        reached
            && !(agg.kind == AggregateKind::Difference
                && k == 0
                && contains(an, other, Affine::IDENTITY, region, tol, 0))
    };
    let mut unknown = false;
    // Sweep over the solids' boxes along x.
    let mut order: Vec<(usize, Aabb)> = Vec::with_capacity(solids.len());
    for (i, s) in solids.iter().enumerate() {
        match s.bounds() {
            Some(b) => order.push((i, b)),
            // Unbounded: it may meet anything.
            None => unknown |= solids.len() > 1,
        }
    }
    order.sort_by(|a, b| a.1.min.x.total_cmp(&b.1.min.x));
    let mut found: Option<(usize, usize)> = None;
    let mut count = 0usize;
    for x in 0..order.len() {
        let (i, bi) = order[x];
        for &(j, bj) in &order[x + 1..] {
            if bj.min.x >= bi.max.x - tol {
                break;
            }
            match overlap(&solids[i], &solids[j], tol) {
                Overlap::Apart => {}
                Overlap::Region(region) => {
                    if shows(&region) {
                        count += 1;
                        found.get_or_insert((i, j));
                    }
                }
                Overlap::Unknown => unknown |= shows(&bi.intersection(&bj)),
            }
        }
    }
    match found {
        Some((i, j)) => {
            let node_of = |s: usize| pieces[comps[s].pieces()[0]].node;
            OperandOverlap::Shows(ListOverlap {
                root,
                first: node_of(i),
                second: node_of(j),
                pairs: count,
            })
        }
        None if unknown => OperandOverlap::Unknown,
        None => OperandOverlap::Hidden,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_and_cylinder_overlaps() {
        let s1 = Solid::Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        };
        let s2 = Solid::Sphere {
            center: DVec3::X,
            radius: 1.0,
        };
        let s3 = Solid::Sphere {
            center: DVec3::X * 2.0,
            radius: 1.0,
        };
        assert!(matches!(overlap(&s1, &s2, 1e-9), Overlap::Region(_)));
        assert_eq!(overlap(&s1, &s3, 1e-9), Overlap::Apart, "tangent");
        let c1 = Solid::Cylinder {
            a: DVec3::new(-0.3875, 0.3875, -1.0),
            b: DVec3::new(-0.3875, 0.3875, 1.0),
            radius: 0.6125,
        };
        let c2 = Solid::Cylinder {
            a: DVec3::new(0.3875, -0.3875, -1.0),
            b: DVec3::new(0.3875, -0.3875, 1.0),
            radius: 0.6125,
        };
        assert!(matches!(overlap(&c1, &c2, 1e-9), Overlap::Region(_)));
        let b = Solid::Box(Aabb {
            min: DVec3::new(2.0, -1.0, -1.0),
            max: DVec3::new(3.0, 1.0, 1.0),
        });
        assert_eq!(overlap(&c1, &b, 1e-9), Overlap::Apart);
        let tilted = Solid::Cylinder {
            a: DVec3::new(-1.0, 0.0, 0.0),
            b: DVec3::new(1.0, 0.2, 0.0),
            radius: 0.5,
        };
        assert_eq!(
            overlap(&c1, &tilted, 1e-9),
            Overlap::Unknown,
            "not parallel"
        );
        let other = Solid::Other(Some(Aabb {
            min: DVec3::splat(5.0),
            max: DVec3::splat(6.0),
        }));
        assert_eq!(overlap(&c1, &other, 1e-9), Overlap::Apart, "bounds apart");
        assert_eq!(overlap(&s1, &Solid::Other(None), 1e-9), Overlap::Unknown);
    }
}
