//! The native pass: rayshade's own values, exactly, in the `extras.rayshade`
//! of the camera, the lights and the glTF scene, for readers that want the
//! scene back (our `.glb → .ray` reader, `converters/gltf/read.rs`).
//!
//! glTF holds the camera and the lights in f32, turned to +Y up, with
//! glTF's units and falloff, and has no place for the background or the
//! render settings; the other passes write what clients show. This pass
//! runs last and adds, beside what they put in the extras, the values as
//! the scene has them (f64, rayshade's +Z-up coordinates). The fields are
//! listed in docs/export.md, "Extras". The nodes pass takes each node's
//! extras from here too (`node_extras`): a CSG object left unevaluated,
//! and the sphere or plane a mesh stands for.

use serde_json::{json, Map, Value};

use super::{raw, Doc};
use crate::proc::scene_mesh::{Analytic, AnalyticKind, MeshNode, MeshScene};
use crate::scene::light::{EffectKind, LightKind, SpotAngles};
use crate::scene::options::FilterKind;
use crate::scene::transform::Affine;
use crate::scene::{Effect, Scene, Setting};

/// Adds the native values to the extras the other passes wrote.
pub(super) fn add_native_extras(doc: &mut Doc, scene: &Scene) {
    if let Some(camera) = doc.root.cameras.first_mut() {
        merge(&mut camera.extras, camera_fields(scene));
    }
    if let Some(lights) = doc
        .root
        .extensions
        .as_mut()
        .and_then(|e| e.khr_lights_punctual.as_mut())
    {
        // The lights pass writes one light per scene light, in order (or
        // the default light alone, already flagged, when there is none).
        for (gltf_light, light) in lights.lights.iter_mut().zip(&scene.lights) {
            merge(&mut gltf_light.extras, light_fields(&light.kind));
        }
    }
    if let Some(s) = doc.root.scene.map(|i| i.value()) {
        if let Some(gltf_scene) = doc.root.scenes.get_mut(s) {
            merge(&mut gltf_scene.extras, scene_fields(scene));
        }
    }
}

/// `extras.rayshade` of an element, with `fields` added (replacing the
/// ones of the same name).
fn merge(extras: &mut gltf_json::Extras, fields: Map<String, Value>) {
    let mut value: Value = extras
        .as_ref()
        .and_then(|r| serde_json::from_str(r.get()).ok())
        .unwrap_or_else(|| json!({}));
    let Some(object) = value.as_object_mut() else {
        return;
    };
    let native = object
        .entry("rayshade")
        .or_insert_with(|| Value::Object(Map::new()));
    if let Some(native) = native.as_object_mut() {
        native.extend(fields);
    }
    *extras = raw(value);
}

fn fields(pairs: impl IntoIterator<Item = (&'static str, Value)>) -> Map<String, Value> {
    pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// The viewing parameters as written (`fov`'s second angle `null` when the
/// scene leaves it to the aspect ratio).
fn camera_fields(scene: &Scene) -> Map<String, Value> {
    let c = &scene.camera;
    fields([
        ("eye", json!(c.eye.value.to_array())),
        ("look", json!(c.look.value.to_array())),
        ("up", json!(c.up.value.to_array())),
        ("fov", json!([c.fov.value.horizontal, c.fov.value.vertical])),
        ("eyesep", json!(c.eyesep.value)),
    ])
}

/// A light's geometry as the scene has it.
fn light_fields(kind: &LightKind) -> Map<String, Value> {
    match kind {
        LightKind::Point { position } => fields([("position", json!(position.to_array()))]),
        LightKind::Directional { direction } => {
            fields([("direction", json!(direction.to_array()))])
        }
        LightKind::Extended { radius, position } => fields([
            ("radius", json!(radius)),
            ("position", json!(position.to_array())),
        ]),
        LightKind::Spot {
            position,
            at,
            coef,
            angles,
        } => fields([
            ("position", json!(position.to_array())),
            ("at", json!(at.to_array())),
            ("coef", json!(coef)),
            (
                "angles",
                json!(angles.map(|SpotAngles { inner, outer }| [inner, outer])),
            ),
        ]),
        LightKind::Area {
            corner,
            u_end,
            u_samples,
            v_end,
            v_samples,
        } => fields([
            ("corner", json!(corner.to_array())),
            ("u_end", json!(u_end.to_array())),
            ("u_samples", json!(u_samples)),
            ("v_end", json!(v_end.to_array())),
            ("v_samples", json!(v_samples)),
        ]),
    }
}

/// The render settings and animation the scene sets (the ones it leaves
/// at their defaults are left out), and the atmosphere's effects.
fn scene_fields(scene: &Scene) -> Map<String, Value> {
    let o = &scene.options;
    let mut render = Map::new();
    let mut set = |key: &str, is_set: bool, value: Value| {
        if is_set {
            render.insert(key.to_string(), value);
        }
    };
    set("window", o.window.is_set(), json!(o.window.value));
    set("crop", o.crop.is_set(), json!(o.crop.value));
    set("sample", o.samples.is_set(), json!(o.samples.value));
    set("jitter", o.jitter.is_set(), json!(o.jitter.value));
    let filter = o.filter.value;
    set(
        "filter",
        o.filter.is_set(),
        json!({
            "kind": match filter.kind { FilterKind::Box => "box", FilterKind::Gauss => "gauss" },
            "width": filter.width,
        }),
    );
    set(
        "contrast",
        o.contrast.is_set(),
        json!(o.contrast.value.to_array()),
    );
    set(
        "cutoff",
        o.cutoff.is_set(),
        json!(o.cutoff.value.to_array()),
    );
    set("maxdepth", o.maxdepth.is_set(), json!(o.maxdepth.value));
    set(
        "shadowtransp",
        !o.shadow_transparency(),
        json!(!o.shadow_transparency()),
    );
    let a = &scene.animation;
    let mut animation = Map::new();
    let mut anim = |key: &str, s: &Setting<f64>| {
        if s.is_set() {
            animation.insert(key.to_string(), json!(s.value));
        }
    };
    anim("starttime", &a.starttime);
    anim("shutter", &a.shutter);
    anim("framelength", &a.framelength);
    if a.frames.is_set() {
        animation.insert("frames".into(), json!(a.frames.value));
    }
    let effects: Vec<Value> = scene
        .atmosphere
        .value
        .effects
        .iter()
        .map(effect_fields)
        .collect();
    fields([
        ("render", Value::Object(render)),
        ("animation", Value::Object(animation)),
        ("ambient_set", json!(scene.ambient.is_set())),
        ("effects", json!(effects)),
    ])
}

/// One atmospheric effect with its parameters.
fn effect_fields(e: &Effect) -> Value {
    match &e.kind {
        EffectKind::Fog { color, thinness } => json!({
            "type": "fog", "color": color.to_array(), "thinness": thinness.to_array(),
        }),
        EffectKind::Mist {
            color,
            thinness,
            zero,
            scale,
        } => json!({
            "type": "mist", "color": color.to_array(), "thinness": thinness.to_array(),
            "zero": zero, "scale": scale,
        }),
        EffectKind::Fogdeck {
            altitude,
            offset,
            scale,
            chaoscale,
            octaves,
            color,
            thinness,
        } => json!({
            "type": "fogdeck", "altitude": altitude, "offset": offset,
            "scale": scale.to_array(), "chaoscale": chaoscale, "octaves": octaves,
            "color": color.to_array(), "thinness": thinness.to_array(),
        }),
    }
}

/// A node's extras: whether it is a CSG object left unevaluated, and the
/// sphere or plane its mesh stands for when nothing on it is textured (a
/// reader can then put the primitive back; a baked texture needs the
/// mesh's own uvs).
pub(super) fn node_extras(ms: &MeshScene, n: &MeshNode) -> gltf_json::Extras {
    let mut native = Map::new();
    if n.csg_unevaluated {
        native.insert("csg_unevaluated".into(), json!(true));
    }
    let untextured = n.mesh.is_some_and(|m| {
        ms.meshes[m as usize]
            .mesh
            .sources
            .iter()
            .all(|s| ms.materials[s.material as usize].baked.is_none())
    });
    if let Some(a) = n.analytic.filter(|_| untextured) {
        native.insert("primitive".into(), analytic_fields(&a));
    }
    if native.is_empty() {
        return None;
    }
    raw(json!({ "rayshade": native }))
}

/// `{"type": "sphere", "radius", "center"}` or `{"type": "plane",
/// "point", "normal"}`, with `transform` (rows and translation, rayshade's
/// convention) when the primitive's coordinates are not the node's.
fn analytic_fields(a: &Analytic) -> Value {
    let mut v = match a.primitive {
        AnalyticKind::Sphere { radius, center } => json!({
            "type": "sphere", "radius": radius, "center": center.to_array(),
        }),
        AnalyticKind::Plane { point, normal } => json!({
            "type": "plane", "point": point.to_array(), "normal": normal.to_array(),
        }),
    };
    if a.to_node != Affine::IDENTITY {
        v["transform"] = json!({ "rows": a.to_node.m, "translate": a.to_node.t });
    }
    v
}
