//! Cache hints. A U-Tree step stores its sample in a leaf that was chosen
//! one step earlier; hinting that leaf's bookkeeping into the cache when the
//! action is chosen lets the misses overlap the environment step and the
//! next lookup instead of stalling the store.

/// Hint the cache line holding `*p` into all cache levels. A no-op on
/// targets without a prefetch instruction; never faults.
#[inline(always)]
pub fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `prefetch` is a hint: it reads nothing the program sees and
    // cannot fault, whatever the address; SSE is part of the x86_64 baseline.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
