//! Symbol tables of the three namespaces (LANGUAGE.md §4.6) and
//! did-you-mean suggestions.

use crate::diagnostic::{codes, counted, Code, Diagnostics};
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

pub(super) use crate::names::{PREDEFINED_FUNCTIONS, PREDEFINED_VALUES};

/// "Did you mean": the one policy of `src/names.rs`.
pub(super) use crate::names::{suggest, suggest_name};

/// The codes of a use of a name that no definition before it made.
const UNDEFINED_NAMES: [&str; 3] = [
    codes::UNDEFINED_SURFACE.code,
    codes::UNDEFINED_OBJECT.code,
    codes::UNDEFINED_VARIABLE.code,
];

/// The lowering's diagnostics, without the undefined names (RS020-RS022)
/// when an `#include` of the unit could not be found (RS070, in `before`):
/// the missing file may well define them, and one error for the one cause
/// is what a user can act on (gcc and clang stop at a missing include;
/// rustc does not report what an unresolved import would have named). A
/// note on the include error says how many were left unreported.
pub(super) fn without_include_cascade(
    before: &mut Diagnostics,
    lowered: Diagnostics,
) -> Diagnostics {
    let is_missing_include = |code: &Code| code.code == codes::INCLUDE_NOT_FOUND.code;
    let failed = before.iter().any(|d| is_missing_include(&d.code))
        || before
            .unkept()
            .iter()
            .any(|u| u.code.as_ref().is_some_and(is_missing_include));
    if !failed {
        return lowered;
    }
    let is_undefined = |code: &Code| UNDEFINED_NAMES.contains(&code.code);
    let mut kept = Diagnostics::with_cap(lowered.cap());
    let mut left_out = 0;
    let (list, unkept) = lowered.into_parts();
    for d in list {
        if is_undefined(&d.code) {
            left_out += 1;
        } else {
            kept.push(d);
        }
    }
    for u in unkept {
        match u.code {
            Some(code) if is_undefined(&code) => left_out += u.count,
            code => kept.count_unkept(code, u.severity, u.count),
        }
    }
    if left_out > 0 {
        // The note goes on the first missing include: rebuilt in order,
        // with the same counts.
        let cap = before.cap();
        let (list, unkept) = std::mem::take(before).into_parts();
        let mut noted = false;
        let mut rebuilt = Diagnostics::with_cap(cap);
        for mut d in list {
            if !noted && is_missing_include(&d.code) {
                noted = true;
                d = d.with_note(
                    format!(
                        "{} not reported: the missing file may define them",
                        counted(left_out, "undefined name")
                    ),
                    None,
                );
            }
            rebuilt.push(d);
        }
        for u in unkept {
            rebuilt.count_unkept(u.code, u.severity, u.count);
        }
        *before = rebuilt;
    }
    kept
}
