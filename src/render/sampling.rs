//! Sample-number tables and pixel filters (EXACT.md §2.1–§2.3).

use crate::scene::options::FilterKind;

/// The sample-number tables T₁…T₈, row by row. T₆…T₈ hold 1…N instead of
/// 0…N−1 — a reference bug that must be kept (EXACT.md §2.2).
pub fn sample_table(n: usize) -> &'static [u32] {
    const T1: [u32; 1] = [0];
    const T2: [u32; 4] = [0, 2, 3, 1];
    const T3: [u32; 9] = [0, 2, 7, 6, 5, 1, 3, 8, 4];
    const T4: [u32; 16] = [0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5];
    const T5: [u32; 25] = [
        0, 8, 23, 17, 2, 19, 12, 4, 20, 15, 3, 21, 16, 9, 6, 14, 10, 24, 1, 13, 22, 7, 18, 11, 5,
    ];
    const T6: [u32; 36] = [
        6, 32, 3, 34, 35, 1, 7, 11, 27, 28, 8, 30, 24, 14, 16, 15, 23, 19, 13, 20, 22, 21, 17, 18,
        25, 29, 10, 9, 26, 12, 36, 5, 33, 4, 2, 31,
    ];
    const T7: [u32; 49] = [
        22, 47, 16, 41, 10, 35, 4, 5, 23, 48, 17, 42, 11, 29, 30, 6, 24, 49, 18, 36, 12, 13, 31, 7,
        25, 43, 19, 37, 38, 14, 32, 1, 26, 44, 20, 21, 39, 8, 33, 2, 27, 45, 46, 15, 40, 9, 34, 3,
        28,
    ];
    const T8: [u32; 64] = [
        8, 58, 59, 5, 4, 62, 63, 1, 49, 15, 14, 52, 53, 11, 10, 56, 41, 23, 22, 44, 45, 19, 18, 48,
        32, 34, 35, 29, 28, 38, 39, 25, 40, 26, 27, 37, 36, 30, 31, 33, 17, 47, 46, 20, 21, 43, 42,
        24, 9, 55, 54, 12, 13, 51, 50, 16, 64, 2, 3, 61, 60, 6, 7, 57,
    ];
    match n {
        1 => &T1,
        2 => &T2,
        3 => &T3,
        4 => &T4,
        5 => &T5,
        6 => &T6,
        7 => &T7,
        _ => &T8,
    }
}

/// Everything the driver and the sample-number users need about sampling.
#[derive(Clone, Debug)]
pub struct Sampling {
    /// Samples per side, 1…8.
    pub n: usize,
    /// `1.0/n`.
    pub spacing: f64,
    /// `1.0/N`.
    pub weight: f64,
    /// Filter width.
    pub fw: f64,
    /// `fw·spacing`.
    pub delta: f64,
    pub jitter: bool,
    /// `filter[i][j]`, i = column, j = row of the cell.
    pub filter: Vec<Vec<f64>>,
    pub table: &'static [u32],
}

impl Sampling {
    pub fn new(n: usize, jitter: bool, kind: FilterKind, fw: f64) -> Sampling {
        let nn = (n * n) as f64;
        let spacing = 1.0 / n as f64;
        let weight = 1.0 / nn;
        let mut filter = vec![vec![0.0; n]; n];
        match kind {
            FilterKind::Box => {
                for row in filter.iter_mut() {
                    for f in row.iter_mut() {
                        *f = 1.0 / nn;
                    }
                }
            }
            FilterKind::Gauss => {
                let mut sum = 0.0;
                let mut u = -0.5 * fw + 0.5 * fw * spacing;
                for col in filter.iter_mut() {
                    let mut v = -0.5 * fw + 0.5 * fw * spacing;
                    for f in col.iter_mut() {
                        *f = (-0.5 * (u * u + v * v)).exp();
                        sum += *f;
                        v += spacing * fw;
                    }
                    u += spacing * fw;
                }
                for col in filter.iter_mut() {
                    for f in col.iter_mut() {
                        *f /= sum;
                    }
                }
            }
        }
        Sampling {
            n,
            spacing,
            weight,
            fw,
            delta: fw * spacing,
            jitter,
            filter,
            table: sample_table(n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_are_permutations_or_shifted() {
        for n in 1..=8 {
            let t = sample_table(n);
            assert_eq!(t.len(), n * n);
            let mut s: Vec<u32> = t.to_vec();
            s.sort();
            let first = if n >= 6 { 1 } else { 0 };
            for (i, v) in s.iter().enumerate() {
                assert_eq!(*v, i as u32 + first, "n = {n}");
            }
        }
    }

    #[test]
    fn gaussian_weights_of_exact_md() {
        let s = Sampling::new(3, true, FilterKind::Gauss, 1.8);
        let f = &s.filter;
        assert_eq!(f[0][0], 0.09782631046472923);
        assert_eq!(f[0][1], 0.11711935745851866);
        assert_eq!(f[1][1], 0.14021732830700842);
        assert_eq!(f[1][2], 0.11711935745851869);
        assert_eq!(f[2][2], 0.09782631046472924);
    }
}
