//! Height field (EXACT.md §7.12): a grid of f32 heights over the unit
//! square, traversed level by level with the reference's f32/f64 mix.

use glam::DVec3;

use super::{Geometry, Uv};
use crate::proc::heightfield::HeightField;
use crate::render::math::*;

const BLOCK: i32 = 16;

#[derive(Clone, Debug)]
pub struct Heightfield {
    n: usize,
    data: Vec<f32>,
    minz: f64,
    maxz: f64,
    levels: usize,
    spacing: Vec<f32>,
    lsize: Vec<i32>,
    /// Per level, `lsize × lsize` cell bounds, row major (`[y][x]`).
    cmax: Vec<Vec<f32>>,
    cmin: Vec<Vec<f32>>,
    ib: f32,
}

struct State {
    step_x: i32,
    step_y: i32,
    out_x: i32,
    out_y: i32,
    tdx: f64,
    tdy: f64,
    pdx: DVec3,
    pdy: DVec3,
    cp: DVec3,
    zmin: f64,
    zmax: f64,
}

impl Heightfield {
    /// The traversal structure of a field read by
    /// [`crate::proc::heightfield`]. Missing samples (≤ −1000) become
    /// exactly −1000, as the reference stores them.
    pub fn new(field: &HeightField) -> Heightfield {
        let (minz, maxz) = crate::proc::bounds::z_range(field);
        let data = field
            .data
            .iter()
            .map(|&v| if HeightField::missing(v) { -1000.0 } else { v })
            .collect();
        Heightfield::build(field.n, data, minz, maxz)
    }

    fn build(n: usize, data: Vec<f32>, minz: f64, maxz: f64) -> Heightfield {
        let ib = (1.0f64 / BLOCK as f64) as f32;
        let mut levels = 1;
        let mut i = n as i32;
        while i > BLOCK {
            i /= BLOCK;
            levels += 1;
        }
        let mut spacing = vec![(n - 1) as f32];
        let mut lsize = vec![(n - 1) as i32];
        for l in 1..levels {
            let s = spacing[l - 1] * ib;
            spacing.push(s);
            let mut ls = s as i32;
            if ls as f32 != s {
                ls += 1;
            }
            lsize.push(ls);
        }
        let at = |y: usize, x: usize| data[y * n + x];
        let m = n - 1;
        let mut cmax0 = vec![0f32; m * m];
        let mut cmin0 = vec![0f32; m * m];
        for y in 0..m {
            for x in 0..m {
                let c = [at(y, x), at(y + 1, x), at(y, x + 1), at(y + 1, x + 1)];
                let mut mx = c[0];
                let mut mn = c[0];
                for &v in &c[1..] {
                    if v > mx {
                        mx = v;
                    }
                    if v < mn {
                        mn = v;
                    }
                }
                cmax0[y * m + x] = (mx as f64 + EPS) as f32;
                cmin0[y * m + x] = (mn as f64 - EPS) as f32;
            }
        }
        let mut cmax = vec![cmax0];
        let mut cmin = vec![cmin0];
        for l in 1..levels {
            let ls = lsize[l] as usize;
            let prev = lsize[l - 1] as usize;
            let mut nmax = vec![0f32; ls * ls];
            let mut nmin = vec![0f32; ls * ls];
            for y in 0..ls {
                for x in 0..ls {
                    let (mut mx, mut mn) = (-1000f32, 1000f32);
                    for yy in (16 * y)..=(16 * y + 16) {
                        if yy >= prev {
                            break;
                        }
                        for xx in (16 * x)..=(16 * x + 16) {
                            if xx >= prev {
                                break;
                            }
                            let a = cmax[l - 1][yy * prev + xx];
                            let b = cmin[l - 1][yy * prev + xx];
                            if a > mx {
                                mx = a;
                            }
                            if b < mn {
                                mn = b;
                            }
                        }
                    }
                    nmax[y * ls + x] = (mx as f64 + EPS) as f32;
                    nmin[y * ls + x] = (mn as f64 - EPS) as f32;
                }
            }
            cmax.push(nmax);
            cmin.push(nmin);
        }
        Heightfield {
            n,
            data,
            minz,
            maxz,
            levels,
            spacing,
            lsize,
            cmax,
            cmin,
            ib,
        }
    }

    pub fn bounds(&self) -> Bounds {
        Bounds {
            lo: DVec3::new(0.0, 0.0, self.minz),
            hi: DVec3::new(1.0, 1.0, self.maxz),
        }
    }

    /// Returns the distance and the hit triangle's normal. `tmin` is
    /// ignored (`t > ε`); acceptance `t ≤ tmax`.
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64) -> Option<(f64, [f64; 3])> {
        let (o, d) = (ray.o, ray.d);
        let bx = self.bounds();
        let mut h = at(o, tmin, d);
        if !bx.contains_strict(h) {
            let dist = slab_test(&bx, ray, tmin, tmax)?;
            h = DVec3::new(o.x + d.x * dist, o.y + d.y * dist, o.z + d.z * dist);
        } else {
            h = o;
        }
        if equal(h.x, 1.0) {
            h.x -= EPS;
        }
        if equal(h.y, 1.0) {
            h.y -= EPS;
        }
        let l = self.levels - 1;
        let sp = self.spacing[l] as f64;
        let (step_x, out_x, tdx) = if d.x < 0.0 {
            (-1, -1, -1.0 / (d.x * sp))
        } else if d.x > 0.0 {
            (1, self.lsize[l], 1.0 / (d.x * sp))
        } else {
            (0, -1, FAR)
        };
        let (step_y, out_y, tdy) = if d.y < 0.0 {
            (-1, -1, -1.0 / (d.y * sp))
        } else if d.y > 0.0 {
            (1, self.lsize[l], 1.0 / (d.y * sp))
        } else {
            (0, -1, FAR)
        };
        let mut st = State {
            step_x,
            step_y,
            out_x,
            out_y,
            tdx,
            tdy,
            pdx: DVec3::new(d.x * tdx, d.y * tdx, d.z * tdx),
            pdy: DVec3::new(d.x * tdy, d.y * tdy, d.z * tdy),
            cp: h,
            zmin: self.minz,
            zmax: self.maxz,
        };
        let mut tmax = tmax;
        let mut nrm = [0.0; 3];
        if self.traverse(l, &mut st, ray, &mut tmax, &mut nrm) {
            Some((tmax, nrm))
        } else {
            None
        }
    }

    fn traverse(
        &self,
        l: usize,
        st: &mut State,
        ray: &Ray,
        tmax: &mut f64,
        nrm: &mut [f64; 3],
    ) -> bool {
        let d = ray.d;
        let sp = self.spacing[l];
        let spd = sp as f64;
        let ls = self.lsize[l];
        let mut x = (st.cp.x * spd) as i32;
        if x == ls {
            x -= 1;
        }
        let mut y = (st.cp.y * spd) as i32;
        if y == ls {
            y -= 1;
        }
        st.out_x = st.out_x.clamp(-1, ls);
        st.out_y = st.out_y.clamp(-1, ls);
        let up = d.z > 0.0;
        let mut tx = if d.x < 0.0 {
            (((x as f32) / sp) as f64 - st.cp.x) / d.x
        } else if d.x > 0.0 {
            ((((x + 1) as f32) / sp) as f64 - st.cp.x) / d.x
        } else {
            FAR
        };
        let mut ty = if d.y < 0.0 {
            (((y as f32) / sp) as f64 - st.cp.y) / d.y
        } else if d.y > 0.0 {
            ((((y + 1) as f32) / sp) as f64 - st.cp.y) / d.y
        } else {
            FAR
        };
        let mut nx = at(st.cp, tx, d);
        let mut ny = at(st.cp, ty, d);
        loop {
            let xstep = tx < ty;
            let exit = if xstep { nx } else { ny };
            if x >= 0 && y >= 0 && x < ls && y < ls {
                let idx = y as usize * ls as usize + x as usize;
                let (cmx, cmn) = (self.cmax[l][idx] as f64, self.cmin[l][idx] as f64);
                let cand = (up && st.cp.z <= cmx && exit.z >= cmn)
                    || (!up && st.cp.z >= cmn && exit.z <= cmx);
                if cand {
                    if l > 0 {
                        let ib = self.ib as f64;
                        let mut sub = State {
                            step_x: st.step_x,
                            step_y: st.step_y,
                            out_x: if d.x < 0.0 { 16 * x - 1 } else { 16 * (x + 1) },
                            out_y: if d.y < 0.0 { 16 * y - 1 } else { 16 * (y + 1) },
                            tdx: st.tdx * ib,
                            tdy: st.tdy * ib,
                            pdx: DVec3::new(st.pdx.x * ib, st.pdx.y * ib, st.pdx.z * ib),
                            pdy: DVec3::new(st.pdy.x * ib, st.pdy.y * ib, st.pdy.z * ib),
                            cp: st.cp,
                            zmin: cmn,
                            zmax: cmx,
                        };
                        if self.traverse(l - 1, &mut sub, ray, tmax, nrm) {
                            return true;
                        }
                    } else if self.cell(x as usize, y as usize, ray, tmax, nrm) {
                        return true;
                    }
                }
            }
            if xstep {
                x += st.step_x;
                if *tmax < tx || x == st.out_x {
                    return false;
                }
                tx += st.tdx;
                st.cp = nx;
                nx += st.pdx;
            } else {
                y += st.step_y;
                if *tmax < ty || y == st.out_y {
                    return false;
                }
                ty += st.tdy;
                st.cp = ny;
                ny += st.pdy;
            }
            let cont = st.cp.x <= 1.0
                && st.cp.y <= 1.0
                && if up {
                    st.cp.z <= st.zmax
                } else {
                    st.cp.z >= st.zmin
                };
            if !cont {
                return false;
            }
        }
    }

    fn vertex(&self, i: usize, j: usize) -> Option<DVec3> {
        let v = self.data[j * self.n + i];
        if v <= -1000.0 {
            return None;
        }
        let m = (self.n - 1) as f64;
        Some(DVec3::new(i as f64 / m, j as f64 / m, v as f64))
    }

    fn tri(ray: &Ray, v1: DVec3, v2: DVec3, v3: DVec3, a: bool) -> (f64, DVec3) {
        let nrm = normcross(v2 - v1, v3 - v1);
        let dd = -dot(v1, nrm);
        let u = dot(nrm, ray.o) + dd;
        let v = dot(nrm, ray.d);
        if (u <= 0.0 || v > -EPS) && (u >= 0.0 && v < EPS) {
            return (FAR, nrm);
        }
        let t = -u / v;
        if t < EPS {
            return (FAR, nrm);
        }
        let x = ray.o.x + t * ray.d.x;
        let y = ray.o.y + t * ray.d.y;
        let inside = if a {
            x >= v1.x && y >= v1.y && x + y <= v2.x + v2.y
        } else {
            x <= v2.x && y <= v2.y && x + y >= v1.x + v1.y
        };
        (if inside { t } else { FAR }, nrm)
    }

    fn cell(&self, x: usize, y: usize, ray: &Ray, tmax: &mut f64, nrm: &mut [f64; 3]) -> bool {
        let (p00, p10, p01, p11) = (
            self.vertex(x, y),
            self.vertex(x + 1, y),
            self.vertex(x, y + 1),
            self.vertex(x + 1, y + 1),
        );
        let (ta, na) = match (p00, p10, p01) {
            (Some(a), Some(b), Some(c)) => Self::tri(ray, a, b, c, true),
            _ => (FAR, DVec3::ZERO),
        };
        let (tb, nb) = match (p10, p11, p01) {
            (Some(a), Some(b), Some(c)) => Self::tri(ray, a, b, c, false),
            _ => (FAR, DVec3::ZERO),
        };
        if ta == FAR && tb == FAR {
            return false;
        }
        let (t, n) = if ta < tb { (ta, na) } else { (tb, nb) };
        if t <= *tmax {
            *tmax = t;
            *nrm = n.to_array();
            true
        } else {
            false
        }
    }

    pub fn normal(state: &[f64; 3]) -> Geometry {
        Geometry::flat(DVec3::from_array(*state))
    }

    pub fn uv(&self, p: DVec3) -> Uv {
        Uv::flat(p.x, p.y)
    }
}
