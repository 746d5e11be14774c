//! Where each value of a glTF document's JSON is in its text.
//!
//! serde_json (and so gltf-json) keeps no positions, yet a diagnostic must
//! point at the offending value (`meshes[0].primitives[1].indices`), not at
//! the file. This is one pass over the text that records the byte range of
//! every value under its path, written the way gltf-json's
//! [`Path`](gltf::json::Path) writes it (`a.b[2].c`), so a validation
//! error's path finds its place directly. It is built only when a
//! diagnostic needs a place (a well-formed file never pays for it).
//!
//! Crates with spanned JSON values exist (`json-spanned-value`), but they
//! deserialize into their own tree; gltf-json wants its own structs from
//! serde_json, so the document would be parsed twice into two trees. A
//! scanner that only records ranges is smaller and needs no tree.

use std::collections::HashMap;

/// Longest label put on a string value (a data URI can be megabytes).
const MAX_SPAN: u32 = 80;

/// JSON path → byte range `(start, end)` of its value.
pub struct JsonSpans {
    map: HashMap<String, (u32, u32)>,
}

impl JsonSpans {
    /// Scans `text`. A malformed document gives the places up to the
    /// first error.
    pub fn build(text: &str) -> JsonSpans {
        let mut s = Scanner {
            b: text.as_bytes(),
            i: 0,
            path: String::new(),
            map: HashMap::new(),
        };
        s.ws();
        s.value(0);
        JsonSpans { map: s.map }
    }

    /// The range of the value at `path` (gltf-json's form: `a.b[2]`,
    /// map keys as `["KEY"]`, a trailing ` = "value"` ignored), or of the
    /// closest enclosing value the text has (a missing field → its
    /// object).
    pub fn find(&self, path: &str) -> Option<(u32, u32)> {
        let mut p = normalize(path);
        loop {
            if let Some(&r) = self.map.get(&p) {
                return Some(r);
            }
            let cut = p.rfind(['.', '['])?;
            p.truncate(cut);
        }
    }
}

/// gltf-json's path written as the scanner's keys: `["KEY"]` → `.KEY`,
/// without a ` = "value"` suffix.
fn normalize(path: &str) -> String {
    let path = match path.find(" = ") {
        Some(i) => &path[..i],
        None => path,
    };
    let mut out = String::with_capacity(path.len());
    let mut rest = path;
    while let Some(i) = rest.find("[\"") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        match after.find("\"]") {
            Some(j) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(&after[..j]);
                rest = &after[j + 2..];
            }
            None => {
                rest = &rest[i..];
                break;
            }
        }
    }
    out.push_str(rest);
    out
}

struct Scanner<'a> {
    b: &'a [u8],
    i: usize,
    path: String,
    map: HashMap<String, (u32, u32)>,
}

impl Scanner<'_> {
    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    /// One value at `self.i`, recorded under the current path. False on a
    /// syntax error (the scan stops there).
    fn value(&mut self, depth: usize) -> bool {
        if depth > 512 {
            return false;
        }
        let start = self.i;
        let ok = match self.peek() {
            Some(b'{') => self.object(depth),
            Some(b'[') => self.array(depth),
            Some(b'"') => self.string().is_some(),
            Some(_) => {
                while self.i < self.b.len()
                    && !matches!(
                        self.b[self.i],
                        b',' | b']' | b'}' | b' ' | b'\t' | b'\n' | b'\r'
                    )
                {
                    self.i += 1;
                }
                self.i > start
            }
            None => false,
        };
        // Objects and arrays are marked by their opening bracket (a label
        // over a whole mesh would cover the file); long strings by their
        // start.
        let end = match self.b.get(start) {
            Some(b'{' | b'[') => start + 1,
            _ => self.i,
        };
        let end = (end as u32).min(start as u32 + MAX_SPAN);
        self.map.insert(self.path.clone(), (start as u32, end));
        ok
    }

    /// A string at `self.i` (on its quote); returns its raw contents.
    fn string(&mut self) -> Option<&str> {
        let from = self.i + 1;
        self.i += 1;
        while self.i < self.b.len() {
            match self.b[self.i] {
                b'"' => {
                    let raw = std::str::from_utf8(&self.b[from..self.i]).ok();
                    self.i += 1;
                    return raw;
                }
                b'\\' => self.i += 2,
                _ => self.i += 1,
            }
        }
        None
    }

    fn object(&mut self, depth: usize) -> bool {
        self.i += 1;
        self.ws();
        if self.peek() == Some(b'}') {
            self.i += 1;
            return true;
        }
        loop {
            self.ws();
            if self.peek() != Some(b'"') {
                return false;
            }
            let Some(key) = self.string().map(str::to_owned) else {
                return false;
            };
            self.ws();
            if self.peek() != Some(b':') {
                return false;
            }
            self.i += 1;
            self.ws();
            let len = self.path.len();
            if !self.path.is_empty() {
                self.path.push('.');
            }
            self.path.push_str(&key);
            let ok = self.value(depth + 1);
            self.path.truncate(len);
            if !ok {
                return false;
            }
            self.ws();
            match self.peek() {
                Some(b',') => self.i += 1,
                Some(b'}') => {
                    self.i += 1;
                    return true;
                }
                _ => return false,
            }
        }
    }

    fn array(&mut self, depth: usize) -> bool {
        self.i += 1;
        self.ws();
        if self.peek() == Some(b']') {
            self.i += 1;
            return true;
        }
        let mut k = 0usize;
        loop {
            self.ws();
            let len = self.path.len();
            self.path.push('[');
            self.path.push_str(&k.to_string());
            self.path.push(']');
            let ok = self.value(depth + 1);
            self.path.truncate(len);
            if !ok {
                return false;
            }
            k += 1;
            self.ws();
            match self.peek() {
                Some(b',') => self.i += 1,
                Some(b']') => {
                    self.i += 1;
                    return true;
                }
                _ => return false,
            }
        }
    }
}

/// The byte offset of serde_json's 1-based `line` and `column` (a column
/// counts bytes; 0 means the line's start) in `text`.
pub fn offset_of(text: &str, line: usize, column: usize) -> u32 {
    let mut start = 0usize;
    for _ in 1..line.max(1) {
        match text[start..].find('\n') {
            Some(i) => start += i + 1,
            None => break,
        }
    }
    let line_len = text[start..].find('\n').unwrap_or(text.len() - start);
    let mut at = start + column.saturating_sub(1).min(line_len);
    while at > 0 && !text.is_char_boundary(at) {
        at -= 1;
    }
    at as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_find_their_values() {
        let text = "{\n  \"meshes\": [ { \"primitives\": [ { \"attributes\": { \"POSITION\": 0 },\n    \"mode\": 9 } ] } ],\n  \"asset\": {\"version\": \"2.0\"}\n}";
        let s = JsonSpans::build(text);
        let at = |p: &str| {
            let (a, b) = s.find(p).expect(p);
            &text[a as usize..b as usize]
        };
        assert_eq!(at("meshes[0].primitives[0].mode"), "9");
        assert_eq!(at("meshes[0].primitives[0].attributes[\"POSITION\"]"), "0");
        assert_eq!(at("asset.version"), "\"2.0\"");
        assert_eq!(at("asset.version = \"2.0\""), "\"2.0\"");
        // A missing field: its object.
        assert_eq!(at("meshes[0].primitives[0].indices"), "{");
        assert_eq!(at("meshes[0]"), "{");
    }

    #[test]
    fn line_and_column_become_offsets() {
        let text = "ab\ncdé\nf";
        assert_eq!(offset_of(text, 1, 1), 0);
        assert_eq!(offset_of(text, 2, 2), 4);
        assert_eq!(offset_of(text, 3, 0), 8);
        assert_eq!(offset_of(text, 9, 9), 9);
    }
}
