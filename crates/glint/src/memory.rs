//! Memory hints for large arrays read at random (BVH nodes and leaves, SPPM's grid and
//! visible points).
//!
//! Incoherent rays through a large mesh touch a new 4 KiB page at almost every node, so with
//! ordinary pages the TLB misses on most of them and each miss adds a page walk to the cache
//! miss. Backed by 2 MiB transparent huge pages, the same arrays need a few dozen TLB
//! entries. Linux grants them where asked (`madvise`), but only to memory not yet touched,
//! and an allocator reuses touched memory; so once an array is filled, its whole huge pages
//! are also collapsed into huge pages in place (`MADV_COLLAPSE`, Linux 6.1). Embree asks for
//! huge pages on Linux too (its `hugepages` device option, on by default there).

/// The huge page size on x86_64 and aarch64 Linux.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// An empty vector with room for `n` elements, whose untouched memory is advised to be backed
/// by huge pages as it is first written (cheaper than collapsing it afterwards; memory the
/// allocator reuses was touched already, which [`back_with_huge_pages`] then mends).
pub(crate) fn vec_with_huge_pages<T>(n: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    advise(v.spare_capacity_mut(), false);
    v
}

/// Collects `items` into a vector reserved by [`vec_with_huge_pages`], written in place (for
/// the build's large temporary arrays: faulting in fresh memory 4 KiB at a time cost a tenth
/// of a large BVH build).
pub(crate) fn collect_with_huge_pages<T: Send>(
    items: impl rayon::iter::IndexedParallelIterator<Item = T>,
) -> Vec<T> {
    let mut v = vec_with_huge_pages(items.len());
    items.collect_into_vec(&mut v);
    v
}

/// Asks the kernel to back the whole huge pages that `data` spans with huge pages, now.
/// Contents are kept; where the kernel declines (THP disabled, an older kernel, no free huge
/// page), the memory stays as it was. Elsewhere than Linux, nothing.
pub(crate) fn back_with_huge_pages<T>(data: &[T]) {
    advise(data, true);
}

/// `MADV_HUGEPAGE` over the whole huge pages of `data`, then, with `collapse`, `MADV_COLLAPSE`.
#[cfg_attr(
    not(all(target_os = "linux", target_env = "gnu")),
    allow(unused_variables)
)]
fn advise<T>(data: &[T], collapse: bool) {
    #[cfg(target_os = "linux")]
    {
        let p = data.as_ptr() as usize;
        let start = p.next_multiple_of(HUGE_PAGE);
        let end = p.saturating_add(std::mem::size_of_val(data)) / HUGE_PAGE * HUGE_PAGE;
        if end > start {
            let (addr, len) = (start as *mut libc::c_void, end - start);
            // SAFETY: the range lies inside `data`'s live allocation; both advices only change
            // how its pages are backed (the collapse copies them into huge pages), never their
            // contents or validity. A refusal changes nothing and is ignored.
            unsafe {
                libc::madvise(addr, len, libc::MADV_HUGEPAGE);
                #[cfg(target_env = "gnu")]
                if collapse {
                    libc::madvise(addr, len, libc::MADV_COLLAPSE);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The advice keeps contents: arrays below, at and above a huge page, written before and
    /// read after, and written again after; reserved with the advice, then filled.
    #[test]
    fn huge_page_advice_keeps_contents() {
        let value = |i: usize| (i as u32).wrapping_mul(2654435761);
        for n in [0usize, 1, 1000, 1 << 19, 3 << 20] {
            let mut v: Vec<u32> = (0..n).map(value).collect();
            back_with_huge_pages(&v);
            assert!(v.iter().enumerate().all(|(i, &x)| x == value(i)));
            for x in v.iter_mut() {
                *x = !*x;
            }
            assert!(v.iter().enumerate().all(|(i, &x)| x == !value(i)));

            let mut w: Vec<u32> = vec_with_huge_pages(n);
            assert!(w.is_empty() && w.capacity() >= n);
            w.extend((0..n).map(value));
            back_with_huge_pages(&w);
            assert!(w.iter().enumerate().all(|(i, &x)| x == value(i)));
        }
    }
}
