//! The `.ray` back end: writes a [`Scene`] as text the original rayshade
//! 4.0 reads, such that reading it back gives the same model.
//!
//! # Order
//!
//! The model keeps arenas (surfaces, nodes, expressions, named objects)
//! whose order is the order the reference's parser actions ran in. To give
//! the same arenas back, items are written in the order of their spans (the
//! text they came from): settings, lights, surface definitions, `define`s,
//! named objects and World members interleave as written, and surface
//! definitions and `name`s written inside an aggregate are written inside
//! it again (a definition belongs to the innermost aggregate whose span
//! holds it). Elements without a span (imported scenes) keep a canonical
//! order: settings, lights, surfaces, variables, named objects, World.
//!
//! # Surfaces
//!
//! `applysurf` is not an item of the model; it is rebuilt from the
//! bindings: before a node bound to the scope's current surface
//! ([`Binding::Applied`]) an `applysurf` is written when that surface is not
//! already current. An anonymous surface made by an `applysurf` (its span
//! lies outside every object that names it) is written at its own place.
//! Surfaces are written as the difference to the surface they started from
//! ([`SurfaceOrigin`]); `--expand` writes every component.

use std::collections::HashMap;
use std::fmt::Write as _;

use super::lexical::{self, is_file_name, is_name};
use crate::diagnostic::{codes, Diagnostic, Diagnostics};
use crate::names::{clean_name, NameTarget};
use crate::scene::expr::{AnimExpr, Func1, Op2};
use crate::scene::geometry::Triangle;
use crate::scene::light::{Light, SpotAngles};
use crate::scene::options::FilterKind;
use crate::scene::texture::{ImageComponent, MapKind, Mapping};
use crate::scene::{
    ANum, AVec3, AggregateKind, Binding, Color, EffectKind, ExprId, FileRef, LightKind, Node,
    NodeId, NodeKind, ObjectId, Scene, Surface, SurfaceId, SurfaceOrigin, TextureKind, Transform,
    TransformOp,
};
use crate::span::Span;
use glam::DVec3;

/// How to write a scene.
#[derive(Clone, Debug)]
pub struct WriteOptions {
    /// Write every setting and every surface component, defaults included
    /// (the scene then needs nothing from the reader's defaults).
    pub expand: bool,
    /// One level of indentation inside aggregates.
    pub indent: &'static str,
    /// A comment line at the top of the file (without `/* */`).
    pub header: Option<String>,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            expand: false,
            indent: "    ",
            header: None,
        }
    }
}

/// Writes a scene as `.ray` text. Problems (values the language cannot
/// express) are dropped silently here; use [`write_scene_reporting`] to
/// get them as diagnostics.
pub fn write_scene(scene: &Scene, options: &WriteOptions) -> String {
    let mut diags = Diagnostics::new();
    write_scene_reporting(scene, options, &mut diags)
}

/// Writes a scene as `.ray` text and reports what could not be written
/// exactly (RS970–RS974).
pub fn write_scene_reporting(
    scene: &Scene,
    options: &WriteOptions,
    diags: &mut Diagnostics,
) -> String {
    let mut w = Writer::new(scene, options, diags);
    w.write();
    w.out
}

/// A top-level or in-aggregate item, with its place in the text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Entry {
    Camera(CameraSetting),
    Option(OptionSetting),
    Shadowtransp(u32),
    Animation(AnimationSetting),
    Ambient,
    Light(u32),
    Atmosphere,
    SurfaceDef(u32),
    ApplyDef(u32),
    Define(u32),
    Print(u32),
    Named(u32),
    World(u32),
}

/// A camera setting, in the order `--expand` writes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum CameraSetting {
    Eye,
    Look,
    Up,
    Fov,
    Aperture,
    FocalDist,
    EyeSep,
}

/// A rendering option, in the order `--expand` writes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum OptionSetting {
    Screen,
    Window,
    Crop,
    Sample,
    Filter,
    Contrast,
    Cutoff,
    MaxDepth,
    Background,
    Outfile,
    Report,
}

/// An animation setting, in the order `--expand` writes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum AnimationSetting {
    Frames,
    StartTime,
    Shutter,
    FrameLength,
}

impl Entry {
    /// Canonical order for elements without a span.
    fn rank(self) -> u8 {
        match self {
            Entry::Camera(_) => 0,
            Entry::Option(_) | Entry::Shadowtransp(_) => 1,
            Entry::Animation(_) => 2,
            Entry::Ambient | Entry::Light(_) => 3,
            Entry::Atmosphere => 4,
            Entry::SurfaceDef(_) | Entry::ApplyDef(_) => 5,
            Entry::Define(_) | Entry::Print(_) => 6,
            Entry::Named(_) => 7,
            Entry::World(_) => 8,
        }
    }
}

/// A scope: the top level or an aggregate, with its current `applysurf`.
struct Scope {
    applied: Option<SurfaceId>,
}

struct Writer<'a> {
    scene: &'a Scene,
    opts: &'a WriteOptions,
    diags: &'a mut Diagnostics,
    out: String,
    depth: usize,
    scopes: Vec<Scope>,
    /// Definitions (surfaces, `applysurf`s, names) inside each aggregate.
    inner_defs: HashMap<NodeId, Vec<(u32, Entry)>>,
    /// Surface names as written (sanitized where needed).
    surface_names: HashMap<SurfaceId, String>,
    object_names: Vec<String>,
    variable_names: Vec<String>,
    /// Expression roots of the variables written so far, to write a shared
    /// subtree as the variable's name.
    expr_vars: HashMap<ExprId, usize>,
    /// Per surface: an anonymous surface made by an `applysurf`.
    applysurf: Vec<bool>,
}

impl<'a> Writer<'a> {
    fn new(scene: &'a Scene, opts: &'a WriteOptions, diags: &'a mut Diagnostics) -> Writer<'a> {
        let mut w = Writer {
            scene,
            opts,
            diags,
            out: String::new(),
            depth: 0,
            scopes: vec![Scope { applied: None }],
            inner_defs: HashMap::new(),
            surface_names: HashMap::new(),
            object_names: Vec::new(),
            variable_names: Vec::new(),
            expr_vars: HashMap::new(),
            applysurf: compute_applysurf(scene),
        };
        w.names();
        w
    }

    fn report(&mut self, code: crate::diagnostic::Code, message: String, help: &str) {
        let mut d = Diagnostic::new(code, message);
        if !help.is_empty() {
            d = d.with_help(help);
        }
        self.diags.push(d);
    }

    /// Names as they will be written; invalid ones are renamed (RS971).
    fn names(&mut self) {
        let scene = self.scene;
        let mut renamed: HashMap<String, String> = HashMap::new();
        let mut fix = |w: &mut Self, kind: &str, name: &str, extra_bad: bool| -> String {
            if is_name(name) && !extra_bad {
                return name.to_string();
            }
            if let Some(n) = renamed.get(&format!("{kind}:{name}")) {
                return n.clone();
            }
            let new = clean_name(name, NameTarget::Ray);
            w.report(
                codes::NAME_RENAMED,
                format!("the {kind} name `{name}` cannot be written in rayshade; written as `{new}`"),
                "rayshade names are a letter followed by letters, digits, `.`, `_` or `-`, and not a keyword",
            );
            renamed.insert(format!("{kind}:{name}"), new.clone());
            new
        };
        for (i, s) in scene.surfaces.iter().enumerate() {
            if let Some(name) = &s.name {
                let n = fix(self, "surface", name, false);
                self.surface_names.insert(SurfaceId(i as u32), n);
            }
        }
        for o in &scene.objects {
            let n = fix(self, "object", &o.name, false);
            self.object_names.push(n);
        }
        for v in &scene.variables {
            let bad = crate::names::is_predefined(&v.name);
            let n = fix(self, "variable", &v.name, bad);
            self.variable_names.push(n);
        }
    }

    // ------------------------------------------------------------ output

    fn line(&mut self, text: &str) {
        for _ in 0..self.depth {
            self.out.push_str(self.opts.indent);
        }
        self.out.push_str(text);
        self.out.push('\n');
    }

    fn num(&mut self, v: f64) -> String {
        if v.is_finite() {
            lexical::number(v)
        } else {
            self.report(
                codes::UNWRITABLE_VALUE,
                format!("the value {v} cannot be written in rayshade; written as 0"),
                "rayshade numbers are finite; check where this value came from",
            );
            "0".into()
        }
    }

    fn nums(&mut self, s: &mut String, values: &[f64]) {
        for &v in values {
            s.push(' ');
            let t = self.num(v);
            s.push_str(&t);
        }
    }

    fn vec(&mut self, s: &mut String, v: DVec3) {
        self.nums(s, &[v.x, v.y, v.z]);
    }

    fn color(&mut self, s: &mut String, c: Color) {
        self.nums(s, &[c.r, c.g, c.b]);
    }

    /// One number if the channels are equal, else three.
    fn intensity(&mut self, s: &mut String, c: Color) {
        if c.r.to_bits() == c.g.to_bits() && c.g.to_bits() == c.b.to_bits() {
            self.nums(s, &[c.r]);
        } else {
            self.color(s, c);
        }
    }

    fn int(&mut self, s: &mut String, v: i32) {
        s.push(' ');
        s.push_str(&lexical::integer(v));
    }

    fn file(&mut self, s: &mut String, f: &FileRef) {
        if !is_file_name(&f.written) {
            self.report(
                codes::UNWRITABLE_FILE_NAME,
                format!(
                    "the file name `{}` cannot be written as one rayshade word or path",
                    f.written
                ),
                "rename the file: rayshade file names are words or paths whose parts start with a letter, without spaces or quotes",
            );
        }
        s.push(' ');
        s.push_str(&f.written);
    }

    // ------------------------------------------------------------ order

    fn write(&mut self) {
        if let Some(h) = self.opts.header.clone() {
            let h = h.replace("*/", "* /");
            self.line(&format!("/* {h} */"));
        }
        let mut top = self.top_entries();
        self.assign_inner_defs(&mut top);
        if !self.scene.dropped.is_empty() {
            let n = self.scene.dropped.len();
            self.report(
                codes::DROPPED_NOT_WRITTEN,
                format!(
                    "{n} degenerate object{} that the reference drops {} not written",
                    if n == 1 { "" } else { "s" },
                    if n == 1 { "is" } else { "are" }
                ),
                "they have no effect on the image; `rayshade fmt` keeps the text as written",
            );
        }
        for (_, e) in top {
            self.entry(e);
        }
    }

    fn top_entries(&self) -> Vec<(u32, Entry)> {
        let s = self.scene;
        let mut v: Vec<(Option<Span>, Entry)> = Vec::new();
        let expand = self.opts.expand;
        let mut setting = |span: Option<Span>, e: Entry| {
            if span.is_some() || expand {
                v.push((span, e));
            }
        };
        let (c, o, a) = (&s.camera, &s.options, &s.animation);
        let sample_span = match (o.samples.span, o.jitter.span) {
            (Some(a), Some(b)) => Some(if a.start <= b.start { a } else { b }),
            (a, b) => a.or(b),
        };
        use {AnimationSetting as A, CameraSetting as C, OptionSetting as O};
        let settings = [
            (c.eye.span, Entry::Camera(C::Eye)),
            (c.look.span, Entry::Camera(C::Look)),
            (c.up.span, Entry::Camera(C::Up)),
            (c.fov.span, Entry::Camera(C::Fov)),
            (c.aperture.span, Entry::Camera(C::Aperture)),
            (c.focaldist.span, Entry::Camera(C::FocalDist)),
            (c.eyesep.span, Entry::Camera(C::EyeSep)),
            (o.screen.span, Entry::Option(O::Screen)),
            (o.window.span, Entry::Option(O::Window)),
            (o.crop.span, Entry::Option(O::Crop)),
            (sample_span, Entry::Option(O::Sample)),
            (o.filter.span, Entry::Option(O::Filter)),
            (o.contrast.span, Entry::Option(O::Contrast)),
            (o.cutoff.span, Entry::Option(O::Cutoff)),
            (o.maxdepth.span, Entry::Option(O::MaxDepth)),
            (o.background.span, Entry::Option(O::Background)),
            (o.outfile.span, Entry::Option(O::Outfile)),
            (o.report.span, Entry::Option(O::Report)),
            (a.frames.span, Entry::Animation(A::Frames)),
            (a.starttime.span, Entry::Animation(A::StartTime)),
            (a.shutter.span, Entry::Animation(A::Shutter)),
            (a.framelength.span, Entry::Animation(A::FrameLength)),
        ];
        for (span, entry) in settings {
            setting(span, entry);
        }
        setting(s.ambient.span, Entry::Ambient);
        if s.atmosphere.is_set() {
            v.push((s.atmosphere.span, Entry::Atmosphere));
        }
        for (i, sp) in s.options.shadowtransp.iter().enumerate() {
            v.push((Some(*sp), Entry::Shadowtransp(i as u32)));
        }
        for (i, l) in s.lights.iter().enumerate() {
            v.push((Some(l.span), Entry::Light(i as u32)));
        }
        for (i, surf) in s.surfaces.iter().enumerate().skip(1) {
            if surf.name.is_some() {
                v.push((Some(surf.span), Entry::SurfaceDef(i as u32)));
            } else if self.applysurf[i] {
                v.push((Some(surf.span), Entry::ApplyDef(i as u32)));
            }
        }
        for (i, var) in s.variables.iter().enumerate() {
            v.push((Some(var.span), Entry::Define(i as u32)));
        }
        for (i, p) in s.prints.iter().enumerate() {
            v.push((Some(p.span), Entry::Print(i as u32)));
        }
        for (i, o) in s.objects.iter().enumerate() {
            v.push((Some(o.span), Entry::Named(i as u32)));
        }
        for id in &s.world {
            v.push((Some(s.node(*id).span), Entry::World(id.0)));
        }
        let mut out: Vec<(u32, u8, Entry)> = v
            .into_iter()
            .map(|(span, e)| {
                let start = span.filter(|s| !s.is_empty()).map_or(0, |s| s.start);
                (start, e.rank(), e)
            })
            .collect();
        // Elements with a span keep the written order; those without (all
        // at 0) the canonical one. The sort is stable within a rank.
        out.sort_by_key(|&(start, rank, _)| (start, if start == 0 { rank } else { 0 }));
        out.into_iter().map(|(s, _, e)| (s, e)).collect()
    }

    /// Moves definitions written inside an aggregate into it.
    fn assign_inner_defs(&mut self, top: &mut Vec<(u32, Entry)>) {
        let s = self.scene;
        let mut aggs: Vec<(u32, u32, NodeId)> = s
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| matches!(n.kind, NodeKind::Aggregate(_)) && !n.span.is_empty())
            .map(|(i, n)| (n.span.start, n.span.end, NodeId(i as u32)))
            .collect();
        if aggs.is_empty() {
            return;
        }
        aggs.sort_by_key(|&(a, b, _)| (a, std::cmp::Reverse(b)));
        let mut keep = Vec::with_capacity(top.len());
        let mut stack: Vec<(u32, u32, NodeId)> = Vec::new();
        let mut next = 0;
        for (start, e) in top.drain(..) {
            let is_def = matches!(
                e,
                Entry::SurfaceDef(_) | Entry::ApplyDef(_) | Entry::Named(_)
            );
            while next < aggs.len() && aggs[next].0 < start {
                while stack.last().is_some_and(|t| t.1 <= aggs[next].0) {
                    stack.pop();
                }
                stack.push(aggs[next]);
                next += 1;
            }
            while stack.last().is_some_and(|t| t.1 <= start) {
                stack.pop();
            }
            match stack.last() {
                Some(&(_, _, agg)) if is_def && start > 0 => {
                    self.inner_defs.entry(agg).or_default().push((start, e));
                }
                _ => keep.push((start, e)),
            }
        }
        *top = keep;
    }

    // ------------------------------------------------------------ entries

    fn entry(&mut self, e: Entry) {
        let s = self.scene;
        let line = match e {
            Entry::Camera(i) => self.camera_line(i),
            Entry::Option(i) => self.option_line(i),
            Entry::Shadowtransp(_) => Some("shadowtransp".to_string()),
            Entry::Animation(i) => Some(self.animation_line(i)),
            Entry::Ambient => {
                let mut t = String::from("light");
                self.intensity(&mut t, s.ambient.value);
                t.push_str(" ambient");
                Some(t)
            }
            Entry::Light(i) => Some(self.light_line(&s.lights[i as usize])),
            Entry::Atmosphere => Some(self.atmosphere_line()),
            Entry::SurfaceDef(i) => {
                let id = SurfaceId(i);
                let surf = &s.surfaces[i as usize];
                let mut t = String::from("surface ");
                t.push_str(&self.surface_names[&id].clone());
                let spec = self.spec(surf, true);
                t.push_str(&spec);
                Some(t)
            }
            Entry::ApplyDef(i) => {
                let surf = &s.surfaces[i as usize];
                let mut t = String::from("applysurf");
                let spec = self.spec(surf, false);
                t.push_str(&spec);
                self.scope().applied = Some(SurfaceId(i));
                Some(t)
            }
            Entry::Define(i) => Some(self.define_line(i)),
            Entry::Print(i) => {
                let mut t = String::from("print");
                self.nums(&mut t, &[s.prints[i as usize].value]);
                Some(t)
            }
            Entry::Named(i) => {
                let o = &s.objects[i as usize];
                let prefix = format!("name {} ", self.object_names[i as usize]);
                self.node(o.root, &prefix);
                None
            }
            Entry::World(i) => {
                self.node(NodeId(i), "");
                None
            }
        };
        if let Some(t) = line {
            self.line(&t);
        }
    }

    /// `keyword` followed by the numbers `values`.
    fn keyword_nums(&mut self, keyword: &str, values: &[f64]) -> String {
        let mut t = keyword.to_string();
        self.nums(&mut t, values);
        t
    }

    /// The camera's setting `which`; `None` when it is not written.
    fn camera_line(&mut self, which: CameraSetting) -> Option<String> {
        let s = self.scene;
        let c = &s.camera;
        Some(match which {
            CameraSetting::Eye => self.keyword_nums("eyep", &c.eye.value.to_array()),
            CameraSetting::Look => self.keyword_nums("lookp", &c.look.value.to_array()),
            CameraSetting::Up => self.keyword_nums("up", &c.up.value.to_array()),
            CameraSetting::Fov => {
                let mut t = self.keyword_nums("fov", &[c.fov.value.horizontal]);
                if let Some(v) = c.fov.value.vertical {
                    self.nums(&mut t, &[v]);
                }
                t
            }
            CameraSetting::Aperture => self.keyword_nums("aperture", &[c.aperture.value]),
            CameraSetting::FocalDist => match c.focaldist.value {
                Some(v) => self.keyword_nums("focaldist", &[v]),
                // `focaldist -1` means "the look distance".
                None if c.focaldist.is_set() => "focaldist -1".to_string(),
                None => return None,
            },
            CameraSetting::EyeSep => self.keyword_nums("eyesep", &[c.eyesep.value?]),
        })
    }

    /// The rendering option `which`; `None` when it is not written.
    fn option_line(&mut self, which: OptionSetting) -> Option<String> {
        let s = self.scene;
        let o = &s.options;
        let mut t = String::new();
        match which {
            OptionSetting::Screen => {
                t.push_str("screen");
                self.int(&mut t, o.screen.value.x);
                self.int(&mut t, o.screen.value.y);
            }
            OptionSetting::Window => {
                let w = o.window.value?;
                t.push_str("window");
                for v in w {
                    self.int(&mut t, v);
                }
            }
            OptionSetting::Crop => t = self.keyword_nums("crop", &o.crop.value),
            OptionSetting::Sample => {
                t.push_str("sample");
                self.int(&mut t, o.samples.value);
                if o.jitter.is_set() || self.opts.expand {
                    t.push_str(if o.jitter.value {
                        " jitter"
                    } else {
                        " nojitter"
                    });
                }
            }
            OptionSetting::Filter => {
                let f = o.filter.value;
                t.push_str(match f.kind {
                    FilterKind::Box => "filter box",
                    FilterKind::Gauss => "filter gauss",
                });
                if let Some(w) = f.width {
                    self.nums(&mut t, &[w]);
                }
            }
            OptionSetting::Contrast => {
                t.push_str("contrast");
                self.color(&mut t, o.contrast.value);
            }
            OptionSetting::Cutoff => {
                t.push_str("cutoff");
                self.intensity(&mut t, o.cutoff.value);
            }
            OptionSetting::MaxDepth => {
                t.push_str("maxdepth");
                self.int(&mut t, o.maxdepth.value);
            }
            OptionSetting::Background => {
                t.push_str("background");
                self.color(&mut t, o.background.value);
            }
            OptionSetting::Outfile => {
                let f = o.outfile.value.as_ref()?;
                t.push_str("outfile");
                self.file(&mut t, f);
            }
            OptionSetting::Report => {
                let r = &o.report.value;
                t.push_str("report");
                if r.verbose {
                    t.push_str(" verbose");
                }
                if r.quiet {
                    t.push_str(" quiet");
                }
                if r.frequency != 10 || self.opts.expand {
                    self.int(&mut t, r.frequency);
                }
                if let Some(f) = &r.file {
                    self.file(&mut t, f);
                }
            }
        }
        Some(t)
    }

    /// The animation setting `which`.
    fn animation_line(&mut self, which: AnimationSetting) -> String {
        let s = self.scene;
        let a = &s.animation;
        match which {
            AnimationSetting::Frames => {
                let mut t = String::from("frames");
                self.int(&mut t, a.frames.value);
                t
            }
            AnimationSetting::StartTime => self.keyword_nums("starttime", &[a.starttime.value]),
            AnimationSetting::Shutter => self.keyword_nums("shutter", &[a.shutter.value]),
            AnimationSetting::FrameLength => {
                self.keyword_nums("framelength", &[a.framelength.value])
            }
        }
    }

    fn light_line(&mut self, l: &Light) -> String {
        let mut t = String::from("light");
        self.intensity(&mut t, l.color);
        t.push(' ');
        t.push_str(l.kind.name());
        match &l.kind {
            LightKind::Point { position } => self.vec(&mut t, *position),
            LightKind::Directional { direction } => self.vec(&mut t, *direction),
            LightKind::Extended { radius, position } => {
                self.nums(&mut t, &[*radius]);
                self.vec(&mut t, *position);
            }
            LightKind::Spot {
                position,
                at,
                coef,
                angles,
            } => {
                self.vec(&mut t, *position);
                self.vec(&mut t, *at);
                self.nums(&mut t, &[*coef]);
                if let Some(SpotAngles { inner, outer }) = angles {
                    self.nums(&mut t, &[*inner, *outer]);
                }
            }
            LightKind::Area {
                corner,
                u_end,
                u_samples,
                v_end,
                v_samples,
            } => {
                self.vec(&mut t, *corner);
                self.vec(&mut t, *u_end);
                self.int(&mut t, *u_samples);
                self.vec(&mut t, *v_end);
                self.int(&mut t, *v_samples);
            }
        }
        if l.noshadow {
            t.push_str(" noshadow");
        }
        t
    }

    fn atmosphere_line(&mut self) -> String {
        let s = self.scene;
        let a = &s.atmosphere.value;
        let mut t = String::from("atmosphere");
        if let Some(v) = a.written_index {
            self.nums(&mut t, &[v]);
        }
        for e in &a.effects {
            match &e.kind {
                EffectKind::Fog { color, thinness } => {
                    t.push_str(" fog");
                    self.color(&mut t, *color);
                    self.color(&mut t, *thinness);
                }
                EffectKind::Mist {
                    color,
                    thinness,
                    zero,
                    scale,
                } => {
                    t.push_str(" mist");
                    self.color(&mut t, *color);
                    self.color(&mut t, *thinness);
                    self.nums(&mut t, &[*zero, *scale]);
                }
                EffectKind::Fogdeck {
                    altitude,
                    offset,
                    scale,
                    chaoscale,
                    octaves,
                    color,
                    thinness,
                } => {
                    t.push_str(" fogdeck");
                    self.nums(&mut t, &[*altitude, *offset]);
                    self.vec(&mut t, *scale);
                    self.nums(&mut t, &[*chaoscale]);
                    self.int(&mut t, *octaves);
                    self.color(&mut t, *color);
                    self.color(&mut t, *thinness);
                }
            }
        }
        t
    }

    /// `define NAME value`, noting the variable that stands for an
    /// animated value.
    fn define_line(&mut self, i: u32) -> String {
        let s = self.scene;
        let v = &s.variables[i as usize];
        let mut t = String::from("define ");
        t.push_str(&self.variable_names[i as usize].clone());
        let value = self.anum(v.value);
        t.push(' ');
        t.push_str(&value);
        if let ANum::Anim(id) = v.value {
            self.expr_vars.entry(id).or_insert(i as usize);
        }
        t
    }

    fn scope(&mut self) -> &mut Scope {
        let last = self.scopes.len() - 1;
        &mut self.scopes[last]
    }

    // ------------------------------------------------------------ surfaces

    /// A surface specification (with a leading space), for a definition
    /// (`surface NAME …`, which may be empty) or a use (never empty, so that
    /// it makes a new surface as the original did).
    fn spec(&mut self, surf: &Surface, definition: bool) -> String {
        let (mut out, base) = match surf.origin {
            SurfaceOrigin::CopyOf(b) => match self.base_name(b) {
                Some(name) => (format!(" {name}"), self.scene.surface(b).clone()),
                None => {
                    self.report(
                        codes::BINDING_APPROXIMATED,
                        "a surface copied from an anonymous surface is written as a new surface"
                            .into(),
                        "",
                    );
                    (String::new(), Surface::new_surface(Span::default()))
                }
            },
            _ => (String::new(), Surface::new_surface(Span::default())),
        };
        let comps = self.components(surf, &base);
        let is_copy = !out.is_empty();
        if comps.is_empty() && !(definition || is_copy) {
            // A bare component list needs one component.
            out.push_str(" ambient");
            let mut t = String::new();
            self.color(&mut t, surf.ambient);
            out.push_str(&t);
        } else if comps.is_empty() && is_copy && !definition {
            // `NAME` alone would share the surface instead of copying it.
            out.push_str(" ambient");
            let mut t = String::new();
            self.color(&mut t, surf.ambient);
            out.push_str(&t);
        }
        out.push_str(&comps);
        out
    }

    /// How to name surface `b` as the base of a copy here.
    fn base_name(&self, b: SurfaceId) -> Option<String> {
        if let Some(n) = self.surface_names.get(&b) {
            return Some(n.clone());
        }
        let applied = self.scopes.last().and_then(|s| s.applied);
        if applied == Some(b) || (b == SurfaceId::DEFAULT && applied.is_none()) {
            return Some("cursurf".into());
        }
        None
    }

    /// The components of `surf` that differ from `base` (all with expand).
    fn components(&mut self, surf: &Surface, base: &Surface) -> String {
        let all = self.opts.expand;
        let mut t = String::new();
        let same_c = |a: Color, b: Color| {
            a.r.to_bits() == b.r.to_bits()
                && a.g.to_bits() == b.g.to_bits()
                && a.b.to_bits() == b.b.to_bits()
        };
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        for (kw, a, b) in [
            ("ambient", surf.ambient, base.ambient),
            ("diffuse", surf.diffuse, base.diffuse),
            ("specular", surf.specular, base.specular),
        ] {
            if all || !same_c(a, b) {
                t.push(' ');
                t.push_str(kw);
                self.color(&mut t, a);
            }
        }
        for (kw, a, b) in [
            ("specpow", surf.specpow, base.specpow),
            ("reflect", surf.reflect, base.reflect),
            ("transp", surf.transp, base.transp),
        ] {
            if all || !same(a, b) {
                t.push(' ');
                t.push_str(kw);
                self.nums(&mut t, &[a]);
            }
        }
        if all || !same_c(surf.body, base.body) {
            t.push_str(" body");
            self.color(&mut t, surf.body);
        }
        for (kw, a, b) in [
            ("index", surf.index, base.index),
            ("extinct", surf.extinct, base.extinct),
        ] {
            if all || !same(a, b) {
                t.push(' ');
                t.push_str(kw);
                self.nums(&mut t, &[a]);
            }
        }
        if all
            || !same(surf.translucency, base.translucency)
            || !same_c(surf.translu_color, base.translu_color)
            || !same(surf.translu_exponent, base.translu_exponent)
        {
            t.push_str(" translu");
            self.nums(&mut t, &[surf.translucency]);
            self.color(&mut t, surf.translu_color);
            self.nums(&mut t, &[surf.translu_exponent]);
        }
        if surf.noshadow {
            if all || !base.noshadow {
                t.push_str(" noshadow");
            }
        } else if base.noshadow {
            self.report(
                codes::BINDING_APPROXIMATED,
                "a copy of a `noshadow` surface without `noshadow` cannot be written; it keeps `noshadow`".into(),
                "",
            );
        }
        t
    }

    /// A surface reference at a use (a primitive, `object`, texture), with
    /// a leading space.
    fn surface_use(&mut self, id: SurfaceId) -> String {
        let applied = self.scopes.last().and_then(|s| s.applied);
        if let Some(n) = self.surface_names.get(&id) {
            return format!(" {n}");
        }
        if applied == Some(id) || (id == SurfaceId::DEFAULT && applied.is_none()) {
            return " cursurf".into();
        }
        let surf = self.scene.surface(id).clone();
        if id == SurfaceId::DEFAULT {
            self.report(
                codes::BINDING_APPROXIMATED,
                "the default surface under an `applysurf` is written as a copy of it".into(),
                "",
            );
            let base = Surface::new_surface(Span::default());
            let mut full = surf.clone();
            full.origin = SurfaceOrigin::New;
            let c = self.components(&full, &base);
            return if c.is_empty() {
                " ambient 0 0 0".into()
            } else {
                c
            };
        }
        self.spec(&surf, false)
    }

    /// Writes `applysurf` when a node bound to the scope's surface needs it.
    fn prepare_binding(&mut self, node: &Node) {
        let applied = self.scopes.last().and_then(|s| s.applied);
        match node.surface {
            Binding::Applied(id) if applied != Some(id) => {
                let spec = if let Some(n) = self.surface_names.get(&id) {
                    format!(" {n}")
                } else if id == SurfaceId::DEFAULT && applied.is_none() {
                    " cursurf".into()
                } else {
                    let surf = self.scene.surface(id).clone();
                    self.spec(&surf, false)
                };
                self.line(&format!("applysurf{spec}"));
                self.scope().applied = Some(id);
            }
            Binding::None
                if applied.is_some() && !matches!(node.kind, NodeKind::Heightfield(_)) =>
            {
                self.report(
                    codes::BINDING_APPROXIMATED,
                    format!(
                        "a {} without a surface follows an `applysurf` and picks that surface up",
                        node.kind.name()
                    ),
                    "bind a surface to it explicitly in the model",
                );
            }
            Binding::Explicit(id) if matches!(node.kind, NodeKind::Aggregate(_)) => {
                self.report(
                    codes::BINDING_APPROXIMATED,
                    format!(
                        "a surface bound to a {} is written as an `applysurf` before it",
                        node.kind.name()
                    ),
                    "rayshade binds surfaces to aggregates only through `applysurf`",
                );
                if applied != Some(id) {
                    let spec = self.surface_use(id);
                    self.line(&format!("applysurf{spec}"));
                    self.scope().applied = Some(id);
                }
            }
            _ => {}
        }
    }

    // ------------------------------------------------------------ objects

    /// Writes a node (with `prefix`, e.g. `name foo `) and its transforms and
    /// textures.
    fn node(&mut self, id: NodeId, prefix: &str) {
        let s = self.scene;
        let node = s.node(id);
        self.prepare_binding(node);
        let explicit = match node.surface {
            Binding::Explicit(sid) if !matches!(node.kind, NodeKind::Aggregate(_)) => {
                Some(self.surface_use(sid))
            }
            _ => None,
        };
        let surf = explicit.unwrap_or_default();
        let mut t = String::from(prefix);
        match &node.kind {
            NodeKind::Aggregate(agg) => {
                t.push_str(agg.kind.keyword());
                if let AggregateKind::Grid { nx, ny, nz } = agg.kind {
                    self.int(&mut t, nx);
                    self.int(&mut t, ny);
                    self.int(&mut t, nz);
                }
                self.line(&t);
                self.depth += 1;
                self.scopes.push(Scope { applied: None });
                let mut items: Vec<(u32, bool, u32)> = agg
                    .children
                    .iter()
                    .map(|c| (s.node(*c).span.start, false, c.0))
                    .collect();
                let defs = self.inner_defs.remove(&id).unwrap_or_default();
                let mut def_entries = Vec::new();
                for (i, (start, e)) in defs.into_iter().enumerate() {
                    items.push((start, true, i as u32));
                    def_entries.push(e);
                }
                // Children keep their order; definitions go where written.
                let children_sorted = items
                    .iter()
                    .filter(|x| !x.1)
                    .map(|x| x.0)
                    .collect::<Vec<_>>()
                    .windows(2)
                    .all(|w| w[0] <= w[1]);
                if children_sorted {
                    items.sort_by_key(|&(start, is_def, _)| (start, !is_def));
                } else {
                    // Spans out of order (built by a tool): children in
                    // order, then the definitions.
                    items.sort_by_key(|&(_, is_def, _)| is_def);
                }
                for (_, is_def, i) in items {
                    if is_def {
                        self.entry(def_entries[i as usize]);
                    } else {
                        self.node(NodeId(i), "");
                    }
                }
                self.scopes.pop();
                self.depth -= 1;
                t = "end".into();
            }
            NodeKind::Instance { object } => {
                t.push_str("object");
                t.push_str(&surf);
                t.push(' ');
                t.push_str(&self.object_name(*object));
            }
            kind => {
                t.push_str(kind.name());
                t.push_str(&surf);
                self.primitive_args(&mut t, kind);
            }
        }
        self.transforms(&mut t, &node.transforms);
        self.line(&t);
        if !node.textures.is_empty() {
            self.depth += 1;
            for tex in node.textures.iter() {
                let mut t = String::from("texture ");
                t.push_str(tex.kind.name());
                self.texture_args(&mut t, &tex.kind);
                self.transforms(&mut t, &tex.transforms);
                self.line(&t);
            }
            self.depth -= 1;
        }
    }

    fn object_name(&self, id: ObjectId) -> String {
        self.object_names
            .get(id.0 as usize)
            .cloned()
            .unwrap_or_else(|| format!("object{}", id.0))
    }

    fn primitive_args(&mut self, t: &mut String, kind: &NodeKind) {
        match kind {
            NodeKind::Sphere { radius, center } => {
                self.nums(t, &[*radius]);
                self.vec(t, *center);
            }
            NodeKind::Box { corner1, corner2 } => {
                self.vec(t, *corner1);
                self.vec(t, *corner2);
            }
            NodeKind::Torus {
                major,
                minor,
                center,
                axis,
            } => {
                self.nums(t, &[*major, *minor]);
                self.vec(t, *center);
                self.vec(t, *axis);
            }
            NodeKind::Blob(b) => {
                self.nums(t, &[b.threshold]);
                for m in &b.balls {
                    self.nums(t, &[m.strength, m.radius]);
                    self.vec(t, m.center);
                }
            }
            NodeKind::Cylinder { radius, base, top } => {
                self.nums(t, &[*radius]);
                self.vec(t, *base);
                self.vec(t, *top);
            }
            NodeKind::Cone {
                base_radius,
                base,
                top_radius,
                top,
            } => {
                self.nums(t, &[*base_radius]);
                self.vec(t, *base);
                self.nums(t, &[*top_radius]);
                self.vec(t, *top);
            }
            NodeKind::Disc {
                radius,
                center,
                normal,
            } => {
                self.nums(t, &[*radius]);
                self.vec(t, *center);
                self.vec(t, *normal);
            }
            NodeKind::Plane { point, normal } => {
                self.vec(t, *point);
                self.vec(t, *normal);
            }
            NodeKind::Triangle(tri) => self.triangle(t, tri),
            NodeKind::Poly(vs) => {
                for v in vs.iter() {
                    self.vec(t, *v);
                }
            }
            NodeKind::Heightfield(h) => self.file(t, &h.file),
            NodeKind::Aggregate(_) | NodeKind::Instance { .. } => {}
        }
    }

    fn triangle(&mut self, t: &mut String, tri: &Triangle) {
        let (points, uvs) = (tri.points(), tri.uvs());
        let normals = match (tri.normals(), uvs) {
            (None, Some(_)) => {
                self.report(
                    codes::BINDING_APPROXIMATED,
                    "a triangle with uvs but no vertex normals is written as a `triangleuv` with its face normal".into(),
                    "",
                );
                let p = points;
                let n = (p[1] - p[0]).cross(p[2] - p[1]);
                Some([n, n, n])
            }
            (n, _) => n,
        };
        for i in 0..3 {
            self.vec(t, points[i]);
            if let Some(n) = normals {
                self.vec(t, n[i]);
            }
            if let Some(uv) = uvs {
                self.nums(t, &[uv[i].x, uv[i].y]);
            }
        }
    }

    fn mapping(&mut self, t: &mut String, m: &Mapping) {
        t.push_str(match m.kind {
            MapKind::Uv => " map uv",
            MapKind::Planar => " map planar",
            MapKind::Cylindrical => " map cylindrical",
            MapKind::Spherical => " map spherical",
        });
        if let Some(vs) = m.vectors {
            for v in vs {
                self.vec(t, v);
            }
        }
    }

    fn texture_args(&mut self, t: &mut String, kind: &TextureKind) {
        match kind {
            TextureKind::Checker { surface } => {
                let s = self.surface_use(*surface);
                t.push_str(&s);
            }
            TextureKind::Blotch { mix, surface } => {
                self.nums(t, &[*mix]);
                let s = self.surface_use(*surface);
                t.push_str(&s);
            }
            TextureKind::Bump { scale } => self.nums(t, &[*scale]),
            TextureKind::Marble { colormap } => {
                if let Some(f) = colormap {
                    self.file(t, f);
                }
            }
            TextureKind::Fbm {
                offset,
                scale,
                h,
                lambda,
                octaves,
                threshold,
                colormap,
            } => {
                self.nums(t, &[*offset, *scale, *h, *lambda]);
                self.int(t, *octaves);
                self.nums(t, &[*threshold]);
                if let Some(f) = colormap {
                    self.file(t, f);
                }
            }
            TextureKind::Fbmbump {
                offset,
                scale,
                h,
                lambda,
                octaves,
            } => {
                self.nums(t, &[*offset, *scale, *h, *lambda]);
                self.int(t, *octaves);
            }
            TextureKind::Wood => {}
            TextureKind::Gloss { glossiness } => self.nums(t, &[*glossiness]),
            TextureKind::Cloud {
                scale,
                h,
                lambda,
                octaves,
                cthresh,
                lthresh,
                transcale,
            } => {
                self.nums(t, &[*scale, *h, *lambda]);
                self.int(t, *octaves);
                self.nums(t, &[*cthresh, *lthresh, *transcale]);
            }
            TextureKind::Sky {
                scale,
                h,
                lambda,
                octaves,
                cthresh,
                lthresh,
            } => {
                self.nums(t, &[*scale, *h, *lambda]);
                self.int(t, *octaves);
                self.nums(t, &[*cthresh, *lthresh]);
            }
            TextureKind::Stripe {
                surface,
                width,
                bump,
                mapping,
            } => {
                let s = self.surface_use(*surface);
                t.push_str(&s);
                self.nums(t, &[*width, *bump]);
                if mapping.span.is_some() || mapping.kind != MapKind::Uv || self.opts.expand {
                    self.mapping(t, mapping);
                }
            }
            TextureKind::Windy {
                scale,
                windscale,
                chaoscale,
                bumpscale,
                octaves,
                tscale,
                hscale,
                offset,
            } => {
                self.nums(t, &[*scale, *windscale, *chaoscale, *bumpscale]);
                self.int(t, *octaves);
                self.nums(t, &[*tscale, *hscale, *offset]);
            }
            TextureKind::Mount {
                colormap,
                turbulence,
                slope,
            } => {
                self.file(t, colormap);
                self.nums(t, &[*turbulence, *slope]);
            }
            TextureKind::Image(img) => {
                self.file(t, &img.file);
                let all = self.opts.expand;
                let component = match img.component {
                    ImageComponent::Color => None,
                    ImageComponent::Ambient => Some("ambient"),
                    ImageComponent::Diffuse => Some("diffuse"),
                    ImageComponent::Specular => Some("specular"),
                    ImageComponent::Body => Some("body"),
                    ImageComponent::Reflect => Some("reflect"),
                    ImageComponent::Transp => Some("transp"),
                    ImageComponent::Specpow => Some("specpow"),
                    ImageComponent::Index => Some("index"),
                    ImageComponent::Bump => Some("bump"),
                };
                if let Some(c) = component {
                    let _ = write!(t, " component {c}");
                }
                if all
                    || img.range_hi != 1.0
                    || img.range_lo != 0.0
                    || img.range_lo.is_sign_negative()
                {
                    t.push_str(" range");
                    self.nums(t, &[img.range_hi, img.range_lo]);
                }
                if img.smooth {
                    t.push_str(" smooth");
                }
                if let Some(s) = img.textsurf {
                    t.push_str(" textsurf");
                    let s = self.surface_use(s);
                    t.push_str(&s);
                }
                if all || img.tile[0].to_bits() != 0 || img.tile[1].to_bits() != 0 {
                    t.push_str(" tile");
                    self.nums(t, &img.tile);
                }
                if img.mapping.span.is_some() || img.mapping.kind != MapKind::Uv || all {
                    self.mapping(t, &img.mapping);
                }
            }
        }
    }

    // ------------------------------------------------------------ transforms

    fn transforms(&mut self, t: &mut String, list: &[Transform]) {
        for tr in list {
            match &tr.op {
                TransformOp::Translate { by } => {
                    t.push_str(" translate");
                    self.avec(t, *by);
                }
                TransformOp::Scale { by } => {
                    t.push_str(" scale");
                    self.avec(t, *by);
                }
                TransformOp::Rotate { axis, degrees } => {
                    t.push_str(" rotate");
                    self.avec(t, *axis);
                    let d = self.anum(*degrees);
                    t.push(' ');
                    t.push_str(&d);
                }
                TransformOp::Matrix { rows, translate } => {
                    t.push_str(" transform");
                    for r in rows.iter() {
                        self.avec(t, *r);
                    }
                    let zero = translate.0.iter().all(|n| n.constant() == Some(0.0))
                        && translate.0.iter().all(|n| match n {
                            ANum::Const(v) => v.to_bits() == 0,
                            ANum::Anim(_) => false,
                        });
                    if !zero || self.opts.expand {
                        self.avec(t, *translate);
                    }
                }
            }
        }
    }

    fn avec(&mut self, t: &mut String, v: AVec3) {
        for n in v.0 {
            let s = self.anum(n);
            t.push(' ');
            t.push_str(&s);
        }
    }

    /// An animated number: a plain number, or a parenthesized expression.
    fn anum(&mut self, n: ANum) -> String {
        match n {
            ANum::Const(v) => self.num(v),
            ANum::Anim(id) => {
                // A variable's own value is written before its name is
                // known (`expr_vars` gets it after the `define`).
                let e = self.expr(id, 0);
                format!("({e})")
            }
        }
    }

    /// An expression at a precedence level (0 any, 1 sum, 2 product, 3
    /// unary, 5 atom), parenthesized when it binds looser.
    fn expr(&mut self, id: ExprId, min: u8) -> String {
        if let Some(&v) = self.expr_vars.get(&id) {
            // `time` and `frame` are shared leaves: a `define t (time)`
            // makes every later `time` the same node, written either way.
            if !matches!(self.scene.exprs.get(id), AnimExpr::Time | AnimExpr::Frame) {
                return self.variable_names[v].clone();
            }
        }
        let (text, level) = match self.scene.exprs.get(id) {
            AnimExpr::Const(v) => {
                let s = self.num(v);
                let level = if s.starts_with('-') { 3 } else { 5 };
                (s, level)
            }
            AnimExpr::Time => ("time".into(), 5),
            AnimExpr::Frame => ("frame".into(), 5),
            AnimExpr::Neg(a) => {
                let inner = self.expr(a, 3);
                let inner = if inner.starts_with('-') {
                    format!("({inner})")
                } else {
                    inner
                };
                (format!("-{inner}"), 3)
            }
            AnimExpr::Call(f, a) => {
                let name = match f {
                    Func1::Sin => "sin",
                    Func1::Cos => "cos",
                    Func1::Tan => "tan",
                    Func1::Asin => "asin",
                    Func1::Acos => "acos",
                    Func1::Atan => "atan",
                    Func1::Sqrt => "sqrt",
                };
                let inner = self.expr(a, 0);
                (format!("{name}({inner})"), 5)
            }
            AnimExpr::Linear(args) => {
                let parts: Vec<String> = args.iter().map(|a| self.expr(*a, 0)).collect();
                (format!("linear({})", parts.join(", ")), 5)
            }
            AnimExpr::Binary(Op2::Hypot, a, b) => {
                let a = self.expr(a, 0);
                let b = self.expr(b, 0);
                (format!("hypot({a}, {b})"), 5)
            }
            AnimExpr::Binary(op, a, b) => {
                let (sym, level, lmin, rmin) = match op {
                    Op2::Add => ("+", 1, 1, 2),
                    Op2::Sub => ("-", 1, 1, 2),
                    Op2::Mul => ("*", 2, 2, 3),
                    Op2::Div => ("/", 2, 2, 3),
                    Op2::Rem => ("%", 2, 2, 3),
                    // `power = atom [^ unary]`: the base must be an atom.
                    Op2::Pow | Op2::Hypot => ("^", 4, 5, 3),
                };
                let a = self.expr(a, lmin);
                let b = self.expr(b, rmin);
                (format!("{a} {sym} {b}"), level)
            }
        };
        if level < min {
            format!("({text})")
        } else {
            text
        }
    }
}

/// For each surface, whether it is an anonymous surface made by an
/// `applysurf`: bound by [`Binding::Applied`], or with a span that lies
/// outside every object and texture that names it.
fn compute_applysurf(scene: &Scene) -> Vec<bool> {
    let n = scene.surfaces.len();
    let mut applied = vec![false; n];
    // Spans of the objects (and textures) that name each surface inline.
    let mut inline = vec![false; n];
    let mut used = vec![false; n];
    let mark = |id: SurfaceId, holder: Span, inline: &mut Vec<bool>, used: &mut Vec<bool>| {
        let i = id.0 as usize;
        if i >= n {
            return;
        }
        used[i] = true;
        let s = scene.surfaces[i].span;
        if !holder.is_empty() && holder.start <= s.start && s.end <= holder.end {
            inline[i] = true;
        }
    };
    for node in &scene.nodes {
        match node.surface {
            Binding::Applied(id) => {
                if let Some(a) = applied.get_mut(id.0 as usize) {
                    *a = true;
                }
            }
            Binding::Explicit(id) => mark(id, node.span, &mut inline, &mut used),
            Binding::None => {}
        }
        for tex in node.textures.iter() {
            let ids: Vec<SurfaceId> = match &tex.kind {
                TextureKind::Checker { surface }
                | TextureKind::Blotch { surface, .. }
                | TextureKind::Stripe { surface, .. } => vec![*surface],
                TextureKind::Image(img) => img.textsurf.into_iter().collect(),
                _ => Vec::new(),
            };
            for id in ids {
                mark(id, tex.span, &mut inline, &mut used);
            }
        }
    }
    (0..n)
        .map(|i| {
            let s = &scene.surfaces[i];
            if i == 0 || s.name.is_some() {
                return false;
            }
            applied[i] || (!inline[i] && (!s.span.is_empty() || !used[i]))
        })
        .collect()
}
