//! The reference's noise (EXACT.md §6.1–§6.4): a permutation shuffled with
//! the first 4095 draws of the stream, a CRC-16 value table, Noise3,
//! DNoise3 and the aggregated functions.

use glam::DVec3;

use crate::render::math::EPS;
use crate::render::rng::Drand48;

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
/// (EXACT.md §6.2): the corners `i` and `j = i + 1`, the smoothed weights
/// `s` and `t = 1 − s`, and the point's offsets from both corners.
struct Cell {
    i: [i32; 3],
    j: [i32; 3],
    s: [f64; 3],
    t: [f64; 3],
    oi: [f64; 3],
    oj: [f64; 3],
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
            i,
            j,
            s,
            t: s.map(|c| 1.0 - c),
            oi,
            oj,
        }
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
        let Cell {
            i: [ix, iy, iz],
            j: [jx, jy, jz],
            s: [sx, sy, sz],
            t: [tx, ty, tz],
            oi: [xi, yi, zi],
            oj: [xj, yj, zj],
        } = Cell::at(p);
        let rt = &self.rt;
        let term = |m: usize, w: f64, ox: f64, oy: f64, oz: f64| {
            w * (rt[m] * 0.5 + rt[m + 1] * ox + rt[m + 2] * oy + rt[m + 3] * oz)
        };
        let mut s = term(self.h(ix, iy, iz), tx * ty * tz, xi, yi, zi);
        s += term(self.h(jx, iy, iz), sx * ty * tz, xj, yi, zi);
        s += term(self.h(ix, jy, iz), tx * sy * tz, xi, yj, zi);
        s += term(self.h(jx, jy, iz), sx * sy * tz, xj, yj, zi);
        s += term(self.h(ix, iy, jz), tx * ty * sz, xi, yi, zj);
        s += term(self.h(jx, iy, jz), sx * ty * sz, xj, yi, zj);
        s += term(self.h(ix, jy, jz), tx * sy * sz, xi, yj, zj);
        s += term(self.h(jx, jy, jz), sx * sy * sz, xj, yj, zj);
        s
    }

    /// DNoise3 (EXACT.md §6.3), with its own corner order.
    pub fn dnoise3(&self, p: DVec3) -> DVec3 {
        let Cell {
            i: [ix, iy, iz],
            j: [jx, jy, jz],
            s: [sx, sy, sz],
            t: [tx, ty, tz],
            oi: [xi, yi, zi],
            oj: [xj, yj, zj],
        } = Cell::at(p);
        let rt = &self.rt;
        let mut out = [0.0f64; 3];
        let mut first = true;
        let mut corner = |m: usize, w: f64, ox: f64, oy: f64, oz: f64| {
            for (k, o) in out.iter_mut().enumerate() {
                let q = m + 4 * k;
                let v = w * (rt[q] * 0.5 + rt[q + 1] * ox + rt[q + 2] * oy + rt[q + 3] * oz);
                if first {
                    *o = v;
                } else {
                    *o += v;
                }
            }
            first = false;
        };
        corner(self.h(ix, iy, iz), tx * ty * tz, xi, yi, zi);
        corner(self.h(jx, iy, iz), sx * ty * tz, xj, yi, zi);
        corner(self.h(jx, jy, iz), sx * sy * tz, xj, yj, zi);
        corner(self.h(ix, jy, iz), tx * sy * tz, xi, yj, zi);
        corner(self.h(ix, jy, jz), tx * sy * sz, xi, yj, zj);
        corner(self.h(jx, jy, jz), sx * sy * sz, xj, yj, zj);
        corner(self.h(jx, iy, jz), sx * ty * sz, xj, yi, zj);
        corner(self.h(ix, iy, jz), tx * ty * sz, xi, yi, zj);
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
