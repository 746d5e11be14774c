//! The renderer's textures evaluated at points of a primitive's mesh, for
//! baking them into images (`rayshade convert`, `proc::bake`): the same
//! code, noise tables and image and colormap files that `rayshade render`
//! uses, so that a baked checker, marble, wood, fbm or image is the one the
//! renderer shows.
//!
//! A texture that only perturbs the normal (bump, fbmbump, windy, gloss, an
//! image's bump component) changes no colour: it has nothing to bake and
//! does not stop the others; nor does an image texture whose file was not
//! found (`convert` goes on without it). Cloud and sky make the surface
//! transparent where they are thin, which a baked colour cannot hold: they
//! are not baked.

use std::collections::HashMap;

use glam::DVec3;

use super::noise::Noise;
use super::{Tex, TexEnv, TexIn};
use crate::render::build::{prim, texture, BuildOptions, Files};
use crate::render::material::Surf;
use crate::render::math::{normal_xform, Ray};
use crate::render::rng::Drand48;
use crate::render::shapes::{Prim, PrimState};
use crate::scene::texture::{ImageComponent, TextureKind};
use crate::scene::transform::Xform;
use crate::scene::{NodeId, Scene, Surface};

/// Why a texture of this kind cannot be baked, or `None` when it can (its
/// files aside: [`BakeTextures::node_textures`] reads them).
pub fn unbakeable_kind(kind: &TextureKind) -> Option<&'static str> {
    match kind {
        TextureKind::Cloud { .. } | TextureKind::Sky { .. } => Some(
            "it makes the surface transparent where it is thin, which a baked colour cannot hold",
        ),
        _ => None,
    }
}

/// Whether a texture changes only the shading normal (nothing to bake).
pub fn normal_only(kind: &TextureKind) -> bool {
    match kind {
        TextureKind::Bump { .. }
        | TextureKind::Fbmbump { .. }
        | TextureKind::Windy { .. }
        | TextureKind::Gloss { .. } => true,
        TextureKind::Image(img) => img.component == ImageComponent::Bump,
        _ => false,
    }
}

/// The renderer's textures, compiled once per textured node, with the
/// scene's noise tables and files.
pub struct BakeTextures {
    noise: Noise,
    surfs: Vec<Surf>,
    files: Files,
    /// Per textured node: its compiled textures, or why they cannot be
    /// baked.
    nodes: HashMap<NodeId, Result<Vec<Tex>, String>>,
    prims: HashMap<NodeId, Option<Prim>>,
}

/// A point of a primitive's mesh, in the primitive's own coordinates, and
/// the mesh's normal there.
#[derive(Clone, Copy, Debug)]
pub struct MeshPoint {
    pub p: DVec3,
    pub normal: DVec3,
}

/// A textured node on the way up from a primitive, for
/// [`BakeTextures::surface_at`]: the node and the map from the primitive's
/// coordinates into that node's texture frame (its coordinates after its
/// own transforms).
pub struct PrimToFrame {
    pub node: NodeId,
    pub map: Xform,
}

impl BakeTextures {
    /// The noise tables are the renderer's: the first 4095 draws of the
    /// run's stream, seeded with 1 (EXACT.md §1.2, §6.1).
    pub fn new(scene: &Scene) -> BakeTextures {
        BakeTextures {
            noise: Noise::new(&mut Drand48::new(1)),
            surfs: scene.surfaces.iter().map(Surf::from_scene).collect(),
            files: Files::for_scene(scene),
            nodes: HashMap::new(),
            prims: HashMap::new(),
        }
    }

    /// Compiles the textures of `node` (reading their files) once; the
    /// error says why one of them cannot be baked.
    pub fn node_textures(&mut self, scene: &Scene, node: NodeId) -> Result<(), String> {
        if !self.nodes.contains_key(&node) {
            let mut compiled = Ok(Vec::new());
            // An image whose file was not found is left out: the front end
            // said so (RS060), and that `convert` goes on without it.
            let found = scene
                .node(node)
                .textures
                .iter()
                .filter(|t| !t.image_not_found());
            for t in found {
                if let Some(why) = unbakeable_kind(&t.kind) {
                    compiled = Err(format!(
                        "the `{}` texture cannot be baked: {why}",
                        t.kind.name()
                    ));
                    break;
                }
                match texture(t, scene, &self.surfs, &mut self.files) {
                    Ok(tex) => {
                        if let Ok(v) = &mut compiled {
                            v.push(tex);
                        }
                    }
                    Err(e) => {
                        compiled = Err(format!(
                            "the `{}` texture cannot be baked: {e}",
                            t.kind.name()
                        ));
                        break;
                    }
                }
            }
            self.nodes.insert(node, compiled);
        }
        match &self.nodes[&node] {
            Ok(_) => Ok(()),
            Err(e) => Err(e.clone()),
        }
    }

    /// Makes the renderer's primitive of `node` (for uv mapping), once;
    /// `false` when the renderer has none (a degenerate primitive).
    pub fn prepare_primitive(&mut self, scene: &Scene, node: NodeId) -> bool {
        self.prims
            .entry(node)
            .or_insert_with(|| {
                prim(&scene.node(node).kind, &BuildOptions::default())
                    .ok()
                    .flatten()
            })
            .is_some()
    }

    /// The surface `base` as the textures of `chain` (innermost first)
    /// make it at point `at` of primitive `node`, at `time`. Textures not
    /// compiled ([`Self::node_textures`]) and a primitive not prepared are
    /// skipped.
    pub fn surface_at(
        &self,
        scene: &Scene,
        node: NodeId,
        chain: &[PrimToFrame],
        at: MeshPoint,
        base: &Surface,
        time: f64,
    ) -> Surface {
        let MeshPoint { p, normal } = at;
        let Some(Some(prim)) = self.prims.get(&node) else {
            return base.clone();
        };
        let mut state = state_at(prim, p, normal);
        let geometry = prim.normal(p, &state);
        let env = TexEnv {
            noise: &self.noise,
            exprs: &scene.exprs,
            frame: 0.0,
            n: 1,
            spacing: 1.0,
        };
        let mut surf = Surf::from_scene(base);
        // Gloss draws from the stream; its normal is not baked.
        let mut rng = Drand48::new(1);
        for link in chain {
            let Some(Ok(textures)) = self.nodes.get(&link.node) else {
                continue;
            };
            let q = link.map.fwd.point(p);
            let mut n = normal_xform(geometry.n, &link.map.inv);
            // A ray onto the point along the normal (what cloud would
            // read; nothing baked reads it).
            let ray = Ray { o: q + n, d: -n };
            let mut input = TexIn {
                p: q,
                ray: &ray,
                pm: &link.map,
                w: &link.map,
                prim,
                state: &mut state,
                g: geometry.g,
                sample: 0,
                time,
            };
            for t in textures {
                t.apply(&env, &mut input, &mut n, &mut surf, &mut rng);
            }
        }
        surf.to_scene(base)
    }
}

/// The primitive's per-hit state at `p` (a triangle's weights, a height
/// field's facet normal), from a short ray onto it along `normal`.
fn state_at(prim: &Prim, p: DVec3, normal: DVec3) -> PrimState {
    let mut state = [1.0 / 3.0; 3];
    if matches!(prim, Prim::Triangle(_) | Prim::Heightfield(_)) {
        let reach = 1e-6 * p.abs().max_element().max(1.0);
        let n = normal.normalize_or_zero();
        if n != DVec3::ZERO {
            let ray = Ray {
                o: p + n * reach,
                d: -n,
            };
            let _ = prim.intersect(&ray, 0.0, 2.0 * reach, &mut state);
        }
    }
    state
}
