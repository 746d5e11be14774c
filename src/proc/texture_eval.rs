//! A small interface for evaluating solid textures, and a simple
//! evaluation of the common ones for baking (`rayshade convert
//! --bake-textures N`).
//!
//! [`SimpleTextures`] follows the formulas of LANGUAGE.md §15.2 (checker
//! exactly; marble, wood, fbm and blotch with a gradient noise of the same
//! structure and range as the reference's, not its exact tables: the
//! renderer's exact noise can replace it through [`TextureEval`]).

use glam::DVec3;

use crate::scene::texture::TextureKind;
use crate::scene::{Color, Scene, Surface};

/// Evaluates textures at texture-space points.
pub trait TextureEval {
    /// Whether this evaluator handles a texture kind (with its options).
    fn supports(&self, kind: &TextureKind) -> bool;
    /// Applies a texture at texture-space point `p` to a copy of the
    /// surface (colours and numbers; normal perturbations are not baked).
    fn apply(&self, scene: &Scene, kind: &TextureKind, p: DVec3, surface: &mut Surface);
}

/// The simple evaluation (see the module documentation).
pub struct SimpleTextures {
    perm: [u8; 512],
}

impl Default for SimpleTextures {
    fn default() -> Self {
        // A fixed shuffle (xorshift), so bakes are reproducible.
        let mut p: Vec<u8> = (0..=255).collect();
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        for i in (1..256).rev() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            p.swap(i, (s % (i as u64 + 1)) as usize);
        }
        let mut perm = [0u8; 512];
        for i in 0..512 {
            perm[i] = p[i & 255];
        }
        SimpleTextures { perm }
    }
}

fn fade(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

fn grad(h: u8, x: f64, y: f64, z: f64) -> f64 {
    match h & 15 {
        0 => x + y,
        1 => -x + y,
        2 => x - y,
        3 => -x - y,
        4 => x + z,
        5 => -x + z,
        6 => x - z,
        7 => -x - z,
        8 => y + z,
        9 => -y + z,
        10 => y - z,
        11 => -y - z,
        12 => x + y,
        13 => -x + y,
        14 => -y + z,
        _ => -y - z,
    }
}

impl SimpleTextures {
    /// Gradient noise, roughly in [−1, 1].
    pub fn noise(&self, p: DVec3) -> f64 {
        let q = p + DVec3::splat(1_000_000.0);
        let (ix, iy, iz) = (q.x.floor(), q.y.floor(), q.z.floor());
        let (fx, fy, fz) = (q.x - ix, q.y - iy, q.z - iz);
        let (x, y, z) = (
            (ix as i64 & 255) as usize,
            (iy as i64 & 255) as usize,
            (iz as i64 & 255) as usize,
        );
        let pm = &self.perm;
        let h = |a: usize, b: usize, c: usize| pm[pm[pm[a] as usize + b] as usize + c];
        let (u, v, w) = (fade(fx), fade(fy), fade(fz));
        let lerp = |t: f64, a: f64, b: f64| a + t * (b - a);
        let c000 = grad(h(x, y, z), fx, fy, fz);
        let c100 = grad(h(x + 1, y, z), fx - 1.0, fy, fz);
        let c010 = grad(h(x, y + 1, z), fx, fy - 1.0, fz);
        let c110 = grad(h(x + 1, y + 1, z), fx - 1.0, fy - 1.0, fz);
        let c001 = grad(h(x, y, z + 1), fx, fy, fz - 1.0);
        let c101 = grad(h(x + 1, y, z + 1), fx - 1.0, fy, fz - 1.0);
        let c011 = grad(h(x, y + 1, z + 1), fx, fy - 1.0, fz - 1.0);
        let c111 = grad(h(x + 1, y + 1, z + 1), fx - 1.0, fy - 1.0, fz - 1.0);
        lerp(
            w,
            lerp(v, lerp(u, c000, c100), lerp(u, c010, c110)),
            lerp(v, lerp(u, c001, c101), lerp(u, c011, c111)),
        )
    }

    /// Σ_{i<k} Noise(2ⁱp)/2ⁱ.
    pub fn chaos(&self, p: DVec3, k: i32) -> f64 {
        let (mut s, mut t, mut q) = (1.0, 0.0, p);
        for _ in 0..k.max(0) {
            t += self.noise(q) * s;
            s *= 0.5;
            q *= 2.0;
        }
        t
    }
}

fn scale_ad(s: &mut Surface, c: Color) {
    s.ambient = Color::new(s.ambient.r * c.r, s.ambient.g * c.g, s.ambient.b * c.b);
    s.diffuse = Color::new(s.diffuse.r * c.r, s.diffuse.g * c.g, s.diffuse.b * c.b);
}

/// §15.3: a·A + b·B for every colour and number.
fn blend(a: &mut Surface, wa: f64, b: &Surface, wb: f64) {
    if wb < 1e-5 {
        return;
    }
    let mix = |x: Color, y: Color| {
        Color::new(
            x.r * wa + y.r * wb,
            x.g * wa + y.g * wb,
            x.b * wa + y.b * wb,
        )
    };
    a.ambient = mix(a.ambient, b.ambient);
    a.diffuse = mix(a.diffuse, b.diffuse);
    a.specular = mix(a.specular, b.specular);
    a.body = mix(a.body, b.body);
    a.translu_color = mix(a.translu_color, b.translu_color);
    a.specpow = a.specpow * wa + b.specpow * wb;
    a.reflect = a.reflect * wa + b.reflect * wb;
    a.transp = a.transp * wa + b.transp * wb;
    a.index = a.index * wa + b.index * wb;
    a.extinct = a.extinct * wa + b.extinct * wb;
    a.translucency = a.translucency * wa + b.translucency * wb;
}

impl TextureEval for SimpleTextures {
    fn supports(&self, kind: &TextureKind) -> bool {
        matches!(
            kind,
            TextureKind::Checker { .. }
                | TextureKind::Blotch { .. }
                | TextureKind::Marble { colormap: None }
                | TextureKind::Fbm { colormap: None, .. }
                | TextureKind::Wood
                // Normal perturbations change no colour: nothing to bake,
                // nothing lost beyond the bumps.
                | TextureKind::Bump { .. }
                | TextureKind::Fbmbump { .. }
                | TextureKind::Gloss { .. }
        )
    }

    fn apply(&self, scene: &Scene, kind: &TextureKind, p: DVec3, s: &mut Surface) {
        match kind {
            TextureKind::Checker { surface } => {
                let cell = |x: f64| if x > 0.0 { x as i64 } else { (1.0 - x) as i64 };
                if (cell(p.x) + cell(p.y) + cell(p.z)).rem_euclid(2) == 1 {
                    let name = s.name.clone();
                    *s = scene.surface(*surface).clone();
                    s.name = name;
                }
            }
            TextureKind::Blotch { mix, surface } => {
                let n = self.noise(p);
                if n > *mix {
                    let w = (n - mix) / (1.0 - mix);
                    blend(s, 1.0 - w, scene.surface(*surface), w);
                }
            }
            TextureKind::Marble { .. } => {
                let i = (8.0 * self.chaos(p, 6) + 7.0 * p.z).sin() + 1.0;
                let m = (0.5 * i).powf(0.77);
                scale_ad(s, Color::gray(m));
            }
            TextureKind::Fbm {
                offset,
                scale,
                h,
                lambda,
                octaves,
                threshold,
                ..
            } => {
                let omega = lambda.powf(-0.5 * (1.0 + 2.0 * h));
                let (mut a, mut o, mut q) = (0.0, 1.0, p);
                for _ in 0..(*octaves).max(0) {
                    a += o * self.noise(q);
                    q *= *lambda;
                    o *= omega;
                }
                let v = if a < *threshold {
                    *offset
                } else {
                    offset + scale * (a - threshold)
                };
                scale_ad(s, Color::gray(v));
            }
            TextureKind::Wood => {
                let c = self.chaos(p, 7);
                let t = (8.0 * c + 7.0 * p.x + 3.0 * p.y).sin().sin().abs();
                let q = (40.0 * c + 50.0 * p.z).sin().abs();
                let g = 0.5 * t.powf(0.3);
                let b = (0.5 * (t + 1.0)).powf(0.6) * (0.6 * q + 0.3);
                let gg = (0.5 * (t + 1.0)).powf(0.6) * (0.2 * q + 0.8);
                let red = (0.5 * b + 0.35 * gg) * 2.0 * g;
                let blue = (0.25 * b + 0.35 * gg) * 2.0 * g;
                let green = g * b.max(gg) * (0.15 * q + 0.85);
                scale_ad(s, Color::new(red, green, blue));
            }
            _ => {}
        }
    }
}
