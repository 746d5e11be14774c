//! The one test binary (`autotests = false`): every suite is a module.

mod cli;
mod common;
mod diagnostics_render;
mod docs;
mod render;
