//! rayshade's own `.ray` format: the front end is the language's own
//! (preprocess, parse, lower: [`crate::load`]), entered through
//! [`RayReader`]; [`back`] writes the scene model as text the original
//! rayshade 4.0 reads (`rayshade convert a.ray b.ray`, `rayshade fmt
//! --expand`, the importers), entered through [`RayWriter`]; [`lexical`]
//! spells numbers, names and file names so that its lexer reads them back
//! exactly.

pub mod back;
pub mod format;
pub mod lexical;

use std::path::Path;

pub use back::{write_scene, write_scene_reporting, WriteOptions};
pub use format::{
    format_source, format_text, format_with, FormatOptions, FormatOutcome, LineEnding, MacroItems,
};

use super::{Backend, BackendInput, ConvertOptions, Format, Frontend, Imported, ReadOptions};
use crate::diagnostic::Diagnostics;
use crate::proc::scene_mesh::MeshScene;
use crate::safe_write::OutputFile;
use crate::scene::Scene;
use crate::syntax::preprocess::{FileLoader, ReadError};

/// The `.ray` front end: the file and its includes through the
/// preprocessor, then parsed and lowered.
pub struct RayReader;

impl Frontend for RayReader {
    fn read(
        &self,
        path: &Path,
        files: &dyn FileLoader,
        options: &ReadOptions,
    ) -> Result<Imported, ReadError> {
        let loaded = crate::load::load_scene_with(path, files, &options.load)?;
        Ok(Imported {
            scene: loaded.scene,
            diagnostics: loaded.diagnostics,
            files: Vec::new(),
        })
    }
}

/// The `.ray` back end: the scene model written as text, no meshes.
pub struct RayWriter;

impl Backend for RayWriter {
    fn format(&self) -> Format {
        Format::Ray
    }

    fn input(&self) -> BackendInput {
        BackendInput::Scene
    }

    fn write(
        &self,
        scene: &Scene,
        _meshes: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String> {
        let opts = WriteOptions {
            expand: options.expand,
            ..WriteOptions::default()
        };
        let text = write_scene_reporting(scene, &opts, diags);
        Ok(vec![OutputFile {
            path: target.to_path_buf(),
            bytes: text.into_bytes(),
        }])
    }
}
