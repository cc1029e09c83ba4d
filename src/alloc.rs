//! A global allocator that asks Linux for transparent huge pages on large blocks.
//!
//! A frame's big buffers (vertex buffers, the visibility buffer, colours: 150 to 200 MB at
//! N=2048) are written once, soon after they are allocated. With 4 KiB pages that is some
//! 40 000 page faults, about an eighth of the process's CPU time; where the kernel leaves
//! huge pages to `madvise` (the usual setting), blocks from [`THRESHOLD`] up are mapped
//! on a 2 MiB boundary and marked `MADV_HUGEPAGE`, which takes a fault per 2 MiB instead.
//! Everything else, and every other platform, goes to [`System`]. The binary installs it
//! (`#[global_allocator]`) and calls [`configure`]; the library works with any allocator.

use std::alloc::{GlobalAlloc, Layout, System};

/// The allocator; see the module documentation.
pub struct HugePages;

/// Blocks at least this large are mapped on their own.
pub const THRESHOLD: usize = 4 << 20;

/// Tells glibc to serve every block below [`THRESHOLD`] from its heap (the installer calls
/// this once, first). On its own glibc maps blocks from 128 KiB up afresh until it has freed
/// a large mapping, and with [`HugePages`] mapping the large blocks it never frees one: the
/// PNG encoder's buffers then faulted in new pages instead of reusing freed heap memory
/// (encode 10.3 -> 12.5 ms). A no-op elsewhere.
pub fn configure() {
    #[cfg(all(target_os = "linux", target_arch = "x86_64", target_env = "gnu"))]
    // SAFETY: mallopt only sets a parameter of glibc's allocator; any value is valid.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, THRESHOLD as libc::c_int);
        // Setting one threshold stops glibc adjusting the other: keep freed heap memory
        // for reuse (the blended pass frees and takes 1 MB per band) rather than returning
        // every free at the top to the kernel.
        libc::mallopt(libc::M_TRIM_THRESHOLD, (8 * THRESHOLD) as libc::c_int);
    }
}

/// Hands the free memory of glibc's heap back to the kernel, which it otherwise keeps below
/// the trim threshold [`configure`] raises (and in the middle of the heap): for a frame
/// that frees a few MB just before it takes more. A no-op elsewhere.
pub fn trim() {
    #[cfg(all(target_os = "linux", target_arch = "x86_64", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free pages of glibc's heap; nothing refers to them.
    unsafe {
        libc::malloc_trim(0);
    }
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
mod map {
    /// The huge page size of x86-64 (and the alignment of every mapped block).
    pub const HUGE: usize = 2 << 20;
    const PAGE: usize = 4096;

    /// The mapping's length for a block of `size` bytes.
    pub fn len(size: usize) -> usize {
        size.div_ceil(PAGE) * PAGE
    }

    /// Zeroed, 2 MiB-aligned, read-write memory of `len(size)` bytes, or null.
    pub fn map(size: usize) -> *mut u8 {
        let len = len(size);
        let Some(span) = len.checked_add(HUGE) else {
            return std::ptr::null_mut();
        };
        // SAFETY: an anonymous private mapping at an address of the kernel's choosing
        // touches no memory of ours.
        let raw = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                span,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        if raw == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        let raw = raw as usize;
        let start = raw.next_multiple_of(HUGE);
        // SAFETY: both ranges lie inside the mapping just made, outside `start..start + len`,
        // and nothing refers to them.
        unsafe {
            if start > raw {
                libc::munmap(raw as *mut libc::c_void, start - raw);
            }
            let tail = raw + span - (start + len);
            if tail > 0 {
                libc::munmap((start + len) as *mut libc::c_void, tail);
            }
            // Advice only: where the kernel refuses, the block keeps 4 KiB pages.
            libc::madvise(start as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        }
        start as *mut u8
    }

    /// Resizes a block [`map`] returned for `l.size()` bytes to `new_size` bytes, keeping its
    /// contents (the kernel moves the pages, no copy); null on failure, the block untouched.
    pub fn remap(ptr: *mut u8, l: std::alloc::Layout, new_size: usize) -> *mut u8 {
        let (old, new) = (len(l.size()), len(new_size));
        if old == new {
            return ptr;
        }
        // A moved mapping is page-aligned, not 2 MiB-aligned: only for layouts that allow it.
        let flags = if l.align() <= PAGE {
            libc::MREMAP_MAYMOVE
        } else {
            0
        };
        // SAFETY: `ptr..ptr + old` is one of our mappings; on success the old range is gone
        // and the caller uses only the returned one.
        let to = unsafe { libc::mremap(ptr as *mut libc::c_void, old, new, flags) };
        if to == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        to as *mut u8
    }

    /// Unmaps a block [`map`] returned for `size` bytes.
    ///
    /// # Safety
    /// `ptr` came from `map(size)` and is not used again.
    pub unsafe fn unmap(ptr: *mut u8, size: usize) {
        // SAFETY: the caller's contract: the whole mapping is ours and dead.
        unsafe { libc::munmap(ptr as *mut libc::c_void, len(size)) };
    }
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
impl HugePages {
    /// Whether a block of layout `l` is mapped on its own.
    fn mapped(l: Layout) -> bool {
        l.size() >= THRESHOLD && l.align() <= map::HUGE
    }
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
// SAFETY: every block is either System's (small or over-aligned layouts, decided by the
// layout alone, so alloc and dealloc agree) or a private mapping of at least its size,
// 2 MiB-aligned (so at least as aligned as any layout sent there) and zeroed by the kernel.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if Self::mapped(l) {
            map::map(l.size())
        } else {
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { System.alloc(l) }
        }
    }

    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        if Self::mapped(l) {
            // Fresh anonymous memory reads as zeros: no pass over it here.
            map::map(l.size())
        } else {
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { System.alloc_zeroed(l) }
        }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, l: Layout) {
        if Self::mapped(l) {
            // SAFETY: a mapped layout's block came from `map::map(l.size())`.
            unsafe { map::unmap(ptr, l.size()) }
        } else {
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { System.dealloc(ptr, l) }
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller guarantees `new_size` with `l.align()` is a valid layout.
        let new = unsafe { Layout::from_size_align_unchecked(new_size, l.align()) };
        if !Self::mapped(l) && !Self::mapped(new) {
            // SAFETY: both System's: forwarded with the caller's guarantees.
            return unsafe { System.realloc(ptr, l, new_size) };
        }
        if Self::mapped(l) && Self::mapped(new) {
            let to = map::remap(ptr, l, new_size);
            if !to.is_null() {
                return to;
            }
        }
        // Across the threshold, or a mapping of another length: move.
        // SAFETY: `new` is a valid layout of non-zero size (at least the threshold or, if
        // smaller, `l` was mapped and `new_size` is the caller's non-zero size).
        let to = unsafe { self.alloc(new) };
        if !to.is_null() {
            // SAFETY: both blocks are live, distinct and hold at least the bytes copied.
            unsafe {
                std::ptr::copy_nonoverlapping(ptr, to, l.size().min(new_size));
                self.dealloc(ptr, l);
            }
        }
        to
    }
}

#[cfg(not(all(target_os = "linux", target_arch = "x86_64")))]
// SAFETY: forwards everything to System.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, l: Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, l) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, l, new_size) }
    }
}
