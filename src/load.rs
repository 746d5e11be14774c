//! Reading a scene file end to end: preprocess, parse, lower.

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

/// Like [`load_scene`] with another file loader (tests, fuzzing).
pub fn load_scene_with(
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
