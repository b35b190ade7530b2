//! Software prefetching for walks that touch a few scattered entries of very large arrays
//! (the transform fast path under a pose of 100,000 nodes): asking for the entries a few
//! steps ahead overlaps their cache misses instead of paying them one after another.

/// Hints that `slice[index]` will be read soon; does nothing when it is out of bounds or
/// on processors without the hint.
#[inline(always)]
pub(crate) fn prefetch<T>(slice: &[T], index: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(entry) = slice.get(index) {
        let ptr = (entry as *const T).cast::<i8>();
        // SAFETY: a prefetch is only a hint: it never faults and changes no memory, and
        // `ptr` points into a live slice.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(ptr) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (slice, index);
}
