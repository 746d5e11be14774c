//! Every limit of the toolchain, written once: what each front end, the
//! preprocessor, the tessellator and the linter accept at most, so that no
//! input makes a command hang, exhaust memory or overflow a number (issue
//! 14, §2). Each limit is reported with a diagnostic when it is hit; the
//! table [`ALL`] is rendered into `docs/diagnostics.md` ("Limits"), with
//! the code each one gives.
//!
//! Every limit is far above what a real scene needs: the scenes of the
//! corpus are checked without any of these diagnostics (tests/corpus.rs).

use crate::diagnostic::codes::{self, Code};

/// A limit as `docs/diagnostics.md` shows it.
#[derive(Clone, Copy, Debug)]
pub struct Limit {
    /// The constant's name.
    pub name: &'static str,
    pub value: u64,
    /// What `value` counts.
    pub unit: &'static str,
    /// The diagnostic given when the limit is hit.
    pub code: Code,
    /// The constant's doc comment.
    pub doc: &'static str,
}

macro_rules! limits {
    ($( $(#[doc = $doc:literal])* $name:ident: $ty:ty = $value:expr, $unit:literal, $code:expr; )*) => {
        $( $(#[doc = $doc])* pub const $name: $ty = $value; )*
        /// Every limit, in the order of the pipeline.
        pub const ALL: &[Limit] = &[$(Limit {
            name: stringify!($name),
            value: $name as u64,
            unit: $unit,
            code: $code,
            doc: concat!($($doc, "\n",)* ""),
        }),*];
    };
}

limits! {
    /// The largest file read (a scene, an include, a mesh): byte offsets
    /// are `u32`, and a unit's text stays below 2 GiB, so a physical line
    /// number and a `#line` marker's claim ([`MAX_LINE_NUMBER`]) add up
    /// without overflow.
    MAX_FILE_LEN: usize = u32::MAX as usize / 2, "bytes", codes::IO_ERROR;
    /// The most text a preprocessed unit may have (its offsets are `u32`).
    MAX_UNIT_TEXT: usize = 2 << 30, "bytes", codes::MACRO_EXPANSION_LIMIT;
    /// The largest line number a `#line` or `# N` marker may claim: C's
    /// limit (C99 §6.10.4; GCC warns past it with `-pedantic`). A marker
    /// claiming more is reported and ignored. With [`MAX_FILE_LEN`] it
    /// keeps every logical line in a `u32`.
    MAX_LINE_NUMBER: u32 = i32::MAX as u32, "line", codes::INVALID_DIRECTIVE;
    /// The largest message `rayshade lsp` reads: a document of
    /// [`MAX_FILE_LEN`] bytes, escaped as JSON, fits. A larger one ends
    /// the server with this limit's message on its error output.
    MAX_LSP_MESSAGE: usize = u32::MAX as usize, "bytes", codes::IO_ERROR;
    /// `#include` nesting (GCC's limit).
    MAX_INCLUDE_DEPTH: usize = 200, "levels", codes::INCLUDE_TOO_DEEP;
    /// The most `#include`s one unit may perform (against include bombs).
    MAX_INCLUDES: usize = 1 << 16, "includes", codes::INCLUDE_TOO_DEEP;
    /// Nesting of parentheses and unary operators in an `#if` condition.
    MAX_CONDITION_DEPTH: u32 = 256, "levels", codes::INVALID_CONDITION;
    /// The most expanded text one top-level macro invocation may produce.
    MAX_RUN_OUTPUT: usize = 8 << 20, "bytes", codes::MACRO_EXPANSION_LIMIT;
    /// The most token steps one top-level macro invocation may take
    /// (rescanning, substituting, copying arguments).
    MAX_RUN_WORK: usize = 1 << 21, "token steps", codes::MACRO_EXPANSION_LIMIT;
    /// The token steps all the macro expansions of a unit may take, those
    /// stopped at a limit included, each macro call counting eight more
    /// for its record: this much, plus [`UNIT_WORK_PER_BYTE`] for each byte
    /// of the files read. Past it, macros are no longer expanded. This
    /// bounds the preprocessor's time and memory by the unit's size,
    /// whatever its macros do (nested macros made 16 million records, 1.4
    /// GB, from 2 KB).
    MAX_UNIT_WORK: usize = 1 << 22, "token steps", codes::MACRO_EXPANSION_LIMIT;
    /// The token steps of macro expansion each byte read adds to
    /// [`MAX_UNIT_WORK`] (a scene of a million macro calls takes about a
    /// tenth of its share).
    UNIT_WORK_PER_BYTE: usize = 32, "token steps per byte", codes::MACRO_EXPANSION_LIMIT;
    /// The expanded text the whole unit may produce: this much, plus
    /// [`EXPANDED_PER_BYTE`] for each byte of the files read; past it,
    /// macros are no longer expanded (39 KB of macros made 64 MB of
    /// spheres, 2.7 s and 850 MB).
    MAX_TOTAL_EXPANDED: usize = 8 << 20, "bytes", codes::MACRO_EXPANSION_LIMIT;
    /// The expanded text each byte read adds to [`MAX_TOTAL_EXPANDED`].
    EXPANDED_PER_BYTE: usize = 64, "bytes per byte", codes::MACRO_EXPANSION_LIMIT;
    /// Nesting of macro calls inside macro arguments.
    MAX_ARG_DEPTH: usize = 200, "levels", codes::MACRO_EXPANSION_LIMIT;
    /// Parenthesis and unary nesting in one expression of the scene.
    MAX_EXPR_DEPTH: usize = 200, "levels", codes::UNBALANCED_PARENTHESES;
    /// Binary operators in one parenthesized expression. A chain `1+1+…`
    /// is a loop in the parser but a left-deep tree in the syntax tree, and
    /// dropping or walking that tree recurses once per operator (a 3 MB
    /// line of `+1` overflowed the stack); with [`MAX_EXPR_DEPTH`] this
    /// bounds the depth of every expression tree.
    MAX_EXPR_OPERATORS: usize = 1000, "operators", codes::UNBALANCED_PARENTHESES;
    /// The reference's hit path holds 32 nodes: World, every aggregate and
    /// `object` instance on the way, and the primitive (docs/language.md).
    /// A member of the World may therefore be at most 31 nodes high.
    MAX_NESTING_HEIGHT: u32 = 31, "nodes", codes::NESTING_TOO_DEEP;
    /// Triangles one object may tessellate into, unless `convert
    /// --max-triangles` says otherwise.
    MAX_TRIANGLES: usize = 1_000_000, "triangles", codes::TOO_MANY_TRIANGLES;
    /// Triangles one CSG operand may tessellate into for `lint --deep`
    /// (coarser than export: its checks are about topology).
    DEEP_MAX_TRIANGLES: usize = 200_000, "triangles", codes::TOO_MANY_TRIANGLES;
    /// Nodes an export may expand instancing into (each use of a named
    /// object is a node); past it, the rest is left out.
    MAX_EXPORT_NODES: usize = 2_000_000, "nodes", codes::EXPORT_TOO_LARGE;
    /// Pixels of an image read (an `image` texture, a PNG converted to
    /// `.mtv`): 3 bytes each, 384 MiB at most.
    MAX_IMAGE_PIXELS: usize = 1 << 27, "pixels", codes::DATA_FILE_INVALID;
    /// The longest header line of an mtv image, its newline included
    /// (`W H` takes a few bytes; the original reads the line into a
    /// buffer).
    MAX_MTV_HEADER_LINE: usize = 4096, "bytes", codes::DATA_FILE_INVALID;
    /// Levels of a glTF node hierarchy read (deeper nodes are left out):
    /// the reader recurses once per level.
    MAX_GLTF_NODE_DEPTH: usize = 256, "levels", codes::INVALID_MESH_FILE;
    /// Grid points a blob is sampled on at most, in the boxes of its balls
    /// (the field, 8 bytes a point, and the marching tetrahedra over the
    /// cells that touch a box; empty space between the balls costs
    /// nothing).
    MAX_BLOB_GRID_POINTS: u64 = 64_000_000, "points", codes::TOO_MANY_TRIANGLES;
    /// Grid points a blob may take per triangle of the cap (`--max-triangles`,
    /// 200 000 for `lint --deep`), in the boxes of its balls: a blob
    /// needing its whole cap takes about seven; more means boxes mostly
    /// outside the surface (a huge-strength ball among tiny ones).
    BLOB_GRID_POINTS_PER_TRIANGLE: u64 = 32, "points", codes::TOO_MANY_TRIANGLES;
    /// Pairs of edges (or pieces of edges) of one self-intersecting
    /// polygon compared while its crossings are found; also the corner
    /// tests of the ear clipping that replaces it past a limit.
    MAX_POLYGON_EDGE_PAIRS: usize = 1 << 22, "pairs", codes::POLYGON_APPROXIMATED;
    /// Crossings of the edges of one polygon that are cut exactly.
    MAX_POLYGON_CROSSINGS: usize = 1 << 16, "crossings", codes::POLYGON_APPROXIMATED;
}

/// The bytes of a `w`×`h` image of `channels` samples, or why it is
/// refused: more than [`MAX_IMAGE_PIXELS`] pixels.
pub fn checked_image_len(w: usize, h: usize, channels: usize) -> Result<usize, String> {
    match w.checked_mul(h) {
        Some(pixels) if pixels <= MAX_IMAGE_PIXELS => Ok(pixels * channels),
        _ => Err(format!(
            "the image is too large ({w}×{h}; the limit is {MAX_IMAGE_PIXELS} pixels)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logical_lines_fit_in_u32() {
        // The most physical lines a file can have, plus the largest claim.
        assert!(MAX_FILE_LEN as u64 + MAX_LINE_NUMBER as u64 <= u32::MAX as u64);
    }

    #[test]
    fn names_are_unique() {
        for (i, a) in ALL.iter().enumerate() {
            assert!(ALL[i + 1..].iter().all(|b| b.name != a.name), "{}", a.name);
            assert!(!a.doc.trim().is_empty(), "{}", a.name);
        }
    }
}
