//! Textures (EXACT.md §6.5–§6.10), compiled from the scene model.

pub mod bake;
pub mod image;
pub mod noise;

use std::sync::Arc;

use glam::DVec3;

use super::material::Surf;
use super::math::*;
use super::rng::Drand48;
use super::shapes::{Prim, PrimState, Uv};
use crate::scene::texture::{ImageComponent, MapKind};
use crate::scene::{ExprArena, Transform};
use image::Image;
use noise::Noise;

/// A texture's transform: none, one static (merged) map, or an animated
/// list of elements re-evaluated at every application.
#[derive(Clone, Debug)]
pub enum TexXform {
    None,
    Static(Xform),
    /// Elements in written order; static runs merged.
    Animated(Vec<Elem>),
}

/// One element of a transform list.
#[derive(Clone, Debug)]
pub enum Elem {
    Static(Xform),
    Anim(Transform),
}

impl Elem {
    pub fn resolve(&self, exprs: &ExprArena, time: f64, frame: f64) -> Xform {
        match self {
            Elem::Static(x) => *x,
            Elem::Anim(t) => Xform::from_op(&t.op, exprs, time, frame).unwrap_or(Xform::IDENTITY),
        }
    }
}

/// Splits a written transform list into the reference's elements:
/// consecutive static steps merged (`list ← list ∘ new`), every animated
/// step its own element (EXACT.md §0.5).
pub fn elements(steps: &[Transform], exprs: &ExprArena) -> Vec<Elem> {
    let mut out: Vec<Elem> = Vec::new();
    for s in steps {
        if s.is_animated() {
            out.push(Elem::Anim(s.clone()));
            continue;
        }
        let x = Xform::from_op(&s.op, exprs, 0.0, 0.0).unwrap_or(Xform::IDENTITY);
        match out.last_mut() {
            Some(Elem::Static(prev)) => *prev = prev.then(&x),
            _ => out.push(Elem::Static(x)),
        }
    }
    out
}

/// A (u, v) mapping with its precomputed frame.
#[derive(Clone, Debug)]
pub enum Mapping {
    Uv,
    /// `m` = inverse of rows (Uax, Vax, Uax × Vax); `None` = defaults.
    Planar(Option<(Affine, DVec3, DVec3)>),
    Cylindrical(Frame),
    Spherical(Frame),
}

#[derive(Clone, Debug)]
pub struct Frame {
    pub origin: DVec3,
    pub a: DVec3,
    pub u: DVec3,
    pub v: DVec3,
}

impl Mapping {
    pub fn from_scene(m: &crate::scene::texture::Mapping) -> Mapping {
        let frame = |vecs: Option<[DVec3; 3]>| match vecs {
            None => Frame {
                origin: DVec3::ZERO,
                a: DVec3::Z,
                u: DVec3::X,
                v: DVec3::Y,
            },
            Some([origin, ax, ux]) => {
                let a = normalized(ax);
                let v = normcross(ax, ux);
                let u = normcross(v, ax);
                Frame { origin, a, u, v }
            }
        };
        match m.kind {
            MapKind::Uv => Mapping::Uv,
            MapKind::Planar => Mapping::Planar(m.vectors.map(|[origin, vax, uax]| {
                let nn = cross(uax, vax);
                let mp = Affine {
                    m: [uax.to_array(), vax.to_array(), nn.to_array()],
                    t: origin.to_array(),
                };
                let inv = mp.inverse().unwrap_or(Affine::IDENTITY);
                (inv, normalized(uax), normalized(vax))
            })),
            MapKind::Cylindrical => Mapping::Cylindrical(frame(m.vectors)),
            MapKind::Spherical => Mapping::Spherical(frame(m.vectors)),
        }
    }
}

/// A colormap: up to 256 entries `(1/255)·(r, g, b)`.
pub type Colormap = Arc<Vec<Rgb>>;

/// Reads a colormap file (EXACT.md §6.7).
pub fn load_colormap(path: &std::path::Path) -> Result<Colormap, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let mut map = vec![[0.0; 3]; 256];
    for (i, line) in text.lines().take(256).enumerate() {
        let mut it = line.split_whitespace().map(|w| w.parse::<i64>());
        match (it.next(), it.next(), it.next()) {
            (Some(Ok(r)), Some(Ok(g)), Some(Ok(b))) => {
                let k = 1.0 / 255.0;
                map[i] = [k * r as f64, k * g as f64, k * b as f64];
            }
            _ => return Err(format!("line {}: expected three integers", i + 1)),
        }
    }
    Ok(Arc::new(map))
}

#[derive(Clone, Debug)]
pub struct ImageTex {
    pub image: Arc<Image>,
    pub component: ImageComponent,
    pub lo: f64,
    pub hi: f64,
    pub smooth: bool,
    pub textsurf: Option<Surf>,
    pub tile: [f64; 2],
    pub mapping: Mapping,
}

#[derive(Clone, Debug)]
pub enum TexKind {
    Checker(Surf),
    Blotch(f64, Surf),
    Bump(f64),
    Marble(Option<Colormap>),
    Fbm {
        offset: f64,
        scale: f64,
        omega: f64,
        lambda: f64,
        octaves: i32,
        thresh: f64,
        map: Option<Colormap>,
    },
    Fbmbump {
        offset: f64,
        scale: f64,
        omega: f64,
        lambda: f64,
        octaves: i32,
    },
    Wood,
    Gloss(f64),
    Cloud {
        scale: f64,
        omega: f64,
        lambda: f64,
        octaves: i32,
        ct: f64,
        range: f64,
        ts: f64,
        m: f64,
    },
    Sky {
        scale: f64,
        omega: f64,
        lambda: f64,
        octaves: i32,
        ct: f64,
        lt: f64,
    },
    Stripe {
        surf: Surf,
        width: f64,
        bump: f64,
        mapping: Mapping,
    },
    Windy {
        scale: f64,
        ws: f64,
        cs: f64,
        bs: f64,
        octaves: i32,
        ts: f64,
        hs: f64,
        offset: f64,
    },
    Mount {
        map: Colormap,
        turb: f64,
        slope: f64,
    },
    Image(Box<ImageTex>),
}

#[derive(Clone, Debug)]
pub struct Tex {
    pub kind: TexKind,
    pub xform: TexXform,
}

/// What a texture needs besides the point, normal and surface.
pub struct TexEnv<'a> {
    pub noise: &'a Noise,
    pub exprs: &'a ExprArena,
    pub frame: f64,
    /// Samples per side and `1/n`, for gloss.
    pub n: usize,
    pub spacing: f64,
}

/// The state handed to one texture application (EXACT.md §6.5).
pub struct TexIn<'a> {
    /// Node-space point.
    pub p: DVec3,
    /// Node-space ray.
    pub ray: &'a Ray,
    /// Primitive space → node space.
    pub pm: &'a Xform,
    /// The "world" chain `W`.
    pub w: &'a Xform,
    pub prim: &'a Prim,
    pub state: &'a mut PrimState,
    /// Geometric normal, primitive space.
    pub g: DVec3,
    pub sample: u32,
    pub time: f64,
}

impl Tex {
    /// Applies the texture, modifying `n` and `surf`.
    pub fn apply(
        &self,
        env: &TexEnv,
        input: &mut TexIn,
        n: &mut DVec3,
        surf: &mut Surf,
        rng: &mut Drand48,
    ) {
        // Model → texture map and the texture-space point.
        let m2t = match &self.xform {
            TexXform::None => None,
            TexXform::Static(t) => Some(*t),
            TexXform::Animated(list) => {
                // [BUG] composed in reverse order.
                let mut tc: Option<Xform> = None;
                for e in list.iter().rev() {
                    let x = e.resolve(env.exprs, input.time, env.frame);
                    tc = Some(match tc {
                        None => x,
                        Some(prev) => prev.then(&x),
                    });
                }
                tc
            }
        };
        let (p, m2t) = match m2t {
            None => (input.p, Xform::IDENTITY),
            Some(t) => (
                t.inv.point(input.p),
                Xform {
                    fwd: t.inv,
                    inv: t.fwd,
                },
            ),
        };
        let has_t = !matches!(self.xform, TexXform::None);
        let noise = env.noise;
        let kind = &self.kind;
        match kind {
            TexKind::Checker(_)
            | TexKind::Blotch(..)
            | TexKind::Marble(_)
            | TexKind::Fbm { .. }
            | TexKind::Wood
            | TexKind::Mount { .. } => kind.tint(noise, p, *n, surf),
            TexKind::Bump(_)
            | TexKind::Fbmbump { .. }
            | TexKind::Gloss(_)
            | TexKind::Windy { .. } => kind.perturb_normal(env, input.sample, p, n, rng),
            TexKind::Cloud { .. } | TexKind::Sky { .. } => kind.sky(noise, p, input, &m2t, surf),
            TexKind::Stripe { .. } | TexKind::Image(_) => {
                kind.mapped(p, input, &m2t, has_t, n, surf)
            }
        }
    }
}

/// Each texture kind, grouped by what it changes. `Tex::apply` sends each
/// kind to its group; the kinds of the other groups do nothing here.
impl TexKind {
    /// The textures that change the surface's colours (`mount` by the
    /// normal's slope).
    fn tint(&self, noise: &Noise, p: DVec3, n: DVec3, surf: &mut Surf) {
        match self {
            TexKind::Checker(s2) if crate::scene::texture::checker_is_odd(p) => *surf = *s2,
            TexKind::Blotch(m, s2) => {
                let v = noise.noise3(p);
                if v > *m {
                    let w = (v - m) / (1.0 - m);
                    surf.blend(s2, 1.0 - w, w);
                }
            }
            TexKind::Marble(map) => {
                let m = noise.marble(p);
                match map {
                    Some(map) => {
                        let c = map[((255.0 * m) as i32).clamp(0, 255) as usize];
                        surf.diff = cmul(surf.diff, c);
                        surf.amb = cmul(surf.amb, c);
                    }
                    None => {
                        surf.amb = cscale(m, surf.amb);
                        surf.diff = cscale(m, surf.diff);
                    }
                }
            }
            TexKind::Fbm {
                offset,
                scale,
                omega,
                lambda,
                octaves,
                thresh,
                map,
            } => {
                let f = noise.fbm(p, *omega, *lambda, *octaves);
                let v = if f < *thresh {
                    *offset
                } else {
                    offset + scale * (f - thresh)
                };
                match map {
                    Some(map) => {
                        let i = ((255.0 * v) as i32).clamp(0, 255) as usize;
                        surf.diff = cmul(surf.diff, map[i]);
                        surf.amb = cmul(surf.amb, map[i]);
                    }
                    None => {
                        surf.diff = cscale(v, surf.diff);
                        surf.amb = cscale(v, surf.amb);
                    }
                }
            }
            TexKind::Wood => {
                let c = noise.chaos(p, 7);
                let t = (8.0 * c + 7.0 * p.x + 3.0 * p.y).sin().sin();
                let (mut b, mut g0) = (t.abs(), t.abs());
                let q = (40.0 * c + 50.0 * p.z).sin().abs();
                let bp = 0.6 * q + 0.3;
                let gp = 0.2 * q + 0.8;
                let np = 0.15 * q + 0.85;
                let mut g = 0.5 * b.abs().powf(0.3);
                b = (0.5 * (b + 1.0)).powf(0.6) * bp;
                g0 = (0.5 * (g0 + 1.0)).powf(0.6) * gp;
                let red = (0.5 * b + 0.35 * g0) * 2.0 * g;
                let blue = (0.25 * b + 0.35 * g0) * 2.0 * g;
                g *= (if b > g0 { b } else { g0 }) * np;
                let c = [red, g, blue];
                surf.diff = cmul(surf.diff, c);
                surf.amb = cmul(surf.amb, c);
            }
            TexKind::Mount { map, turb, slope } => {
                let t = noise.chaos(p, 7);
                let i = ((p.z + turb * t - slope * (1.0 - n.z)) * 256.0) as i32;
                let c = map[i.clamp(0, 255) as usize];
                surf.amb = cmul(surf.amb, c);
                surf.diff = cmul(surf.diff, c);
                surf.spec = cmul(surf.spec, c);
            }
            _ => {}
        }
    }

    /// The textures that bend the normal.
    fn perturb_normal(
        &self,
        env: &TexEnv,
        sample: u32,
        p: DVec3,
        n: &mut DVec3,
        rng: &mut Drand48,
    ) {
        let noise = env.noise;
        match self {
            TexKind::Bump(a) => {
                let d = noise.dnoise3(p);
                n.x += d.x * a;
                n.y += d.y * a;
                n.z += d.z * a;
                normalize(n);
            }
            TexKind::Fbmbump {
                offset,
                scale,
                omega,
                lambda,
                octaves,
            } => {
                let d = noise.vfbm(p, *omega, *lambda, *octaves);
                n.x += offset + d.x * scale;
                n.y += offset + d.y * scale;
                n.z += offset + d.z * scale;
            }
            TexKind::Gloss(gl) => {
                let (u, v) = coordsys(*n);
                let jit = 2.0 * env.spacing;
                let s = sample as usize;
                let px = rng.next() * jit - 1.0 + (s % env.n) as f64 * jit;
                let py = rng.next() * jit - 1.0 + (s / env.n) as f64 * jit;
                let gam = 1.0 - gl;
                let (a, b) = (gam * px, gam * py);
                n.x += a * u.x + b * v.x;
                n.y += a * u.y + b * v.y;
                n.z += a * u.z + b * v.z;
                normalize(n);
            }
            TexKind::Windy {
                scale,
                ws,
                cs,
                bs,
                octaves,
                ts,
                hs,
                offset,
            } => {
                let q = DVec3::new(ws * p.x, ws * p.y, ws * p.z);
                let wf = if *cs != 0.0 {
                    cs * noise.chaos(q, 7)
                } else {
                    1.0
                };
                let dn = noise.dnoise3(p);
                let mut d = DVec3::new(bs * dn.x, bs * dn.y, bs * dn.z);
                let (mut f, mut m) = (1.0, wf);
                for _ in 0..*octaves {
                    f *= ts;
                    let q = DVec3::new(f * p.x, f * p.y, f * p.z);
                    let dn = noise.dnoise3(q);
                    d = DVec3::new(d.x + m * dn.x, d.y + m * dn.y, d.z + m * dn.z);
                    m *= hs;
                }
                let k = wf + offset;
                d = DVec3::new(d.x * k, d.y * k, d.z * k);
                n.x += scale * d.x;
                n.y += scale * d.y;
                n.z += scale * d.z;
                normalize(n);
            }
            _ => {}
        }
    }

    /// `cloud` and `sky`: transparency and colour from fBm.
    fn sky(&self, noise: &Noise, p: DVec3, input: &TexIn, m2t: &Xform, surf: &mut Surf) {
        match self {
            TexKind::Cloud {
                scale,
                omega,
                lambda,
                octaves,
                ct,
                range,
                ts,
                m,
            } => {
                let p2t = m2t.then(input.pm);
                let mut r2 = *input.ray;
                r2.xform(&p2t.inv);
                let d2 = dot(r2.o, r2.o);
                if d2.abs() < 1.0 + EPS {
                    surf.transp = 1.0;
                    surf.amb = [0.0; 3];
                    surf.diff = [0.0; 3];
                    return;
                }
                let mut i = noise.fbm(p, *omega, *lambda, *octaves);
                i = (m + i) * 0.5 / m;
                i = i.clamp(0.0, 1.0);
                let d = d2.sqrt();
                let b = (d2 - 1.0).sqrt() / d;
                let a = -dot(r2.o, r2.d) / d;
                let limb = (a - b) / (1.0 - b);
                let mut tr = 1.0 - (i - ct - range * (1.0 - limb)) / ts;
                if tr > 1.0 {
                    tr = 1.0;
                }
                if tr < 0.0 {
                    tr = 0.0;
                }
                surf.transp = tr;
                surf.diff = cscale((1.0 - tr) * (1.0 - scale + scale * i), surf.diff);
                surf.amb = cscale(1.0 - tr, surf.amb);
            }
            TexKind::Sky {
                scale,
                omega,
                lambda,
                octaves,
                ct,
                lt,
            } => {
                let mut i = noise.fbm(p, *omega, *lambda, *octaves);
                let m = 1.0 / (1.0 - omega);
                i = (m + i) * 0.5 / m;
                i = (i - lt) / (ct - lt);
                i = i.clamp(0.0, 1.0);
                if *scale != 0.0 {
                    i = i.powf(*scale);
                }
                surf.transp = 1.0 - i;
                surf.diff = cscale(i, surf.diff);
                surf.amb = cscale(i, surf.amb);
            }
            _ => {}
        }
    }

    /// The textures read through a mapping of the surface: `stripe` and
    /// `image`.
    fn mapped(
        &self,
        p: DVec3,
        input: &mut TexIn,
        m2t: &Xform,
        has_t: bool,
        n: &mut DVec3,
        surf: &mut Surf,
    ) {
        match self {
            TexKind::Stripe {
                surf: s2,
                width,
                bump: bmp,
                mapping,
            } => {
                let uv = map_uv(mapping, p, input, m2t, has_t, true);
                let (mut u, mut v) = (uv.u - uv.u.floor(), uv.v - uv.v.floor());
                let w = *width;
                if u > 2.0 * w && v > 2.0 * w && u <= 1.0 - w && v <= 1.0 - w {
                    return;
                }
                if u < w || v < w {
                    *surf = *s2;
                    return;
                }
                u = (u - w) / (1.0 - w);
                v = (v - w) / (1.0 - w);
                let b = *bmp;
                let (fu, fv) = if v < u && v < 1.0 - u {
                    (0.0, -b)
                } else if v < u {
                    (b, 0.0)
                } else if v < 1.0 - u {
                    (-b, 0.0)
                } else {
                    (0.0, b)
                };
                bump(n, uv.pu, uv.pv, fu, fv);
            }
            TexKind::Image(img) => image_apply(img, p, input, m2t, has_t, n, surf),
            _ => {}
        }
    }
}

/// `uv(mapping, p, G)` of EXACT.md §6.8 (`p` is the texture-space point).
fn map_uv(
    mapping: &Mapping,
    p: DVec3,
    input: &mut TexIn,
    m2t: &Xform,
    has_t: bool,
    derivs: bool,
) -> Uv {
    let g = input.g;
    let mut uv = match mapping {
        Mapping::Uv => {
            // [BUG] p·Pm⁻¹·T, with the product matrix.
            let p2t = m2t.then(input.pm);
            let q = p2t.inv.point(p);
            input.prim.uv(q, g, input.state)
        }
        Mapping::Planar(m) => {
            let q = m2t.inv.point(p);
            match m {
                None => Uv::flat(q.x, q.y),
                Some((inv, pu, pv)) => {
                    // [BUG] the translation is dropped.
                    let r = inv.vector(q);
                    Uv {
                        u: r.x,
                        v: r.y,
                        pu: *pu,
                        pv: *pv,
                    }
                }
            }
        }
        Mapping::Cylindrical(f) => {
            let q = m2t.inv.point(p);
            let w = q - f.origin;
            let mut nx = dot(f.u, w);
            let mut ny = dot(f.v, w);
            let v = dot(f.a, w);
            let rho = (nx * nx + ny * ny).sqrt();
            if rho < EPS {
                Uv::flat(0.0, v)
            } else {
                nx /= rho;
                ny /= rho;
                let mut u = if nx.abs() > 1.0 {
                    0.5
                } else {
                    nx.acos() / TWO_PI
                };
                if ny < 0.0 {
                    u = 1.0 - u;
                }
                Uv {
                    u,
                    v,
                    pu: normcross(f.a, q),
                    pv: f.a,
                }
            }
        }
        Mapping::Spherical(f) => {
            let q = m2t.inv.point(p);
            let mut w = q - f.origin;
            if normalize(&mut w) == 0.0 {
                Uv::flat(0.0, 0.0)
            } else {
                let nx = dot(f.u, w);
                let ny = dot(f.v, w);
                let nz = dot(f.a, w);
                let phi = if nz > 1.0 {
                    PI
                } else if nz < -1.0 {
                    0.0
                } else {
                    (-nz).acos()
                };
                let v = phi / PI;
                let u = if v.abs() < EPS || equal(v, 1.0) {
                    0.0
                } else {
                    let th = nx / phi.sin();
                    let th = if th > 1.0 {
                        0.0
                    } else if th < -1.0 {
                        0.5
                    } else {
                        th.acos() / TWO_PI
                    };
                    if ny > 0.0 {
                        th
                    } else {
                        1.0 - th
                    }
                };
                // Derivatives never set by the reference [UB].
                Uv::flat(u, v)
            }
        }
    };
    if has_t {
        let r = m2t.fwd.point(DVec3::new(uv.u, uv.v, 0.0));
        uv.u = r.x;
        uv.v = r.y;
    }
    if derivs {
        // Rows Pu, Pv, g; × Pm.fwd, then T.fwd × that.
        let rows = [uv.pu, uv.pv, g];
        let pmf = &input.pm.fwd;
        let r1: Vec<DVec3> = rows.iter().map(|r| pmf.vector(*r)).collect();
        if has_t {
            let t = &m2t.inv.m;
            let mix = |i: usize| {
                DVec3::new(
                    t[i][0] * r1[0].x + t[i][1] * r1[1].x + t[i][2] * r1[2].x,
                    t[i][0] * r1[0].y + t[i][1] * r1[1].y + t[i][2] * r1[2].y,
                    t[i][0] * r1[0].z + t[i][1] * r1[1].z + t[i][2] * r1[2].z,
                )
            };
            uv.pu = normalized(mix(0));
            uv.pv = normalized(mix(1));
        } else {
            uv.pu = normalized(r1[0]);
            uv.pv = normalized(r1[1]);
        }
    }
    uv
}

fn image_apply(
    img: &ImageTex,
    p: DVec3,
    input: &mut TexIn,
    m2t: &Xform,
    has_t: bool,
    n: &mut DVec3,
    surf: &mut Surf,
) {
    let bump_c = img.component == ImageComponent::Bump;
    let uv = map_uv(&img.mapping, p, input, m2t, has_t, bump_c);
    let (mut u, mut v) = (uv.u, uv.v);
    let (tu, tv) = (img.tile[0], img.tile[1]);
    let small = |x: f64| -0.001 < x && x < 0.001;
    let outside = if small(tu) && small(tv) {
        false
    } else if tu < -0.001 && tv < -0.001 && (u > -tu || u < 0.0 || v > -tv || v < 0.0) {
        false
    } else if tu > 0.001 && (u > tu || u < 0.0) {
        true
    } else if tv > 0.001 && (v > tv || v < 0.0) {
        true
    } else if tu < -0.001 && 0.0 < u && u < -tu {
        true
    } else {
        tv < -0.001 && 0.0 < v && v < -tv
    };
    if outside {
        return;
    }
    u -= u.floor();
    v -= v.floor();
    let im = &img.image;
    let (w, h) = (im.w, im.h);
    let mut fx = u * w as f64;
    let mut fy = v * h as f64;
    let ix = fx as i32;
    let iy = fy as i32;
    fx -= ix as f64;
    fy -= iy as f64;
    // [UB] u − floor(u) may round to 1: clamp to the last pixel.
    let (ix, iy) = (
        (ix.max(0) as usize).min(w - 1),
        (iy.max(0) as usize).min(h - 1),
    );
    let nx = if ix + 1 >= w { 0 } else { ix + 1 };
    let ny = if iy + 1 >= h { 0 } else { iy + 1 };
    let look = |c: usize| -> f64 {
        if img.smooth {
            let b00 = im.value(ix, iy, c);
            let b10 = im.value(nx, iy, c);
            let b01 = im.value(ix, ny, c);
            let b11 = im.value(nx, ny, c);
            b00 * (1.0 - fx) * (1.0 - fy)
                + b10 * fx * (1.0 - fy)
                + b01 * (1.0 - fx) * fy
                + b11 * fx * fy
        } else {
            im.value(ix, iy, c)
        }
    };
    let range = |x: f64| img.lo + x * (img.hi - img.lo);
    match img.component {
        ImageComponent::Color => {
            let c = [look(0), look(1), look(2)];
            let mut s = img.textsurf.unwrap_or(*surf);
            s.spec = cmul(s.spec, c);
            s.diff = cmul(s.diff, c);
            s.amb = cmul(s.amb, c);
            *surf = s;
        }
        ImageComponent::Ambient
        | ImageComponent::Diffuse
        | ImageComponent::Specular
        | ImageComponent::Body => {
            let c = [range(look(0)), range(look(1)), range(look(2))];
            let slot = match img.component {
                ImageComponent::Ambient => &mut surf.amb,
                ImageComponent::Diffuse => &mut surf.diff,
                ImageComponent::Specular => &mut surf.spec,
                _ => &mut surf.body,
            };
            *slot = cmul(*slot, c);
        }
        ImageComponent::Reflect => surf.reflect *= range(look(0)),
        ImageComponent::Transp => surf.transp *= range(look(0)),
        ImageComponent::Specpow => surf.specpow *= range(look(0)),
        ImageComponent::Index => surf.index *= range(look(0)),
        ImageComponent::Bump => {
            let v00 = im.value(ix, iy, 0);
            let v10 = im.value(nx, iy, 0);
            let v01 = im.value(ix, ny, 0);
            bump(n, uv.pu, uv.pv, range(v10 - v00), range(v01 - v00));
        }
    }
}
