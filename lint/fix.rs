//! Applying fixes: text edits on the original files.
//!
//! A [`Fix`] is a set of [`Edit`]s that belong together; fixes are applied
//! whole or not at all. Within one pass, fixes are taken in file order and
//! one whose edits overlap an edit already taken waits for the next pass
//! (the caller re-lints and asks again, until nothing is left to apply:
//! [`MAX_PASSES`]; [`until_converged`] is that loop, for the command line
//! and the tests alike). Edits replace byte ranges of the files as written, so
//! comments, spacing and line ends around them are kept. [`unified_diff`]
//! shows the result without writing it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::LintResult;
use crate::diagnostic::{Applicability, Diagnostic, Fix};
use crate::span::SourceMap;

/// Passes of lint-and-fix before giving up on convergence.
pub const MAX_PASSES: usize = 10;

/// Which fixes to apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Safe fixes only (`--fix`).
    Safe,
    /// Safe and unsafe ones (`--unsafe-fixes`).
    Unsafe,
}

impl Level {
    pub fn allows(self, a: Applicability) -> bool {
        match self {
            Level::Safe => a == Applicability::Safe,
            Level::Unsafe => a >= Applicability::Unsafe,
        }
    }
}

/// Edits to one file: `(start, end, replacement)` byte ranges.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FileEdits {
    pub edits: Vec<(u32, u32, String)>,
    /// Fixes taken.
    pub fixes: usize,
}

/// Picks the fixes to apply in one pass, per file path. Fixes touching
/// several files are taken only if no edit overlaps in any of them.
pub fn plan(diags: &[Diagnostic], map: &SourceMap, level: Level) -> BTreeMap<PathBuf, FileEdits> {
    let mut fixes: Vec<&Fix> = diags
        .iter()
        .filter_map(|d| d.fix.as_ref())
        .filter(|f| level.allows(f.applicability) && !f.edits.is_empty())
        .collect();
    fixes.sort_by_key(|f| {
        let e = &f.edits[0];
        (e.span.file.0, e.span.start)
    });
    let mut out: BTreeMap<PathBuf, FileEdits> = BTreeMap::new();
    'fixes: for fix in fixes {
        let mut staged = Vec::new();
        for e in &fix.edits {
            let Some(file) = map.files.get(e.span.file.0 as usize) else {
                continue 'fixes;
            };
            if e.span.end < e.span.start || e.span.end as usize > file.text.len() {
                continue 'fixes;
            }
            let taken = out
                .get(&file.path)
                .map(|f| f.edits.as_slice())
                .unwrap_or(&[]);
            let (es, ee) = (e.span.start, e.span.end);
            let clash = |a: &(u32, u32, String)| {
                // Overlap, an insertion inside a replaced range, or two
                // edits starting at one point of which one inserts (their
                // order would be unknown).
                (es < a.1 && a.0 < ee)
                    || (es == ee && es > a.0 && es < a.1)
                    || (a.0 == a.1 && a.0 > es && a.0 < ee)
                    || (es == a.0 && (es == ee || a.0 == a.1))
            };
            if taken.iter().any(clash)
                || staged
                    .iter()
                    .any(|(p, x): &(PathBuf, (u32, u32, String))| p == &file.path && clash(x))
            {
                continue 'fixes;
            }
            staged.push((
                file.path.clone(),
                (e.span.start, e.span.end, e.replacement.clone()),
            ));
        }
        let mut touched: Vec<PathBuf> = Vec::new();
        for (path, edit) in staged {
            let entry = out.entry(path.clone()).or_default();
            entry.edits.push(edit);
            if !touched.contains(&path) {
                touched.push(path);
            }
        }
        for p in touched {
            if let Some(e) = out.get_mut(&p) {
                e.fixes += 1;
            }
        }
    }
    out
}

/// Applies non-overlapping edits to a text.
pub fn apply(text: &str, edits: &FileEdits) -> String {
    let mut sorted = edits.edits.clone();
    sorted.sort_by_key(|e| (e.0, e.1));
    let mut out = String::with_capacity(text.len());
    let mut at = 0usize;
    for (s, e, r) in sorted {
        let (s, e) = (s as usize, e as usize);
        if s < at || e > text.len() || !text.is_char_boundary(s) || !text.is_char_boundary(e) {
            continue;
        }
        out.push_str(&text[at..s]);
        out.push_str(&r);
        at = e;
    }
    out.push_str(&text[at..]);
    out
}

/// What [`until_converged`] drives: the linter on the files as they now
/// stand, and the files' keeper (the command line's overlay over the
/// disk, a test's memory).
pub trait FixTarget {
    /// Lints the files as they now stand; `None` stops the loop (why was
    /// reported by the target).
    fn lint(&mut self) -> Option<LintResult>;
    /// Gives the file at `path` its fixed text (`current`, as the last lint
    /// read it, with `fixes` fixes applied is `new`). Returns false when
    /// the file is not to be edited (it is left as it is).
    fn edit(&mut self, path: &Path, current: &str, new: String, fixes: usize) -> bool;
}

/// The end of [`until_converged`].
pub struct Converged {
    /// The last lint: of the fixed text.
    pub result: LintResult,
    /// Passes whose fixes were applied.
    pub passes: usize,
    /// False when fixes were still planned after [`MAX_PASSES`] passes
    /// (the last plan is not applied).
    pub converged: bool,
}

/// Lint, plan, apply, again, until a lint plans no fix or changes
/// nothing, or [`MAX_PASSES`] passes were applied: what `lint --fix` and
/// the fix tests both do.
pub fn until_converged(level: Level, target: &mut dyn FixTarget) -> Option<Converged> {
    let mut passes = 0;
    loop {
        let result = target.lint()?;
        let planned = plan(result.diagnostics.as_slice(), &result.unit.map, level);
        if planned.is_empty() || passes == MAX_PASSES {
            let converged = planned.is_empty();
            return Some(Converged {
                result,
                passes,
                converged,
            });
        }
        passes += 1;
        let mut changed = false;
        for (path, edits) in planned {
            let Some(file) = result.unit.map.files.iter().find(|f| f.path == path) else {
                continue;
            };
            let current = file.text.to_string();
            let new = apply(&current, &edits);
            if new != current && target.edit(&path, &current, new, edits.fixes) {
                changed = true;
            }
        }
        if !changed {
            return Some(Converged {
                result,
                passes,
                converged: true,
            });
        }
    }
}

/// A unified diff of two versions of a file (three lines of context),
/// both headers naming `name`; empty when nothing changed.
pub fn unified_diff(name: &str, old: &str, new: &str) -> String {
    crate::text_diff::unified_diff(name, name, old, new)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edits_apply_in_order_and_keep_the_rest() {
        let e = FileEdits {
            edits: vec![(4, 8, "union".into()), (0, 0, "/* x */ ".into())],
            fixes: 2,
        };
        assert_eq!(apply("abc list end", &e), "/* x */ abc union end");
    }

    #[test]
    fn diff_shows_changed_lines_with_context() {
        let old = "a\nb\nc\nd\ne\nf\ng\nh\n";
        let new = "a\nb\nc\nD\ne\nf\ng\nh\n";
        let d = unified_diff("x.ray", old, new);
        assert_eq!(
            d,
            "--- x.ray\n+++ x.ray\n@@ -1,7 +1,7 @@\n a\n b\n c\n-d\n+D\n e\n f\n g\n"
        );
        assert_eq!(unified_diff("x", "same", "same"), "");
    }
}
