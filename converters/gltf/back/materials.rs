//! The materials pass: one glTF material per material some mesh uses, the
//! PBR mapping from `converters/material.rs`, baked textures as PNG images;
//! and the environment that stands for rayshade's ambient term.

use std::collections::{HashMap, HashSet};

use gltf_json as json;
use json::extensions::material as ext;
use json::validation::Checked;

use super::view::{Illuminant, Toward, View};
use super::{raw, Doc};
use crate::converters::material::{luminance, out_of_range_note, pbr, Pbr};
use crate::converters::ConvertOptions;
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::proc::scene_mesh::MeshScene;
use crate::render::texture::bake::normal_only;
use crate::scene::texture::TextureKind;
use crate::scene::{Color, NodeId, Scene, Surface, SurfaceId};

/// The materials some triangle uses, in order (a CSG result keeps the
/// sources of operand faces it cut away, such as a disc replaced by a
/// cap).
fn used_materials(ms: &MeshScene) -> Vec<u32> {
    let mut used = Vec::new();
    for m in &ms.meshes {
        let mut seen = vec![false; m.mesh.sources.len()];
        for &s in &m.mesh.tri_source {
            seen[s as usize] = true;
        }
        used.extend(
            (m.mesh.sources.iter().zip(seen))
                .filter(|(_, seen)| *seen)
                .map(|(s, _)| s.material),
        );
    }
    used.sort_unstable();
    used.dedup();
    used
}

/// The share of a PBR material's base colour that is Lambertian diffuse.
fn diffuse_share(p: &Pbr) -> f64 {
    (1.0 - p.metallic) * (1.0 - p.transmission.unwrap_or(0.0))
}

/// rayshade adds `ambient ⊙ A` (A: `light … ambient`) to every point,
/// lit or not: the stand-in for light from everywhere. A uniform
/// environment of radiance L lights a Lambertian surface of base colour ρ
/// to ρ·L (where nothing hides the sky), so the environment is
/// A · Σ w·Y(ambient) / Σ w·Y(ρ_diffuse) over what the camera sees (w: the
/// image share, Y: luminance): the ambient light of the image on average.
/// Returns that colour and the ratio, for the per-surface notes.
pub(super) fn environment(scene: &Scene, ms: &MeshScene, view: &View) -> ([f64; 3], f64) {
    let a = scene.ambient.value;
    let (mut amb, mut rho) = (0.0, 0.0);
    for mi in used_materials(ms) {
        let surf = scene.surface(ms.materials[mi as usize].surface);
        let p = pbr(surf);
        let y_rho =
            luminance([p.base_color[0], p.base_color[1], p.base_color[2]]) * diffuse_share(&p);
        // Each material counts alike when the camera sees nothing.
        let w = if view.is_empty() {
            1.0
        } else {
            view.material_weight(mi)
        };
        amb += w * luminance(surf.ambient.to_array());
        rho += w * y_rho;
    }
    let ratio = if rho > 0.0 && amb.is_finite() {
        amb / rho
    } else {
        0.0
    };
    ([a.r * ratio, a.g * ratio, a.b * ratio], ratio)
}

/// The diffuse colour of each opaque material that, lit as the export
/// lights it (the lights with their falloff, the environment), best gives
/// what rayshade shades it on the samples in view: rayshade adds
/// `ambient ⊙ A` and `diffuse · Σ cos·C` (no falloff), PBR gives
/// `ρ · (environment + Σ cos·C·d̄²/d²)`; ρ is the least-squares fit per
/// channel. A material the camera does not see keeps its diffuse colour,
/// and so does one whose rayshade ambient is the environment's share of
/// its diffuse (then the fit is the diffuse colour itself, up to the
/// falloff).
///
/// Also returns the gain on the point and spot lights' intensities: when a
/// material covering at least [`GAIN_SHARE`] of what the camera sees would
/// need a base colour above 1 (it is far from the lights, which rayshade
/// does not dim with distance), the lights are raised until it does not
/// (at most [`MAX_GAIN`]), and the fit lowers the nearer materials'
/// colours instead.
pub(super) fn fitted_diffuse(
    scene: &Scene,
    ms: &MeshScene,
    view: &View,
    lights: &[Illuminant],
    environment: [f64; 3],
) -> (HashMap<u32, [f64; 3]>, f64) {
    let sums = fit_sums(scene, ms, view, lights, environment);
    let total: f64 = sums.iter().flatten().map(|s| s.share).sum();
    let falloff = lights
        .iter()
        .any(|l| matches!(l.toward, Toward::Position(_)));
    let gain = if falloff {
        sums.iter()
            .flatten()
            .filter(|s| s.share >= GAIN_SHARE * total)
            .filter_map(|s| s.fit(1.0))
            .map(|r| r[0].max(r[1]).max(r[2]))
            .fold(1.0, f64::max)
            .min(MAX_GAIN)
    } else {
        1.0
    };
    let clamped = (sums.iter().enumerate())
        .filter_map(|(m, s)| Some((m as u32, s.as_ref()?.fit(gain)?)))
        .map(|(m, r)| (m, r.map(|c| c.clamp(0.0, 1.0))))
        .collect();
    (clamped, gain)
}

/// The share of the view a material must cover to raise the point lights.
const GAIN_SHARE: f64 = 0.02;

/// The most the point lights are raised by.
const MAX_GAIN: f64 = 100.0;

/// An opaque material's share of the view and the sums of its
/// least-squares fit, per channel, over its samples: with the target t
/// (rayshade's shading) and the basis b + g·q (b: the environment and the
/// directional lights, q: the point lights with their falloff, g: the
/// gain on them), Σ w·b·t, Σ w·q·t, Σ w·b², Σ w·b·q and Σ w·q², so that
/// the fit for any gain comes from one pass over the samples.
#[derive(Default)]
struct FitSums {
    share: f64,
    bt: [f64; 3],
    qt: [f64; 3],
    bb: [f64; 3],
    bq: [f64; 3],
    qq: [f64; 3],
}

impl FitSums {
    /// The unclamped least-squares fit with the point lights' intensities
    /// times `gain`; `None` when a channel has nothing to fit by.
    fn fit(&self, gain: f64) -> Option<[f64; 3]> {
        let den =
            [0, 1, 2].map(|c| self.bb[c] + 2.0 * gain * self.bq[c] + gain * gain * self.qq[c]);
        if !den.iter().all(|&d| d > 0.0 && d.is_finite()) {
            return None;
        }
        Some([0, 1, 2].map(|c| ((self.bt[c] + gain * self.qt[c]) / den[c]).max(0.0)))
    }
}

/// The [`FitSums`] of each material, by its number in the mesh scene
/// (`None` for a transparent or unseen one).
fn fit_sums(
    scene: &Scene,
    ms: &MeshScene,
    view: &View,
    lights: &[Illuminant],
    environment: [f64; 3],
) -> Vec<Option<FitSums>> {
    let a = scene.ambient.value.to_array();
    let eye = view.eye;
    // Per opaque material: rayshade's ambient term ambient ⊙ A and its
    // diffuse colour (`None` for a transparent one).
    let terms: Vec<Option<([f64; 3], [f64; 3])>> = (ms.materials.iter())
        .map(|m| {
            let surf = scene.surface(m.surface);
            let ka = surf.ambient.to_array();
            (surf.transp <= 0.0).then(|| {
                let kd = surf.diffuse.to_array().map(|c| c.clamp(0.0, 1.0));
                ([ka[0] * a[0], ka[1] * a[1], ka[2] * a[2]], kd)
            })
        })
        .collect();
    let mut sums: Vec<Option<FitSums>> = (0..ms.materials.len()).map(|_| None).collect();
    for s in view.samples() {
        let Some(Some((ka_a, kd))) = terms.get(s.material as usize) else {
            continue;
        };
        // Σ cos·C of all lights (rayshade's), of the directional ones and
        // of the point ones with their falloff.
        let (mut g, mut directional, mut point) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for l in lights {
            if let Some((cos, falloff)) = l.at(&s, eye) {
                for c in 0..3 {
                    g[c] += cos * l.color[c];
                    match l.toward {
                        Toward::Position(_) => point[c] += cos * l.color[c] * falloff,
                        Toward::Direction(_) => directional[c] += cos * l.color[c],
                    }
                }
            }
        }
        let e = sums[s.material as usize].get_or_insert_with(FitSums::default);
        e.share += s.weight;
        let w = s.weight;
        for c in 0..3 {
            let t = ka_a[c] + kd[c] * g[c];
            let (b, q) = (environment[c] + directional[c], point[c]);
            e.bt[c] += w * b * t;
            e.qt[c] += w * q * t;
            e.bb[c] += w * b * b;
            e.bq[c] += w * b * q;
            e.qq[c] += w * q * q;
        }
    }
    sums
}

/// What the fit changed, when it is more than a fifth.
fn fit_note(surf: &Surface, fitted: [f64; 3]) -> Option<String> {
    let kd = surf.diffuse.to_array().map(|c| c.clamp(0.0, 1.0));
    let (y0, y1) = (luminance(kd), luminance(fitted));
    if (y1 - y0).abs() <= 0.2 * y0.max(0.02) {
        return None;
    }
    let [r, g, b] = fitted;
    Some(format!(
        "PBR has one colour for lit and unlit parts where rayshade has ambient and diffuse: its diffuse colour is {r:.3} {g:.3} {b:.3} (the best fit to rayshade's shading of what the camera sees, with the converted lights and the environment)"
    ))
}

/// One diagnostic for what a surface's mapping approximates.
fn report_surface(
    diags: &mut Diagnostics,
    loc: &Locator,
    id: SurfaceId,
    surf: &Surface,
    notes: &[String],
) {
    if notes.is_empty() {
        return;
    }
    let name = match &surf.name {
        Some(n) => format!("surface `{n}`"),
        None if id.0 == 0 => "the default surface".to_string(),
        None => "this surface".to_string(),
    };
    let d = Diagnostic::new(
        codes::MATERIAL_APPROXIMATED,
        format!("{name} is approximated in glTF: {}", notes.join("; ")),
    );
    diags.push(loc.label(d, surf.span, None));
}

/// Why texture `kind` of node `node` is not baked into a material textured
/// by `chain`.
fn not_baked_because(
    ms: &MeshScene,
    options: &ConvertOptions,
    chain: &[NodeId],
    node: NodeId,
    kind: &TextureKind,
) -> String {
    if options.bake_textures.is_none() {
        return "baking is off (--no-bake)".into();
    }
    if let Some(why) = ms.not_baked.get(&node) {
        return why.clone();
    }
    if let Some(why) = chain.iter().find_map(|n| ms.not_baked.get(n)) {
        return format!("a texture on the way up cannot be baked, so none is: {why}");
    }
    if chain
        .iter()
        .flat_map(|&n| ms.textures_of(n))
        .all(|t| normal_only(&t.kind))
    {
        return format!(
            "`{}` changes only the shading normal, and normals are not baked",
            kind.name()
        );
    }
    "only primitives are baked, and this is a CSG result".into()
}

/// Writes the materials some mesh uses; the result maps the mesh scene's
/// material numbers to glTF materials.
pub(super) fn write_materials(
    doc: &mut Doc,
    scene: &Scene,
    ms: &MeshScene,
    options: &ConvertOptions,
    fitted: &HashMap<u32, [f64; 3]>,
    diags: &mut Diagnostics,
    loc: &Locator,
) -> Result<HashMap<u32, json::Index<json::Material>>, String> {
    let mut material_index = HashMap::new();
    // Equal materials (two textured nodes baked to one image) and images
    // are written once.
    let mut written: HashMap<String, json::Index<json::Material>> = HashMap::new();
    let mut textures: HashMap<u32, json::texture::Info> = HashMap::new();
    let mut reported_textures: HashSet<NodeId> = Default::default();
    let mut reported_surfaces: HashSet<SurfaceId> = Default::default();
    for mi in used_materials(ms) {
        let mref = &ms.materials[mi as usize];
        let surf = scene.surface(mref.surface);
        let fit = fitted.get(&mi).copied();
        let p = match fit {
            Some(kd) => pbr(&Surface {
                diffuse: Color::new(kd[0], kd[1], kd[2]),
                ..surf.clone()
            }),
            None => pbr(surf),
        };
        if reported_surfaces.insert(mref.surface) {
            let mut notes = p.approximations.clone();
            // The fit replaced the diffuse colour: say what the surface's
            // own colours were beyond (the fitted one is within 0–1).
            if let Some(n) = out_of_range_note(surf).filter(|_| fit.is_some()) {
                if !notes.contains(&n) {
                    notes.push(n);
                }
            }
            notes.extend(fit.and_then(|kd| fit_note(surf, kd)));
            report_surface(diags, loc, mref.surface, surf, &notes);
        }
        let extensions = material_extensions(doc, &p);
        let name = match &surf.name {
            Some(n) => n.to_string(),
            None if mref.surface.0 == 0 => "default".to_string(),
            None => format!("surface {}", mref.surface.0),
        };
        let mut extras = surface_extras(surf, &p);
        // A baked material carries its textures in an image.
        let base_texture = match mref.baked.filter(|&i| (i as usize) < ms.images.len()) {
            Some(i) => match textures.get(&i) {
                Some(t) => Some(t.clone()),
                None => {
                    let t = baked_texture(doc, &ms.images[i as usize])?;
                    textures.insert(i, t.clone());
                    Some(t)
                }
            },
            None => None,
        };
        for &tn in &mref.textured_by {
            if base_texture.is_none() && reported_textures.insert(tn) {
                // A missing image was reported when the scene was read.
                for t in ms.textures_of(tn).iter().filter(|t| !t.image_not_found()) {
                    let why = not_baked_because(ms, options, &mref.textured_by, tn, &t.kind);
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
        let (baked_names, dropped_names) = ms.texture_names(mref, base_texture.is_some());
        for (key, names) in [
            ("textures_baked", baked_names),
            ("textures_dropped", dropped_names),
        ] {
            if !names.is_empty() {
                extras[key] = serde_json::json!(names);
            }
        }
        // A baked image holds the textured diffuse colour: the fit scales
        // it (within glTF's factor range of 0 to 1).
        let base_factor = match (&base_texture, fit) {
            (Some(_), Some(kd)) => {
                let d = surf.diffuse.to_array();
                let f = [0, 1, 2].map(|c| {
                    if d[c] > 0.0 {
                        (kd[c] / d[c]).min(1.0)
                    } else {
                        1.0
                    }
                });
                [f[0], f[1], f[2], 1.0]
            }
            (Some(_), None) => [1.0; 4],
            (None, _) => p.base_color,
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
            // Ambient is the scene's environment, not an emission.
            emissive_factor: json::material::EmissiveFactor([0.0; 3]),
            extensions,
            extras: raw(serde_json::json!({ "rayshade": extras })),
        };
        let key = serde_json::to_string(&mat).map_err(|e| e.to_string())?;
        let index = match written.get(&key) {
            Some(&i) => i,
            None => {
                let i = doc.root.push(mat);
                written.insert(key, i);
                i
            }
        };
        material_index.insert(mi, index);
    }
    Ok(material_index)
}

/// The material extensions `p` needs (recorded as used), or `None`.
fn material_extensions(doc: &mut Doc, p: &Pbr) -> Option<ext::Material> {
    let mut e = ext::Material::default();
    if let Some((factor, color)) = p.specular {
        e.specular = Some(ext::Specular {
            specular_factor: ext::SpecularFactor(factor as f32),
            specular_texture: None,
            specular_color_factor: ext::SpecularColorFactor(color.map(|c| c as f32)),
            specular_color_texture: None,
            extras: None,
        });
        doc.ext_used.insert("KHR_materials_specular");
    }
    if let Some(ior) = p.ior {
        e.ior = Some(ext::Ior {
            ior: ext::IndexOfRefraction(ior as f32),
            extras: None,
        });
        doc.ext_used.insert("KHR_materials_ior");
    }
    if let Some(t) = p.transmission {
        e.transmission = Some(ext::Transmission {
            transmission_factor: ext::TransmissionFactor(t as f32),
            transmission_texture: None,
            extras: None,
        });
        doc.ext_used.insert("KHR_materials_transmission");
    }
    if let Some((color, dist)) = p.volume {
        e.volume = Some(ext::Volume {
            thickness_factor: ext::ThicknessFactor(1.0),
            thickness_texture: None,
            attenuation_distance: ext::AttenuationDistance(dist as f32),
            attenuation_color: ext::AttenuationColor(color.map(|c| c as f32)),
            extras: None,
        });
        doc.ext_used.insert("KHR_materials_volume");
    }
    let any =
        e.specular.is_some() || e.ior.is_some() || e.transmission.is_some() || e.volume.is_some();
    any.then_some(e)
}

/// The rayshade surface as it was, for readers that want it back.
fn surface_extras(surf: &Surface, p: &Pbr) -> serde_json::Value {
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
    extras
}

/// A baked image as a PNG in the buffer, with its sampler and texture.
fn baked_texture(
    doc: &mut Doc,
    img: &crate::proc::bake::BakedImage,
) -> Result<json::texture::Info, String> {
    let png = crate::proc::bake::encode_png(img)?;
    doc.bin.align();
    let view = doc.push_view(&png, None);
    let image = doc.root.push(json::Image {
        buffer_view: Some(view),
        mime_type: Some(json::image::MimeType("image/png".into())),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });
    let sampler = doc.root.push(json::texture::Sampler {
        mag_filter: Some(Checked::Valid(json::texture::MagFilter::Linear)),
        min_filter: Some(Checked::Valid(json::texture::MinFilter::Linear)),
        wrap_s: Checked::Valid(json::texture::WrappingMode::ClampToEdge),
        wrap_t: Checked::Valid(json::texture::WrappingMode::ClampToEdge),
        ..Default::default()
    });
    let texture = doc.root.push(json::Texture {
        name: None,
        sampler: Some(sampler),
        source: image,
        extensions: None,
        extras: None,
    });
    Ok(json::texture::Info {
        index: texture,
        tex_coord: 0,
        extensions: None,
        extras: None,
    })
}
