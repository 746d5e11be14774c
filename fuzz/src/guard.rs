//! The memory limit of the fuzz binaries: a global allocator that counts
//! the bytes live and aborts the process, saying so, when one allocation
//! or all of them together pass [`LIMIT`]. AFL++ sees the abort as a crash
//! and keeps the input; the smoke runner's parent sees the signal. An
//! abort (not a panic) because a panic would allocate, and the allocator
//! may be called anywhere.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// 1 GiB: the "no allocation over 1 GB".
pub const LIMIT: usize = 1 << 30;

static LIVE: AtomicUsize = AtomicUsize::new(0);

pub struct Counting;

fn over() -> ! {
    use std::io::Write;
    // Standard error is unbuffered: this writes without allocating.
    let _ = std::io::stderr().write_all(b"rayshade-fuzz: memory limit (1 GiB live) passed\n");
    std::process::abort()
}

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        if live > LIMIT {
            over();
        }
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        if live > LIMIT {
            over();
        }
        System.alloc_zeroed(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() {
            let more = new_size - layout.size();
            if LIVE.fetch_add(more, Ordering::Relaxed) + more > LIMIT {
                over();
            }
        } else {
            LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
        }
        System.realloc(ptr, layout, new_size)
    }
}

/// The bytes live now.
pub fn live() -> usize {
    LIVE.load(Ordering::Relaxed)
}
