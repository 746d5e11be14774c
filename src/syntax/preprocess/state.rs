//! The preprocessor's state, the types its passes share: [`Pp`] (the
//! whole state of one unit, with its stack of open files, [`Frame`], and
//! of conditionals, [`Cond`]), the expansion's contexts and run
//! ([`Context`], [`Run`]) and the printer's ([`Printer`], [`LastEnd`]).
//! They sit below the passes that work on them (`driver`, `scan`,
//! `directive`, `condition`, `expand`, `print`), each of which adds its
//! own `impl Pp` and imports none of the others' state.

use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::rc::Rc;

use super::decode::DecodeProblem;
use super::lex::{Prev, Texts, Tok};
use super::macros::MacroTable;
use super::output::Output;
use super::{FileLoader, PreprocessOptions};
use crate::diagnostic::Diagnostics;
use crate::span::{ExpansionId, FileId, FileSpan, SharedText, SourceMap};

/// One open file.
pub(super) struct Frame {
    pub file: FileId,
    pub text: SharedText,
    /// The path it was read from (includes are resolved from its directory).
    pub path: PathBuf,
    /// `path` normalized, to recognize the same file on the include stack.
    pub key: PathBuf,
    pub pos: usize,
    /// Only white space and comments since the last newline.
    pub at_bol: bool,
    pub line_start: usize,
    /// Where the last block comment ended (a comment is white space).
    pub comment_end: usize,
    /// Conditionals below this index belong to the files that include it.
    pub cond_base: usize,
    pub counted_pos: usize,
    pub counted_lines: u32,
}

/// An open `#if` group.
#[derive(Clone, Debug)]
pub(super) struct Cond {
    /// The directive name of the `#if`/`#ifdef`/`#ifndef`.
    pub at: FileSpan,
    pub directive: &'static str,
    /// The current branch is not output.
    pub skipping: bool,
    /// The whole group is inside a skipped branch.
    pub outer: bool,
    /// Some branch was (or, when `outer`, counts as) taken.
    pub taken: bool,
    pub else_at: Option<FileSpan>,
}

/// The preprocessor's whole state for one unit.
pub(super) struct Pp<'a> {
    pub loader: &'a dyn FileLoader,
    pub options: &'a PreprocessOptions,
    pub diags: &'a mut Diagnostics,
    pub map: SourceMap,
    /// The text of every file, by id (the same `Arc`s as in `map`), and
    /// the spellings made by expansion.
    pub texts: Texts,
    pub out: Output,
    pub macros: MacroTable,
    pub conds: Vec<Cond>,
    pub frames: Vec<Frame>,
    /// Decoded files by normalized path, and whether their decoding
    /// problem was reported.
    pub cache: HashMap<PathBuf, (SharedText, Option<DecodeProblem>)>,
    /// Files that said `#pragma once`.
    pub once: HashSet<PathBuf>,
    /// Files found to include themselves: every later `#include` of them is
    /// refused at once. Without this, n self-includes in one file re-read
    /// the file n times at each of two levels (n² work and errors).
    pub cyclic: HashSet<PathBuf>,
    pub counter: u64,
    pub includes: usize,
    pub expanded_total: usize,
    /// Token steps of every macro expansion so far (see `Pp::charge`).
    pub unit_work: usize,
    /// Bytes of every file read so far (the unit's budgets grow with it).
    pub source_bytes: usize,
    /// Set after the unit's expansion budget is spent: macros are no
    /// longer expanded.
    pub expansion_off: bool,
    /// Set when the output reached its hard limit: processing stops.
    pub halted: bool,
    pub ctx: Vec<Context>,
    pub run: Run,
    /// A top-level invocation is being expanded (directives met while
    /// collecting its arguments are processed, but write nothing).
    pub in_run: bool,
    pub last_end: Option<LastEnd>,
    pub main: FileId,
    /// Definitions from the command line are being read.
    pub defining_cmdline: bool,
    /// Offset of the `#` of the directive being processed (for `__LINE__`).
    pub directive_pos: Option<usize>,
}

/// The tokens of one context.
pub(super) enum Source {
    /// An object-like macro's body, shared with the definition; tokens get
    /// `expansion` as they are read.
    Body {
        toks: Rc<[Tok]>,
        expansion: ExpansionId,
    },
    Owned(Vec<Tok>),
}

/// A list of tokens being rescanned.
pub(super) struct Context {
    pub source: Source,
    pub pos: usize,
    /// The macro disabled while this context is active.
    pub macro_index: Option<usize>,
    /// Reading stops at the end instead of going on below (a macro
    /// argument being pre-expanded, or a directive line).
    pub barrier: bool,
}

impl Context {
    pub fn owned(toks: Vec<Tok>, macro_index: Option<usize>, barrier: bool) -> Context {
        Context {
            source: Source::Owned(toks),
            pos: 0,
            macro_index,
            barrier,
        }
    }

    pub fn peek(&self) -> Option<&Tok> {
        match &self.source {
            Source::Body { toks, .. } => toks.get(self.pos),
            Source::Owned(v) => v.get(self.pos),
        }
    }

    pub fn take(&mut self) -> Option<Tok> {
        let t = match &self.source {
            Source::Body { toks, expansion } => toks.get(self.pos).map(|&t| Tok {
                expansion: Some(*expansion),
                ..t
            }),
            Source::Owned(v) => v.get(self.pos).copied(),
        };
        if t.is_some() {
            self.pos += 1;
        }
        t
    }
}

/// Budget and mode of one expansion run: a top-level invocation in running
/// text, or the tokens of a directive line.
#[derive(Default)]
pub(super) struct Run {
    /// Arguments may be read from the innermost file.
    pub reads_file: bool,
    /// Inside `#if`: `defined` is an operator.
    pub in_if: bool,
    /// `defined` was misused (the condition is then false).
    pub if_error: bool,
    pub work: usize,
    pub out_bytes: usize,
    pub aborted: bool,
    pub depth: usize,
    /// Where limit diagnostics point.
    pub origin: Option<Tok>,
}

impl Run {
    pub fn top(name: Tok) -> Run {
        Run {
            reads_file: true,
            origin: Some(name),
            ..Run::default()
        }
    }
}

/// The printer's state between tokens of one expansion (GCC's
/// `scan_translation_unit` logic).
#[derive(Clone, Copy)]
pub(super) struct Printer {
    pub prev: Option<Prev>,
    /// A macro boundary (padding) came since the last token.
    pub avoid: bool,
    /// The white space of the token the pending padding stands for
    /// (GCC's `print.source`; `None` is its NULL).
    pub source: Option<bool>,
}

/// The end of the last top-level expansion, when the token after it in the
/// file is a macro whose expansion must be checked against it instead.
pub(super) struct LastEnd {
    pub out_len: usize,
    pub file: FileId,
    pub pos: usize,
    pub printer: Printer,
}
