//! glTF 2.0: the reader (`read`) and the writer (`back`).

pub mod back;
mod graph;
pub mod read;
pub mod spans;
