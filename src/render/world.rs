//! The render-ready scene: nodes with their reference boxes, surfaces,
//! lights, atmosphere (built by [`super::build`]).

use glam::DVec3;

use super::accel::bvh::Bvh;
use super::light::Light;
use super::material::Surf;
use super::math::*;
use super::shapes::polygon::PolyTest;
use super::shapes::sphere::Sphere;
use super::shapes::triangle::TriTest;
use super::shapes::Prim;
use super::texture::noise::Noise;
use super::texture::{Elem, Tex};
use crate::scene::{Effect, ExprArena};

/// A node's transform list.
#[derive(Clone, Debug)]
pub enum NodeXf {
    None,
    /// One merged static element.
    Static(Xform),
    /// Elements in written order; `slot` indexes the per-thread cache of
    /// resolved transforms.
    Animated {
        slot: u32,
        elems: Vec<Elem>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsgOp {
    Union,
    Intersect,
    Difference,
}

/// A list, grid or the World: members in the reference's test order,
/// split by how they are reached (EXACT.md §4.1, §7.14, §7.15).
#[derive(Clone, Debug, Default)]
pub struct Agg {
    /// Box of the bounded members (own frame, the reference's box).
    pub bounds: Option<Bounds>,
    /// (node, order key): tested first, always.
    pub unbounded: Vec<(u32, u32)>,
    /// Bounded members that can hit outside their own box (they hold
    /// unbounded members): tested whenever this aggregate's box is met.
    pub leaky: Vec<(u32, u32)>,
    /// The other bounded members (culled by their boxes); in the BVH's
    /// leaf order when there is one.
    pub bounded: Vec<(u32, u32)>,
    /// Over `bounded` when it is large.
    pub bvh: Option<Bvh>,
    /// Boxes of `bounded`, for the BVH leaves and small lists.
    pub boxes: Vec<Bounds>,
    /// How each member of `bounded` is tested: plain triangles and
    /// polygons from packed data stored here in the same order (a leaf's
    /// are contiguous), the rest through their nodes.
    pub fast: Vec<Fast>,
    pub tris: Vec<TriTest>,
    pub polys: Vec<PolyTest>,
    pub spheres: Vec<Sphere>,
}

/// The test of a bounded member (see [`Agg::fast`]).
#[derive(Clone, Copy, Debug)]
pub enum Fast {
    /// Through the node (`World::intersect_node`).
    Node,
    /// A plain triangle: `Agg::tris[i]`.
    Triangle(u32),
    /// A plain polygon: `Agg::polys[i]`, then the polygon's winding test.
    Polygon(u32),
    /// A plain sphere: `Agg::spheres[i]` (its node's own data, copied so
    /// that a leaf's spheres are side by side in memory).
    Sphere(u32),
}

#[derive(Clone, Debug)]
pub enum Kind {
    Prim(Prim),
    Agg(Box<Agg>),
    Csg(CsgOp, [u32; 2]),
    Instance(u32),
    /// Dropped at render time (never hit).
    Empty,
}

#[derive(Clone, Debug)]
pub struct RNode {
    pub kind: Kind,
    pub surface: Option<u32>,
    pub xf: NodeXf,
    pub textures: Box<[Tex]>,
    /// The reference's box in the parent frame (`None` = unbounded).
    pub bounds: Option<Bounds>,
    /// Hits may lie outside `bounds` (see [`Agg::leaky`]).
    pub leaky: bool,
    /// A primitive of a kind the reference bounds-tests before its own
    /// test (EXACT.md §4.1 step 1). For animated ones the box (from trial
    /// times) may be too small, so the test also decides hits.
    pub bound_test: bool,
    /// A primitive without transforms: tested inline by aggregates.
    pub plain: bool,
}

impl RNode {
    pub fn is_animated(&self) -> bool {
        matches!(self.xf, NodeXf::Animated { .. })
    }
    pub fn has_xf(&self) -> bool {
        !matches!(self.xf, NodeXf::None)
    }
    pub fn is_csg(&self) -> bool {
        matches!(self.kind, Kind::Csg(..))
    }
}

/// An atmospheric effect, with precomputed constants.
#[derive(Clone, Debug)]
pub enum Atmos {
    Fog {
        color: Rgb,
        thin: Rgb,
    },
    Mist {
        color: Rgb,
        thin: Rgb,
        zero: f64,
        k: f64,
    },
    Fogdeck {
        alt: f64,
        offset: f64,
        scale: DVec3,
        chaoscale: f64,
        octaves: i32,
        color: Rgb,
        thin: Rgb,
    },
}

impl Atmos {
    pub fn from_scene(e: &Effect) -> Atmos {
        use crate::scene::EffectKind as E;
        match &e.kind {
            E::Fog { color, thinness } => Atmos::Fog {
                color: rgb(*color),
                thin: rgb(*thinness),
            },
            E::Mist {
                color,
                thinness,
                zero,
                scale,
            } => Atmos::Mist {
                color: rgb(*color),
                thin: rgb(*thinness),
                zero: *zero,
                k: 1.0 / scale,
            },
            E::Fogdeck {
                altitude,
                offset,
                scale,
                chaoscale,
                octaves,
                color,
                thinness,
            } => Atmos::Fogdeck {
                alt: *altitude,
                offset: *offset,
                scale: *scale,
                chaoscale: *chaoscale,
                octaves: *octaves,
                color: rgb(*color),
                thin: rgb(*thinness),
            },
        }
    }
}

/// The whole render scene.
pub struct World {
    pub nodes: Vec<RNode>,
    /// The World list node.
    pub root: u32,
    pub surfaces: Vec<Surf>,
    pub default_surface: Surf,
    pub lights: Vec<Light>,
    pub ambient: Rgb,
    /// In application order (reverse of writing).
    pub effects: Vec<Atmos>,
    pub air_index: f64,
    pub background: Rgb,
    pub noise: Noise,
    pub exprs: ExprArena,
    pub has_csg: bool,
    /// Number of animated nodes (cache slots).
    pub anim_slots: usize,
    /// Draws happen while tracing (gloss, area lights, extended lights):
    /// the stream position of a pixel depends on what earlier rays hit.
    pub dynamic_draws: bool,
    /// No surface is transparent and no texture can make one so: every
    /// shadow-ray hit blocks.
    pub opaque: bool,
    /// Node ids of animated nodes by slot, in depth-first member order.
    pub anim_nodes: Vec<u32>,
    /// Members of every list/grid node, by node id (kind, children in
    /// written order); the World's last.
    pub members: Vec<Option<(crate::scene::AggregateKind, Vec<u32>)>>,
}

impl World {
    /// Whether a shadow-cache hit can answer "blocked" where the full
    /// search would not, so that the image depends on what the cache
    /// holds when a row starts and rows cannot be rendered apart, each
    /// from an empty cache. Two cases:
    /// * a plane clipped by its aggregate's box in the full search, tested
    ///   whole from the cache;
    /// * with shadow transparency, an object the cache holds whole (the
    ///   outermost CSG object on the occluder's path, or with motion blur
    ///   an animated node, EXACT.md §5.8.6) made of opaque parts (which
    ///   fill the cache) and transparent ones: its test blocks on any hit,
    ///   a transparent part's too, where the full search walks through.
    pub fn cache_state_shows(&self, motion: bool, shadow_transp: bool) -> bool {
        self.clips_a_plane() || (shadow_transp && self.caches_mixed_parts(motion))
    }

    /// Whether a plane is clipped: an aggregate (not World) has unbounded
    /// members and a box, which clips them in the full search (EXACT.md
    /// §4.1), while a cached plane is tested whole and blocks beyond that
    /// box. Read from the members' classification of the frame's setup
    /// ([`super::build::setup_frame`]); it does not change between frames.
    fn clips_a_plane(&self) -> bool {
        self.nodes.iter().enumerate().any(|(id, node)| {
            id as u32 != self.root
                && matches!(&node.kind, Kind::Agg(a) if !a.unbounded.is_empty() && a.bounds.is_some())
        })
    }

    /// Whether the cache can hold an object of transparent and opaque
    /// parts whole (see [`World::cache_state_shows`]).
    fn caches_mixed_parts(&self, motion: bool) -> bool {
        let roots = self
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| (self.has_csg && n.is_csg()) || (motion && n.is_animated()));
        let mut seen = std::collections::HashSet::new();
        for (id, node) in roots {
            // Surfaces bound above the root are not known here: a part
            // without one inside may be opaque (the default surface) or,
            // if any surface is, transparent.
            let above = match node.surface {
                Some(s) => Inherited::Surface(s),
                None => Inherited::Unknown,
            };
            let mut own = Parts::default();
            self.scan_parts(id as u32, above, &mut seen, &mut own);
            if own.opaque && own.transparent {
                return true;
            }
        }
        false
    }

    /// Walks the subtree of `id` (members, CSG operands, instanced
    /// objects), noting whether its primitives' surfaces are opaque or
    /// transparent. `seen` keeps (node, inherited surface) pairs already
    /// walked: an object instanced many times is walked once.
    fn scan_parts(
        &self,
        id: u32,
        inherited: Inherited,
        seen: &mut std::collections::HashSet<(u32, Inherited)>,
        parts: &mut Parts,
    ) {
        if (parts.opaque && parts.transparent) || !seen.insert((id, inherited)) {
            return;
        }
        let node = &self.nodes[id as usize];
        let inherited = node.surface.map_or(inherited, Inherited::Surface);
        match &node.kind {
            Kind::Prim(_) => match inherited {
                Inherited::Surface(s) => {
                    if self.surfaces[s as usize].transp < EPS {
                        parts.opaque = true;
                    } else {
                        parts.transparent = true;
                    }
                }
                Inherited::Unknown => {
                    parts.opaque = true;
                    parts.transparent |= !self.opaque;
                }
            },
            Kind::Csg(_, ab) => {
                for &c in ab {
                    self.scan_parts(c, inherited, seen, parts);
                }
            }
            Kind::Instance(t) => self.scan_parts(*t, inherited, seen, parts),
            Kind::Agg(_) => {
                if let Some((_, members)) = &self.members[id as usize] {
                    for &m in members {
                        self.scan_parts(m, inherited, seen, parts);
                    }
                }
            }
            Kind::Empty => {}
        }
    }
}

/// The surface a part gets from above, as far as a subtree walk knows.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Inherited {
    Surface(u32),
    /// From above the walk's root: not known.
    Unknown,
}

/// What a subtree's primitives are made of.
#[derive(Default)]
struct Parts {
    opaque: bool,
    transparent: bool,
}
