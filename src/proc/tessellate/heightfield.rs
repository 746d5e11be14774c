//! Height fields (LANGUAGE.md §12.3, EXACT.md §7.12): the unit square
//! displaced in z, two flat triangles per cell, cells with a missing
//! sample (≤ −1000) left out.

use std::path::Path;

use glam::{DVec2, DVec3};

use super::{check_cap, Context, TessError, TessNote, Tolerance};
use crate::proc::mesh::Mesh;

/// The samples of a height field file.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    /// Samples per side (≥ 2).
    pub n: usize,
    /// Row by row: `data[y * n + x]`.
    pub data: Vec<f32>,
}

impl HeightField {
    pub fn missing(h: f32) -> bool {
        h <= -1000.0
    }

    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.n + x]
    }
}

/// Reads the binary file: one 32-bit integer N, then N·N 32-bit floats.
/// The byte order is the one whose N matches the file size.
pub fn read_heightfield(path: &Path) -> Result<HeightField, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_heightfield(&bytes)
}

/// [`read_heightfield`] on bytes in memory.
pub fn parse_heightfield(bytes: &[u8]) -> Result<HeightField, String> {
    if bytes.len() < 4 {
        return Err("the file is shorter than its size field".into());
    }
    let head = [bytes[0], bytes[1], bytes[2], bytes[3]];
    let fits = |n: i64| n >= 2 && 4 + 4 * (n as u128) * (n as u128) == bytes.len() as u128;
    let le = i32::from_le_bytes(head) as i64;
    let be = i32::from_be_bytes(head) as i64;
    let (n, little) = if fits(le) {
        (le as usize, true)
    } else if fits(be) {
        (be as usize, false)
    } else {
        return Err(format!(
            "{} bytes do not hold N×N samples for N = {le} (little-endian) or {be} (big-endian)",
            bytes.len()
        ));
    };
    let data = bytes[4..]
        .chunks_exact(4)
        .map(|c| {
            let a = [c[0], c[1], c[2], c[3]];
            if little {
                f32::from_le_bytes(a)
            } else {
                f32::from_be_bytes(a)
            }
        })
        .collect();
    Ok(HeightField { n, data })
}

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

#[cfg(test)]
mod tests {
    use super::*;

    fn file(n: i32, data: &[f32], little: bool) -> Vec<u8> {
        let mut b = if little {
            n.to_le_bytes()
        } else {
            n.to_be_bytes()
        }
        .to_vec();
        for d in data {
            b.extend(if little {
                d.to_le_bytes()
            } else {
                d.to_be_bytes()
            });
        }
        b
    }

    #[test]
    fn reads_both_byte_orders() {
        let d = [0.0, 1.0, 2.0, 3.0];
        for little in [true, false] {
            let h = parse_heightfield(&file(2, &d, little)).unwrap();
            assert_eq!(h.n, 2);
            assert_eq!(h.at(1, 1), 3.0);
        }
        assert!(parse_heightfield(&file(3, &d, true)).is_err());
    }
}
