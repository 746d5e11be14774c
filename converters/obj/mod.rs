//! Wavefront OBJ + MTL: the reader (`read`) and the writer (`back`).

pub mod back;
pub mod read;
