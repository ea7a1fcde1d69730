//! # slicemask-wasm: Binary Masks for JavaScript
//!
//! The growable index of `slicemask-std` and its broad phase, exported through
//! wasm-bindgen for the npm package in `npm/` (whose ES module loader picks the simd128
//! or the baseline build and whose `.d.ts` types everything here). Every call takes and
//! returns whole batches as typed arrays, because crossing the JS boundary once per box
//! would cost more than the index saves. A box of dimension `D` is `2·D` numbers: the low
//! corner, then the high one. Errors are thrown as JS `Error`s carrying the core's
//! message; the index is unchanged after any of them.
//!
//! The checking and batching is in [`batch`] (plain Rust, tested natively); this file
//! only converts to wasm-bindgen types and picks the dimension.
#![forbid(unsafe_code)]

pub mod batch;

use batch::{Events, Failure, Masks};
use slicemask::{IdOrder, Layout, Options};
use wasm_bindgen::prelude::*;

/// A value in 2D or 3D: the dimension is chosen at run time in JS.
#[derive(Clone, Debug)]
enum Dims<A, B> {
    Two(A),
    Three(B),
}

/// Runs `$body` with `$name` bound to the 2D or the 3D value.
macro_rules! each_dim {
    ($value:expr, $name:ident => $body:expr) => {
        match $value {
            Dims::Two($name) => $body,
            Dims::Three($name) => $body,
        }
    };
}

/// The 2D or the 3D value `$make` gives (the same expression, typed once per dimension)
/// for `dims` 2 or 3; returns the `dims` error from the enclosing function otherwise.
macro_rules! by_dims {
    ($dims:expr, $make:expr $(,)?) => {
        match $dims {
            2 => Dims::Two($make),
            3 => Dims::Three($make),
            dims => return Err(bad_dims(dims)),
        }
    };
}

impl<A, B> Dims<A, B> {
    /// 2 or 3.
    fn count(&self) -> u32 {
        match self {
            Dims::Two(_) => 2,
            Dims::Three(_) => 3,
        }
    }
}

fn thrown(failure: Failure) -> JsError {
    JsError::new(&failure.0)
}

fn bad_dims(dims: u32) -> JsError {
    JsError::new(&format!("dims: 2 or 3, got {dims}"))
}

/// The name of the word kernel this build runs (`simd128` or `scalar`).
#[wasm_bindgen]
pub fn backend() -> String {
    slicemask_simd::Backend::best().name().to_string()
}

/// A growable Binary Masks index with every object's box (ids are reused after removal).
#[wasm_bindgen]
pub struct Index {
    inner: Dims<Masks<2>, Masks<3>>,
}

#[wasm_bindgen]
impl Index {
    /// An empty index over `domain` (`2·dims` numbers) with `slices` per axis; `id_order`
    /// is `hilbert`, `morton` or `sweep` (sweep turns curve ids on: fast self pairs).
    #[wasm_bindgen(constructor)]
    pub fn new(
        dims: u32,
        domain: &[f32],
        slices: &[u32],
        summaries: bool,
        curve_ids: bool,
        prefix_suffix: bool,
        id_order: &str,
    ) -> Result<Index, JsError> {
        let (id_order, sweep_ids) = match id_order {
            "hilbert" => (IdOrder::Hilbert, false),
            "morton" => (IdOrder::Morton, false),
            "sweep" => (IdOrder::Sweep, true),
            other => {
                return Err(JsError::new(&format!(
                    "idOrder: \"hilbert\", \"morton\" or \"sweep\", got {other:?}"
                )))
            }
        };
        let layout = if prefix_suffix {
            Layout::PrefixSuffix
        } else {
            Layout::Slices
        };
        let options = Options::PLAIN
            .with_layout(layout)
            .with_summaries(summaries)
            .with_curve_ids(curve_ids || sweep_ids)
            .with_id_order(id_order);
        let inner = by_dims!(
            dims,
            batch::grid_from(domain, slices)
                .and_then(|g| Masks::new(g, options))
                .map_err(thrown)?,
        );
        Ok(Index { inner })
    }

    /// An index over `boxes` (ids `0..n`) with the grid and options the core's chooser
    /// picks for `workload` (`"boxes"`, `"pairs"` or `"cells"`).
    pub fn auto(dims: u32, boxes: &[f32], workload: &str) -> Result<Index, JsError> {
        let workload = batch::workload_named(workload).map_err(thrown)?;
        let inner = by_dims!(dims, Masks::auto(boxes, &workload).map_err(thrown)?);
        Ok(Index { inner })
    }

    /// 2 or 3.
    #[wasm_bindgen(getter)]
    pub fn dims(&self) -> u32 {
        self.inner.count()
    }

    /// The number of live objects.
    #[wasm_bindgen(getter)]
    pub fn len(&self) -> u32 {
        each_dim!(&self.inner, m => m.index().len() as u32)
    }

    /// Whether the index holds no object.
    #[wasm_bindgen(js_name = isEmpty)]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Object slots before the index grows.
    #[wasm_bindgen(getter)]
    pub fn capacity(&self) -> u32 {
        each_dim!(&self.inner, m => m.index().capacity() as u32)
    }

    /// Slices per axis.
    #[wasm_bindgen(getter)]
    pub fn slices(&self) -> Vec<u32> {
        each_dim!(&self.inner, m => m.index().grid().slices().to_vec())
    }

    /// The grid's domain (`2·dims` numbers: low corner, high corner).
    #[wasm_bindgen(getter)]
    pub fn domain(&self) -> Vec<f32> {
        each_dim!(&self.inner, m => batch::flat_box(m.index().grid().domain()))
    }

    /// What the chooser picked (automatic indexes only).
    #[wasm_bindgen(getter)]
    pub fn config(&self) -> Option<String> {
        each_dim!(&self.inner, m => m.config().map(str::to_string))
    }

    /// Adds the boxes; returns their ids.
    pub fn insert(&mut self, boxes: &[f32]) -> Result<Vec<u32>, JsError> {
        each_dim!(&mut self.inner, m => m.insert(boxes)).map_err(thrown)
    }

    /// Replaces the contents with the boxes, object `i` getting id `i`.
    pub fn build(&mut self, boxes: &[f32]) -> Result<(), JsError> {
        each_dim!(&mut self.inner, m => m.build(boxes)).map_err(thrown)
    }

    /// Gives object `ids[i]` box `i`.
    #[wasm_bindgen(js_name = "move")]
    pub fn move_to(&mut self, ids: &[u32], boxes: &[f32]) -> Result<(), JsError> {
        each_dim!(&mut self.inner, m => m.move_to(ids, boxes)).map_err(thrown)
    }

    /// Removes the objects.
    pub fn remove(&mut self, ids: &[u32]) -> Result<(), JsError> {
        each_dim!(&mut self.inner, m => m.remove(ids)).map_err(thrown)
    }

    /// With curve ids, gives the objects new slots along their curve from their current
    /// boxes (ids stay): restores fast pairs after many moves.
    pub fn reorder(&mut self) -> Result<(), JsError> {
        each_dim!(&mut self.inner, m => m.reorder()).map_err(thrown)
    }

    /// The axis the slots are in sweep order along, if they are.
    #[wasm_bindgen(getter, js_name = sweepAxis)]
    pub fn sweep_axis(&self) -> Option<u32> {
        each_dim!(&self.inner, m => m.sweep_axis().map(|a| a as u32))
    }

    /// Objects overlapping the query box (exactly, or the mask candidates).
    #[wasm_bindgen(js_name = queryBox)]
    pub fn query_box(&self, query: &[f32], exact: bool) -> Result<Vec<u32>, JsError> {
        each_dim!(&self.inner, m => m.query_box(query, exact)).map_err(thrown)
    }

    /// Many box queries in one call.
    #[wasm_bindgen(js_name = queryBoxes)]
    pub fn query_boxes(&self, queries: &[f32], exact: bool) -> Result<BoxHits, JsError> {
        let (offsets, ids) =
            each_dim!(&self.inner, m => m.query_boxes(queries, exact)).map_err(thrown)?;
        Ok(BoxHits { offsets, ids })
    }

    /// The number of objects each query box overlaps exactly.
    #[wasm_bindgen(js_name = countBoxes)]
    pub fn count_boxes(&self, queries: &[f32]) -> Result<Vec<u32>, JsError> {
        each_dim!(&self.inner, m => m.count_boxes(queries)).map_err(thrown)
    }

    /// The candidates of one cell.
    #[wasm_bindgen(js_name = queryCell)]
    pub fn query_cell(&self, cell: &[u32]) -> Result<Vec<u32>, JsError> {
        each_dim!(&self.inner, m => m.query_cell(cell)).map_err(thrown)
    }

    /// Self pairs, flat `[a0, b0, a1, b1, ...]` with `a < b`.
    pub fn pairs(&self, exact: bool) -> Vec<u32> {
        each_dim!(&self.inner, m => m.pairs(exact))
    }

    /// The number of exactly overlapping pairs.
    #[wasm_bindgen(js_name = countPairs)]
    pub fn count_pairs(&self) -> u32 {
        each_dim!(&self.inner, m => m.count_pairs() as u32)
    }

    /// Object `id`'s box.
    #[wasm_bindgen(js_name = boxOf)]
    pub fn box_of(&self, id: u32) -> Result<Vec<f32>, JsError> {
        each_dim!(&self.inner, m => m.box_of(id)).map_err(thrown)
    }

    /// The live ids, ascending.
    pub fn ids(&self) -> Vec<u32> {
        each_dim!(&self.inner, m => m.ids())
    }

    /// Throws if the index is inconsistent (the core's check, and masks against boxes).
    pub fn validate(&self) -> Result<(), JsError> {
        each_dim!(&self.inner, m => m.validate()).map_err(thrown)
    }
}

/// The answers of many box queries: query `q`'s ids are `ids[offsets[q]..offsets[q + 1]]`.
#[wasm_bindgen]
pub struct BoxHits {
    offsets: Vec<u32>,
    ids: Vec<u32>,
}

#[wasm_bindgen]
impl BoxHits {
    /// `n + 1` offsets into `ids`.
    #[wasm_bindgen(getter)]
    pub fn offsets(&self) -> Vec<u32> {
        self.offsets.clone()
    }

    /// Every query's ids back to back.
    #[wasm_bindgen(getter)]
    pub fn ids(&self) -> Vec<u32> {
        self.ids.clone()
    }
}

/// Pair events over a fixed set of moving objects `0..n`.
#[wasm_bindgen]
pub struct BroadPhase {
    inner: Dims<Events<2>, Events<3>>,
}

#[wasm_bindgen]
impl BroadPhase {
    /// A broad phase over `domain` with `slices` per axis and the `boxes` (ids `0..n`).
    #[wasm_bindgen(constructor)]
    pub fn new(
        dims: u32,
        domain: &[f32],
        slices: &[u32],
        boxes: &[f32],
    ) -> Result<BroadPhase, JsError> {
        let inner = by_dims!(
            dims,
            batch::grid_from(domain, slices)
                .and_then(|g| Events::new(g, boxes))
                .map_err(thrown)?,
        );
        Ok(BroadPhase { inner })
    }

    /// A broad phase with the grid the core's chooser picks for moving boxes and pairs.
    pub fn auto(dims: u32, boxes: &[f32]) -> Result<BroadPhase, JsError> {
        let inner = by_dims!(dims, Events::auto(boxes).map_err(thrown)?);
        Ok(BroadPhase { inner })
    }

    /// 2 or 3.
    #[wasm_bindgen(getter)]
    pub fn dims(&self) -> u32 {
        self.inner.count()
    }

    /// The number of objects.
    #[wasm_bindgen(getter)]
    pub fn len(&self) -> u32 {
        each_dim!(&self.inner, e => e.len() as u32)
    }

    /// Whether there are no objects.
    #[wasm_bindgen(js_name = isEmpty)]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Slices per axis.
    #[wasm_bindgen(getter)]
    pub fn slices(&self) -> Vec<u32> {
        each_dim!(&self.inner, e => e.grid().slices().to_vec())
    }

    /// The grid's domain (`2·dims` numbers: low corner, high corner).
    #[wasm_bindgen(getter)]
    pub fn domain(&self) -> Vec<f32> {
        each_dim!(&self.inner, e => batch::flat_box(e.grid().domain()))
    }

    /// What the chooser picked (automatic broad phases only).
    #[wasm_bindgen(getter)]
    pub fn config(&self) -> Option<String> {
        each_dim!(&self.inner, e => e.config().map(str::to_string))
    }

    /// Moves object `ids[i]` to box `i` and returns the pairs that started and stopped.
    pub fn step(&mut self, ids: &[u32], boxes: &[f32]) -> Result<PairEvents, JsError> {
        let (started, stopped) =
            each_dim!(&mut self.inner, e => e.step(ids, boxes)).map_err(thrown)?;
        Ok(PairEvents { started, stopped })
    }

    /// Every overlapping pair now, flat and sorted.
    pub fn pairs(&self) -> Vec<u32> {
        each_dim!(&self.inner, e => e.pairs())
    }

    /// Throws if the broad phase is inconsistent.
    pub fn validate(&self) -> Result<(), JsError> {
        each_dim!(&self.inner, e => e.validate()).map_err(thrown)
    }
}

/// What one [`BroadPhase::step`] changed, pairs flat `[a0, b0, ...]` with `a < b`.
#[wasm_bindgen]
pub struct PairEvents {
    started: Vec<u32>,
    stopped: Vec<u32>,
}

#[wasm_bindgen]
impl PairEvents {
    /// Pairs overlapping now that did not before.
    #[wasm_bindgen(getter)]
    pub fn started(&self) -> Vec<u32> {
        self.started.clone()
    }

    /// Pairs that overlapped before and do not now.
    #[wasm_bindgen(getter)]
    pub fn stopped(&self) -> Vec<u32> {
        self.stopped.clone()
    }
}
