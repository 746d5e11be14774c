//! Render verification (`rayshade verify`): a scene rendered analytically
//! and from its tessellation (what `convert` exports), with the same
//! camera, lights and options, compared pixel by pixel.
//!
//! The tessellated side is a scene model of its own: the mesh scene
//! ([`crate::proc::scene_mesh::build`], CSG evaluated as for export)
//! flattened to world-space triangles with their vertex normals, each
//! bound to its material's surface; everything else (camera, lights,
//! surfaces, options, atmosphere, animation) is the scene's. Both are
//! rendered by the same tracer, so a difference is the tessellation's.
//! Textures are left out of both renders: export bakes them only on
//! request, and verification is about geometry. Infinite planes, which
//! export cuts to a square around the scene (RS901), stay infinite planes
//! unless `cut_planes` is asked for: the horizon is not a tessellation
//! error.

use std::sync::Arc;

use glam::DVec3;

use super::output::{psnr, Frame};
use super::{render, Progress, RenderError, RenderOptions};
use crate::proc::scene_mesh::MeshScene;
use crate::scene::geometry::Triangle;
use crate::scene::{Binding, Node, NodeKind, Scene};

/// The two renders and their comparison.
pub struct Verification {
    pub analytic: Frame,
    pub tessellated: Frame,
    pub gamma: f64,
    /// PSNR in dB of the 8-bit images (∞ if identical).
    pub psnr: f64,
    /// Pixels that differ in at least one channel.
    pub differing: usize,
    /// The largest channel difference (0…255).
    pub max_error: u8,
    /// Triangles in the tessellated scene.
    pub triangles: usize,
    /// Nodes whose textures were left out of both renders.
    pub textured_nodes: usize,
    /// Planes kept analytic in the tessellated render.
    pub planes: usize,
}

/// The scene without its textures (the analytic side of a verification).
pub fn untextured(scene: &Scene) -> (Scene, usize) {
    let mut s = scene.clone();
    let mut textured = 0;
    for n in &mut s.nodes {
        if !n.textures.is_empty() {
            textured += 1;
            n.textures = Box::new([]);
        }
    }
    (s, textured)
}

/// The scene with its objects replaced by the mesh scene's triangles (in
/// world coordinates, instances expanded), each bound to its surface.
/// Unless `cut_planes`, the squares of infinite planes are replaced by
/// the planes through them. Returns the scene and the number of planes.
pub fn tessellated_scene(scene: &Scene, mesh: &MeshScene, cut_planes: bool) -> (Scene, usize) {
    let mut planes_done = std::collections::HashSet::new();
    let mut s = scene.clone();
    s.nodes = Vec::new();
    s.world = Vec::new();
    s.objects = Vec::new();
    s.dropped = Vec::new();
    let span = crate::span::Span::default();
    mesh.walk(|node_index, node, world| {
        let Some(m) = node.mesh else { return };
        let m = &mesh.meshes[m as usize].mesh;
        // Normals map with the inverse transpose (row vectors: n·M⁻ᵀ).
        let inv = world.inverse();
        let normal = |n: DVec3| -> DVec3 {
            match &inv {
                Some(i) => {
                    let k = &i.m;
                    let v = DVec3::new(
                        n.x * k[0][0] + n.y * k[0][1] + n.z * k[0][2],
                        n.x * k[1][0] + n.y * k[1][1] + n.z * k[1][2],
                        n.x * k[2][0] + n.y * k[2][1] + n.z * k[2][2],
                    );
                    v.normalize_or_zero()
                }
                None => n,
            }
        };
        for (ti, tri) in m.triangles.iter().enumerate() {
            let p = tri.map(|v| world.point(m.positions[v as usize]));
            let n = tri.map(|v| normal(m.normals[v as usize]));
            let prov = m
                .tri_source
                .get(ti)
                .and_then(|&src| m.sources.get(src as usize));
            let surface = prov
                .and_then(|prov| mesh.materials.get(prov.material as usize))
                .map(|mat| mat.surface);
            let normals = if n.iter().all(|v| v.length_squared() > 0.0) {
                Some(n)
            } else {
                None
            };
            let plane = prov.filter(|prov| {
                !cut_planes
                    && matches!(
                        scene.nodes.get(prov.node.0 as usize).map(|n| &n.kind),
                        Some(NodeKind::Plane { .. })
                    )
            });
            let kind = match plane {
                Some(prov) => {
                    // One plane per plane node and mesh node (instance).
                    if !planes_done.insert((prov.node, node_index)) {
                        continue;
                    }
                    NodeKind::Plane {
                        point: p[0],
                        normal: n[0],
                    }
                }
                None => NodeKind::Triangle(Triangle::new(p, normals, None)),
            };
            let id = crate::scene::NodeId(s.nodes.len() as u32);
            s.nodes.push(Node {
                kind,
                surface: surface.map_or(Binding::None, Binding::Explicit),
                transforms: Box::new([]),
                textures: Box::new([]),
                span,
            });
            s.world.push(id);
        }
    });
    s.source = Arc::clone(&scene.source);
    let planes = planes_done.len();
    (s, planes)
}

/// Renders `scene` analytically and `tessellated` (from
/// [`tessellated_scene`]) with the same options and compares them. Only
/// the first frame is compared.
pub fn verify(
    scene: &Scene,
    mesh: &MeshScene,
    opts: &RenderOptions,
    cut_planes: bool,
    progress: &dyn Progress,
) -> Result<Verification, RenderError> {
    let mut opts = opts.clone();
    opts.frames = Some(1);
    let (analytic_scene, textured_nodes) = untextured(scene);
    let (meshed_scene, planes) = tessellated_scene(&analytic_scene, mesh, cut_planes);
    let triangles = meshed_scene.nodes.len() - planes;
    let a = render(&analytic_scene, &opts, progress)?;
    let b = render(&meshed_scene, &opts, progress)?;
    let gamma = a.gamma;
    let (Some(fa), Some(fb)) = (a.frames.into_iter().next(), b.frames.into_iter().next()) else {
        return Err(RenderError::scene("nothing was rendered"));
    };
    let (ia, ib) = (fa.to_rgb8(gamma), fb.to_rgb8(gamma));
    let (p, differing) = psnr(&ia, &ib);
    let max_error = ia
        .iter()
        .zip(&ib)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0);
    Ok(Verification {
        analytic: fa,
        tessellated: fb,
        gamma,
        psnr: p,
        differing,
        max_error,
        triangles,
        textured_nodes,
        planes,
    })
}

impl Verification {
    /// The difference heat map: where the renders agree, the analytic
    /// image darkened to a quarter (for orientation); where they differ,
    /// the largest channel difference on a black → red → yellow → white
    /// ramp that saturates at 64 levels.
    pub fn heat_map(&self) -> Frame {
        let (ia, ib) = (
            self.analytic.to_rgb8(self.gamma),
            self.tessellated.to_rgb8(self.gamma),
        );
        let pixels = ia
            .chunks(3)
            .zip(ib.chunks(3))
            .map(|(a, b)| {
                let e = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| x.abs_diff(*y))
                    .max()
                    .unwrap_or(0);
                if e == 0 {
                    let l = (0.299 * a[0] as f64 + 0.587 * a[1] as f64 + 0.114 * a[2] as f64)
                        / 255.0
                        * 0.25;
                    [l, l, l]
                } else {
                    let t = (e as f64 / 64.0).min(1.0);
                    // At least a dark red for a one-level difference.
                    let t = 0.15 + 0.85 * t;
                    [
                        (3.0 * t).min(1.0),
                        (3.0 * t - 1.0).clamp(0.0, 1.0),
                        (3.0 * t - 2.0).clamp(0.0, 1.0),
                    ]
                }
            })
            .collect();
        Frame {
            number: 0,
            width: self.analytic.width,
            height: self.analytic.height,
            pixels,
        }
    }
}
