//! The camera and lights pass: the camera node and one KHR_lights_punctual
//! light per rayshade light (or the default light when there is none).
//!
//! The intensities (derivation in docs/export.md, "Lights"): rayshade
//! shades a diffuse surface `kd · cos θ · C` whatever the distance; a glTF
//! viewer shows the luminance `ρ/π · E`, with the illuminance E = I cos θ
//! for a directional light of I lux and E = I cos θ / d² for a point light
//! of I candela. With ρ = kd: a directional light gets I = π C, a point
//! light I = π C d̄², d̄² the inverse of the mean of 1/d² over what the
//! camera sees of the surfaces it lights, so that the image is as bright
//! on average. Blender's Standard import divides lux and candela by 683
//! (lm/W) on the way to its W/m² and W: for it everything is 683 times
//! more.

use glam::DVec3;
use gltf_json as json;
use json::extensions::scene::khr_lights_punctual as klp;
use json::validation::Checked;

use super::view::{field_of_view, mean_inverse_square, FieldOfView, Illuminant, Toward, View};
use super::{f3, quat, raw, Doc};
use crate::converters::LightsFor;
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::proc::scene_mesh::MeshScene;
use crate::scene::light::LightKind;
use crate::scene::transform::normalize_like_reference;
use crate::scene::{Color, Scene};
use crate::span::Span;

/// Luminous efficacy Blender's glTF importer assumes (`PBR_WATTS_TO_LUMENS`
/// in io_scene_gltf2): lux / 683 = W/m², candela · 4π / 683 = W.
pub const BLENDER_LUMENS_PER_WATT: f64 = 683.0;

/// A light colour as glTF's normalised colour and a strength (its largest
/// channel).
fn color_intensity(c: Color) -> ([f32; 3], f64) {
    let m = c.r.max(c.g).max(c.b);
    if m.is_nan() || m <= 0.0 || !m.is_finite() {
        return ([1.0; 3], 0.0);
    }
    (
        [(c.r / m) as f32, (c.g / m) as f32, (c.b / m) as f32].map(|x| x.clamp(0.0, 1.0)),
        m,
    )
}

/// A rotation whose local −Z points along `dir` (glTF cameras and lights
/// look down −Z), with local +Y as close to `up` as possible.
pub(super) fn look_rotation(dir: DVec3, up: DVec3) -> glam::DQuat {
    let f = dir.normalize_or_zero();
    let mut r = f.cross(up);
    if r.length_squared() < 1e-20 {
        r = f.any_orthonormal_vector();
    }
    let r = r.normalize();
    let s = r.cross(f);
    let m = glam::DMat3::from_cols(r, s, -f);
    glam::DQuat::from_mat3(&m).normalize()
}

/// Writes the camera and its node; `None` when the view is degenerate.
pub(super) fn write_camera(
    doc: &mut Doc,
    scene: &Scene,
    ms: &MeshScene,
) -> Option<json::Index<json::Node>> {
    let cam = &scene.camera;
    let (eye, look, up) = (cam.eye.value, cam.look.value, cam.up.value);
    let res = scene.options.screen.value;
    let FieldOfView { hfov, vfov, th, tv } =
        field_of_view(scene).filter(|_| (look - eye).length() > 0.0)?;
    let size = ms
        .world_bounds
        .size()
        .max_element()
        .max((look - eye).length());
    let c = doc.root.push(json::Camera {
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
    Some(doc.root.push(json::Node {
        name: Some("camera".into()),
        camera: Some(c),
        translation: Some(f3(eye)),
        rotation: Some(quat(q)),
        ..Default::default()
    }))
}

/// A light as glTF sees it.
struct Punctual {
    ty: klp::Type,
    position: Option<DVec3>,
    direction: Option<DVec3>,
    /// Lux (directional) or candela (the others), for the viewers' scale.
    intensity: f64,
    spot: Option<klp::Spot>,
}

/// The cone half-angle where glTF's smooth edge (a smoothstep from the
/// outer cone's cosine to 1) falls to one half as rayshade's cos^coef
/// does: cos θ½ = 0.5^(1/coef), and the smoothstep is ½ half-way, so
/// cos(outer) = 2 cos θ½ − 1 (at most 90°).
fn spot_outer_for(coef: f64) -> f64 {
    if !(coef.is_finite() && coef > 0.0) {
        return std::f64::consts::FRAC_PI_2;
    }
    let half = 0.5f64.powf(1.0 / coef);
    (2.0 * half - 1.0).clamp(0.0, 1.0).acos()
}

/// What the lights' intensities are chosen by: the scene's lights (or the
/// default one), each with the mean 1/d² over what the camera sees from
/// its place (once, for the materials' fit and the lights pass).
pub(super) struct Fit {
    lights: Vec<SceneLight>,
    /// For each light with a place, ⟨1/d²⟩ from it; 1 for a directional
    /// one.
    inv_d2: Vec<f64>,
}

impl Fit {
    pub fn new(scene: &Scene, ms: &MeshScene, view: &View) -> Fit {
        let center = if ms.world_bounds.is_empty() {
            DVec3::ZERO
        } else {
            ms.world_bounds.center()
        };
        let lights = scene_lights(scene);
        // With nothing in view, the distance to the centre of the scene.
        let inv_d2 = (lights.iter())
            .map(|l| match light_position(&l.1) {
                Some(pos) => mean_inverse_square(view, pos)
                    .unwrap_or_else(|| 1.0 / (pos - center).length_squared().max(1e-12)),
                None => 1.0,
            })
            .collect();
        Fit { lights, inv_d2 }
    }
}

/// Where a light that falls off in glTF is put: its position, an area
/// light's centre; `None` for a directional light.
fn light_position(kind: &LightKind) -> Option<DVec3> {
    match kind {
        LightKind::Point { position }
        | LightKind::Extended { position, .. }
        | LightKind::Spot { position, .. } => Some(*position),
        LightKind::Directional { .. } => None,
        LightKind::Area {
            corner,
            u_end,
            v_end,
            ..
        } => Some(*corner + (*u_end - *corner) * 0.5 + (*v_end - *corner) * 0.5),
    }
}

/// The punctual light standing for `kind` of brightness `strength`, a
/// point light's candela I = π C / ⟨1/d²⟩ (`inv_d2`): those that give the
/// surfaces in view the mean irradiance π C of rayshade's light, without
/// falloff. What it cannot express is pushed onto `approximated` (when
/// the light has a place in the source).
fn punctual(
    kind: &LightKind,
    strength: f64,
    inv_d2: f64,
    span: Option<Span>,
    approximated: &mut Vec<(Span, String)>,
) -> Punctual {
    let mut note = |m: String| {
        if let Some(s) = span {
            approximated.push((s, m));
        }
    };
    let point = |p: DVec3| Punctual {
        ty: klp::Type::Point,
        position: Some(p),
        direction: None,
        intensity: std::f64::consts::PI * strength / inv_d2,
        spot: None,
    };
    match kind {
        LightKind::Point { position } => point(*position),
        LightKind::Directional { direction } => Punctual {
            ty: klp::Type::Directional,
            position: None,
            direction: Some(-normalize_like_reference(*direction).0),
            intensity: std::f64::consts::PI * strength,
            spot: None,
        },
        LightKind::Extended { radius, position } => {
            note(format!(
                "an extended light of radius {radius} becomes a point light (no soft shadows)"
            ));
            point(*position)
        }
        LightKind::Spot {
            position,
            at,
            coef,
            angles,
        } => {
            let (inner, outer) = match angles {
                Some(a) => (a.inner.to_radians(), a.outer.to_radians()),
                None => (0.0, spot_outer_for(*coef)),
            };
            let outer = outer.clamp(1e-4, std::f64::consts::FRAC_PI_2);
            let inner = inner.clamp(0.0, outer * 0.999);
            note(format!(
                "a spot light's cos^{coef} falloff is not expressible; glTF's smooth cone edge is used (outer half-angle {:.1}°)",
                outer.to_degrees()
            ));
            Punctual {
                ty: klp::Type::Spot,
                direction: Some(*at - *position),
                spot: Some(klp::Spot {
                    inner_cone_angle: inner as f32,
                    outer_cone_angle: outer as f32,
                }),
                ..point(*position)
            }
        }
        LightKind::Area { .. } => {
            note(
                "an area light becomes a point light at its centre (glTF has no area lights)"
                    .into(),
            );
            point(light_position(kind).unwrap_or_default())
        }
    }
}

/// A light to write: colour, kind, noshadow and span (`None` for the
/// default light).
type SceneLight = (Color, LightKind, bool, Option<Span>);

/// The scene's lights, or the reference's default light when there is
/// none.
fn scene_lights(scene: &Scene) -> Vec<SceneLight> {
    if scene.lights.is_empty() {
        let default_light = LightKind::Directional {
            direction: DVec3::new(1.0, -1.0, 1.0),
        };
        return vec![(Color::gray(1.0), default_light, false, None)];
    }
    scene
        .lights
        .iter()
        .map(|l| (l.color, l.kind.clone(), l.noshadow, Some(l.span)))
        .collect()
}

/// The lights as the export writes them, for the material fit.
pub(super) fn illuminants(fit: &Fit) -> Vec<Illuminant> {
    (fit.lights.iter().zip(&fit.inv_d2))
        .filter_map(|((color, kind, _, _), &inv_d2)| {
            let (_, strength) = color_intensity(*color);
            let light = punctual(kind, strength, inv_d2, None, &mut Vec::new());
            let toward = match (light.position, light.direction) {
                (Some(p), _) => Toward::Position(p),
                (None, Some(d)) => Toward::Direction(-d.normalize_or_zero()),
                (None, None) => return None,
            };
            let d2 = if strength > 0.0 {
                light.intensity / (std::f64::consts::PI * strength)
            } else {
                1.0
            };
            Some(Illuminant {
                toward,
                color: color.to_array(),
                d2,
            })
        })
        .collect()
}

/// What the export does about rayshade's lights not falling off.
fn falloff_note(gain: f64) -> String {
    let mut m = "rayshade's lights do not fall off with distance; glTF's point and spot lights do: their intensity gives what the camera sees the light rayshade gives it on average, nearer parts brighter and farther ones darker".to_string();
    if gain > 1.0 {
        m.push_str(&format!(
            "; raised {gain:.2}× so that the farthest surfaces in view can reach their shading with a base colour of at most 1, the nearer ones' colours lowered to match"
        ));
    }
    m
}

/// The scale the intensities are written on.
pub(super) struct Scale {
    /// The raise of the point and spot lights, from the materials' fit.
    pub gain: f64,
    /// Whose units (`--lights-for`).
    pub lights_for: LightsFor,
}

/// Writes the lights and their nodes on `scale`; returns the nodes.
pub(super) fn write_lights(
    doc: &mut Doc,
    scene: &Scene,
    fit: &Fit,
    scale: Scale,
    diags: &mut Diagnostics,
    loc: &Locator,
) -> Vec<json::Index<json::Node>> {
    let Scale { gain, lights_for } = scale;
    let mut lights = Vec::new();
    let mut light_nodes = Vec::new();
    let units = match lights_for {
        LightsFor::Viewers => 1.0,
        LightsFor::Blender => BLENDER_LUMENS_PER_WATT,
    };
    let mut approximated: Vec<(Span, String)> = Vec::new();
    for (i, ((color, kind, noshadow, span), &inv_d2)) in
        fit.lights.iter().zip(&fit.inv_d2).enumerate()
    {
        let (color, noshadow, span) = (*color, *noshadow, *span);
        let (rgb, strength) = color_intensity(color);
        let light = punctual(kind, strength, inv_d2, span, &mut approximated);
        if let Some(s) = span.filter(|_| noshadow) {
            approximated.push((
                s,
                "`noshadow`: glTF lights have no shadow switch, so clients cast this light's shadows (it is kept in the light's extras)".into(),
            ));
        }
        // Lights that fall off are raised by the materials' fit.
        let light_gain = if light.position.is_some() { gain } else { 1.0 };
        let name = format!("{} light {}", kind.name(), i + 1);
        lights.push(klp::Light {
            color: rgb,
            extensions: None,
            extras: raw(serde_json::json!({"rayshade": {
                "kind": kind.name(), "color": color.to_array(), "noshadow": noshadow,
                "default": span.is_none(),
            }})),
            intensity: (light.intensity * units * light_gain) as f32,
            name: Some(name.clone()),
            range: None,
            spot: light.spot,
            type_: Checked::Valid(light.ty),
        });
        let mut node = json::Node {
            name: Some(name),
            extensions: Some(json::extensions::scene::Node {
                khr_lights_punctual: Some(klp::KhrLightsPunctual {
                    light: json::Index::new(i as u32),
                }),
                ..Default::default()
            }),
            ..Default::default()
        };
        if let Some(p) = light.position {
            node.translation = Some(f3(p));
        }
        if let Some(d) = light.direction {
            node.rotation = Some(quat(look_rotation(d, DVec3::Z)));
        }
        light_nodes.push(node);
    }
    let mut nodes = Vec::new();
    if !lights.is_empty() {
        doc.ext_used.insert("KHR_lights_punctual");
        doc.root.extensions = Some(json::extensions::root::Root {
            khr_lights_punctual: Some(json::extensions::root::KhrLightsPunctual { lights }),
            ..Default::default()
        });
        for n in light_nodes {
            nodes.push(doc.root.push(n));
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
            Diagnostic::new(codes::LIGHT_APPROXIMATED, falloff_note(gain)),
            s,
            None,
        ));
    }
    nodes
}
