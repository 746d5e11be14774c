//! The height-field file (LANGUAGE.md §12.3), read in one place for every
//! command: `check` looks at its header ([`layout`]), `lint`, export and
//! bounds tessellate its samples, and `render` traces them ([`read`]).
//!
//! The format is the reference's raw dump: one 32-bit integer N (N ≥ 2),
//! then N·N 32-bit floats, row by row, in the byte order of the machine
//! that wrote it. The reference reads it in its own machine's order, so a
//! file from a big-endian workstation fails there; we take the byte order
//! whose N matches the file's size (the spec's recommendation), so both
//! orders read the same field everywhere.

use std::fmt;
use std::path::Path;

/// The samples of a height field file.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    /// Samples per side (≥ 2).
    pub n: usize,
    /// Row by row: `data[y * n + x]`, in the file's values.
    pub data: Vec<f32>,
}

impl HeightField {
    /// Values of −1000 and below mark a missing sample: a triangle with a
    /// missing corner is left out.
    pub fn missing(h: f32) -> bool {
        h <= -1000.0
    }

    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.n + x]
    }
}

/// The byte order of a height field file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ByteOrder {
    Little,
    Big,
}

/// What a file's header and size say: the samples per side and the byte
/// order in which N matches the size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub n: usize,
    pub order: ByteOrder,
}

/// Why a file is not a height field.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum HeightFieldError {
    /// Fewer than the 4 bytes of N.
    Short { len: u64 },
    /// N, read either way, is not a size of at least 2 whose samples fill
    /// the file exactly.
    Size { len: u64, little: i32, big: i32 },
    /// The file could not be read.
    Io(String),
}

impl fmt::Display for HeightFieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HeightFieldError::Short { len } => write!(f, "only {len} bytes long"),
            // A plausible little-endian N (what the reference reads) is the
            // likeliest intent: say how big that file should be.
            HeightFieldError::Size { len, little, .. } if (2..1 << 20).contains(little) => {
                let n = *little as u64;
                write!(
                    f,
                    "size {n} needs {} bytes, the file has {len}",
                    4 + 4 * n * n
                )
            }
            HeightFieldError::Size { len, .. } => {
                write!(f, "the size field does not match the file's {len} bytes")
            }
            HeightFieldError::Io(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for HeightFieldError {}

/// Reads the header: `head` holds at least the file's first 4 bytes, and
/// `len` is the whole file's size.
pub fn layout(head: &[u8], len: u64) -> Result<Layout, HeightFieldError> {
    let Some(&[a, b, c, d]) = head.get(0..4) else {
        return Err(HeightFieldError::Short { len });
    };
    let little = i32::from_le_bytes([a, b, c, d]);
    let big = i32::from_be_bytes([a, b, c, d]);
    // In u128, 4 + 4·N² cannot overflow for any i32 N.
    let fits = |n: i32| n >= 2 && 4 + 4 * (n as u128) * (n as u128) == len as u128;
    let (n, order) = if fits(little) {
        (little, ByteOrder::Little)
    } else if fits(big) {
        (big, ByteOrder::Big)
    } else {
        return Err(HeightFieldError::Size { len, little, big });
    };
    Ok(Layout {
        n: n as usize,
        order,
    })
}

/// Reads a whole file's bytes.
pub fn parse(bytes: &[u8]) -> Result<HeightField, HeightFieldError> {
    let Layout { n, order } = layout(bytes, bytes.len() as u64)?;
    let data = bytes[4..]
        .chunks_exact(4)
        .map(|c| {
            let word = [c[0], c[1], c[2], c[3]];
            match order {
                ByteOrder::Little => f32::from_le_bytes(word),
                ByteOrder::Big => f32::from_be_bytes(word),
            }
        })
        .collect();
    Ok(HeightField { n, data })
}

/// Reads the file at `path`.
pub fn read(path: &Path) -> Result<HeightField, HeightFieldError> {
    let bytes = std::fs::read(path).map_err(|e| HeightFieldError::Io(e.to_string()))?;
    parse(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A height field file of `data` (N·N samples) in the given order.
    fn file(n: i32, data: &[f32], order: ByteOrder) -> Vec<u8> {
        let mut bytes = match order {
            ByteOrder::Little => n.to_le_bytes(),
            ByteOrder::Big => n.to_be_bytes(),
        }
        .to_vec();
        for d in data {
            bytes.extend(match order {
                ByteOrder::Little => d.to_le_bytes(),
                ByteOrder::Big => d.to_be_bytes(),
            });
        }
        bytes
    }

    #[test]
    fn both_byte_orders_read_the_same_field() {
        let samples = [0.0, 1.5, -2.25, -1000.0];
        let little = parse(&file(2, &samples, ByteOrder::Little)).unwrap();
        let big = parse(&file(2, &samples, ByteOrder::Big)).unwrap();
        assert_eq!(little, big);
        assert_eq!(little.n, 2);
        assert_eq!(little.data, samples);
        assert!(HeightField::missing(little.at(1, 1)));
        assert_eq!(little.at(1, 0), 1.5);
    }

    #[test]
    fn the_size_must_fill_the_file_exactly() {
        assert_eq!(
            layout(&32i32.to_be_bytes(), 4100),
            Ok(Layout {
                n: 32,
                order: ByteOrder::Big
            })
        );
        let err = layout(&32i32.to_le_bytes(), 4000).unwrap_err();
        assert_eq!(
            err.to_string(),
            "size 32 needs 4100 bytes, the file has 4000"
        );
        // Trailing bytes are not ignored: the size would be ambiguous.
        assert!(parse(&[file(2, &[0.0; 4], ByteOrder::Little), vec![0]].concat()).is_err());
        // N = 1 is no grid; a huge N claims more than any file holds.
        assert!(layout(&1i32.to_le_bytes(), 8).is_err());
        assert!(layout(&i32::MAX.to_le_bytes(), 4100).is_err());
        let short = layout(&[1, 2], 2).unwrap_err();
        assert_eq!(short.to_string(), "only 2 bytes long");
        assert_eq!(
            layout(&[0xff; 4], 4100).unwrap_err().to_string(),
            "the size field does not match the file's 4100 bytes"
        );
    }
}
