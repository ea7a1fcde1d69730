//! The storage kinds a firmware user relies on: borrowed storage (`&mut S`, built in
//! place), read-only words (`RomStorage`, as `slicemask_std::rom` writes them for flash),
//! all answering exactly like an owned index; bad words are a typed error.

use slicemask::storage::{ArrayStorage, BufferStorage, RomStorage, Shape};
use slicemask::{Aabb, BinaryMasks, Error, Grid, Layout, Options, Storage};
use slicemask_std::synthetic::uniform_boxes;

const M: usize = 8;

fn grid() -> Grid<3> {
    Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), M).unwrap()
}

/// Count, and the ids in order, of every cell; and the count of a few boxes.
fn answers<S: Storage>(index: &BinaryMasks<3, S>) -> (Vec<usize>, Vec<Vec<u32>>, Vec<usize>) {
    let mut counts = Vec::new();
    let mut ids = Vec::new();
    for cell in (CellsAll { next: 0 }) {
        counts.push(index.cell(cell).unwrap().count());
        let mut got: Vec<u32> = index.cell(cell).unwrap().iter().collect();
        got.sort_unstable();
        ids.push(got);
    }
    let queries = uniform_boxes::<3>(20, 0.3, 77);
    let boxes = queries
        .iter()
        .map(|q| index.overlapping(q).unwrap().count())
        .collect();
    (counts, ids, boxes)
}

struct CellsAll {
    next: u32,
}

impl Iterator for CellsAll {
    type Item = [u32; 3];
    fn next(&mut self) -> Option<[u32; 3]> {
        let m = M as u32;
        let n = self.next;
        self.next += 1;
        (n < m * m * m).then(|| [n % m, n / m % m, n / (m * m)])
    }
}

/// Room for 256 objects in the fixed grid: the owned index every other kind is compared with.
type Owned = ArrayStorage<3, { 2 * M }, 4, 1, 4>;

fn owned_index(options: Options, boxes: &[Aabb<3>]) -> BinaryMasks<3, Owned> {
    let mut index = BinaryMasks::with_options(grid(), Owned::new(), options).unwrap();
    index.build(boxes).unwrap();
    index
}

fn every_option() -> Vec<Options> {
    let mut all = Vec::new();
    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        for summaries in [false, true] {
            for curve_ids in [false, true] {
                all.push(
                    Options::PLAIN
                        .with_layout(layout)
                        .with_summaries(summaries)
                        .with_curve_ids(curve_ids),
                );
            }
        }
    }
    all
}

#[test]
fn rom_words_answer_like_the_index_they_came_from() {
    let boxes = uniform_boxes::<3>(150, 0.15, 5);
    for options in every_option() {
        let owned = owned_index(options, &boxes);
        let (words, shape) = slicemask_std::rom::words(&grid(), options, &boxes).unwrap();
        let rom =
            BinaryMasks::open(grid(), RomStorage::new(&words, shape).unwrap(), options).unwrap();
        rom.validate().unwrap();
        assert_eq!(rom.len(), boxes.len(), "{options:?}");
        assert_eq!(answers(&rom), answers(&owned), "{options:?}");
        assert!(answers(&rom).0.iter().sum::<usize>() > 0);
    }
}

#[test]
fn rom_storage_refuses_words_of_the_wrong_length() {
    let shape = Shape {
        masks: 3 * M,
        words_per_mask: 2,
        summaries: false,
        id_map: false,
    };
    let words = vec![0u64; shape.words() - 1];
    assert_eq!(
        RomStorage::new(&words, shape).err(),
        Some(Error::BufferSize {
            expected: shape.words(),
            got: words.len()
        })
    );
    let zero_words = Shape {
        words_per_mask: 0,
        ..shape
    };
    assert!(RomStorage::new(&[], zero_words).is_err());
}

#[test]
fn rom_source_names_its_words_shape_and_options() {
    let boxes = uniform_boxes::<3>(70, 0.2, 9);
    let options = Options::PLAIN.with_summaries(true);
    let source = slicemask_std::rom::rust_source("SCENE", &grid(), options, &boxes).unwrap();
    let (words, shape) = slicemask_std::rom::words(&grid(), options, &boxes).unwrap();
    assert!(source.contains(&format!(
        "pub static SCENE_WORDS: [u64; {}] = [",
        words.len()
    )));
    assert!(source.contains(&format!(
        "masks: {}, words_per_mask: 2, summaries: true, id_map: false",
        shape.masks
    )));
    assert!(source.contains(".with_summaries(true).with_curve_ids(false)"));
    // Every word, in order.
    let written: Vec<u64> = source
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter_map(|t| t.strip_prefix("0x"))
        .map(|t| u64::from_str_radix(t, 16).unwrap())
        .collect();
    assert_eq!(written, words);
}

#[test]
fn borrowed_storage_builds_in_place_like_owned() {
    let boxes = uniform_boxes::<3>(200, 0.1, 3);
    for options in every_option() {
        let owned = owned_index(options, &boxes);
        let mut storage = Owned::new();
        {
            // The index borrows the caller's storage only in this block.
            let mut borrowed = BinaryMasks::with_options(grid(), &mut storage, options).unwrap();
            borrowed.build(&boxes).unwrap();
            assert_eq!(answers(&borrowed), answers(&owned), "{options:?}");
            borrowed.remove(3).unwrap();
            borrowed.validate().unwrap();
            assert_eq!(borrowed.len(), boxes.len() - 1);
        }
        // The words stayed in the caller's storage: reopen them.
        let reopened = BinaryMasks::open(grid(), &storage, options).unwrap();
        reopened.validate().unwrap();
        assert_eq!(reopened.len(), boxes.len() - 1);
        assert!(!reopened.contains(3));
    }
}

/// Only a storage whose word count is a constant of its type says so, through any borrow
/// of it (on bare metal that is what keeps the small paths: a wrong answer there would
/// only cost speed or flash, so it is checked here).
#[test]
fn only_array_storage_has_fixed_words() {
    // By value, so that a borrow is the storage type itself (`&S`, `&mut S`).
    fn fixed<S: Storage>(storage: S) -> bool {
        storage.fixed_words()
    }
    let mut owned = Owned::new();
    assert!(fixed(&owned));
    assert!(fixed(&mut owned));
    assert!(fixed(owned));
    let mut words = vec![0u64; BufferStorage::words_needed(3 * M, 128)];
    let mut buffer = BufferStorage::new(&mut words, 3 * M).unwrap();
    assert!(!fixed(&buffer));
    assert!(!fixed(&mut buffer));
    assert!(!fixed(buffer));
    let shape = Options::PLAIN.shape(&grid(), 128);
    let rom_words = vec![0u64; shape.words()];
    assert!(!fixed(RomStorage::new(&rom_words, shape).unwrap()));
}
