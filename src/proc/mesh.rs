//! The indexed triangle mesh every tessellated primitive becomes, with
//! per-face provenance, and the topology checks the exporter, the CSG
//! evaluator and `rayshade lint --deep` share.
//!
//! Vertices carry their attributes (position, normal, uv), so a crease or a
//! texture seam is two vertices at the same position. Topology (watertight,
//! Euler characteristic, shells) is therefore computed on the *welded* mesh:
//! vertices whose positions are bit-identical are the same point. The
//! tessellators make seam duplicates bit-identical on purpose (they copy the
//! position instead of recomputing it), so welding needs no tolerance.

use std::collections::HashMap;

use glam::{DVec2, DVec3};

use crate::scene::transform::Affine;
use crate::scene::NodeId;

/// Where a triangle comes from: the primitive node and an opaque material
/// tag chosen by the caller (the exporter's material index, the linter's
/// surface id). Booleans keep it per face.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Provenance {
    pub node: NodeId,
    pub material: u32,
}

/// An indexed triangle mesh with per-vertex normals and uvs and per-triangle
/// provenance. Triangles are counter-clockwise seen from the side their
/// normal points to (outside, for closed primitives).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<DVec3>,
    /// One per position, unit length.
    pub normals: Vec<DVec3>,
    /// One per position, rayshade's inverse mapping (LANGUAGE.md §17.11).
    pub uvs: Vec<DVec2>,
    pub triangles: Vec<[u32; 3]>,
    /// One per triangle: an index into `sources`.
    pub tri_source: Vec<u32>,
    pub sources: Vec<Provenance>,
}

/// Appends meshes to one, one at a time, each as [`Mesh::append`] would,
/// but with the sources merged through a hash map: appending the meshes
/// of n primitives with [`Mesh::append`] compares every new source with
/// all the earlier ones (quadratic; seconds for an imported mesh of
/// 100,000 faces). Appending as they are made, instead of collecting them
/// first, means a million small meshes never exist at once.
pub struct MeshAppender {
    mesh: Mesh,
    /// FxHash: SipHash of a (node, material) per primitive was 4 % of an
    /// OBJ → glTF conversion; the keys are not attacker-chosen.
    index: rustc_hash::FxHashMap<Provenance, u32>,
    map: Vec<u32>,
}

impl MeshAppender {
    /// Starts from `mesh` (its sources are indexed).
    pub fn new(mesh: Mesh) -> MeshAppender {
        let index = mesh
            .sources
            .iter()
            .enumerate()
            .map(|(i, s)| (*s, i as u32))
            .collect();
        MeshAppender {
            mesh,
            index,
            map: Vec::new(),
        }
    }

    pub fn push(&mut self, other: &Mesh) {
        let m = &mut self.mesh;
        let base = m.positions.len() as u32;
        m.positions.extend_from_slice(&other.positions);
        m.normals.extend_from_slice(&other.normals);
        m.uvs.extend_from_slice(&other.uvs);
        self.map.clear();
        for s in &other.sources {
            let next = m.sources.len() as u32;
            let i = *self.index.entry(*s).or_insert(next);
            if i == next {
                m.sources.push(*s);
            }
            self.map.push(i);
        }
        for (t, &s) in other.triangles.iter().zip(&other.tri_source) {
            m.triangles.push([t[0] + base, t[1] + base, t[2] + base]);
            m.tri_source.push(self.map[s as usize]);
        }
    }

    /// Appends new vertices and triangles over them (indices from 0 at the
    /// first new vertex), all from one source, as [`Self::push`] of their
    /// mesh would.
    pub fn push_indexed(
        &mut self,
        vertices: impl IntoIterator<Item = (DVec3, DVec3, DVec2)>,
        triangles: &[[u32; 3]],
        source: Provenance,
    ) {
        let m = &mut self.mesh;
        let next = m.sources.len() as u32;
        let s = *self.index.entry(source).or_insert(next);
        if s == next {
            m.sources.push(source);
        }
        let base = m.positions.len() as u32;
        for (p, n, uv) in vertices {
            m.positions.push(p);
            m.normals.push(n);
            m.uvs.push(uv);
        }
        for t in triangles {
            m.triangles.push(t.map(|i| i + base));
            m.tri_source.push(s);
        }
    }

    /// Makes room for this many more vertices and triangles.
    pub fn reserve(&mut self, vertices: usize, triangles: usize) {
        let m = &mut self.mesh;
        m.positions.reserve(vertices);
        m.normals.reserve(vertices);
        m.uvs.reserve(vertices);
        m.triangles.reserve(triangles);
        m.tri_source.reserve(triangles);
    }

    /// Appends one triangle of three new vertices, as [`Self::push`] of
    /// its one-triangle mesh would.
    pub fn push_triangle(&mut self, vertices: [(DVec3, DVec3, DVec2); 3], source: Provenance) {
        self.push_indexed(vertices, &[[0, 1, 2]], source);
    }

    pub fn is_empty(&self) -> bool {
        self.mesh.is_empty()
    }

    pub fn finish(self) -> Mesh {
        self.mesh
    }
}

/// Axis-aligned bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Aabb::EMPTY
    }
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    pub fn add(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    pub fn size(&self) -> DVec3 {
        if self.is_empty() {
            DVec3::ZERO
        } else {
            self.max - self.min
        }
    }

    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    /// The eight corners.
    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            DVec3::new(a.x, a.y, a.z),
            DVec3::new(b.x, a.y, a.z),
            DVec3::new(a.x, b.y, a.z),
            DVec3::new(b.x, b.y, a.z),
            DVec3::new(a.x, a.y, b.z),
            DVec3::new(b.x, a.y, b.z),
            DVec3::new(a.x, b.y, b.z),
            DVec3::new(b.x, b.y, b.z),
        ]
    }

    /// The bounds of this box's image under an affine map (an empty box
    /// stays as it is).
    pub fn transformed(&self, a: &Affine) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        Aabb::of_points(self.corners().iter().map(|&c| a.point(c)))
    }

    pub fn point(p: DVec3) -> Aabb {
        Aabb { min: p, max: p }
    }

    pub fn of_points(points: impl IntoIterator<Item = DVec3>) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.add(p);
        }
        b
    }

    pub fn intersection(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.max(o.min),
            max: self.max.min(o.max),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    pub fn grown(&self, by: f64) -> Aabb {
        Aabb {
            min: self.min - DVec3::splat(by),
            max: self.max + DVec3::splat(by),
        }
    }

    pub fn overlaps_volume(&self, o: &Aabb, tol: f64) -> bool {
        let i = self.intersection(o);
        let e = i.max - i.min;
        e.x > tol && e.y > tol && e.z > tol
    }

    pub fn apart(&self, o: &Aabb, tol: f64) -> bool {
        self.min.x > o.max.x + tol
            || o.min.x > self.max.x + tol
            || self.min.y > o.max.y + tol
            || o.min.y > self.max.y + tol
            || self.min.z > o.max.z + tol
            || o.min.z > self.max.z + tol
    }

    pub fn contains(&self, o: &Aabb, tol: f64) -> bool {
        o.min.x >= self.min.x - tol
            && o.min.y >= self.min.y - tol
            && o.min.z >= self.min.z - tol
            && o.max.x <= self.max.x + tol
            && o.max.y <= self.max.y + tol
            && o.max.z <= self.max.z + tol
    }

    pub fn diagonal(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            (self.max - self.min).length()
        }
    }
}

/// What the edge structure of a welded mesh says.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeReport {
    /// Distinct welded vertices used by triangles.
    pub vertices: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges used by exactly one triangle (holes).
    pub boundary: usize,
    /// Edges used by more than two triangles.
    pub non_manifold: usize,
    /// Edges used twice in the same direction (neighbours disagree on
    /// orientation).
    pub misoriented: usize,
    /// Triangles with two equal welded corners.
    pub degenerate: usize,
}

impl EdgeReport {
    /// Closed, 2-manifold and consistently oriented.
    pub fn is_watertight(&self) -> bool {
        self.boundary == 0 && self.non_manifold == 0 && self.misoriented == 0
    }
}

/// The normal transformed by the inverse of the map it is carried by
/// (EXACT.md §0.5, "normal through a matrix Q = the inverse"), normalized.
pub fn normal_xform(inv: &Affine, n: DVec3) -> DVec3 {
    let q = &inv.m;
    DVec3::new(
        n.x * q[0][0] + n.y * q[0][1] + n.z * q[0][2],
        n.x * q[1][0] + n.y * q[1][1] + n.z * q[1][2],
        n.x * q[2][0] + n.y * q[2][1] + n.z * q[2][2],
    )
    .normalize_or_zero()
}

impl Mesh {
    /// An empty mesh whose triangles will all come from one source.
    pub fn with_source(source: Provenance) -> Mesh {
        Mesh {
            sources: vec![source],
            ..Mesh::default()
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Adds a vertex, returns its index.
    pub fn vertex(&mut self, p: DVec3, n: DVec3, uv: DVec2) -> u32 {
        self.positions.push(p);
        self.normals.push(n);
        self.uvs.push(uv);
        (self.positions.len() - 1) as u32
    }

    /// Adds a triangle from source 0.
    pub fn tri(&mut self, a: u32, b: u32, c: u32) {
        self.triangles.push([a, b, c]);
        self.tri_source.push(0);
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for &p in &self.positions {
            b.add(p);
        }
        b
    }

    /// Appends another mesh (its sources are merged by value).
    pub fn append(&mut self, other: &Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.uvs.extend_from_slice(&other.uvs);
        let map: Vec<u32> = other
            .sources
            .iter()
            .map(|s| self.source_index(*s))
            .collect();
        for (t, &s) in other.triangles.iter().zip(&other.tri_source) {
            self.triangles.push([t[0] + base, t[1] + base, t[2] + base]);
            self.tri_source.push(map[s as usize]);
        }
    }

    /// Appends many meshes at once: [`MeshAppender`] over them in turn.
    pub fn append_all(&mut self, others: &[Mesh]) {
        let (mut p, mut t) = (0, 0);
        for o in others {
            p += o.positions.len();
            t += o.triangles.len();
        }
        self.positions.reserve(p);
        self.normals.reserve(p);
        self.uvs.reserve(p);
        self.triangles.reserve(t);
        self.tri_source.reserve(t);
        let mut appender = MeshAppender::new(std::mem::take(self));
        for other in others {
            appender.push(other);
        }
        *self = appender.finish();
    }

    /// The index of a source, added if new.
    pub fn source_index(&mut self, s: Provenance) -> u32 {
        match self.sources.iter().position(|x| *x == s) {
            Some(i) => i as u32,
            None => {
                self.sources.push(s);
                (self.sources.len() - 1) as u32
            }
        }
    }

    /// Sets every triangle's source to one provenance.
    pub fn set_source(&mut self, s: Provenance) {
        self.sources = vec![s];
        self.tri_source.iter_mut().for_each(|x| *x = 0);
    }

    /// Applies an affine map (row-vector convention) given with its
    /// inverse; normals go through the inverse transpose, and a mirroring
    /// map reverses the triangles so they stay counter-clockwise.
    pub fn transform(&mut self, fwd: &Affine, inv: &Affine) {
        for p in &mut self.positions {
            *p = fwd.point(*p);
        }
        for n in &mut self.normals {
            *n = normal_xform(inv, *n);
        }
        if fwd.determinant() < 0.0 {
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
    }

    /// Reverses every triangle and normal (turns the mesh inside out).
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
        for n in &mut self.normals {
            *n = -*n;
        }
    }

    /// For each vertex, the first vertex with a bit-identical position.
    pub fn weld(&self) -> Vec<u32> {
        let mut first: HashMap<[u64; 3], u32> = HashMap::with_capacity(self.positions.len());
        self.positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                // -0.0 and 0.0 are the same point.
                let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
                *first.entry(key).or_insert(i as u32)
            })
            .collect()
    }

    /// Moves every vertex lying within `tol` of an earlier one onto that
    /// one's position, so that [`Mesh::weld`] joins them; returns how many
    /// moved. For meshes whose seams were computed along two paths (a
    /// cylinder's top rim and the cone standing on it differ by 1e-14):
    /// the tessellators' own seams are bit-identical already. A vertex is
    /// only snapped onto a vertex that was not snapped itself, so a chain
    /// of close vertices cannot drift by more than `tol`.
    pub fn snap_close_vertices(&mut self, tol: f64) -> usize {
        if !(tol > 0.0 && tol.is_finite()) {
            return 0;
        }
        let cell = |p: DVec3| (p / tol).floor().as_i64vec3().to_array();
        // Representatives by grid cell of side `tol`: a point within `tol`
        // of one is in the same or a neighbouring cell.
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::with_capacity(self.positions.len());
        let mut moved = 0;
        for i in 0..self.positions.len() {
            let p = self.positions[i];
            let c = cell(p);
            let mut nearest: Option<(f64, u32)> = None;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(reps) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                            continue;
                        };
                        for &r in reps {
                            let d = self.positions[r as usize].distance(p);
                            if d <= tol && nearest.map_or(true, |(best, _)| d < best) {
                                nearest = Some((d, r));
                            }
                        }
                    }
                }
            }
            match nearest {
                Some((_, r)) => {
                    let q = self.positions[r as usize];
                    if q != p {
                        self.positions[i] = q;
                        moved += 1;
                    }
                }
                None => grid.entry(c).or_default().push(i as u32),
            }
        }
        moved
    }

    /// Removes the triangles with two corners at the same position (what
    /// snapping can leave of a sliver); returns how many.
    pub fn drop_degenerate_triangles(&mut self) -> usize {
        let weld = self.weld();
        let before = self.triangles.len();
        let (triangles, tri_source) = self
            .triangles
            .iter()
            .zip(&self.tri_source)
            .filter(|(t, _)| {
                let w = t.map(|i| weld[i as usize]);
                w[0] != w[1] && w[1] != w[2] && w[0] != w[2]
            })
            .map(|(t, s)| (*t, *s))
            .unzip();
        self.triangles = triangles;
        self.tri_source = tri_source;
        before - self.triangles.len()
    }

    /// The edge structure of the welded mesh.
    pub fn edge_report(&self) -> EdgeReport {
        let weld = self.weld();
        let mut directed: HashMap<(u32, u32), u32> =
            HashMap::with_capacity(self.triangles.len() * 3);
        let mut used = vec![false; self.positions.len()];
        let mut degenerate = 0;
        for t in &self.triangles {
            let w = t.map(|i| weld[i as usize]);
            if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
                degenerate += 1;
                continue;
            }
            for k in 0..3 {
                used[w[k] as usize] = true;
                *directed.entry((w[k], w[(k + 1) % 3])).or_default() += 1;
            }
        }
        let mut report = EdgeReport {
            vertices: used.iter().filter(|u| **u).count(),
            degenerate,
            ..EdgeReport::default()
        };
        for (&(a, b), &n) in &directed {
            let back = directed.get(&(b, a)).copied().unwrap_or(0);
            // Count each undirected edge once, from its smaller end (or from
            // the only direction present).
            if back > 0 && a > b {
                continue;
            }
            report.edges += 1;
            let total = n + back;
            if total == 1 {
                report.boundary += 1;
            } else if total > 2 {
                report.non_manifold += 1;
            } else if n == 2 || back == 2 {
                report.misoriented += 1;
            }
        }
        report
    }

    /// V − E + F of the welded mesh (2 − 2·genus for one closed shell).
    pub fn euler_characteristic(&self) -> i64 {
        let r = self.edge_report();
        r.vertices as i64 - r.edges as i64 + (self.triangles.len() - r.degenerate) as i64
    }

    /// The enclosed volume, positive when the triangles face outward.
    pub fn signed_volume(&self) -> f64 {
        // Relative to a point near the mesh, for precision far from the origin.
        let o = self.positions.first().copied().unwrap_or(DVec3::ZERO);
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize] - o);
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// The total area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize]);
                (b - a).cross(c - a).length() * 0.5
            })
            .sum()
    }

    /// Splits the triangles into connected pieces (through welded vertices);
    /// returns for each triangle its shell number, and the shell count.
    pub fn shells(&self) -> (Vec<u32>, usize) {
        let weld = self.weld();
        let mut parent: Vec<u32> = (0..self.positions.len() as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let p = parent[parent[x as usize] as usize];
                parent[x as usize] = p;
                x = p;
            }
            x
        }
        for t in &self.triangles {
            let w = t.map(|i| weld[i as usize]);
            let r0 = find(&mut parent, w[0]);
            for &v in &w[1..] {
                let r = find(&mut parent, v);
                if r != r0 {
                    parent[r as usize] = r0;
                }
            }
        }
        let mut ids: HashMap<u32, u32> = HashMap::new();
        let mut out = Vec::with_capacity(self.triangles.len());
        for t in &self.triangles {
            let r = find(&mut parent, weld[t[0] as usize]);
            let next = ids.len() as u32;
            out.push(*ids.entry(r).or_insert(next));
        }
        let n = ids.len();
        (out, n)
    }

    /// The sub-mesh of the triangles for which `keep` is true (vertices
    /// compacted).
    pub fn filter_triangles(&self, mut keep: impl FnMut(usize) -> bool) -> Mesh {
        let mut out = Mesh {
            sources: self.sources.clone(),
            ..Mesh::default()
        };
        let mut map = vec![u32::MAX; self.positions.len()];
        for (ti, t) in self.triangles.iter().enumerate() {
            if !keep(ti) {
                continue;
            }
            let mut nt = [0u32; 3];
            for k in 0..3 {
                let v = t[k] as usize;
                if map[v] == u32::MAX {
                    map[v] = out.vertex(self.positions[v], self.normals[v], self.uvs[v]);
                }
                nt[k] = map[v];
            }
            out.triangles.push(nt);
            out.tri_source.push(self.tri_source[ti]);
        }
        out
    }

    /// Checks the invariants (lengths, indices in range, finite values).
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if self.normals.len() != n || self.uvs.len() != n {
            return Err("attribute lengths differ".into());
        }
        if self.tri_source.len() != self.triangles.len() {
            return Err("one source per triangle".into());
        }
        for t in &self.triangles {
            if t.iter().any(|&i| i as usize >= n) {
                return Err("triangle index out of range".into());
            }
        }
        if self
            .tri_source
            .iter()
            .any(|&s| s as usize >= self.sources.len())
        {
            return Err("source index out of range".into());
        }
        if self.positions.iter().any(|p| !p.is_finite()) {
            return Err("non-finite position".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> Mesh {
        let mut m = Mesh::with_source(Provenance {
            node: NodeId(0),
            material: 0,
        });
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        for q in p {
            m.vertex(q, DVec3::Z, DVec2::ZERO);
        }
        m.tri(0, 2, 1);
        m.tri(0, 1, 3);
        m.tri(0, 3, 2);
        m.tri(1, 2, 3);
        m
    }

    #[test]
    fn tetrahedron_topology() {
        let m = tetra();
        assert!(m.edge_report().is_watertight());
        assert_eq!(m.euler_characteristic(), 2);
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(m.shells().1, 1);
    }

    #[test]
    fn reports_holes_and_misorientation() {
        let mut m = tetra();
        m.triangles.pop();
        m.tri_source.pop();
        assert_eq!(m.edge_report().boundary, 3);
        let mut m = tetra();
        m.triangles[3].swap(1, 2);
        assert_eq!(m.edge_report().misoriented, 3);
        let mut m = tetra();
        m.flip();
        assert!(m.signed_volume() < 0.0);
    }
}
