//! Spans and the source map.
//!
//! Every scene is read as one *unit*: the main file with everything it
//! `#include`s, run through the built-in preprocessor. The lexer and parser see
//! only the unit's output text, so a [`Span`] is a byte range of that text:
//! two `u32`, cheap enough to keep on every element of the scene model.
//!
//! The [`SourceMap`] of the unit maps any output offset back to the original
//! file, byte offset and macro-expansion chain. It is made of contiguous
//! [`Segment`]s: a run of output text copied verbatim from a file maps offset
//! for offset; text produced by a macro expansion maps to the spelling of the
//! token in the macro body (or argument) and remembers the [`Expansion`] that
//! produced it. `#line` and `# N "file"` markers do not change the physical
//! mapping; they are kept per file as [`LineDirective`]s and applied when a
//! location is turned into a logical file name and line number.

use std::cell::RefCell;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

/// A byte range `start..end` of a unit's preprocessed text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub const fn new(start: u32, end: u32) -> Span {
        Span { start, end }
    }
    /// An empty span at `at`.
    pub const fn point(at: u32) -> Span {
        Span { start: at, end: at }
    }
    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
    pub fn len(self) -> u32 {
        self.end.saturating_sub(self.start)
    }
    pub fn is_empty(self) -> bool {
        self.end <= self.start
    }
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

thread_local! {
    /// The unit spans are resolved against while serializing (see
    /// [`with_span_context`]).
    static SPAN_CONTEXT: RefCell<Option<Arc<SourceUnit>>> = const { RefCell::new(None) };
}

/// Runs `f` with spans serializing as `"file:line:column"` strings resolved
/// through `unit` (used by the scene dump). Outside it, a span serializes as
/// `[start, end]`.
pub fn with_span_context<R>(unit: &Arc<SourceUnit>, f: impl FnOnce() -> R) -> R {
    let previous = SPAN_CONTEXT.with(|c| c.replace(Some(unit.clone())));
    let result = f();
    SPAN_CONTEXT.with(|c| *c.borrow_mut() = previous);
    result
}

impl serde::Serialize for Span {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let resolved = SPAN_CONTEXT.with(|c| {
            let unit = c.borrow();
            let unit = unit.as_ref()?;
            let r = unit.map.resolve(*self)?;
            let p = unit.map.position(r.span);
            Some(format!("{}:{}:{}", p.name, p.line, p.column))
        });
        match resolved {
            Some(s) => serializer.serialize_str(&s),
            None => (self.start, self.end).serialize(serializer),
        }
    }
}

/// The text of a source file or of a unit: immutable, shared, cheap to
/// clone, read as a `str` (it dereferences to one).
///
/// A `String` behind an `Arc` rather than an `Arc<str>`: a file read from
/// disk becomes one without a copy, where an `Arc<str>` can only be made by
/// copying the bytes behind its counters (41 MB and 10,000 page faults
/// before parsing could start, for the million-sphere benchmark).
#[derive(Clone, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SharedText(Arc<String>);

impl SharedText {
    /// Whether two texts are the same buffer (not merely equal).
    pub fn ptr_eq(a: &SharedText, b: &SharedText) -> bool {
        Arc::ptr_eq(&a.0, &b.0)
    }

    pub fn as_str(&self) -> &str {
        self.0.as_str()
    }
}

impl std::ops::Deref for SharedText {
    type Target = str;
    fn deref(&self) -> &str {
        self.0.as_str()
    }
}

impl AsRef<str> for SharedText {
    fn as_ref(&self) -> &str {
        self
    }
}

impl std::borrow::Borrow<str> for SharedText {
    fn borrow(&self) -> &str {
        self
    }
}

impl std::fmt::Debug for SharedText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self.as_str(), f)
    }
}

impl std::fmt::Display for SharedText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self)
    }
}

impl From<String> for SharedText {
    /// No copy.
    fn from(text: String) -> SharedText {
        SharedText(Arc::new(text))
    }
}

impl From<&str> for SharedText {
    fn from(text: &str) -> SharedText {
        SharedText(Arc::new(text.to_owned()))
    }
}

impl From<&String> for SharedText {
    fn from(text: &String) -> SharedText {
        SharedText(Arc::new(text.clone()))
    }
}

impl From<Box<str>> for SharedText {
    /// No copy.
    fn from(text: Box<str>) -> SharedText {
        SharedText(Arc::new(text.into_string()))
    }
}

impl From<Arc<str>> for SharedText {
    /// Copies the text.
    fn from(text: Arc<str>) -> SharedText {
        SharedText(Arc::new(String::from(&*text)))
    }
}

impl PartialEq<str> for SharedText {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for SharedText {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// A preprocessed unit: the text the lexer reads and its source map.
#[derive(Debug, Default)]
pub struct SourceUnit {
    pub text: SharedText,
    pub map: SourceMap,
}

impl SourceUnit {
    /// The text a span covers ("" if out of range).
    pub fn text_of(&self, span: Span) -> &str {
        self.text.get(span.range()).unwrap_or("")
    }

    /// A unit made of one in-memory file with no preprocessing (for tests and
    /// tools): the text maps to itself.
    pub fn from_text(name: &str, text: &str) -> SourceUnit {
        let mut map = SourceMap::new();
        let text = SharedText::from(text);
        let file = map.add_file(SourceFile::new(name.into(), name.into(), text.clone()));
        map.push_segment(Segment {
            out_start: 0,
            file,
            file_start: 0,
            file_len: text.len() as u32,
            exact: true,
            expansion: None,
        });
        map.output_len = text.len() as u32;
        SourceUnit { text, map }
    }
}

/// Index of a [`SourceFile`] in a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FileId(pub u32);

/// Index of an [`Expansion`] in a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExpansionId(pub u32);

/// A byte range of one original file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FileSpan {
    pub file: FileId,
    pub start: u32,
    pub end: u32,
}

impl FileSpan {
    pub fn new(file: FileId, start: u32, end: u32) -> FileSpan {
        FileSpan { file, start, end }
    }
}

/// A `#line N ["name"]` or `# N ["name"]` marker: the physical line after the
/// marker (0-based `next_line`) is logical line `logical_line` (1-based), and
/// from there on the file is called `name` if one was given.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LineDirective {
    pub next_line: u32,
    pub logical_line: u32,
    pub name: Option<Arc<str>>,
}

/// One file read while preprocessing a unit. A file included twice appears
/// twice (each inclusion has its own `included_from`); the text is shared.
#[derive(Debug)]
pub struct SourceFile {
    /// The path it was opened with.
    pub path: PathBuf,
    /// The name shown in diagnostics (the path as the user or the
    /// `#include` wrote it).
    pub name: Arc<str>,
    pub text: SharedText,
    /// Where the `#include` that read this file is, if any.
    pub included_from: Option<FileSpan>,
    pub line_directives: Vec<LineDirective>,
    line_starts: OnceLock<Vec<u32>>,
    ascii: OnceLock<bool>,
}

impl SourceFile {
    pub fn new(path: PathBuf, name: Arc<str>, text: SharedText) -> SourceFile {
        SourceFile {
            path,
            name,
            text,
            included_from: None,
            line_directives: Vec::new(),
            line_starts: OnceLock::new(),
            ascii: OnceLock::new(),
        }
    }

    /// Byte offsets of the start of every physical line (computed on first use).
    pub fn line_starts(&self) -> &[u32] {
        self.line_starts.get_or_init(|| {
            // memchr: a byte loop over a 1.7 MB OBJ file cost 5 % of its
            // conversion to glTF, for one warning's line number.
            let mut starts = vec![0u32];
            starts.extend(memchr::memchr_iter(b'\n', self.text.as_bytes()).map(|i| i as u32 + 1));
            starts
        })
    }

    /// 0-based physical line of a byte offset.
    pub fn physical_line(&self, offset: u32) -> u32 {
        let starts = self.line_starts();
        match starts.binary_search(&offset) {
            Ok(i) => i as u32,
            Err(i) => i as u32 - 1,
        }
    }

    /// The logical position of a byte offset: (name, 1-based line,
    /// 1-based column in characters), with line markers applied.
    pub fn position(&self, offset: u32) -> Position {
        let offset = offset.min(self.text.len() as u32);
        let line = self.physical_line(offset);
        let line_start = self.line_starts()[line as usize];
        let column = if *self.ascii.get_or_init(|| self.text.is_ascii()) {
            offset - line_start + 1
        } else {
            char_column(&self.text, line_start as usize, offset as usize)
        };
        let (name, logical) = self.logical_line(line);
        Position {
            name: name.clone(),
            line: logical,
            column,
        }
    }

    /// Logical (name, 1-based line) of a 0-based physical line. A marker
    /// claims at most [`crate::limits::MAX_LINE_NUMBER`] and a file has
    /// fewer physical lines than [`crate::limits::MAX_FILE_LEN`], so the sum
    /// fits in a `u32`.
    pub fn logical_line(&self, physical: u32) -> (&Arc<str>, u32) {
        let mut name = &self.name;
        let mut logical = physical + 1;
        for d in &self.line_directives {
            if d.next_line > physical {
                break;
            }
            logical = d.logical_line + (physical - d.next_line);
            if let Some(n) = &d.name {
                name = n;
            }
        }
        (name, logical)
    }
}

/// Number of characters (not bytes) from `line_start` to `offset`, plus one.
/// Lands on a character boundary even if `offset` is inside a character.
fn char_column(text: &str, line_start: usize, offset: usize) -> u32 {
    let mut end = offset.min(text.len());
    while end > line_start && !text.is_char_boundary(end) {
        end -= 1;
    }
    text[line_start..end].chars().count() as u32 + 1
}

/// A 1-based logical position in a named file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Position {
    pub name: Arc<str>,
    pub line: u32,
    pub column: u32,
}

/// One macro expansion: which macro, where it is defined, where it was called.
#[derive(Clone, Debug)]
pub struct Expansion {
    pub macro_name: Arc<str>,
    /// The macro's name in its `#define` line; `None` for macros defined on
    /// the command line.
    pub definition: Option<FileSpan>,
    /// The macro name (and argument list) at the call.
    pub call_site: FileSpan,
    /// If the call itself was produced by another expansion.
    pub parent: Option<ExpansionId>,
}

/// A run of output text that maps to one place in one file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    /// First output byte of the run; the run ends where the next begins.
    pub out_start: u32,
    pub file: FileId,
    /// Where the run's text is spelled in the file.
    pub file_start: u32,
    /// Length of the spelling in the file. When `exact`, the output run is the
    /// same text, byte for byte; otherwise (stringified or pasted tokens,
    /// spaces the expander inserted) every byte of the run maps to the whole
    /// spelling range.
    pub file_len: u32,
    pub exact: bool,
    pub expansion: Option<ExpansionId>,
}

/// A located byte of a unit's output: file, byte offset, expansion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Location {
    pub file: FileId,
    pub offset: u32,
    pub expansion: Option<ExpansionId>,
}

/// A unit span resolved to the original text, as a diagnostic shows it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResolvedSpan {
    /// The range in a file the user wrote. For text that came from a macro
    /// this is the macro call in the file being read.
    pub span: FileSpan,
    /// The macro expansions the start of the span came through, innermost
    /// first.
    pub expansions: Vec<ExpansionId>,
    /// Where the innermost expanded text is spelled (the macro body or the
    /// argument), if the span came from a macro.
    pub spelling: Option<FileSpan>,
}

/// Files, expansions and the segment table of one preprocessed unit.
#[derive(Debug, Default)]
pub struct SourceMap {
    pub files: Vec<SourceFile>,
    pub expansions: Vec<Expansion>,
    pub segments: Vec<Segment>,
    /// Length of the output text the segments cover.
    pub output_len: u32,
    /// Output ranges standing for input the preprocessor already reported
    /// as an error (the name of a macro call it could not expand; an empty
    /// range where an expansion was dropped or an unterminated comment
    /// swallowed the rest of a file), in order. The parser passes over
    /// them without a diagnostic of its own: one problem, one error.
    pub rejected: Vec<Span>,
}

impl SourceMap {
    pub fn new() -> SourceMap {
        SourceMap::default()
    }

    pub fn add_file(&mut self, file: SourceFile) -> FileId {
        self.files.push(file);
        FileId(self.files.len() as u32 - 1)
    }

    pub fn file(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    pub fn file_mut(&mut self, id: FileId) -> &mut SourceFile {
        &mut self.files[id.0 as usize]
    }

    pub fn add_expansion(&mut self, expansion: Expansion) -> ExpansionId {
        self.expansions.push(expansion);
        ExpansionId(self.expansions.len() as u32 - 1)
    }

    pub fn expansion(&self, id: ExpansionId) -> &Expansion {
        &self.expansions[id.0 as usize]
    }

    /// Appends a segment at output offset `out_start`. Empty runs (a segment
    /// followed by another at the same offset) are replaced.
    pub fn push_segment(&mut self, segment: Segment) {
        if let Some(last) = self.segments.last_mut() {
            if last.out_start == segment.out_start {
                *last = segment;
                return;
            }
            // Merge with the previous run when it continues it exactly.
            let last_len = segment.out_start - last.out_start;
            if last.exact
                && segment.exact
                && last.file == segment.file
                && last.expansion == segment.expansion
                && last.file_len == last_len
                && last.file_start + last_len == segment.file_start
            {
                last.file_len += segment.file_len;
                return;
            }
        }
        self.segments.push(segment);
    }

    fn segment_index(&self, offset: u32) -> Option<usize> {
        if self.segments.is_empty() {
            return None;
        }
        Some(
            match self.segments.binary_search_by(|s| s.out_start.cmp(&offset)) {
                Ok(i) => i,
                Err(0) => 0,
                Err(i) => i - 1,
            },
        )
    }

    /// Where the output byte at `offset` comes from. An offset at or past the
    /// end maps to the end of the last segment.
    pub fn locate(&self, offset: u32) -> Option<Location> {
        let i = self.segment_index(offset)?;
        let s = &self.segments[i];
        let delta = offset.saturating_sub(s.out_start);
        let within = if s.exact { delta.min(s.file_len) } else { 0 };
        Some(Location {
            file: s.file,
            offset: s.file_start + within,
            expansion: s.expansion,
        })
    }

    /// Where the output range ending (exclusively) at `end` ends in its file.
    fn locate_end(&self, start: u32, end: u32) -> Option<Location> {
        if end <= start {
            return self.locate(start);
        }
        let i = self.segment_index(end - 1)?;
        let s = &self.segments[i];
        let delta = (end - 1).saturating_sub(s.out_start);
        let within = if s.exact {
            (delta + 1).min(s.file_len)
        } else {
            s.file_len
        };
        Some(Location {
            file: s.file,
            offset: s.file_start + within,
            expansion: s.expansion,
        })
    }

    /// The chain of expansions a location came through, innermost first.
    pub fn expansion_chain(&self, mut expansion: Option<ExpansionId>) -> Vec<ExpansionId> {
        let mut chain = Vec::new();
        while let Some(id) = expansion {
            if chain.len() > 10_000 {
                break;
            }
            chain.push(id);
            expansion = self.expansion(id).parent;
        }
        chain
    }

    /// The place in a file the user wrote that a location stands for: itself
    /// when verbatim, otherwise the call site of its outermost expansion.
    fn top_level(&self, loc: Location) -> FileSpan {
        match self.expansion_chain(loc.expansion).last() {
            None => FileSpan::new(loc.file, loc.offset, loc.offset),
            Some(&outer) => self.expansion(outer).call_site,
        }
    }

    /// Resolves a unit span for a diagnostic.
    pub fn resolve(&self, span: Span) -> Option<ResolvedSpan> {
        let start = self.locate(span.start)?;
        let end = self.locate_end(span.start, span.end)?;
        let chain = self.expansion_chain(start.expansion);
        let spelling = if start.expansion.is_some() {
            let i = self.segment_index(span.start)?;
            let s = &self.segments[i];
            Some(FileSpan::new(
                s.file,
                s.file_start,
                s.file_start + s.file_len,
            ))
        } else {
            None
        };
        if start.expansion.is_none()
            && end.expansion.is_none()
            && start.file == end.file
            && end.offset >= start.offset
        {
            return Some(ResolvedSpan {
                span: FileSpan::new(start.file, start.offset, end.offset),
                expansions: chain,
                spelling,
            });
        }
        // At least one end is inside a macro expansion, or the span crosses
        // files: show the smallest range of the user's file covering both
        // ends lifted to their call sites.
        let a = self.top_level(start);
        let b = self.top_level(end);
        let b_end = if end.expansion.is_none() {
            end.offset
        } else {
            b.end
        };
        let merged = if a.file == b.file && b_end >= a.start {
            FileSpan::new(a.file, a.start, b_end.max(a.end))
        } else {
            FileSpan::new(a.file, a.start, a.end.max(a.start))
        };
        Some(ResolvedSpan {
            span: merged,
            expansions: chain,
            spelling,
        })
    }

    /// The logical position of the start of a file span.
    pub fn position(&self, span: FileSpan) -> Position {
        self.file(span.file).position(span.start)
    }

    /// The logical position of the (exclusive) end of a file span.
    pub fn end_position(&self, span: FileSpan) -> Position {
        self.file(span.file).position(span.end)
    }

    /// The text of a unit span (from the output text the caller holds).
    pub fn text_of(text: &str, span: Span) -> &str {
        text.get(span.range()).unwrap_or("")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map_with(text: &str) -> (SourceMap, FileId) {
        let mut map = SourceMap::new();
        let id = map.add_file(SourceFile::new("a.ray".into(), "a.ray".into(), text.into()));
        (map, id)
    }

    #[test]
    fn positions_count_characters_and_lines() {
        let (map, id) = map_with("ab\nçd e\n");
        let f = map.file(id);
        assert_eq!(f.position(0).line, 1);
        let p = f.position(7); // 'e': "çd " is 4 bytes
        assert_eq!((p.line, p.column), (2, 4));
    }

    #[test]
    fn line_directives_shift_lines_and_names() {
        let (mut map, id) = map_with("x\ny\nz\nw\n");
        map.file_mut(id).line_directives.push(LineDirective {
            next_line: 2,
            logical_line: 10,
            name: Some("other.ray".into()),
        });
        let f = map.file(id);
        assert_eq!(f.position(2).line, 2);
        let p = f.position(6);
        assert_eq!((&*p.name, p.line), ("other.ray", 11));
    }

    #[test]
    fn verbatim_segments_map_offsets() {
        let (mut map, id) = map_with("hello world");
        map.push_segment(Segment {
            out_start: 0,
            file: id,
            file_start: 6,
            file_len: 5,
            exact: true,
            expansion: None,
        });
        map.output_len = 5;
        let r = map.resolve(Span::new(1, 3)).unwrap();
        assert_eq!((r.span.start, r.span.end), (7, 9));
    }

    #[test]
    fn expansion_spans_lift_to_call_site() {
        let (mut map, id) = map_with("#define A 1 2\nsphere A\n");
        let e = map.add_expansion(Expansion {
            macro_name: "A".into(),
            definition: Some(FileSpan::new(id, 8, 9)),
            call_site: FileSpan::new(id, 21, 22),
            parent: None,
        });
        // output: "sphere " (verbatim 14..21) then "1 2" from the body (10..13)
        map.push_segment(Segment {
            out_start: 0,
            file: id,
            file_start: 14,
            file_len: 7,
            exact: true,
            expansion: None,
        });
        map.push_segment(Segment {
            out_start: 7,
            file: id,
            file_start: 10,
            file_len: 3,
            exact: true,
            expansion: Some(e),
        });
        map.output_len = 10;
        let r = map.resolve(Span::new(7, 8)).unwrap();
        assert_eq!((r.span.start, r.span.end), (21, 22));
        assert_eq!(r.expansions, vec![e]);
        assert_eq!(r.spelling, Some(FileSpan::new(id, 10, 13)));
        let whole = map.resolve(Span::new(0, 10)).unwrap();
        assert_eq!((whole.span.start, whole.span.end), (14, 22));
    }
}
