//! `rayshade info`: what a scene holds, counted without rendering or
//! exporting it (docs/info.md). [`SceneInfo`] is the stable JSON schema
//! of `info --format json` (its field `schema` is [`SCHEMA_VERSION`]).
//!
//! Counts come in two kinds: *defined* (each node of the scene model
//! once, however often it is instanced) and *instanced* (instances
//! expanded: what the renderer and an OBJ export see). The instanced
//! figures are the defined ones of the World and of each named object,
//! weighted by how often each is reached ([`reach`]), so a million
//! instances cost no walk of a million subtrees.

use std::collections::BTreeMap;

use glam::DVec3;
use serde::Serialize;

use crate::lint::context::Uses;
use crate::proc::bounds::world_bounds;
use crate::proc::count::TriangleCount;
use crate::render::footprint::{self, Footprint};
use crate::scene::{NodeId, NodeKind, Scene, SurfaceOrigin};

/// The version of the JSON schema; raised when a field changes meaning or
/// goes away (new fields may be added within a version).
pub const SCHEMA_VERSION: u32 = 1;

/// Everything `info` reports about a scene.
#[derive(Clone, Debug, Serialize)]
pub struct SceneInfo {
    pub schema: u32,
    /// The input file as named on the command line.
    pub file: String,
    /// Its format: `ray`, `obj`, `gltf`, `glb` or `nff`.
    pub format: String,
    /// Primitives by kind (`sphere`, `triangle`, `poly` …), sorted by kind.
    pub primitives: BTreeMap<String, Count>,
    /// `list`, `grid`, `union`, `intersect`, `difference`.
    pub aggregates: BTreeMap<String, Count>,
    /// CSG nodes (`union` + `intersect` + `difference`).
    pub csg: Count,
    /// `object NAME` references.
    pub instances: Count,
    /// Textures by kind (`checker`, `image` …), over the nodes that hold
    /// them.
    pub textures: BTreeMap<String, Count>,
    /// Totals of the above (primitives, aggregates, instances, textures).
    pub totals: Totals,
    /// Named objects in definition order.
    pub objects: Vec<ObjectInfo>,
    pub surfaces: SurfacesInfo,
    pub lights: Vec<LightInfo>,
    pub camera: CameraInfo,
    pub image: ImageInfo,
    /// World bounds of the bounded geometry (`null` when there is none).
    pub bounds: Option<BoundsInfo>,
    pub triangles: TrianglesInfo,
    pub memory: MemoryInfo,
}

/// A figure defined once per node, and with instances expanded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Count {
    pub defined: u64,
    pub instanced: u64,
}

impl Count {
    fn add(&mut self, reach: u64) {
        self.defined += 1;
        self.instanced = self.instanced.saturating_add(reach);
    }

    fn sum<'a>(counts: impl IntoIterator<Item = &'a Count>) -> Count {
        counts.into_iter().fold(Count::default(), |a, c| Count {
            defined: a.defined + c.defined,
            instanced: a.instanced.saturating_add(c.instanced),
        })
    }
}

#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Totals {
    pub primitives: Count,
    pub aggregates: Count,
    pub instances: Count,
    pub textures: Count,
}

#[derive(Clone, Debug, Serialize)]
pub struct ObjectInfo {
    pub name: String,
    /// `object NAME` nodes that refer to this definition.
    pub references: u64,
    /// How often it appears in the World with instances expanded.
    pub instances: u64,
    /// Primitives in one instance (nested instances expanded).
    pub primitives: u64,
    /// 1-based line of the definition in its file.
    pub line: u32,
    pub file: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct SurfacesInfo {
    /// Every surface but the built-in default: named and inline ones.
    pub total: u64,
    /// Surfaces defined with a name, in definition order.
    pub named: Vec<SurfaceInfo>,
    /// Inline surfaces (`sphere ambient .1 …`, a mesh's materials without
    /// a name).
    pub inline: u64,
    pub unused: u64,
}

#[derive(Clone, Debug, Serialize)]
pub struct SurfaceInfo {
    pub name: String,
    /// Bound to a node, used by a texture or copied by another surface.
    pub used: bool,
    pub diffuse: [f64; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct LightInfo {
    /// `point`, `directional`, `extended`, `spot` or `area`.
    pub kind: String,
    pub color: [f64; 3],
    pub noshadow: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct CameraInfo {
    pub eye: [f64; 3],
    pub look: [f64; 3],
    pub up: [f64; 3],
    /// Horizontal field of view, degrees.
    pub fov: f64,
    /// Vertical field of view when written, degrees.
    pub vfov: Option<f64>,
    pub aperture: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ImageInfo {
    pub width: i32,
    pub height: i32,
    pub samples: i32,
    pub maxdepth: i32,
    /// `outfile` as written, if any.
    pub outfile: Option<String>,
    pub frames: i32,
    pub background: [f64; 3],
    pub ambient: [f64; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct BoundsInfo {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub size: [f64; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct TrianglesInfo {
    /// Triangles an export at `tolerance` writes, instances expanded
    /// (`convert`'s `triangles`; what an OBJ or STL file holds).
    pub count: u64,
    /// Primitives the export would leave out (over the cap, unreadable
    /// height fields, blobs without surface), instances expanded.
    pub left_out: u64,
    /// CSG nodes whose result was computed to count it.
    pub csg_evaluated: u64,
    /// The tolerance, as `convert --tolerance` takes it.
    pub tolerance: String,
    /// The angle limit, degrees.
    pub angle: f64,
}

/// [`Footprint`] and the figure it adds up to.
#[derive(Clone, Debug, Serialize)]
pub struct MemoryInfo {
    /// Estimated bytes of the renderer's scene while it renders
    /// (docs/info.md, "Memory").
    pub tracer_bytes: u64,
    /// Estimated highest point, while the largest BVH is built.
    pub peak_bytes: u64,
    pub parts: Footprint,
}

/// How often each named object is reached from the World with instances
/// expanded, and the owner of each node: the World (`None`) or the named
/// object whose definition holds it (not crossing instances). Objects
/// refer only to objects defined before them, so the uses of an object
/// are known once every later one's are: they are summed from the last
/// definition back.
pub fn reach(scene: &Scene) -> (Vec<u64>, Vec<Option<Option<u32>>>) {
    // owner[n]: Some(None) the World, Some(Some(o)) object o, None not
    // reachable from either.
    let mut owner: Vec<Option<Option<u32>>> = vec![None; scene.nodes.len()];
    let mark = |roots: &[NodeId], who: Option<u32>, owner: &mut Vec<Option<Option<u32>>>| {
        let mut stack: Vec<NodeId> = roots.to_vec();
        while let Some(id) = stack.pop() {
            let slot = &mut owner[id.0 as usize];
            if slot.is_some() {
                continue;
            }
            *slot = Some(who);
            if let NodeKind::Aggregate(a) = &scene.node(id).kind {
                stack.extend(a.children.iter().copied());
            }
        }
    };
    mark(&scene.world, None, &mut owner);
    for (i, o) in scene.objects.iter().enumerate() {
        mark(&[o.root], Some(i as u32), &mut owner);
    }
    // Instance nodes by the object holding them.
    let mut refs_in: Vec<Vec<u32>> = vec![Vec::new(); scene.objects.len() + 1];
    for (i, node) in scene.nodes.iter().enumerate() {
        if let (NodeKind::Instance { object }, Some(who)) = (&node.kind, owner[i]) {
            let slot = who.map_or(scene.objects.len(), |o| o as usize);
            refs_in[slot].push(object.0);
        }
    }
    let mut uses = vec![0u64; scene.objects.len()];
    for target in refs_in[scene.objects.len()].iter() {
        uses[*target as usize] = uses[*target as usize].saturating_add(1);
    }
    for o in (0..scene.objects.len()).rev() {
        let times = uses[o];
        if times == 0 {
            continue;
        }
        for &target in &refs_in[o] {
            let t = target as usize;
            uses[t] = uses[t].saturating_add(times);
        }
    }
    (uses, owner)
}

impl SceneInfo {
    /// Sets the triangles, counted by [`crate::converters::count_triangles`]
    /// (separately: the two can be gathered at the same time).
    pub fn set_triangles(&mut self, t: TriangleCount) {
        self.triangles.count = t.triangles;
        self.triangles.left_out = t.left_out;
        self.triangles.csg_evaluated = t.csg_evaluated;
    }
}

/// Gathers [`SceneInfo`], with no triangles yet
/// ([`SceneInfo::set_triangles`]) at `tolerance` (as written, and the
/// angle).
pub fn scene_info(scene: &Scene, file: &str, format: &str, tolerance: (&str, f64)) -> SceneInfo {
    // Bounds and memory on one thread, the counts on another: each is a
    // pass over the whole arena.
    let ((b, parts), (uses, owner)) = rayon::join(
        || {
            let time = scene.animation.starttime.value;
            (
                world_bounds(scene, time, 0.0, crate::limits::MAX_EXPORT_NODES),
                footprint::estimate(scene),
            )
        },
        || reach(scene),
    );
    let reach_of = |i: usize| match owner[i] {
        Some(None) => 1,
        Some(Some(o)) => uses[o as usize],
        None => 0,
    };
    let mut primitives: BTreeMap<&'static str, Count> = BTreeMap::new();
    let mut aggregates: BTreeMap<&'static str, Count> = BTreeMap::new();
    let mut textures: BTreeMap<&'static str, Count> = BTreeMap::new();
    let mut instances = Count::default();
    let mut csg = Count::default();
    // Primitives in one instance of each object, without nested instances.
    let mut own_primitives = vec![0u64; scene.objects.len()];
    let mut nested: Vec<Vec<u32>> = vec![Vec::new(); scene.objects.len()];
    // `object NAME` nodes naming each definition, reachable or not.
    let mut references = vec![0u64; scene.objects.len()];
    for (i, node) in scene.nodes.iter().enumerate() {
        let r = reach_of(i);
        for t in node.textures.iter() {
            textures.entry(t.kind.name()).or_default().add(r);
        }
        match &node.kind {
            NodeKind::Aggregate(a) => {
                aggregates.entry(a.kind.keyword()).or_default().add(r);
                if a.kind.is_csg() {
                    csg.add(r);
                }
            }
            NodeKind::Instance { object } => {
                instances.add(r);
                references[object.0 as usize] += 1;
                if let Some(Some(o)) = owner[i] {
                    nested[o as usize].push(object.0);
                }
            }
            kind => {
                primitives.entry(kind.name()).or_default().add(r);
                if let Some(Some(o)) = owner[i] {
                    own_primitives[o as usize] += 1;
                }
            }
        }
    }
    // Objects refer only to earlier ones: their totals are known first.
    let mut per_instance = vec![0u64; scene.objects.len()];
    for o in 0..scene.objects.len() {
        let inner: u64 = nested[o]
            .iter()
            .map(|&t| per_instance[t as usize])
            .fold(0u64, u64::saturating_add);
        per_instance[o] = own_primitives[o].saturating_add(inner);
    }
    let map = &scene.source.map;
    let objects = scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let at = map.resolve(o.name_span).map(|r| map.position(r.span));
            ObjectInfo {
                name: o.name.to_string(),
                references: references[i],
                instances: uses[i],
                primitives: per_instance[i],
                line: at.as_ref().map_or(0, |p| p.line),
                file: at.map_or_else(String::new, |p| p.name.to_string()),
            }
        })
        .collect();
    let totals = Totals {
        primitives: Count::sum(primitives.values()),
        aggregates: Count::sum(aggregates.values()),
        instances,
        textures: Count::sum(textures.values()),
    };
    let bounds = (!b.is_empty()).then(|| BoundsInfo {
        min: b.min.to_array(),
        max: b.max.to_array(),
        size: b.size().to_array(),
    });
    let owned = |m: BTreeMap<&'static str, Count>| -> BTreeMap<String, Count> {
        m.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    };
    let (primitives, aggregates, textures) =
        (owned(primitives), owned(aggregates), owned(textures));
    SceneInfo {
        schema: SCHEMA_VERSION,
        file: file.to_string(),
        format: format.to_string(),
        primitives,
        aggregates,
        csg,
        instances,
        textures,
        totals,
        objects,
        surfaces: surfaces(scene),
        lights: scene
            .lights
            .iter()
            .map(|l| LightInfo {
                kind: l.kind.name().to_string(),
                color: l.color.to_array(),
                noshadow: l.noshadow,
            })
            .collect(),
        camera: CameraInfo {
            eye: scene.camera.eye.value.to_array(),
            look: scene.camera.look.value.to_array(),
            up: scene.camera.up.value.to_array(),
            fov: scene.camera.fov.value.horizontal,
            vfov: scene.camera.fov.value.vertical,
            aperture: scene.camera.aperture.value,
        },
        image: ImageInfo {
            width: scene.options.screen.value.x,
            height: scene.options.screen.value.y,
            samples: scene.options.samples.value,
            maxdepth: scene.options.maxdepth.value,
            outfile: scene
                .options
                .outfile
                .value
                .as_ref()
                .map(|f| f.written.to_string()),
            frames: scene.animation.frames.value,
            background: scene.options.background.value.to_array(),
            ambient: scene.ambient.value.to_array(),
        },
        bounds,
        triangles: TrianglesInfo {
            count: 0,
            left_out: 0,
            csg_evaluated: 0,
            tolerance: tolerance.0.to_string(),
            angle: tolerance.1,
        },
        memory: MemoryInfo {
            tracer_bytes: parts.total,
            peak_bytes: parts.peak,
            parts,
        },
    }
}

/// The surfaces, and which are used (as lint's RS302 sees it: bound to a
/// node, used by a texture, or copied by another surface).
fn surfaces(scene: &Scene) -> SurfacesInfo {
    let mut used = Uses::of(scene).surfaces;
    for s in &scene.surfaces {
        if let SurfaceOrigin::CopyOf(o) = s.origin {
            if let Some(u) = used.get_mut(o.0 as usize) {
                *u = true;
            }
        }
    }
    let mut named = Vec::new();
    let mut inline = 0;
    let mut unused = 0;
    for (i, s) in scene.surfaces.iter().enumerate().skip(1) {
        let is_used = used.get(i).copied().unwrap_or(false);
        unused += u64::from(!is_used);
        match &s.name {
            Some(name) => named.push(SurfaceInfo {
                name: name.to_string(),
                used: is_used,
                diffuse: s.diffuse.to_array(),
            }),
            None => inline += 1,
        }
    }
    SurfacesInfo {
        total: scene.surfaces.len().saturating_sub(1) as u64,
        named,
        inline,
        unused,
    }
}

/// A vector as `x y z`, shortest round-trip numbers.
pub fn vec3(v: [f64; 3]) -> String {
    let d = DVec3::from_array(v);
    format!("{} {} {}", d.x, d.y, d.z)
}
