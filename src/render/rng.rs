//! The reference's random stream: POSIX `drand48` seeded once with
//! `srand48(1)` (EXACT.md §1), plus an O(log n) jump-ahead so that rows can
//! start at their exact stream position on other threads.

const A: u64 = 0x5_DEEC_E66D;
const C: u64 = 0xB;
const MASK: u64 = (1 << 48) - 1;

/// A drand48 generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Drand48 {
    x: u64,
    /// Number of draws made since seeding (for statistics and checks).
    pub count: u64,
}

impl Drand48 {
    /// `srand48(seed)`.
    pub fn new(seed: u32) -> Drand48 {
        Drand48 {
            x: ((seed as u64) << 16) | 0x330E,
            count: 0,
        }
    }

    /// The next value, `X / 2⁴⁸` exactly (the name of the C function).
    #[inline]
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        self.x = (A.wrapping_mul(self.x).wrapping_add(C)) & MASK;
        self.count += 1;
        self.x as f64 / (1u64 << 48) as f64
    }

    /// The raw 48-bit state.
    pub fn state(&self) -> u64 {
        self.x
    }

    /// Advances by `n` draws in O(log n) (composition of the affine map
    /// `x ↦ a·x + c` by repeated squaring).
    pub fn skip(&mut self, mut n: u64) {
        self.count += n;
        // (mul, add) of the map applied 2^k times.
        let (mut m, mut a) = (A, C);
        let (mut acc_m, mut acc_a) = (1u64, 0u64);
        while n > 0 {
            if n & 1 == 1 {
                acc_m = acc_m.wrapping_mul(m) & MASK;
                acc_a = (acc_a.wrapping_mul(m).wrapping_add(a)) & MASK;
            }
            a = (a.wrapping_mul(m).wrapping_add(a)) & MASK;
            m = m.wrapping_mul(m) & MASK;
            n >>= 1;
        }
        self.x = (acc_m.wrapping_mul(self.x).wrapping_add(acc_a)) & MASK;
    }

    /// A copy advanced by `n` draws.
    pub fn skipped(&self, n: u64) -> Drand48 {
        let mut r = *self;
        r.skip(n);
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_values_of_exact_md() {
        let mut r = Drand48::new(1);
        assert_eq!(r.state(), 0x1330E);
        let v1 = r.next();
        assert_eq!(r.state(), 0x0AA8_4949_5101);
        assert_eq!(v1, 0.041630344771878214);
        assert_eq!(r.next(), 0.45449244472862915);
        assert_eq!(r.next(), 0.8348172181669149);
        assert_eq!(r.next(), 0.33598603014520023);
        assert_eq!(r.next(), 0.5654894035661364);
        for _ in 6..=4096 {
            r.next();
        }
        assert_eq!(r.state(), 0x3D47_667C_430E);
        let expect = [
            0.23937073262919029,
            0.78692984933241306,
            0.33608180376492669,
            0.18467533878914466,
            0.40770574273751237,
            0.53549487548032815,
            0.28235346113795856,
            0.22601860386779649,
        ];
        // draw 4096 was the last one above; redo it from a fresh stream.
        let mut s = Drand48::new(1);
        s.skip(4095);
        for e in expect {
            assert_eq!(s.next(), e);
        }
    }

    #[test]
    fn skip_matches_stepping() {
        let mut a = Drand48::new(1);
        let mut b = a;
        for n in [0u64, 1, 2, 3, 17, 1000, 123_457] {
            for _ in 0..n {
                a.next();
            }
            b.skip(n);
            assert_eq!(a.state(), b.state(), "n = {n}");
            assert_eq!(a.count, b.count);
        }
    }
}
