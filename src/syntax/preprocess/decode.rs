//! Turning a file's bytes into text: UTF-8, else Latin-1, and binary
//! detection.

use crate::limits::MAX_FILE_LEN;
use crate::span::SharedText;

/// How much of the start of a file is inspected for binary content.
const SNIFF_LEN: usize = 8 * 1024;

/// A decoded file.
#[derive(Clone, Debug)]
pub(super) struct Decoded {
    pub text: SharedText,
    pub problem: Option<DecodeProblem>,
}

/// Why the text is not simply the file's bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum DecodeProblem {
    /// Not UTF-8: read as Latin-1. The offset (in the decoded text) of the
    /// first byte that is not valid UTF-8.
    Latin1 { at: usize },
    /// Binary content (a NUL byte or mostly control characters): the text is
    /// empty. The offset of the first suspicious byte in the file.
    Binary { at: usize },
    /// Too large to be addressed; the text is empty.
    TooLarge { len: usize },
}

/// Decodes a file's bytes.
pub(super) fn decode(bytes: Vec<u8>) -> Decoded {
    if bytes.len() > MAX_FILE_LEN {
        return Decoded {
            text: SharedText::default(),
            problem: Some(DecodeProblem::TooLarge { len: bytes.len() }),
        };
    }
    if let Some(at) = binary_at(&bytes) {
        return Decoded {
            text: SharedText::default(),
            problem: Some(DecodeProblem::Binary { at }),
        };
    }
    match String::from_utf8(bytes) {
        Ok(s) => Decoded {
            text: SharedText::from(s),
            problem: None,
        },
        Err(e) => {
            let valid = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            // Every byte becomes the character with that code: lossless, and
            // what a Latin-1 file means. Offsets grow where a byte >= 0x80
            // becomes two UTF-8 bytes.
            let at = bytes
                .get(..valid)
                .unwrap_or(&[])
                .iter()
                .map(|&b| if b < 0x80 { 1 } else { 2 })
                .sum();
            let text: String = bytes.iter().map(|&b| b as char).collect();
            Decoded {
                text: SharedText::from(text),
                problem: Some(DecodeProblem::Latin1 { at }),
            }
        }
    }
}

/// Where the file looks binary: a NUL byte in the first 8 KiB, or more than
/// a tenth of control characters there (text files have almost none).
fn binary_at(bytes: &[u8]) -> Option<usize> {
    let head = bytes.get(..SNIFF_LEN.min(bytes.len())).unwrap_or(&[]);
    if let Some(at) = memchr::memchr(0, head) {
        return Some(at);
    }
    let is_control = |b: &u8| matches!(*b, 0x01..=0x08 | 0x0e..=0x1a | 0x1c..=0x1f | 0x7f);
    let controls = head.iter().filter(|b| is_control(b)).count();
    if controls * 10 > head.len() && controls > 4 {
        return head.iter().position(is_control);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utf8_latin1_binary() {
        assert_eq!(decode(b"sphere 1".to_vec()).problem, None);
        let d = decode(b"a \xe9t\xe9".to_vec());
        assert_eq!(&*d.text, "a été");
        assert_eq!(d.problem, Some(DecodeProblem::Latin1 { at: 2 }));
        let d = decode(b"ab\0cd".to_vec());
        assert_eq!(&*d.text, "");
        assert_eq!(d.problem, Some(DecodeProblem::Binary { at: 2 }));
        let d = decode(vec![1, 2, 3, 4, 5, 6, b'a']);
        assert!(matches!(d.problem, Some(DecodeProblem::Binary { .. })));
        assert_eq!(decode("é \x1b[0m".as_bytes().to_vec()).problem, None);
    }
}
