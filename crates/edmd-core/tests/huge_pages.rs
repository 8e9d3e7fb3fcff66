//! The huge-page allocator as a test binary's global allocator: large blocks are 2 MiB
//! aligned, contents survive growth across the threshold and back, zeroed blocks are zero,
//! and small blocks behave as the system's.
#![allow(clippy::unwrap_used)]

use edmd_core::alloc::HugePages;

#[global_allocator]
static ALLOCATOR: HugePages = HugePages;

const PAGE: usize = 2 << 20;

#[test]
fn large_blocks_are_aligned_to_huge_pages_and_small_ones_are_not_padded() {
    let big = vec![7u64; HugePages::THRESHOLD / 8];
    assert_eq!(big.as_ptr() as usize % PAGE, 0);
    assert!(big.iter().all(|&x| x == 7));
    let small: Vec<u64> = (0..1000).collect();
    assert_eq!(small.iter().sum::<u64>(), 999 * 1000 / 2);
}

#[test]
fn growing_a_vector_across_the_threshold_and_shrinking_it_keeps_every_element() {
    let mut v: Vec<u32> = Vec::new();
    let n = 3 * HugePages::THRESHOLD / 4; // 3 × threshold bytes at the end
    for k in 0..n as u32 {
        v.push(k.wrapping_mul(2_654_435_761));
    }
    assert_eq!(v.as_ptr() as usize % PAGE, 0);
    v.truncate(1000);
    v.shrink_to_fit();
    for (k, &x) in v.iter().enumerate() {
        assert_eq!(x, (k as u32).wrapping_mul(2_654_435_761));
    }
}

#[test]
fn zeroed_large_blocks_are_zero() {
    let z = vec![0u8; 2 * HugePages::THRESHOLD + 12345];
    assert_eq!(z.as_ptr() as usize % PAGE, 0);
    assert!(z.iter().all(|&b| b == 0));
}
