//! Blobs: the iso-surface Σ dᵢ = threshold of the metaball field
//! (LANGUAGE.md §12.2) by marching tetrahedra on a regular grid.
//!
//! Each grid cube is split into the six tetrahedra around its main diagonal
//! (the Freudenthal split, the same in every cube, so neighbours agree on
//! every shared face). Tetrahedra have no ambiguous cases, so the surface is
//! watertight and 2-manifold by construction; vertices on a grid edge are
//! shared through a map keyed by the edge.

use glam::{DVec2, DVec3};
use rustc_hash::{FxHashMap, FxHashSet};

use super::{check_cap, local_chord, Context, TessError, Tolerance};
use crate::limits::{BLOB_GRID_POINTS_PER_TRIANGLE, MAX_BLOB_GRID_POINTS};
use crate::proc::mesh::Mesh;
use crate::scene::geometry::Blob;

/// The field Σ sᵢ·(1 − R²/ρᵢ²)² at a point, and its gradient.
pub fn blob_field(b: &Blob, p: DVec3) -> (f64, DVec3) {
    let mut f = 0.0;
    let mut g = DVec3::ZERO;
    for ball in &b.balls {
        let d = p - ball.center;
        let rs = ball.radius * ball.radius;
        let r2 = d.length_squared();
        if r2 < rs {
            let k = 1.0 - r2 / rs;
            f += ball.strength * k * k;
            g += d * (-4.0 * ball.strength * k / rs);
        }
    }
    (f, g)
}

/// The six tetrahedra of a cube (corner bit 1 = +x, 2 = +y, 4 = +z).
const TETS: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

/// For each vertex k, an even permutation of (0, 1, 2, 3) starting with k.
const EVEN_FIRST: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]];

/// For each pair of vertices, an even permutation starting with the pair.
const EVEN_PAIR: [[usize; 4]; 6] = [
    [0, 1, 2, 3],
    [0, 2, 3, 1],
    [0, 3, 1, 2],
    [1, 2, 0, 3],
    [1, 3, 2, 0],
    [2, 3, 0, 1],
];

fn pair_index(a: usize, b: usize) -> usize {
    match (a.min(b), a.max(b)) {
        (0, 1) => 0,
        (0, 2) => 1,
        (0, 3) => 2,
        (1, 2) => 3,
        (1, 3) => 4,
        _ => 5,
    }
}

/// Whether a tetrahedron of cube corners is positively oriented (exact:
/// corners are integer offsets).
fn tet_orientation(tet: [usize; 4]) -> bool {
    let c = |k: usize| [(k & 1) as i32, ((k >> 1) & 1) as i32, ((k >> 2) & 1) as i32];
    let [a, b, cc, d] = tet.map(c);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]];
    let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    let det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0]);
    det > 0
}

/// The field's values on the grid's points, by point id.
enum Field {
    Dense(Vec<f64>),
    /// Only the points of the balls' boxes (zero elsewhere).
    Sparse(FxHashMap<u64, f64>),
}

impl Field {
    fn add(&mut self, id: u64, v: f64) {
        match self {
            Field::Dense(f) => f[id as usize] += v,
            Field::Sparse(f) => *f.entry(id).or_insert(0.0) += v,
        }
    }

    fn get(&self, id: u64) -> f64 {
        match self {
            Field::Dense(f) => f[id as usize],
            Field::Sparse(f) => f.get(&id).copied().unwrap_or(0.0),
        }
    }
}

pub(super) fn blob(b: &Blob, tol: &Tolerance, ctx: &Context) -> Result<Mesh, TessError> {
    let mut mesh = Mesh::with_source(ctx.source);
    march_blob(b, tol, ctx, Some(&mut mesh))?;
    Ok(mesh)
}

/// The triangles of [`blob`]'s mesh: the same march over the same field,
/// counting the triangles each tetrahedron gives instead of making them.
pub(super) fn blob_count(b: &Blob, tol: &Tolerance, ctx: &Context) -> Result<u64, TessError> {
    march_blob(b, tol, ctx, None)
}

/// The grid a blob is marched on: points `lo + (x, y, z)·h` for `x < nx`,
/// `y < ny`, `z < nz`.
struct Grid {
    lo: DVec3,
    h: f64,
    nx: usize,
    ny: usize,
    nz: usize,
    /// The triangles the surface is expected to need.
    estimate: u64,
}

impl Grid {
    /// A grid fine enough for the tolerance around the balls (with one
    /// cell of margin), or an error when the blob has no surface or needs
    /// more triangles than the cap.
    fn for_blob(b: &Blob, tol: &Tolerance, ctx: &Context) -> Result<Grid, TessError> {
        let t = b.threshold;
        if t.is_nan() || t <= 0.0 || b.balls.is_empty() {
            return Err(TessError::Empty(format!(
                "blob threshold {t} gives no surface"
            )));
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut r_feature = f64::INFINITY;
        let mut area = 0.0;
        for ball in &b.balls {
            lo = lo.min(ball.center - DVec3::splat(ball.radius));
            hi = hi.max(ball.center + DVec3::splat(ball.radius));
            // The radius at which this ball alone reaches the threshold.
            let q = (t / ball.strength).min(1.0);
            let r_eff = ball.radius * (1.0 - q.sqrt()).max(0.0).sqrt();
            let r = if r_eff > 0.0 {
                r_eff
            } else {
                ball.radius * 0.5
            };
            r_feature = r_feature.min(r);
            area += 4.0 * std::f64::consts::PI * r * r;
        }
        let size = (hi - lo).max_element();
        let e = local_chord(tol, ctx, size);
        // Linear interpolation across a cell of size h misses a sphere of
        // radius R by about h²/(8R).
        let r_c = r_feature.max(size * 1e-3);
        let h = (8.0 * e * r_c)
            .sqrt()
            .min(r_c * tol.angle_degrees.to_radians())
            .min(size / 8.0)
            .max(size * 1e-5);
        // About five triangles per h² of surface with tetrahedra.
        let estimate = (5.0 * area / (h * h)).ceil() as u64;
        check_cap(estimate, tol)?;
        let lo = lo - DVec3::splat(h);
        let hi = hi + DVec3::splat(h);
        let dims = ((hi - lo) / h).ceil().as_uvec3() + glam::UVec3::ONE;
        Ok(Grid {
            lo,
            h,
            nx: dims.x as usize,
            ny: dims.y as usize,
            nz: dims.z as usize,
            estimate,
        })
    }

    fn id(&self, x: usize, y: usize, z: usize) -> u64 {
        ((z * self.ny + y) * self.nx + x) as u64
    }

    fn position(&self, x: usize, y: usize, z: usize) -> DVec3 {
        self.lo + DVec3::new(x as f64, y as f64, z as f64) * self.h
    }

    /// The grid points of each ball's box, as inclusive index ranges. The
    /// field is zero outside them, so only the cells that touch a box can
    /// hold surface: a blob of small balls far apart (or one
    /// huge-strength ball among tiny ones) costs its boxes, not the box
    /// around them all.
    fn ball_boxes(&self, b: &Blob) -> Vec<[[usize; 3]; 2]> {
        let (lo, h) = (self.lo, self.h);
        b.balls
            .iter()
            .map(|ball| {
                let a = ((ball.center - DVec3::splat(ball.radius) - lo) / h)
                    .floor()
                    .max(DVec3::ZERO);
                let c = ((ball.center + DVec3::splat(ball.radius) - lo) / h).ceil();
                [
                    [a.x as usize, a.y as usize, a.z as usize],
                    [
                        (c.x as usize).min(self.nx - 1),
                        (c.y as usize).min(self.ny - 1),
                        (c.z as usize).min(self.nz - 1),
                    ],
                ]
            })
            .collect()
    }

    /// The field on the grid, ball by ball over each ball's own box: a
    /// dense array of `points` when `dense`, else only the points of the
    /// boxes.
    fn sample(&self, b: &Blob, boxes: &[[[usize; 3]; 2]], points: u64, dense: bool) -> Field {
        let mut field = if dense {
            Field::Dense(vec![0.0f64; points as usize])
        } else {
            Field::Sparse(FxHashMap::default())
        };
        for (ball, [a, c]) in b.balls.iter().zip(boxes) {
            let rs = ball.radius * ball.radius;
            for z in a[2]..=c[2] {
                for y in a[1]..=c[1] {
                    for x in a[0]..=c[0] {
                        let r2 = (self.position(x, y, z) - ball.center).length_squared();
                        if r2 < rs {
                            let k = 1.0 - r2 / rs;
                            field.add(self.id(x, y, z), ball.strength * k * k);
                        }
                    }
                }
            }
        }
        field
    }
}

/// Marches the blob's field into `mesh` (or only counts, with `None`);
/// returns the number of triangles.
fn march_blob(
    b: &Blob,
    tol: &Tolerance,
    ctx: &Context,
    mesh: Option<&mut Mesh>,
) -> Result<u64, TessError> {
    let grid = Grid::for_blob(b, tol, ctx)?;
    let (nx, ny, nz) = (grid.nx, grid.ny, grid.nz);
    let too_many = |points: u64| TessError::TooManyTriangles {
        needed: grid.estimate.max(points / 4),
        cap: tol.max_triangles,
    };
    // The points of the balls' boxes are bounded by the triangle cap.
    let boxes = grid.ball_boxes(b);
    let box_points = boxes.iter().fold(0u64, |sum, [a, c]| {
        let side = |k: usize| (c[k] + 1).saturating_sub(a[k]) as u64;
        sum.saturating_add(side(0).saturating_mul(side(1)).saturating_mul(side(2)))
    });
    let max_points = (tol.max_triangles as u64)
        .saturating_mul(BLOB_GRID_POINTS_PER_TRIANGLE)
        .min(MAX_BLOB_GRID_POINTS);
    if box_points > max_points {
        return Err(too_many(box_points));
    }
    // Point ids must fit a u64 (and the grid's size a usize).
    let points = (nx as u128) * (ny as u128) * (nz as u128);
    if points > 1u128 << 62 {
        return Err(too_many(u64::MAX));
    }
    let points = points as u64;
    let dense = points <= max_points;
    let field = grid.sample(b, &boxes, points, dense);
    let mut marcher = Marcher {
        blob: b,
        grid: &grid,
        field: &field,
        orient: TETS.map(tet_orientation),
        edges: FxHashMap::default(),
        mesh,
        triangles: 0,
        cap: tol.max_triangles,
    };
    if dense {
        for z in 0..nz - 1 {
            for y in 0..ny - 1 {
                for x in 0..nx - 1 {
                    marcher.cell(x, y, z)?;
                }
            }
        }
    } else {
        // The cells touching each box, each once.
        let mut done: FxHashSet<u64> = FxHashSet::default();
        for [a, c] in &boxes {
            for z in a[2].saturating_sub(1)..(c[2] + 1).min(nz - 1) {
                for y in a[1].saturating_sub(1)..(c[1] + 1).min(ny - 1) {
                    for x in a[0].saturating_sub(1)..(c[0] + 1).min(nx - 1) {
                        if done.insert(grid.id(x, y, z)) {
                            marcher.cell(x, y, z)?;
                        }
                    }
                }
            }
        }
    }
    if marcher.triangles == 0 {
        return Err(TessError::Empty(
            "the blob never reaches its threshold".into(),
        ));
    }
    Ok(marcher.triangles)
}

/// A grid point: its id, position and field value.
type Point = (u64, DVec3, f64);

/// The march over the cells of a sampled grid.
struct Marcher<'m> {
    blob: &'m Blob,
    grid: &'m Grid,
    field: &'m Field,
    /// Whether each of [`TETS`] is positively oriented.
    orient: [bool; 6],
    /// The vertex made on each grid edge, by the edge's point ids.
    edges: FxHashMap<(u64, u64), u32>,
    /// Where the triangles go; `None` only counts them.
    mesh: Option<&'m mut Mesh>,
    triangles: u64,
    cap: usize,
}

impl Marcher<'_> {
    /// The surface's vertex on the grid edge from `a` to `c`, made once.
    fn vertex_on(&mut self, a: Point, c: Point) -> u32 {
        let key = if a.0 < c.0 { (a.0, c.0) } else { (c.0, a.0) };
        let (t, b) = (self.blob.threshold, self.blob);
        let Some(mesh) = self.mesh.as_deref_mut() else {
            return 0;
        };
        *self.edges.entry(key).or_insert_with(|| {
            // Kept off the grid points so no two edge vertices coincide.
            let s = ((t - a.2) / (c.2 - a.2)).clamp(1e-4, 1.0 - 1e-4);
            let p = a.1 + (c.1 - a.1) * s;
            let n = (-blob_field(b, p).1).normalize_or_zero();
            mesh.vertex(p, n, DVec2::ZERO)
        })
    }

    /// Marches one cell (its corner with the smallest coordinates).
    fn cell(&mut self, x: usize, y: usize, z: usize) -> Result<(), TessError> {
        let t = self.blob.threshold;
        let corner = |k: usize| {
            let (cx, cy, cz) = (x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
            let g = self.grid.id(cx, cy, cz);
            (g, self.grid.position(cx, cy, cz), self.field.get(g))
        };
        let cube: [Point; 8] = std::array::from_fn(corner);
        let inside_count = cube.iter().filter(|c| c.2 > t).count();
        if inside_count == 0 || inside_count == 8 {
            return Ok(());
        }
        let orient = self.orient;
        for (tet, positive) in TETS.iter().zip(orient) {
            let v = tet.map(|k| cube[k]);
            let inside: Vec<usize> = (0..4).filter(|&k| v[k].2 > t).collect();
            if self.mesh.is_none() {
                self.triangles += match inside.len() {
                    1 | 3 => 1,
                    2 => 2,
                    _ => 0,
                };
                continue;
            }
            for tri in self.tet_triangles(&v, &inside) {
                self.triangles += 1;
                let Some(mesh) = self.mesh.as_deref_mut() else {
                    continue;
                };
                if positive {
                    mesh.tri(tri[0], tri[1], tri[2]);
                } else {
                    mesh.tri(tri[0], tri[2], tri[1]);
                }
            }
        }
        if self.triangles > self.cap as u64 {
            return Err(TessError::TooManyTriangles {
                needed: self.triangles,
                cap: self.cap,
            });
        }
        Ok(())
    }

    /// The surface's triangles in the tetrahedron `v` whose vertices
    /// `inside` are inside, in the orientation of an even permutation.
    fn tet_triangles(&mut self, v: &[Point; 4], inside: &[usize]) -> Vec<[u32; 3]> {
        let mut out: Vec<[u32; 3]> = Vec::with_capacity(2);
        match inside.len() {
            1 | 3 => {
                // The lone vertex (inside or outside), first in an even
                // permutation of the tetrahedron.
                let lone = if inside.len() == 1 {
                    inside[0]
                } else {
                    (0..4).find(|k| !inside.contains(k)).unwrap_or(0)
                };
                let p = EVEN_FIRST[lone];
                let tri = [
                    self.vertex_on(v[p[0]], v[p[1]]),
                    self.vertex_on(v[p[0]], v[p[2]]),
                    self.vertex_on(v[p[0]], v[p[3]]),
                ];
                // Faces away from an inside lone vertex.
                out.push(if inside.len() == 1 {
                    tri
                } else {
                    [tri[0], tri[2], tri[1]]
                });
            }
            2 => {
                let p = EVEN_PAIR[pair_index(inside[0], inside[1])];
                let e02 = self.vertex_on(v[p[0]], v[p[2]]);
                let e03 = self.vertex_on(v[p[0]], v[p[3]]);
                let e13 = self.vertex_on(v[p[1]], v[p[3]]);
                let e12 = self.vertex_on(v[p[1]], v[p[2]]);
                out.push([e02, e03, e13]);
                out.push([e02, e13, e12]);
            }
            _ => {}
        }
        out
    }
}
