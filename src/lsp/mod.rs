//! `rayshade lsp`: the language server (LSP over standard input and
//! output), for editors. See docs/editors.md.
//!
//! * [`server`]: the protocol loop, the debounced analysis on a worker
//!   thread and the dispatch of requests;
//! * [`documents`]: the open documents and LSP positions;
//! * [`diagnostics`]: a document read as `check` + `lint` read a file,
//!   and its findings as LSP diagnostics;
//! * [`symbols`]: the outline, go to definition and find references;
//! * [`hover`], [`completion`]: docs/language.md, the rule pages, the
//!   scene's names;
//! * [`actions`]: formatting (`fmt`) and code actions (lint fixes,
//!   suppression comments).
//!
//! The protocol is spoken with rust-analyzer's crates, `lsp-server` (a
//! synchronous loop over crossbeam channels) and `lsp-types`.

pub mod actions;
pub mod completion;
pub mod diagnostics;
pub mod documents;
pub mod hover;
pub mod places;
pub mod server;
pub mod symbols;
pub mod transport;

pub use server::run;
