//! The macro table.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::rc::Rc;
use std::sync::Arc;

use super::lex::{Kind, Tok, PASTE_LEFT, PREV_WHITE};
use crate::span::FileSpan;

/// Macros the preprocessor computes itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Builtin {
    File,
    Line,
    Counter,
    IncludeLevel,
    BaseFile,
}

/// Object-like, function-like or builtin.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum MacroKind {
    Object,
    Function {
        params: Vec<Rc<str>>,
        /// The last parameter is `...` (`__VA_ARGS__`) or `name...`.
        variadic: bool,
    },
    Builtin(Builtin),
}

/// A defined macro.
#[derive(Clone, Debug)]
pub(super) struct Macro {
    /// Shared with every [`crate::span::Expansion`] of the macro.
    pub name: Arc<str>,
    pub kind: MacroKind,
    /// The replacement list: parameters are `Kind::Param`, `#x` is
    /// `Kind::Stringify`, `##` is removed and marked as `PASTE_LEFT` on the
    /// token before it. The first token has no `PREV_WHITE`.
    pub body: Rc<[Tok]>,
    /// Any token of the body has `PASTE_LEFT`.
    pub has_paste: bool,
    /// The macro's name in its `#define`; `None` on the command line and
    /// for builtins.
    pub definition: Option<FileSpan>,
    /// Inside its own expansion (the "painted blue" rule).
    pub disabled: bool,
    /// The body is its file text as GCC prints it (exact tokens, single
    /// spaces): it can be copied as one run.
    pub body_is_text: bool,
    /// The table version at which no body token was found to name a macro
    /// (0: not known).
    pub inert_at: u64,
}

impl Macro {
    pub fn is_function(&self) -> bool {
        matches!(self.kind, MacroKind::Function { .. })
    }
}

/// The FxHash mixing step: fast for the short keys macro names are.
#[derive(Default, Clone, Copy)]
pub(super) struct FxHasher {
    hash: u64,
}

impl Hasher for FxHasher {
    fn write(&mut self, bytes: &[u8]) {
        const K: u64 = 0x51_7c_c1_b7_27_22_0a_95;
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            self.hash = (self.hash.rotate_left(5) ^ u64::from_le_bytes(w)).wrapping_mul(K);
        }
        for &b in chunks.remainder() {
            self.hash = (self.hash.rotate_left(5) ^ u64::from(b)).wrapping_mul(K);
        }
    }

    fn finish(&self) -> u64 {
        self.hash
    }
}

type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// All macros by name, with a quick filter so the scanner can pass over
/// identifiers that cannot be macros without hashing them.
pub(super) struct MacroTable {
    names: FxMap<Box<[u8]>, usize>,
    /// Every macro ever defined (indices stay valid after `#undef`, since
    /// active expansions refer to them).
    pub list: Vec<Macro>,
    first_bytes: [bool; 256],
    /// Bit `n` is set when some name has length `n` (63 for longer ones).
    lengths: u64,
    /// Changes with every definition and removal.
    pub version: u64,
}

impl Default for MacroTable {
    fn default() -> Self {
        MacroTable {
            names: FxMap::default(),
            list: Vec::new(),
            first_bytes: [false; 256],
            lengths: 0,
            version: 1,
        }
    }
}

impl MacroTable {
    /// Could `name` be a macro? False is certain, true means "look it up".
    #[inline]
    pub fn maybe(&self, name: &[u8]) -> bool {
        match name.first() {
            Some(&b) => {
                self.first_bytes[b as usize] && self.lengths & (1u64 << name.len().min(63)) != 0
            }
            None => false,
        }
    }

    #[inline]
    pub fn lookup(&self, name: &[u8]) -> Option<usize> {
        if !self.maybe(name) {
            return None;
        }
        self.names.get(name).copied()
    }

    /// Which bytes start some macro's name (possibly an undefined one).
    pub fn first_bytes(&self) -> [bool; 256] {
        self.first_bytes
    }

    pub fn get(&self, index: usize) -> Option<&Macro> {
        self.list.get(index)
    }

    pub fn by_name(&self, name: &[u8]) -> Option<&Macro> {
        self.lookup(name).and_then(|i| self.list.get(i))
    }

    pub fn is_defined(&self, name: &[u8]) -> bool {
        self.lookup(name).is_some()
    }

    /// Defines (or redefines) a macro; returns its index.
    pub fn define(&mut self, m: Macro) -> usize {
        let key: Box<[u8]> = m.name.as_bytes().into();
        if let Some(&b) = key.first() {
            self.first_bytes[b as usize] = true;
        }
        self.lengths |= 1u64 << key.len().min(63);
        self.version += 1;
        self.list.push(m);
        let index = self.list.len() - 1;
        self.names.insert(key, index);
        index
    }

    /// Removes a definition; true if there was one.
    pub fn undefine(&mut self, name: &[u8]) -> bool {
        self.version += 1;
        self.names.remove(name).is_some()
    }

    pub fn set_disabled(&mut self, index: usize, disabled: bool) {
        if let Some(m) = self.list.get_mut(index) {
            m.disabled = disabled;
        }
    }
}

/// Two definitions are the same (no redefinition warning) when they have
/// the same kind, parameters and replacement tokens with the same white
/// space separation.
pub(super) fn same_definition(a: &Macro, b: &Macro, spell: impl Fn(&Tok) -> String) -> bool {
    if a.kind != b.kind || a.body.len() != b.body.len() {
        return false;
    }
    a.body.iter().zip(b.body.iter()).all(|(x, y)| {
        x.kind == y.kind
            && (x.flags & (PREV_WHITE | PASTE_LEFT)) == (y.flags & (PREV_WHITE | PASTE_LEFT))
            && (matches!(x.kind, Kind::Param(_) | Kind::Stringify(_)) || spell(x) == spell(y))
    })
}
