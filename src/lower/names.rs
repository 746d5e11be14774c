//! Symbol tables of the three namespaces (LANGUAGE.md §4.6) and
//! did-you-mean suggestions.

use crate::scene::{ExprId, ObjectId, SurfaceId};
use crate::span::Span;

/// A small, fast hasher for the name tables (FNV-1a over the bytes). Names
/// come from the scene file, so hash flooding is not a concern, and a
/// million lookups of short names must be cheap.
#[derive(Clone, Copy)]
pub(super) struct NameHasher(u64);

impl Default for NameHasher {
    fn default() -> Self {
        NameHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl std::hash::Hasher for NameHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// A table keyed by name, looked up by `&str`.
pub(super) type NameMap<V> =
    std::collections::HashMap<Box<str>, V, std::hash::BuildHasherDefault<NameHasher>>;

/// A `define`d variable.
#[derive(Clone, Copy, Debug)]
pub(super) enum VarEntry {
    Defined {
        value: VarValue,
        /// The name in its `define`.
        span: Span,
    },
    /// Its definition had an error (already reported).
    Poisoned,
}

#[derive(Clone, Copy, Debug)]
pub(super) enum VarValue {
    Const(f64),
    /// Time-varying: shared subtree of the expression arena.
    Anim(ExprId),
}

/// A named surface.
#[derive(Clone, Copy, Debug)]
pub(super) enum SurfEntry {
    Defined {
        id: SurfaceId,
        /// The name in its first definition.
        first: Span,
    },
    Poisoned,
}

/// A named object.
#[derive(Clone, Copy, Debug)]
pub(super) enum ObjEntry {
    Defined {
        id: ObjectId,
        /// Nodes on the longest path from the root to a primitive.
        height: u32,
    },
    /// Its instance was dropped as degenerate (the span of the `name` item).
    Dropped(Span),
    Poisoned,
}

/// The predefined names (LANGUAGE.md §4.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Predefined {
    Constant(f64),
    Time,
    Frame,
    Func1(crate::scene::expr::Func1),
    Hypot,
    Linear,
}

impl Predefined {
    // The reference's constants are truncated decimals, not the exact ones.
    #[allow(clippy::approx_constant)]
    pub(super) fn lookup(name: &str) -> Option<Predefined> {
        use crate::scene::expr::Func1;
        Some(match name {
            // Truncated as in the reference.
            "pi" => Predefined::Constant(3.141592),
            "dtor" => Predefined::Constant(0.017453),
            "rtod" => Predefined::Constant(57.29578),
            "time" => Predefined::Time,
            "frame" => Predefined::Frame,
            "sin" => Predefined::Func1(Func1::Sin),
            "cos" => Predefined::Func1(Func1::Cos),
            "tan" => Predefined::Func1(Func1::Tan),
            "asin" => Predefined::Func1(Func1::Asin),
            "acos" => Predefined::Func1(Func1::Acos),
            "atan" => Predefined::Func1(Func1::Atan),
            "sqrt" => Predefined::Func1(Func1::Sqrt),
            "hypot" => Predefined::Hypot,
            "linear" => Predefined::Linear,
            _ => return None,
        })
    }

    pub(super) fn is_function(self) -> bool {
        matches!(
            self,
            Predefined::Func1(_) | Predefined::Hypot | Predefined::Linear
        )
    }

    /// Number of arguments of a function.
    pub(super) fn arity(self) -> usize {
        match self {
            Predefined::Func1(_) => 1,
            Predefined::Hypot => 2,
            Predefined::Linear => 4,
            _ => 0,
        }
    }
}

pub(super) const PREDEFINED_VALUES: [&str; 5] = ["pi", "dtor", "rtod", "time", "frame"];
pub(super) const PREDEFINED_FUNCTIONS: [&str; 9] = [
    "sin", "cos", "tan", "asin", "acos", "atan", "sqrt", "hypot", "linear",
];

/// Edit distance with adjacent transpositions (optimal string alignment),
/// bounded: returns `None` when it exceeds `max`.
fn distance(a: &str, b: &str, max: usize) -> Option<usize> {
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

/// The candidate closest to `name` (a third of its length, at least one
/// edit), ties broken by the first candidate seen.
pub(super) fn suggest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let len = name.chars().count();
    let max = (len / 3).max(1);
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        // Checked before `distance` copies both words into vectors: a
        // megabyte-long name must not be copied once per candidate.
        if c == name || c.chars().count().abs_diff(len) > max {
            continue;
        }
        if let Some(d) = distance(name, c, max) {
            if best.map_or(true, |(bd, _)| d < bd) {
                best = Some((d, c));
            }
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(distance("kitten", "sitting", 3), Some(3));
        assert_eq!(distance("rotd", "rtod", 2), Some(1));
        assert_eq!(distance("abc", "abc", 0), Some(0));
        assert_eq!(distance("a", "abcdef", 2), None);
    }

    #[test]
    fn suggestions() {
        assert_eq!(suggest("rotd", ["pi", "rtod", "dtor"]), Some("rtod"));
        assert_eq!(suggest("txt01", ["txt001", "red"]), Some("txt001"));
        assert_eq!(suggest("zzz", ["red", "blue"]), None);
    }
}
