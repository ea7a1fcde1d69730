//! bitvec interop: masks and query results as `BitSlice`s, and back.

use bitvec::prelude::{BitSlice, BitVec, Lsb0};
use slicemask::{Aabb, BinaryMasks, Error, Kernel, Storage};

/// A mask's words read as bits: bit `i` is object `i` (`Lsb0` order within each word).
pub fn mask_bits(words: &[u64]) -> &BitSlice<u64, Lsb0> {
    BitSlice::from_slice(words)
}

/// The words of a bit vector, ready to use as a mask (the last word zero-padded).
pub fn bits_to_words(bits: &BitSlice<u64, Lsb0>) -> Vec<u64> {
    let mut out = BitVec::<u64, Lsb0>::from_bitslice(bits);
    out.set_uninitialized(false);
    out.into_vec()
}

/// Query results as bit vectors, one bit per object slot.
pub trait MaskBits<const D: usize> {
    /// The candidates of a cell.
    fn cell_bits(&self, cell: [u32; D]) -> Result<BitVec<u64, Lsb0>, Error>;
    /// The candidates of a box.
    fn box_bits(&self, query: &Aabb<D>) -> Result<BitVec<u64, Lsb0>, Error>;
}

impl<const D: usize, S: Storage, K: Kernel> MaskBits<D> for BinaryMasks<D, S, K> {
    fn cell_bits(&self, cell: [u32; D]) -> Result<BitVec<u64, Lsb0>, Error> {
        let mut words = vec![0; self.words_per_mask()];
        self.cell(cell)?.write_mask(&mut words)?;
        Ok(BitVec::from_vec(words))
    }
    fn box_bits(&self, query: &Aabb<D>) -> Result<BitVec<u64, Lsb0>, Error> {
        let mut words = vec![0; self.words_per_mask()];
        self.overlapping(query)?.write_mask(&mut words)?;
        Ok(BitVec::from_vec(words))
    }
}
