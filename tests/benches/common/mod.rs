//! What the benches share, included by each as `#[path = "common/mod.rs"]
//! mod common;` (each uses part of it).
#![allow(dead_code)]

pub mod process;
pub mod report;
pub mod scene;
