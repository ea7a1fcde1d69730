//! Serde support the derives cannot give: `serde` implements its traits for arrays of
//! lengths 0 to 32 only, not for `[T; D]` with a const `D`, so array fields go through
//! `#[serde(with = "crate::serde_arrays")]` as tuples of `D` elements (a JSON array).
//! Grids deserialize through [`GridFields`] and [`Grid::new`], so a bad grid is an error.

use core::fmt;
use core::marker::PhantomData;

use serde::de::{Error as _, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{Aabb, Error, Grid};

/// Writes `array` as a tuple of its `N` elements.
pub(crate) fn serialize<S: Serializer, T: Serialize, const N: usize>(
    array: &[T; N],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    let mut tuple = serializer.serialize_tuple(N)?;
    for element in array {
        tuple.serialize_element(element)?;
    }
    tuple.end()
}

/// Reads a tuple of exactly `N` elements.
pub(crate) fn deserialize<'de, De, T, const N: usize>(deserializer: De) -> Result<[T; N], De::Error>
where
    De: Deserializer<'de>,
    T: Deserialize<'de> + Copy + Default,
{
    deserializer.deserialize_tuple(N, ArrayVisitor::<T, N>(PhantomData))
}

struct ArrayVisitor<T, const N: usize>(PhantomData<T>);

impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Visitor<'de>
    for ArrayVisitor<T, N>
{
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of {N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
        let mut out = [T::default(); N];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(i, &self))?;
        }
        // A longer sequence is as wrong as a shorter one: the axis count is part of the type.
        if seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
            return Err(A::Error::invalid_length(N.saturating_add(1), &self));
        }
        Ok(out)
    }
}

/// A grid as written: its domain and slices, checked by [`Grid::new`] when read.
#[derive(Serialize, Deserialize)]
#[serde(rename = "Grid")]
pub(crate) struct GridFields<const D: usize> {
    domain: Aabb<D>,
    #[serde(with = "self")]
    slices: [u32; D],
}

impl<const D: usize> From<Grid<D>> for GridFields<D> {
    fn from(grid: Grid<D>) -> Self {
        Self {
            domain: *grid.domain(),
            slices: grid.slices(),
        }
    }
}

impl<const D: usize> TryFrom<GridFields<D>> for Grid<D> {
    type Error = Error;

    fn try_from(fields: GridFields<D>) -> Result<Self, Error> {
        // A count that does not fit `usize` is past every limit; `Grid::new` says so.
        let slices = fields
            .slices
            .map(|m| usize::try_from(m).unwrap_or(usize::MAX));
        Grid::new(fields.domain, slices)
    }
}
