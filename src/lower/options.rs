//! Viewing (LANGUAGE.md §6), image options (§7), animation (§8), lights
//! (§9) and the atmosphere (§11), and the checks the reference makes after
//! parsing.

use super::expr::show;
use super::Lowerer;
use crate::diagnostic::{codes, Severity};
use crate::scene::light::SpotAngles;
use crate::scene::options::{Filter, FilterKind, Fov, Report, Resolution};
use crate::scene::transform::normalize_like_reference;
use crate::scene::{Atmosphere, Color, Effect, EffectKind, Light, LightKind};
use crate::span::Span;
use crate::syntax::ast::{self, Expr, Intensity, ItemKind};

impl Lowerer {
    fn intensity(&mut self, i: &Intensity) -> Option<Color> {
        match i {
            Intensity::Gray(e) => self.num(e).map(Color::gray),
            Intensity::Rgb(v) => self.color(v),
        }
    }

    /// An option that may appear once: later ones are ignored (RS053 for
    /// `outfile`, RS056 otherwise).
    fn first_wins(
        &mut self,
        code: crate::diagnostic::Code,
        what: &str,
        at: Span,
        first: Option<Span>,
    ) {
        if self.mute(code, Severity::Warning) {
            return;
        }
        let mut d = self
            .diag(
                code,
                format!("{what} given again; only the first one counts"),
                at,
                "ignored",
            )
            .with_help(format!(
                "the reference keeps the first {what}; remove this one"
            ));
        if let Some(first) = first {
            d = self.note(d, "the one in effect is here", first);
        }
        self.emit(d);
    }

    /// Viewing, options, animation, lights, atmosphere.
    pub(super) fn option_item(&mut self, kind: ItemKind, span: Span) {
        match kind {
            ItemKind::Eyep { point, transforms } => self.eyep(&point, &transforms, span),
            ItemKind::Lookp(v) => {
                if let Some(v) = self.vec3(&v) {
                    self.scene.camera.look.set(v, span);
                }
            }
            ItemKind::Up(v) => {
                if let Some(v) = self.vec3(&v) {
                    self.scene.camera.up.set(v, span);
                }
            }
            ItemKind::Fov {
                horizontal,
                vertical,
            } => self.fov(&horizontal, vertical.as_ref(), span),
            ItemKind::Aperture(e) => {
                if let Some(v) = self.num(&e) {
                    self.scene.camera.aperture.set(v, span);
                }
            }
            ItemKind::Focaldist(e) => {
                if let Some(v) = self.num(&e) {
                    self.scene
                        .camera
                        .focaldist
                        .set((v != -1.0).then_some(v), span);
                }
            }
            ItemKind::Eyesep(e) => {
                if let Some(v) = self.num(&e) {
                    self.scene.camera.eyesep.set(Some(v), span);
                }
            }
            ItemKind::Screen { x, y } => self.screen(&x, &y, span),
            ItemKind::Window(v) => self.window(&v, span),
            ItemKind::Crop(v) => {
                let c = [
                    self.num(&v[0]),
                    self.num(&v[1]),
                    self.num(&v[2]),
                    self.num(&v[3]),
                ];
                if let [Some(a), Some(b), Some(c), Some(d)] = c {
                    self.scene.options.crop.set([a, b, c, d], span);
                }
            }
            ItemKind::Sample { count, jitter } => self.sample(&count, jitter, span),
            ItemKind::Filter { gauss, width, .. } => self.filter(gauss, width.as_ref(), span),
            ItemKind::Contrast(v) => {
                if let Some(c) = self.color(&v) {
                    self.scene.options.contrast.set(c, span);
                }
            }
            ItemKind::Cutoff(i) => {
                if let Some(c) = self.intensity(&i) {
                    self.scene.options.cutoff.set(c, span);
                }
            }
            ItemKind::Maxdepth(e) => {
                if let Some(n) = self.int(&e) {
                    // Negative values become 0 (§7).
                    self.scene.options.maxdepth.set(n.max(0), span);
                }
            }
            ItemKind::Background(v) => {
                if let Some(c) = self.color(&v) {
                    self.scene.options.background.set(c, span);
                }
            }
            ItemKind::Outfile(f) => {
                let file = self.output_file(&f);
                let first = self.scene.options.outfile.span;
                if !self.scene.options.outfile.set_first(Some(file), span) {
                    self.first_wins(codes::OUTFILE_IGNORED, "`outfile`", span, first);
                }
            }
            ItemKind::Report {
                verbose,
                quiet,
                frequency,
                file,
            } => self.report(verbose, quiet, frequency.as_ref(), file.as_ref(), span),
            ItemKind::Shadowtransp => self.scene.options.shadowtransp.push(span),
            ItemKind::Frames(e) => {
                if let Some(n) = self.int(&e) {
                    self.scene.animation.frames.set(n, span);
                }
            }
            ItemKind::Starttime(e) => {
                if let Some(v) = self.num(&e) {
                    self.scene.animation.starttime.set(v, span);
                }
            }
            ItemKind::Shutter(e) => {
                if let Some(v) = self.num(&e) {
                    self.scene.animation.shutter.set(v, span);
                }
            }
            ItemKind::Framelength(e) => {
                if let Some(v) = self.num(&e) {
                    self.scene.animation.framelength.set(v, span);
                }
            }
            ItemKind::Light(l) => self.light(&l, span),
            ItemKind::Atmosphere { index, effects } => {
                self.atmosphere(index.as_ref(), &effects, span)
            }
            // Handled by the caller.
            ItemKind::SurfaceDef { .. }
            | ItemKind::ApplySurf(_)
            | ItemKind::Instance(_)
            | ItemKind::Define { .. }
            | ItemKind::Print(_)
            | ItemKind::Error { .. } => {}
        }
    }

    /// `eyep`, with the transforms the reference parses and ignores.
    fn eyep(&mut self, point: &ast::Vec3, transforms: &[ast::Transform], span: Span) {
        let p = self.vec3(point);
        // Parsed (so their numbers are checked) and ignored.
        let _ = self.transforms(transforms);
        if let Some(p) = p {
            self.scene.camera.eye.set(p, span);
        }
        if let (Some(first), Some(last)) = (transforms.first(), transforms.last()) {
            self.scene
                .camera
                .eyep_transforms
                .extend(transforms.iter().map(|t| t.span));
            if !self.mute(codes::EYEP_TRANSFORMS_IGNORED, Severity::Warning) {
                let d = self
                    .diag(
                        codes::EYEP_TRANSFORMS_IGNORED,
                        "transforms after `eyep` are ignored",
                        first.span.to(last.span),
                        "the reference parses these and does nothing with them",
                    )
                    .with_help("compute the eye position yourself and write it after `eyep`");
                self.emit(d);
            }
        }
    }

    /// `fov horizontal [vertical]`.
    fn fov(&mut self, horizontal: &Expr, vertical: Option<&Expr>, span: Span) {
        let h = self.num(horizontal);
        let v = vertical.map(|e| self.num(e));
        if let Some(h) = h {
            let vertical = match v {
                // −1 is the reference's "unset" marker (§6).
                Some(Some(v)) if v != -1.0 => Some(v),
                Some(None) => return,
                _ => None,
            };
            self.scene.camera.fov.set(
                Fov {
                    horizontal: h,
                    vertical,
                },
                span,
            );
        }
    }

    /// `screen x y`, each at least 1.
    fn screen(&mut self, x: &Expr, y: &Expr, span: Span) {
        let xr = self.int(x);
        let yr = self.int(y);
        if let (Some(xr), Some(yr)) = (xr, yr) {
            for (v, e) in [(xr, x), (yr, y)] {
                if v < 1 && !self.mute(codes::INVALID_OPTION, Severity::Error) {
                    let d = self.diag(
                        codes::INVALID_OPTION,
                        format!("image size {v} is less than 1"),
                        e.span,
                        "must be at least 1 pixel",
                    );
                    self.emit(d);
                }
            }
            if xr >= 1 && yr >= 1 {
                self.scene
                    .options
                    .screen
                    .set(Resolution { x: xr, y: yr }, span);
            }
        }
    }

    /// `window`: the first one wins, as in the reference.
    fn window(&mut self, v: &[Expr; 4], span: Span) {
        let w = [
            self.int(&v[0]),
            self.int(&v[1]),
            self.int(&v[2]),
            self.int(&v[3]),
        ];
        if let [Some(a), Some(b), Some(c), Some(d)] = w {
            let first = self.scene.options.window.span;
            if !self
                .scene
                .options
                .window
                .set_first(Some([a, b, c, d]), span)
            {
                self.first_wins(codes::FIRST_WINS, "`window`", span, first);
            }
        }
    }

    /// `sample n [jitter|nojitter]`.
    fn sample(&mut self, count: &Expr, jitter: Option<(bool, Span)>, span: Span) {
        if let Some(n) = self.int(count) {
            if (1..=8).contains(&n) {
                self.scene.options.samples.set(n, span);
            } else if !self.mute(codes::INVALID_OPTION, Severity::Error) {
                let d = self
                    .diag(codes::INVALID_OPTION, format!("`sample {n}` is not supported"), count.span, "must be 1 to 8")
                    .with_help("the reference supports 1 to 8 samples per pixel side and stops otherwise (the guide's limit of 5 is wrong)");
                self.emit(d);
            }
        }
        if let Some((on, at)) = jitter {
            self.scene.options.jitter.set(on, at);
        }
    }

    /// `filter box|gauss [width]`.
    fn filter(&mut self, gauss: bool, width: Option<&Expr>, span: Span) {
        let width = match width {
            Some(e) => match self.num(e) {
                Some(w) => Some(w),
                None => return,
            },
            None => None,
        };
        let kind = if gauss {
            FilterKind::Gauss
        } else {
            FilterKind::Box
        };
        self.scene.options.filter.set(Filter { kind, width }, span);
    }

    fn report(
        &mut self,
        verbose: Option<Span>,
        quiet: Option<Span>,
        frequency: Option<&Expr>,
        file: Option<&ast::FileName>,
        span: Span,
    ) {
        let mut r: Report = self.scene.options.report.value.clone();
        if verbose.is_some() {
            r.verbose = true;
        }
        if quiet.is_some() {
            r.quiet = true;
        }
        if let Some(e) = frequency {
            match self.int(e) {
                Some(n) => {
                    r.frequency = n;
                    self.report_frequency_span = Some(e.span);
                }
                None => return,
            }
        }
        if let Some(f) = file {
            match &r.file {
                // Only the first file name counts (§7).
                Some(first) => {
                    let first = first.span;
                    self.first_wins(
                        codes::FIRST_WINS,
                        "the `report` file name",
                        f.span,
                        Some(first),
                    );
                }
                None => r.file = Some(self.output_file(f)),
            }
        }
        self.scene.options.report.set(r, span);
    }

    // ------------------------------------------------------------ lights

    fn invalid_light(&mut self, message: String, at: Span, label: &str, help: &str) {
        if self.mute(codes::INVALID_LIGHT, Severity::Error) {
            return;
        }
        let d = self
            .diag(codes::INVALID_LIGHT, message, at, label)
            .with_help(help.to_string());
        self.emit(d);
    }

    fn light(&mut self, l: &ast::Light, span: Span) {
        let color = self.intensity(&l.intensity);
        let kind = match &l.kind {
            ast::LightKind::Ambient => {
                // Sets the global ambient multiplier; not a light source.
                if let Some(c) = color {
                    self.scene.ambient.set(c, span);
                }
                return;
            }
            ast::LightKind::Point(p) => self.vec3(p).map(|position| LightKind::Point { position }),
            ast::LightKind::Directional(v) => match self.vec3(v) {
                Some(direction) if normalize_like_reference(direction).1 == 0.0 => {
                    self.invalid_light(
                        "directional light with a zero direction".into(),
                        v[0].span.to(v[2].span),
                        "zero vector",
                        "give the direction toward the light, e.g. `1 -1 1`",
                    );
                    None
                }
                other => other.map(|direction| LightKind::Directional { direction }),
            },
            ast::LightKind::Extended { radius, position } => {
                let r = self.num(radius);
                let p = self.vec3(position);
                match (r, p) {
                    (Some(radius), Some(position)) => {
                        Some(LightKind::Extended { radius, position })
                    }
                    _ => None,
                }
            }
            ast::LightKind::Spot {
                position,
                at,
                coef,
                angles,
            } => {
                let p = self.vec3(position);
                let a = self.vec3(at);
                let c = self.num(coef);
                let ang = angles
                    .as_ref()
                    .map(|(i, o)| (self.num(i), self.num(o), i.span.to(o.span)));
                match (p, a, c, ang) {
                    (Some(_), Some(_), Some(_), Some((None, _, _) | (_, None, _))) => None,
                    (Some(position), Some(at_point), Some(coef), ang) => {
                        let angles = ang.and_then(|(i, o, s)| Some((i?, o?, s)));
                        if normalize_like_reference(at_point - position).1 == 0.0 {
                            self.invalid_light(
                                "spotlight aimed at its own position".into(),
                                at[0].span.to(at[2].span),
                                "the same point as the position",
                                "the spot points from its position toward this point; they must differ",
                            );
                            None
                        } else if let Some((inner, outer, s)) = angles.filter(|(i, o, _)| i > o) {
                            self.invalid_light(
                                format!("spotlight inner angle {} is larger than the outer angle {}", show(inner), show(outer)),
                                s,
                                "inner > outer",
                                "write the inner (full-strength) half-angle first, then the outer (cut-off) one",
                            );
                            None
                        } else {
                            Some(LightKind::Spot {
                                position,
                                at: at_point,
                                coef,
                                angles: angles.map(|(inner, outer, _)| SpotAngles { inner, outer }),
                            })
                        }
                    }
                    _ => None,
                }
            }
            ast::LightKind::Area {
                corner,
                u_end,
                u_samples,
                v_end,
                v_samples,
            } => {
                let c = self.vec3(corner);
                let u = self.vec3(u_end);
                let us = self.int(u_samples);
                let v = self.vec3(v_end);
                let vs = self.int(v_samples);
                match (c, u, us, v, vs) {
                    (Some(corner), Some(u_end), Some(us), Some(v_end), Some(vs)) => {
                        let mut ok = true;
                        for (n, e) in [(us, u_samples), (vs, v_samples)] {
                            if n < 1 {
                                ok = false;
                                self.invalid_light(
                                    format!("area light with {n} samples"),
                                    e.span,
                                    "must be at least 1",
                                    "an area light is replaced by usamp × vsamp point lights; both counts must be at least 1",
                                );
                            }
                        }
                        ok.then_some(LightKind::Area {
                            corner,
                            u_end,
                            u_samples: us,
                            v_end,
                            v_samples: vs,
                        })
                    }
                    _ => None,
                }
            }
        };
        if let (Some(color), Some(kind)) = (color, kind) {
            self.scene.lights.push(Light {
                color,
                kind,
                noshadow: l.noshadow.is_some(),
                span,
            });
        }
    }

    // ------------------------------------------------------------ atmosphere

    fn atmosphere(&mut self, index: Option<&Expr>, effects: &[ast::Effect], span: Span) {
        let mut atm = Atmosphere {
            // Without a number the index stays what it was.
            index: self.scene.atmosphere.value.index,
            written_index: self.scene.atmosphere.value.written_index,
            effects: Vec::with_capacity(effects.len()),
        };
        let mut ok = true;
        if let Some(e) = index {
            match self.num(e) {
                Some(v) => {
                    // Parsed as an integer (§11, a reference bug).
                    match self.truncate(
                        v,
                        e.span,
                        Some("the reference parses the index of the atmosphere as an integer"),
                    ) {
                        Some(n) if n <= 0 => {
                            ok = false;
                            if !self.mute(codes::INVALID_ATMOSPHERE, Severity::Error) {
                                let d = self
                                    .diag(
                                        codes::INVALID_ATMOSPHERE,
                                        format!("index of refraction {n} of the atmosphere is not positive"),
                                        e.span,
                                        if v != n as f64 { format!("read as {n}") } else { "must be positive".into() },
                                    )
                                    .with_help("the reference stops here; air has index 1");
                                self.emit(d);
                            }
                        }
                        Some(n) => {
                            atm.index = n as f64;
                            atm.written_index = Some(v);
                        }
                        None => ok = false,
                    }
                }
                None => ok = false,
            }
        }
        for e in effects {
            match self.effect(&e.kind) {
                Some(kind) => atm.effects.push(Effect { kind, span: e.span }),
                None => ok = false,
            }
        }
        if ok {
            self.scene.atmosphere.set(atm, span);
        }
    }

    fn effect(&mut self, e: &ast::EffectKind) -> Option<EffectKind> {
        Some(match e {
            ast::EffectKind::Fog { color, thinness } => {
                let c = self.color(color);
                let t = self.color(thinness);
                EffectKind::Fog {
                    color: c?,
                    thinness: t?,
                }
            }
            ast::EffectKind::Mist {
                color,
                thinness,
                zero,
                scale,
            } => {
                let c = self.color(color);
                let t = self.color(thinness);
                let z = self.num(zero);
                let s = self.num(scale);
                EffectKind::Mist {
                    color: c?,
                    thinness: t?,
                    zero: z?,
                    scale: s?,
                }
            }
            ast::EffectKind::Fogdeck {
                altitude,
                offset,
                scale,
                chaoscale,
                octaves,
                color,
                thinness,
            } => {
                let a = self.num(altitude);
                let o = self.num(offset);
                let s = self.vec3(scale);
                let ch = self.num(chaoscale);
                let oct = self.int(octaves);
                let c = self.color(color);
                let t = self.color(thinness);
                EffectKind::Fogdeck {
                    altitude: a?,
                    offset: o?,
                    scale: s?,
                    chaoscale: ch?,
                    octaves: oct?,
                    color: c?,
                    thinness: t?,
                }
            }
        })
    }

    // ------------------------------------------------------------ after parsing

    /// The reference's checks after the whole file is read. `after_errors`:
    /// the unit had errors (or the top level lost items to one), so an
    /// empty world only repeats them and is not reported.
    pub(super) fn finish_checks(&mut self, after_errors: bool) {
        self.check_camera();
        self.check_window();
        let report = &self.scene.options.report;
        if report.value.frequency < 1 {
            let at = self.report_frequency_span.or(report.span);
            let freq = report.value.frequency;
            if let Some(at) = at {
                if !self.mute(codes::INVALID_OPTION, Severity::Error) {
                    let d = self
                        .diag(codes::INVALID_OPTION, format!("report frequency {freq} is less than 1"), at, "must be at least 1")
                        .with_help("the frequency is the number of scanlines between progress reports; the reference crashes on 0");
                    self.emit(d);
                }
            }
        }
        if self.scene.world.is_empty()
            && !after_errors
            && !self.mute(codes::NOTHING_TO_RENDER, Severity::Warning)
        {
            let mut d = crate::diagnostic::Diagnostic::new(
                codes::NOTHING_TO_RENDER,
                "nothing to render: the scene has no objects",
            );
            let help = if let Some(first) = self.scene.objects.first() {
                let at = first.name_span;
                d = self.label(d, at, "only named objects are defined");
                "this file only defines named objects (`name …`), which are not rendered until an `object` uses them; \
                 an include file such as `*.def.ray` is checked through the scene that `#include`s it"
            } else if !self.scene.dropped.is_empty() {
                let at = self.scene.dropped[0].span;
                d = self.label(d, at, "every object was dropped as degenerate");
                "the reference stops with \"nothing to render\"; fix the dropped objects"
            } else {
                let end = self.unit.text.len() as u32;
                d = self.label(d, Span::point(end), "end of the scene");
                "add an object, e.g. `sphere 1 0 0 0`; the reference stops with \"nothing to render\""
            };
            self.emit(d.with_help(help));
        }
    }

    fn check_camera(&mut self) {
        let cam = &self.scene.camera;
        let (eye, look, up) = (cam.eye.value, cam.look.value, cam.up.value);
        let (eye_span, look_span, up_span) = (cam.eye.span, cam.look.span, cam.up.span);
        let (dir, dist) = normalize_like_reference(look - eye);
        if dist == 0.0 {
            if self.mute(codes::EYE_AT_LOOK, Severity::Error) {
                return;
            }
            let mut d = crate::diagnostic::Diagnostic::new(
                codes::EYE_AT_LOOK,
                "the eye and the look point are the same point",
            )
            .with_help("the view direction is from `eyep` to `lookp`; move one of them");
            if let Some(s) = look_span {
                d = self.label(d, s, "the look point");
            }
            if let Some(s) = eye_span {
                d = self.label(d, s, "the eye position");
            }
            self.emit(d);
            return;
        }
        let right = super::objects::cross(dir, up);
        if normalize_like_reference(right).1 == 0.0
            && !self.mute(codes::VIEW_UP_PARALLEL, Severity::Error)
        {
            let mut d = crate::diagnostic::Diagnostic::new(codes::VIEW_UP_PARALLEL, "the up vector is parallel to the view direction")
                .with_help("`up` must not point along the line from `eyep` to `lookp` (the default up is 0 0 1); the reference stops here");
            match up_span {
                Some(s) => d = self.label(d, s, "parallel to the view direction"),
                None => {
                    d = d.with_help(
                        "the default up vector 0 0 1 is parallel to the view direction: looking straight up or down needs an `up` item, e.g. `up 0 1 0`",
                    )
                }
            }
            for s in [eye_span, look_span].into_iter().flatten() {
                d = self.label(d, s, "view direction");
            }
            self.emit(d);
        }
    }

    fn check_window(&mut self) {
        let opts = &self.scene.options;
        let (Some([x0, x1, y0, y1]), Some(at)) = (opts.window.value, opts.window.span) else {
            return;
        };
        let Resolution { x, y } = opts.screen.value;
        if x0 < 0 || y0 < 0 || x1 >= x || y1 >= y || x0 > x1 || y0 > y1 {
            if self.mute(codes::INVALID_OPTION, Severity::Error) {
                return;
            }
            let d = self
                .diag(
                    codes::INVALID_OPTION,
                    format!("window {x0} {x1} {y0} {y1} is outside the {x}×{y} screen"),
                    at,
                    "outside the screen",
                )
                .with_help(format!(
                    "`window minx maxx miny maxy` must satisfy 0 ≤ minx ≤ maxx ≤ {} and 0 ≤ miny ≤ maxy ≤ {}",
                    x - 1,
                    y - 1
                ));
            self.emit(d);
        }
    }
}
