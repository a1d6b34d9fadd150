//! Memory pages. A table far larger than the caches (flat SARSA's Q-table on
//! the midfielder grid: 3,001,250 cells x 6 actions x 8 bytes = 144 MB) is
//! read at a random row on every step. With 4 KiB pages almost every such
//! read also misses the TLB and waits for a page walk (measured here on a
//! 144 MB table: 241 ns per dependent read, 173 ns with 2 MiB pages).
//! [`filled_vec`] asks the kernel to back a large vector with transparent
//! huge pages.

/// Smallest vector (bytes) worth huge pages: one 2 MiB page.
const HUGE_PAGE: usize = 2 << 20;

/// `vec![value; n]`, backed by transparent huge pages where the platform
/// offers them (Linux with `transparent_hugepage` in `madvise` or `always`
/// mode) and the vector spans at least one 2 MiB page. Elsewhere, or when
/// the kernel declines, an ordinary vector: the advice changes how memory
/// is mapped, never its contents.
pub fn filled_vec<T: Clone>(n: usize, value: T) -> Vec<T> {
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
