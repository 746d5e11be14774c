//! The glTF 2.0 writer (`.glb`, `.gltf` + `.bin`, `.gltf` embedded), built
//! on the `gltf-json` document model.
//!
//! Layout: one root node turns rayshade's +Z up onto glTF's +Y (unless
//! `--up z`); under it the mesh scene's tree (one node per aggregate,
//! instance and sphere, names from named objects), the camera and the
//! lights. Meshes shared by several nodes are written once. Positions are
//! f32 relative to their node (large offsets live in the node's
//! translation); uv's v is flipped (glTF's v runs down the image).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use gltf_json as json;
use json::validation::{Checked, USize64};

use crate::converters::material::pbr;
use crate::converters::{Backend, ConvertOptions, Format, OutputFile, Up};
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::proc::bounds::decompose_trs;
use crate::proc::scene_mesh::MeshScene;
use crate::scene::light::LightKind;
use crate::scene::transform::normalize_like_reference;
use crate::scene::{Color, NodeId, Scene};
use crate::span::Span;

/// Writes `.glb` or `.gltf` (chosen by `format`).
pub struct GltfWriter {
    pub format: Format,
}

/// The binary buffer being filled, with its views and accessors.
struct Bin {
    data: Vec<u8>,
}

impl Bin {
    fn align(&mut self) {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
    }
}

fn raw(v: serde_json::Value) -> json::Extras {
    serde_json::value::to_raw_value(&v).ok()
}

/// Appends `count` records of `N` little-endian floats, record `k` made
/// by `record(k)`: the buffer grown once and written in place (a push per
/// value, with its capacity check, costs several times more).
fn put_f32_records<const N: usize>(
    out: &mut Vec<u8>,
    count: usize,
    mut record: impl FnMut(usize) -> [f32; N],
) {
    let start = out.len();
    out.resize(start + count * N * 4, 0);
    for (k, bytes) in out[start..].chunks_exact_mut(N * 4).enumerate() {
        for (to, x) in bytes.chunks_exact_mut(4).zip(record(k)) {
            to.copy_from_slice(&x.to_le_bytes());
        }
    }
}

/// Appends indices as little-endian `u16` or `u32` (`W` bytes each), in
/// place like [`put_f32_records`].
fn put_indices<const W: usize>(out: &mut Vec<u8>, indices: &[u32]) {
    let start = out.len();
    out.resize(start + indices.len() * W, 0);
    for (to, &i) in out[start..].chunks_exact_mut(W).zip(indices) {
        to.copy_from_slice(&i.to_le_bytes()[..W]);
    }
}

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn color_intensity(c: Color) -> ([f32; 3], f32) {
    let m = c.r.max(c.g).max(c.b);
    if m.is_nan() || m <= 0.0 || !m.is_finite() {
        return ([1.0; 3], 0.0);
    }
    (
        [(c.r / m) as f32, (c.g / m) as f32, (c.b / m) as f32].map(|x| x.clamp(0.0, 1.0)),
        m as f32,
    )
}

/// A rotation whose local −Z points along `dir` (glTF cameras and lights
/// look down −Z), with local +Y as close to `up` as possible.
fn look_rotation(dir: DVec3, up: DVec3) -> DQuat {
    let f = dir.normalize_or_zero();
    let mut r = f.cross(up);
    if r.length_squared() < 1e-20 {
        r = f.any_orthonormal_vector();
    }
    let r = r.normalize();
    let s = r.cross(f);
    let m = glam::DMat3::from_cols(r, s, -f);
    DQuat::from_mat3(&m).normalize()
}

impl GltfWriter {
    fn push_view(
        root: &mut json::Root,
        bin: &mut Bin,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        bin.align();
        let offset = bin.data.len();
        bin.data.extend_from_slice(bytes);
        root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: None,
        })
    }

    /// A view of the buffer from `start` (4-aligned) to its end.
    fn view_from(
        root: &mut json::Root,
        bin: &Bin,
        start: usize,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64((bin.data.len() - start) as u64),
            byte_offset: Some(USize64(start as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: None,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn push_accessor(
        root: &mut json::Root,
        view: json::Index<json::buffer::View>,
        count: usize,
        component: json::accessor::ComponentType,
        ty: json::accessor::Type,
        min: Option<serde_json::Value>,
        max: Option<serde_json::Value>,
    ) -> json::Index<json::Accessor> {
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Checked::Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Checked::Valid(ty),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }
}

impl Backend for GltfWriter {
    fn format(&self) -> Format {
        self.format
    }

    fn write(
        &self,
        scene: &Scene,
        ms: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String> {
        let loc = Locator::new(&scene.source.map);
        let mut root = json::Root {
            asset: json::Asset {
                generator: Some(format!("rayshade {} convert", env!("CARGO_PKG_VERSION"))),
                version: "2.0".into(),
                copyright: None,
                extensions: None,
                extras: None,
                min_version: None,
            },
            ..Default::default()
        };
        let mut bin = Bin { data: Vec::new() };
        let mut ext_used: std::collections::BTreeSet<&'static str> = Default::default();

        // ---- materials (only those used by some mesh)
        let mut used_materials: Vec<u32> = ms
            .meshes
            .iter()
            .flat_map(|m| m.mesh.sources.iter().map(|s| s.material))
            .collect();
        used_materials.sort_unstable();
        used_materials.dedup();
        let mut material_index: HashMap<u32, json::Index<json::Material>> = HashMap::new();
        let mut reported_textures: std::collections::HashSet<NodeId> = Default::default();
        for &mi in &used_materials {
            let mref = &ms.materials[mi as usize];
            let surf = scene.surface(mref.surface);
            let p = pbr(surf, scene.ambient.value);
            let mut ext = json::extensions::material::Material::default();
            if let Some((factor, color)) = p.specular {
                ext.specular = Some(json::extensions::material::Specular {
                    specular_factor: json::extensions::material::SpecularFactor(factor as f32),
                    specular_texture: None,
                    specular_color_factor: json::extensions::material::SpecularColorFactor(
                        color.map(|c| c as f32),
                    ),
                    specular_color_texture: None,
                    extras: None,
                });
                ext_used.insert("KHR_materials_specular");
            }
            if let Some(ior) = p.ior {
                ext.ior = Some(json::extensions::material::Ior {
                    ior: json::extensions::material::IndexOfRefraction(ior as f32),
                    extras: None,
                });
                ext_used.insert("KHR_materials_ior");
            }
            if let Some(t) = p.transmission {
                ext.transmission = Some(json::extensions::material::Transmission {
                    transmission_factor: json::extensions::material::TransmissionFactor(t as f32),
                    transmission_texture: None,
                    extras: None,
                });
                ext_used.insert("KHR_materials_transmission");
            }
            if let Some((color, dist)) = p.volume {
                ext.volume = Some(json::extensions::material::Volume {
                    thickness_factor: json::extensions::material::ThicknessFactor(1.0),
                    thickness_texture: None,
                    attenuation_distance: json::extensions::material::AttenuationDistance(
                        dist as f32,
                    ),
                    attenuation_color: json::extensions::material::AttenuationColor(
                        color.map(|c| c as f32),
                    ),
                    extras: None,
                });
                ext_used.insert("KHR_materials_volume");
            }
            let name = match &surf.name {
                Some(n) => n.to_string(),
                None if mref.surface.0 == 0 => "default".to_string(),
                None => format!("surface {}", mref.surface.0),
            };
            let mut extras = serde_json::json!({
                "ambient": surf.ambient.to_array(),
                "diffuse": surf.diffuse.to_array(),
                "specular": surf.specular.to_array(),
                "specpow": surf.specpow,
                "reflect": surf.reflect,
                "transp": surf.transp,
                "index": surf.index,
                "body": surf.body.to_array(),
                "extinct": surf.extinct,
            });
            if let Some((kt, c, e)) = p.translucency {
                extras["translu"] = serde_json::json!([kt, c, e]);
            }
            if surf.noshadow {
                extras["noshadow"] = serde_json::json!(true);
            }
            let mut texture_names = Vec::new();
            // A baked material carries its textures in an image.
            let mut base_texture = None;
            if let Some(img) = mref.baked.and_then(|i| ms.images.get(i as usize)) {
                let png = crate::proc::bake::encode_png(img)?;
                bin.align();
                let view = Self::push_view(&mut root, &mut bin, &png, None);
                let image = root.push(json::Image {
                    buffer_view: Some(view),
                    mime_type: Some(json::image::MimeType("image/png".into())),
                    name: None,
                    uri: None,
                    extensions: None,
                    extras: None,
                });
                let sampler = root.push(json::texture::Sampler {
                    mag_filter: Some(Checked::Valid(json::texture::MagFilter::Linear)),
                    min_filter: Some(Checked::Valid(json::texture::MinFilter::Linear)),
                    wrap_s: Checked::Valid(json::texture::WrappingMode::ClampToEdge),
                    wrap_t: Checked::Valid(json::texture::WrappingMode::ClampToEdge),
                    ..Default::default()
                });
                let texture = root.push(json::Texture {
                    name: None,
                    sampler: Some(sampler),
                    source: image,
                    extensions: None,
                    extras: None,
                });
                base_texture = Some(json::texture::Info {
                    index: texture,
                    tex_coord: 0,
                    extensions: None,
                    extras: None,
                });
            }
            for &tn in &mref.textured_by {
                for t in ms.textures_of(tn) {
                    texture_names.push(t.kind.name());
                }
                if base_texture.is_none() && reported_textures.insert(tn) {
                    for t in ms.textures_of(tn) {
                        let why = match options.bake_textures {
                            Some(_) => "it cannot be baked: only checker, blotch, marble and fbm without colormaps, wood and the bump-like ones can, and every texture on the way up must",
                            None => "pass --bake-textures N to bake textures",
                        };
                        let d = Diagnostic::new(
                            codes::TEXTURE_DROPPED,
                            format!(
                                "the `{}` texture is not carried over to the glTF file ({why}); the surface's own colours are used",
                                t.kind.name()
                            ),
                        );
                        diags.push(loc.label(d, t.span, None));
                    }
                }
            }
            if !texture_names.is_empty() {
                let key = if base_texture.is_some() {
                    "textures_baked"
                } else {
                    "textures_dropped"
                };
                extras[key] = serde_json::json!(texture_names);
            }
            let base_factor = if base_texture.is_some() {
                [1.0, 1.0, 1.0, 1.0]
            } else {
                p.base_color
            };
            let mat = json::Material {
                alpha_cutoff: None,
                alpha_mode: Checked::Valid(json::material::AlphaMode::Opaque),
                // rayshade lights both sides of every surface.
                double_sided: true,
                name: Some(name),
                pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                    base_color_factor: json::material::PbrBaseColorFactor(
                        base_factor.map(|c| c as f32),
                    ),
                    base_color_texture: base_texture,
                    metallic_factor: json::material::StrengthFactor(p.metallic as f32),
                    roughness_factor: json::material::StrengthFactor(p.roughness as f32),
                    metallic_roughness_texture: None,
                    extensions: None,
                    extras: None,
                },
                normal_texture: None,
                occlusion_texture: None,
                emissive_texture: None,
                emissive_factor: json::material::EmissiveFactor(p.emissive.map(|c| c as f32)),
                extensions: if ext.specular.is_some()
                    || ext.ior.is_some()
                    || ext.transmission.is_some()
                    || ext.volume.is_some()
                {
                    Some(ext)
                } else {
                    None
                },
                extras: raw(serde_json::json!({ "rayshade": extras })),
            };
            material_index.insert(mi, root.push(mat));
        }

        // ---- meshes
        let mut mesh_index: Vec<Option<json::Index<json::Mesh>>> =
            Vec::with_capacity(ms.meshes.len());
        for sm in &ms.meshes {
            let m = &sm.mesh;
            if m.triangles.is_empty() {
                mesh_index.push(None);
                continue;
            }
            // Triangles grouped by material, in first-seen order.
            let mut groups: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
            for (ti, &s) in m.tri_source.iter().enumerate() {
                groups
                    .entry(m.sources[s as usize].material)
                    .or_default()
                    .push(ti);
            }
            let mut primitives = Vec::new();
            for (mat, tris) in groups {
                let mut remap = vec![u32::MAX; m.positions.len()];
                let mut order: Vec<u32> = Vec::new();
                let mut indices: Vec<u32> = Vec::with_capacity(tris.len() * 3);
                for &ti in &tris {
                    let t = m.triangles[ti];
                    // Zero-area triangles draw nothing and trouble
                    // validators: left out.
                    let [a, b, c] = t.map(|i| m.positions[i as usize].as_vec3());
                    if (b - a).cross(c - a).length_squared() == 0.0 {
                        continue;
                    }
                    for v in t {
                        if remap[v as usize] == u32::MAX {
                            remap[v as usize] = order.len() as u32;
                            order.push(v);
                        }
                        indices.push(remap[v as usize]);
                    }
                }
                if indices.is_empty() {
                    continue;
                }
                // Written straight into the buffer, each attribute a view:
                // no copy of a large mesh's attributes on the way.
                let n = order.len();
                let mut lo = [f32::INFINITY; 3];
                let mut hi = [f32::NEG_INFINITY; 3];
                bin.align();
                let at_pos = bin.data.len();
                bin.data.reserve(n * 32 + indices.len() * 4 + 12);
                put_f32_records(&mut bin.data, n, |k| {
                    let p = f3(m.positions[order[k] as usize]);
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                    p
                });
                let vp = Self::view_from(
                    &mut root,
                    &bin,
                    at_pos,
                    Some(json::buffer::Target::ArrayBuffer),
                );
                let ap = Self::push_accessor(
                    &mut root,
                    vp,
                    n,
                    json::accessor::ComponentType::F32,
                    json::accessor::Type::Vec3,
                    Some(serde_json::json!(lo)),
                    Some(serde_json::json!(hi)),
                );
                let at_nrm = bin.data.len();
                put_f32_records(&mut bin.data, n, |k| {
                    let n = m.normals[order[k] as usize].as_vec3();
                    if n.is_finite() && n.length_squared() > 0.0 {
                        n.normalize().to_array()
                    } else {
                        glam::Vec3::Z.to_array()
                    }
                });
                let vn = Self::view_from(
                    &mut root,
                    &bin,
                    at_nrm,
                    Some(json::buffer::Target::ArrayBuffer),
                );
                let an = Self::push_accessor(
                    &mut root,
                    vn,
                    n,
                    json::accessor::ComponentType::F32,
                    json::accessor::Type::Vec3,
                    None,
                    None,
                );
                let at_uv = bin.data.len();
                put_f32_records(&mut bin.data, n, |k| {
                    let t = m.uvs[order[k] as usize];
                    let (u, w) = (t.x as f32, 1.0 - t.y as f32);
                    if u.is_finite() && w.is_finite() {
                        [u, w]
                    } else {
                        [0.0, 0.0]
                    }
                });
                let vt = Self::view_from(
                    &mut root,
                    &bin,
                    at_uv,
                    Some(json::buffer::Target::ArrayBuffer),
                );
                let at = Self::push_accessor(
                    &mut root,
                    vt,
                    n,
                    json::accessor::ComponentType::F32,
                    json::accessor::Type::Vec2,
                    None,
                    None,
                );
                bin.align();
                let at_idx = bin.data.len();
                let ctype = if n <= u16::MAX as usize {
                    put_indices::<2>(&mut bin.data, &indices);
                    json::accessor::ComponentType::U16
                } else {
                    put_indices::<4>(&mut bin.data, &indices);
                    json::accessor::ComponentType::U32
                };
                let vi = Self::view_from(
                    &mut root,
                    &bin,
                    at_idx,
                    Some(json::buffer::Target::ElementArrayBuffer),
                );
                let ai = Self::push_accessor(
                    &mut root,
                    vi,
                    indices.len(),
                    ctype,
                    json::accessor::Type::Scalar,
                    None,
                    None,
                );
                let mut attributes = BTreeMap::new();
                attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), ap);
                attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), an);
                attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), at);
                primitives.push(json::mesh::Primitive {
                    attributes,
                    extensions: None,
                    extras: None,
                    indices: Some(ai),
                    material: material_index.get(&mat).copied(),
                    mode: Checked::Valid(json::mesh::Mode::Triangles),
                    targets: None,
                });
            }
            if primitives.is_empty() {
                mesh_index.push(None);
                continue;
            }
            mesh_index.push(Some(root.push(json::Mesh {
                extensions: None,
                extras: None,
                name: Some(sm.name.clone()),
                primitives,
                weights: None,
            })));
        }

        // ---- nodes, children before parents (indices are assigned first)
        let base = root.nodes.len() as u32;
        for n in &ms.nodes {
            let mut node = json::Node {
                name: Some(match &n.name {
                    Some(name) => name.clone(),
                    None => n.label.clone(),
                }),
                ..Default::default()
            };
            if let Some(trs) = decompose_trs(&n.local) {
                if trs.translation != DVec3::ZERO {
                    node.translation = Some(f3(trs.translation));
                }
                if trs.rotation.angle_between(DQuat::IDENTITY) > 1e-12 {
                    let q = trs.rotation;
                    node.rotation = Some(json::scene::UnitQuaternion([
                        q.x as f32, q.y as f32, q.z as f32, q.w as f32,
                    ]));
                }
                if trs.scale != DVec3::ONE {
                    node.scale = Some(f3(trs.scale));
                }
            }
            if let Some(m) = n.mesh {
                node.mesh = mesh_index[m as usize];
            }
            if !n.children.is_empty() {
                node.children = Some(
                    n.children
                        .iter()
                        .map(|&c| json::Index::new(base + c))
                        .collect(),
                );
            }
            if n.csg_unevaluated {
                node.extras = raw(serde_json::json!({"rayshade": {"csg_unevaluated": true}}));
            }
            root.push(node);
        }
        let mut top: Vec<json::Index<json::Node>> = ms
            .roots
            .iter()
            .map(|&r| json::Index::new(base + r))
            .collect();

        // ---- camera
        let cam = &scene.camera;
        let (eye, look, up) = (cam.eye.value, cam.look.value, cam.up.value);
        let res = scene.options.screen.value;
        let hfov = cam.fov.value.horizontal;
        let vfov = cam
            .fov
            .value
            .vertical
            .unwrap_or(hfov * res.y as f64 / res.x.max(1) as f64);
        let (th, tv) = (
            (hfov.to_radians() / 2.0).tan(),
            (vfov.to_radians() / 2.0).tan(),
        );
        let size = ms
            .world_bounds
            .size()
            .max_element()
            .max((look - eye).length());
        if th.is_finite() && tv.is_finite() && th > 0.0 && tv > 0.0 && (look - eye).length() > 0.0 {
            let c = root.push(json::Camera {
                name: Some("rayshade camera".into()),
                orthographic: None,
                perspective: Some(json::camera::Perspective {
                    aspect_ratio: Some((th / tv) as f32),
                    yfov: vfov.to_radians() as f32,
                    zfar: None,
                    znear: (size * 1e-4).max(1e-6) as f32,
                    extensions: None,
                    extras: None,
                }),
                type_: Checked::Valid(json::camera::Type::Perspective),
                extensions: None,
                extras: raw(serde_json::json!({"rayshade": {
                    "hfov": hfov, "vfov": vfov, "screen": [res.x, res.y],
                    "aperture": cam.aperture.value, "focaldist": cam.focaldist.value,
                }})),
            });
            let q = look_rotation(look - eye, up);
            top.push(root.push(json::Node {
                name: Some("camera".into()),
                camera: Some(c),
                translation: Some(f3(eye)),
                rotation: Some(json::scene::UnitQuaternion([
                    q.x as f32, q.y as f32, q.z as f32, q.w as f32,
                ])),
                ..Default::default()
            }));
        }

        // ---- lights
        let mut lights = Vec::new();
        let mut light_nodes = Vec::new();
        let center = if ms.world_bounds.is_empty() {
            DVec3::ZERO
        } else {
            ms.world_bounds.center()
        };
        let mut approximated: Vec<(Span, String)> = Vec::new();
        let default_light;
        let scene_lights: Vec<(Color, &LightKind, bool, Option<Span>)> = if scene.lights.is_empty()
        {
            default_light = LightKind::Directional {
                direction: DVec3::new(1.0, -1.0, 1.0),
            };
            vec![(Color::gray(1.0), &default_light, false, None)]
        } else {
            scene
                .lights
                .iter()
                .map(|l| (l.color, &l.kind, l.noshadow, Some(l.span)))
                .collect()
        };
        for (i, (color, kind, noshadow, span)) in scene_lights.into_iter().enumerate() {
            let (rgb, strength) = color_intensity(color);
            use json::extensions::scene::khr_lights_punctual as klp;
            // No distance falloff in rayshade: a punctual light gets the
            // intensity that gives the same light at the scene's centre.
            let at_center = |p: DVec3| strength * ((p - center).length_squared().max(1e-12) as f32);
            let (ty, position, dir, intensity, spot) = match kind {
                LightKind::Point { position } => (
                    klp::Type::Point,
                    Some(*position),
                    None,
                    at_center(*position),
                    None,
                ),
                LightKind::Directional { direction } => (
                    klp::Type::Directional,
                    None,
                    Some(-normalize_like_reference(*direction).0),
                    strength,
                    None,
                ),
                LightKind::Extended { radius, position } => {
                    if let Some(s) = span {
                        approximated.push((s, format!("an extended light of radius {radius} becomes a point light (no soft shadows)")));
                    }
                    (
                        klp::Type::Point,
                        Some(*position),
                        None,
                        at_center(*position),
                        None,
                    )
                }
                LightKind::Spot {
                    position,
                    at,
                    coef,
                    angles,
                } => {
                    let (inner, outer) = match angles {
                        Some(a) => (a.inner.to_radians(), a.outer.to_radians()),
                        None => (0.0, std::f64::consts::FRAC_PI_2),
                    };
                    let outer = outer.clamp(1e-4, std::f64::consts::FRAC_PI_2);
                    let inner = inner.clamp(0.0, outer * 0.999);
                    if let Some(s) = span {
                        approximated.push((s, format!("a spot light's cos^{coef} falloff is not expressible; glTF's smooth cone edge is used")));
                    }
                    (
                        klp::Type::Spot,
                        Some(*position),
                        Some(*at - *position),
                        at_center(*position),
                        Some(klp::Spot {
                            inner_cone_angle: inner as f32,
                            outer_cone_angle: outer as f32,
                        }),
                    )
                }
                LightKind::Area {
                    corner,
                    u_end,
                    v_end,
                    ..
                } => {
                    let c = *corner + (*u_end - *corner) * 0.5 + (*v_end - *corner) * 0.5;
                    if let Some(s) = span {
                        approximated.push((s, "an area light becomes a point light at its centre (glTF has no area lights)".into()));
                    }
                    (klp::Type::Point, Some(c), None, at_center(c), None)
                }
            };
            lights.push(klp::Light {
                color: rgb,
                extensions: None,
                extras: raw(serde_json::json!({"rayshade": {
                    "kind": kind.name(), "color": color.to_array(), "noshadow": noshadow,
                    "default": span.is_none(),
                }})),
                intensity,
                name: Some(format!("{} light {}", kind.name(), i + 1)),
                range: None,
                spot,
                type_: Checked::Valid(ty),
            });
            let mut node = json::Node {
                name: Some(format!("{} light {}", kind.name(), i + 1)),
                extensions: Some(json::extensions::scene::Node {
                    khr_lights_punctual: Some(klp::KhrLightsPunctual {
                        light: json::Index::new(i as u32),
                    }),
                    ..Default::default()
                }),
                ..Default::default()
            };
            if let Some(p) = position {
                node.translation = Some(f3(p));
            }
            if let Some(d) = dir {
                let q = look_rotation(d, DVec3::Z);
                node.rotation = Some(json::scene::UnitQuaternion([
                    q.x as f32, q.y as f32, q.z as f32, q.w as f32,
                ]));
            }
            light_nodes.push(node);
        }
        if !lights.is_empty() {
            ext_used.insert("KHR_lights_punctual");
            root.extensions = Some(json::extensions::root::Root {
                khr_lights_punctual: Some(json::extensions::root::KhrLightsPunctual { lights }),
                ..Default::default()
            });
            for n in light_nodes {
                top.push(root.push(n));
            }
        }
        for (span, m) in approximated {
            diags.push(loc.label(Diagnostic::new(codes::LIGHT_APPROXIMATED, m), span, None));
        }
        let falling = scene
            .lights
            .iter()
            .find(|l| !matches!(l.kind, LightKind::Directional { .. }));
        if let Some(s) = falling.map(|l| l.span) {
            diags.push(loc.label(
                Diagnostic::new(
                    codes::LIGHT_APPROXIMATED,
                    "rayshade's lights do not fall off with distance; glTF's point and spot lights do: their intensity is set to match at the scene's centre",
                ),
                s,
                None,
            ));
        }
        not_carried_over(scene, diags, &loc);

        // ---- the root: up axis, scene-wide settings in extras
        let up_rotation = match options.up {
            Up::Y => Some(json::scene::UnitQuaternion([
                -std::f32::consts::FRAC_1_SQRT_2,
                0.0,
                0.0,
                std::f32::consts::FRAC_1_SQRT_2,
            ])),
            Up::Z => None,
        };
        let root_node = root.push(json::Node {
            name: Some("rayshade scene".into()),
            rotation: up_rotation,
            children: Some(top),
            extras: raw(serde_json::json!({"rayshade": {
                "up": match options.up { Up::Y => "rayshade +Z turned to glTF +Y", Up::Z => "+Z kept" },
            }})),
            ..Default::default()
        });
        let scene_index = root.push(json::Scene {
            extensions: None,
            extras: None,
            name: Some("rayshade".into()),
            nodes: vec![root_node],
        });
        root.scene = Some(scene_index);
        let atmosphere: Vec<&str> = scene
            .atmosphere
            .value
            .effects
            .iter()
            .map(|e| match e.kind {
                crate::scene::EffectKind::Fog { .. } => "fog",
                crate::scene::EffectKind::Mist { .. } => "mist",
                crate::scene::EffectKind::Fogdeck { .. } => "fogdeck",
            })
            .collect();
        root.extras = raw(serde_json::json!({"rayshade": {
            "background": scene.options.background.value.to_array(),
            "ambient": scene.ambient.value.to_array(),
            "time": ms.time,
            "atmosphere_index": scene.atmosphere.value.index,
            "atmosphere": atmosphere,
        }}));
        root.extensions_used = ext_used.iter().map(|s| s.to_string()).collect();

        // ---- files
        bin.align();
        let has_bin = !bin.data.is_empty();
        match self.format {
            Format::Glb => {
                if has_bin {
                    root.buffers.push(json::Buffer {
                        byte_length: USize64(bin.data.len() as u64),
                        name: None,
                        uri: None,
                        extensions: None,
                        extras: None,
                    });
                }
                let text = json::serialize::to_vec(&root).map_err(|e| e.to_string())?;
                Ok(vec![OutputFile {
                    path: target.to_path_buf(),
                    bytes: if has_bin {
                        glb_around(text, std::mem::take(&mut bin.data))
                    } else {
                        glb(text, None)
                    },
                }])
            }
            _ => {
                let mut files = Vec::new();
                let mut bin_file = None;
                if has_bin {
                    let uri = if options.embed {
                        format!("data:application/octet-stream;base64,{}", base64(&bin.data))
                    } else {
                        let name = format!(
                            "{}.bin",
                            target
                                .file_stem()
                                .map(|s| s.to_string_lossy().into_owned())
                                .unwrap_or_else(|| "scene".into())
                        );
                        let path: PathBuf = target.with_file_name(&name);
                        bin_file = Some(OutputFile {
                            path,
                            bytes: std::mem::take(&mut bin.data),
                        });
                        uri_escape(&name)
                    };
                    root.buffers.push(json::Buffer {
                        byte_length: USize64(
                            bin_file
                                .as_ref()
                                .map(|b| b.bytes.len())
                                .unwrap_or(bin.data.len()) as u64,
                        ),
                        name: None,
                        uri: Some(uri),
                        extensions: None,
                        extras: None,
                    });
                }
                let text = json::serialize::to_vec_pretty(&root).map_err(|e| e.to_string())?;
                files.push(OutputFile {
                    path: target.to_path_buf(),
                    bytes: text,
                });
                files.extend(bin_file);
                Ok(files)
            }
        }
    }
}

/// The scene-wide things glTF cannot hold, one info each.
fn not_carried_over(scene: &Scene, diags: &mut Diagnostics, loc: &Locator) {
    if let Some(e) = scene.atmosphere.value.effects.first() {
        diags.push(loc.label(
            Diagnostic::new(
                codes::NOT_CARRIED_OVER,
                "atmospheric effects (fog, mist, fogdeck) have no glTF equivalent; they are listed in the file's extras",
            ),
            e.span,
            None,
        ));
    }
    if let Some(s) = scene.surfaces.iter().find(|s| s.translucency > 0.0) {
        diags.push(loc.label(
            Diagnostic::new(
                codes::NOT_CARRIED_OVER,
                "translucency (diffuse transmission) has no core glTF equivalent; it is kept in the material's extras",
            ),
            s.span,
            None,
        ));
    }
    if let Some(span) = scene
        .camera
        .aperture
        .span
        .filter(|_| scene.camera.aperture.value > 0.0)
    {
        diags.push(loc.label(
            Diagnostic::new(
                codes::NOT_CARRIED_OVER,
                "depth of field (aperture) has no glTF equivalent; it is kept in the camera's extras",
            ),
            span,
            None,
        ));
    }
}

/// Packs a glTF binary: header, JSON chunk (space padded), BIN chunk.
/// [`glb`] with a binary chunk, built in the chunk's own allocation (the
/// header and JSON moved in front of it) rather than in a copy: for a large
/// mesh the buffer is most of the memory the export takes.
pub fn glb_around(mut json_bytes: Vec<u8>, mut bin: Vec<u8>) -> Vec<u8> {
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    bin.resize(bin.len().div_ceil(4) * 4, 0);
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut head = Vec::with_capacity(total - bin.len());
    head.extend_from_slice(b"glTF");
    head.extend_from_slice(&2u32.to_le_bytes());
    head.extend_from_slice(&(total as u32).to_le_bytes());
    head.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    head.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    head.extend_from_slice(&json_bytes);
    head.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    head.extend_from_slice(&0x004E_4942u32.to_le_bytes());
    let (h, old) = (head.len(), bin.len());
    bin.resize(old + h, 0);
    bin.copy_within(0..old, h);
    bin[..h].copy_from_slice(&head);
    bin
}

pub fn glb(mut json_bytes: Vec<u8>, bin: Option<&[u8]>) -> Vec<u8> {
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    let bin_len = bin.map(|b| b.len().div_ceil(4) * 4).unwrap_or(0);
    let total = 12 + 8 + json_bytes.len() + if bin.is_some() { 8 + bin_len } else { 0 };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&json_bytes);
    if let Some(b) = bin {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(b);
        out.resize(total, 0);
    }
    out
}

/// Standard base64 with padding.
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        s.push(T[(n >> 18) as usize & 63] as char);
        s.push(T[(n >> 12) as usize & 63] as char);
        s.push(if c.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        s.push(if c.len() > 2 {
            T[n as usize & 63] as char
        } else {
            '='
        });
    }
    s
}

/// Percent-escapes what a relative URI cannot hold.
fn uri_escape(name: &str) -> String {
    let mut s = String::new();
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glb_around_the_buffer_equals_the_copying_glb() {
        for json_len in 0..6 {
            for bin_len in 1..9 {
                let json: Vec<u8> = (0..json_len).map(|i| b'a' + i as u8).collect();
                let bin: Vec<u8> = (0..bin_len).map(|i| i as u8 + 1).collect();
                assert_eq!(
                    glb_around(json.clone(), bin.clone()),
                    glb(json, Some(&bin)),
                    "{json_len} {bin_len}"
                );
            }
        }
    }

    #[test]
    fn base64_matches_rfc4648() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn camera_rotation_looks_down_minus_z() {
        let q = look_rotation(DVec3::new(0.0, 1.0, 0.0), DVec3::Z);
        assert!((q * DVec3::NEG_Z - DVec3::Y).length() < 1e-12);
        assert!((q * DVec3::Y - DVec3::Z).length() < 1e-12);
    }
}
