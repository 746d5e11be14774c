//! The documents the client has open, and the conversions between LSP
//! positions (lines and UTF-16 columns) and byte offsets.
//!
//! Documents are keyed by their normalised path (see [`normal_path`]),
//! the same key the preprocessor's file paths are turned into, so that an
//! `#include` of an open file reads the editor's text, not the disk's.

use std::collections::{BTreeMap, HashMap};
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

use lsp_types::{Position, Range, TextDocumentContentChangeEvent, Url};

use crate::span::SourceFile;
use crate::syntax::preprocess::FileLoader;

/// One open document: its text as the editor has it and its version.
#[derive(Clone, Debug)]
pub struct Document {
    pub uri: Url,
    pub text: Arc<String>,
    pub version: i32,
}

/// Every open document.
#[derive(Default)]
pub struct Documents {
    open: HashMap<PathBuf, Document>,
}

impl Documents {
    pub fn open(&mut self, path: PathBuf, uri: Url, text: String, version: i32) {
        let text = Arc::new(text);
        self.open.insert(path, Document { uri, text, version });
    }

    pub fn close(&mut self, path: &Path) {
        self.open.remove(path);
    }

    pub fn get(&self, path: &Path) -> Option<&Document> {
        self.open.get(path)
    }

    /// Applies the client's changes in order (ranges for incremental
    /// sync, whole texts for full sync). Returns false for an unknown
    /// document.
    pub fn change(
        &mut self,
        path: &Path,
        version: i32,
        changes: Vec<TextDocumentContentChangeEvent>,
    ) -> bool {
        let Some(doc) = self.open.get_mut(path) else {
            return false;
        };
        let text = Arc::make_mut(&mut doc.text);
        for change in changes {
            match change.range {
                None => *text = change.text,
                Some(range) => {
                    let start = offset_at(text, range.start);
                    let end = offset_at(text, range.end).max(start);
                    text.replace_range(start..end, &change.text);
                }
            }
        }
        doc.version = version;
        true
    }

    /// The paths of the open documents, sorted (a fixed order of work).
    pub fn paths(&self) -> Vec<PathBuf> {
        let mut paths: Vec<PathBuf> = self.open.keys().cloned().collect();
        paths.sort();
        paths
    }

    /// What an analysis reads: the open texts, shared (no copy).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            disk: Mutex::default(),
            texts: self
                .open
                .iter()
                .map(|(p, d)| (p.clone(), (d.text.clone(), d.version)))
                .collect(),
        }
    }
}

/// The open documents' texts at one moment, for a thread to read scenes
/// from: open files from memory, every other file from disk, each of
/// those noted with its [`DiskState`] as it was just before it was read.
#[derive(Default)]
pub struct Snapshot {
    pub texts: HashMap<PathBuf, (Arc<String>, i32)>,
    disk: Mutex<BTreeMap<PathBuf, DiskState>>,
}

/// What tells a file on disk changed: its length and modification time
/// (`None` when it cannot be read).
pub type DiskState = Option<(u64, SystemTime)>;

/// The [`DiskState`] of `path` now.
pub fn disk_state(path: &Path) -> DiskState {
    let meta = std::fs::metadata(path).ok()?;
    Some((meta.len(), meta.modified().ok()?))
}

impl Snapshot {
    pub fn version(&self, path: &Path) -> Option<i32> {
        self.texts.get(path).map(|(_, v)| *v)
    }

    /// The files read from disk so far, each with its state before it was
    /// read (a change after that is seen as a change).
    pub fn disk_read(&self) -> BTreeMap<PathBuf, DiskState> {
        self.disk.lock().map(|d| d.clone()).unwrap_or_default()
    }
}

impl FileLoader for Snapshot {
    fn load(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        let key = normal_path(path);
        if let Some((text, _)) = self.texts.get(&key) {
            return crate::huge_pages::copy_of(text.as_bytes());
        }
        let state = disk_state(path);
        if let Ok(mut disk) = self.disk.lock() {
            disk.insert(key, state);
        }
        crate::huge_pages::read_file(path)
    }
}

/// The key of a file: its canonical path when it exists, else the
/// absolute path with `.` and `..` taken out (a new, unsaved file).
pub fn normal_path(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The path of a `file:` URI, normalised; `None` for other schemes.
pub fn path_of(uri: &Url) -> Option<PathBuf> {
    uri.to_file_path().ok().map(|p| normal_path(&p))
}

/// The `file:` URI of a path.
pub fn uri_of(path: &Path) -> Option<Url> {
    Url::from_file_path(normal_path(path)).ok()
}

/// The byte offset of an LSP position (UTF-16 column) in `text`; past the
/// end of a line is its end, past the last line the end of the text.
pub fn offset_at(text: &str, position: Position) -> usize {
    let mut line_start = 0usize;
    for _ in 0..position.line {
        match memchr::memchr(b'\n', &text.as_bytes()[line_start..]) {
            Some(i) => line_start += i + 1,
            None => return text.len(),
        }
    }
    let line_end = memchr::memchr(b'\n', &text.as_bytes()[line_start..])
        .map_or(text.len(), |i| line_start + i);
    let mut units = 0u32;
    for (i, c) in text[line_start..line_end].char_indices() {
        if units >= position.character {
            return line_start + i;
        }
        units += c.len_utf16() as u32;
    }
    line_end
}

/// The LSP position of a byte offset of `text`, given its line starts.
pub fn position_in(text: &str, line_starts: &[u32], offset: u32) -> Position {
    let offset = (offset as usize).min(text.len());
    let line = match line_starts.binary_search(&(offset as u32)) {
        Ok(i) => i,
        Err(i) => i.saturating_sub(1),
    };
    let start = line_starts.get(line).map_or(0, |&s| s as usize).min(offset);
    let mut end = offset;
    while end > start && !text.is_char_boundary(end) {
        end -= 1;
    }
    let character = text[start..end].chars().map(char::len_utf16).sum::<usize>() as u32;
    Position::new(line as u32, character)
}

/// The LSP range of a byte range of a source file.
pub fn file_range(file: &SourceFile, start: u32, end: u32) -> Range {
    text_range(file.text.as_str(), file.line_starts(), start, end)
}

/// The byte offsets of the line starts of a text.
pub fn line_starts(text: &str) -> Vec<u32> {
    let mut starts = vec![0u32];
    starts.extend(memchr::memchr_iter(b'\n', text.as_bytes()).map(|i| i as u32 + 1));
    starts
}

/// The LSP range of a byte range of a text.
pub fn text_range(text: &str, starts: &[u32], start: u32, end: u32) -> Range {
    Range::new(
        position_in(text, starts, start),
        position_in(text, starts, end.max(start)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_count_utf16_units() {
        let text = "ab\n\u{e9}\u{1F600}x\n";
        let starts = line_starts(text);
        // `x` is after é (1 unit, 2 bytes) and 😀 (2 units, 4 bytes).
        let x = text.find('x').unwrap() as u32;
        assert_eq!(position_in(text, &starts, x), Position::new(1, 3));
        assert_eq!(offset_at(text, Position::new(1, 3)), x as usize);
        assert_eq!(offset_at(text, Position::new(0, 99)), 2);
        assert_eq!(offset_at(text, Position::new(9, 0)), text.len());
    }

    #[test]
    fn incremental_changes_apply_in_order() {
        let mut docs = Documents::default();
        let path = PathBuf::from("/nowhere/a.ray");
        let uri = Url::parse("file:///nowhere/a.ray").unwrap();
        docs.open(path.clone(), uri, "sphere 1 0 0 0\n".into(), 1);
        let change = |l0, c0, l1, c1, t: &str| TextDocumentContentChangeEvent {
            range: Some(Range::new(Position::new(l0, c0), Position::new(l1, c1))),
            range_length: None,
            text: t.into(),
        };
        assert!(docs.change(
            &path,
            2,
            vec![
                change(0, 7, 0, 8, "2"),
                change(1, 0, 1, 0, "box 0 0 0 1 1 1\n")
            ]
        ));
        let doc = docs.get(&path).unwrap();
        assert_eq!(doc.text.as_str(), "sphere 2 0 0 0\nbox 0 0 0 1 1 1\n");
        assert_eq!(doc.version, 2);
    }
}
