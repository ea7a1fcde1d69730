//! `PartialEq` of indexes and storages: equal when the same objects sit in the same slots,
//! whatever the storage kind; different as soon as one word differs.

use slicemask::storage::BufferStorage;
use slicemask::{Aabb, BinaryMasks, FixedMasks, Grid};

fn grid() -> Grid<3> {
    Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 8).expect("valid grid")
}

fn boxes() -> [Aabb<3>; 3] {
    [
        Aabb::new([0.10, 0.10, 0.10], [0.20, 0.20, 0.20]),
        Aabb::new([0.15, 0.12, 0.05], [0.40, 0.30, 0.20]),
        Aabb::new([0.70, 0.70, 0.70], [0.90, 0.90, 0.90]),
    ]
}

#[test]
fn array_indexes_equal_by_contents() {
    let mut a = FixedMasks::<3, 8, 1>::new(grid(), Default::default()).expect("index");
    let mut b = FixedMasks::<3, 8, 1>::new(grid(), Default::default()).expect("index");
    assert!(a == b, "two empty indexes over one grid");
    a.build(&boxes()).expect("build");
    assert!(a != b, "three objects against none");
    b.build(&boxes()).expect("build");
    assert!(a == b, "the same boxes built in the same order");

    // Remove and reinsert: the same box comes back in the same (lowest free) slot.
    let id = a.insert(&Aabb::new([0.5; 3], [0.6; 3])).expect("insert");
    assert!(a != b, "one more object");
    a.remove(id).expect("remove");
    assert!(a == b, "removing it restores every word");

    let moved = FixedMasks::<3, 8, 1>::new(grid(), Default::default());
    let mut moved = moved.expect("index");
    let mut shifted = boxes();
    shifted[2] = Aabb::new([0.60, 0.70, 0.70], [0.90, 0.90, 0.90]);
    moved.build(&shifted).expect("build");
    assert!(moved != b, "one object in other slices");

    let a_storage = a.into_storage();
    let b_storage = b.into_storage();
    assert!(
        a_storage == b_storage,
        "the storages of equal indexes are equal"
    );
    assert!(
        a_storage == a_storage.clone(),
        "a cloned array storage is equal"
    );
}

#[test]
fn buffer_indexes_equal_by_words_not_by_buffer() {
    let words = BufferStorage::words_needed(grid().total_slices(), 64);
    let mut first = vec![0u64; words];
    let mut second = vec![0u64; words];
    // The indexes borrow the buffers; the block ends the borrows before the words are read.
    {
        let mut a = BinaryMasks::new(
            grid(),
            BufferStorage::new(&mut first, grid().total_slices()).expect("buffer"),
        )
        .expect("index");
        let mut b = BinaryMasks::new(
            grid(),
            BufferStorage::new(&mut second, grid().total_slices()).expect("buffer"),
        )
        .expect("index");
        a.build(&boxes()).expect("build");
        assert!(a != b, "three objects against none");
        b.build(&boxes()).expect("build");
        assert!(a == b, "two buffers holding the same words");
        b.remove(1).expect("remove");
        assert!(a != b, "one object removed from one of them");
    }
    assert_ne!(first, second, "the words differ, as the comparison said");
}
