//! The built-in C preprocessor (STUB: to be implemented).
//!
//! See the module plan in the task description.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::diagnostic::Diagnostics;
use crate::span::{SourceFile, SourceUnit};

/// A `--define`/`--undefine`/`-P -D…/-U…` option, applied in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MacroOption {
    Define { name: String, value: Option<String> },
    Undefine(String),
}

#[derive(Clone, Debug)]
pub struct PreprocessOptions {
    /// `false` for `-u`: no preprocessing; only line markers are accepted.
    pub enabled: bool,
    pub macros: Vec<MacroOption>,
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

/// Reads files for the preprocessor (the file system, or memory in tests).
pub trait FileLoader {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>>;
}

/// Reads from the file system.
pub struct FsLoader;

impl FileLoader for FsLoader {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        std::fs::read(path)
    }
}

/// The main file could not be read at all.
#[derive(Debug)]
pub struct ReadError {
    pub path: PathBuf,
    pub error: std::io::Error,
}

/// Preprocesses `path` into a unit. Problems go to `diags`; only an
/// unreadable main file is an `Err`.
pub fn preprocess(
    path: &Path,
    loader: &dyn FileLoader,
    _options: &PreprocessOptions,
    _diags: &mut Diagnostics,
) -> Result<SourceUnit, ReadError> {
    let bytes = loader.load(path).map_err(|error| ReadError {
        path: path.to_path_buf(),
        error,
    })?;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let name = path.display().to_string();
    let mut unit = SourceUnit::from_text(&name, &text);
    let _ = Arc::clone(&unit.text);
    unit.map.files[0] = SourceFile::new(path.to_path_buf(), name.into(), unit.text.clone());
    Ok(unit)
}
