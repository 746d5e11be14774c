//! The Manifold wrapper against the facts measured on this machine, and the
//! checks Manifold does not do (inside-out solids, overlapping shells).

use glam::{DVec2, DVec3};
use rayshade::csg::manifold::ManifoldKernel;
use rayshade::csg::{boolean, check_operand, BoolOp, CsgKernel, Rejection, Status};
use rayshade::proc::mesh::{Mesh, Provenance};
use rayshade::scene::NodeId;

fn src(n: u32) -> Provenance {
    Provenance {
        node: NodeId(n),
        material: n,
    }
}

/// A unit cube at `o` with 8 shared corners and 12 outward triangles.
pub fn cube(o: DVec3, tag: u32) -> Mesh {
    let mut m = Mesh::with_source(src(tag));
    for i in 0..8 {
        let p = o + DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        m.vertex(p, DVec3::Z, DVec2::ZERO);
    }
    let quads = [
        [1, 3, 7, 5],
        [0, 4, 6, 2],
        [2, 6, 7, 3],
        [0, 1, 5, 4],
        [4, 5, 7, 6],
        [0, 2, 3, 1],
    ];
    for q in quads {
        m.tri(q[0], q[1], q[2]);
        m.tri(q[0], q[2], q[3]);
    }
    m
}

fn volume_of(op: BoolOp) -> (f64, Mesh) {
    let k = ManifoldKernel;
    let mut a = cube(DVec3::ZERO, 1);
    let mut b = cube(DVec3::splat(0.5), 2);
    let out = boolean(&k, &mut a, &mut b, op);
    (out.volume, out.mesh.expect("both cubes are valid"))
}

#[test]
fn two_cubes_offset_by_half() {
    let (u, _) = volume_of(BoolOp::Union);
    let (d, dm) = volume_of(BoolOp::Difference);
    let (i, im) = volume_of(BoolOp::Intersect);
    assert!((u - 1.875).abs() < 1e-9, "union {u}");
    assert!((d - 0.875).abs() < 1e-9, "difference {d}");
    assert!((i - 0.125).abs() < 1e-9, "intersection {i}");
    // Our own signed volume of the returned mesh agrees.
    assert!((dm.signed_volume() - 0.875).abs() < 1e-9);
    assert!(dm.edge_report().is_watertight());
    // Provenance: the difference has faces of both cubes, the intersection
    // too; every face keeps one of the two sources.
    let tags = |m: &Mesh| {
        let mut t: Vec<u32> = m
            .tri_source
            .iter()
            .map(|&s| m.sources[s as usize].material)
            .collect();
        t.sort();
        t.dedup();
        t
    };
    assert_eq!(tags(&dm), vec![1, 2]);
    assert_eq!(tags(&im), vec![1, 2]);
}

#[test]
fn manifold_statuses() {
    let k = ManifoldKernel;
    let status = |m: &Mesh| k.status(&k.solid(m));
    assert_eq!(status(&cube(DVec3::ZERO, 0)), Status::NoError);
    let mut reversed = cube(DVec3::ZERO, 0);
    reversed.triangles[0].swap(1, 2);
    assert_eq!(status(&reversed), Status::NotManifold);
    let mut open = cube(DVec3::ZERO, 0);
    open.triangles.pop();
    open.tri_source.pop();
    assert_eq!(status(&open), Status::NotManifold);
    let mut dup = cube(DVec3::ZERO, 0);
    dup.tri(1, 3, 7);
    assert_eq!(status(&dup), Status::NotManifold);
    let mut nan = cube(DVec3::ZERO, 0);
    nan.positions[3].x = f64::NAN;
    assert_eq!(status(&nan), Status::NonFiniteVertex);
}

#[test]
fn inside_out_is_accepted_by_manifold_but_rejected_by_us() {
    let k = ManifoldKernel;
    let mut m = cube(DVec3::ZERO, 0);
    m.flip();
    let s = k.solid(&m);
    assert_eq!(k.status(&s), Status::NoError);
    assert!((k.volume(&s) + 1.0).abs() < 1e-9);
    let (solid, report) = check_operand(&k, &m);
    assert!(solid.is_none());
    assert!(matches!(
        report.rejection,
        Some(Rejection::InsideOut { .. })
    ));
}

#[test]
fn overlapping_shells_are_accepted_by_manifold_and_counted_by_us() {
    let k = ManifoldKernel;
    let mut m = cube(DVec3::ZERO, 0);
    m.append(&cube(DVec3::splat(0.5), 0));
    let (solid, report) = check_operand(&k, &m);
    assert!(solid.is_some());
    assert_eq!(report.status, Status::NoError);
    assert_eq!(report.shells, 2);
}

#[test]
fn a_bad_index_is_vertex_out_of_bounds() {
    use rayshade::csg::manifold::{ManifoldSolid, RawMesh};
    let mut raw = RawMesh::from_mesh(&cube(DVec3::ZERO, 0));
    let n = (raw.props.len() / 9) as u64;
    raw.tris[4] = n + 10;
    assert_eq!(
        ManifoldSolid::from_raw(&mut raw).status(),
        Status::VertexOutOfBounds
    );
}
