//! A small in-place sort for the curve keys of `build`/`reorder`: a heapsort, `O(n log n)`
//! without extra memory, a few hundred bytes of code and no panic path (the standard
//! `sort_unstable` carries a panic for inconsistent orders and several KiB of code, and is
//! linked wherever `build` is, curve ids used or not).

/// Sorts in place: a heapsort, small, without the standard sort's panic on an
/// inconsistent order and without its code size (it is linked wherever `build` is).
pub(crate) fn heapsort(v: &mut [u64]) {
    for root in (0..v.len() / 2).rev() {
        sift_down(v, root);
    }
    for end in (1..v.len()).rev() {
        let Some((last, heap)) = v.get_mut(..=end).and_then(|h| h.split_last_mut()) else {
            break;
        };
        if let Some(first) = heap.first_mut() {
            core::mem::swap(first, last);
        }
        sift_down(heap, 0);
    }
}

/// Moves `v[root]` down its max-heap until both children are no larger.
fn sift_down(v: &mut [u64], mut root: usize) {
    loop {
        let left = root.saturating_mul(2).saturating_add(1);
        let Some(&l) = v.get(left) else { return };
        let (child, c) = match v.get(left + 1) {
            Some(&r) if r > l => (left + 1, r),
            _ => (left, l),
        };
        let Some(&r) = v.get(root) else { return };
        if r >= c {
            return;
        }
        if let Some(x) = v.get_mut(root) {
            *x = c;
        }
        if let Some(x) = v.get_mut(child) {
            *x = r;
        }
        root = child;
    }
}

#[cfg(test)]
mod tests {
    use super::heapsort;

    /// A reference: insertion sort.
    fn insertion_sorted<const N: usize>(mut v: [u64; N]) -> [u64; N] {
        for i in 1..N {
            let mut j = i;
            while j > 0 && v[j - 1] > v[j] {
                v.swap(j - 1, j);
                j -= 1;
            }
        }
        v
    }

    #[test]
    fn sorts_like_a_reference() {
        let mut x = 0x2012_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for round in 0..200 {
            let mut v = [0u64; 37];
            for w in v.iter_mut() {
                // Few distinct values in some rounds, so ties are exercised.
                *w = if round % 2 == 0 { next() } else { next() % 5 };
            }
            let want = insertion_sorted(v);
            let n = round % 38;
            let mut got = v;
            heapsort(&mut got[..n]);
            let mut expect_prefix = [0u64; 37];
            expect_prefix[..n].copy_from_slice(&v[..n]);
            let expect_prefix = insertion_sorted(expect_prefix);
            // Sorting the first n leaves the rest alone and sorts the prefix.
            assert_eq!(got[n..], v[n..]);
            let zeros = 37 - n;
            assert_eq!(got[..n], expect_prefix[zeros..]);
            if n == 37 {
                assert_eq!(got, want);
            }
        }
    }

    #[test]
    fn empty_and_single() {
        let mut none: [u64; 0] = [];
        heapsort(&mut none);
        let mut one = [7u64];
        heapsort(&mut one);
        assert_eq!(one, [7]);
    }
}
