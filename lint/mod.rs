//! The linter (planned): rules that find what makes rayshade scenes render
//! wrong, one rule per file under `lint/rules/`, driven by a table of codes
//! (`RS1xx` and up), names, status and fixability.
//!
//! Nothing is implemented yet; `rayshade lint` does not exist.
