//! An allocator that asks Linux for transparent huge pages on large blocks.
//!
//! A system of 10⁶ discs keeps ~170 MB in a handful of arrays (discs, cell links, the queue's
//! nodes and buckets) that every event reads at random places. With 4 KiB pages nearly every
//! such read also misses the TLB; with 2 MiB pages the arrays are covered by a few dozen TLB
//! entries. Measured (`cargo xtask bench --one 2d calendar 1000000 0.6 3 2000000`, this
//! machine): 3 400–4 000 ns per collision without, 2 700–2 800 with; the 10⁵-rod chain gains
//! ~12 %. Small systems, whose arrays are below [`HugePages::THRESHOLD`], are untouched.
//!
//! Only binaries choose an allocator; `edmd` and `xtask` install this one:
//!
//! ```
//! #[global_allocator]
//! static ALLOCATOR: edmd_core::alloc::HugePages = edmd_core::alloc::HugePages;
//!
//! fn main() {
//!     let v = vec![1u8; 8 << 20]; // 2 MiB-aligned, advised as huge pages on Linux
//!     assert_eq!(v.as_ptr() as usize % (2 << 20), 0);
//!     let small = vec![1u8; 100]; // the system allocator's own
//!     assert_eq!(small.len(), 100);
//! }
//! ```
//!
//! Where the kernel's THP mode is `never` (or the OS is not Linux) the advice is ignored and
//! this is the system allocator with a larger alignment for large blocks. Results do not
//! depend on it: only where the bytes live changes.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator, with blocks of [`HugePages::THRESHOLD`] bytes or more aligned to 2 MiB
/// and advised `MADV_HUGEPAGE`.
#[derive(Debug, Clone, Copy, Default)]
pub struct HugePages;

impl HugePages {
    /// Blocks at least this large (4 MiB) get huge pages: two or more whole pages, so the
    /// alignment padding costs at most a third of the block in address space (none in
    /// resident memory, since untouched pages are never backed).
    pub const THRESHOLD: usize = 4 << 20;
    /// The huge page size on x86-64 and most aarch64 kernels.
    const PAGE: usize = 2 << 20;

    /// The layout actually requested from the system for `layout`: the same for small blocks,
    /// 2 MiB-aligned for large ones. `alloc` and `dealloc` both derive it from the caller's
    /// layout, so they always agree.
    #[inline]
    fn actual(layout: Layout) -> Layout {
        if layout.size() >= Self::THRESHOLD && layout.align() < Self::PAGE {
            Layout::from_size_align(layout.size(), Self::PAGE).unwrap_or(layout)
        } else {
            layout
        }
    }

    #[inline]
    fn advise(ptr: *mut u8, layout: Layout) {
        #[cfg(target_os = "linux")]
        if !ptr.is_null() && layout.size() >= Self::THRESHOLD {
            // Whole huge pages inside the block (its start is 2 MiB-aligned).
            let len = layout.size() / Self::PAGE * Self::PAGE;
            // SAFETY: [ptr, ptr + len) lies inside the block just allocated; madvise only
            // changes how the kernel backs those pages, never their contents, and a failure
            // (THP disabled, old kernel) leaves an ordinary mapping.
            unsafe {
                libc::madvise(ptr.cast(), len, libc::MADV_HUGEPAGE);
            }
        }
        #[cfg(not(target_os = "linux"))]
        let _ = (ptr, layout);
    }
}

// SAFETY: every block comes from `System` with a layout that is at least as aligned as the
// caller's and of the same size, and goes back to `System` with that same layout (`actual` is a
// pure function of the caller's layout, which `dealloc` receives unchanged).
unsafe impl GlobalAlloc for HugePages {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let actual = Self::actual(layout);
        // SAFETY: `actual` has the caller's non-zero size.
        let p = unsafe { System.alloc(actual) };
        Self::advise(p, actual);
        p
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let actual = Self::actual(layout);
        // SAFETY: as in `alloc`.
        let p = unsafe { System.alloc_zeroed(actual) };
        Self::advise(p, actual);
        p
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `alloc` with `actual(layout)`.
        unsafe { System.dealloc(ptr, Self::actual(layout)) }
    }

    #[inline]
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let new = Layout::from_size_align(new_size, layout.align()).unwrap_or(layout);
        if Self::actual(layout) == layout && Self::actual(new) == new {
            // Small before and after: the system's own (possibly in-place) realloc.
            // SAFETY: the block was allocated by `System` with `layout` itself.
            return unsafe { System.realloc(ptr, layout, new_size) };
        }
        // Crossing or above the threshold: a fresh block, so that it is aligned and advised.
        // SAFETY: `new` has a non-zero size (`new_size` > 0 by GlobalAlloc's contract); the old
        // block is valid for `min(old, new)` bytes and is freed with its own layout.
        unsafe {
            let p = self.alloc(new);
            if !p.is_null() {
                std::ptr::copy_nonoverlapping(ptr, p, layout.size().min(new_size));
                self.dealloc(ptr, layout);
            }
            p
        }
    }
}
