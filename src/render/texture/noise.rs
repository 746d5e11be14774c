//! The reference's noise (EXACT.md §6.1–§6.4): a permutation shuffled with
//! the first 4095 draws of the stream, a CRC-16 value table, Noise3,
//! DNoise3 and the aggregated functions.

use glam::DVec3;

use crate::render::math::EPS;
use crate::render::rng::Drand48;

/// A corner's term with the value table `rt` at `m + 4k`: `k = 0` for
/// Noise3, the component for DNoise3.
#[inline(always)]
fn term(rt: &[f64; 267], (m, w, [ox, oy, oz]): (usize, f64, [f64; 3]), k: usize) -> f64 {
    let q = m + 4 * k;
    w * (rt[q] * 0.5 + rt[q + 1] * ox + rt[q + 2] * oy + rt[q + 3] * oz)
}

/// The noise tables.
#[derive(Clone)]
pub struct Noise {
    hash: Box<[u16; 4096]>,
    rt: Box<[f64; 267]>,
}

fn crc_table() -> [u16; 256] {
    let mut t = [0u16; 256];
    for (b, slot) in t.iter_mut().enumerate() {
        let mut c = b as u16;
        for _ in 0..8 {
            c = if c & 1 == 1 {
                (c >> 1) ^ 0xA001
            } else {
                c >> 1
            };
        }
        *slot = c;
    }
    t
}

/// The lattice cell around a point, as Noise3 and DNoise3 both set it up
/// (EXACT.md §6.2). Per axis, index 0 is the corner `i` and 1 the corner
/// `j = i + 1`: their lattice coordinates, their smoothed weights (`t =
/// 1 − s` for `i`, `s` for `j`) and the point's offsets from them.
struct Cell {
    lattice: [[i32; 3]; 2],
    weight: [[f64; 3]; 2],
    offset: [[f64; 3]; 2],
}

impl Cell {
    #[inline(always)]
    fn at(p: DVec3) -> Cell {
        let shifted = [p.x, p.y, p.z].map(|c| c - (-1000000.0));
        let i = shifted.map(|c| c as i32);
        let j = i.map(|c| c + 1);
        let oi: [f64; 3] = std::array::from_fn(|k| shifted[k] - i[k] as f64);
        let oj: [f64; 3] = std::array::from_fn(|k| shifted[k] - j[k] as f64);
        let s = oi.map(|f| f * f * (3.0 - 2.0 * f));
        Cell {
            lattice: [i, j],
            weight: [s.map(|c| 1.0 - c), s],
            offset: [oi, oj],
        }
    }

    /// One corner of the cell, `c[axis]` being 0 for `i` and 1 for `j`:
    /// its hash, its weight (the product x · y · z) and the point's
    /// offsets from it.
    #[inline(always)]
    fn corner(&self, noise: &Noise, c: [usize; 3]) -> (usize, f64, [f64; 3]) {
        let (l, w, o) = (&self.lattice, &self.weight, &self.offset);
        (
            noise.h(l[c[0]][0], l[c[1]][1], l[c[2]][2]),
            w[c[0]][0] * w[c[1]][1] * w[c[2]][2],
            [o[c[0]][0], o[c[1]][1], o[c[2]][2]],
        )
    }
}

impl Noise {
    /// Builds the tables, making the 4095 start-up draws from `rng`.
    pub fn new(rng: &mut Drand48) -> Noise {
        let mut hash = Box::new([0u16; 4096]);
        for (i, h) in hash.iter_mut().enumerate() {
            *h = i as u16;
        }
        for i in (1..4096).rev() {
            let j = (rng.next() * 4096.0) as usize;
            hash.swap(i, j);
        }
        let crc = crc_table();
        let mut rt = Box::new([0.0; 267]);
        for (i, slot) in rt.iter_mut().enumerate() {
            let w = i as f64 * 0.12345;
            let bytes = w.to_le_bytes();
            let mut c: u16 = 0;
            for _ in 0..3 {
                for &y in &bytes {
                    c = (c >> 8) ^ crc[((c ^ y as u16) & 0xFF) as usize];
                }
            }
            *slot = c as f64 * (2.0 / 65536.0) - 1.0;
        }
        Noise { hash, rt }
    }

    #[inline]
    fn h(&self, a: i32, b: i32, c: i32) -> usize {
        let h = &self.hash;
        let i0 = h[(a & 4095) as usize] as i32 ^ (b & 4095);
        let i1 = h[i0 as usize] as i32 ^ (c & 4095);
        (h[i1 as usize] & 255) as usize
    }

    /// Noise3 (EXACT.md §6.2).
    pub fn noise3(&self, p: DVec3) -> f64 {
        let cell = Cell::at(p);
        let rt = &*self.rt;
        let term = |c: [usize; 3]| term(rt, cell.corner(self, c), 0);
        let mut s = term([0, 0, 0]);
        s += term([1, 0, 0]);
        s += term([0, 1, 0]);
        s += term([1, 1, 0]);
        s += term([0, 0, 1]);
        s += term([1, 0, 1]);
        s += term([0, 1, 1]);
        s += term([1, 1, 1]);
        s
    }

    /// DNoise3 (EXACT.md §6.3), with its own corner order.
    pub fn dnoise3(&self, p: DVec3) -> DVec3 {
        let cell = Cell::at(p);
        let rt = &*self.rt;
        let mut out = [0.0f64; 3];
        // `corner!(= c)` sets the sums to corner c's terms, `corner!(+= c)`
        // adds them. A macro rather than a closure: each corner's code stays
        // in line (a closure called eight times was not, and took twice as
        // long).
        macro_rules! corner {
            ($op:tt $c:expr) => {
                let corner = cell.corner(self, $c);
                for (k, o) in out.iter_mut().enumerate() {
                    *o $op term(rt, corner, k);
                }
            };
        }
        corner!(= [0, 0, 0]);
        corner!(+= [1, 0, 0]);
        corner!(+= [1, 1, 0]);
        corner!(+= [0, 1, 0]);
        corner!(+= [0, 1, 1]);
        corner!(+= [1, 1, 1]);
        corner!(+= [1, 0, 1]);
        corner!(+= [0, 0, 1]);
        DVec3::from_array(out)
    }

    /// `Chaos(p, k)`.
    pub fn chaos(&self, p: DVec3, k: i32) -> f64 {
        let (mut s, mut t) = (1.0, 0.0);
        let mut q = p;
        for _ in 0..k {
            t += self.noise3(q) * s;
            s *= 0.5;
            q = DVec3::new(q.x * 2.0, q.y * 2.0, q.z * 2.0);
        }
        t
    }

    /// `PAChaos(p, k)` (fogdeck).
    pub fn pachaos(&self, p: DVec3, k: i32) -> f64 {
        let (mut s, mut t) = (1.0, 0.0);
        let mut q = p;
        for _ in 0..k {
            t += (self.noise3(q) * s).abs();
            s *= 0.5;
            q = DVec3::new(q.x * 2.0, q.y * 2.0, q.z * 2.0);
        }
        t
    }

    /// `fBm(p, ω, λ, k)`.
    pub fn fbm(&self, p: DVec3, omega: f64, lambda: f64, k: i32) -> f64 {
        let (mut a, mut o) = (0.0, 1.0);
        let mut q = p;
        for _ in 0..k {
            a += o * self.noise3(q);
            q = DVec3::new(q.x * lambda, q.y * lambda, q.z * lambda);
            o *= omega;
        }
        a
    }

    /// `VfBm(p, ω, λ, k)`.
    pub fn vfbm(&self, p: DVec3, omega: f64, lambda: f64, k: i32) -> DVec3 {
        let mut acc = DVec3::ZERO;
        let mut o = 1.0;
        let mut q = p;
        for _ in 0..k {
            let n = self.dnoise3(q);
            acc = DVec3::new(acc.x + o * n.x, acc.y + o * n.y, acc.z + o * n.z);
            o *= omega;
            if o < EPS {
                break;
            }
            q = DVec3::new(q.x * lambda, q.y * lambda, q.z * lambda);
        }
        acc
    }

    /// `Marble(p)`.
    pub fn marble(&self, p: DVec3) -> f64 {
        let i = (8.0 * self.chaos(p, 6) + 7.0 * p.z).sin() + 1.0;
        (0.5 * i).powf(0.77)
    }

    #[cfg(test)]
    pub(crate) fn hash_entry(&self, i: usize) -> u16 {
        self.hash[i]
    }

    #[cfg(test)]
    pub(crate) fn rt_entry(&self, i: usize) -> f64 {
        self.rt[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tables() -> Noise {
        let mut r = Drand48::new(1);
        let n = Noise::new(&mut r);
        assert_eq!(r.count, 4095);
        n
    }

    #[test]
    fn table_check_values() {
        let n = tables();
        let head: Vec<u16> = (0..8).map(|i| n.hash_entry(i)).collect();
        assert_eq!(head, [2682, 395, 1334, 1921, 537, 217, 1855, 1283]);
        let tail: Vec<u16> = (4088..4096).map(|i| n.hash_entry(i)).collect();
        assert_eq!(tail, [1580, 45, 7, 3848, 1376, 3980, 1861, 170]);
        assert_eq!(n.rt_entry(0), -1.0);
        assert_eq!(n.rt_entry(1), -0.20843505859375);
        assert_eq!(n.rt_entry(2), -0.332550048828125);
        assert_eq!(n.rt_entry(3), 0.859344482421875);
        assert_eq!(n.rt_entry(4), 0.542205810546875);
        assert_eq!(n.rt_entry(5), 0.153839111328125);
        assert_eq!(n.rt_entry(266), -0.757080078125);
    }

    #[test]
    fn noise_check_values() {
        let n = tables();
        assert_eq!(n.noise3(DVec3::ZERO), -0.0339202880859375);
        assert_eq!(
            n.dnoise3(DVec3::ZERO),
            DVec3::new(-0.0339202880859375, -0.0859375, 0.423065185546875)
        );
        let p = DVec3::new(0.5, 0.25, 0.125);
        assert_eq!(n.noise3(p), 0.050910239107906818);
        assert_eq!(
            n.dnoise3(p),
            DVec3::new(0.05091023910790682, -0.2687104744836688, 0.5803290591575205)
        );
        let q = DVec3::new(-3.3, 4.4, -5.5);
        assert_eq!(n.noise3(q), 0.004251498426945222);
        assert_eq!(n.dnoise3(q).x, 0.004251498426945226);
        assert_eq!(n.noise3(DVec3::new(10.1, 20.2, 30.3)), 0.25994570428839514);
        assert_eq!(n.chaos(p, 6), 0.24445099104195833);
        assert_eq!(n.marble(p), 0.7202482236568151);
    }
}
