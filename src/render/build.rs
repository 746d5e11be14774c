//! Compiling the scene model into the render scene, and the per-frame
//! set-up of bounding boxes (EXACT.md §2.9, §7.14).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use super::accel::bvh::Bvh;
use super::ctx::AnimState;
use super::light::{build_lights, LightKind};
use super::material::Surf;
use super::math::*;
use super::rng::Drand48;
use super::shapes::*;
use super::texture::image::{decode_image, load_image, Image};
use super::texture::noise::Noise;
use super::texture::{
    elements, load_colormap, Colormap, Elem, ImageTex, Mapping, Tex, TexKind, TexXform,
};
use super::world::*;
use crate::scene::{AggregateKind, FileRef, NodeKind, Scene, TextureKind};

/// Aggregates with more bounded members than this get a BVH.
pub(crate) const BVH_MIN: usize = 6;

/// Options that change the scene itself.
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {
    /// `-f`: flip triangle and polygon normals.
    pub flip: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BuildError(pub String);

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The image and colormap files of a scene, each read once: from the
/// scene's source when it embeds them (a `.glb`'s images), else from disk.
#[derive(Default)]
pub(crate) struct Files {
    images: HashMap<PathBuf, Arc<Image>>,
    maps: HashMap<PathBuf, Colormap>,
    embedded: crate::scene::EmbeddedFiles,
}

fn resolved(f: &FileRef, what: &str) -> Result<PathBuf, BuildError> {
    f.resolved
        .clone()
        .ok_or_else(|| BuildError(format!("cannot open {what} file `{}`", f.written)))
}

impl Files {
    /// The files of `scene`, with the images its source embeds.
    pub(crate) fn for_scene(scene: &Scene) -> Files {
        Files {
            embedded: scene.embedded_files.clone(),
            ..Files::default()
        }
    }

    fn image(&mut self, f: &FileRef) -> Result<Arc<Image>, BuildError> {
        let p = resolved(f, "image")?;
        if let Some(i) = self.images.get(&p) {
            return Ok(i.clone());
        }
        let decoded = match self.embedded.get(&p) {
            Some(bytes) => decode_image(bytes),
            None => load_image(&p),
        };
        let img = Arc::new(decoded.map_err(|e| BuildError(format!("image `{}`: {e}", f.written)))?);
        self.images.insert(p, img.clone());
        Ok(img)
    }

    fn colormap(&mut self, f: &FileRef) -> Result<Colormap, BuildError> {
        let p = resolved(f, "colormap")?;
        if let Some(m) = self.maps.get(&p) {
            return Ok(m.clone());
        }
        let m =
            load_colormap(&p).map_err(|e| BuildError(format!("colormap `{}`: {e}", f.written)))?;
        self.maps.insert(p, m.clone());
        Ok(m)
    }
}

fn fbm_omega(h: f64, lambda: f64) -> (f64, f64) {
    let beta = 1.0 + 2.0 * h;
    (beta, lambda.powf(-0.5 * beta))
}

/// Compiles a scene texture (reading its image or colormap through
/// `files`).
pub(crate) fn texture(
    t: &crate::scene::Texture,
    scene: &Scene,
    surfs: &[Surf],
    files: &mut Files,
) -> Result<Tex, BuildError> {
    let surf = |id: crate::scene::SurfaceId| surfs[id.0 as usize];
    let kind = match &t.kind {
        TextureKind::Checker { surface } => TexKind::Checker(surf(*surface)),
        TextureKind::Blotch { mix, surface } => TexKind::Blotch(*mix, surf(*surface)),
        TextureKind::Bump { scale } => TexKind::Bump(*scale),
        TextureKind::Marble { colormap } => TexKind::Marble(match colormap {
            Some(f) => Some(files.colormap(f)?),
            None => None,
        }),
        TextureKind::Fbm {
            offset,
            scale,
            h,
            lambda,
            octaves,
            threshold,
            colormap,
        } => TexKind::Fbm {
            offset: *offset,
            scale: *scale,
            omega: fbm_omega(*h, *lambda).1,
            lambda: *lambda,
            octaves: *octaves,
            thresh: *threshold,
            map: match colormap {
                Some(f) => Some(files.colormap(f)?),
                None => None,
            },
        },
        TextureKind::Fbmbump {
            offset,
            scale,
            h,
            lambda,
            octaves,
        } => TexKind::Fbmbump {
            offset: *offset,
            scale: *scale,
            omega: fbm_omega(*h, *lambda).1,
            lambda: *lambda,
            octaves: *octaves,
        },
        TextureKind::Wood => TexKind::Wood,
        TextureKind::Gloss { glossiness } => TexKind::Gloss(*glossiness),
        TextureKind::Cloud {
            scale,
            h,
            lambda,
            octaves,
            cthresh,
            lthresh,
            transcale,
        } => {
            let (beta, omega) = fbm_omega(*h, *lambda);
            TexKind::Cloud {
                scale: *scale,
                omega,
                lambda: *lambda,
                octaves: *octaves,
                ct: *cthresh,
                range: lthresh - cthresh,
                ts: *transcale,
                m: 1.0 / (1.0 - beta),
            }
        }
        TextureKind::Sky {
            scale,
            h,
            lambda,
            octaves,
            cthresh,
            lthresh,
        } => TexKind::Sky {
            scale: *scale,
            omega: fbm_omega(*h, *lambda).1,
            lambda: *lambda,
            octaves: *octaves,
            ct: *cthresh,
            lt: *lthresh,
        },
        TextureKind::Stripe {
            surface,
            width,
            bump,
            mapping,
        } => TexKind::Stripe {
            surf: surf(*surface),
            width: *width,
            bump: *bump,
            mapping: Mapping::from_scene(mapping),
        },
        TextureKind::Windy {
            scale,
            windscale,
            chaoscale,
            bumpscale,
            octaves,
            tscale,
            hscale,
            offset,
        } => TexKind::Windy {
            scale: *scale,
            ws: *windscale,
            cs: *chaoscale,
            bs: *bumpscale,
            octaves: *octaves,
            ts: *tscale,
            hs: *hscale,
            offset: *offset,
        },
        TextureKind::Mount {
            colormap,
            turbulence,
            slope,
        } => TexKind::Mount {
            map: files.colormap(colormap)?,
            turb: *turbulence,
            slope: *slope,
        },
        TextureKind::Image(img) => TexKind::Image(Box::new(ImageTex {
            image: files.image(&img.file)?,
            component: img.component,
            lo: img.range_lo,
            hi: img.range_hi,
            smooth: img.smooth,
            textsurf: img.textsurf.map(surf),
            tile: img.tile,
            mapping: Mapping::from_scene(&img.mapping),
        })),
    };
    let xform = if t.transforms.is_empty() {
        TexXform::None
    } else if t.transforms.iter().any(|s| s.is_animated()) {
        TexXform::Animated(elements(&t.transforms, &scene.exprs))
    } else {
        let el = elements(&t.transforms, &scene.exprs);
        match el.first() {
            Some(Elem::Static(x)) => TexXform::Static(*x),
            _ => TexXform::None,
        }
    };
    let _ = scene;
    Ok(Tex { kind, xform })
}

/// The renderer's primitive for a node (`None` for aggregates, instances
/// and primitives the reference drops).
pub(crate) fn prim(kind: &NodeKind, opts: &BuildOptions) -> Result<Option<Prim>, BuildError> {
    Ok(match kind {
        NodeKind::Sphere { radius, center } => {
            (*radius >= EPS).then(|| Prim::Sphere(sphere::Sphere::new(*center, *radius)))
        }
        NodeKind::Box { corner1, corner2 } => {
            Some(Prim::Box(boxes::BoxShape::new(*corner1, *corner2)))
        }
        NodeKind::Torus {
            major,
            minor,
            center,
            axis,
        } => torus::Torus::new(*major, *minor, *center, *axis).map(|t| Prim::Torus(Box::new(t))),
        NodeKind::Blob(b) => {
            blob::Blob::new(b.threshold, &b.balls).map(|b| Prim::Blob(Box::new(b)))
        }
        NodeKind::Cylinder { radius, base, top } => {
            cylinder::Cylinder::new(*radius, *base, *top).map(|c| Prim::Cylinder(Box::new(c)))
        }
        NodeKind::Cone {
            base_radius,
            base,
            top_radius,
            top,
        } => {
            cone::Cone::new(*base_radius, *base, *top_radius, *top).map(|c| Prim::Cone(Box::new(c)))
        }
        NodeKind::Disc {
            radius,
            center,
            normal,
        } => {
            let mut n = *normal;
            (*radius >= EPS && normalize(&mut n) != 0.0)
                .then(|| Prim::Disc(disc::Disc::new(*center, *radius, *normal)))
        }
        NodeKind::Plane { point, normal } => {
            let mut n = *normal;
            (normalize(&mut n) != 0.0).then(|| Prim::Plane(plane::Plane::new(*point, *normal)))
        }
        NodeKind::Triangle(t) => {
            triangle::Triangle::new(t.points(), t.normals(), t.uvs(), opts.flip)
                .map(|t| Prim::Triangle(Box::new(t)))
        }
        NodeKind::Poly(v) => {
            polygon::Polygon::new(v, opts.flip).map(|p| Prim::Polygon(Box::new(p)))
        }
        NodeKind::Heightfield(h) => {
            let p = resolved(&h.file, "height field")?;
            let field = crate::proc::heightfield::read(&p)
                .map_err(|e| BuildError(format!("height field `{}`: {e}", h.file.written)))?;
            Some(Prim::Heightfield(Box::new(heightfield::Heightfield::new(
                &field,
            ))))
        }
        NodeKind::Aggregate(_) | NodeKind::Instance { .. } => None,
    })
}

/// Builds the render scene. `rng` is the run's stream right after
/// seeding: the noise tables take its first 4095 draws.
pub fn build(scene: &Scene, opts: &BuildOptions, rng: &mut Drand48) -> Result<World, BuildError> {
    let noise = Noise::new(rng);
    let surfaces: Vec<Surf> = scene.surfaces.iter().map(Surf::from_scene).collect();
    let mut files = Files::for_scene(scene);
    let mut nodes: Vec<RNode> = Vec::with_capacity(scene.nodes.len() + 1);
    let mut anim_slots = 0u32;
    let mut has_csg = false;
    let mut gloss = false;
    for n in &scene.nodes {
        let kind = match &n.kind {
            NodeKind::Aggregate(a) => match a.kind {
                AggregateKind::Union | AggregateKind::Intersect | AggregateKind::Difference => {
                    has_csg = true;
                    let op = match a.kind {
                        AggregateKind::Union => CsgOp::Union,
                        AggregateKind::Intersect => CsgOp::Intersect,
                        _ => CsgOp::Difference,
                    };
                    if a.children.len() != 2 {
                        return Err(BuildError("CSG object without exactly two operands".into()));
                    }
                    Kind::Csg(op, [a.children[0].0, a.children[1].0])
                }
                // Filled in below, once boxes are known.
                _ => Kind::Agg(Box::default()),
            },
            NodeKind::Instance { object } => Kind::Instance(scene.object(*object).root.0),
            k => match prim(k, opts)? {
                Some(p) => Kind::Prim(p),
                None => Kind::Empty,
            },
        };
        let mut textures = Vec::with_capacity(n.textures.len());
        for t in n.textures.iter() {
            gloss |= matches!(t.kind, TextureKind::Gloss { .. });
            textures.push(texture(t, scene, &surfaces, &mut files)?);
        }
        let xf = if n.transforms.is_empty() {
            NodeXf::None
        } else if n.transforms.iter().any(|t| t.is_animated()) {
            anim_slots += 1;
            NodeXf::Animated {
                slot: anim_slots - 1,
                elems: elements(&n.transforms, &scene.exprs),
            }
        } else {
            match elements(&n.transforms, &scene.exprs).first() {
                Some(Elem::Static(x)) => NodeXf::Static(*x),
                _ => NodeXf::None,
            }
        };
        // The reference's step-1 box test (EXACT.md §4.1): where a BVH
        // leaf reaches the node it has just tested the same box; CSG
        // operands, instanced objects and small lists rely on it.
        let bound_test = matches!(&kind, Kind::Prim(p) if p.bound_tested());
        let plain = matches!(kind, Kind::Prim(_)) && matches!(xf, NodeXf::None);
        nodes.push(RNode {
            kind,
            surface: n.surface.surface().map(|s| s.0),
            xf,
            textures: textures.into_boxed_slice(),
            bounds: None,
            leaky: false,
            bound_test,
            plain,
        });
    }
    // Surfaces of stripe/checker/blotch textures may use gloss only via
    // textures, which are node-bound: covered above.
    let root = nodes.len() as u32;
    nodes.push(RNode {
        kind: Kind::Agg(Box::default()),
        surface: None,
        xf: NodeXf::None,
        textures: Box::default(),
        bounds: None,
        leaky: false,
        bound_test: false,
        plain: false,
    });
    let lights = build_lights(&scene.lights).map_err(BuildError)?;
    let dynamic_draws = gloss
        || lights.iter().any(|l| match l.kind {
            LightKind::AreaCell { .. } => true,
            LightKind::Extended { .. } => !l.noshadow,
            _ => false,
        });
    let opaque = scene.surfaces.iter().all(|s| s.transp < EPS)
        && !scene.nodes.iter().any(|n| {
            n.textures.iter().any(|t| match &t.kind {
                TextureKind::Cloud { .. } | TextureKind::Sky { .. } => true,
                TextureKind::Image(i) => {
                    matches!(i.component, crate::scene::texture::ImageComponent::Transp)
                }
                _ => false,
            })
        });
    let opts_s = &scene.options;
    let atm = &scene.atmosphere.value;
    let mut world = World {
        nodes,
        root,
        surfaces,
        default_surface: Surf::from_scene(&scene.surfaces[0]),
        lights,
        ambient: rgb(scene.ambient.value),
        effects: atm.effects.iter().rev().map(Atmos::from_scene).collect(),
        air_index: atm.index,
        background: rgb(opts_s.background.value),
        noise,
        exprs: scene.exprs.clone(),
        has_csg,
        anim_slots: anim_slots as usize,
        dynamic_draws,
        opaque,
        anim_nodes: Vec::new(),
        members: Vec::new(),
    };
    let mut slots = vec![0u32; anim_slots as usize];
    for (i, n) in world.nodes.iter().enumerate() {
        if let NodeXf::Animated { slot, .. } = n.xf {
            slots[slot as usize] = i as u32;
        }
    }
    world.anim_nodes = slots;
    let depth = max_depth(scene);
    if depth + 2 > super::accel::MAX_PATH {
        return Err(BuildError(format!(
            "objects nested {depth} levels deep: at most {} are supported",
            super::accel::MAX_PATH - 2
        )));
    }
    // Children lists (by model node), World last.
    let mut children: Vec<Option<(AggregateKind, Vec<u32>)>> = scene
        .nodes
        .iter()
        .map(|n| match &n.kind {
            NodeKind::Aggregate(a) if !a.kind.is_csg() => {
                Some((a.kind, a.children.iter().map(|c| c.0).collect()))
            }
            _ => None,
        })
        .collect();
    children.push(Some((
        AggregateKind::List,
        scene.world.iter().map(|c| c.0).collect(),
    )));
    world.members = children;
    Ok(world)
}

fn max_depth(scene: &Scene) -> usize {
    let mut m = 0;
    scene.walk(|_, _, d| m = m.max(d + 1));
    m
}

/// What the frame set-up needs to know.
pub struct FrameTimes {
    pub framestart: f64,
    pub shutter: f64,
    /// Samples per pixel, N = n².
    pub nsamples: usize,
    pub frame: f64,
}

struct Setup<'a> {
    done: Vec<bool>,
    rng: &'a mut Drand48,
    times: &'a FrameTimes,
    anim: Vec<AnimState>,
}

/// Per frame, before the first eye sample: recomputes the boxes (animated
/// nodes from their trial times, with their draws), classifies aggregate
/// members and builds the BVHs. Returns the resolved transforms the
/// animated nodes are left with (those of the last trial), each with the
/// stored time `prev_times[slot]` (0 before the first ray of the run).
pub fn setup_frame(
    w: &mut World,
    times: &FrameTimes,
    rng: &mut Drand48,
    prev_times: &[f64],
    first: bool,
) -> Vec<AnimState> {
    if !first && w.anim_slots == 0 {
        return Vec::new();
    }
    let n = w.nodes.len();
    let mut s = Setup {
        done: vec![false; n],
        rng,
        times,
        anim: (0..w.anim_slots)
            .map(|i| AnimState {
                time: prev_times.get(i).copied().unwrap_or(0.0),
                elems: Vec::new(),
                total: Xform::IDENTITY,
            })
            .collect(),
    };
    let root = w.root;
    node_bounds(w, root, &mut s);
    s.anim
}

fn enlarge_xf(own: Option<Bounds>, elems: &[Xform]) -> Option<Bounds> {
    let mut b = own?;
    b.enlarge(EPS);
    for e in elems {
        b = b.xform(&e.fwd);
    }
    b.enlarge(EPS);
    Some(b)
}

fn node_bounds(w: &mut World, id: u32, s: &mut Setup) -> Option<Bounds> {
    let i = id as usize;
    if s.done[i] {
        return w.nodes[i].bounds;
    }
    let xf = w.nodes[i].xf.clone();
    let (bounds, own_leaky) = match &xf {
        NodeXf::Animated { slot, elems } => {
            let t = s.times;
            let nn = t.nsamples;
            let step = t.shutter / nn as f64;
            let sub = step / 10.0;
            let mut acc: Option<Bounds> = None;
            let mut own: Option<Option<Bounds>> = None;
            let mut leaky = false;
            let mut trial = |w: &mut World, s: &mut Setup, time: f64, acc: &mut Option<Bounds>| {
                if own.is_none() {
                    let (o, l) = own_bounds(w, id, s);
                    own = Some(o);
                    leaky = l;
                }
                let mut st = AnimState {
                    time: 0.0,
                    elems: Vec::new(),
                    total: Xform::IDENTITY,
                };
                st.resolve(elems, w, time, t.frame);
                if let Some(b) = enlarge_xf(own.flatten(), &st.elems) {
                    match acc {
                        Some(a) => a.union(&b),
                        None => *acc = Some(b),
                    }
                }
                let keep = s.anim[*slot as usize].time;
                s.anim[*slot as usize] = AnimState { time: keep, ..st };
            };
            let mut slot_start = t.framestart;
            for _ in 0..nn {
                let mut b = slot_start;
                for _ in 0..10 {
                    let r = s.rng.next();
                    trial(w, s, b + sub * r, &mut acc);
                    b += sub;
                }
                slot_start += step;
            }
            trial(w, s, t.framestart, &mut acc);
            trial(w, s, t.framestart + t.shutter, &mut acc);
            let kind_bound_tested = matches!(&w.nodes[i].kind, Kind::Prim(p) if p.bound_tested());
            let leaky = acc.is_some() && (leaky || !kind_bound_tested);
            (acc, leaky)
        }
        NodeXf::Static(x) => {
            let (own, leaky) = own_bounds(w, id, s);
            (enlarge_xf(own, std::slice::from_ref(x)), leaky)
        }
        NodeXf::None => {
            let (own, leaky) = own_bounds(w, id, s);
            (enlarge_xf(own, &[]), leaky)
        }
    };
    let node = &mut w.nodes[i];
    node.bounds = bounds;
    node.leaky = own_leaky && bounds.is_some();
    s.done[i] = true;
    bounds
}

/// The box of a node in its own frame, and whether its hits can lie
/// outside it.
fn own_bounds(w: &mut World, id: u32, s: &mut Setup) -> (Option<Bounds>, bool) {
    let i = id as usize;
    match &w.nodes[i].kind {
        Kind::Prim(p) => (p.bounds(), false),
        Kind::Empty => (None, false),
        Kind::Instance(t) => {
            let t = *t;
            let b = node_bounds(w, t, s);
            (b, w.nodes[t as usize].leaky)
        }
        Kind::Csg(op, [a, b]) => {
            let (op, a, b) = (*op, *a, *b);
            let ba = node_bounds(w, a, s);
            let bb = node_bounds(w, b, s);
            let odd = ba.is_none()
                || bb.is_none()
                || w.nodes[a as usize].leaky
                || w.nodes[b as usize].leaky;
            let r = match op {
                CsgOp::Union => match (ba, bb) {
                    (Some(mut x), Some(y)) => {
                        x.union(&y);
                        Some(x)
                    }
                    (x, y) => x.or(y),
                },
                CsgOp::Intersect => match (ba, bb) {
                    (Some(x), Some(y)) => Some(Bounds {
                        lo: x.lo.max(y.lo),
                        hi: x.hi.min(y.hi),
                    }),
                    (x, y) => x.or(y),
                },
                CsgOp::Difference => ba,
            };
            (r, odd)
        }
        Kind::Agg(_) => {
            let Some((kind, members)) = w.members[i].clone() else {
                return (None, false);
            };
            let mut unb = Vec::new();
            let mut bnd: Vec<(u32, Bounds, bool)> = Vec::new();
            for &m in &members {
                if matches!(w.nodes[m as usize].kind, Kind::Empty) {
                    continue;
                }
                match node_bounds(w, m, s) {
                    None => unb.push(m),
                    Some(b) => bnd.push((m, b, w.nodes[m as usize].leaky)),
                }
            }
            // Bounded members in test order: reverse of writing for lists
            // (objects are prepended), writing order in grids.
            if !matches!(kind, AggregateKind::Grid { .. }) {
                bnd.reverse();
            }
            let mut agg = Agg::default();
            let mut key = 0u32;
            for m in &unb {
                agg.unbounded.push((*m, key));
                key += 1;
            }
            let mut bounds: Option<Bounds> = None;
            for (m, b, leaky) in &bnd {
                match &mut bounds {
                    Some(x) => x.union(b),
                    None => bounds = Some(*b),
                }
                if *leaky {
                    agg.leaky.push((*m, key));
                } else {
                    agg.bounded.push((*m, key));
                    agg.boxes.push(*b);
                }
                key += 1;
            }
            if agg.bounded.len() > BVH_MIN {
                // Members in leaf order: a leaf's members are contiguous
                // (their keys keep the reference's test order for ties).
                let bvh = Bvh::build(&agg.boxes);
                agg.bounded = bvh.leaf_order(&agg.bounded);
                agg.boxes = bvh.leaf_order(&agg.boxes);
                agg.bvh = Some(bvh);
            }
            for &(m, _) in &agg.bounded {
                let node = &w.nodes[m as usize];
                let fast = match &node.kind {
                    Kind::Prim(Prim::Triangle(t)) if node.plain => {
                        agg.tris.push(t.test_data());
                        Fast::Triangle(agg.tris.len() as u32 - 1)
                    }
                    Kind::Prim(Prim::Polygon(p)) if node.plain => {
                        agg.polys.push(p.test_data());
                        Fast::Polygon(agg.polys.len() as u32 - 1)
                    }
                    Kind::Prim(Prim::Sphere(sp)) if node.plain => {
                        agg.spheres.push(sp.clone());
                        Fast::Sphere(agg.spheres.len() as u32 - 1)
                    }
                    _ => Fast::Node,
                };
                agg.fast.push(fast);
            }
            agg.bounds = bounds;
            let leaky = !agg.unbounded.is_empty() && bounds.is_some();
            w.nodes[i].kind = Kind::Agg(Box::new(agg));
            (bounds, leaky)
        }
    }
}
