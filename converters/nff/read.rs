//! The NFF reader: Eric Haines' Neutral File Format, the native output of
//! the Standard Procedural Databases (SPD), into the scene model.
//!
//! Statements (NFF 3.x): `v` (viewpoint block: `from`, `at`, `up`,
//! `angle`, `hither`, `resolution`), `b` background, `l` light, `f`
//! material, `c` cone or cylinder, `s` sphere, `p` polygon, `pp` polygon
//! patch (vertices with normals), and `#` comments. The mapping is the one
//! SPD uses for its rayshade output (`docs/import.md`): the SPD `.ray`
//! files of the corpus are the same scenes.

use std::path::Path;

use glam::DVec3;

use crate::converters::import::{
    aggregate, decode_text, frame_camera, push_node, ImportOptions, Imported, Pending, UnitBuilder,
};
use crate::converters::obj::read::{approximated_face, build_face, Corner};
use crate::converters::Up;
use crate::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::proc::mesh::Aabb;
use crate::scene::light::{Light, LightKind};
use crate::scene::options::{Fov, Resolution};
use crate::scene::{Binding, Color, NodeId, NodeKind, Scene, Surface, SurfaceId};
use crate::span::Span;

/// Reads the bytes of an NFF file into a scene.
pub fn read_nff(path: &Path, bytes: Vec<u8>, options: &ImportOptions) -> Imported {
    let mut diagnostics = Diagnostics::new();
    let text = decode_text(path, bytes, &mut diagnostics);
    read_nff_text(path, text, options, diagnostics)
}

/// The tokens of the text (comments skipped), with their spans.
struct Lexer<'a> {
    text: &'a str,
    at: usize,
}

impl<'a> Lexer<'a> {
    fn next_token(&mut self) -> Option<(&'a str, Span)> {
        let b = self.text.as_bytes();
        loop {
            while self.at < b.len() && b[self.at].is_ascii_whitespace() {
                self.at += 1;
            }
            if self.at < b.len() && b[self.at] == b'#' {
                while self.at < b.len() && b[self.at] != b'\n' {
                    self.at += 1;
                }
                continue;
            }
            break;
        }
        if self.at >= b.len() {
            return None;
        }
        let start = self.at;
        while self.at < b.len() && !b[self.at].is_ascii_whitespace() && b[self.at] != b'#' {
            self.at += 1;
        }
        Some((
            &self.text[start..self.at],
            Span::new(start as u32, self.at as u32),
        ))
    }

    /// The next token if it is a number (not consumed otherwise).
    fn number(&mut self) -> Result<(f64, Span), Option<(&'a str, Span)>> {
        let save = self.at;
        match self.next_token() {
            Some((t, s)) => match crate::syntax::number::parse_field(t) {
                Some(v) => Ok((v, s)),
                None => {
                    self.at = save;
                    Err(Some((t, s)))
                }
            },
            None => Err(None),
        }
    }
}

/// Reads `n` numbers after a keyword; reports and gives `None` when one is
/// missing or not a number.
fn read_numbers(
    lx: &mut Lexer,
    n: usize,
    what: &str,
    at: Span,
    pending: &mut Pending,
) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        match lx.number() {
            Ok((v, _)) => out.push(v),
            Err(found) => {
                let (msg, span) = match found {
                    Some((t, s)) => (format!("`{t}` is not a number (in {what})"), s),
                    None => (format!("the file ends in the middle of {what}"), at),
                };
                pending.push(
                    Diagnostic::new(codes::MESH_SYNTAX, msg)
                        .with_help(format!("{what} is left out")),
                    span,
                    "expected a number",
                );
                return None;
            }
        }
    }
    Some(out)
}

fn v3(v: &[f64], i: usize) -> DVec3 {
    DVec3::new(v[i], v[i + 1], v[i + 2])
}

/// What the statements build up as they are read.
struct NffReader<'o> {
    options: &'o ImportOptions,
    scene: Scene,
    pending: Pending,
    members: Vec<NodeId>,
    bounds: Aabb,
    /// The material of the last `f`, for the objects after it.
    surface: Binding,
    lights: Vec<(DVec3, Option<Color>, Span)>,
    surface_count: usize,
    scratch: Vec<DVec3>,
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    corners: Vec<Corner>,
}

/// Reads NFF text.
pub fn read_nff_text(
    path: &Path,
    text: String,
    options: &ImportOptions,
    mut diagnostics: Diagnostics,
) -> Imported {
    let unit = UnitBuilder::new(path, text);
    let mut reader = NffReader {
        options,
        scene: Scene::new(Default::default()),
        pending: Pending::default(),
        members: Vec::new(),
        bounds: Aabb::default(),
        surface: Binding::None,
        lights: Vec::new(),
        surface_count: 0,
        scratch: Vec::new(),
        positions: Vec::new(),
        normals: Vec::new(),
        corners: Vec::new(),
    };
    let mut lx = Lexer {
        text: unit.main_text(),
        at: 0,
    };
    while let Some((kw, kw_span)) = lx.next_token() {
        reader.statement(&mut lx, kw, kw_span);
    }
    let (mut scene, pending) = reader.finish();
    let unit = unit.finish();
    pending.flush(&unit.map, &mut diagnostics);
    scene.source = unit;
    Imported {
        scene,
        diagnostics,
        files: Vec::new(),
    }
}

impl NffReader<'_> {
    /// A point or direction of the file in the scene's axes.
    fn turn(&self, p: DVec3) -> DVec3 {
        match self.options.up {
            Some(Up::Y) => DVec3::new(p.x, -p.z, p.y),
            _ => p,
        }
    }

    /// Reads the statement that starts with `kw`.
    fn statement(&mut self, lx: &mut Lexer, kw: &str, kw_span: Span) {
        match kw {
            "v" => self.viewpoint(lx),
            "b" => self.background(lx, kw_span),
            "l" => self.light(lx, kw_span),
            "f" => self.material(lx, kw_span),
            "s" => self.sphere(lx, kw_span),
            "c" => self.cone(lx, kw_span),
            "p" | "pp" => self.polygon(lx, kw, kw_span),
            _ => {
                self.pending.push(
                    Diagnostic::new(
                        codes::MESH_SYNTAX,
                        format!("unknown NFF statement `{kw}`; skipped up to the next statement"),
                    ),
                    kw_span,
                    "not an NFF keyword",
                );
                // Skip its numbers.
                while lx.number().is_ok() {}
            }
        }
    }

    /// The viewpoint block: six named lines in any order.
    fn viewpoint(&mut self, lx: &mut Lexer) {
        loop {
            let save = lx.at;
            let Some((name, name_span)) = lx.next_token() else {
                break;
            };
            let n = match name {
                "from" | "at" | "up" => 3,
                "angle" | "hither" => 1,
                "resolution" => 2,
                _ => {
                    lx.at = save;
                    break;
                }
            };
            let Some(v) = read_numbers(lx, n, "the viewpoint", name_span, &mut self.pending) else {
                continue;
            };
            match name {
                "from" => self.scene.camera.eye.set(self.turn(v3(&v, 0)), name_span),
                "at" => self.scene.camera.look.set(self.turn(v3(&v, 0)), name_span),
                "up" => self.scene.camera.up.set(self.turn(v3(&v, 0)), name_span),
                "angle" => self.scene.camera.fov.set(
                    Fov {
                        horizontal: v[0],
                        vertical: None,
                    },
                    name_span,
                ),
                "resolution" => self.scene.options.screen.set(
                    Resolution {
                        x: v[0].round().max(1.0) as i32,
                        y: v[1].round().max(1.0) as i32,
                    },
                    name_span,
                ),
                // Rayshade has no near clipping plane.
                _ => {}
            }
        }
    }

    fn background(&mut self, lx: &mut Lexer, kw_span: Span) {
        if let Some(c) = read_numbers(lx, 3, "the background", kw_span, &mut self.pending) {
            let span = kw_span.to(Span::point(lx.at as u32));
            self.scene
                .options
                .background
                .set(Color::new(c[0], c[1], c[2]), span);
        }
    }

    fn light(&mut self, lx: &mut Lexer, kw_span: Span) {
        let Some(p) = read_numbers(lx, 3, "a light", kw_span, &mut self.pending) else {
            return;
        };
        // An optional colour follows.
        let color = match lx.number() {
            Ok((r, _)) => read_numbers(lx, 2, "a light colour", kw_span, &mut self.pending)
                .map(|gb| Color::new(r, gb[0], gb[1])),
            Err(_) => None,
        };
        let position = self.turn(v3(&p, 0));
        self.lights
            .push((position, color, kw_span.to(Span::point(lx.at as u32))));
    }

    /// `f`: the material of the objects that follow.
    fn material(&mut self, lx: &mut Lexer, kw_span: Span) {
        let Some(f) = read_numbers(lx, 8, "a material (`f`)", kw_span, &mut self.pending) else {
            return;
        };
        self.surface_count += 1;
        let span = kw_span.to(Span::point(lx.at as u32));
        let mut s = Surface::new_surface(span);
        s.name = Some(format!("txt{:03}", self.surface_count).into());
        let (kd, ks, shine, t, ior) = (f[3], f[4], f[5], f[6], f[7]);
        s.diffuse = Color::new(f[0] * kd, f[1] * kd, f[2] * kd);
        if ks != 0.0 {
            s.specular = Color::gray(ks);
            s.specpow = shine;
            s.reflect = ks.clamp(0.0, 1.0);
        }
        if t != 0.0 {
            s.transp = t.clamp(0.0, 1.0);
            s.index = if ior > 0.0 { ior } else { 1.0 };
        }
        let id = SurfaceId(self.scene.surfaces.len() as u32);
        self.scene.surfaces.push(s);
        self.surface = Binding::Explicit(id);
    }

    fn sphere(&mut self, lx: &mut Lexer, kw_span: Span) {
        let Some(v) = read_numbers(lx, 4, "a sphere", kw_span, &mut self.pending) else {
            return;
        };
        let span = kw_span.to(Span::point(lx.at as u32));
        let center = self.turn(v3(&v, 0));
        let r = v[3];
        if r <= 1e-5 {
            self.pending.push(
                Diagnostic::new(
                    codes::DEGENERATE_FACE,
                    format!("a sphere of radius {r}; it is left out"),
                ),
                span,
                "this sphere",
            );
            return;
        }
        self.bounds.add(center - DVec3::splat(r));
        self.bounds.add(center + DVec3::splat(r));
        let kind = NodeKind::Sphere { radius: r, center };
        let node = push_node(&mut self.scene, kind, self.surface, span);
        self.members.push(node);
    }

    /// `c`: a cone, or a cylinder when both radii are equal.
    fn cone(&mut self, lx: &mut Lexer, kw_span: Span) {
        let Some(v) = read_numbers(lx, 8, "a cone", kw_span, &mut self.pending) else {
            return;
        };
        let span = kw_span.to(Span::point(lx.at as u32));
        let (base, br, top, tr) = (self.turn(v3(&v, 0)), v[3], self.turn(v3(&v, 4)), v[7]);
        if base == top || br.max(tr) <= 1e-5 {
            self.pending.push(
                Diagnostic::new(
                    codes::DEGENERATE_FACE,
                    "a cone of no length or radius; it is left out",
                ),
                span,
                "this cone",
            );
            return;
        }
        let r = br.max(tr);
        for p in [base, top] {
            self.bounds.add(p - DVec3::splat(r));
            self.bounds.add(p + DVec3::splat(r));
        }
        let kind = if br == tr {
            NodeKind::Cylinder {
                radius: br,
                base,
                top,
            }
        } else {
            NodeKind::Cone {
                base_radius: br,
                base,
                top_radius: tr,
                top,
            }
        };
        let node = push_node(&mut self.scene, kind, self.surface, span);
        self.members.push(node);
    }

    /// `p` (a polygon) or `pp` (a polygon patch, with a normal at each
    /// vertex).
    fn polygon(&mut self, lx: &mut Lexer, kw: &str, kw_span: Span) {
        let patch = kw == "pp";
        let count = match lx.number() {
            Ok((n, _)) if n >= 0.0 && n.fract() == 0.0 && n < 1e7 => n as usize,
            other => {
                let span = match other {
                    Ok((_, s)) | Err(Some((_, s))) => s,
                    Err(None) => kw_span,
                };
                self.pending.push(
                    Diagnostic::new(
                        codes::MESH_SYNTAX,
                        format!("`{kw}` needs its vertex count, a whole number"),
                    ),
                    span,
                    "expected a vertex count",
                );
                return;
            }
        };
        let per = if patch { 6 } else { 3 };
        let what = if patch {
            "a polygon patch"
        } else {
            "a polygon"
        };
        let Some(v) = read_numbers(lx, count * per, what, kw_span, &mut self.pending) else {
            return;
        };
        let span = kw_span.to(Span::point(lx.at as u32));
        if count < 3 {
            self.pending.push(
                Diagnostic::new(
                    codes::DEGENERATE_FACE,
                    format!("{what} with {count} vertices; a face needs at least 3"),
                )
                .with_help("the face is left out"),
                span,
                "this face",
            );
            return;
        }
        self.positions.clear();
        self.normals.clear();
        self.corners.clear();
        for k in 0..count {
            let p = self.turn(v3(&v, k * per));
            self.bounds.add(p);
            self.positions.push(p);
            if patch {
                let n = self.turn(v3(&v, k * per + 3));
                self.normals.push(n);
            }
            self.corners.push(Corner {
                v: k as u32,
                vt: None,
                vn: patch.then_some(k as u32),
            });
        }
        match build_face(
            &self.corners,
            &self.positions,
            &self.normals,
            &[],
            &mut self.scratch,
            self.surface,
            span,
            &mut self.scene,
            &mut self.members,
            false,
            None,
        ) {
            Err(reason) => self.pending.push(
                Diagnostic::new(
                    codes::DEGENERATE_FACE,
                    format!("{reason}; the face is left out"),
                ),
                span,
                "this face",
            ),
            Ok(b) if b.approximate => self.pending.push(approximated_face(), span, "this face"),
            Ok(_) => {}
        }
    }

    /// The lights, the world and the camera once every statement is read.
    fn finish(mut self) -> (Scene, Pending) {
        // SPD's rayshade output gives each of n lights 1/√n, so the scene is
        // as bright with many lights as with one.
        let share = 1.0 / (self.lights.len().max(1) as f64).sqrt();
        for (position, color, span) in std::mem::take(&mut self.lights) {
            self.scene.lights.push(Light {
                color: color.unwrap_or(Color::gray(share)),
                kind: LightKind::Point { position },
                noshadow: false,
                span,
            });
        }
        let mut scene = self.scene;
        if !self.members.is_empty() {
            let root = aggregate(
                &mut scene,
                self.members,
                &self.bounds,
                self.options.grid_threshold,
                Binding::None,
                Span::default(),
            );
            scene.world.push(root);
        }
        frame_camera(&mut scene, &self.bounds);
        crate::converters::import::canonical_order(&mut scene);
        (scene, self.pending)
    }
}
