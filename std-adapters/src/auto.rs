//! Automatic configuration for `std` users: summarise the boxes, let the core's chooser
//! ([`slicemask::config`]) pick slices, layout, summaries and id order, and build.
//!
//! ```
//! use slicemask_std::{synthetic, GrowableMasks};
//!
//! let boxes = synthetic::uniform_boxes::<3>(10_000, 0.02, 1);
//! let (index, config) = GrowableMasks::auto_with(&boxes, &slicemask::config::Workload::BOXES)?;
//! println!("{config}"); // M per axis, layout, summaries, id order: pin it if you like
//! assert_eq!(index.len(), 10_000);
//! # Ok::<(), slicemask::Error>(())
//! ```

use slicemask::config::{choose, Config, SceneSummary, Workload};
use slicemask::{Aabb, Error};

use crate::{DefaultKernel, GrowableMasks};

/// The configuration the chooser picks for `boxes` and `workload`.
pub fn choose_for<const D: usize>(boxes: &[Aabb<D>], workload: &Workload) -> Config<D> {
    // The summary holds fixed-size histograms (a few KB per axis): keep it off the stack.
    let summary = Box::new(SceneSummary::from_boxes(boxes));
    choose(&summary, workload)
}

impl<const D: usize> GrowableMasks<D, DefaultKernel> {
    /// An index over `boxes` (object `i` gets id `i`) configured for box queries by the
    /// chooser; see [`GrowableMasks::auto_with`] to say what you will ask and to see the
    /// configuration.
    pub fn auto(boxes: &[Aabb<D>]) -> Result<Self, Error> {
        Ok(Self::auto_with(boxes, &Workload::BOXES)?.0)
    }

    /// An index over `boxes` configured for `workload`, and the configuration chosen.
    pub fn auto_with(boxes: &[Aabb<D>], workload: &Workload) -> Result<(Self, Config<D>), Error> {
        let config = choose_for(boxes, workload);
        let mut index = Self::from_config(&config, boxes.len())?;
        index.build(boxes)?;
        Ok((index, config))
    }

    /// An empty index with `config`'s grid and options and room for `capacity` objects
    /// (say a configuration printed earlier and pinned).
    pub fn from_config(config: &Config<D>, capacity: usize) -> Result<Self, Error> {
        Self::build_empty(
            config.grid()?,
            capacity.max(1),
            config.options,
            DefaultKernel::default(),
        )
    }
}
