//! Applying fixes: text edits on the original files.
//!
//! A [`Fix`] is a set of [`Edit`]s that belong together; fixes are applied
//! whole or not at all. Within one pass, fixes are taken in file order and
//! one whose edits overlap an edit already taken waits for the next pass
//! (the caller re-lints and asks again, until nothing is left to apply:
//! [`MAX_PASSES`]). Edits replace byte ranges of the files as written, so
//! comments, spacing and line ends around them are kept. [`unified_diff`]
//! shows the result without writing it.

use std::collections::BTreeMap;
use std::path::PathBuf;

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

/// A unified diff of two versions of a file (three lines of context).
pub fn unified_diff(name: &str, old: &str, new: &str) -> String {
    if old == new {
        return String::new();
    }
    let a: Vec<&str> = old.split_inclusive('\n').collect();
    let b: Vec<&str> = new.split_inclusive('\n').collect();
    let ops = diff_lines(&a, &b);
    let mut out = format!("--- {name}\n+++ {name}\n");
    // Group the operations into hunks with context.
    const CONTEXT: usize = 3;
    let changed: Vec<usize> = ops
        .iter()
        .enumerate()
        .filter(|(_, o)| !matches!(o, Op::Same(..)))
        .map(|(i, _)| i)
        .collect();
    let mut k = 0;
    while k < changed.len() {
        let start = changed[k].saturating_sub(CONTEXT);
        let mut end = changed[k] + 1;
        while k + 1 < changed.len() && changed[k + 1] <= end + 2 * CONTEXT {
            k += 1;
            end = changed[k] + 1;
        }
        let end = (end + CONTEXT).min(ops.len());
        let (mut a0, mut b0) = (0usize, 0usize);
        for o in &ops[..start] {
            match o {
                Op::Same(..) => {
                    a0 += 1;
                    b0 += 1;
                }
                Op::Del(_) => a0 += 1,
                Op::Add(_) => b0 += 1,
            }
        }
        let (mut na, mut nb) = (0, 0);
        let mut body = String::new();
        for o in &ops[start..end] {
            let (mark, line) = match o {
                Op::Same(i) => {
                    na += 1;
                    nb += 1;
                    (' ', a[*i])
                }
                Op::Del(i) => {
                    na += 1;
                    ('-', a[*i])
                }
                Op::Add(j) => {
                    nb += 1;
                    ('+', b[*j])
                }
            };
            body.push(mark);
            body.push_str(line);
            if !line.ends_with('\n') {
                body.push_str("\n\\ No newline at end of file\n");
            }
        }
        out.push_str(&format!(
            "@@ -{},{na} +{},{nb} @@\n",
            if na == 0 { a0 } else { a0 + 1 },
            if nb == 0 { b0 } else { b0 + 1 }
        ));
        out.push_str(&body);
        k += 1;
    }
    out
}

#[derive(Debug)]
enum Op {
    Same(usize),
    Del(usize),
    Add(usize),
}

/// Line diff: common prefix and suffix, then an LCS table on what is left
/// (fixes change a few lines; a huge middle falls back to delete + add).
fn diff_lines(a: &[&str], b: &[&str]) -> Vec<Op> {
    let mut pre = 0;
    while pre < a.len() && pre < b.len() && a[pre] == b[pre] {
        pre += 1;
    }
    let mut suf = 0;
    while suf < a.len() - pre && suf < b.len() - pre && a[a.len() - 1 - suf] == b[b.len() - 1 - suf]
    {
        suf += 1;
    }
    let (ma, mb) = (&a[pre..a.len() - suf], &b[pre..b.len() - suf]);
    let mut ops: Vec<Op> = (0..pre).map(Op::Same).collect();
    if ma.len() * mb.len() <= 4_000_000 {
        let (n, m) = (ma.len(), mb.len());
        let mut t = vec![0u32; (n + 1) * (m + 1)];
        for i in (0..n).rev() {
            for j in (0..m).rev() {
                t[i * (m + 1) + j] = if ma[i] == mb[j] {
                    t[(i + 1) * (m + 1) + j + 1] + 1
                } else {
                    t[(i + 1) * (m + 1) + j].max(t[i * (m + 1) + j + 1])
                };
            }
        }
        let (mut i, mut j) = (0, 0);
        while i < n || j < m {
            if i < n && j < m && ma[i] == mb[j] {
                ops.push(Op::Same(pre + i));
                i += 1;
                j += 1;
            } else if i < n && (j == m || t[(i + 1) * (m + 1) + j] >= t[i * (m + 1) + j + 1]) {
                ops.push(Op::Del(pre + i));
                i += 1;
            } else {
                ops.push(Op::Add(pre + j));
                j += 1;
            }
        }
    } else {
        ops.extend((0..ma.len()).map(|i| Op::Del(pre + i)));
        ops.extend((0..mb.len()).map(|j| Op::Add(pre + j)));
    }
    for k in 0..suf {
        ops.push(Op::Same(a.len() - suf + k));
    }
    ops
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
