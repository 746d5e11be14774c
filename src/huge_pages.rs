//! Transparent huge pages for the few big buffers of a large load.
//!
//! Why: loading a million spheres touches about 250 MB of fresh memory (the
//! file, the node arena, the read-ahead run), and the kernel maps it one
//! 4 KiB page at a time: 63,500 page faults, 0.16 s of system time, 40% of
//! the CPU time of the whole load (`docs/benchmarks.md`). Where transparent
//! huge pages are in `madvise` mode (the usual default, and these
//! machines' setting) the kernel uses 2 MiB pages only for memory that asks
//! for them, and then one fault maps 512 times as much.
//!
//! [`advise_vec`] asks for them on a vector's whole allocation, including
//! its unused capacity, so it is called right after reserving and before
//! the memory is written. It changes nothing else: contents, addresses and
//! the allocator's bookkeeping stay as they are, and where huge pages are
//! unavailable (another OS, THP `never`, too little free memory) the call
//! has no effect at all.

/// Buffers smaller than this are left alone: they would get at most one
/// huge page, and small allocations share pages with others.
pub const MIN_BYTES: usize = 4 << 20;

/// The huge page size of x86-64 and of arm64 with 4 KiB pages; ranges are
/// rounded inwards to it (`madvise` needs page-aligned ranges, and only
/// whole aligned 2 MiB extents can be huge pages anyway).
const HUGE_PAGE: usize = 2 << 20;

/// Asks for transparent huge pages on the allocation of `v` (from its
/// first element to the end of its capacity) if it is at least
/// [`MIN_BYTES`]. Call it after `reserve` and before filling the vector.
pub fn advise_vec<T>(v: &Vec<T>) {
    let bytes = v.capacity().saturating_mul(std::mem::size_of::<T>());
    if bytes < MIN_BYTES {
        return;
    }
    let start = v.as_ptr() as usize;
    let first = start.div_ceil(HUGE_PAGE) * HUGE_PAGE;
    let last = (start + bytes) / HUGE_PAGE * HUGE_PAGE;
    if last > first {
        madvise_huge(first, last - first);
    }
}

#[cfg(target_os = "linux")]
fn madvise_huge(start: usize, len: usize) {
    // SAFETY: MADV_HUGEPAGE only sets a flag on the mappings of the range
    // (a hint for how to back them); it reads and writes no memory, and
    // changes no contents, protection or addresses, so no Rust reference
    // into the range is affected. The range is page-aligned and lies
    // inside one live allocation (`advise_vec` rounds inwards). Failure
    // (EINVAL where THP is not built in, say) just means no huge pages,
    // which is the state before the call, so the result is ignored.
    #[allow(unsafe_code)]
    unsafe {
        libc::madvise(start as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn madvise_huge(_start: usize, _len: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advice_keeps_contents_and_small_vectors_are_left_alone() {
        let mut small: Vec<u64> = Vec::with_capacity(16);
        advise_vec(&small);
        small.push(7);
        assert_eq!(small, [7]);
        let mut big: Vec<u64> = Vec::with_capacity(MIN_BYTES);
        big.extend(0..1000);
        advise_vec(&big);
        big.extend(1000..(MIN_BYTES as u64));
        assert!(big.iter().enumerate().all(|(i, &v)| v == i as u64));
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn advised_range_is_marked_in_the_kernel() {
        // Only where THP can be asked for: /proc says so per mapping.
        let enabled = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled")
            .unwrap_or_default();
        if !enabled.contains("[madvise]") && !enabled.contains("[always]") {
            return;
        }
        let v: Vec<u8> = Vec::with_capacity(16 << 20);
        advise_vec(&v);
        let smaps = std::fs::read_to_string("/proc/self/smaps").unwrap_or_default();
        let addr = v.as_ptr() as usize + (8 << 20);
        let mut inside = false;
        let mut flagged = false;
        for line in smaps.lines() {
            if let Some((range, _)) = line.split_once(' ') {
                if let Some((a, b)) = range.split_once('-') {
                    if let (Ok(a), Ok(b)) =
                        (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
                    {
                        inside = (a..b).contains(&addr);
                        continue;
                    }
                }
            }
            if inside && line.starts_with("VmFlags:") {
                flagged = line.split_whitespace().any(|f| f == "hg");
            }
        }
        assert!(flagged, "the mapping of the buffer has no `hg` flag");
    }
}
