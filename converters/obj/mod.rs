//! Wavefront OBJ + MTL: the writer (`back`).

pub mod back;
