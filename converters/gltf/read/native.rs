//! The reader's side of the `extras.rayshade` objects that `rayshade
//! convert` writes (docs/export.md, "Extras"): typed access to their
//! values, and the JSON path of every value that has the wrong form, for
//! warning RS962.

use glam::{DMat3, DVec3};
use serde_json::{Map, Value};

use crate::converters::Up;
use crate::scene::light::{Atmosphere, Effect, EffectKind, LightKind, SpotAngles};
use crate::scene::options::{Filter, FilterKind, Fov, Options, Resolution};
use crate::scene::transform::Affine;
use crate::scene::{Color, NodeKind, Scene, Surface};
use crate::span::Span;

/// A value of the wrong form: its JSON path and what was expected.
pub(super) struct Problem {
    pub path: String,
    pub expected: &'static str,
}

/// One `extras.rayshade` object and its path in the document.
pub(super) struct Native {
    object: Map<String, Value>,
    at: String,
    pub problems: Vec<Problem>,
}

impl Native {
    /// The `rayshade` object of an element's extras (`at`: the element's
    /// path); `None` when there is none. A `rayshade` value that is not an
    /// object is an empty object with a problem.
    pub fn of(extras: &gltf::json::Extras, at: &str) -> Option<Native> {
        let raw = extras.as_ref()?;
        let value: Value = serde_json::from_str(raw.get()).ok()?;
        let native = value.get("rayshade")?;
        let at = format!("{at}.extras.rayshade");
        Some(match native.as_object() {
            Some(object) => Native {
                object: object.clone(),
                at,
                problems: Vec::new(),
            },
            None => Native {
                object: Map::new(),
                problems: vec![Problem {
                    path: at.clone(),
                    expected: "an object",
                }],
                at,
            },
        })
    }

    pub fn path(&self, key: &str) -> String {
        format!("{}.{key}", self.at)
    }

    pub fn has(&self, key: &str) -> bool {
        self.object.contains_key(key)
    }

    /// The value of `key` read by `read`; `None` when it is missing, and
    /// also (with a problem) when `read` cannot read it.
    fn get<T>(
        &mut self,
        key: &str,
        expected: &'static str,
        read: impl FnOnce(&Value) -> Option<T>,
    ) -> Option<T> {
        let v = self.object.get(key)?;
        let r = read(v);
        if r.is_none() {
            self.problems.push(Problem {
                path: self.path(key),
                expected,
            });
        }
        r
    }

    pub fn num(&mut self, key: &str) -> Option<f64> {
        self.get(key, "a number", finite)
    }

    /// A number or `null` (`Some(None)`).
    pub fn num_or_null(&mut self, key: &str) -> Option<Option<f64>> {
        self.get(key, "a number or null", |v| match v {
            Value::Null => Some(None),
            v => finite(v).map(Some),
        })
    }

    pub fn int(&mut self, key: &str) -> Option<i32> {
        self.get(key, "a whole number", int)
    }

    pub fn bool(&mut self, key: &str) -> Option<bool> {
        self.get(key, "true or false", Value::as_bool)
    }

    pub fn text(&mut self, key: &str) -> Option<String> {
        self.get(key, "a string", |v| v.as_str().map(str::to_owned))
    }

    pub fn vec3(&mut self, key: &str) -> Option<DVec3> {
        self.get(key, "three numbers", |v| numbers::<3>(v).map(DVec3::from))
    }

    pub fn color(&mut self, key: &str) -> Option<Color> {
        self.get(key, "three numbers (a colour)", |v| {
            numbers::<3>(v).map(|[r, g, b]| Color::new(r, g, b))
        })
    }

    pub fn numbers<const N: usize>(
        &mut self,
        key: &str,
        expected: &'static str,
    ) -> Option<[f64; N]> {
        self.get(key, expected, numbers::<N>)
    }

    pub fn ints<const N: usize>(&mut self, key: &str, expected: &'static str) -> Option<[i32; N]> {
        self.get(key, expected, |v| {
            let a = v.as_array().filter(|a| a.len() == N)?;
            let mut out = [0; N];
            for (o, x) in out.iter_mut().zip(a) {
                *o = int(x)?;
            }
            Some(out)
        })
    }

    /// A list of strings.
    pub fn texts(&mut self, key: &str) -> Option<Vec<String>> {
        self.get(key, "a list of strings", |v| {
            v.as_array()?
                .iter()
                .map(|x| x.as_str().map(str::to_owned))
                .collect()
        })
    }

    /// A nested object, as its own `Native` (give it back with
    /// [`Native::absorb`] so that its problems are reported).
    pub fn object(&mut self, key: &str) -> Option<Native> {
        let path = self.path(key);
        self.get(key, "an object", |v| {
            v.as_object().map(|o| Native {
                object: o.clone(),
                at: path,
                problems: Vec::new(),
            })
        })
    }

    /// The objects of a list, each its own `Native`.
    pub fn objects(&mut self, key: &str) -> Option<Vec<Native>> {
        let path = self.path(key);
        self.get(key, "a list of objects", |v| {
            v.as_array()?
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    x.as_object().map(|o| Native {
                        object: o.clone(),
                        at: format!("{path}[{i}]"),
                        problems: Vec::new(),
                    })
                })
                .collect()
        })
    }

    /// Takes over the problems of a nested object.
    pub fn absorb(&mut self, inner: Native) {
        self.problems.extend(inner.problems);
    }
}

fn finite(v: &Value) -> Option<f64> {
    v.as_f64().filter(|x| x.is_finite())
}

fn int(v: &Value) -> Option<i32> {
    v.as_i64().and_then(|i| i32::try_from(i).ok())
}

fn numbers<const N: usize>(v: &Value) -> Option<[f64; N]> {
    let a = v.as_array().filter(|a| a.len() == N)?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = finite(x)?;
    }
    Some(out)
}

/// The map from the scene's own (rayshade) coordinates, in which the
/// extras hold positions, to the reader's: the identity when the reader
/// turns the up axis back as the writer turned it, else the turn between
/// the two (`--up` given against the file's own).
pub(super) struct Frame(Option<DMat3>);

impl Frame {
    /// `written`: the up axis the writer turned rayshade's +Z onto;
    /// `read`: the one the reader turns back from.
    pub fn new(written: Up, read: Up) -> Frame {
        if written == read {
            return Frame(None);
        }
        // Writer: rayshade → glTF; reader: glTF → rayshade'.
        let to_gltf = match written {
            Up::Y => DMat3::from_cols(DVec3::X, DVec3::NEG_Z, DVec3::Y),
            Up::Z => DMat3::IDENTITY,
        };
        let from_gltf = match read {
            Up::Y => DMat3::from_cols(DVec3::X, DVec3::Z, DVec3::NEG_Y),
            Up::Z => DMat3::IDENTITY,
        };
        Frame(Some(from_gltf * to_gltf))
    }

    /// A point or direction (the map is a rotation).
    pub fn map(&self, p: DVec3) -> DVec3 {
        match self.0 {
            None => p,
            Some(m) => m * p,
        }
    }
}

/// The viewing parameters the camera's extras hold.
#[derive(Default)]
pub(super) struct Camera {
    pub eye: Option<DVec3>,
    pub look: Option<DVec3>,
    pub up: Option<DVec3>,
    pub fov: Option<Fov>,
    pub screen: Option<Resolution>,
    pub aperture: Option<f64>,
    pub focaldist: Option<Option<f64>>,
    pub eyesep: Option<Option<f64>>,
}

pub(super) fn camera(n: &mut Native, frame: &Frame) -> Camera {
    let fov = match n.has("fov") {
        true => n.get("fov", "two numbers (the second may be null)", |v| {
            let a = v.as_array().filter(|a| a.len() == 2)?;
            let horizontal = finite(&a[0])?;
            let vertical = match &a[1] {
                Value::Null => None,
                x => Some(finite(x)?),
            };
            Some(Fov {
                horizontal,
                vertical,
            })
        }),
        false => n.num("hfov").map(|horizontal| Fov {
            horizontal,
            vertical: n.num("vfov"),
        }),
    };
    let screen = n.get("screen", "two whole numbers of at least 1", |v| {
        let a = v.as_array().filter(|a| a.len() == 2)?;
        let (x, y) = (int(&a[0])?, int(&a[1])?);
        (x >= 1 && y >= 1).then_some(Resolution { x, y })
    });
    Camera {
        eye: n.vec3("eye").map(|p| frame.map(p)),
        look: n.vec3("look").map(|p| frame.map(p)),
        up: n.vec3("up").map(|p| frame.map(p)),
        fov,
        screen,
        aperture: n.num("aperture"),
        focaldist: n.num_or_null("focaldist"),
        eyesep: n.num_or_null("eyesep"),
    }
}

/// The light the extras describe, when they hold its geometry (files from
/// before schema 1 hold only its kind and colour).
pub(super) fn light_kind(n: &mut Native, frame: &Frame) -> Option<LightKind> {
    let kind = n.text("kind")?;
    let p = |n: &mut Native, key: &str| n.vec3(key).map(|v| frame.map(v));
    let kind = match kind.as_str() {
        "point" => LightKind::Point {
            position: p(n, "position")?,
        },
        "directional" => LightKind::Directional {
            direction: p(n, "direction")?,
        },
        "extended" => LightKind::Extended {
            radius: n.num("radius")?,
            position: p(n, "position")?,
        },
        "spot" => LightKind::Spot {
            position: p(n, "position")?,
            at: p(n, "at")?,
            coef: n.num("coef")?,
            angles: n
                .get("angles", "two numbers or null", |v| match v {
                    Value::Null => Some(None),
                    v => numbers::<2>(v).map(Some),
                })?
                .map(|[inner, outer]| SpotAngles { inner, outer }),
        },
        "area" => LightKind::Area {
            corner: p(n, "corner")?,
            u_end: p(n, "u_end")?,
            u_samples: n.int("u_samples").filter(|&s| s >= 1)?,
            v_end: p(n, "v_end")?,
            v_samples: n.int("v_samples").filter(|&s| s >= 1)?,
        },
        _ => {
            n.problems.push(Problem {
                path: n.path("kind"),
                expected: "a light kind (point, directional, extended, spot, area)",
            });
            return None;
        }
    };
    Some(kind)
}

/// Where the writer put a light's glTF node: its position (an area light's
/// centre), or for a directional light the unit direction toward it.
pub(super) fn anchor(kind: &LightKind) -> (DVec3, bool) {
    match kind {
        LightKind::Point { position }
        | LightKind::Extended { position, .. }
        | LightKind::Spot { position, .. } => (*position, false),
        LightKind::Directional { direction } => (direction.normalize_or_zero(), true),
        LightKind::Area {
            corner,
            u_end,
            v_end,
            ..
        } => (
            *corner + (*u_end - *corner) * 0.5 + (*v_end - *corner) * 0.5,
            false,
        ),
    }
}

/// The scene-wide settings of the glTF scene's extras: background,
/// ambient, render settings, animation, atmosphere.
pub(super) fn settings(n: &mut Native, scene: &mut Scene) {
    let span = Span::default();
    if let Some(c) = n.color("background") {
        scene.options.background.set(c, span);
    }
    if let Some(c) = n.color("ambient") {
        if n.bool("ambient_set").unwrap_or(c != scene.ambient.value) {
            scene.ambient.set(c, span);
        }
    }
    if let Some(mut r) = n.object("render") {
        render_settings(&mut r, &mut scene.options);
        n.absorb(r);
    }
    if let Some(mut a) = n.object("animation") {
        let anim = &mut scene.animation;
        if let Some(f) = a.int("frames") {
            match f >= 1 {
                true => anim.frames.set(f, span),
                false => a.problems.push(Problem {
                    path: a.path("frames"),
                    expected: "a whole number of at least 1",
                }),
            }
        }
        for (key, setting) in [
            ("starttime", &mut anim.starttime),
            ("shutter", &mut anim.shutter),
            ("framelength", &mut anim.framelength),
        ] {
            if let Some(v) = a.num(key) {
                setting.set(v, span);
            }
        }
        n.absorb(a);
    }
    let index = n.num("atmosphere_index").unwrap_or(1.0);
    let effects: Vec<Effect> = match n.objects("effects") {
        Some(list) => list
            .into_iter()
            .filter_map(|mut e| {
                let effect = effect(&mut e);
                if effect.is_none() && e.problems.is_empty() {
                    e.problems.push(Problem {
                        path: e.at.clone(),
                        expected: "an effect: fog, mist or fogdeck with all its parameters",
                    });
                }
                n.absorb(e);
                effect
            })
            .collect(),
        None => Vec::new(),
    };
    if index != 1.0 || !effects.is_empty() {
        scene.atmosphere.set(
            Atmosphere {
                index,
                written_index: (index != 1.0).then_some(index),
                effects,
            },
            span,
        );
    }
}

fn render_settings(r: &mut Native, o: &mut Options) {
    let span = Span::default();
    if let Some(w) = r.ints::<4>("window", "four whole numbers") {
        o.window.set(Some(w), span);
    }
    if let Some(c) = r.numbers::<4>("crop", "four numbers") {
        o.crop.set(c, span);
    }
    if let Some(s) = r.int("sample") {
        match (1..=8).contains(&s) {
            true => o.samples.set(s, span),
            false => r.problems.push(Problem {
                path: r.path("sample"),
                expected: "a whole number from 1 to 8",
            }),
        }
    }
    if let Some(j) = r.bool("jitter") {
        o.jitter.set(j, span);
    }
    if let Some(mut f) = r.object("filter") {
        let kind = match f.text("kind").as_deref() {
            Some("box") => Some(FilterKind::Box),
            Some("gauss") => Some(FilterKind::Gauss),
            _ => None,
        };
        match kind {
            Some(kind) => o.filter.set(
                Filter {
                    kind,
                    width: f.num_or_null("width").flatten(),
                },
                span,
            ),
            None => f.problems.push(Problem {
                path: f.path("kind"),
                expected: "\"box\" or \"gauss\"",
            }),
        }
        r.absorb(f);
    }
    if let Some(c) = r.color("contrast") {
        o.contrast.set(c, span);
    }
    if let Some(c) = r.color("cutoff") {
        o.cutoff.set(c, span);
    }
    if let Some(d) = r.int("maxdepth") {
        o.maxdepth.set(d.max(0), span);
    }
    if r.bool("shadowtransp") == Some(true) {
        o.shadowtransp.push(span);
    }
}

fn effect(e: &mut Native) -> Option<Effect> {
    let kind = match e.text("type")?.as_str() {
        "fog" => EffectKind::Fog {
            color: e.color("color")?,
            thinness: e.color("thinness")?,
        },
        "mist" => EffectKind::Mist {
            color: e.color("color")?,
            thinness: e.color("thinness")?,
            zero: e.num("zero")?,
            scale: e.num("scale")?,
        },
        "fogdeck" => EffectKind::Fogdeck {
            altitude: e.num("altitude")?,
            offset: e.num("offset")?,
            scale: e.vec3("scale")?,
            chaoscale: e.num("chaoscale")?,
            octaves: e.int("octaves")?,
            color: e.color("color")?,
            thinness: e.color("thinness")?,
        },
        _ => return None,
    };
    Some(Effect {
        kind,
        span: Span::default(),
    })
}

/// The rayshade surface a material's extras hold (ambient, diffuse and
/// specular at least; the rest default as in a new surface).
pub(super) fn surface(n: &mut Native) -> Option<Surface> {
    let mut s = Surface::new_surface(Span::default());
    s.ambient = n.color("ambient")?;
    s.diffuse = n.color("diffuse")?;
    s.specular = n.color("specular")?;
    if let Some(v) = n.num("specpow") {
        s.specpow = v;
    }
    s.reflect = n.num("reflect").unwrap_or(0.0);
    s.transp = n.num("transp").unwrap_or(0.0);
    s.index = n.num("index").unwrap_or(1.0);
    s.body = n.color("body").unwrap_or(Color::gray(1.0));
    s.extinct = n.num("extinct").unwrap_or(1.0);
    let translu = n.get("translu", "[translucency, [r, g, b], exponent]", |v| {
        let a = v.as_array().filter(|a| a.len() == 3)?;
        Some((finite(&a[0])?, numbers::<3>(&a[1])?, finite(&a[2])?))
    });
    if let Some((k, [r, g, b], e)) = translu {
        s.translucency = k;
        s.translu_color = Color::new(r, g, b);
        s.translu_exponent = e;
    }
    s.noshadow = n.bool("noshadow").unwrap_or(false);
    Some(s)
}

/// The sphere or plane a node's mesh stands for, and the map from its
/// coordinates to the node's (`None`: the same).
pub(super) fn primitive(n: &mut Native) -> Option<(NodeKind, Option<Affine>)> {
    let mut p = n.object("primitive")?;
    let kind = match p.text("type").as_deref() {
        Some("sphere") => match (p.num("radius"), p.vec3("center")) {
            (Some(radius), Some(center)) if radius > 0.0 => {
                Some(NodeKind::Sphere { radius, center })
            }
            _ => None,
        },
        Some("plane") => match (p.vec3("point"), p.vec3("normal")) {
            (Some(point), Some(normal)) if normal != DVec3::ZERO => {
                Some(NodeKind::Plane { point, normal })
            }
            _ => None,
        },
        _ => None,
    };
    let transform = match p.object("transform") {
        None => Some(None),
        Some(mut t) => {
            let rows = t.get("rows", "three rows of three numbers", |v| {
                let a = v.as_array().filter(|a| a.len() == 3)?;
                Some([
                    numbers::<3>(&a[0])?,
                    numbers::<3>(&a[1])?,
                    numbers::<3>(&a[2])?,
                ])
            });
            let translate = t.numbers::<3>("translate", "three numbers");
            p.absorb(t);
            match (rows, translate) {
                (Some(m), Some(t)) => Some(Some(Affine { m, t })),
                _ => None,
            }
        }
    };
    let out = match (kind, transform) {
        (Some(k), Some(t)) => Some((k, t)),
        _ => {
            p.problems.push(Problem {
                path: p.at.clone(),
                expected: "a sphere (radius > 0, center) or a plane (point, normal), with an optional transform",
            });
            None
        }
    };
    n.absorb(p);
    out
}
