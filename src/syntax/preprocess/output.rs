//! The output text of a unit, built without copying while it is still the
//! main file's own text.

use crate::span::SharedText;

use super::lex::is_blank;

/// The text being written. As long as everything written is the main file
/// from its start, in order, nothing is copied (`mirror`); the first
/// different write copies that prefix once.
pub(super) struct Output {
    text: String,
    mirror: Option<SharedText>,
    mirrored: usize,
}

impl Output {
    pub fn new(main: SharedText) -> Output {
        Output {
            text: String::new(),
            mirror: Some(main),
            mirrored: 0,
        }
    }

    pub fn len(&self) -> usize {
        match self.mirror {
            Some(_) => self.mirrored,
            None => self.text.len(),
        }
    }

    pub fn last(&self) -> Option<u8> {
        match &self.mirror {
            Some(m) => self
                .mirrored
                .checked_sub(1)
                .and_then(|i| m.as_bytes().get(i).copied()),
            None => self.text.as_bytes().last().copied(),
        }
    }

    /// Nothing written yet, or the last byte is white space.
    pub fn at_blank(&self) -> bool {
        self.last().map_or(true, |c| is_blank(c) || c == b'\n')
    }

    fn materialize(&mut self) {
        if let Some(m) = self.mirror.take() {
            self.text.reserve(m.len() + m.len() / 16);
            self.text.push_str(m.get(..self.mirrored).unwrap_or(""));
        }
    }

    /// Writes `s`, which is the main file's text at `from` when `main`.
    pub fn push_file_text(&mut self, main: bool, from: usize, s: &str) {
        if main && self.mirror.is_some() && from == self.mirrored {
            self.mirrored += s.len();
            return;
        }
        self.push_str(s);
    }

    pub fn push_str(&mut self, s: &str) {
        self.materialize();
        self.text.push_str(s);
    }

    pub fn push(&mut self, c: char) {
        self.materialize();
        self.text.push(c);
    }

    pub fn truncate(&mut self, len: usize) {
        match self.mirror {
            Some(_) => self.mirrored = self.mirrored.min(len),
            None => self.text.truncate(len),
        }
    }

    /// The finished text: the main file's own `Arc` when it is all of it.
    pub fn finish(self) -> SharedText {
        match self.mirror {
            Some(m) if self.mirrored == m.len() => m,
            Some(m) => SharedText::from(m.get(..self.mirrored).unwrap_or("")),
            None => SharedText::from(self.text),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirrors_until_something_else_is_written() {
        let main = SharedText::from("abcdef");
        let mut o = Output::new(main.clone());
        o.push_file_text(true, 0, "abc");
        o.push_file_text(true, 3, "def");
        assert_eq!(o.last(), Some(b'f'));
        assert!(SharedText::ptr_eq(&o.finish(), &main));
        let mut o = Output::new(main.clone());
        o.push_file_text(true, 0, "ab");
        o.push_file_text(true, 3, "de");
        o.push(' ');
        assert_eq!(&*o.finish(), "abde ");
        let mut o = Output::new(main);
        o.push_file_text(true, 0, "abc");
        o.truncate(1);
        assert_eq!(&*o.finish(), "a");
    }
}
