//! Reading a scene file end to end: preprocess, parse, lower.
//!
//! A scene read from standard input goes by the path [`STDIN_PATH`]
//! (`<stdin>`, as rustc and ruff call it) with its bytes in
//! [`LoadOptions::stdin`]: every consumer then reads it as it reads a file,
//! and its `#include`s and data files are found from the working directory
//! (the parent of `<stdin>` is empty).

use std::path::Path;
use std::sync::Arc;

use crate::diagnostic::Diagnostics;
use crate::lower::{lower_unit, LowerOptions};
use crate::scene::Scene;
use crate::span::SourceUnit;
use crate::syntax::lexer::LexOptions;
use crate::syntax::preprocess::{preprocess, FileLoader, FsLoader, PreprocessOptions, ReadError};

#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    pub preprocess: PreprocessOptions,
    pub lower: LowerOptions,
    /// Errors kept per unit (`--max-errors`); `None`: [`Diagnostics::DEFAULT_CAP`].
    pub max_errors: Option<usize>,
    /// What standard input held, read once: the text of [`STDIN_PATH`].
    pub stdin: Option<Arc<[u8]>>,
}

/// The path a scene read from standard input is loaded as, and the name
/// diagnostics give it.
pub const STDIN_PATH: &str = "<stdin>";

/// The bytes of a file named on the command line: what standard input
/// held for [`STDIN_PATH`] (when it was read), else the file's.
pub fn read_source(path: &Path, options: &LoadOptions) -> std::io::Result<Vec<u8>> {
    match &options.stdin {
        Some(stdin) if path == Path::new(STDIN_PATH) => Ok(stdin.to_vec()),
        _ => crate::huge_pages::read_file(path),
    }
}

/// Serves [`STDIN_PATH`] from memory and every other file from `files`.
pub struct WithStdin<'a> {
    pub stdin: &'a [u8],
    pub files: &'a dyn FileLoader,
}

impl FileLoader for WithStdin<'_> {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        if path == Path::new(STDIN_PATH) {
            Ok(self.stdin.to_vec())
        } else {
            self.files.load(path)
        }
    }
}

/// The outcome of reading one scene file.
pub struct Loaded {
    pub unit: Arc<SourceUnit>,
    pub scene: Scene,
    pub diagnostics: Diagnostics,
}

/// Reads, preprocesses, parses and lowers a scene file from disk.
pub fn load_scene(path: &Path, options: &LoadOptions) -> Result<Loaded, ReadError> {
    load_scene_with(path, &FsLoader, options)
}

/// Like [`load_scene`] with another file loader (tests, fuzzing, files
/// changed in memory); [`STDIN_PATH`] is still served from
/// [`LoadOptions::stdin`] when that is set.
pub fn load_scene_with(
    path: &Path,
    loader: &dyn FileLoader,
    options: &LoadOptions,
) -> Result<Loaded, ReadError> {
    if let Some(stdin) = &options.stdin {
        let loader = WithStdin {
            stdin,
            files: loader,
        };
        return load_unit(path, &loader, options);
    }
    load_unit(path, loader, options)
}

fn load_unit(
    path: &Path,
    loader: &dyn FileLoader,
    options: &LoadOptions,
) -> Result<Loaded, ReadError> {
    let mut diagnostics =
        Diagnostics::with_cap(options.max_errors.unwrap_or(Diagnostics::DEFAULT_CAP));
    let unit = Arc::new(preprocess(
        path,
        loader,
        &options.preprocess,
        &mut diagnostics,
    )?);
    let lex = LexOptions {
        cpp: options.preprocess.enabled,
    };
    let mut lower = options.lower.clone();
    if lower.scene_dir.is_none() {
        lower.scene_dir = path.parent().map(Path::to_path_buf);
    }
    let scene = lower_unit(unit.clone(), lex, &lower, &mut diagnostics);
    Ok(Loaded {
        unit,
        scene,
        diagnostics,
    })
}
