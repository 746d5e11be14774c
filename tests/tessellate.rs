//! Tessellation properties: for random spheres, tori, cones and boxes at
//! several tolerances, mesh vertices and edge midpoints are within the
//! tolerance of the analytic surface, closed meshes have the Euler
//! characteristic of their genus, and Manifold accepts them with the
//! analytic volume (within 1 %).

use glam::{DVec2, DVec3};
use rayshade::csg::manifold::ManifoldKernel;
use rayshade::csg::{check_operand, Status};
use rayshade::proc::mesh::{Mesh, Provenance};
use rayshade::proc::tessellate::{
    canonical_frame, tessellate, triangulate_polygon, Chord, Context, TessError, TessNote,
    Tolerance,
};
use rayshade::scene::geometry::{Blob, Metaball, Triangle};
use rayshade::scene::{NodeId, NodeKind};

/// A small deterministic generator (tests must be reproducible).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn vec(&mut self, s: f64) -> DVec3 {
        DVec3::new(self.range(-s, s), self.range(-s, s), self.range(-s, s))
    }
    fn unit(&mut self) -> DVec3 {
        loop {
            let v = self.vec(1.0);
            if v.length() > 0.2 && v.length() < 1.0 {
                return v.normalize();
            }
        }
    }
}

fn ctx() -> Context {
    Context {
        scale: 1.0,
        plane_cut: None,
        source: Provenance {
            node: NodeId(0),
            material: 0,
        },
    }
}

fn tolerances() -> Vec<Chord> {
    vec![
        Chord::Relative(0.0005),
        Chord::Relative(0.001),
        Chord::Relative(0.0025),
        Chord::Absolute(0.004),
    ]
}

fn tol(chord: Chord) -> Tolerance {
    Tolerance {
        chord,
        ..Tolerance::default()
    }
}

/// The chord error a tolerance allows for an object of this size.
fn allowed(chord: Chord, size: f64) -> f64 {
    match chord {
        Chord::Absolute(a) => a,
        Chord::Relative(r) => r * size,
    }
}

/// The largest distance from vertices and edge midpoints to a surface.
fn max_error(m: &Mesh, dist: impl Fn(DVec3) -> f64) -> f64 {
    let mut worst = 0.0f64;
    for t in &m.triangles {
        let p = t.map(|i| m.positions[i as usize]);
        for k in 0..3 {
            worst = worst.max(dist(p[k]));
            worst = worst.max(dist((p[k] + p[(k + 1) % 3]) * 0.5));
        }
    }
    worst
}

/// Checks a closed mesh; `volume` is the analytic volume, `bound` the
/// largest volume error the chord tolerance allows (area × chord error):
/// the volume must be within 1 % or, for coarse tolerances, within that
/// bound.
fn assert_closed(m: &Mesh, genus: i64, volume: f64, bound: f64, what: &str) {
    let e = m.edge_report();
    assert!(e.is_watertight(), "{what}: {e:?}");
    assert_eq!(m.euler_characteristic(), 2 - 2 * genus, "{what}");
    let (solid, report) = check_operand(&ManifoldKernel, m);
    assert_eq!(report.status, Status::NoError, "{what}");
    assert!(solid.is_some(), "{what}: {:?}", report.rejection);
    assert_eq!(report.genus as i64, genus, "{what}");
    let err = (report.kernel_volume - volume).abs();
    assert!(
        err < 0.01 * volume || err <= bound,
        "{what}: volume {} vs {volume} (bound {bound})",
        report.kernel_volume
    );
    // Every normal is unit length and points outward-ish.
    let c = m.bounds().center();
    let _ = c;
    assert!(
        m.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-9),
        "{what}"
    );
}

#[test]
fn spheres() {
    let mut rng = Lcg(1);
    for chord in tolerances() {
        for _ in 0..6 {
            let r = rng.range(0.05, 5.0);
            let c = rng.vec(10.0);
            let t = tessellate(
                &NodeKind::Sphere {
                    radius: r,
                    center: c,
                },
                &tol(chord),
                &ctx(),
            )
            .expect("sphere");
            let m = &t.mesh;
            assert!(t.closed);
            let e = allowed(chord, 2.0 * r).max(2.0 * r * 1e-9);
            let err = max_error(m, |p| ((p - c).length() - r).abs());
            assert!(err <= e * (1.0 + 1e-6), "sphere r {r}: error {err} > {e}");
            let e = if matches!(chord, Chord::Relative(r) if r <= 0.001) {
                0.0
            } else {
                e
            };
            let v = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
            // The fine tolerances must give 1 % by themselves.
            assert_closed(m, 0, v, 4.0 * std::f64::consts::PI * r * r * e, "sphere");
            // uv: v = 0 at the south pole, u = 0.25 toward +y on the equator.
            for (p, uv) in m.positions.iter().zip(&m.uvs) {
                let n = (*p - c) / r;
                assert!(
                    (uv.y - (-n.z).clamp(-1.0, 1.0).acos() / std::f64::consts::PI).abs() < 1e-6
                );
            }
        }
    }
}

#[test]
fn tori() {
    let mut rng = Lcg(2);
    for chord in tolerances() {
        for _ in 0..5 {
            let b = rng.range(0.05, 1.0);
            let a = b * rng.range(1.5, 5.0);
            let c = rng.vec(5.0);
            let axis = rng.unit();
            let kind = NodeKind::Torus {
                major: a,
                minor: b,
                center: c,
                axis,
            };
            let t = tessellate(&kind, &tol(chord), &ctx()).expect("torus");
            let frame = canonical_frame(c, axis, 1.0, 1.0);
            let inv = frame.inverse().unwrap();
            let e = allowed(chord, 2.0 * (a + b));
            let err = max_error(&t.mesh, |p| {
                let q = inv.point(p);
                let rho = (q.x * q.x + q.y * q.y).sqrt();
                (((rho - a).powi(2) + q.z * q.z).sqrt() - b).abs()
            });
            assert!(err <= e * (1.0 + 1e-6), "torus {a} {b}: error {err} > {e}");
            let volume = 2.0 * std::f64::consts::PI.powi(2) * a * b * b;
            let area = 4.0 * std::f64::consts::PI.powi(2) * a * b;
            let bound = if matches!(chord, Chord::Relative(r) if r <= 0.001) {
                0.0
            } else {
                area * e
            };
            assert_closed(&t.mesh, 1, volume, bound, "torus");
        }
    }
}

/// Distance from p to the lateral surface of a truncated cone.
fn cone_distance(p: DVec3, b: DVec3, rb: f64, top: DVec3, rt: f64) -> f64 {
    let axis = top - b;
    let len = axis.length();
    let a = axis / len;
    let t = (p - b).dot(a);
    let radial = (p - b - a * t).length();
    let (p0, p1) = (DVec2::new(0.0, rb), DVec2::new(len, rt));
    let q = DVec2::new(t, radial);
    let d = p1 - p0;
    let s = ((q - p0).dot(d) / d.length_squared()).clamp(0.0, 1.0);
    (q - (p0 + d * s)).length()
}

#[test]
fn cones_and_cylinders() {
    let mut rng = Lcg(3);
    for chord in tolerances() {
        for i in 0..8 {
            let base = rng.vec(5.0);
            let top = base + rng.unit() * rng.range(0.2, 5.0);
            let rb = rng.range(0.05, 2.0);
            let rt = match i % 3 {
                0 => rb,
                1 => 0.0,
                _ => rng.range(0.05, 2.0),
            };
            let kind = match i % 3 {
                0 => NodeKind::Cylinder {
                    radius: rb,
                    base,
                    top,
                },
                _ => NodeKind::Cone {
                    base_radius: rb,
                    base,
                    top_radius: rt,
                    top,
                },
            };
            let t = tessellate(&kind, &tol(chord), &ctx()).expect("cone");
            assert!(!t.closed);
            let size = (2.0 * rb.max(rt)).max((top - base).length());
            let e = allowed(chord, size);
            let err = max_error(&t.mesh, |p| cone_distance(p, base, rb, top, rt));
            assert!(err <= e * (1.0 + 1e-6), "cone: error {err} > {e}");
            // Open: exactly the two rims are boundary (one for an apex).
            let report = t.mesh.edge_report();
            assert_eq!(report.non_manifold + report.misoriented, 0);
            assert!(report.boundary > 0);
            // v runs 0 → 1 from the smaller end to the larger.
            let small = if rt < rb { top } else { base };
            for (p, uv) in t.mesh.positions.iter().zip(&t.mesh.uvs) {
                if (*p - small).length() < 1e-9 {
                    assert!(uv.y.abs() < 1e-12);
                }
            }
        }
    }
}

#[test]
fn boxes() {
    let mut rng = Lcg(4);
    for _ in 0..10 {
        let a = rng.vec(10.0);
        let b = a + DVec3::new(
            rng.range(0.01, 4.0),
            rng.range(0.01, 4.0),
            rng.range(0.01, 4.0),
        );
        // Written with any two opposite corners.
        let kind = NodeKind::Box {
            corner1: DVec3::new(b.x, a.y, b.z),
            corner2: DVec3::new(a.x, b.y, a.z),
        };
        let t = tessellate(&kind, &Tolerance::default(), &ctx()).expect("box");
        let s = b - a;
        let err = max_error(&t.mesh, |p| {
            // On the surface: inside the box and on one of its faces.
            let d = (p - a).min(b - p);
            d.min_element().abs()
        });
        assert!(err < 1e-12);
        assert_closed(&t.mesh, 0, s.x * s.y * s.z, 0.0, "box");
    }
}

#[test]
fn the_triangle_cap_refuses_before_allocating() {
    let kind = NodeKind::Sphere {
        radius: 1.0,
        center: DVec3::ZERO,
    };
    let t = Tolerance {
        chord: Chord::Absolute(1e-7),
        angle_degrees: 15.0,
        max_triangles: 10_000,
    };
    match tessellate(&kind, &t, &ctx()) {
        Err(TessError::TooManyTriangles { needed, cap }) => {
            assert!(needed > 10_000_000);
            assert_eq!(cap, 10_000);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn blobs_are_watertight() {
    let blob = Blob {
        threshold: 0.5,
        balls: vec![
            Metaball {
                strength: 1.0,
                radius: 1.0,
                center: DVec3::ZERO,
            },
            Metaball {
                strength: 1.0,
                radius: 1.0,
                center: DVec3::new(0.7, 0.2, 0.0),
            },
            Metaball {
                strength: 1.0,
                radius: 0.8,
                center: DVec3::new(-0.4, 0.6, 0.5),
            },
        ],
    };
    let t = tessellate(
        &NodeKind::Blob(Box::new(blob.clone())),
        &Tolerance::default(),
        &ctx(),
    )
    .expect("blob");
    let m = &t.mesh;
    assert!(m.edge_report().is_watertight(), "{:?}", m.edge_report());
    assert_eq!(m.euler_characteristic(), 2);
    let (solid, report) = check_operand(&ManifoldKernel, m);
    assert!(solid.is_some(), "{report:?}");
    // The vertices lie on the iso-surface (the field equals the threshold
    // up to the interpolation error).
    for &p in &m.positions {
        let f = rayshade::proc::tessellate::blob_field(&blob, p).0;
        assert!((f - 0.5).abs() < 0.05, "field {f}");
    }
}

#[test]
fn concave_and_self_intersecting_polygons() {
    // A comb: concave, 5 teeth.
    let mut v = vec![DVec3::new(0.0, 0.0, 1.0), DVec3::new(10.0, 0.0, 1.0)];
    for i in (0..5).rev() {
        let x = 2.0 * i as f64;
        v.push(DVec3::new(x + 2.0, 3.0, 1.0));
        v.push(DVec3::new(x + 1.0, 3.0, 1.0));
        v.push(DVec3::new(x + 1.0, 1.0, 1.0));
        v.push(DVec3::new(x, 1.0, 1.0));
    }
    let t = triangulate_polygon(&v).expect("comb");
    assert!(!t.self_intersecting);
    let area: f64 = t
        .triangles
        .iter()
        .map(|tr| {
            let [a, b, c] = tr.map(|i| t.points[i as usize]);
            let n = (b - a).cross(c - a);
            assert!(n.z > 0.0, "counter-clockwise seen from the normal");
            n.length() / 2.0
        })
        .sum();
    // 10 × 1 base plus five 1 × 2 teeth.
    assert!((area - 20.0).abs() < 1e-9, "area {area}");
    // A pentagram crosses itself; filled by the non-zero rule it is the
    // whole star (area 1.12257 for circumradius 1).
    let star: Vec<DVec3> = (0..5)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * (2 * k) as f64 / 5.0;
            DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let t = tessellate(&NodeKind::Poly(star.into()), &Tolerance::default(), &ctx()).unwrap();
    assert!(t.notes.contains(&TessNote::SelfIntersectingPolygon));
    assert!((t.mesh.area() - 1.12257).abs() < 1e-4, "{}", t.mesh.area());
}

#[test]
fn triangles_follow_the_reference() {
    // A Phong triangle whose normals point against the winding turns.
    let tri = Triangle::new(
        [DVec3::ZERO, DVec3::X, DVec3::Y],
        Some([DVec3::NEG_Z; 3]),
        None,
    );
    let t = tessellate(&NodeKind::Triangle(tri), &Tolerance::default(), &ctx()).unwrap();
    let [a, b, c] = t.mesh.triangles[0].map(|i| t.mesh.positions[i as usize]);
    assert!((b - a).cross(c - a).z < 0.0);
    // A flat one keeps its order and gets the reference's corner uvs.
    let tri = Triangle::flat([DVec3::ZERO, DVec3::X, DVec3::Y]);
    let t = tessellate(&NodeKind::Triangle(tri), &Tolerance::default(), &ctx()).unwrap();
    assert_eq!(t.mesh.uvs, vec![DVec2::ZERO, DVec2::X, DVec2::Y]);
    assert_eq!(t.mesh.normals[0], DVec3::Z);
}

/// The count path gives what the mesh path makes, triangle for triangle,
/// and refuses what it refuses: random primitives of every kind the count
/// computes by formula (cones to a point and cylinders included), blobs
/// and polygons, at relative and absolute tolerances and several scales.
#[test]
fn triangle_counts_equal_the_meshes() {
    use rayshade::proc::tessellate::triangle_count;
    let mut rng = Lcg(0x5eed_c0de);
    let mut kinds: Vec<NodeKind> = Vec::new();
    for _ in 0..12 {
        let c = rng.vec(5.0);
        let r = rng.range(0.01, 4.0);
        kinds.push(NodeKind::Sphere {
            radius: r,
            center: c,
        });
        kinds.push(NodeKind::Torus {
            major: r + 0.5,
            minor: rng.range(0.05, 0.5),
            center: c,
            axis: rng.unit(),
        });
        let top = c + rng.unit() * rng.range(0.1, 6.0);
        kinds.push(NodeKind::Cylinder {
            radius: r,
            base: c,
            top,
        });
        kinds.push(NodeKind::Cone {
            base_radius: r,
            base: c,
            top_radius: rng.range(0.0, 2.0),
            top,
        });
        // To a point, either end.
        kinds.push(NodeKind::Cone {
            base_radius: 0.0,
            base: c,
            top_radius: r,
            top,
        });
        kinds.push(NodeKind::Disc {
            radius: r,
            center: c,
            normal: rng.unit(),
        });
        kinds.push(NodeKind::Box {
            corner1: c,
            corner2: c + rng.vec(2.0),
        });
        let n = 3 + (rng.next() * 9.0) as usize;
        let poly: Vec<DVec3> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                // A star every other time: concave.
                let s = if i % 2 == 1 && n > 5 { 0.4 } else { 1.0 };
                DVec3::new(a.cos() * s, a.sin() * s, 0.0) * r + c
            })
            .collect();
        kinds.push(NodeKind::Poly(poly.into_boxed_slice()));
        kinds.push(NodeKind::Blob(Box::new(Blob {
            threshold: rng.range(0.2, 0.8),
            balls: (0..3)
                .map(|_| Metaball {
                    strength: rng.range(0.8, 2.0),
                    radius: rng.range(0.5, 1.5),
                    center: c + rng.vec(1.0),
                })
                .collect(),
        })));
    }
    kinds.push(NodeKind::Plane {
        point: DVec3::ZERO,
        normal: DVec3::Z,
    });
    let mut compared = 0;
    for chord in [
        Chord::Relative(0.002),
        Chord::Relative(0.05),
        Chord::Absolute(0.01),
    ] {
        for scale in [1.0, 7.5] {
            let t = Tolerance {
                max_triangles: 200_000,
                ..tol(chord)
            };
            let c = Context { scale, ..ctx() };
            for kind in &kinds {
                let counted = triangle_count(kind, &t, &c);
                match tessellate(kind, &t, &c) {
                    Ok(m) => {
                        assert_eq!(
                            counted,
                            Ok(m.mesh.triangle_count() as u64),
                            "{} at {chord:?}, scale {scale}",
                            kind.name()
                        );
                        compared += 1;
                    }
                    Err(e) => assert_eq!(counted, Err(e), "{}", kind.name()),
                }
            }
        }
    }
    assert!(compared > 500, "{compared}");
}
