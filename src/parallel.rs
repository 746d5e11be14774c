//! The one way to run two pieces of work at once: [`join`], on rayon's
//! pool, when [`worth_splitting`] says the work pays for it.
//!
//! The threshold policy: a piece of work gets a thread of its own when it
//! is at least [`SPLIT_FROM`] units, a unit being one step of the loop
//! concerned, weighed by [`Work`]: a hashed word or a child of an
//! aggregate is one unit, a node of the scene (walked with its transform)
//! six, sixteen bytes of text one. Below that the hand-over costs about as
//! much as it saves (a small scene is linted in less time than a thread
//! takes to start). The weights keep the thresholds the sites had: 1 MiB
//! of text, about 10,000 nodes, 65,536 words; the children of one
//! aggregate went from 50,000 to 65,536.
//!
//! The outputs never depend on the split: each caller merges the two
//! results as if computed in order, so `worth_splitting` only decides the
//! speed. A panic on either side goes on in the caller (a bug either way).
//!
//! Not here: the parser and the lowering of a large unit
//! (`src/lower/pipeline.rs`) are a pipeline joined by bounded channels, and
//! the prefaulting of big buffers (`src/huge_pages.rs`) must run beside
//! the work whatever the pool is doing; both keep scoped threads, since a
//! pool task must not block on another. Rendering splits its tiles with
//! rayon's parallel iterators directly.

/// Units of work from which a piece gets a thread of its own.
pub const SPLIT_FROM: usize = 1 << 16;

/// An amount of work, in the unit its site counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// Bytes of text scanned (suppression comments, text rules).
    TextBytes(usize),
    /// Nodes of the scene walked with their transforms.
    Nodes(usize),
    /// Children of one aggregate, or words of a hash table: one step each.
    Items(usize),
}

impl Work {
    /// The amount in units.
    pub fn units(self) -> usize {
        match self {
            Work::TextBytes(n) => n / 16,
            Work::Nodes(n) => n.saturating_mul(6),
            Work::Items(n) => n,
        }
    }
}

/// Whether `work` is enough to run on a thread of its own.
pub fn worth_splitting(work: Work) -> bool {
    work.units() >= SPLIT_FROM
}

/// Runs `a` and `b`: at once on rayon's pool when `split`, else `a` then
/// `b` on this thread. A panic in either goes on here.
pub fn join<A, B, RA, RB>(split: bool, a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    if split {
        rayon::join(a, b)
    } else {
        let ra = a();
        (ra, b())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thresholds_the_sites_had() {
        assert!(worth_splitting(Work::TextBytes(1 << 20)));
        assert!(!worth_splitting(Work::TextBytes((1 << 20) - 16)));
        assert!(worth_splitting(Work::Nodes(10_923)));
        assert!(!worth_splitting(Work::Nodes(10_922)));
        assert!(worth_splitting(Work::Items(1 << 16)));
        assert!(!worth_splitting(Work::Items((1 << 16) - 1)));
        assert!(worth_splitting(Work::Nodes(usize::MAX)));
    }

    #[test]
    fn both_ways_give_both_results_and_panics_go_on() {
        let v: Vec<u64> = (0..1000).collect();
        for split in [false, true] {
            let (a, b) = join(split, || v[..500].iter().sum::<u64>(), || v[500..].len());
            assert_eq!((a, b), (124_750, 500));
            let r = std::panic::catch_unwind(|| join(split, || 1, || -> u8 { panic!("in b") }));
            assert!(r.is_err());
        }
    }
}
