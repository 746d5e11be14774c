//! ## What it does
//! Reports comments that look like a suppression but are not one: a
//! misspelled directive (`rayshade: alow(RS101)`, `allow_file(…)`), a
//! misspelled or colon-less marker (`rayshde: allow(…)`, `rayshade
//! allow(…)`), a directive without its list of codes, with an empty list
//! or with an unclosed one. Prose that mentions rayshade (`rayshade: the
//! program`, `rayshade allows …`) is left alone.
//!
//! The directives are `/* rayshade: allow(CODES) */` (for the next item,
//! or for its line after something on the line) and `/* rayshade:
//! allow-file(CODES) */` (for the whole file); see docs/lint.md, "Suppressions".
//!
//! ## Why is this bad?
//! Whoever wrote the comment believes the finding is silenced, and it is
//! not: the run fails on it, or a real finding is mistaken for the
//! suppressed one (ruff's invalid `# noqa` warning, shellcheck's
//! "unknown directive").
//!
//! ## Example
//! ```text
//! /* rayshade: alow(RS101) */
//! difference
//!     box -1 -1 -1 1 1 1
//!     cylinder .5 0 0 -2 0 0 2
//! end
//! ```
//! Use instead:
//! ```text
//! /* rayshade: allow(RS101) */
//! ```
//!
//! ## Fix safety
//! No fix: the help says what was probably meant, but turning a comment
//! into a suppression hides findings, which is the author's choice.
