//! Lowering: syntax tree items → scene model (STUB).

use std::path::PathBuf;
use std::sync::Arc;

use crate::diagnostic::{Diagnostics, Severity};
use crate::scene::Scene;
use crate::span::SourceUnit;
use crate::syntax::lexer::LexOptions;

#[derive(Clone, Debug)]
pub struct LowerOptions {
    /// Severity for a data file (image, height field, colormap) that cannot
    /// be read: a warning for `check` and `lint`, an error for `render` and
    /// `convert`.
    pub data_file_severity: Severity,
    /// Directory of the scene file: data files not found in the working
    /// directory (where the reference looks) are looked for here.
    pub scene_dir: Option<PathBuf>,
}

impl Default for LowerOptions {
    fn default() -> Self {
        LowerOptions {
            data_file_severity: Severity::Warning,
            scene_dir: None,
        }
    }
}

/// Parses and lowers a preprocessed unit.
pub fn lower_unit(
    unit: Arc<SourceUnit>,
    _lex: LexOptions,
    _options: &LowerOptions,
    _diags: &mut Diagnostics,
) -> Scene {
    Scene::new(unit)
}
