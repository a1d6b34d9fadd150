//! Memory hints (crate-private).
//!
//! Pages: a table far larger than the caches (flat SARSA's Q-table on a
//! large grid) is read at a random row on every step; with 4 KiB pages
//! almost every such read also misses the TLB and waits for a page walk.
//! [`filled_vec`] asks the kernel to back a large vector with transparent
//! huge pages.
//!
//! Cache hints: a U-Tree step stores its sample in a leaf that was chosen
//! one step earlier; hinting that leaf's bookkeeping into the cache when the
//! action is chosen lets the misses overlap the environment step and the
//! next lookup instead of stalling the store ([`prefetch`]).

/// Smallest vector (bytes) worth huge pages: one 2 MiB page.
const HUGE_PAGE: usize = 2 << 20;

/// `vec![value; n]`, backed by transparent huge pages where the platform
/// offers them (Linux with `transparent_hugepage` in `madvise` or `always`
/// mode) and the vector spans at least one 2 MiB page. Elsewhere, or when
/// the kernel declines, an ordinary vector: the advice changes how memory
/// is mapped, never its contents.
pub(crate) fn filled_vec<T: Clone>(n: usize, value: T) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    advise_huge_pages(v.as_mut_ptr() as usize, n.saturating_mul(std::mem::size_of::<T>()));
    v.resize(n, value);
    v
}

/// Advise huge pages for the 2 MiB-aligned part of `[addr, addr + len)`,
/// before the pages are first touched.
fn advise_huge_pages(addr: usize, len: usize) {
    let start = addr.next_multiple_of(HUGE_PAGE);
    let end = (addr.saturating_add(len) / HUGE_PAGE) * HUGE_PAGE;
    if end <= start {
        return;
    }
    #[cfg(target_os = "linux")]
    // SAFETY: the range lies inside an allocation the caller owns and has not
    // handed out; `MADV_HUGEPAGE` only changes how the kernel backs it (the
    // contents are untouched), and a failure (old kernel, THP disabled) is
    // harmless, so the return value is ignored.
    unsafe {
        libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
    }
}

/// Hint the cache line holding `*p` into all cache levels. A no-op on
/// targets without a prefetch instruction; never faults.
#[inline(always)]
pub(crate) fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `prefetch` is a hint: it reads nothing the program sees and
    // cannot fault, whatever the address; SSE is part of the x86_64 baseline.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filled_vec_is_vec_macro() {
        for n in [0usize, 1, 1000, (3 << 20) / 8 + 5] {
            let v = filled_vec(n, 0.25f64);
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|&x| x == 0.25));
        }
        assert_eq!(filled_vec(3, String::from("a")), vec!["a"; 3]);
    }
}
