//! Height fields (LANGUAGE.md §12.3, EXACT.md §7.12): the unit square
//! displaced in z, two flat triangles per cell, cells with a missing
//! sample (≤ −1000) left out.

use glam::{DVec2, DVec3};

use super::{check_cap, Context, TessError, TessNote, Tolerance};
use crate::proc::heightfield::HeightField;
use crate::proc::mesh::Mesh;

pub(super) fn mesh(
    f: &HeightField,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<(Mesh, Option<TessNote>), TessError> {
    let n = f.n;
    let cells = (n - 1) as u64 * (n - 1) as u64;
    check_cap(2 * cells, tol)?;
    let scale = 1.0 / (n - 1) as f64;
    let vertex =
        |x: usize, y: usize| DVec3::new(x as f64 * scale, y as f64 * scale, f.at(x, y) as f64);
    let mut mesh = Mesh::with_source(ctx.source);
    let mut skipped = 0usize;
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let tris = [
                [(x, y), (x + 1, y), (x, y + 1)],
                [(x + 1, y), (x + 1, y + 1), (x, y + 1)],
            ];
            let mut any_skipped = false;
            for t in tris {
                if t.iter().any(|&(i, j)| HeightField::missing(f.at(i, j))) {
                    any_skipped = true;
                    continue;
                }
                let p = t.map(|(i, j)| vertex(i, j));
                let nrm = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                let idx = p.map(|q| mesh.vertex(q, nrm, DVec2::new(q.x, q.y)));
                mesh.tri(idx[0], idx[1], idx[2]);
            }
            if any_skipped {
                skipped += 1;
            }
        }
    }
    let missing = f.data.iter().filter(|h| HeightField::missing(**h)).count();
    let note = (missing > 0).then_some(TessNote::MissingSamples {
        samples: missing,
        cells: skipped,
    });
    Ok((mesh, note))
}

/// The triangles of [`mesh`] for this field, without making it: two per
/// cell, less those with a missing corner.
pub(super) fn count(f: &HeightField, tol: &Tolerance) -> Result<u64, TessError> {
    let n = f.n;
    let cells = (n - 1) as u64 * (n - 1) as u64;
    check_cap(2 * cells, tol)?;
    let missing = |x: usize, y: usize| HeightField::missing(f.at(x, y));
    let mut triangles = 0u64;
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let shared = missing(x + 1, y) || missing(x, y + 1);
            triangles += u64::from(!(shared || missing(x, y)));
            triangles += u64::from(!(shared || missing(x + 1, y + 1)));
        }
    }
    Ok(triangles)
}
