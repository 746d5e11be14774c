//! Closed shells made of open pieces.
//!
//! Rayshade's open primitives bound a volume only together: triangles and
//! polygons that share edges (a mesh), or a cylinder or cone whose two ends
//! are closed by discs (the idiom of `csg.ray`, `glass.def.ray`,
//! `ashtray.def.ray`). [`analyse`] groups a set of [`Piece`]s into
//! [`Component`]s and says for each whether it is closed and consistently
//! oriented (LANGUAGE.md §17.9: a CSG operand must enclose a volume "with
//! consistently outward normals").
//!
//! Meshes: vertices are welded within the tolerance (a hash grid), every
//! edge is counted with its direction. A closed mesh uses every edge twice;
//! it is consistently oriented when each edge is used once in each
//! direction. Orientation is propagated across edges from one face; the
//! signed volume (divergence theorem) then says which of the two
//! orientations points outward, and the faces on the other side are the
//! reversed ones.

use super::FastMap as HashMap;

use glam::DVec3;

use super::{mirrors, similarity_scale, Piece};
use crate::scene::transform::Affine;
use crate::scene::{NodeKind, Scene};

/// What a group of pieces amounts to.
#[derive(Clone, Debug, PartialEq)]
pub enum Component {
    /// A closed primitive (sphere, box, torus, blob).
    Solid { piece: usize },
    /// A CSG node below: closed if its own operands are.
    Csg { piece: usize },
    /// Triangles and polygons connected by shared edges.
    Mesh(Mesh),
    /// A cylinder or cone with the discs that close its ends.
    Tube(Tube),
    /// A piece that bounds no volume on its own and was not matched:
    /// plane, height field, lone disc, or a tube the analysis cannot judge.
    Open { piece: usize, why: OpenWhy },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpenWhy {
    Plane,
    Heightfield,
    /// A disc that closes no tube end.
    LoneDisc,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Indices into the pieces, in input order.
    pub faces: Vec<usize>,
    /// Edges used by one face only (the mesh has holes there).
    pub boundary_edges: usize,
    /// Edges used by more than two faces.
    pub nonmanifold_edges: usize,
    /// A face next to a hole, for labels.
    pub boundary_face: Option<usize>,
    /// For closed orientable meshes: the faces whose winding disagrees with
    /// the outward orientation (empty when consistent).
    pub reversed: Vec<usize>,
    /// For closed orientable meshes: the enclosed volume.
    pub volume: f64,
    /// Every face points inward: the whole mesh is inside out.
    pub inside_out: bool,
    /// Orientation could not be decided (non-manifold or non-orientable).
    pub orientable: bool,
}

impl Mesh {
    pub fn is_closed(&self) -> bool {
        self.boundary_edges == 0 && !self.faces.is_empty()
    }
}

/// One end of a tube.
#[derive(Clone, Debug, PartialEq)]
pub struct TubeEnd {
    pub center: DVec3,
    pub radius: f64,
    /// Unit direction pointing out of the tube at this end.
    pub outward: DVec3,
    /// The disc closing it, if any (index into the pieces).
    pub cap: Option<usize>,
    /// The cap's normal points into the tube.
    pub cap_reversed: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Tube {
    pub piece: usize,
    /// `ends[0]` is the base as written, `ends[1]` the top.
    pub ends: [TubeEnd; 2],
    /// The geometry could not be compared (a non-uniform scale between the
    /// tube and the discs): closure unknown, nothing is reported.
    pub unknown: bool,
}

impl Tube {
    /// True if both ends are closed by a cap or come to a point.
    pub fn is_closed(&self, tol: f64) -> bool {
        self.unknown || self.ends.iter().all(|e| e.cap.is_some() || e.radius <= tol)
    }

    pub fn open_ends(&self, tol: f64) -> Vec<usize> {
        (0..2)
            .filter(|&i| self.ends[i].cap.is_none() && self.ends[i].radius > tol && !self.unknown)
            .collect()
    }
}

impl Component {
    /// Closed as far as this analysis can tell (a CSG node counts as closed
    /// here; the caller checks it on its own).
    pub fn is_closed(&self, tol: f64) -> bool {
        match self {
            Component::Solid { .. } | Component::Csg { .. } => true,
            Component::Mesh(m) => m.is_closed(),
            Component::Tube(t) => t.is_closed(tol),
            Component::Open { .. } => false,
        }
    }

    /// The pieces the component is made of.
    pub fn pieces(&self) -> Vec<usize> {
        match self {
            Component::Solid { piece }
            | Component::Csg { piece }
            | Component::Open { piece, .. } => {
                vec![*piece]
            }
            Component::Mesh(m) => m.faces.clone(),
            Component::Tube(t) => {
                let mut v = vec![t.piece];
                v.extend(t.ends.iter().filter_map(|e| e.cap));
                v
            }
        }
    }
}

/// Groups pieces into components. `tol` is the welding and matching
/// distance.
pub fn analyse(scene: &Scene, pieces: &[Piece], tol: f64) -> Vec<Component> {
    let mut out = Vec::new();
    let mut faces = Vec::new();
    let mut tubes = Vec::new();
    let mut discs = Vec::new();
    for (i, p) in pieces.iter().enumerate() {
        match &scene.node(p.node).kind {
            NodeKind::Sphere { .. }
            | NodeKind::Box { .. }
            | NodeKind::Torus { .. }
            | NodeKind::Blob(_) => out.push(Component::Solid { piece: i }),
            NodeKind::Aggregate(_) => out.push(Component::Csg { piece: i }),
            NodeKind::Triangle(_) | NodeKind::Poly(_) => faces.push(i),
            NodeKind::Cylinder { .. } | NodeKind::Cone { .. } => tubes.push(i),
            NodeKind::Disc { .. } => discs.push(i),
            NodeKind::Plane { .. } => out.push(Component::Open {
                piece: i,
                why: OpenWhy::Plane,
            }),
            NodeKind::Heightfield(_) => out.push(Component::Open {
                piece: i,
                why: OpenWhy::Heightfield,
            }),
            NodeKind::Instance { .. } => {}
        }
    }
    if !faces.is_empty() {
        for m in meshes(scene, pieces, &faces, tol) {
            out.push(Component::Mesh(m));
        }
    }
    let mut used = vec![false; discs.len()];
    for &t in &tubes {
        out.push(Component::Tube(tube(
            scene, pieces, t, &discs, &mut used, tol,
        )));
    }
    for (k, &d) in discs.iter().enumerate() {
        if !used[k] {
            out.push(Component::Open {
                piece: d,
                why: OpenWhy::LoneDisc,
            });
        }
    }
    out
}

/// The vertices of a face piece in the common frame, in winding order
/// (reversed under a mirror, so that the order always says which side is
/// outside).
pub fn face_points(scene: &Scene, piece: &Piece) -> Vec<DVec3> {
    let mut pts: Vec<DVec3> = match &scene.node(piece.node).kind {
        NodeKind::Triangle(t) => {
            let mut p = t.points();
            // A Phong triangle faces where its first vertex normal points:
            // the reference reverses the geometric normal to match (§12.2).
            if let Some(n) = &t.normals() {
                let g = (p[1] - p[0]).cross(p[2] - p[1]);
                if g.dot(n[0]) < 0.0 {
                    p.swap(1, 2);
                }
            }
            p.iter().map(|&q| piece.xf.point(q)).collect()
        }
        NodeKind::Poly(v) => v.iter().map(|&p| piece.xf.point(p)).collect(),
        _ => Vec::new(),
    };
    if mirrors(&piece.xf) {
        pts.reverse();
    }
    pts
}

/// Welds points within `tol` (hash grid with neighbour lookups).
struct Welder {
    cell: f64,
    tol: f64,
    grid: HashMap<(i64, i64, i64), Vec<u32>>,
    points: Vec<DVec3>,
}

impl Welder {
    fn new(tol: f64) -> Welder {
        Welder {
            // Cells much larger than the tolerance: most points are far
            // from a cell's walls and need one lookup.
            cell: tol * 16.0,
            tol,
            grid: HashMap::default(),
            points: Vec::new(),
        }
    }

    /// The cell of a coordinate. Cells are numbered within ±2^52 (whole
    /// numbers in an `f64`, with room for the neighbours `k ± 1`): points
    /// farther out (huge coordinates, far beyond the scene's size from
    /// which the tolerance comes) share the outermost cells, where the
    /// distance test still decides; NaN is cell 0 and welds to nothing.
    fn cell_of(&self, v: f64) -> i64 {
        const MAX_CELL: f64 = (1u64 << 52) as f64;
        (v / self.cell).floor().clamp(-MAX_CELL, MAX_CELL) as i64
    }

    fn key(&self, p: DVec3) -> (i64, i64, i64) {
        (self.cell_of(p.x), self.cell_of(p.y), self.cell_of(p.z))
    }

    fn id(&mut self, p: DVec3) -> u32 {
        let (kx, ky, kz) = self.key(p);
        // Neighbour cells only on the sides where p is within tol of a wall.
        let range = |v: f64, k: i64| -> (i64, i64) {
            (
                self.cell_of(v - self.tol).clamp(k - 1, k),
                self.cell_of(v + self.tol).clamp(k, k + 1),
            )
        };
        let (x0, x1) = range(p.x, kx);
        let (y0, y1) = range(p.y, ky);
        let (z0, z1) = range(p.z, kz);
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                for cz in z0..=z1 {
                    if let Some(list) = self.grid.get(&(cx, cy, cz)) {
                        for &v in list {
                            if (self.points[v as usize] - p).length() <= self.tol {
                                return v;
                            }
                        }
                    }
                }
            }
        }
        let id = self.points.len() as u32;
        self.points.push(p);
        self.grid.entry((kx, ky, kz)).or_default().push(id);
        id
    }
}

struct UnionFind(Vec<u32>);

impl UnionFind {
    fn find(&mut self, mut a: u32) -> u32 {
        while self.0[a as usize] != a {
            let p = self.0[a as usize];
            self.0[a as usize] = self.0[p as usize];
            a = p;
        }
        a
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

/// Connected meshes of the face pieces `faces` (indices into `pieces`).
pub fn meshes(scene: &Scene, pieces: &[Piece], faces: &[usize], tol: f64) -> Vec<Mesh> {
    let mut welder = Welder::new(tol);
    // Vertex loops, consecutive repeats removed.
    let loops: Vec<Vec<u32>> = faces
        .iter()
        .map(|&f| {
            let mut l: Vec<u32> = face_points(scene, &pieces[f])
                .into_iter()
                .map(|p| welder.id(p))
                .collect();
            l.dedup();
            while l.len() > 1 && l.first() == l.last() {
                l.pop();
            }
            l
        })
        .collect();
    // Undirected edge → uses (local face index, forward).
    let mut edges: HashMap<(u32, u32), Vec<(u32, bool)>> = HashMap::default();
    for (fi, l) in loops.iter().enumerate() {
        if l.len() < 3 {
            continue;
        }
        for k in 0..l.len() {
            let (a, b) = (l[k], l[(k + 1) % l.len()]);
            let key = (a.min(b), a.max(b));
            edges.entry(key).or_default().push((fi as u32, a < b));
        }
    }
    let mut uf = UnionFind((0..loops.len() as u32).collect());
    for uses in edges.values() {
        for w in uses.windows(2) {
            uf.union(w[0].0, w[1].0);
        }
    }
    // Group faces by component root, in input order.
    let mut index: HashMap<u32, usize> = HashMap::default();
    let mut groups: Vec<Vec<u32>> = Vec::new();
    for fi in 0..loops.len() as u32 {
        if loops[fi as usize].len() < 3 {
            continue;
        }
        let r = uf.find(fi);
        let g = *index.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(fi);
    }
    // Per-face adjacency over manifold edges: (neighbour, same direction).
    let mut adjacency: Vec<Vec<(u32, bool)>> = vec![Vec::new(); loops.len()];
    let mut boundary = vec![0usize; loops.len()];
    let mut nonmanifold = vec![0usize; loops.len()];
    for uses in edges.values() {
        match uses.len() {
            1 => boundary[uses[0].0 as usize] += 1,
            2 => {
                let ((f, d), (g, e)) = (uses[0], uses[1]);
                if f != g {
                    adjacency[f as usize].push((g, d == e));
                    adjacency[g as usize].push((f, d == e));
                }
            }
            _ => {
                for u in uses {
                    nonmanifold[u.0 as usize] += 1;
                }
            }
        }
    }
    let mut result = Vec::new();
    let mut flip = vec![None::<bool>; loops.len()];
    for g in groups {
        let b: usize = g.iter().map(|&f| boundary[f as usize]).sum();
        let nm: usize = g.iter().map(|&f| nonmanifold[f as usize]).sum();
        let boundary_face = g
            .iter()
            .find(|&&f| boundary[f as usize] > 0)
            .map(|&f| faces[f as usize]);
        let mut orientable = nm == 0;
        // Propagate orientation from the first face.
        let mut stack = vec![g[0]];
        flip[g[0] as usize] = Some(false);
        while let Some(f) = stack.pop() {
            let ff = flip[f as usize].unwrap_or(false);
            for &(n, same) in &adjacency[f as usize] {
                // Two faces using an edge in the same direction disagree.
                let want = ff ^ same;
                match flip[n as usize] {
                    None => {
                        flip[n as usize] = Some(want);
                        stack.push(n);
                    }
                    Some(v) if v != want => orientable = false,
                    _ => {}
                }
            }
        }
        let mut volume = 0.0;
        let mut reversed = Vec::new();
        let mut inside_out = false;
        if b == 0 && orientable {
            for &f in &g {
                let l = &loops[f as usize];
                let s = if flip[f as usize] == Some(true) {
                    -1.0
                } else {
                    1.0
                };
                let p0 = welder.points[l[0] as usize];
                for k in 1..l.len() - 1 {
                    let (p1, p2) = (
                        welder.points[l[k] as usize],
                        welder.points[l[k + 1] as usize],
                    );
                    volume += s * p0.dot(p1.cross(p2)) / 6.0;
                }
            }
            // Faces that agree with the orientation giving a positive volume
            // point outward; the others are reversed.
            let outward_flip = volume < 0.0;
            for &f in &g {
                if flip[f as usize].unwrap_or(false) != outward_flip {
                    reversed.push(faces[f as usize]);
                }
            }
            volume = volume.abs();
            if reversed.len() == g.len() {
                inside_out = true;
                reversed.clear();
            }
        }
        result.push(Mesh {
            faces: g.iter().map(|&f| faces[f as usize]).collect(),
            boundary_edges: b,
            nonmanifold_edges: nm,
            boundary_face,
            reversed,
            volume,
            inside_out,
            orientable,
        });
    }
    result
}

/// A tube's ends in the common frame and the discs that close them.
fn tube(
    scene: &Scene,
    pieces: &[Piece],
    t: usize,
    discs: &[usize],
    used: &mut [bool],
    tol: f64,
) -> Tube {
    let piece = &pieces[t];
    let (rb, b, rt, top) = match &scene.node(piece.node).kind {
        NodeKind::Cylinder { radius, base, top } => (*radius, *base, *radius, *top),
        NodeKind::Cone {
            base_radius,
            base,
            top_radius,
            top,
        } => (*base_radius, *base, *top_radius, *top),
        _ => (0.0, DVec3::ZERO, 0.0, DVec3::ZERO),
    };
    let scale = similarity_scale(&piece.xf);
    let mk = |c: DVec3, r: f64, out: DVec3, s: f64| TubeEnd {
        center: piece.xf.point(c),
        radius: r.abs() * s,
        outward: piece.xf.vector(out).normalize_or_zero(),
        cap: None,
        cap_reversed: false,
    };
    let axis = top - b;
    let s = scale.unwrap_or(1.0);
    let mut tube = Tube {
        piece: t,
        ends: [mk(b, rb, -axis, s), mk(top, rt, axis, s)],
        unknown: false,
    };
    let mut skipped = false;
    for end in tube.ends.iter_mut() {
        let tol_r = tol.max(end.radius * 1e-4);
        for (k, &d) in discs.iter().enumerate() {
            if used[k] {
                continue;
            }
            let dp = &pieces[d];
            let NodeKind::Disc {
                radius,
                center,
                normal,
            } = &scene.node(dp.node).kind
            else {
                continue;
            };
            // Compare in the discs' own frame when both share a transform
            // (exact under any scale), else in the common frame, which needs
            // similarities to keep circles circles.
            let (dc, dr, dn, ec, er, eo) = if dp.xf == piece.xf {
                let inv = piece.xf.inverse().unwrap_or(Affine::IDENTITY);
                (
                    *center,
                    radius.abs(),
                    normal.normalize_or_zero(),
                    inv.point(end.center),
                    end.radius / s,
                    inv.vector(end.outward).normalize_or_zero(),
                )
            } else {
                let (Some(_), Some(ds)) = (scale, similarity_scale(&dp.xf)) else {
                    skipped = true;
                    continue;
                };
                let mut n = inverse_transpose(&dp.xf, *normal);
                if n == DVec3::ZERO {
                    continue;
                }
                n = n.normalize();
                (
                    dp.xf.point(*center),
                    radius.abs() * ds,
                    n,
                    end.center,
                    end.radius,
                    end.outward,
                )
            };
            if (dc - ec).length() <= tol_r && (dr - er).abs() <= tol_r.max(er * 1e-3) {
                let along = dn.dot(eo);
                if along.abs() >= 1.0 - 1e-6 {
                    end.cap = Some(d);
                    end.cap_reversed = along < 0.0;
                    used[k] = true;
                    break;
                }
            }
        }
    }
    if skipped {
        // Discs that could not be compared (non-uniform scales): the tube
        // may be closed; say nothing.
        tube.unknown = tube.ends.iter().any(|e| e.cap.is_none() && e.radius > tol);
    }
    tube
}

/// A normal mapped with the inverse transpose of the affine part.
pub fn inverse_transpose(xf: &Affine, n: DVec3) -> DVec3 {
    match xf.inverse() {
        // Row-vector convention: normals map with the inverse's transpose,
        // i.e. as `inv.m · n` in column form.
        Some(inv) => {
            let m = &inv.m;
            DVec3::new(
                m[0][0] * n.x + m[0][1] * n.y + m[0][2] * n.z,
                m[1][0] * n.x + m[1][1] * n.y + m[1][2] * n.z,
                m[2][0] * n.x + m[2][1] * n.y + m[2][2] * n.z,
            )
        }
        None => DVec3::ZERO,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::geometry::Triangle;
    use crate::scene::{Binding, Node, NodeId};
    use crate::span::{SourceUnit, Span};
    use std::sync::Arc;

    fn scene_with(kinds: Vec<NodeKind>) -> (Scene, Vec<Piece>) {
        let mut s = Scene::new(Arc::new(SourceUnit::from_text("t.ray", "")));
        let mut pieces = Vec::new();
        for k in kinds {
            s.nodes.push(Node {
                kind: k,
                surface: Binding::None,
                transforms: Box::new([]),
                textures: Box::new([]),
                span: Span::default(),
            });
            let id = NodeId(s.nodes.len() as u32 - 1);
            pieces.push(Piece {
                node: id,
                xf: Affine::IDENTITY,
                path: Box::new([id]),
            });
        }
        (s, pieces)
    }

    fn tri(a: DVec3, b: DVec3, c: DVec3) -> NodeKind {
        NodeKind::Triangle(Triangle::flat([a, b, c]))
    }

    fn tetra(reverse_last: bool, all: bool) -> Vec<NodeKind> {
        let (o, x, y, z) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        // Counter-clockwise seen from outside.
        let mut t = vec![[o, y, x], [o, x, z], [o, z, y], [x, y, z]];
        if reverse_last {
            t[3].swap(1, 2);
        }
        if all {
            for f in &mut t {
                f.swap(1, 2);
            }
        }
        t.into_iter().map(|[a, b, c]| tri(a, b, c)).collect()
    }

    #[test]
    fn closed_consistent_tetrahedron() {
        let (s, p) = scene_with(tetra(false, false));
        let c = analyse(&s, &p, 1e-9);
        let [Component::Mesh(m)] = &c[..] else {
            panic!("{c:?}")
        };
        assert!(m.is_closed() && m.orientable && !m.inside_out);
        assert!(m.reversed.is_empty());
        assert!((m.volume - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn one_reversed_face_is_found() {
        let (s, p) = scene_with(tetra(true, false));
        let c = analyse(&s, &p, 1e-9);
        let [Component::Mesh(m)] = &c[..] else {
            panic!("{c:?}")
        };
        assert!(m.is_closed());
        assert_eq!(m.reversed, vec![3]);
    }

    #[test]
    fn inside_out_and_open() {
        let (s, p) = scene_with(tetra(false, true));
        let c = analyse(&s, &p, 1e-9);
        let [Component::Mesh(m)] = &c[..] else {
            panic!("{c:?}")
        };
        assert!(m.inside_out && m.reversed.is_empty());
        let (s, p) = scene_with(tetra(false, false).into_iter().take(3).collect());
        let c = analyse(&s, &p, 1e-9);
        let [Component::Mesh(m)] = &c[..] else {
            panic!("{c:?}")
        };
        assert!(!m.is_closed());
        assert_eq!(m.boundary_edges, 3);
    }

    #[test]
    fn capped_cylinder_is_closed() {
        let cyl = NodeKind::Cylinder {
            radius: 1.0,
            base: DVec3::ZERO,
            top: DVec3::Z,
        };
        let cap = |z: f64, nz: f64| NodeKind::Disc {
            radius: 1.0,
            center: DVec3::new(0.0, 0.0, z),
            normal: DVec3::new(0.0, 0.0, nz),
        };
        let (s, p) = scene_with(vec![cyl.clone(), cap(0.0, -1.0), cap(1.0, 1.0)]);
        let c = analyse(&s, &p, 1e-9);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(c[0].is_closed(1e-9));
        let (s, p) = scene_with(vec![cyl.clone(), cap(1.0, -1.0)]);
        let c = analyse(&s, &p, 1e-9);
        let Component::Tube(t) = &c[0] else {
            panic!("{c:?}")
        };
        assert_eq!(t.open_ends(1e-9), vec![0]);
        assert!(t.ends[1].cap_reversed);
    }
}
