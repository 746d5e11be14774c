//! rayshade's own `.ray` format as a back end: [`back`] writes the scene
//! model as text the original rayshade 4.0 reads (`rayshade convert a.ray
//! b.ray`, `rayshade fmt --expand`, the importers); [`lexical`] spells
//! numbers, names and file names so that its lexer reads them back exactly.

pub mod back;
pub mod format;
pub mod lexical;

pub use back::{write_scene, write_scene_reporting, WriteOptions};
pub use format::{
    format_source, format_text, format_with, FormatOptions, FormatOutcome, LineEnding, MacroItems,
};
