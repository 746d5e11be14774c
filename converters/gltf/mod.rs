//! glTF 2.0: the writer (`back`).

pub mod back;
