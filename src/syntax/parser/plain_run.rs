//! The data of a run of plain primitives read ahead (the prescan's
//! output): apart from the reading (`plain.rs`), so that the parser's
//! state can hold the prescan without importing the reader.

use crate::span::Span;
use crate::syntax::token::Keyword;

use crate::syntax::ast::Name;

/// Consecutive plain primitives (see [`Sink::plain_primitive`]) read ahead
/// from some position of a unit, typically by another thread while the
/// parser is still busy with the text before it.
#[derive(Debug, Default)]
pub struct PlainRun {
    /// Where the run starts: the first keyword's offset.
    pub start: u32,
    /// Where the parser goes on after the run: the first token not read.
    pub end: u32,
    pub records: Vec<PlainRecord>,
    /// The numbers of all records; each record has a range of them.
    pub numbers: Vec<(f64, Span)>,
}

/// One primitive of a [`PlainRun`].
#[derive(Clone, Copy, Debug)]
pub struct PlainRecord {
    pub keyword: Keyword,
    pub keyword_span: Span,
    pub surface: Option<Name>,
    pub span: Span,
    pub numbers: (u32, u32),
}
