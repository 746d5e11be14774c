//! The recovering parser.
//!
//! It reads a unit's tokens and emits items to a [`Sink`] as soon as each is
//! complete: lowering consumes them directly, so a file of a million spheres
//! never exists as a tree; [`TreeBuilder`] assembles an [`ast::File`] for
//! tools that want the whole tree. Aggregates are announced with
//! [`Sink::begin_aggregate`] and [`Sink::end_aggregate`] and tracked on an
//! explicit stack: 20,000 nested `list`s cannot overflow anything.
//!
//! The grammar is LANGUAGE.md §16. Lists of numbers are read greedily (while
//! the next token can start a number) and then checked against the
//! keyword's arity; for valid input this is exactly the reference's LALR(1)
//! behaviour, and for invalid input it gives "`sphere` takes 4 numbers,
//! found 3" instead of a bare syntax error.
//!
//! After an error the parser reports it, skips to the next token that can
//! start an item (or `end`), emits an [`ItemKind::Error`] placeholder and goes
//! on, so one run reports every error of a file.

mod atmosphere;
mod cursor;
mod expressions;
mod file;
mod items;
mod keywords;
mod lights;
mod names;
mod numbers;
mod objects;
mod options;
mod plain;
mod plain_run;
mod report;
mod surfaces;
#[cfg(test)]
mod tests;
mod textures;
mod transforms;
mod tree;

pub use plain::{plain_split_point, read_plain_run, PlainPrimitive};
pub use plain_run::{PlainRecord, PlainRun};
pub use tree::TreeBuilder;

use cursor::Parser;

use crate::diagnostic::Diagnostics;
use crate::span::{SourceUnit, Span};
use crate::syntax::ast::*;
use crate::syntax::lexer::LexOptions;

/// Receives the items of a file as the parser completes them.
pub trait Sink {
    /// A complete item (top level, or inside the innermost open aggregate).
    fn item(&mut self, item: Item);
    /// An aggregate starts; items until the matching `end_aggregate` are its
    /// members.
    fn begin_aggregate(&mut self, head: AggregateHead);
    /// The innermost open aggregate ends.
    fn end_aggregate(&mut self, tail: AggregateTail);
    /// A primitive written as its keyword, an optional plain surface name and
    /// plain numbers, with no transform or texture after it: the parser's
    /// fast lane for the bulk of large scenes. The default builds the
    /// ordinary item ([`PlainPrimitive::to_item`]); a sink may use the values
    /// directly instead.
    fn plain_primitive(&mut self, primitive: &PlainPrimitive<'_>) {
        self.item(primitive.to_item());
    }
    /// A run of plain primitives read ahead (see [`parse_with_prescan`]):
    /// what [`Sink::plain_primitive`] for each record in order means, which
    /// is what the default does. A sink that hands events to another thread
    /// passes the whole run on instead of copying it record by record.
    fn plain_run(&mut self, run: PlainRun) {
        run.replay(self);
    }
}

/// Parses a unit, sending items to `sink`; returns the comment spans.
pub fn parse(
    unit: &SourceUnit,
    options: LexOptions,
    sink: &mut dyn Sink,
    diags: &mut Diagnostics,
) -> Vec<Span> {
    parse_unit(unit, ParseOptions::from(options), sink, diags).comments
}

/// How to parse a unit.
#[derive(Clone, Copy, Debug, Default)]
pub struct ParseOptions {
    pub lex: LexOptions,
    /// The number of aggregates an earlier parse of the same unit found
    /// open at the end ([`Parsed::unclosed`]). With it the parser closes
    /// that many where the layout shows them ending (indentation, an item
    /// that only the top level allows), so that the one error is reported
    /// at the aggregate actually left open and what follows is read as
    /// the author meant, without follow-on errors: rustc's use of
    /// indentation for an unclosed delimiter.
    pub missing_ends: usize,
}

impl From<LexOptions> for ParseOptions {
    fn from(lex: LexOptions) -> Self {
        ParseOptions {
            lex,
            missing_ends: 0,
        }
    }
}

/// What a parse found besides its items and diagnostics.
#[derive(Debug, Default)]
pub struct Parsed {
    /// The comment spans, in order.
    pub comments: Vec<Span>,
    /// Aggregates still open at the end of the text (reported as RS013).
    pub unclosed: usize,
}

/// Parses a unit, sending items to `sink`.
pub fn parse_unit(
    unit: &SourceUnit,
    options: ParseOptions,
    sink: &mut dyn Sink,
    diags: &mut Diagnostics,
) -> Parsed {
    let mut parser = Parser::new(&unit.text, &unit.map, options.lex, diags);
    parser.missing_ends = options.missing_ends;
    let unclosed = parser.file(sink);
    Parsed {
        comments: parser.finish(),
        unclosed,
    }
}

/// [`parse`], replaying a run read ahead (by [`read_plain_run`], usually on
/// another thread) when the parser reaches its start. `prescan` is called
/// at most once, at that point; if the parser never stands exactly at the
/// run's start (the split point was inside a comment, say), it is not
/// called and parsing is unchanged.
pub fn parse_with_prescan(
    unit: &SourceUnit,
    options: LexOptions,
    sink: &mut dyn Sink,
    diags: &mut Diagnostics,
    start: u32,
    prescan: &mut dyn FnMut() -> PlainRun,
) -> Parsed {
    let mut parser = Parser::new(&unit.text, &unit.map, options, diags);
    parser.prescan = Some((start, prescan));
    let unclosed = parser.file(sink);
    Parsed {
        comments: parser.finish(),
        unclosed,
    }
}

/// Parses a unit into a whole tree.
pub fn parse_tree(unit: &SourceUnit, options: LexOptions, diags: &mut Diagnostics) -> File {
    let mut builder = TreeBuilder::default();
    let comments = parse(unit, options, &mut builder, diags);
    builder.finish(comments)
}

/// A syntax error was reported; the caller resynchronises.
#[derive(Debug)]
struct Abort;

type PResult<T> = Result<T, Abort>;

/// "Did you mean": the one policy of `src/names.rs` (kept here by name for
/// the callers that import it from the parser).
pub use crate::names::{edit_distance, suggest};
