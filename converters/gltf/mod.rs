//! glTF 2.0: the reader (`read`) and the writer (`back`).

pub mod back;
mod graph;
pub mod read;
pub mod spans;

use std::path::Path;

use super::import::{ImportOptions, Imported};

/// [`read::read_gltf`] as the mesh front ends are called (the bytes
/// owned).
pub fn read_bytes(path: &Path, bytes: Vec<u8>, options: &ImportOptions) -> Imported {
    read::read_gltf(path, &bytes, options)
}
