//! Transparent huge pages for the few big buffers of a large load.
//!
//! Why: loading a million spheres touches about 250 MB of fresh memory (the
//! file, the node arena, the read-ahead run), and the kernel maps it one
//! 4 KiB page at a time: tens of thousands of page faults, whose system
//! time was a large share of the load's CPU time (the front end's section
//! of `docs/benchmarks.md` has the figures). Where transparent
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
//!
//! [`Prefault`] faults in a stretch of a vector's spare capacity ahead of
//! the thread that will fill it: zeroing fresh pages is a fifth of the
//! lowering thread's time for a million spheres, and at the end of a large
//! load that thread runs alone while the other core is idle.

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
        madvise(first, last - first, Advice::HugePages);
    }
}

/// A copy of `bytes` in a vector advised as [`advise_vec`] advises: an
/// open document's text handed to the preprocessor, which reads a file's
/// bytes into such a vector.
pub fn copy_of(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut copy = Vec::new();
    copy.try_reserve_exact(bytes.len())?;
    advise_vec(&copy);
    copy.extend_from_slice(bytes);
    Ok(copy)
}

/// A stretch of a vector's spare capacity to fault in, possibly from
/// another thread, before the vector's owner writes it. Made from the
/// vector ([`Prefault::spare`]) and then run anywhere ([`Prefault::run`]):
/// it holds only addresses, no borrow.
#[derive(Clone, Copy, Debug)]
pub struct Prefault {
    start: usize,
    len: usize,
}

impl Prefault {
    /// The pages under the next `count` elements after the `v.len()`
    /// initialised ones (clipped to the capacity), rounded inwards to
    /// whole pages; empty below [`MIN_BYTES`].
    pub fn spare<T>(v: &Vec<T>, count: usize) -> Prefault {
        let size = std::mem::size_of::<T>();
        let count = count.min(v.capacity() - v.len());
        let bytes = count.saturating_mul(size);
        if bytes < MIN_BYTES {
            return Prefault { start: 0, len: 0 };
        }
        let begin = v.as_ptr() as usize + v.len() * size;
        let first = begin.div_ceil(PAGE) * PAGE;
        let last = (begin + bytes) / PAGE * PAGE;
        Prefault {
            start: first,
            len: last.saturating_sub(first),
        }
    }

    /// Faults the pages in (Linux 5.14 and later; elsewhere nothing).
    /// Run it while the vector cannot reallocate (its owner only pushes
    /// within the capacity it had when the prefault was made), for
    /// example on a scoped thread joined before the vector grows again.
    pub fn run(self) {
        if self.len > 0 {
            madvise(self.start, self.len, Advice::Populate);
        }
    }
}

/// `std::fs::read`, with huge pages asked for a large file's buffer
/// before it is written (10,000 page faults fewer for 41 MB).
pub fn read_file(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut file = std::fs::File::open(path)?;
    let len = file.metadata().map_or(0, |m| m.len());
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(usize::try_from(len).unwrap_or(0))?;
    advise_vec(&bytes);
    file.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Lets glibc's allocator serve blocks of up to 32 MiB from its heap
/// and keep up to 32 MiB of what is freed there, instead of mapping each
/// block above 128 KiB afresh and unmapping it when freed (its default):
/// the phases of a conversion free large buffers (the OBJ reader's
/// arrays, the scene's nodes) just before the next phase allocates as
/// much, and reusing those pages saves their page faults (about a sixth
/// of those of `spd/gears.obj` → `.glb`). Larger blocks (a big mesh's
/// arrays) are still mapped and returned as before, and at most 32 MiB
/// more stays with the process. Call it once, first thing in
/// `main`; elsewhere than glibc it does nothing.
pub fn reuse_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: `mallopt` only sets allocator parameters (thresholds,
        // no memory is touched); called before any thread starts, and
        // glibc takes its arena lock for it anyway. A refused value (0
        // returned) leaves the default, which is fine.
        #[allow(unsafe_code)]
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 32 << 20);
        }
    }
}

/// Base page size that ranges are rounded to (x86-64, and arm64 with its
/// usual 4 KiB pages; elsewhere a misaligned call simply fails).
const PAGE: usize = 4096;

#[derive(Clone, Copy)]
enum Advice {
    /// `MADV_HUGEPAGE`.
    HugePages,
    /// `MADV_POPULATE_WRITE`.
    Populate,
}

#[cfg(target_os = "linux")]
fn madvise(start: usize, len: usize, advice: Advice) {
    let advice = match advice {
        Advice::HugePages => libc::MADV_HUGEPAGE,
        Advice::Populate => libc::MADV_POPULATE_WRITE,
    };
    // SAFETY: neither advice changes a value Rust can observe, so no
    // reference into the range (even one another thread is writing
    // through) is affected. MADV_HUGEPAGE only sets a flag on the mappings
    // (a hint for how to back them); it reads and writes no memory.
    // MADV_POPULATE_WRITE maps the pages of the range that are not mapped
    // yet, as a write fault would, without writing: a fresh anonymous page
    // is zero, as it would have been on first touch, and a mapped page is
    // left as it is. Neither changes protection or addresses. The range is
    // page-aligned and inside one allocation (the callers round inwards).
    // Failure (EINVAL where THP or populating is not built in, ENOMEM on
    // memory unmapped meanwhile) leaves things as they were before the
    // call, so the result is ignored.
    #[allow(unsafe_code)]
    unsafe {
        libc::madvise(start as *mut libc::c_void, len, advice);
    }
}

#[cfg(not(target_os = "linux"))]
fn madvise(_start: usize, _len: usize, _advice: Advice) {}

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

    #[test]
    fn prefault_keeps_contents_and_is_clipped_to_the_capacity() {
        let mut v: Vec<u64> = Vec::with_capacity(MIN_BYTES);
        v.extend(0..10);
        let job = Prefault::spare(&v, usize::MAX);
        let end = v.as_ptr() as usize + v.capacity() * 8;
        assert!(job.len >= MIN_BYTES * 8 - 2 * PAGE && job.start + job.len <= end);
        assert!(job.start >= v.as_ptr() as usize + 10 * 8);
        std::thread::scope(|s| {
            s.spawn(move || job.run());
        });
        v.extend(10..(MIN_BYTES as u64));
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u64));
        assert_eq!(Prefault::spare(&v, 1000).len, 0);
    }

    /// The lines of `/proc/self/smaps` about the mapping holding `addr`.
    #[cfg(target_os = "linux")]
    fn mapping_of(addr: usize) -> Vec<String> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").unwrap_or_default();
        let mut inside = false;
        let mut lines = Vec::new();
        for line in smaps.lines() {
            let range = line.split_once(' ').and_then(|(r, _)| r.split_once('-'));
            if let Some((a, b)) = range {
                if let (Ok(a), Ok(b)) = (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
                {
                    inside = (a..b).contains(&addr);
                    continue;
                }
            }
            if inside {
                lines.push(line.to_string());
            }
        }
        lines
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn prefaulted_pages_are_resident() {
        // Kernels before 5.14 cannot populate.
        let populating = std::fs::read_to_string("/proc/sys/kernel/osrelease")
            .ok()
            .and_then(|r| {
                let mut p = r.trim().split(['.', '-']).map(|x| x.parse::<u32>().ok());
                Some((p.next()??, p.next()??))
            })
            .is_some_and(|v| v >= (5, 14));
        if !populating {
            return;
        }
        let v: Vec<u8> = Vec::with_capacity(16 << 20);
        Prefault::spare(&v, 16 << 20).run();
        let rss_kib: u64 = mapping_of(v.as_ptr() as usize + (8 << 20))
            .iter()
            .find(|l| l.starts_with("Rss:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|n| n.parse().ok())
            .unwrap_or(0);
        assert!(rss_kib >= 15 << 10, "{rss_kib} KiB resident of 16 MiB");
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
        let flagged = mapping_of(v.as_ptr() as usize + (8 << 20))
            .iter()
            .any(|l| l.starts_with("VmFlags:") && l.split_whitespace().any(|f| f == "hg"));
        assert!(flagged, "the mapping of the buffer has no `hg` flag");
    }
}
