//! The recovering parser (STUB while being written).

use crate::diagnostic::Diagnostics;
use crate::span::{SourceUnit, Span};
use crate::syntax::ast::{self, AggregateHead, AggregateTail, Item};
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
}

/// Parses a unit, sending items to `sink`; returns the comment spans.
pub fn parse(
    _unit: &SourceUnit,
    _options: LexOptions,
    _sink: &mut dyn Sink,
    _diags: &mut Diagnostics,
) -> Vec<Span> {
    Vec::new()
}

/// Parses a unit into a whole tree.
pub fn parse_tree(unit: &SourceUnit, options: LexOptions, diags: &mut Diagnostics) -> ast::File {
    let _ = (unit, options, diags);
    ast::File::default()
}
