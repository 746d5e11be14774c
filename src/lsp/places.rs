//! Where a span of the unit is in LSP terms (a file and a range, or a
//! location): what the diagnostics, the symbols and the code actions all
//! point with.

use std::path::PathBuf;

use lsp_types::{Location, Range};

use super::documents::{file_range, normal_path, uri_of};
use crate::span::{FileSpan, SourceMap};

/// The file and range of a file span of the unit.
pub fn place(map: &SourceMap, span: FileSpan) -> Option<(PathBuf, Range)> {
    let file = map.files.get(span.file.0 as usize)?;
    Some((
        normal_path(&file.path),
        file_range(file, span.start, span.end),
    ))
}

/// The LSP location of a file span of the unit.
pub fn location(map: &SourceMap, span: FileSpan) -> Option<Location> {
    let (path, range) = place(map, span)?;
    Some(Location::new(uri_of(&path)?, range))
}
