//! Baking solid textures into an image over a primitive's mesh.
//!
//! Each texel of an N×N image is mapped back to the point of the mesh that
//! shows it (through the mesh's uv layout), the renderer's textures are
//! applied there as `rayshade render` applies them
//! ([`BakeTextures::surface_at`]), and the resulting PBR base colour is
//! stored (sRGB-encoded, as glTF's base colour textures are).
//! Meshes whose rayshade uvs give a usable layout (sphere, torus, cylinder,
//! cone, polygon, plane, triangle, height field) keep it, normalised to the
//! unit square; the others (box, blob, disc) get one atlas cell per
//! triangle.

use glam::{DVec2, DVec3};

use super::mesh::Mesh;
use crate::render::texture::bake::{BakeTextures, MeshPoint, PrimToFrame};
use crate::scene::transform::Xform;
use crate::scene::{NodeId, NodeKind, Scene, Surface};

/// An RGBA8 image, row 0 at the top (v = 0 in glTF's convention).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BakedImage {
    pub size: u32,
    pub rgba: Vec<u8>,
}

fn srgb(c: f64) -> u8 {
    let c = if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Gives every triangle its own vertices and its own cell of a square
/// atlas (its corners at three corners of the cell, with a margin).
fn atlas(mesh: &mut Mesh) {
    let n = mesh.triangles.len().max(1);
    let g = (n as f64).sqrt().ceil() as usize;
    let cell = 1.0 / g as f64;
    let pad = cell * 0.1;
    let mut out = Mesh {
        sources: mesh.sources.clone(),
        ..Mesh::default()
    };
    for (k, (t, &s)) in mesh.triangles.iter().zip(&mesh.tri_source).enumerate() {
        let (cx, cy) = ((k % g) as f64 * cell, (k / g) as f64 * cell);
        let uvs = [
            DVec2::new(cx + pad, cy + pad),
            DVec2::new(cx + cell - pad, cy + pad),
            DVec2::new(cx + pad, cy + cell - pad),
        ];
        let i: Vec<u32> = (0..3)
            .map(|j| {
                let v = t[j] as usize;
                out.vertex(mesh.positions[v], mesh.normals[v], uvs[j])
            })
            .collect();
        out.triangles.push([i[0], i[1], i[2]]);
        out.tri_source.push(s);
    }
    *mesh = out;
}

/// Whether a kind's rayshade uvs are a usable layout.
fn native_layout(kind: &NodeKind) -> bool {
    matches!(
        kind,
        NodeKind::Sphere { .. }
            | NodeKind::Torus { .. }
            | NodeKind::Cylinder { .. }
            | NodeKind::Cone { .. }
            | NodeKind::Poly(_)
            | NodeKind::Plane { .. }
            | NodeKind::Triangle(_)
            | NodeKind::Heightfield(_)
    )
}

/// One textured node on the way from the primitive up: its node and the
/// map from world coordinates into its texture space's frame (its
/// parent's coordinates), in application order.
pub type TextureFrame = (NodeId, Xform);

/// Bakes the textures of `frames` (innermost node first) over `mesh`, the
/// mesh of primitive `node` in its own coordinates (`to_world` places it).
/// Rewrites the mesh's uvs to the bake layout. `None` if the mesh has no
/// triangles. `textures` must have compiled the textures of `frames` and
/// prepared the primitive.
#[allow(clippy::too_many_arguments)]
pub fn bake(
    scene: &Scene,
    node: NodeId,
    mesh: &mut Mesh,
    to_world: &Xform,
    frames: &[TextureFrame],
    surface: &Surface,
    size: u32,
    textures: &BakeTextures,
    time: f64,
) -> Option<BakedImage> {
    if mesh.triangles.is_empty() {
        return None;
    }
    let kind = &scene.node(node).kind;
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for uv in &mesh.uvs {
        lo = lo.min(*uv);
        hi = hi.max(*uv);
    }
    let span = hi - lo;
    if native_layout(kind) && span.x > 1e-12 && span.y > 1e-12 && span.is_finite() {
        for uv in &mut mesh.uvs {
            *uv = (*uv - lo) / span;
        }
    } else {
        atlas(mesh);
    }
    let chain: Vec<PrimToFrame> = frames
        .iter()
        .map(|(textured, frame)| PrimToFrame {
            node: *textured,
            map: to_world.then(frame),
        })
        .collect();
    let n = size as usize;
    let mut rgba = vec![0u8; n * n * 4];
    let mut set = vec![false; n * n];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.uvs[i as usize] * n as f64);
        let [pa, pb, pc] = t.map(|i| mesh.positions[i as usize]);
        let [na, nb, nc] = t.map(|i| mesh.normals[i as usize]);
        let area = (b - a).perp_dot(c - a);
        if area.abs() < 1e-18 {
            continue;
        }
        let min = a.min(b).min(c).floor().max(DVec2::ZERO);
        let max = a.max(b).max(c).ceil().min(DVec2::splat(n as f64));
        for y in min.y as usize..max.y as usize {
            for x in min.x as usize..max.x as usize {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let w1 = (c - b).perp_dot(q - b) / area;
                let w2 = (a - c).perp_dot(q - c) / area;
                let w3 = 1.0 - w1 - w2;
                if w1 < -1e-9 || w2 < -1e-9 || w3 < -1e-9 {
                    continue;
                }
                let p = pa * w1 + pb * w2 + pc * w3;
                let normal: DVec3 = na * w1 + nb * w2 + nc * w3;
                let at = MeshPoint { p, normal };
                let s = textures.surface_at(scene, node, &chain, at, surface, time);
                let material = crate::converters::material::pbr(&s);
                // glTF's v runs down the image: row = (1 − v)·N.
                let row = n - 1 - y;
                let k = (row * n + x) * 4;
                rgba[k] = srgb(material.base_color[0]);
                rgba[k + 1] = srgb(material.base_color[1]);
                rgba[k + 2] = srgb(material.base_color[2]);
                rgba[k + 3] = 255;
                set[row * n + x] = true;
            }
        }
    }
    // Grow the painted texels a few steps so filtering at triangle edges
    // does not pick up the empty background.
    for _ in 0..4 {
        let before = set.clone();
        for y in 0..n {
            for x in 0..n {
                if before[y * n + x] {
                    continue;
                }
                let nb = [
                    (x.wrapping_sub(1), y),
                    (x + 1, y),
                    (x, y.wrapping_sub(1)),
                    (x, y + 1),
                ];
                if let Some(&(sx, sy)) = nb
                    .iter()
                    .find(|&&(sx, sy)| sx < n && sy < n && before[sy * n + sx])
                {
                    let (d, s) = ((y * n + x) * 4, (sy * n + sx) * 4);
                    let px = [rgba[s], rgba[s + 1], rgba[s + 2], rgba[s + 3]];
                    rgba[d..d + 4].copy_from_slice(&px);
                    set[y * n + x] = true;
                }
            }
        }
    }
    Some(BakedImage { size, rgba })
}

/// PNG bytes of a baked image.
pub fn encode_png(img: &BakedImage) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, img.size, img.size);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(&img.rgba).map_err(|e| e.to_string())?;
    }
    Ok(out)
}
