//! The built-in C preprocessor.
//!
//! rayshade pipes its input through cpp unless run with `-u`; this module
//! does that job and records where every output byte came from.
//!
//! * [`preprocess`] reads the main file (UTF-8, else Latin-1 with RS008;
//!   binary files are RS007 and read as empty) and returns a
//!   [`SourceUnit`]: the text the rayshade lexer reads plus a
//!   [`SourceMap`](crate::span::SourceMap) whose segments map every output
//!   byte back to a file, offset and macro expansion.
//! * With [`PreprocessOptions::enabled`] off (`-u`), only the reference
//!   lexer's first-column line markers are understood (`raw`).
//! * Otherwise a GNU-compatible C preprocessor runs (`driver` holds the
//!   state and the file stack, `scan` the running-text scanners, `directive`
//!   the directives, `condition` `#if`, `expand` the macro algorithm and
//!   `print` GCC's output spacing): `#define` (object-like, function-like,
//!   variadic, `#`, `##`), `#undef`, `#include "…"`/`<…>`, the conditional
//!   directives with full integer expressions, `#line` and GNU markers,
//!   `#error`, `#warning`, `#pragma once`. Macro expansion follows cpp's
//!   tokenization (`planet.map` is `planet . map` to cpp), while untouched
//!   text is copied byte for byte, comments included (the lexer skips them).
//!
//! A file without directive lines, with no macros defined, is returned as
//! it is: the unit's text is the file's own `Arc<str>`.
//!
//! Nothing here stops at the first problem or can run away: include depth,
//! include cycles and expansion size are limited and reported.

mod condition;
mod decode;
mod directive;
mod driver;
mod expand;
mod lex;
mod macros;
mod output;
mod print;
mod raw;
mod scan;
mod state;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::diagnostic::Diagnostics;
use crate::span::{Segment, SharedText, SourceFile, SourceMap, SourceUnit};

/// A `--define`/`--undefine`/`-P -D…/-U…` option, applied in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MacroOption {
    /// `NAME` (value `None`, which means `1` as in cpp) or `NAME=VALUE`.
    /// `NAME(params)=body` defines a function-like macro.
    Define {
        name: String,
        value: Option<String>,
    },
    Undefine(String),
}

impl MacroOption {
    /// Reads `NAME` or `NAME=VALUE` as `--define` and `-D` take it.
    pub fn parse_define(spec: &str) -> MacroOption {
        match spec.split_once('=') {
            Some((name, value)) => MacroOption::Define {
                name: name.to_string(),
                value: Some(value.to_string()),
            },
            None => MacroOption::Define {
                name: spec.to_string(),
                value: None,
            },
        }
    }
}

#[derive(Clone, Debug)]
pub struct PreprocessOptions {
    /// `false` for `-u`: no preprocessing; only line markers are accepted.
    pub enabled: bool,
    pub macros: Vec<MacroOption>,
    /// Searched (in order) for `#include "…"` after the including file's
    /// directory, and for `#include <…>`.
    pub include_dirs: Vec<PathBuf>,
}

impl Default for PreprocessOptions {
    fn default() -> Self {
        PreprocessOptions {
            enabled: true,
            macros: Vec::new(),
            include_dirs: Vec::new(),
        }
    }
}

impl PreprocessOptions {
    /// Takes rayshade's `-P ARGS` string (arguments for cpp): `-DNAME`,
    /// `-DNAME=VALUE`, `-D NAME`, `-UNAME`, `-U NAME`, `-IDIR`, `-I DIR`.
    /// Words are split on white space, with simple `'…'`/`"…"` quoting.
    /// Returns the arguments it did not understand.
    pub fn apply_cpp_args(&mut self, args: &str) -> Vec<String> {
        let mut rest = Vec::new();
        let mut words = split_words(args).into_iter();
        while let Some(w) = words.next() {
            let (flag, inline) = match w.get(..2) {
                Some(f @ ("-D" | "-U" | "-I")) => (f.to_string(), w[2..].to_string()),
                _ => {
                    rest.push(w);
                    continue;
                }
            };
            let value = if inline.is_empty() {
                match words.next() {
                    Some(v) => v,
                    None => {
                        rest.push(w);
                        continue;
                    }
                }
            } else {
                inline
            };
            match flag.as_str() {
                "-D" => self.macros.push(MacroOption::parse_define(&value)),
                "-U" => self.macros.push(MacroOption::Undefine(value)),
                _ => self.include_dirs.push(PathBuf::from(value)),
            }
        }
        rest
    }
}

/// Splits on white space; `'…'` and `"…"` group (and are removed).
fn split_words(s: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    for c in s.chars() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => cur.push(c),
            None if c == '\'' || c == '"' => {
                quote = Some(c);
                in_word = true;
            }
            None if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut cur));
                    in_word = false;
                }
            }
            None => {
                cur.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(cur);
    }
    words
}

/// Reads files for the preprocessor (the file system, or memory in tests).
pub trait FileLoader {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>>;
}

/// Reads from the file system.
pub struct FsLoader;

impl FileLoader for FsLoader {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        crate::huge_pages::read_file(path)
    }
}

/// Files held in memory (tests, tools). Paths are compared after lexical
/// normalization (`./a.ray` is `a.ray`).
#[derive(Clone, Debug, Default)]
pub struct MemoryLoader {
    pub files: HashMap<PathBuf, Vec<u8>>,
}

impl MemoryLoader {
    pub fn new() -> MemoryLoader {
        MemoryLoader::default()
    }

    /// Adds (or replaces) a file.
    pub fn insert(&mut self, path: impl AsRef<Path>, contents: impl Into<Vec<u8>>) {
        self.files
            .insert(driver::normalize(path.as_ref()), contents.into());
    }

    /// Builder form of [`MemoryLoader::insert`].
    pub fn with(mut self, path: impl AsRef<Path>, contents: impl Into<Vec<u8>>) -> MemoryLoader {
        self.insert(path, contents);
        self
    }
}

impl FileLoader for MemoryLoader {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        self.files
            .get(path)
            .or_else(|| self.files.get(&driver::normalize(path)))
            .cloned()
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
}

/// The main file could not be read at all.
#[derive(Debug)]
pub struct ReadError {
    pub path: PathBuf,
    pub error: std::io::Error,
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot read {}: {}", self.path.display(), self.error)
    }
}

impl std::error::Error for ReadError {}

/// Preprocesses `path` into a unit. Problems go to `diags`; only an
/// unreadable main file is an `Err`.
pub fn preprocess(
    path: &Path,
    loader: &dyn FileLoader,
    options: &PreprocessOptions,
    diags: &mut Diagnostics,
) -> Result<SourceUnit, ReadError> {
    let bytes = loader.load(path).map_err(|error| ReadError {
        path: path.to_path_buf(),
        error,
    })?;
    let decoded = decode::decode(bytes);
    let mut map = SourceMap::new();
    let name: Arc<str> = path.display().to_string().into();
    let text = decoded.text.clone();
    let main = map.add_file(SourceFile::new(path.to_path_buf(), name, text.clone()));
    if let Some(problem) = decoded.problem {
        diags.push(driver::decode_diagnostic(problem, main));
    }
    if !options.enabled {
        let text = raw::run(&mut map, main, diags);
        if map.segments.is_empty() {
            // Only marker lines without newline: nothing to map but the start.
            map.push_segment(Segment {
                out_start: 0,
                file: main,
                file_start: 0,
                file_len: 0,
                exact: true,
                expansion: None,
            });
        }
        return Ok(SourceUnit { text, map });
    }
    if options.macros.is_empty() && scan::is_plain(&text) {
        return Ok(whole_file(map, main, text));
    }
    let (text, map) = state::Pp::new(loader, options, diags, map, main).run();
    Ok(SourceUnit { text, map })
}

/// A unit that is the main file itself.
fn whole_file(mut map: SourceMap, main: crate::span::FileId, text: SharedText) -> SourceUnit {
    map.push_segment(Segment {
        out_start: 0,
        file: main,
        file_start: 0,
        file_len: text.len() as u32,
        exact: true,
        expansion: None,
    });
    map.output_len = text.len() as u32;
    SourceUnit { text, map }
}
