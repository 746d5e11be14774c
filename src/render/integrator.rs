//! Shading (EXACT.md §4.2–§4.6), shadows with the cache (§5.8),
//! refraction with the medium stack (§4.5) and the atmosphere (§8).

use glam::DVec3;

use super::accel::{Hit, Mark};
use super::ctx::{CacheEntry, Ctx};
use super::light::{Light, LightKind};
use super::material::Surf;
use super::math::*;
use super::texture::{TexEnv, TexIn};
use super::world::*;

/// Options that change shading.
#[derive(Clone, Debug)]
pub struct ShadeOptions {
    pub maxdepth: u32,
    pub cutoff: Rgb,
    /// `-n`.
    pub no_shadows: bool,
    /// Transparent objects attenuate shadows (`shadowtransp`, `-o`).
    pub shadow_transp: bool,
    /// `-s` toggles the shadow cache.
    pub shadow_cache: bool,
    /// `shutter > 0` (the cache then looks for animated nodes).
    pub motion: bool,
    /// What the shadow cache holds shows in the image
    /// ([`World::cache_state_shows`]): shadow searches find the nearest
    /// occluder, as the reference's walk does, so that the cache is filled
    /// with the reference's object.
    pub cache_state_shows: bool,
    pub n: usize,
    pub spacing: f64,
}

/// A medium on the stack: a linked list through the call stack.
#[derive(Clone, Copy)]
pub struct Medium<'a> {
    pub index: f64,
    pub extinct: f64,
    pub parent: Option<&'a Medium<'a>>,
}

/// The geometry of a hit after facing and texturing (§4.3).
struct Shaded {
    p: DVec3,
    n: DVec3,
    g: DVec3,
    smooth: bool,
    entering: bool,
    surf: Surf,
}

pub struct Shader<'a> {
    pub w: &'a World,
    pub o: &'a ShadeOptions,
}

impl<'a> Shader<'a> {
    fn env(&self, ctx: &Ctx) -> TexEnv<'a> {
        TexEnv {
            noise: &self.w.noise,
            exprs: &self.w.exprs,
            frame: ctx.frame,
            n: self.o.n,
            spacing: self.o.spacing,
        }
    }

    fn node_total(&self, id: u32, ctx: &Ctx) -> Option<Xform> {
        match &self.w.nodes[id as usize].xf {
            NodeXf::None => None,
            NodeXf::Static(x) => Some(*x),
            NodeXf::Animated { slot, .. } => Some(ctx.anim[*slot as usize].total),
        }
    }

    /// The surface before texturing (§4.2).
    fn surface(&self, hit: &Hit) -> Surf {
        for &e in &hit.path[..hit.len.saturating_sub(1)] {
            if let Some(s) = self.w.nodes[e as usize].surface {
                return self.w.surfaces[s as usize];
            }
        }
        self.w.default_surface
    }

    /// §4.3: hit point, facing normals, entering, textured surface.
    fn geometry(
        &self,
        hit: &mut Hit,
        world_ray: &Ray,
        t: f64,
        surf: Surf,
        sample: u32,
        ctx: &mut Ctx,
    ) -> Shaded {
        let w = self.w;
        let m = hit.len;
        let prim = match &w.nodes[hit.path[0] as usize].kind {
            Kind::Prim(p) => p,
            _ => unreachable!("a hit path starts at a primitive"),
        };
        let mut p = at(hit.ray.o, hit.t, hit.ray.d);
        let geo = prim.normal(p, &hit.state);
        let (mut n, mut g, smooth) = (geo.n, geo.g, geo.smooth);
        let inner = &hit.path[..m.saturating_sub(1)];
        let texturing = inner
            .iter()
            .any(|&e| !w.nodes[e as usize].textures.is_empty());
        let mut c: Option<Xform> = None;
        for &e in inner {
            if let Some(x) = self.node_total(e, ctx) {
                c = Some(match c {
                    None => x,
                    Some(prev) => prev.then(&x),
                });
            }
        }
        let d0 = hit.ray.d;
        let mut k = dot(d0, n);
        if smooth {
            let kp = dot(d0, g);
            if (k <= 0.0 && kp > 0.0) || (k >= 0.0 && kp < 0.0) {
                k = kp;
            }
        }
        let entering = if k > 0.0 {
            g = scale(-1.0, g);
            n = scale(-1.0, n);
            hit.mark == Mark::Entering
        } else {
            hit.mark != Mark::Exiting
        };
        let mut surf = surf;
        if !texturing {
            if let Some(c) = c {
                n = normal_xform(n, &c.inv);
                g = normal_xform(g, &c.inv);
                p = at(world_ray.o, t, world_ray.d);
            }
        } else {
            let cc = c.unwrap_or(Xform::IDENTITY);
            let mut wx = Xform {
                fwd: cc.inv,
                inv: cc.fwd,
            };
            let mut pm = Xform::IDENTITY;
            let mut r = hit.ray;
            let env = self.env(ctx);
            for &e in inner {
                let node = &w.nodes[e as usize];
                if let Some(ti) = self.node_total(e, ctx) {
                    n = normal_xform(n, &ti.inv);
                    pm = pm.then(&ti);
                    wx = wx.then(&ti);
                    p = ti.fwd.point(p);
                    r.xform(&ti.fwd);
                }
                if !node.textures.is_empty() {
                    let mut input = TexIn {
                        p,
                        ray: &r,
                        pm: &pm,
                        w: &wx,
                        prim,
                        state: &mut hit.state,
                        g,
                        sample,
                        time: ctx.time,
                    };
                    for tex in node.textures.iter() {
                        tex.apply(&env, &mut input, &mut n, &mut surf, &mut ctx.rng);
                    }
                }
            }
            // [BUG] W is C⁻¹ × C ≈ identity: G stays in primitive space.
            g = normal_xform(g, &wx.fwd);
        }
        Shaded {
            p,
            n,
            g,
            smooth,
            entering,
            surf,
        }
    }

    /// Colour of a traced ray (§4.6); also returns the hit distance.
    pub fn shade(
        &self,
        ray: &Ray,
        depth: u32,
        sample: u32,
        media: Option<&Medium>,
        weight: Rgb,
        ctx: &mut Ctx,
    ) -> (Rgb, f64) {
        let mut hit = Hit::default();
        let Some(t) = self.w.trace(ray, EPS, FAR, &mut hit, ctx) else {
            let mut c = self.w.background;
            if media.is_none() && !self.w.effects.is_empty() {
                self.atmosphere(ray, FAR, at(ray.o, FAR, ray.d), &mut c);
            }
            return (c, FAR);
        };
        let surf = self.surface(&hit);
        let sh = self.geometry(&mut hit, ray, t, surf, sample, ctx);
        let mut c = self.local(ray, depth, sample, media, weight, &sh, ctx);
        if media.is_none() && !self.w.effects.is_empty() {
            self.atmosphere(ray, t, sh.p, &mut c);
        }
        (c, t)
    }

    /// §4.4 local shading, transmission and reflection.
    #[allow(clippy::too_many_arguments)]
    fn local(
        &self,
        ray: &Ray,
        depth: u32,
        sample: u32,
        media: Option<&Medium>,
        weight: Rgb,
        sh: &Shaded,
        ctx: &mut Ctx,
    ) -> Rgb {
        let s = &sh.surf;
        let (n, d) = (sh.n, ray.d);
        let mut c = cmul(s.amb, self.w.ambient);
        let k = -dot(d, n);
        let r = DVec3::new(
            d.x + (2.0 * k) * n.x,
            d.y + (2.0 * k) * n.y,
            d.z + (2.0 * k) * n.z,
        );
        for (li, light) in self.w.lights.iter().enumerate() {
            let (l, dist, target) = light.direction(sh.p, &mut ctx.rng);
            let mut cs = dot(l, n);
            if sh.smooth {
                let a = dot(l, sh.g);
                if cs <= 0.0 && a > 0.0 {
                    cs = a;
                }
            }
            if cs <= 0.0 {
                if s.translucency < EPS {
                    continue;
                }
                let Some(lc) = self.light_color(
                    light, li, sh.p, l, dist, target, s.noshadow, depth, sample, ctx,
                ) else {
                    continue;
                };
                let ca = -dot(r, l);
                phong(&mut c, -cs, ca, lc, s.translu_color, s.body, s.stexp);
                c = cscale(s.translucency, c);
            } else {
                let Some(lc) = self.light_color(
                    light, li, sh.p, l, dist, target, s.noshadow, depth, sample, ctx,
                ) else {
                    continue;
                };
                let ca = dot(r, l);
                phong(&mut c, cs, ca, lc, s.diff, s.spec, s.specpow);
            }
        }
        if depth >= self.o.maxdepth {
            return c;
        }
        let cut = self.o.cutoff;
        let passes = |w: Rgb| w[0] > cut[0] || w[1] > cut[1] || w[2] > cut[2];
        let mut kr = cscale(s.reflect, s.spec);
        if s.transp > EPS {
            let kt = cscale(s.transp, s.body);
            let w2 = cmul(kt, weight);
            if passes(w2) {
                // §4.5
                let (n1, n2, pushed, parent);
                if sh.entering {
                    n1 = media.map(|m| m.index).unwrap_or(self.w.air_index);
                    n2 = s.index;
                    pushed = Some(Medium {
                        index: s.index,
                        extinct: s.extinct,
                        parent: media,
                    });
                    parent = None;
                } else {
                    let popped = media.and_then(|m| m.parent);
                    n1 = s.index;
                    n2 = popped.map(|m| m.index).unwrap_or(self.w.air_index);
                    pushed = None;
                    parent = Some(popped);
                }
                match refract(d, n, k, n1, n2) {
                    None => kr = cadd(kr, kt),
                    Some(tdir) => {
                        ctx.stats.refracted_rays += 1;
                        let tr = Ray { o: sh.p, d: tdir };
                        let stack: Option<&Medium> = match (&pushed, parent) {
                            (Some(m), _) => Some(m),
                            (None, Some(p)) => p,
                            (None, None) => media,
                        };
                        let (tc, th) = self.shade(&tr, depth + 1, sample, stack, w2, ctx);
                        let mut tc = cmul(tc, kt);
                        let e = stack.map(|m| m.extinct).unwrap_or(1.0);
                        if e != 1.0 {
                            tc = cscale(e.powf(th), tc);
                        }
                        c = cadd(c, tc);
                    }
                }
            }
        }
        if kr[0] > EPS || kr[1] > EPS || kr[2] > EPS {
            let w2 = cmul(kr, weight);
            if passes(w2) {
                ctx.stats.reflected_rays += 1;
                let rr = Ray { o: sh.p, d: r };
                let (rc, _) = self.shade(&rr, depth + 1, sample, media, w2, ctx);
                c = cadd(c, cmul(kr, rc));
            }
        }
        c
    }

    /// The light's colour at `p` after shadowing (§5.2–§5.8); `None` if
    /// blocked or dark.
    #[allow(clippy::too_many_arguments)]
    fn light_color(
        &self,
        light: &Light,
        li: usize,
        p: DVec3,
        l: DVec3,
        dist: f64,
        _target: DVec3,
        surf_noshadow: bool,
        depth: u32,
        sample: u32,
        ctx: &mut Ctx,
    ) -> Option<Rgb> {
        let noshadow = light.noshadow || surf_noshadow;
        match &light.kind {
            LightKind::Spot { .. } => {
                let a = light.spot_factor(l);
                if a == 0.0 {
                    return None;
                }
                let lc = self.shadow(p, l, dist, light.color, noshadow, li, depth, sample, ctx)?;
                Some(cscale(a, lc))
            }
            LightKind::Extended { pos, radius } => {
                if noshadow {
                    return Some(light.color);
                }
                let ld = *pos - p;
                let (u, v) = coordsys(ld);
                let jit = 2.0 * radius * self.o.spacing;
                let s = sample as usize;
                let mut vo = -radius + (s % self.o.n) as f64 * jit;
                let mut uo = -radius + (s / self.o.n) as f64 * jit;
                vo += ctx.rng.next() * jit;
                uo += ctx.rng.next() * jit;
                let dd = DVec3::new(
                    uo * u.x + vo * v.x,
                    uo * u.y + vo * v.y,
                    uo * u.z + vo * v.z,
                );
                let mut dd = ld + dd;
                let len = normalize(&mut dd);
                self.shadow(p, dd, len, light.color, false, li, depth, sample, ctx)
            }
            _ => self.shadow(p, l, dist, light.color, noshadow, li, depth, sample, ctx),
        }
    }

    /// §5.8.
    #[allow(clippy::too_many_arguments)]
    fn shadow(
        &self,
        p: DVec3,
        l: DVec3,
        d: f64,
        lc: Rgb,
        noshadow: bool,
        li: usize,
        depth: u32,
        sample: u32,
        ctx: &mut Ctx,
    ) -> Option<Rgb> {
        if noshadow || self.o.no_shadows {
            return Some(lc);
        }
        ctx.stats.shadow_rays += 1;
        let ray = Ray { o: p, d: l };
        let slot = li * ctx.cache_depths + (depth as usize).min(ctx.cache_depths - 1);
        if self.o.shadow_cache {
            if let Some(entry) = ctx.cache[slot] {
                ctx.stats.cache_tests += 1;
                if self.cache_blocks(&entry, &ray, d, ctx) {
                    ctx.stats.cache_hits += 1;
                    return None;
                }
                ctx.cache[slot] = None;
            }
        }
        let mut hit = Hit::default();
        // When every hit blocks, the first one found decides (the cache
        // then holds that occluder rather than the nearest: it only ever
        // answers "blocked", so the image is the same).
        // Search modes that keep the answer: when every hit blocks, the
        // first found decides; otherwise an opaque occluder found anywhere
        // on the segment blocks whatever transparent ones lie before it
        // (their textures draw nothing unless the scene has gloss), so the
        // nearest-hit search may stop at one. A transparent hit returned is
        // then the nearest. (The cache may then hold another occluder than
        // the reference's; it only ever answers "blocked".)
        let every_hit_blocks = !self.o.shadow_transp || self.w.opaque;
        let opaque_exit = !every_hit_blocks && !self.w.dynamic_draws && !self.o.cache_state_shows;
        let trace = |hit: &mut Hit, from: f64, ctx: &mut Ctx| {
            ctx.any_hit = every_hit_blocks;
            ctx.opaque_only = opaque_exit;
            ctx.inherited = None;
            let r = self.w.trace(&ray, from, d, hit, ctx);
            ctx.any_hit = false;
            ctx.opaque_only = false;
            r
        };
        let Some(mut s) = trace(&mut hit, SHADOW_EPS, ctx) else {
            return Some(lc);
        };
        if !self.o.shadow_transp {
            self.fill_cache(&hit, slot, ctx);
            return None;
        }
        let mut total = 0.0;
        let mut prev: Option<Surf> = None;
        let mut res = lc;
        loop {
            let s0 = self.surface(&hit);
            if s0.transp < EPS {
                self.fill_cache(&hit, slot, ctx);
                return None;
            }
            if let Some(pv) = prev {
                if pv.extinct != 1.0 {
                    res = cscale(pv.extinct.powf(s - total), res);
                }
            }
            let sh = self.geometry(&mut hit, &ray, s, s0, sample, ctx);
            prev = if sh.entering { Some(sh.surf) } else { None };
            res = cscale(sh.surf.transp, res);
            res = cmul(res, sh.surf.body);
            if res[0] < EPS && res[1] < EPS && res[2] < EPS {
                return None;
            }
            total = s + EPS;
            match trace(&mut hit, total, ctx) {
                Some(t) => s = t,
                None => return Some(res),
            }
        }
    }

    fn cache_blocks(&self, e: &CacheEntry, ray: &Ray, d: f64, ctx: &mut Ctx) -> bool {
        let mut r = *ray;
        let mut sd = d;
        if let Some(m) = &e.matrix {
            sd *= r.xform(m);
        }
        let node = &self.w.nodes[e.node as usize];
        let mut h = Hit::default();
        let res = if node.is_animated() {
            self.w
                .intersect_node(e.node, &r, SHADOW_EPS, sd, &mut h, ctx)
        } else {
            self.w
                .intersect_kind(e.node, &r, SHADOW_EPS, sd, &mut h, ctx)
        };
        matches!(res, Some((t, strict)) if t < sd || (t == sd && !strict))
    }

    fn fill_cache(&self, hit: &Hit, slot: usize, ctx: &mut Ctx) {
        if !self.o.shadow_cache {
            return;
        }
        let m = hit.len;
        let nodes = &self.w.nodes;
        let path = &hit.path[..m];
        let largest = |f: &dyn Fn(&RNode) -> bool| -> usize {
            (1..m)
                .rev()
                .find(|&i| f(&nodes[path[i] as usize]))
                .unwrap_or(0)
        };
        let mut i = 0;
        if self.w.has_csg {
            i = largest(&|n: &RNode| n.is_csg());
        }
        if self.o.motion {
            i = i.max(largest(&|n: &RNode| n.is_animated()));
        }
        let obj = path[i];
        let start = if nodes[obj as usize].is_animated() {
            i + 1
        } else {
            i
        };
        let mut matrix: Option<Affine> = None;
        for &e in path.iter().take(m.saturating_sub(1)).skip(start) {
            let first_inv = match &nodes[e as usize].xf {
                NodeXf::None => continue,
                NodeXf::Static(x) => x.inv,
                NodeXf::Animated { slot, .. } => ctx.anim[*slot as usize]
                    .elems
                    .first()
                    .map(|x| x.inv)
                    .unwrap_or(Affine::IDENTITY),
            };
            matrix = Some(match matrix {
                None => first_inv,
                Some(mm) => first_inv.then(&mm),
            });
        }
        ctx.cache[slot] = Some(CacheEntry { node: obj, matrix });
    }

    /// §8: effects in application order.
    fn atmosphere(&self, ray: &Ray, t: f64, q: DVec3, c: &mut Rgb) {
        for e in &self.w.effects {
            match e {
                Atmos::Fog { color, thin } => fog(c, t, color, thin),
                Atmos::Mist {
                    color,
                    thin,
                    zero,
                    k,
                } => {
                    let delta = k * (q.z - ray.o.z);
                    let rho = if delta.abs() > EPS {
                        (((-ray.o.z) * k + zero).exp() - ((-q.z) * k + zero).exp()) / delta
                    } else {
                        ((-q.z) * k + zero).exp()
                    };
                    let t2 = t * rho;
                    for i in 0..3 {
                        let a = att(t2, thin[i]);
                        c[i] = a * c[i] + (1.0 - a) * color[i];
                    }
                }
                Atmos::Fogdeck {
                    alt,
                    offset,
                    scale,
                    chaoscale,
                    octaves,
                    color,
                    thin,
                } => {
                    // [BUG] the integer abs of D.z: nothing happens unless
                    // the ray points exactly up or down.
                    if ((ray.d.z as i32).abs() as f64) < EPS {
                        continue;
                    }
                    let hd = (alt - ray.o.z) / ray.d.z;
                    if hd < EPS || hd > t {
                        continue;
                    }
                    let q0 = at(ray.o, hd, ray.d);
                    let q0 = DVec3::new(q0.x * scale.x, q0.y * scale.y, q0.z * scale.z);
                    let mut delta = offset + chaoscale * self.w.noise.pachaos(q0, *octaves);
                    delta = if delta < EPS {
                        3.40282347e38
                    } else {
                        1.0 / delta
                    };
                    let h2 = cscale(delta, *thin);
                    fog(c, t - hd, color, &h2);
                }
            }
        }
    }
}

/// The reference's ln ½, deliberately not the exact value (EXACT.md §0.3).
#[allow(clippy::approx_constant)]
const LN_HALF: f64 = -0.69314718;

fn att(t: f64, h: f64) -> f64 {
    if h < EPS {
        return 0.0;
    }
    let e = LN_HALF * t / h;
    if e < -10.0 {
        0.0
    } else {
        e.exp()
    }
}

fn fog(c: &mut Rgb, t: f64, f: &Rgb, h: &Rgb) {
    let a = att(t, h[0]);
    if h[0] == h[1] && h[1] == h[2] {
        for i in 0..3 {
            c[i] = c[i] * a + f[i] * (1.0 - a);
        }
    } else {
        c[0] = a * c[0] + (1.0 - a) * f[0];
        let a = att(t, h[1]);
        c[1] = a * c[1] + (1.0 - a) * f[1];
        let a = att(t, h[2]);
        c[2] = a * c[2] + (1.0 - a) * f[2];
    }
}

fn phong(c: &mut Rgb, cs: f64, ca: f64, lc: Rgb, kd: Rgb, ks: Rgb, e: f64) {
    for i in 0..3 {
        c[i] += kd[i] * cs * lc[i];
    }
    if e < EPS || ca <= 0.0 {
        return;
    }
    let h = ca.powf(e);
    for i in 0..3 {
        c[i] += ks[i] * h * lc[i];
    }
}

/// `refract(I, N, k, n₁, n₂)`; `None` on total internal reflection.
fn refract(i: DVec3, n: DVec3, k: f64, n1: f64, n2: f64) -> Option<DVec3> {
    let (n, k) = if k < 0.0 {
        (scale(-1.0, n), -k)
    } else {
        (n, k)
    };
    let eta = n1 / n2;
    let c2 = 1.0 - eta * eta * (1.0 - k * k);
    if c2 < 0.0 {
        return None;
    }
    let t = eta * k - c2.sqrt();
    Some(DVec3::new(
        eta * i.x + t * n.x,
        eta * i.y + t * n.y,
        eta * i.z + t * n.z,
    ))
}
