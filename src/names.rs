//! The one policy for names: "did you mean" suggestions and cleaning a
//! name for a format that cannot hold it as it is.
//!
//! **Suggestions** ([`suggest`], [`suggest_name`]) serve every "did you
//! mean": unknown keywords, components and texture kinds (the parser),
//! undefined surfaces, objects, variables and functions (lowering), lint
//! configuration keys and suppression directives, and the command line's
//! subcommands. The policy:
//! - the distance is the optimal string alignment distance (Levenshtein
//!   with a swap of two neighbours counting as one edit: `rtod` for `rotd`);
//! - case is not a difference of spelling: the words are compared with
//!   ASCII letters folded, and a candidate that differs only in case
//!   (`Sphere` for `sphere`) is the best one there is;
//! - the limit is a third of the word's length in characters, at least 1
//!   and at most 3; the word itself is never suggested;
//! - the closest candidate wins; at equal distance a user's name wins
//!   over a keyword or predefined word ([`suggest_name`]), then the
//!   shorter, then the first in byte order, so that the answer never
//!   depends on the order of a hash map.
//!
//! **Cleaning** ([`clean_name`]) makes a name writable in a target format
//! ([`NameTarget`]): each character the target cannot hold becomes `_`, and
//! the result is made a name of the target (a `.ray` name starts with a
//! letter and is no keyword or predefined word; an OBJ/MTL/STL name is not
//! empty).

use crate::syntax::token::Keyword;

/// The most edits a suggestion may be away.
const MAX_EDITS: usize = 3;

/// Edit distance with adjacent transpositions (optimal string alignment)
/// of the words as written.
pub fn edit_distance(a: &str, b: &str) -> usize {
    bounded_distance(a, b, usize::MAX).unwrap_or(usize::MAX)
}

/// [`edit_distance`], or `None` as soon as it is sure to exceed `max`.
pub fn bounded_distance(a: &str, b: &str, max: usize) -> Option<usize> {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    if a.len().abs_diff(b.len()) > max {
        return None;
    }
    let width = b.len() + 1;
    let mut before: Vec<usize> = vec![0; width];
    let mut prev: Vec<usize> = (0..width).collect();
    let mut cur = vec![0; width];
    for i in 0..a.len() {
        cur[0] = i + 1;
        let mut row_min = cur[0];
        for j in 0..b.len() {
            let mut d = (prev[j] + usize::from(a[i] != b[j]))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
            if i > 0 && j > 0 && a[i] == b[j - 1] && a[i - 1] == b[j] {
                d = d.min(before[j - 1] + 1);
            }
            cur[j + 1] = d;
            row_min = row_min.min(d);
        }
        if row_min > max {
            return None;
        }
        std::mem::swap(&mut before, &mut prev);
        std::mem::swap(&mut prev, &mut cur);
    }
    let d = prev[b.len()];
    (d <= max).then_some(d)
}

/// The closest candidate to `word` under the policy above, if any is
/// close enough.
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    suggest_name(word, candidates, [])
}

/// [`suggest`] over a user's names (surfaces, objects, variables) and the
/// built-in words of the same place (keywords, predefined values): at
/// equal distance the user's name wins.
pub fn suggest_name<'a>(
    word: &str,
    user: impl IntoIterator<Item = &'a str>,
    built_in: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let len = word.chars().count();
    let max = (len / 3).clamp(1, MAX_EDITS);
    let folded = word.to_ascii_lowercase();
    // (distance, built in, length, text): the smallest wins.
    let mut best: Option<(usize, bool, usize, &str)> = None;
    let tagged = user
        .into_iter()
        .map(|c| (c, false))
        .chain(built_in.into_iter().map(|c| (c, true)));
    for (c, built_in) in tagged {
        // Checked before the distance copies both words into vectors: a
        // megabyte-long word must not be copied once per candidate.
        let c_len = c.chars().count();
        if c == word || c_len.abs_diff(len) > max {
            continue;
        }
        let d = if c.eq_ignore_ascii_case(word) {
            0
        } else {
            match bounded_distance(&folded, &c.to_ascii_lowercase(), max) {
                Some(d) => d,
                None => continue,
            }
        };
        let key = (d, built_in, c_len, c);
        if best.map_or(true, |b| key < b) {
            best = Some(key);
        }
    }
    best.map(|(_, _, _, c)| c)
}

/// What a cleaned name must be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NameTarget {
    /// A `.ray` name: a word of letters, digits, `.`, `_`, `-` starting with
    /// a letter (LANGUAGE.md §2.5), no keyword, no predefined value or
    /// function. Other characters become `_`, a leading non-letter gets an
    /// `n` in front, a keyword or predefined word a `_` after it.
    Ray,
    /// A name in an OBJ, MTL or STL statement: no white space or control
    /// characters (they become `_`), not empty (`unnamed`).
    Statement,
}

/// The predefined values of the expression language (LANGUAGE.md §4.3).
pub const PREDEFINED_VALUES: [&str; 5] = ["pi", "dtor", "rtod", "time", "frame"];
/// Its predefined functions.
pub const PREDEFINED_FUNCTIONS: [&str; 9] = [
    "sin", "cos", "tan", "asin", "acos", "atan", "sqrt", "hypot", "linear",
];

/// Whether `word` is a predefined value or function: a word that cannot
/// name a `.ray` variable (and means that inside parentheses).
pub fn is_predefined(word: &str) -> bool {
    PREDEFINED_VALUES.contains(&word) || PREDEFINED_FUNCTIONS.contains(&word)
}

impl NameTarget {
    /// Whether the target's names can hold `c`.
    pub fn keeps(self, c: char) -> bool {
        match self {
            NameTarget::Ray => c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'),
            NameTarget::Statement => !c.is_whitespace() && !c.is_control(),
        }
    }
}

/// `name` made a name of `target` (see [`NameTarget`]); a name that is one
/// already comes back as it is.
pub fn clean_name(name: &str, target: NameTarget) -> String {
    let mut out: String = name
        .chars()
        .map(|c| if target.keeps(c) { c } else { '_' })
        .collect();
    match target {
        NameTarget::Ray => {
            if !out.starts_with(|c: char| c.is_ascii_alphabetic()) {
                out.insert(0, 'n');
            }
            if Keyword::from_word(out.as_bytes()).is_some() || is_predefined(&out) {
                out.push('_');
            }
        }
        NameTarget::Statement => {
            if out.is_empty() {
                out.push_str("unnamed");
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(bounded_distance("kitten", "sitting", 3), Some(3));
        assert_eq!(
            bounded_distance("rotd", "rtod", 2),
            Some(1),
            "a swap is one edit"
        );
        assert_eq!(bounded_distance("abc", "abc", 0), Some(0));
        assert_eq!(bounded_distance("a", "abcdef", 2), None);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn the_policy() {
        // Distance limit: a third of the length, 1 to 3.
        assert_eq!(suggest("rotd", ["pi", "rtod", "dtor"]), Some("rtod"));
        assert_eq!(suggest("txt01", ["txt001", "red"]), Some("txt001"));
        assert_eq!(suggest("zzz", ["red", "blue"]), None);
        assert_eq!(suggest("sphre", ["sphere"]), Some("sphere"));
        assert_eq!(
            suggest("spxxre", ["sphere"]),
            Some("sphere"),
            "two edits of six"
        );
        assert_eq!(suggest("spxxxe", ["sphere"]), None, "three edits of six");
        let long = "abcdefghijklmnopqrstu";
        assert_eq!(
            suggest("abcdefghijklmnopqXXXX", [long]),
            None,
            "at most three"
        );
        assert_eq!(suggest("abcdefghijklmnopqrXXX", [long]), Some(long));
        // Case is no difference of spelling; the word itself is no answer.
        assert_eq!(suggest("Sphere", ["spheres", "sphere"]), Some("sphere"));
        assert_eq!(suggest("SPHRE", ["sphere"]), Some("sphere"));
        assert_eq!(suggest("red", ["red"]), None);
        // Ties: the user's name, then the shorter, then byte order,
        // whatever the candidates' order.
        assert_eq!(suggest_name("tme", ["tame"], ["time"]), Some("tame"));
        assert_eq!(suggest_name("tme", [], ["time", "tame"]), Some("tame"));
        assert_eq!(suggest("ab", ["abcd", "abc"]), Some("abc"));
        assert_eq!(suggest("wod", ["wood", "wad"]), Some("wad"));
        assert_eq!(suggest("wod", ["wad", "wood"]), Some("wad"));
        assert_eq!(suggest("bx", ["bz", "by"]), Some("by"));
        assert_eq!(suggest("bx", ["by", "bz"]), Some("by"));
    }

    #[test]
    fn cleaning() {
        use NameTarget::{Ray, Statement};
        assert_eq!(clean_name("my mesh", Ray), "my_mesh");
        assert_eq!(clean_name("3d", Ray), "n3d");
        assert_eq!(clean_name("sphere", Ray), "sphere_");
        assert_eq!(clean_name("time", Ray), "time_");
        assert_eq!(clean_name("été", Ray), "n_t_");
        assert_eq!(clean_name("wood.1-a_b", Ray), "wood.1-a_b");
        assert_eq!(clean_name("my mesh\t1", Statement), "my_mesh_1");
        assert_eq!(clean_name("été", Statement), "été");
        assert_eq!(clean_name("", Statement), "unnamed");
    }
}
