//! Names and places of a unit: the outline (document symbols), go to
//! definition and find references for named objects, surfaces, `#define`
//! macros and `#include` targets, across the files of the unit.
//!
//! The [`Index`] is made by parsing the unit once more with a sink that
//! keeps only names (the parser's fast lane for plain primitives hands it
//! just their surface name), and from the preprocessor's source map: its
//! expansions are the macro calls, its files' `included_from` the
//! `#include` lines. Every place is resolved to the file the user wrote
//! (a name spelled in a macro body is found there).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use lsp_types::{DocumentSymbol, Location, SymbolKind};

use crate::diagnostic::Diagnostics;
use crate::span::{FileId, FileSpan, SourceMap, SourceUnit, Span};
use crate::syntax::ast::*;
use crate::syntax::lexer::LexOptions;
use crate::syntax::parser::{parse, PlainPrimitive, Sink};

use super::documents::normal_path;
use super::places::{location, place};

/// The namespaces a name can be looked up in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NameKind {
    Object,
    Surface,
    Macro,
    Variable,
}

impl NameKind {
    pub fn as_str(self) -> &'static str {
        match self {
            NameKind::Object => "object",
            NameKind::Surface => "surface",
            NameKind::Macro => "macro",
            NameKind::Variable => "variable",
        }
    }
}

/// A name written somewhere: defined or used.
#[derive(Clone, Copy, Debug)]
pub struct Written {
    pub kind: NameKind,
    /// Index into [`Index::names`].
    pub name: u32,
    /// The name itself, in the file.
    pub span: FileSpan,
    /// Its offset in the unit text (`u32::MAX` for macros, which are not
    /// in it).
    pub unit_start: u32,
}

/// A definition: the name and the whole item it names.
#[derive(Clone, Copy, Debug)]
pub struct Definition {
    pub written: Written,
    pub item: FileSpan,
}

/// A file `#include`d by the unit: the directive and the file.
#[derive(Clone, Debug)]
pub struct Include {
    pub directive: FileSpan,
    pub target: PathBuf,
}

/// An entry of the outline, before it is placed in a document.
#[derive(Clone, Debug)]
pub struct Entry {
    pub name: String,
    pub detail: Option<String>,
    pub kind: SymbolKind,
    pub range: FileSpan,
    pub selection: FileSpan,
    pub children: Vec<Entry>,
}

/// What the language server knows of a unit's names.
#[derive(Default)]
pub struct Index {
    pub names: Vec<Box<str>>,
    ids: HashMap<Box<str>, u32>,
    pub definitions: Vec<Definition>,
    pub uses: Vec<Written>,
    pub includes: Vec<Include>,
    pub outline: Vec<Entry>,
}

/// What is under the cursor.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    Name { kind: NameKind, name: u32 },
    Include(PathBuf),
}

impl Index {
    /// Indexes a unit.
    pub fn build(unit: &SourceUnit) -> Index {
        let mut collector = Collector {
            map: &unit.map,
            text: unit.text.as_str(),
            index: Index::default(),
            open: Vec::new(),
            camera: Vec::new(),
        };
        let mut diags = Diagnostics::new();
        parse(unit, LexOptions { cpp: true }, &mut collector, &mut diags);
        collector.finish_camera();
        let mut index = collector.index;
        index.add_macros(&unit.map);
        index.add_includes(&unit.map);
        index
    }

    pub fn name(&self, id: u32) -> &str {
        self.names.get(id as usize).map_or("", |n| n)
    }

    pub fn id(&self, name: &str) -> Option<u32> {
        self.ids.get(name).copied()
    }

    fn intern(&mut self, name: &str) -> u32 {
        if let Some(&id) = self.ids.get(name) {
            return id;
        }
        let id = self.names.len() as u32;
        self.names.push(name.into());
        self.ids.insert(name.into(), id);
        id
    }

    /// `#define NAME` lines of every file, and the macro calls the
    /// preprocessor expanded.
    fn add_macros(&mut self, map: &SourceMap) {
        let mut seen: Vec<PathBuf> = Vec::new();
        for (i, file) in map.files.iter().enumerate() {
            let path = normal_path(&file.path);
            if seen.contains(&path) {
                continue;
            }
            seen.push(path);
            let text = file.text.as_str();
            for (name_start, name_end, line_end) in define_lines(text) {
                let id = self.intern(&text[name_start..name_end]);
                let span = FileSpan::new(FileId(i as u32), name_start as u32, name_end as u32);
                let item = FileSpan::new(FileId(i as u32), line_start(text, name_start), line_end);
                self.definitions.push(Definition {
                    written: Written {
                        kind: NameKind::Macro,
                        name: id,
                        span,
                        unit_start: u32::MAX,
                    },
                    item,
                });
                self.outline.push(Entry {
                    name: text[name_start..name_end].to_string(),
                    detail: Some("#define".into()),
                    kind: SymbolKind::CONSTANT,
                    range: item,
                    selection: span,
                    children: Vec::new(),
                });
            }
        }
        for e in &map.expansions {
            let id = self.intern(&e.macro_name);
            let start = e.call_site.start;
            let span = FileSpan::new(e.call_site.file, start, start + e.macro_name.len() as u32);
            self.uses.push(Written {
                kind: NameKind::Macro,
                name: id,
                span,
                unit_start: u32::MAX,
            });
        }
    }

    fn add_includes(&mut self, map: &SourceMap) {
        for file in &map.files {
            if let Some(directive) = file.included_from {
                self.includes.push(Include {
                    directive,
                    target: normal_path(&file.path),
                });
            }
        }
    }

    /// What is at byte `offset` of the file at `path`.
    pub fn at(&self, map: &SourceMap, path: &Path, offset: u32) -> Option<Target> {
        let ids = file_ids(map, path);
        if let Some(w) = self.written_in(&ids, offset) {
            return Some(Target::Name {
                kind: w.kind,
                name: w.name,
            });
        }
        self.includes
            .iter()
            .find(|i| covers(&ids, &i.directive, offset))
            .map(|i| Target::Include(i.target.clone()))
    }

    /// The written name at the cursor, if any (definition or use).
    pub fn written_at(&self, map: &SourceMap, path: &Path, offset: u32) -> Option<Written> {
        self.written_in(&file_ids(map, path), offset)
    }

    /// The written name at byte `offset` of the file with `ids`.
    fn written_in(&self, ids: &[FileId], offset: u32) -> Option<Written> {
        self.definitions
            .iter()
            .map(|d| d.written)
            .chain(self.uses.iter().copied())
            .find(|w| covers(ids, &w.span, offset))
    }

    /// Where the target is defined.
    pub fn definition(&self, map: &SourceMap, target: &Target) -> Vec<Location> {
        match target {
            Target::Name { kind, name } => dedup(
                self.definitions
                    .iter()
                    .filter(|d| d.written.kind == *kind && d.written.name == *name)
                    .filter_map(|d| location(map, d.written.span)),
            ),
            Target::Include(path) => super::documents::uri_of(path)
                .map(|uri| vec![Location::new(uri, lsp_types::Range::default())])
                .unwrap_or_default(),
        }
    }

    /// Every place the target is written: its uses, and its definitions
    /// when asked. For an include target, every `#include` of that file.
    pub fn references(
        &self,
        map: &SourceMap,
        target: &Target,
        with_definitions: bool,
    ) -> Vec<Location> {
        match target {
            Target::Name { kind, name } => {
                let defs = self
                    .definitions
                    .iter()
                    .map(|d| d.written)
                    .filter(|_| with_definitions);
                dedup(
                    defs.chain(self.uses.iter().copied())
                        .filter(|w| w.kind == *kind && w.name == *name)
                        .filter_map(|w| location(map, w.span)),
                )
            }
            Target::Include(path) => dedup(
                self.includes
                    .iter()
                    .filter(|i| &i.target == path)
                    .filter_map(|i| location(map, i.directive)),
            ),
        }
    }

    /// The outline of the file at `path`: the entries written in it.
    pub fn document_symbols(&self, map: &SourceMap, path: &Path) -> Vec<DocumentSymbol> {
        let ids = file_ids(map, path);
        let mut out: Vec<DocumentSymbol> = self
            .outline
            .iter()
            .filter(|e| ids.contains(&e.range.file))
            .filter_map(|e| symbol(map, e, &ids))
            .collect();
        out.sort_by_key(|s| (s.range.start.line, s.range.start.character));
        out
    }

    /// The names of a kind defined before unit offset `before` (all of
    /// them when it is `None`), each once.
    pub fn defined_before(&self, kind: NameKind, before: Option<u32>) -> Vec<&str> {
        let mut out: Vec<&str> = self
            .definitions
            .iter()
            .filter(|d| d.written.kind == kind)
            .filter(|d| before.map_or(true, |b| d.written.unit_start < b))
            .map(|d| self.name(d.written.name))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The ids a file has in the unit's map (a file included twice has two).
pub fn file_ids(map: &SourceMap, path: &Path) -> Vec<FileId> {
    map.files
        .iter()
        .enumerate()
        .filter(|(_, f)| normal_path(&f.path) == path)
        .map(|(i, _)| FileId(i as u32))
        .collect()
}

/// Whether `span` is in the file with `ids` and holds byte `offset`
/// (either end included: a cursor just after a name is on it).
fn covers(ids: &[FileId], span: &FileSpan, offset: u32) -> bool {
    ids.contains(&span.file) && span.start <= offset && offset <= span.end
}

/// The unit offset of byte `offset` of a file, where the file's text is
/// read as it is (not from a macro).
pub fn unit_offset(map: &SourceMap, ids: &[FileId], offset: u32) -> Option<u32> {
    map.segments
        .iter()
        .filter(|s| s.expansion.is_none() && s.exact && ids.contains(&s.file))
        .find(|s| s.file_start <= offset && offset <= s.file_start + s.file_len)
        .map(|s| s.out_start + (offset - s.file_start))
}

fn dedup(locations: impl Iterator<Item = Location>) -> Vec<Location> {
    let mut out: Vec<Location> = Vec::new();
    for l in locations {
        if !out.contains(&l) {
            out.push(l);
        }
    }
    out
}

#[allow(deprecated)] // `DocumentSymbol::deprecated` must be written out.
fn symbol(map: &SourceMap, e: &Entry, ids: &[FileId]) -> Option<DocumentSymbol> {
    let (_, range) = place(map, e.range)?;
    let (_, selection) = place(map, e.selection)?;
    let children: Vec<DocumentSymbol> = e
        .children
        .iter()
        .filter(|c| ids.contains(&c.range.file))
        .filter_map(|c| symbol(map, c, ids))
        .collect();
    Some(DocumentSymbol {
        name: e.name.clone(),
        detail: e.detail.clone(),
        kind: e.kind,
        tags: None,
        deprecated: None,
        range,
        // The selection must lie inside the range.
        selection_range: if selection.start >= range.start && selection.end <= range.end {
            selection
        } else {
            range
        },
        children: (!children.is_empty()).then_some(children),
    })
}

/// The start of the line holding byte `at`.
fn line_start(text: &str, at: usize) -> u32 {
    memchr::memrchr(b'\n', &text.as_bytes()[..at]).map_or(0, |i| i + 1) as u32
}

/// The `#define NAME` lines of a text: the name's range and the line's end.
fn define_lines(text: &str) -> Vec<(usize, usize, u32)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    for hash in memchr::memchr_iter(b'#', bytes) {
        let start = line_start(text, hash) as usize;
        if !bytes[start..hash].iter().all(|b| matches!(b, b' ' | b'\t')) {
            continue;
        }
        let skip = |mut i: usize| {
            while i < bytes.len() && matches!(bytes[i], b' ' | b'\t') {
                i += 1;
            }
            i
        };
        let word = skip(hash + 1);
        if !bytes[word..].starts_with(b"define") {
            continue;
        }
        let name_start = skip(word + "define".len());
        if name_start == word + "define".len() {
            continue;
        }
        let mut name_end = name_start;
        while name_end < bytes.len()
            && (bytes[name_end].is_ascii_alphanumeric() || bytes[name_end] == b'_')
        {
            name_end += 1;
        }
        if name_end == name_start {
            continue;
        }
        let line_end =
            memchr::memchr(b'\n', &bytes[name_end..]).map_or(bytes.len(), |i| name_end + i);
        out.push((name_start, name_end, line_end as u32));
    }
    out
}

/// The parser sink that keeps names and the outline.
struct Collector<'a> {
    map: &'a SourceMap,
    text: &'a str,
    index: Index,
    /// Open aggregates: the outline entry of a named one.
    open: Vec<Option<(Entry, Span)>>,
    /// The viewing items seen so far (one "camera" entry at the end).
    camera: Vec<Entry>,
}

impl Collector<'_> {
    /// A unit span in the file the user wrote: a name spelled in a macro
    /// body is there, anything else at its (outermost) call.
    fn file_span(&self, span: Span) -> Option<FileSpan> {
        let resolved = self.map.resolve(span)?;
        if let Some(spelling) = resolved.spelling {
            let file = self.map.files.get(spelling.file.0 as usize)?;
            let spelled = file
                .text
                .get(spelling.start as usize..spelling.end as usize);
            if spelled == Some(self.text.get(span.range()).unwrap_or("")) {
                return Some(spelling);
            }
        }
        Some(resolved.span)
    }

    fn written(&mut self, kind: NameKind, name: Name) -> Option<Written> {
        let span = self.file_span(name.span)?;
        let text = self.text.get(name.span.range())?;
        let id = self.index.intern(text);
        Some(Written {
            kind,
            name: id,
            span,
            unit_start: name.span.start,
        })
    }

    fn define(&mut self, kind: NameKind, name: Name, item: Span) -> Option<Entry> {
        let written = self.written(kind, name)?;
        let item = self.file_span(item).unwrap_or(written.span);
        self.index.definitions.push(Definition { written, item });
        Some(Entry {
            name: self.index.name(written.name).to_string(),
            detail: None,
            kind: match kind {
                NameKind::Object => SymbolKind::OBJECT,
                NameKind::Surface => SymbolKind::STRUCT,
                NameKind::Macro => SymbolKind::CONSTANT,
                NameKind::Variable => SymbolKind::VARIABLE,
            },
            range: item,
            selection: written.span,
            children: Vec::new(),
        })
    }

    fn use_name(&mut self, kind: NameKind, name: Name) {
        if let Some(w) = self.written(kind, name) {
            self.index.uses.push(w);
        }
    }

    fn use_surface(&mut self, spec: &SurfaceSpec) {
        if let SurfaceBase::Named(name) = spec.base {
            self.use_name(NameKind::Surface, name);
        }
    }

    fn textures(&mut self, textures: &[Texture]) {
        for t in textures {
            match &t.kind {
                TextureKind::Checker(s)
                | TextureKind::Blotch { surface: s, .. }
                | TextureKind::Stripe { surface: s, .. } => self.use_surface(s),
                TextureKind::Image { options, .. } => {
                    for o in options {
                        if let ImageOption::Textsurf(s) = o {
                            self.use_surface(s);
                        }
                    }
                }
                _ => {}
            }
        }
    }

    /// Adds an outline entry where it belongs: in the innermost named
    /// aggregate that is open, else at the top.
    fn add_entry(&mut self, entry: Entry) {
        match self.open.iter_mut().rev().find_map(|o| o.as_mut()) {
            Some((parent, _)) => parent.children.push(entry),
            None => self.index.outline.push(entry),
        }
    }

    fn plain_entry(&self, name: String, kind: SymbolKind, span: Span) -> Option<Entry> {
        let range = self.file_span(span)?;
        Some(Entry {
            name,
            detail: None,
            kind,
            range,
            selection: range,
            children: Vec::new(),
        })
    }

    fn instance(&mut self, instance: &Instance, span: Span) {
        let detail = match &instance.object {
            Object::Primitive(p) => {
                if let Some(s) = &p.surface {
                    self.use_surface(s);
                }
                p.keyword.as_str().to_string()
            }
            Object::Reference { surface, name, .. } => {
                if let Some(s) = surface {
                    self.use_surface(s);
                }
                self.use_name(NameKind::Object, *name);
                format!("object {}", self.text.get(name.span.range()).unwrap_or(""))
            }
            Object::Aggregate(a) => a.head.kind.keyword().to_string(),
        };
        self.textures(&instance.textures);
        if let Some(def) = instance.name {
            if let Some(mut entry) = self.define(NameKind::Object, def.name, span) {
                entry.detail = Some(detail);
                self.add_entry(entry);
            }
        }
    }

    fn light(&mut self, light: &Light, span: Span) {
        let kind = match light.kind {
            LightKind::Ambient => "ambient",
            LightKind::Point(_) => "point",
            LightKind::Directional(_) => "directional",
            LightKind::Extended { .. } => "extended",
            LightKind::Spot { .. } => "spot",
            LightKind::Area { .. } => "area",
        };
        if let Some(e) = self.plain_entry(format!("light {kind}"), SymbolKind::EVENT, span) {
            self.add_entry(e);
        }
    }

    /// One "camera" entry holding the viewing items, at the first one.
    fn finish_camera(&mut self) {
        let items = std::mem::take(&mut self.camera);
        let Some(first) = items.first() else {
            return;
        };
        let mut range = first.range;
        for e in &items {
            if e.range.file == range.file {
                range.start = range.start.min(e.range.start);
                range.end = range.end.max(e.range.end);
            }
        }
        let items: Vec<Entry> = items
            .into_iter()
            .filter(|e| e.range.file == range.file)
            .collect();
        self.index.outline.push(Entry {
            name: "camera".into(),
            detail: None,
            kind: SymbolKind::MODULE,
            range,
            selection: items[0].range,
            children: items,
        });
    }
}

impl Sink for Collector<'_> {
    fn item(&mut self, item: Item) {
        match &item.kind {
            ItemKind::Instance(instance) => self.instance(instance, item.span),
            ItemKind::SurfaceDef { name, surface } => {
                if let Some(s) = surface {
                    self.use_surface(s);
                }
                if let Some(mut e) = self.define(NameKind::Surface, *name, item.span) {
                    e.detail = Some("surface".into());
                    self.add_entry(e);
                }
            }
            ItemKind::ApplySurf(spec) => self.use_surface(spec),
            ItemKind::Define { name, .. } => {
                if let Some(mut e) = self.define(NameKind::Variable, *name, item.span) {
                    e.detail = Some("define".into());
                    self.add_entry(e);
                }
            }
            ItemKind::Light(light) => self.light(light, item.span),
            ItemKind::Eyep { .. } | ItemKind::Lookp(_) | ItemKind::Up(_) | ItemKind::Fov { .. } => {
                let name = self
                    .text
                    .get(item.span.range())
                    .unwrap_or("")
                    .split_whitespace()
                    .next()
                    .unwrap_or("");
                if let Some(e) = self.plain_entry(name.to_string(), SymbolKind::PROPERTY, item.span)
                {
                    self.camera.push(e);
                }
            }
            ItemKind::Error {
                defines: Some((namespace, name)),
            } => {
                let kind = match namespace {
                    Namespace::Variable => NameKind::Variable,
                    Namespace::Surface => NameKind::Surface,
                    Namespace::Object => NameKind::Object,
                };
                let _ = self.define(kind, *name, item.span);
            }
            _ => {}
        }
    }

    fn begin_aggregate(&mut self, head: AggregateHead) {
        let named = head.name.and_then(|def| {
            let mut entry = self.define(NameKind::Object, def.name, head.span)?;
            entry.detail = Some(head.kind.keyword().to_string());
            // The definition's item is completed at `end`.
            Some((entry, head.span))
        });
        self.open.push(named);
    }

    fn end_aggregate(&mut self, tail: AggregateTail) {
        self.textures(&tail.textures);
        let Some(open) = self.open.pop() else {
            return;
        };
        let Some((mut entry, _)) = open else {
            return;
        };
        if let Some(range) = self.file_span(tail.span) {
            if range.file == entry.range.file {
                entry.range = range;
                // The definition's item is the whole aggregate too.
                if let Some(d) = self
                    .index
                    .definitions
                    .iter_mut()
                    .rev()
                    .find(|d| d.written.span == entry.selection)
                {
                    d.item = range;
                }
            }
        }
        self.add_entry(entry);
    }

    fn plain_primitive(&mut self, primitive: &PlainPrimitive<'_>) {
        if let Some(name) = primitive.surface {
            self.use_name(NameKind::Surface, name);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn define_lines_find_names() {
        let text = "#define A 1\n  # define  BIG(x) x\nsphere #define no\n#defineX\n";
        let found: Vec<&str> = define_lines(text)
            .into_iter()
            .map(|(s, e, _)| &text[s..e])
            .collect();
        assert_eq!(found, ["A", "BIG"]);
    }
}
