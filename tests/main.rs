//! The one test binary (`autotests = false`): every suite is a module.

mod cli;
mod common;
mod docs;
mod diagnostics_render;
mod render;
