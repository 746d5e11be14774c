//! Shared geometry processing: meshes, tessellation, bounds.

pub mod mesh;
pub mod tessellate;

pub use mesh::{Aabb, Mesh, Provenance};
