//! Lowering: syntax tree items → scene model.
//!
//! The parser sends items to a [`Lowerer`] (a [`Sink`]) in file order, and
//! the lowerer executes each one as the reference's parser actions do when
//! their rule is reduced (LANGUAGE.md §1): numbers are evaluated at once,
//! names are resolved against what was defined *before* the item, surfaces
//! are bound by the rules of §13, degenerate primitives are dropped with the
//! reference's warnings, aggregates are closed at `end`. After the last item,
//! [`Lowerer::finish`] runs the checks the reference makes after parsing
//! (camera, window, report frequency, "nothing to render").
//!
//! Error policy: every problem is reported once, where it is, and the
//! lowering carries on. A value that could not be computed (a syntax error
//! placeholder, an undefined name, NaN) is *poisoned*: the item that needs it
//! is left out silently, names it would have defined are registered as
//! poisoned so later uses stay quiet, and an aggregate that lost a member to
//! an error does not also report itself as empty.
//!
//! The submodules split the work by topic: [`expr`] (numbers and
//! variables), `surface` (surfaces and `applysurf`), `objects` (primitives,
//! aggregates, instances, transforms, textures), `options` (camera, image
//! options, animation, lights, atmosphere, the post-parse checks), `files`
//! (data files named by the scene) and `names` (symbol tables and
//! did-you-mean suggestions).

pub mod expr;
mod files;
mod names;
mod objects;
mod options;
mod pipeline;
mod surface;
#[cfg(test)]
mod tests;

use std::path::PathBuf;
use std::sync::Arc;

use crate::diagnostic::{Code, Diagnostic, Diagnostics, Locator, Severity};
use crate::scene::{ExprId, Scene, SurfaceId};
use crate::span::{SourceUnit, Span};
use crate::syntax::ast::{AggregateHead, AggregateTail, Item, ItemKind, Namespace};
use crate::syntax::lexer::LexOptions;
use crate::syntax::parser::{parse_unit, ParseOptions, PlainPrimitive, Sink};

use names::{NameMap, ObjEntry, SurfEntry, VarEntry};
use objects::Frame;

#[derive(Clone, Debug)]
pub struct LowerOptions {
    /// Severity for a data file (image, height field, colormap) that cannot
    /// be read: a warning for `check` and `lint`, an error for `render` and
    /// `convert`.
    pub data_file_severity: Severity,
    /// Whether the command reads image textures' files; when it does not,
    /// an image file that cannot be read is a warning whatever
    /// `data_file_severity` says.
    pub image_files: ImageFiles,
    /// Severity for an image or colormap that a texture reads, when it
    /// differs from `data_file_severity` (`convert`: a warning, since the
    /// texture is then dropped with its own diagnostic, RS906).
    pub texture_file_severity: Option<Severity>,
    /// Directory of the scene file: data files not found in the working
    /// directory (where the reference looks) are looked for here.
    pub scene_dir: Option<PathBuf>,
    /// Note the parts of items that lint's fixes edit
    /// ([`crate::syntax::parts`]). On unless a command that never lints
    /// says so (check, render, convert, info, fmt): a million flat
    /// triangles' parts take 36 MB.
    pub item_parts: bool,
}

impl Default for LowerOptions {
    fn default() -> Self {
        LowerOptions {
            data_file_severity: Severity::Warning,
            image_files: ImageFiles::Read,
            texture_file_severity: None,
            scene_dir: None,
            item_parts: true,
        }
    }
}

/// What the command does with the files of image textures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFiles {
    /// It reads them (`render`, as the reference, which stops when one
    /// cannot be opened) or reports on them (`check`, `lint`): a file that
    /// cannot be read has `data_file_severity`.
    Read,
    /// It goes on without them (`verify` leaves textures out of both
    /// renders, `convert` drops a texture whose image it cannot read, or
    /// writes a `.ray` with the name as it is): a file that cannot be read
    /// is a warning, whose help ends with `outcome` (what becomes of the
    /// texture, e.g. "`convert` goes on without this texture").
    NotRead { outcome: &'static str },
}

/// When to use more threads for a unit (large scenes are the ones that
/// take time: a million spheres).
#[derive(Clone, Copy, Debug)]
pub struct Threads {
    /// From this size on the parser runs on a second thread and sends
    /// batches of items to the lowering thread (a pipeline).
    pub pipeline_min_bytes: usize,
    /// From this size on a third thread reads the second half's run of plain
    /// primitives ahead (see [`crate::syntax::parser::read_plain_run`]).
    pub prescan_min_bytes: usize,
}

impl Default for Threads {
    fn default() -> Self {
        Threads {
            pipeline_min_bytes: 2 << 20,
            prescan_min_bytes: 16 << 20,
        }
    }
}

impl Threads {
    /// Everything on the calling thread.
    pub const SEQUENTIAL: Threads = Threads {
        pipeline_min_bytes: usize::MAX,
        prescan_min_bytes: usize::MAX,
    };
}

/// Parses and lowers a preprocessed unit.
pub fn lower_unit(
    unit: Arc<SourceUnit>,
    lex: LexOptions,
    options: &LowerOptions,
    diags: &mut Diagnostics,
) -> Scene {
    lower_unit_with(unit, lex, options, diags, Threads::default())
}

/// [`lower_unit`] with explicit threading thresholds. The scene and the
/// diagnostics are the same whatever they are.
pub fn lower_unit_with(
    unit: Arc<SourceUnit>,
    lex: LexOptions,
    lower_options: &LowerOptions,
    diags: &mut Diagnostics,
    threads: Threads,
) -> Scene {
    let parse_once = |options: ParseOptions| {
        let mut lowerer = Lowerer::new(unit.clone(), lower_options);
        // Both lists keep as many as the caller's does (`--max-errors`).
        lowerer.diags = Diagnostics::with_cap(diags.cap());
        let mut parse_diags = Diagnostics::with_cap(diags.cap());
        let parsed = if unit.text.len() >= threads.pipeline_min_bytes {
            let prescan = unit.text.len() >= threads.prescan_min_bytes;
            pipeline::parse_and_lower(&unit, options, &mut lowerer, &mut parse_diags, prescan)
        } else {
            parse_unit(
                &unit,
                options,
                &mut pipeline::NotingParts(&mut lowerer),
                &mut parse_diags,
            )
        };
        (lowerer, parse_diags, parsed)
    };
    let mut run = parse_once(ParseOptions::from(lex));
    if run.2.unclosed > 0 {
        // Aggregates left open: the file is read again, knowing how many
        // `end`s are missing, so that they are placed where the layout
        // shows them (see `ParseOptions::missing_ends`) and what follows
        // is not read as their members. Only broken files pay for this.
        run = parse_once(ParseOptions {
            lex,
            missing_ends: run.2.unclosed,
        });
    }
    let (lowerer, parse_diags, parsed) = run;
    let errors_before = diags.has_errors() || parse_diags.has_errors();
    let (mut scene, lowered) = lowerer.finish_with(errors_before);
    scene.comments = parsed.comments;
    diags.extend(parse_diags);
    // The parser holds its list while it feeds the lowerer, so the lowerer
    // collects its own findings and they are appended here.
    let lowered = names::without_include_cascade(diags, lowered);
    diags.extend(lowered);
    scene
}

/// Bytes of text per node the arena of a large unit is reserved for. A
/// plain primitive takes at least 15 (`sphere 1 0 0 0` and a newline),
/// generated scenes 30–45; a unit with more nodes than that makes the
/// arena grow as usual (`realloc` moves the mapping with its huge-page
/// advice).
const BYTES_PER_NODE: usize = 32;

/// Reserves the node arena of a large unit at once and asks for huge pages
/// for it: a million nodes are 120 MB, 30,000 page faults in 4 KiB pages
/// (see [`crate::huge_pages`]). Reserved but untouched memory costs no
/// resident memory.
fn reserve_nodes(nodes: &mut Vec<crate::scene::Node>, text_len: usize) {
    let estimate = text_len / BYTES_PER_NODE;
    if estimate * std::mem::size_of::<crate::scene::Node>() >= crate::huge_pages::MIN_BYTES {
        nodes.reserve_exact(estimate);
        crate::huge_pages::advise_vec(nodes);
    }
}

/// Turns parser items into a [`Scene`]; see the module documentation.
pub struct Lowerer {
    unit: Arc<SourceUnit>,
    options: LowerOptions,
    scene: Scene,
    diags: Diagnostics,
    /// Variables (`define`), the predefined names excluded.
    vars: NameMap<VarEntry>,
    /// Named surfaces.
    surfaces: NameMap<SurfEntry>,
    /// Named objects.
    objects: NameMap<ObjEntry>,
    /// Open scopes: `frames[0]` is the top level (the World list), then one
    /// per open aggregate.
    frames: Vec<Frame>,
    /// Shared `time` and `frame` leaves of the expression arena.
    time_node: Option<ExprId>,
    frame_node: Option<ExprId>,
    /// Where the frequency of the `report` in effect was written.
    report_frequency_span: Option<Span>,
    /// The last surface name looked up and what it resolved to: scenes name
    /// the same surface on thousands of primitives in a row. Cleared
    /// whenever the surface table changes.
    last_surface: Option<(Box<str>, SurfaceId)>,
    /// Reused buffer for a primitive's evaluated numbers.
    args: Vec<(f64, Span)>,
}

impl Lowerer {
    pub fn new(unit: Arc<SourceUnit>, options: &LowerOptions) -> Lowerer {
        let mut scene = Scene::new(unit.clone());
        scene.item_parts.noting = options.item_parts;
        reserve_nodes(&mut scene.nodes, unit.text.len());
        Lowerer {
            scene,
            unit,
            options: options.clone(),
            diags: Diagnostics::new(),
            vars: NameMap::default(),
            surfaces: NameMap::default(),
            objects: NameMap::default(),
            frames: vec![Frame::top()],
            time_node: None,
            frame_node: None,
            report_frequency_span: None,
            last_surface: None,
            args: Vec::new(),
        }
    }

    /// Runs the post-parse checks and returns the scene and the lowering's
    /// diagnostics.
    pub fn finish(self) -> (Scene, Diagnostics) {
        self.finish_with(false)
    }

    /// [`Lowerer::finish`] for a unit in which earlier stages (the
    /// preprocessor, the parser) reported errors if `errors_before`: then
    /// the checks that only repeat an error's consequences ("nothing to
    /// render" when the objects were the broken items) stay quiet.
    pub fn finish_with(mut self, errors_before: bool) -> (Scene, Diagnostics) {
        // The parser closes every aggregate it opens (with `end_span: None`
        // when the file ends first); frames still open here can only come
        // from a misbehaving sink user and are discarded quietly.
        while self.frames.len() > 1 {
            self.frames.pop();
            if let Some(top) = self.frames.last_mut() {
                top.tainted = true;
            }
        }
        if let Some(top) = self.frames.pop() {
            self.scene.world = top.children;
            let errors = errors_before || self.diags.has_errors();
            self.finish_checks(top.tainted || errors);
        }
        (self.scene, self.diags)
    }

    // ------------------------------------------------------------ diagnostics

    /// The text of a unit span.
    fn text(&self, span: Span) -> &str {
        self.unit.text_of(span)
    }

    /// True when a diagnostic of this severity would only be counted, not
    /// kept (see [`Diagnostics::push`]): then it is not worth building.
    fn muted(&self, severity: Severity) -> bool {
        !self.diags.keeps(severity)
    }

    /// Starts a diagnostic with a primary label.
    fn diag(
        &self,
        code: Code,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Diagnostic {
        Locator::new(&self.unit.map).label(Diagnostic::new(code, message), span, Some(label.into()))
    }

    /// Adds a secondary label.
    fn label(&self, d: Diagnostic, span: Span, label: impl Into<String>) -> Diagnostic {
        Locator::new(&self.unit.map).label(d, span, Some(label.into()))
    }

    /// Adds a note pointing at a unit span.
    fn note(&self, d: Diagnostic, message: impl Into<String>, span: Span) -> Diagnostic {
        let at = self.unit.map.resolve(span).map(|r| r.span);
        d.with_note(message, at)
    }

    fn emit(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Counts a diagnostic that would be dropped anyway without building it.
    /// Returns true if it was muted (the caller then builds nothing).
    fn mute(&mut self, code: Code, severity: Severity) -> bool {
        if self.muted(severity) {
            self.diags
                .push(Diagnostic::new(code, code.summary).with_severity(severity));
            true
        } else {
            false
        }
    }

    // ------------------------------------------------------------ scopes

    fn frame(&mut self) -> &mut Frame {
        // `frames` is never empty before `finish`.
        if self.frames.is_empty() {
            self.frames.push(Frame::top());
        }
        let last = self.frames.len() - 1;
        &mut self.frames[last]
    }

    /// The current `applysurf` surface of the innermost scope.
    fn applied(&self) -> Option<SurfaceId> {
        self.frames.last().and_then(|f| f.applied)
    }

    /// Marks the current scope as having lost something to an error.
    fn taint(&mut self) {
        self.frame().tainted = true;
    }

    /// Notes the words of a rejected item in [`Scene::names_in_errors`]:
    /// `sphere red 1 0 0` does use the surface `red`.
    fn note_names_in_error(&mut self, span: Span) {
        /// Longer words are no names anyone defined.
        const LONGEST: usize = 256;
        let text = self.unit.text_of(span);
        let mut lexer = crate::syntax::lexer::Lexer::new(text, LexOptions::default());
        loop {
            let t = lexer.next_token();
            match t.kind {
                crate::syntax::token::TokenKind::Eof => break,
                crate::syntax::token::TokenKind::Ident if t.span.len() as usize <= LONGEST => {
                    let word = text.get(t.span.range()).unwrap_or("");
                    if !self.scene.names_in_errors.contains(word) {
                        self.scene.names_in_errors.insert(word.into());
                    }
                }
                _ => {}
            }
        }
    }

    /// Registers the name an erroneous item was defining, so that later uses
    /// are not reported as undefined.
    fn poison_name(&mut self, namespace: Namespace, span: Span) {
        let name: Box<str> = self.text(span).into();
        match namespace {
            Namespace::Variable => {
                self.vars.entry(name).or_insert(VarEntry::Poisoned);
            }
            Namespace::Surface => {
                self.last_surface = None;
                self.surfaces.entry(name).or_insert(SurfEntry::Poisoned);
            }
            Namespace::Object => {
                self.objects.insert(name, ObjEntry::Poisoned);
            }
        }
    }
}

impl Sink for Lowerer {
    fn item(&mut self, item: Item) {
        let span = item.span;
        // The common case by reference: no copies of the large item.
        if let ItemKind::Instance(inst) = &item.kind {
            if !matches!(inst.object, crate::syntax::ast::Object::Aggregate(_)) {
                self.instance_ref(inst, span);
                return;
            }
        }
        match item.kind {
            ItemKind::Instance(inst) => self.instance_item(inst, span),
            ItemKind::SurfaceDef { name, surface } => {
                self.surface_def(name, surface.as_ref(), span)
            }
            ItemKind::ApplySurf(spec) => self.applysurf(&spec),
            ItemKind::Define { name, value } => self.define(name, &value, span),
            ItemKind::Print(e) => self.print(&e, span),
            ItemKind::Error { defines } => {
                self.taint();
                if let Some((namespace, name)) = defines {
                    self.poison_name(namespace, name.span);
                }
                self.note_names_in_error(span);
            }
            kind => self.option_item(kind, span),
        }
    }

    fn begin_aggregate(&mut self, head: AggregateHead) {
        self.begin(head);
    }

    fn end_aggregate(&mut self, tail: AggregateTail) {
        self.end(tail);
    }

    fn plain_primitive(&mut self, primitive: &PlainPrimitive<'_>) {
        self.plain_primitive(primitive);
    }
}
