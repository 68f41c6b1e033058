//! Software prefetch: a hint to start loading a cache line that will be read soon, so its
//! miss overlaps other work (BVH traversal, film splats, SPPM photon lookups).

/// Hints the cache to load the line at `p` (nothing off x86_64).
#[inline(always)]
pub(crate) fn prefetch_line(p: *const i8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching is a hint; it never faults, even on an invalid address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
