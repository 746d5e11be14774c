//! Which files a run of `check` or `lint` reads, and in what order: the
//! command-line paths with folders expanded to their `*.ray` files
//! ([`expand_paths`]), and a [`Schedule`] that reads an included file
//! through its includer.

use std::io;
use std::path::{Path, PathBuf};

use rayshade::diagnostic::{codes, Diagnostic, Severity};
use rayshade::span::SourceMap;

/// One path to check, or why a command-line path gave none.
pub(super) enum Input {
    File(PathBuf),
    Failed(Diagnostic),
}

/// What to do about an I/O error.
pub(super) fn io_help(e: &io::Error) -> &'static str {
    match e.kind() {
        io::ErrorKind::NotFound => "check the path; it is relative to the current directory",
        io::ErrorKind::PermissionDenied => "check the file's permissions",
        _ => "check that the path names a readable file",
    }
}

/// The files of a run in the order they are read. A file that another
/// file of the run `#include`s (the examples' `*.def.ray`, which only
/// define objects) is checked through its includer, whose diagnostics
/// cover it: it is put after the others, and left out if a unit read
/// before it included it. Which files are included is first guessed from
/// the `#include` lines (so that an includer sorted after its include file
/// still comes first), then taken from what the units really included.
pub(super) struct Schedule {
    queue: std::collections::VecDeque<Input>,
    /// Files some other file of the run names in an `#include` line, with
    /// their canonical paths.
    deferred: std::collections::VecDeque<(PathBuf, PathBuf)>,
    /// Canonical paths of the files the units read so far included.
    included: std::collections::HashSet<PathBuf>,
    /// Files of the run left out because a unit included them.
    pub(super) through_includer: usize,
}

impl Schedule {
    pub(super) fn new(inputs: Vec<Input>, include_dirs: &[PathBuf]) -> Schedule {
        let canonical = |p: &Path| std::fs::canonicalize(p).ok();
        // Each file's canonical path, looked up once.
        let inputs: Vec<(Input, Option<PathBuf>)> = inputs
            .into_iter()
            .map(|i| {
                let c = match &i {
                    Input::File(p) => canonical(p),
                    Input::Failed(_) => None,
                };
                (i, c)
            })
            .collect();
        let files: std::collections::HashSet<&PathBuf> =
            inputs.iter().filter_map(|(_, c)| c.as_ref()).collect();
        let mut named: std::collections::HashSet<PathBuf> = std::collections::HashSet::new();
        if files.len() > 1 {
            for (input, own) in &inputs {
                let Input::File(p) = input else { continue };
                let Ok(bytes) = std::fs::read(p) else {
                    continue;
                };
                let dir = p.parent().unwrap_or(Path::new(""));
                for name in include_names(&bytes) {
                    let name = Path::new(&name);
                    let found = std::iter::once(dir.join(name))
                        .chain(include_dirs.iter().map(|d| d.join(name)))
                        .filter_map(|c| canonical(&c))
                        .find(|c| files.contains(c));
                    if let Some(c) = found.filter(|c| Some(c) != own.as_ref()) {
                        named.insert(c);
                    }
                }
            }
        }
        let mut queue = std::collections::VecDeque::new();
        let mut deferred = std::collections::VecDeque::new();
        for (input, c) in inputs {
            match input {
                Input::File(p) => match c.filter(|c| named.contains(c)) {
                    Some(c) => deferred.push_back((p, c)),
                    None => queue.push_back(Input::File(p)),
                },
                other => queue.push_back(other),
            }
        }
        Schedule {
            queue,
            deferred,
            included: std::collections::HashSet::new(),
            through_includer: 0,
        }
    }

    /// The next file to read, or a path that gave none.
    pub(super) fn next(&mut self) -> Option<Input> {
        if let Some(i) = self.queue.pop_front() {
            return Some(i);
        }
        while let Some((p, c)) = self.deferred.pop_front() {
            if self.included.contains(&c) {
                self.through_includer += 1;
            } else {
                return Some(Input::File(p));
            }
        }
        None
    }

    /// Notes the files a unit that was read includes.
    pub(super) fn read(&mut self, map: &SourceMap) {
        for f in map.files.iter().skip(1) {
            if let Ok(c) = std::fs::canonicalize(&f.path) {
                self.included.insert(c);
            }
        }
    }
}

/// The file names of a text's `#include "…"` and `#include <…>` lines.
fn include_names(text: &[u8]) -> Vec<String> {
    let is_blank = |b: &u8| matches!(b, b' ' | b'\t');
    let skip_blanks = |s: &'_ [u8]| -> usize { s.iter().take_while(|b| is_blank(b)).count() };
    let mut out = Vec::new();
    for hash in memchr::memchr_iter(b'#', text) {
        let line_start = memchr::memrchr(b'\n', &text[..hash]).map_or(0, |k| k + 1);
        if !text[line_start..hash].iter().all(is_blank) {
            continue;
        }
        let rest = &text[hash + 1..];
        let Some(rest) = rest[skip_blanks(rest)..].strip_prefix(b"include") else {
            continue;
        };
        let rest = &rest[skip_blanks(rest)..];
        let close = match rest.first() {
            Some(b'"') => b'"',
            Some(b'<') => b'>',
            _ => continue,
        };
        let name = &rest[1..];
        if let Some(end) = name.iter().position(|&b| b == close || b == b'\n') {
            if name[end] == close {
                out.push(String::from_utf8_lossy(&name[..end]).into_owned());
            }
        }
    }
    out
}

/// The files to check, in command-line order; folders expand to their
/// `*.ray` files, recursively, sorted by path.
pub(super) fn expand_paths(paths: &[PathBuf]) -> Vec<Input> {
    let mut inputs = Vec::new();
    for path in paths {
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => {
                let mut found = Vec::new();
                let mut failures = Vec::new();
                collect_ray_files(path, &mut found, &mut failures, 0);
                found.sort();
                if found.is_empty() && failures.is_empty() {
                    inputs.push(Input::Failed(
                        Diagnostic::new(
                            codes::IO_ERROR,
                            format!("no `.ray` files in folder `{}`", path.display()),
                        )
                        .with_severity(Severity::Warning)
                        .with_help("name the scene files, or a folder that holds some"),
                    ));
                }
                inputs.extend(found.into_iter().map(Input::File));
                inputs.extend(failures.into_iter().map(Input::Failed));
            }
            // A file, or a path that cannot be read: `load_scene` says why
            // (RS090), and it counts as a file checked.
            _ => inputs.push(Input::File(path.clone())),
        }
    }
    inputs
}

/// Collects `*.ray` files under `dir`. Symbolic links to folders are not
/// followed (no cycles); links to files are.
fn collect_ray_files(
    dir: &Path,
    found: &mut Vec<PathBuf>,
    failures: &mut Vec<Diagnostic>,
    depth: usize,
) {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            failures.push(
                Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot read folder `{}`: {e}", dir.display()),
                )
                .with_help(io_help(&e)),
            );
            return;
        }
    };
    for entry in entries {
        let entry = match entry {
            Ok(e) => e,
            Err(e) => {
                failures.push(Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot read folder `{}`: {e}", dir.display()),
                ));
                continue;
            }
        };
        let path = entry.path();
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        if kind.is_dir() {
            // Deep enough for any real tree, and a guard against odd mounts.
            if depth < 64 {
                collect_ray_files(&path, found, failures, depth + 1);
            }
        } else if path.extension().is_some_and(|e| e == "ray") && (kind.is_file() || path.is_file())
        {
            found.push(path);
        }
    }
}
