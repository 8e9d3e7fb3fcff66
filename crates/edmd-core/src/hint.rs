//! A cache hint for the hot loops of large systems.
//!
//! In a box of 10⁶ discs every prediction reads cell heads and discs at a random place of a
//! ~170 MB state, each read a miss to main memory. Loads that wait on one another (a cell's
//! head, then its first disc, then the next cell's head) take one memory latency each; a
//! prefetch issued early lets several of those latencies overlap.
#![allow(unsafe_code)]

/// Asks the CPU to start bringing the cache line of `slice[index]` into the cache. Only a hint:
/// it reads nothing, changes nothing and cannot fault, so `index` is not checked (an address
/// past the end is simply not useful). A no-op on targets other than x86-64.
///
/// ```
/// let heads = vec![7u32; 1000];
/// edmd_core::hint::prefetch(&heads, 500);
/// edmd_core::hint::prefetch(&heads, 5000); // past the end: harmless
/// assert_eq!(heads[500], 7);
/// ```
#[inline(always)]
pub fn prefetch<T>(slice: &[T], index: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        let p = slice.as_ptr().wrapping_add(index).cast::<i8>();
        // SAFETY: `_mm_prefetch` is a hint that never dereferences its argument and cannot
        // fault, whatever the address; SSE, which it needs, is part of the x86-64 baseline.
        unsafe {
            core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(p);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (slice, index);
}
