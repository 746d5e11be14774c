//! The glTF 2.0 writer (`.glb`, `.gltf` + `.bin`, `.gltf` embedded), built
//! on the `gltf-json` document model.
//!
//! Layout: one root node turns rayshade's +Z up onto glTF's +Y (unless
//! `--up z`); under it the mesh scene's tree (one node per aggregate,
//! instance and sphere, names from named objects), the camera and the
//! lights. Meshes shared by several nodes are written once. Positions are
//! f32 relative to their node (large offsets live in the node's
//! translation); uv's v is flipped (glTF's v runs down the image).
//!
//! One pass per concern, in the order they fill the document: materials
//! (`materials.rs`, which also puts baked images in the buffer), meshes and
//! accessors (`meshes.rs`), nodes (`nodes.rs`), camera and lights
//! (`lights.rs`), then the scene root and the files (here); last, the
//! native values for readers (`native.rs`). `view.rs`
//! samples what the camera sees, which the light intensities and the
//! environment standing for ambient are chosen by.

mod lights;
mod materials;
mod meshes;
mod native;
mod nodes;
mod view;

pub use lights::BLENDER_LUMENS_PER_WATT;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use gltf_json as json;
use json::validation::{Checked, USize64};

use crate::converters::{Backend, ConvertOptions, Format, LightsFor, OutputFile, Up};
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::proc::scene_mesh::MeshScene;
use crate::scene::Scene;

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

/// The document the passes fill: the glTF root, its one binary buffer and
/// the extensions used so far.
struct Doc {
    root: json::Root,
    bin: Bin,
    ext_used: BTreeSet<&'static str>,
}

fn raw(v: serde_json::Value) -> json::Extras {
    serde_json::value::to_raw_value(&v).ok()
}

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quat(q: DQuat) -> json::scene::UnitQuaternion {
    json::scene::UnitQuaternion([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

impl Doc {
    fn new() -> Doc {
        Doc {
            root: json::Root {
                asset: json::Asset {
                    generator: Some(format!("rayshade {} convert", env!("CARGO_PKG_VERSION"))),
                    version: "2.0".into(),
                    copyright: None,
                    extensions: None,
                    extras: None,
                    min_version: None,
                },
                ..Default::default()
            },
            bin: Bin { data: Vec::new() },
            ext_used: BTreeSet::new(),
        }
    }

    fn push_view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        self.bin.align();
        let start = self.bin.data.len();
        self.bin.data.extend_from_slice(bytes);
        self.view_from(start, target)
    }

    /// A view of the buffer from `start` (4-aligned) to its end.
    fn view_from(
        &mut self,
        start: usize,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64((self.bin.data.len() - start) as u64),
            byte_offset: Some(USize64(start as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: None,
        })
    }

    fn push_accessor(
        &mut self,
        view: json::Index<json::buffer::View>,
        count: usize,
        component: json::accessor::ComponentType,
        ty: json::accessor::Type,
        min: Option<serde_json::Value>,
        max: Option<serde_json::Value>,
    ) -> json::Index<json::Accessor> {
        self.root.push(json::Accessor {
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
        let mut doc = Doc::new();
        let view = view::view_samples(scene, ms);
        let (environment, _) = materials::environment(scene, ms, &view);
        let light_fit = lights::Fit::new(scene, ms, &view);
        let illuminants = lights::illuminants(&light_fit);
        let (fitted, gain) = materials::fitted_diffuse(scene, ms, &view, &illuminants, environment);
        let material_index =
            materials::write_materials(&mut doc, scene, ms, options, &fitted, diags, &loc)?;
        let mesh_index = meshes::write_meshes(&mut doc, ms, &material_index);
        let mut top = nodes::write_nodes(&mut doc, ms, &mesh_index);
        top.extend(lights::write_camera(&mut doc, scene, ms));
        top.extend(lights::write_lights(
            &mut doc,
            scene,
            &light_fit,
            lights::Scale {
                gain,
                lights_for: options.lights_for,
            },
            diags,
            &loc,
        ));
        not_carried_over(scene, environment, diags, &loc);
        write_scene_root(&mut doc, scene, ms, options, environment, top);
        native::add_native_extras(&mut doc, scene);
        self.files(doc, options, target)
    }
}

/// The version of the scene's `extras.rayshade` object (docs/export.md,
/// "Scene extras"): raised when a field changes meaning or goes away.
pub const SCENE_EXTRAS_SCHEMA: u32 = 1;

/// The root node (the up axis), the glTF scene, and the scene-wide
/// settings in the scene's extras, where Blender's importer (custom
/// properties of the scene) and three.js's GLTFLoader (`scene.userData`)
/// hand them to the user.
fn write_scene_root(
    doc: &mut Doc,
    scene: &Scene,
    ms: &MeshScene,
    options: &ConvertOptions,
    environment: [f64; 3],
    top: Vec<json::Index<json::Node>>,
) {
    let up_rotation = match options.up {
        Up::Y => Some(json::scene::UnitQuaternion([
            -std::f32::consts::FRAC_1_SQRT_2,
            0.0,
            0.0,
            std::f32::consts::FRAC_1_SQRT_2,
        ])),
        Up::Z => None,
    };
    let root = &mut doc.root;
    let root_node = root.push(json::Node {
        name: Some("rayshade scene".into()),
        rotation: up_rotation,
        children: Some(top),
        extras: raw(serde_json::json!({"rayshade": {
            "up": match options.up { Up::Y => "rayshade +Z turned to glTF +Y", Up::Z => "+Z kept" },
        }})),
        ..Default::default()
    });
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
    let scene_index = root.push(json::Scene {
        extensions: None,
        extras: raw(serde_json::json!({"rayshade": {
            "schema": SCENE_EXTRAS_SCHEMA,
            "background": scene.options.background.value.to_array(),
            "ambient": scene.ambient.value.to_array(),
            "environment": environment,
            "lights_for": match options.lights_for {
                LightsFor::Viewers => "viewers",
                LightsFor::Blender => "blender",
            },
            "up": match options.up { Up::Y => "y", Up::Z => "z" },
            "time": ms.time,
            "atmosphere_index": scene.atmosphere.value.index,
            "atmosphere": atmosphere,
        }})),
        name: Some("rayshade".into()),
        nodes: vec![root_node],
    });
    root.scene = Some(scene_index);
    root.extensions_used = doc.ext_used.iter().map(|s| s.to_string()).collect();
}

impl GltfWriter {
    /// The finished document as the files of `self.format`.
    fn files(
        &self,
        doc: Doc,
        options: &ConvertOptions,
        target: &Path,
    ) -> Result<Vec<OutputFile>, String> {
        let Doc {
            mut root, mut bin, ..
        } = doc;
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
fn not_carried_over(scene: &Scene, environment: [f64; 3], diags: &mut Diagnostics, loc: &Locator) {
    if let Some(e) = scene.atmosphere.value.effects.first() {
        diags.push(loc.label(
            Diagnostic::new(
                codes::NOT_CARRIED_OVER,
                "atmospheric effects (fog, mist, fogdeck) have no glTF equivalent; they are listed in the scene's extras",
            ),
            e.span,
            None,
        ));
    }
    let ambient_surface = scene
        .surfaces
        .iter()
        .find(|s| s.ambient.r.max(s.ambient.g).max(s.ambient.b) > 0.0);
    if let Some(s) = ambient_surface.filter(|_| environment.iter().any(|&c| c > 0.0)) {
        let [r, g, b] = environment;
        let d = Diagnostic::new(
            codes::NOT_CARRIED_OVER,
            format!(
                "rayshade's ambient term has no glTF equivalent (an emission would light the surface where rayshade's lights leave it in shadow): it becomes the scene's `environment` in extras, {r:.3} {g:.3} {b:.3}, a uniform light from everywhere that Blender's world or three.js's AmbientLight can take (docs/export.md)"
            ),
        );
        diags.push(match scene.ambient.span {
            Some(span) => loc.label(d, span, None),
            None => loc.label(d, s.span, None),
        });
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
        use lights::look_rotation;
        let q = look_rotation(DVec3::new(0.0, 1.0, 0.0), DVec3::Z);
        assert!((q * DVec3::NEG_Z - DVec3::Y).length() < 1e-12);
        assert!((q * DVec3::Y - DVec3::Z).length() < 1e-12);
    }
}
