//! rayshade: a toolchain for the scene language of Craig Kolb's rayshade 4.0.
//!
//! The flow is `source → preprocessor → tokens → syntax tree → scene model →
//! consumers` (see `docs/architecture.md`):
//!
//! * [`syntax::preprocess`] runs the built-in C preprocessor and builds the
//!   unit's [`span::SourceMap`];
//! * [`syntax::lexer`] and [`syntax::parser`] read the unit text into syntax
//!   tree items, recovering after errors;
//! * [`lower`] turns the items into the [`scene`] model with the reference's
//!   semantics and defaults;
//! * the linter, converters and renderer read the model.

#![deny(unsafe_code)]

pub mod csg;
pub mod diagnostic;
pub mod huge_pages;
pub mod info;
pub mod limits;
pub mod load;
pub mod lower;
pub mod lsp;
pub mod names;
pub mod parallel;
pub mod proc;
pub mod render;
pub mod safe_write;
pub mod scene;
pub mod span;
pub mod syntax;
pub mod text_diff;

// `converters/` and `lint/` are top-level folders of the crate (the layout
// is fixed: Cargo.toml, src, converters, lint, tests, docs) mounted as
// modules of this one package, so they share the crate's internals without
// a dependency cycle (STYLE.md, option A).
#[path = "../converters/mod.rs"]
pub mod converters;
#[path = "../lint/mod.rs"]
pub mod lint;
