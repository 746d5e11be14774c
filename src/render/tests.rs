//! Unit tests of the exact pieces: primitive edge cases, tie rules, CSG,
//! the clipping of unbounded members.

use glam::DVec3;

use super::accel::Hit;
use super::build::{build, setup_frame, BuildOptions, FrameTimes};
use super::ctx::Ctx;
use super::math::*;
use super::rng::Drand48;
use super::shapes::*;
use super::world::{Kind, World};
use crate::load::{load_scene_with, LoadOptions};
use crate::syntax::preprocess::FileLoader;

fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
    Ray {
        o: DVec3::from_array(o),
        d: normalized(DVec3::from_array(d)),
    }
}

struct Mem(String);
impl FileLoader for Mem {
    fn load(&self, _: &std::path::Path) -> std::io::Result<Vec<u8>> {
        Ok(self.0.clone().into_bytes())
    }
}

/// A render scene from scene text, boxes set up for frame 0.
fn world(text: &str) -> (World, Ctx) {
    let loaded = load_scene_with(
        std::path::Path::new("mem.ray"),
        &Mem(text.to_string()),
        &LoadOptions::default(),
    )
    .expect("loads");
    assert!(!loaded.diagnostics.has_errors());
    let mut rng = Drand48::new(1);
    let mut w = build(&loaded.scene, &BuildOptions::default(), &mut rng).expect("builds");
    let times = FrameTimes {
        framestart: 0.0,
        shutter: 0.0,
        nsamples: 1,
        frame: 0.0,
    };
    let anim = setup_frame(&mut w, &times, &mut rng, &[], true);
    let nl = w.lights.len();
    (w, Ctx::new(rng, anim, nl, 5))
}

/// The primitive node hit by a ray, and the distance.
fn hit(w: &World, ctx: &mut Ctx, r: Ray) -> Option<(u32, f64)> {
    let mut h = Hit::default();
    let t = w.trace(&r, EPS, FAR, &mut h, ctx)?;
    Some((h.prim_node(), t))
}

#[test]
fn sphere_near_root_rule() {
    let s = sphere::Sphere::new(DVec3::ZERO, 1.0);
    let r = ray([0.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
    assert_eq!(s.intersect(&r, EPS, FAR), Some(4.0));
    // From inside: the far root.
    let r = ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    assert_eq!(s.intersect(&r, EPS, FAR), Some(1.0));
    // The near root beyond tmin but past tmax: a miss, the far root is
    // not tried.
    let r = ray([0.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
    assert_eq!(s.intersect(&r, EPS, 3.0), None);
    // A grazing miss.
    let r = ray([0.0, -5.0, 1.0001], [0.0, 1.0, 0.0]);
    assert_eq!(s.intersect(&r, EPS, FAR), None);
}

#[test]
fn box_from_inside_returns_the_exit_and_its_face() {
    let b = boxes::BoxShape::new(DVec3::splat(1.0), DVec3::splat(-1.0));
    let r = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    let t = b.intersect(&r, EPS, FAR).expect("exit");
    assert_eq!(t, 1.0);
    assert_eq!(b.normal(at(r.o, t, r.d)).n, DVec3::X);
    assert!(!b.entering(&r, EPS));
    let r = ray([-3.0, 0.5, 0.5], [1.0, 0.0, 0.0]);
    assert_eq!(b.intersect(&r, EPS, FAR), Some(2.0));
    assert!(b.entering(&r, EPS));
}

#[test]
fn polygon_winding_rule() {
    // An L shape: the notch is outside.
    let l = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(1.0, 2.0, 0.0),
        DVec3::new(0.0, 2.0, 0.0),
    ];
    let p = polygon::Polygon::new(&l, false).expect("polygon");
    let down = |x: f64, y: f64| ray([x, y, 5.0], [0.0, 0.0, -1.0]);
    assert_eq!(p.intersect(&down(0.5, 0.5), EPS, FAR), Some(5.0));
    assert_eq!(p.intersect(&down(1.5, 1.5), EPS, FAR), None);
    assert_eq!(p.intersect(&down(0.5, 1.5), EPS, FAR), Some(5.0));
    // A pentagram: its centre has winding number 2 — inside (non-zero).
    let star: Vec<DVec3> = (0..5)
        .map(|i| {
            let a = (i as f64 * 2.0 * 2.0 * PI) / 5.0;
            DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let s = polygon::Polygon::new(&star, false).expect("star");
    assert_eq!(s.intersect(&down(0.0, 0.0), EPS, FAR), Some(5.0));
    assert_eq!(s.intersect(&down(0.0, 0.9), EPS, FAR), None);
}

#[test]
fn triangle_edges_are_inclusive_and_weights_sum_to_one() {
    let t = triangle::Triangle::new(
        [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ],
        None,
        None,
        false,
    )
    .expect("triangle");
    let r = ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]);
    let (d, mut b) = t.intersect(&r, EPS, FAR).expect("on the hypotenuse");
    assert_eq!(d, 1.0);
    let uv = t.uv(at(r.o, d, r.d), &mut b);
    assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-15);
    assert!((0.0..=1.0).contains(&uv.u));
    let r = ray([0.6, 0.6, 1.0], [0.0, 0.0, -1.0]);
    assert!(t.intersect(&r, EPS, FAR).is_none());
    // Collinear points are dropped.
    assert!(
        triangle::Triangle::new([DVec3::ZERO, DVec3::X, DVec3::X * 2.0], None, None, false)
            .is_none()
    );
}

#[test]
fn cylinder_is_an_open_tube_and_torus_has_a_hole() {
    let c = cylinder::Cylinder::new(1.0, DVec3::ZERO, DVec3::Z).expect("cylinder");
    // Along the axis: no caps, no hit.
    assert_eq!(
        c.intersect(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), EPS, FAR),
        None
    );
    let t = c
        .intersect(&ray([-5.0, 0.0, 0.5], [1.0, 0.0, 0.0]), EPS, FAR)
        .expect("side");
    assert!((t - 4.0).abs() < 1e-12);
    let tor = torus::Torus::new(2.0, 0.5, DVec3::ZERO, DVec3::Z).expect("torus");
    assert_eq!(
        tor.intersect(&ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]), EPS, FAR),
        None
    );
    let t = tor
        .intersect(&ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]), EPS, FAR)
        .expect("tube");
    assert!((t - 2.5).abs() < 1e-9, "{t}");
}

#[test]
fn heightfield_flat_surface() {
    let n = 3usize;
    let mut bytes = (n as i32).to_le_bytes().to_vec();
    for _ in 0..n * n {
        bytes.extend(0.5f32.to_le_bytes());
    }
    let field = crate::proc::heightfield::parse(&bytes).expect("hf");
    let h = heightfield::Heightfield::new(&field);
    let (t, nrm) = h
        .intersect(&ray([0.3, 0.4, 2.0], [0.0, 0.1, -1.0]), EPS, FAR)
        .expect("hit");
    let r = ray([0.3, 0.4, 2.0], [0.0, 0.1, -1.0]);
    assert!((at(r.o, t, r.d).z - 0.5).abs() < 1e-9);
    assert!((DVec3::from_array(nrm).z.abs() - 1.0).abs() < 1e-12);
}

#[test]
fn equal_distance_ties_follow_the_reference() {
    // Two coincident polygons in the World list: `≤` primitives, tested in
    // reverse order of writing, so the later-tested — the first written —
    // wins.
    let (w, mut ctx) = world("poly 0 0 0 1 0 0 1 1 0 0 1 0\npoly 0 0 0 1 0 0 1 1 0 0 1 0\n");
    let (n, _) = hit(&w, &mut ctx, ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0])).expect("hit");
    assert_eq!(n, 0, "the first written polygon wins");
    // Two coincident spheres: strict, so the first tested — the last
    // written — wins.
    let (w, mut ctx) = world("sphere 1 0 0 0\nsphere 1 0 0 0\n");
    let (n, _) = hit(&w, &mut ctx, ray([0.0, -5.0, 0.0], [0.0, 1.0, 0.0])).expect("hit");
    assert_eq!(n, 1, "the last written sphere wins");
    // A sphere and a disc at the same distance: the `≤` disc wins.
    let (w, mut ctx) = world("disc 1 0 -1 0 0 -1 0\nsphere 1 0 0 0\n");
    let (n, t) = hit(&w, &mut ctx, ray([0.0, -5.0, 0.0], [0.0, 1.0, 0.0])).expect("hit");
    assert_eq!(t, 4.0);
    assert!(matches!(
        w.nodes[n as usize].kind,
        Kind::Prim(Prim::Disc(_))
    ));
}

#[test]
fn ties_hold_with_a_bvh() {
    // Enough members for a BVH: the order key, not the traversal, decides.
    let mut text = String::new();
    for i in 0..20 {
        text.push_str(&format!("sphere 0.3 {} 0 5\n", i as f64));
    }
    text.push_str("poly -1 -1 0 30 -1 0 30 1 0 -1 1 0\npoly -1 -1 0 30 -1 0 30 1 0 -1 1 0\n");
    let (w, mut ctx) = world(&text);
    let (n, _) = hit(&w, &mut ctx, ray([7.3, 0.2, 3.0], [0.0, 0.0, -1.0])).expect("hit");
    assert_eq!(n, 20, "the first written polygon wins");
}

#[test]
fn unbounded_members_are_clipped_to_the_aggregate_box() {
    // A plane inside a list with a sphere is only found by rays that meet
    // the box of the bounded members (EXACT.md §4.1).
    let (w, mut ctx) = world("list\nplane 0 0 0 0 0 1\nsphere 1 0 0 3\nend\n");
    // Through the sphere's box, beside the sphere: the plane.
    let (n, t) = hit(&w, &mut ctx, ray([0.9, 0.9, 10.0], [0.0, 0.0, -1.0])).expect("plane");
    assert!(matches!(
        w.nodes[n as usize].kind,
        Kind::Prim(Prim::Plane(_))
    ));
    assert_eq!(t, 10.0);
    assert!(hit(&w, &mut ctx, ray([10.0, 0.0, 1.0], [0.0, 0.0, -1.0])).is_none());
    // At top level it is not clipped.
    let (w, mut ctx) = world("plane 0 0 0 0 0 1\nsphere 1 0 0 3\n");
    assert!(hit(&w, &mut ctx, ray([10.0, 0.0, 1.0], [0.0, 0.0, -1.0])).is_some());
}

#[test]
fn csg_difference_union_intersect() {
    let d = "difference sphere 1 0 0 0 box 0 -2 -2 2 2 2 end\n";
    let (w, mut ctx) = world(d);
    // From the removed side: the cut face of the box at x = 0.
    let (n, t) = hit(&w, &mut ctx, ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0])).expect("cut face");
    assert!(matches!(w.nodes[n as usize].kind, Kind::Prim(Prim::Box(_))));
    assert_eq!(t, 5.0);
    // Only through the removed half: nothing.
    assert!(hit(&w, &mut ctx, ray([0.5, -5.0, 0.0], [0.0, 1.0, 0.0])).is_none());
    // Through the kept half: the sphere.
    let (n, t) = hit(&w, &mut ctx, ray([-0.5, -5.0, 0.0], [0.0, 1.0, 0.0])).expect("sphere");
    assert!(matches!(
        w.nodes[n as usize].kind,
        Kind::Prim(Prim::Sphere(_))
    ));
    assert!((t - (5.0 - 0.75f64.sqrt())).abs() < 1e-12);
    // Intersection of two overlapping spheres: the lens.
    let (w, mut ctx) = world("intersect sphere 1 -0.5 0 0 sphere 1 0.5 0 0 end\n");
    let (_, t) = hit(&w, &mut ctx, ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0])).expect("lens");
    assert!((t - 4.5).abs() < 1e-12);
    assert!(hit(&w, &mut ctx, ray([-1.2, -5.0, 0.0], [0.0, 1.0, 0.0])).is_none());
    // Union: the outer surface only.
    let (w, mut ctx) = world("union sphere 1 -0.5 0 0 sphere 1 0.5 0 0 end\n");
    let (_, t) = hit(&w, &mut ctx, ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0])).expect("union");
    assert!((t - 3.5).abs() < 1e-12);
}

/// The leaf-ordered triangle test gives the boxed triangle's answers bit
/// for bit (distance and weights), on flat, Phong and flipped triangles of
/// every projection axis, for rays aimed at their vertices, edges and
/// interiors and past them.
#[test]
fn packed_triangle_test_is_the_triangle_test() {
    let mut rng = Drand48::new(7);
    let mut r = move |s: f64| (rng.next() * 2.0 - 1.0) * s;
    let mut checked = 0;
    for case in 0..600 {
        let mut p = [DVec3::ZERO; 3];
        for v in p.iter_mut() {
            *v = DVec3::new(r(2.0), r(2.0), r(2.0));
        }
        // Near-degenerate projections too: squash one axis.
        if case % 3 == 0 {
            let a = case % 9 / 3;
            for v in p.iter_mut() {
                v[a] *= 1e-3;
            }
        }
        let normals = (case % 2 == 1).then(|| [p[0], p[1], p[2]].map(|v| v + DVec3::splat(0.3)));
        let Some(tri) = triangle::Triangle::new(p, normals, None, case % 4 == 2) else {
            continue;
        };
        let packed = tri.test_data();
        for k in 0..40 {
            let w = [r(1.2), r(1.2), r(1.2)];
            let mut target = p[0] * (0.33 + w[0]) + p[1] * (0.33 + w[1]) + p[2] * (0.33 + w[2]);
            if k % 5 == 0 {
                target = p[k % 3];
            } else if k % 5 == 1 {
                target = (p[k % 3] + p[(k + 1) % 3]) * 0.5;
            }
            let o = DVec3::new(r(6.0), r(6.0), r(6.0));
            let ray = Ray { o, d: target - o };
            let (tmin, tmax) = if k % 7 == 0 { (0.5, 0.9) } else { (EPS, FAR) };
            let a = tri.intersect(&ray, tmin, tmax);
            let b = packed.intersect(&ray, tmin, tmax);
            let bits =
                |h: Option<(f64, [f64; 3])>| h.map(|(t, w)| (t.to_bits(), w.map(f64::to_bits)));
            assert_eq!(bits(a), bits(b), "case {case} ray {k}");
            checked += a.is_some() as usize;
        }
    }
    assert!(checked > 2000, "only {checked} hits compared");
}
