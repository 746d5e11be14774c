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
use crate::scene::{Binding, Color, NodeKind, Scene, Surface, SurfaceId};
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

/// Reads NFF text.
pub fn read_nff_text(
    path: &Path,
    text: String,
    options: &ImportOptions,
    mut diagnostics: Diagnostics,
) -> Imported {
    let unit = UnitBuilder::new(path, text);
    let mut scene = Scene::new(Default::default());
    let mut pending = Pending::default();
    let mut members = Vec::new();
    let mut bounds = Aabb::default();
    let mut surface = Binding::None;
    let mut lights: Vec<(DVec3, Option<Color>, Span)> = Vec::new();
    let mut scratch = Vec::new();
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut corners = Vec::new();
    let turn = |p: DVec3| match options.up {
        Some(Up::Y) => DVec3::new(p.x, -p.z, p.y),
        _ => p,
    };
    {
        let mut lx = Lexer {
            text: unit.main_text(),
            at: 0,
        };
        // Reads `n` numbers after a keyword; reports and gives `None` when
        // one is missing or not a number.
        let read = |lx: &mut Lexer, n: usize, what: &str, at: Span, pending: &mut Pending| {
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
        };
        let v3 = |v: &[f64], i: usize| DVec3::new(v[i], v[i + 1], v[i + 2]);
        let mut surface_count = 0;
        while let Some((kw, kw_span)) = lx.next_token() {
            match kw {
                "v" => {
                    // The viewpoint block: six named lines in any order.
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
                        let Some(v) = read(&mut lx, n, "the viewpoint", name_span, &mut pending)
                        else {
                            continue;
                        };
                        match name {
                            "from" => scene.camera.eye.set(turn(v3(&v, 0)), name_span),
                            "at" => scene.camera.look.set(turn(v3(&v, 0)), name_span),
                            "up" => scene.camera.up.set(turn(v3(&v, 0)), name_span),
                            "angle" => scene.camera.fov.set(
                                Fov {
                                    horizontal: v[0],
                                    vertical: None,
                                },
                                name_span,
                            ),
                            "resolution" => scene.options.screen.set(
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
                "b" => {
                    if let Some(c) = read(&mut lx, 3, "the background", kw_span, &mut pending) {
                        let span = kw_span.to(Span::point(lx.at as u32));
                        scene
                            .options
                            .background
                            .set(Color::new(c[0], c[1], c[2]), span);
                    }
                }
                "l" => {
                    if let Some(p) = read(&mut lx, 3, "a light", kw_span, &mut pending) {
                        // An optional colour follows.
                        let color = match lx.number() {
                            Ok((r, _)) => read(&mut lx, 2, "a light colour", kw_span, &mut pending)
                                .map(|gb| Color::new(r, gb[0], gb[1])),
                            Err(_) => None,
                        };
                        lights.push((
                            turn(v3(&p, 0)),
                            color,
                            kw_span.to(Span::point(lx.at as u32)),
                        ));
                    }
                }
                "f" => {
                    if let Some(f) = read(&mut lx, 8, "a material (`f`)", kw_span, &mut pending) {
                        surface_count += 1;
                        let span = kw_span.to(Span::point(lx.at as u32));
                        let mut s = Surface::new_surface(span);
                        s.name = Some(format!("txt{surface_count:03}").into());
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
                        let id = SurfaceId(scene.surfaces.len() as u32);
                        scene.surfaces.push(s);
                        surface = Binding::Explicit(id);
                    }
                }
                "s" => {
                    if let Some(v) = read(&mut lx, 4, "a sphere", kw_span, &mut pending) {
                        let span = kw_span.to(Span::point(lx.at as u32));
                        let center = turn(v3(&v, 0));
                        let r = v[3];
                        if r <= 1e-5 {
                            pending.push(
                                Diagnostic::new(
                                    codes::DEGENERATE_FACE,
                                    format!("a sphere of radius {r}; it is left out"),
                                ),
                                span,
                                "this sphere",
                            );
                            continue;
                        }
                        bounds.add(center - DVec3::splat(r));
                        bounds.add(center + DVec3::splat(r));
                        members.push(push_node(
                            &mut scene,
                            NodeKind::Sphere { radius: r, center },
                            surface,
                            span,
                        ));
                    }
                }
                "c" => {
                    if let Some(v) = read(&mut lx, 8, "a cone", kw_span, &mut pending) {
                        let span = kw_span.to(Span::point(lx.at as u32));
                        let (base, br, top, tr) = (turn(v3(&v, 0)), v[3], turn(v3(&v, 4)), v[7]);
                        if base == top || br.max(tr) <= 1e-5 {
                            pending.push(
                                Diagnostic::new(
                                    codes::DEGENERATE_FACE,
                                    "a cone of no length or radius; it is left out",
                                ),
                                span,
                                "this cone",
                            );
                            continue;
                        }
                        let r = br.max(tr);
                        for p in [base, top] {
                            bounds.add(p - DVec3::splat(r));
                            bounds.add(p + DVec3::splat(r));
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
                        members.push(push_node(&mut scene, kind, surface, span));
                    }
                }
                "p" | "pp" => {
                    let patch = kw == "pp";
                    let count = match lx.number() {
                        Ok((n, _)) if n >= 0.0 && n.fract() == 0.0 && n < 1e7 => n as usize,
                        other => {
                            let span = match other {
                                Ok((_, s)) | Err(Some((_, s))) => s,
                                Err(None) => kw_span,
                            };
                            pending.push(
                                Diagnostic::new(
                                    codes::MESH_SYNTAX,
                                    format!("`{kw}` needs its vertex count, a whole number"),
                                ),
                                span,
                                "expected a vertex count",
                            );
                            continue;
                        }
                    };
                    let per = if patch { 6 } else { 3 };
                    let what = if patch {
                        "a polygon patch"
                    } else {
                        "a polygon"
                    };
                    let Some(v) = read(&mut lx, count * per, what, kw_span, &mut pending) else {
                        continue;
                    };
                    let span = kw_span.to(Span::point(lx.at as u32));
                    if count < 3 {
                        pending.push(
                            Diagnostic::new(
                                codes::DEGENERATE_FACE,
                                format!("{what} with {count} vertices; a face needs at least 3"),
                            )
                            .with_help("the face is left out"),
                            span,
                            "this face",
                        );
                        continue;
                    }
                    positions.clear();
                    normals.clear();
                    corners.clear();
                    for k in 0..count {
                        let p = turn(v3(&v, k * per));
                        bounds.add(p);
                        positions.push(p);
                        if patch {
                            normals.push(turn(v3(&v, k * per + 3)));
                        }
                        corners.push(Corner {
                            v: k as u32,
                            vt: None,
                            vn: patch.then_some(k as u32),
                        });
                    }
                    match build_face(
                        &corners,
                        &positions,
                        &normals,
                        &[],
                        &mut scratch,
                        surface,
                        span,
                        &mut scene,
                        &mut members,
                        false,
                        None,
                    ) {
                        Err(reason) => pending.push(
                            Diagnostic::new(
                                codes::DEGENERATE_FACE,
                                format!("{reason}; the face is left out"),
                            ),
                            span,
                            "this face",
                        ),
                        Ok(b) if b.approximate => {
                            pending.push(approximated_face(), span, "this face")
                        }
                        Ok(_) => {}
                    }
                }
                _ => {
                    pending.push(
                        Diagnostic::new(
                            codes::MESH_SYNTAX,
                            format!(
                                "unknown NFF statement `{kw}`; skipped up to the next statement"
                            ),
                        ),
                        kw_span,
                        "not an NFF keyword",
                    );
                    // Skip its numbers.
                    while lx.number().is_ok() {}
                }
            }
        }
    }
    // SPD's rayshade output gives each of n lights 1/√n, so the scene is as
    // bright with many lights as with one.
    let share = 1.0 / (lights.len().max(1) as f64).sqrt();
    for (position, color, span) in lights {
        scene.lights.push(Light {
            color: color.unwrap_or(Color::gray(share)),
            kind: LightKind::Point { position },
            noshadow: false,
            span,
        });
    }
    if !members.is_empty() {
        let root = aggregate(
            &mut scene,
            members,
            &bounds,
            options.grid_threshold,
            Binding::None,
            Span::default(),
        );
        scene.world.push(root);
    }
    frame_camera(&mut scene, &bounds);
    crate::converters::import::canonical_order(&mut scene);
    let unit = unit.finish();
    pending.flush(&unit.map, &mut diagnostics);
    scene.source = unit;
    Imported {
        scene,
        diagnostics,
        files: Vec::new(),
    }
}
