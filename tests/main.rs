//! The one test binary (`autotests = false`): every suite is a module.

mod cli;
mod common;
mod corpus;
mod diagnostics_render;
mod docs;
mod language;
mod lint;
mod malformed;
mod properties;
mod render;
