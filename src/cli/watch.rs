//! `--watch` of `check`, `lint` and `render`: run, then run again on every
//! change of a scene or of a file it includes, until Ctrl-C.
//!
//! After each run the include set is learnt anew from the front end (the
//! preprocessor's source map of each scene: exactly the files it read), so
//! an `#include` added or removed is followed. The folders of those files
//! are watched, not the files, with the `notify` crate through
//! notify-debouncer-mini: an editor that saves by writing a new file and
//! renaming it over the old one (vim, most IDEs) replaces the watched inode,
//! which a watch on the file itself would lose. Events are debounced, so a
//! save that touches a file several times runs once. Each run ends with one
//! status line on standard error; Ctrl-C ends the watch through
//! [`super::interrupt`], which removes the temporary files of a run in
//! progress (a render's image is written through `safe_write`).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use notify_debouncer_mini::notify::RecursiveMode;
use notify_debouncer_mini::{new_debouncer, DebounceEventResult};
use rayshade::diagnostic::Diagnostics;
use rayshade::syntax::preprocess::{preprocess, FsLoader, PreprocessOptions};

use super::input::is_stdin;
use super::report::eprint_safe;
use super::EXIT_FAILURE;

/// How long a burst of file events is gathered before a run.
const DEBOUNCE: Duration = Duration::from_millis(150);

/// Runs `run` once, then again on every change of the files the scenes
/// `paths` read (scenes and includes; folders of `*.ray` files are
/// expanded as `check` does), until interrupted. `what` names the command
/// in the status lines. Returns only when watching cannot go on.
pub fn watch(
    what: &str,
    paths: &[PathBuf],
    preprocess_options: &PreprocessOptions,
    mut run: impl FnMut() -> u8,
) -> u8 {
    if let Some(p) = paths.iter().find(|p| is_stdin(p)) {
        eprint_safe(&format!(
            "error: --watch cannot watch standard input (`{}`); name the scene file\n",
            p.display()
        ));
        return EXIT_FAILURE;
    }
    super::interrupt::watching(format!("watching {}", names(paths)));
    let mut runs = 0u64;
    loop {
        let status = run();
        runs += 1;
        let files = include_set(paths, preprocess_options);
        // Said once the folders are watched: a change after it is seen.
        let ready = || {
            eprint_safe(&format!(
                "[watch] {what} run {runs}: exit {status}; watching {} file{} (Ctrl-C to stop)\n",
                files.len(),
                if files.len() == 1 { "" } else { "s" },
            ))
        };
        match wait_for_change(&files, ready) {
            Ok(changed) => eprint_safe(&format!("[watch] changed: {}\n", names(&changed))),
            Err(e) => {
                eprint_safe(&format!("error: cannot watch the scene's files: {e}\n"));
                return EXIT_FAILURE;
            }
        }
    }
}

/// The paths, comma-separated, for a status line.
fn names(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The files the scenes read, as absolute paths: each scene and what the
/// preprocessor included (a scene that cannot be read is still watched,
/// so that creating it runs again).
fn include_set(paths: &[PathBuf], options: &PreprocessOptions) -> BTreeSet<PathBuf> {
    let mut files = BTreeSet::new();
    for input in super::paths::expand_paths(paths) {
        let super::paths::Input::File(scene) = input else {
            continue;
        };
        files.insert(absolute(&scene));
        let mut scratch = Diagnostics::new();
        if let Ok(unit) = preprocess(&scene, &FsLoader, options, &mut scratch) {
            for f in &unit.map.files {
                files.insert(absolute(&f.path));
            }
        }
    }
    // A folder named on the command line: a new scene in it runs too.
    for p in paths.iter().filter(|p| p.is_dir()) {
        files.insert(absolute(p));
    }
    files
}

/// `path` made absolute through its folder's canonical path (the file
/// itself may be missing for a moment while an editor replaces it).
fn absolute(path: &Path) -> PathBuf {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
    match path.file_name() {
        Some(name) => dir.join(name),
        None => dir,
    }
}

/// Blocks until one of `files` changes (or, for a folder in the set,
/// something in it); returns the changed files.
fn wait_for_change(
    files: &BTreeSet<PathBuf>,
    ready: impl FnOnce(),
) -> Result<Vec<PathBuf>, String> {
    let (tx, rx) = mpsc::channel::<DebounceEventResult>();
    let mut debouncer = new_debouncer(DEBOUNCE, tx).map_err(|e| e.to_string())?;
    let mut dirs = BTreeSet::new();
    for f in files {
        let dir = if f.is_dir() {
            f.clone()
        } else {
            f.parent()
                .map_or_else(|| PathBuf::from("/"), Path::to_path_buf)
        };
        dirs.insert(dir);
    }
    for d in &dirs {
        debouncer
            .watcher()
            .watch(d, RecursiveMode::NonRecursive)
            .map_err(|e| format!("`{}`: {e}", d.display()))?;
    }
    ready();
    loop {
        let events = match rx.recv() {
            Ok(Ok(events)) => events,
            Ok(Err(e)) => return Err(e.to_string()),
            Err(_) => return Err("the watcher stopped".into()),
        };
        let changed: Vec<PathBuf> = events
            .into_iter()
            .map(|e| e.path)
            .filter(|p| {
                files.contains(p)
                    || files.contains(&absolute(p))
                    || p.parent().is_some_and(|d| files.contains(d))
                        && p.extension().is_some_and(|x| x == "ray")
            })
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        if !changed.is_empty() {
            return Ok(changed);
        }
    }
}
