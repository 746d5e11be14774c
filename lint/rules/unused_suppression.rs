//! ## What it does
//! Reports `rayshade: allow(...)` comments, and codes in them, that
//! suppress nothing: the code does not exist, its rule is not enabled, or
//! nothing it names is reported where the comment applies.
//!
//! Suppression comments are read from the files as written, before
//! preprocessing:
//!
//! * `/* rayshade: allow(RS101, unused-object) */` suppresses those codes
//!   (or rule names) for the next item: the object, light, surface or
//!   option that starts after the comment, with everything inside it;
//!   after something on its line, it is for that line;
//! * `/* rayshade: allow-file(RS302) */` anywhere in a file suppresses them
//!   in the whole file.
//!
//! ## Why is this bad?
//! A stale suppression hides the next real finding of that code in the
//! same place, and misleads readers into thinking something needed it
//! (ruff's `RUF100`, shellcheck's unused directive warnings).
//!
//! ## Example
//! ```text
//! /* rayshade: allow(RS101) */
//! sphere 1 0 0 0      /* nothing to suppress here */
//! ```
//!
//! ## What to do
//! Remove the directive (`--fix --unsafe-fixes` does it, keeping the rest
//! of the comment), or correct its code if it was meant for another
//! finding.
//!
//! ## Fix safety
//! The fix removes the unused codes from the list, or the directive when
//! none is left; the rest of the comment (a reason, a note) stays, and
//! the comment goes only when nothing else is in it. It is unsafe: the
//! code may be for a finding of another run (`--deep`, another selection
//! or configuration) or for one the next edit brings back.
