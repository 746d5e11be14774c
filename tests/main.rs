//! The one test binary (`autotests = false`): every suite is a module.

mod cli;
mod cli_conventions;
mod cli_convert;
mod cli_stdin;
mod common;
mod convert;
mod corpus;
mod csg;
mod csg_volume;
mod deep;
mod diagnostics_render;
mod docs;
mod fmt;
mod help;
mod import;
mod language;
mod lint;
mod malformed;
mod properties;
mod recovery;
mod render;
mod tessellate;
mod writer;
