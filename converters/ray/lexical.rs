//! How values are spelled so that the reference lexer reads them back
//! exactly (LANGUAGE.md §2.4–2.6).

use crate::syntax::token::Keyword;

/// The shortest spelling of a finite number that the reference reads back
/// to the same `f64`: C `atof` is correctly rounded, and so is Rust's
/// shortest round-trip formatting, so either of Rust's two forms (plain
/// digits or `d.dddde±x`) parses back exactly. The shorter one is used
/// (plain digits on a tie): `0.1`, `1e-7`, `1e300`, `-0`.
///
/// Non-finite values have no spelling; the caller reports them.
pub fn number(v: f64) -> String {
    let plain = format!("{v}");
    let sci = format!("{v:e}");
    if sci.len() + 2 < plain.len() {
        sci
    } else {
        plain
    }
}

/// An integer count (`screen`, `sample`, `octaves`, …).
pub fn integer(v: i32) -> String {
    v.to_string()
}

/// Whether `s` lexes as one word (LANGUAGE.md §2.5): a letter, then
/// letters, digits, `.`, `_`, `-`.
pub fn is_word(s: &str) -> bool {
    let mut bytes = s.bytes();
    match bytes.next() {
        Some(b) if b.is_ascii_alphabetic() => {}
        _ => return false,
    }
    bytes.all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
}

/// Whether `s` can be written as a name: one word that is not a keyword.
pub fn is_name(s: &str) -> bool {
    is_word(s) && Keyword::from_word(s.as_bytes()).is_none()
}

/// Whether `s` lexes as one file-name token: a word, or a path
/// `[/][/]{(.|..|word)/}word` (LANGUAGE.md §2.6).
pub fn is_file_name(s: &str) -> bool {
    if is_word(s) {
        return Keyword::from_word(s.as_bytes()).is_none();
    }
    let rest = s.strip_prefix('/').unwrap_or(s);
    let rest = rest.strip_prefix('/').unwrap_or(rest);
    let parts: Vec<&str> = rest.split('/').collect();
    let Some((last, dirs)) = parts.split_last() else {
        return false;
    };
    is_word(last) && dirs.iter().all(|d| *d == "." || *d == ".." || is_word(d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::lexer::parse_number;

    #[test]
    fn numbers_are_short_and_exact() {
        for (v, s) in [
            (0.1, "0.1"),
            (1e-7, "1e-7"),
            (1e300, "1e300"),
            (-0.0, "-0"),
            (42.0, "42"),
            (1.5, "1.5"),
            (123456789.0, "123456789"),
            (1e21, "1e21"),
            (0.000123, "0.000123"),
            (0.002, "0.002"),
            (0.00001, "1e-5"),
        ] {
            assert_eq!(number(v), s);
        }
        for v in [
            0.1,
            1.0 / 3.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            2.5e-3,
            3.141_592_5,
            123.456e10,
        ] {
            let s = number(v);
            assert_eq!(parse_number(&s).to_bits(), v.to_bits(), "{s}");
        }
    }

    #[test]
    fn words_and_paths() {
        assert!(is_name("red"));
        assert!(is_name("x-1"));
        assert!(is_name("planet.map"));
        assert!(!is_name("sphere"));
        assert!(!is_name("_a"));
        assert!(!is_name("3d"));
        assert!(!is_name("a b"));
        assert!(is_file_name("../maps/x.hf"));
        assert!(is_file_name("/usr/img/mandrill.rle"));
        assert!(is_file_name("./planet.map"));
        assert!(!is_file_name("maps/3d.map"));
        assert!(!is_file_name("my file.map"));
        // What the writer makes of a name is one (src/names.rs).
        for raw in ["my mesh", "3d", "sphere", "time", "", "été"] {
            let clean = crate::names::clean_name(raw, crate::names::NameTarget::Ray);
            assert!(is_name(&clean), "{raw} -> {clean}");
        }
    }
}
