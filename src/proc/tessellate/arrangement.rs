//! The triangulation of polygons that are not simple (edges that cross or
//! touch, repeated vertices): the loop's edges cut where they cross (their
//! arrangement), the pieces made the constraints of spade's constrained
//! Delaunay triangulation, and the triangles kept by the non-zero winding
//! rule, as rayshade fills such polygons.
//!
//! spade's own splitting insertion (`add_constraint_and_split`) is not
//! used: on nearly collinear or overlapping edges it looped forever, or
//! left the triangulation inconsistent and panicked later ("Failed to
//! locate position", `is_ordered_ccw`, `!previous_region.is_empty()`;
//! issue 14). Here spade only inserts points and adds constraints with
//! `try_add_constraint`, which refuses a crossing instead of splitting, on
//! coordinates normalised to [-1, 1] and snapped to a grid of
//! 2^-[`GRID_BITS`]: no coordinate is huge or tiny, near-duplicates are
//! duplicates, and crossings computed from different pairs of edges meet
//! at one point. What the snapped arrangement still cannot take (a piece
//! that crosses another after rounding), and polygons past the limits of
//! [`crate::limits`], are refused ([`Refusal`]); the caller then clips
//! ears and says the result is approximate.
//!
//! The cost is linear in the loop plus the pairs of edges whose x ranges
//! overlap (bounded by [`crate::limits::MAX_POLYGON_EDGE_PAIRS`]) and the
//! crossings (bounded by [`crate::limits::MAX_POLYGON_CROSSINGS`]): the
//! winding numbers are propagated across the triangulation, not computed
//! for each triangle against the whole loop.

use glam::DVec2;
use spade::handles::{FixedDirectedEdgeHandle, FixedVertexHandle};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::limits::{MAX_POLYGON_CROSSINGS, MAX_POLYGON_EDGE_PAIRS};

/// Normalised coordinates are snapped to multiples of 2^-GRID_BITS: about
/// 1e-12 of the polygon's size, far below any tolerance of the export, and
/// coarse enough that the crossings computed in `f64` land on the grid
/// point they belong to.
pub const GRID_BITS: i32 = 40;

/// Why a loop was not triangulated by its arrangement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// A coordinate is not finite, or the loop has no extent.
    Degenerate,
    /// More crossings than [`MAX_POLYGON_CROSSINGS`].
    TooManyCrossings,
    /// More pairs of edges to compare than [`MAX_POLYGON_EDGE_PAIRS`].
    TooManyEdgePairs,
    /// A piece of an edge still crosses another after the crossings were
    /// snapped to the grid (edges meeting almost at one point).
    Unresolved,
}

/// A triangulated arrangement.
#[derive(Debug)]
pub struct Arrangement {
    /// The points of the triangulation, in the loop's coordinates: each is
    /// a loop vertex (`Some(i)`, its first index) or a crossing (`None`).
    pub points: Vec<(DVec2, Option<usize>)>,
    /// Counter-clockwise, indexing `points`.
    pub triangles: Vec<[u32; 3]>,
    /// How many pairs of edges cross.
    pub crossings: usize,
}

/// The loop's coordinates mapped into [-1, 1] by a power of two (exact)
/// and snapped.
struct Frame {
    center: DVec2,
    scale: f64,
}

impl Frame {
    fn of(p: &[DVec2]) -> Option<Frame> {
        if !p.iter().all(|q| q.is_finite()) {
            return None;
        }
        let lo = p.iter().copied().reduce(DVec2::min)?;
        let hi = p.iter().copied().reduce(DVec2::max)?;
        // Halves first: `hi - lo` may overflow.
        let center = lo * 0.5 + hi * 0.5;
        let half = (hi * 0.5 - lo * 0.5).max_element();
        if !(half > 0.0 && half.is_finite()) {
            return None;
        }
        // 2^-e with half ≤ 2^e; the exponent kept where 2^-e is a normal
        // number (a loop smaller than 2^-1000 snaps to a point: no area).
        let e = (half.log2().ceil() as i32).clamp(-1000, 1000);
        let scale = f64::from_bits(((1023 - e) as u64) << 52);
        Some(Frame { center, scale })
    }

    fn map_in(&self, q: DVec2) -> DVec2 {
        // Subtract first when magnifying (the difference is small and
        // exact enough); scale first when shrinking (no overflow).
        let d = if self.scale >= 1.0 {
            (q - self.center) * self.scale
        } else {
            q * self.scale - self.center * self.scale
        };
        snap(d)
    }

    fn map_out(&self, q: DVec2) -> DVec2 {
        q / self.scale + self.center
    }
}

fn snap(q: DVec2) -> DVec2 {
    let grid = f64::from_bits(((1023 + GRID_BITS) as u64) << 52);
    (q * grid).round() / grid
}

/// Exact orientation: positive when `c` is left of `a → b`.
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let k = |p: DVec2| robust::Coord { x: p.x, y: p.y };
    robust::orient2d(k(a), k(b), k(c))
}

/// The point where segments `a b` and `c d` cross, if their interiors
/// cross at one point (touching, collinear overlaps and shared ends are
/// not crossings: spade's constraints take those as they are), snapped.
fn crossing(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Option<DVec2> {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    if o1 == 0.0 || o2 == 0.0 || (o1 > 0.0) == (o2 > 0.0) {
        return None;
    }
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    if o3 == 0.0 || o4 == 0.0 || (o3 > 0.0) == (o4 > 0.0) {
        return None;
    }
    let t = o3 / (o3 - o4);
    Some(snap(a + (b - a) * t))
}

/// Whether `c`, collinear with `a b`, lies strictly between them.
fn strictly_between(a: DVec2, b: DVec2, c: DVec2) -> bool {
    let d = b - a;
    let t = (c - a).dot(d);
    c != a && c != b && t > 0.0 && t < d.dot(d)
}

/// Each edge of the loop as the chain of points it passes through, first
/// corner to last, cut until no two pieces (straight segments between
/// neighbouring points of a chain) cross, and every point that lies exactly
/// inside a piece is one of its points. Snapping a crossing to the grid
/// bends the pieces through it a little, so a piece may then cross another
/// near it: each round cuts the pieces that cross (a sweep over the pieces
/// sorted by their leftmost x compares only pieces whose x ranges
/// overlap), until none does or [`MAX_ROUNDS`] rounds have passed. Also
/// returns how many proper crossings there were.
fn chains(q: &[DVec2]) -> Result<(Vec<Vec<DVec2>>, usize), Refusal> {
    let n = q.len();
    let mut chains: Vec<Vec<DVec2>> = (0..n)
        .map(|i| vec![q[i], q[if i + 1 == n { 0 } else { i + 1 }]])
        .collect();
    let mut crossings = 0usize;
    let mut pairs = 0usize;
    // No bound in the first round: it cuts the loop's real crossings.
    let mut last_cuts = usize::MAX;
    for _ in 0..MAX_ROUNDS {
        /// A piece: chain, index of its first point, x extent.
        struct Piece {
            left: f64,
            right: f64,
            chain: usize,
            at: usize,
        }
        let mut pieces: Vec<Piece> = Vec::new();
        for (c, points) in chains.iter().enumerate() {
            for (k, w) in points.windows(2).enumerate() {
                if w[0] != w[1] {
                    pieces.push(Piece {
                        left: w[0].x.min(w[1].x),
                        right: w[0].x.max(w[1].x),
                        chain: c,
                        at: k,
                    });
                }
            }
        }
        pieces.sort_unstable_by(|x, y| x.left.total_cmp(&y.left));
        // Points to add inside pieces: (chain, piece, point).
        let mut cuts: Vec<(usize, usize, DVec2)> = Vec::new();
        let mut active: Vec<&Piece> = Vec::new();
        let ends = |p: &Piece| (chains[p.chain][p.at], chains[p.chain][p.at + 1]);
        for e in &pieces {
            active.retain(|f| f.right >= e.left);
            pairs += active.len();
            if pairs > MAX_POLYGON_EDGE_PAIRS {
                return Err(Refusal::TooManyEdgePairs);
            }
            let (a, b) = ends(e);
            for f in &active {
                let (c, d) = ends(f);
                if let Some(x) = crossing(a, b, c, d) {
                    cuts.push((e.chain, e.at, x));
                    cuts.push((f.chain, f.at, x));
                    crossings += 1;
                    if crossings > MAX_POLYGON_CROSSINGS {
                        return Err(Refusal::TooManyCrossings);
                    }
                    continue;
                }
                // An end of one exactly inside the other (touching,
                // collinear overlaps).
                for (piece, (s, t), others) in [(e, (a, b), [c, d]), (*f, (c, d), [a, b])] {
                    for x in others {
                        if orient(s, t, x) == 0.0 && strictly_between(s, t, x) {
                            cuts.push((piece.chain, piece.at, x));
                        }
                    }
                }
            }
            active.push(e);
        }
        if cuts.is_empty() {
            return Ok((chains, crossings));
        }
        // Snapping that makes more cuts than the round before diverges
        // (a loop of nearly collinear edges): give up early.
        if cuts.len() > last_cuts {
            return Err(Refusal::Unresolved);
        }
        last_cuts = cuts.len();
        // Into the chains, each piece's new points in order along it;
        // from the last piece of a chain back, so indices stay valid.
        cuts.sort_unstable_by(|x, y| x.0.cmp(&y.0).then(y.1.cmp(&x.1)));
        for group in cuts.chunk_by_mut(|x, y| (x.0, x.1) == (y.0, y.1)) {
            let (c, k) = (group[0].0, group[0].1);
            let (a, b) = (chains[c][k], chains[c][k + 1]);
            group.sort_unstable_by(|x, y| (x.2 - a).dot(b - a).total_cmp(&(y.2 - a).dot(b - a)));
            let points: Vec<DVec2> = group.iter().map(|g| g.2).collect();
            chains[c].splice(k + 1..k + 1, points);
        }
    }
    Err(Refusal::Unresolved)
}

/// Rounds of cutting before a loop is given up as unresolved: one cuts
/// the edges where they cross; the next ones, pieces bent by snapping
/// (rarely more than one round; none in real polygons).
const MAX_ROUNDS: usize = 8;

/// Triangulates the loop `p` (at least three points) by the non-zero
/// winding rule; see the module documentation.
pub fn triangulate_arrangement(p: &[DVec2]) -> Result<Arrangement, Refusal> {
    let frame = Frame::of(p).ok_or(Refusal::Degenerate)?;
    let q: Vec<DVec2> = p.iter().map(|&x| frame.map_in(x)).collect();
    let (chains, crossings) = chains(&q)?;

    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut insert = |x: DVec2| {
        // In [-1, 1] and finite: spade cannot refuse it.
        cdt.insert(Point2::new(x.x, x.y))
            .map_err(|_| Refusal::Degenerate)
    };
    // The corners first: their handles are the loop's vertices.
    let mut corner_handles = Vec::with_capacity(q.len());
    for &x in &q {
        corner_handles.push(insert(x)?);
    }
    let mut handles: Vec<Vec<FixedVertexHandle>> = Vec::with_capacity(chains.len());
    for points in &chains {
        handles.push(
            points
                .iter()
                .map(|&x| insert(x))
                .collect::<Result<_, _>>()?,
        );
    }
    // The pieces as constraints, and how many run along each directed
    // edge of the triangulation (for the winding numbers).
    let mut along: Vec<i32> = Vec::new();
    for chain in &handles {
        for w in chain.windows(2) {
            if w[0] == w[1] {
                continue;
            }
            let added: Vec<FixedDirectedEdgeHandle> = cdt.try_add_constraint(w[0], w[1]);
            if added.is_empty() {
                return Err(Refusal::Unresolved);
            }
            // The edges spade returns lie on the piece (exactly: it is
            // straight between two vertices), in either direction.
            let [start, end] = [w[0], w[1]].map(|h| {
                let p = cdt.vertex(h).position();
                DVec2::new(p.x, p.y)
            });
            along.resize(cdt.num_directed_edges(), 0);
            for e in added {
                let [from, to] = cdt.directed_edge(e).positions();
                let forward = DVec2::new(to.x - from.x, to.y - from.y).dot(end - start) > 0.0;
                let e = if forward { e } else { e.rev() };
                along[e.index()] += 1;
                along[e.rev().index()] -= 1;
            }
        }
    }
    along.resize(cdt.num_directed_edges(), 0);

    // Winding numbers: 0 outside the hull, and across each edge (crossing
    // a piece from its left to its right lowers the number by one), all
    // exact. (A centroid tested against the loop is not: a sliver's
    // centroid may fall on the wrong side of its edges.)
    let mut wind: Vec<Option<i32>> = vec![None; cdt.num_all_faces()];
    let mut stack = Vec::new();
    let on_hull = cdt.inner_faces().find_map(|f| {
        f.adjacent_edges()
            .into_iter()
            .find(|e| e.rev().face().is_outer())
            .map(|e| (f.fix(), along[e.fix().index()]))
    });
    if let Some((f, w)) = on_hull {
        wind[f.index()] = Some(w);
        stack.push(f);
    }
    while let Some(f) = stack.pop() {
        let w = wind[f.index()].unwrap_or(0);
        for e in cdt.face(f).adjacent_edges() {
            let Some(g) = e.rev().face().as_inner() else {
                continue;
            };
            let slot = &mut wind[g.fix().index()];
            if slot.is_none() {
                *slot = Some(w - along[e.fix().index()]);
                stack.push(g.fix());
            }
        }
    }

    let mut first_corner = vec![None; cdt.num_vertices()];
    for (i, h) in corner_handles.iter().enumerate() {
        first_corner[h.index()].get_or_insert(i);
    }
    let points = cdt
        .vertices()
        .map(|v| {
            let corner = first_corner.get(v.fix().index()).copied().flatten();
            let at = match corner {
                Some(k) => p[k],
                None => frame.map_out(DVec2::new(v.position().x, v.position().y)),
            };
            (at, corner)
        })
        .collect();
    let triangles = cdt
        .inner_faces()
        .filter(|f| wind[f.fix().index()].is_some_and(|w| w != 0))
        .map(|f| f.vertices().map(|v| v.fix().index() as u32))
        .collect();
    Ok(Arrangement {
        points,
        triangles,
        crossings,
    })
}
