//! Shared geometry processing: meshes, tessellation, bounds, and the scene
//! as a tree of meshes (what export, `lint --deep` and render verification
//! use).

pub mod bake;
pub mod bounds;
pub mod count;
pub mod heightfield;
pub mod mesh;
pub mod scene_mesh;
pub mod tessellate;

pub use mesh::{Aabb, Mesh, Provenance};
pub use tessellate::poly::newell_normal;
