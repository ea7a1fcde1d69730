//! # slicemask-std: slicemask for `std` users
//!
//! One dependency for the fast path: the core's [`BinaryMasks`]
//! with the runtime-dispatched SIMD kernel of `slicemask-simd`, plus
//! - [`GrowableMasks`]: capacity and subdivisions chosen at run time, growing on demand;
//! - [`auto`]: `GrowableMasks::auto(&boxes)`, the configuration chosen for the scene;
//! - [`baseline`]: the paper's SS and RM methods and a brute-force oracle behind one
//!   harness trait, [`SpatialIndex`], which BM implements too;
//! - [`broad_phase`]: pair events per frame, and self pairs on all cores;
//! - [`scene`]: OBJ, PLY (gzipped too) and NFF readers;
//! - [`synthetic`]: seeded scenes;
//! - [`ray_grid`]: rays through SS (3D-DDA with mailboxing), to compare with BM's rays;
//!
//! The `slicemask` command line (main job, report, `render`) is the `slicemask-cli` crate.
#![deny(missing_docs)]

pub mod auto;
pub mod baseline;
pub mod broad_phase;
mod growable;
pub mod ray_grid;
pub mod rom;
pub mod scene;
#[cfg(feature = "serde")]
pub mod snapshot;
pub mod synthetic;

pub use baseline::{IdVisitor, PairVisitor, SpatialIndex};
pub use growable::{GrowableMasks, VecStorage};
/// The core types a std user builds and queries with, so one dependency suffices for the
/// fast path; everything else is under [`slicemask`] itself.
pub use slicemask::{Aabb, BinaryMasks, Error, Grid, Layout, ObjectId, Options};

/// The kernel the std adapters use by default: the best backend the CPU has, detected once.
pub type DefaultKernel = slicemask_simd::Dispatched;

/// The index inside a [`GrowableMasks`], over a `Vec` of words with the dispatched kernel
/// (what [`GrowableMasks::as_inner`] returns).
pub type VecMasks<const D: usize, K = DefaultKernel> = slicemask::BinaryMasks<D, VecStorage, K>;

/// Name of the environment variable that forces a backend (e.g. `SLICEMASK_BACKEND=avx2`).
pub const BACKEND_ENV: &str = "SLICEMASK_BACKEND";

/// Why [`backend_from_env`] could not apply [`BACKEND_ENV`].
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum BackendError {
    /// The variable names no backend this library knows.
    Unknown {
        /// The value of the variable.
        name: String,
    },
    /// The backend exists but this build or CPU cannot run it.
    Unavailable(slicemask_simd::UnavailableBackend),
}

impl std::fmt::Display for BackendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BackendError::Unknown { name } => {
                write!(f, "{BACKEND_ENV}={name}: unknown backend (known: ")?;
                for (i, backend) in slicemask_simd::Backend::ALL.iter().enumerate() {
                    let comma = if i == 0 { "" } else { ", " };
                    write!(f, "{comma}{}", backend.name())?;
                }
                f.write_str(")")
            }
            BackendError::Unavailable(e) => write!(f, "{BACKEND_ENV}={}: {e}", e.0.name()),
        }
    }
}

impl std::error::Error for BackendError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            BackendError::Unavailable(e) => Some(e),
            BackendError::Unknown { .. } => None,
        }
    }
}

/// Applies [`BACKEND_ENV`] if set: forces that backend and returns it, or says why it
/// cannot; `Ok(None)` when the variable is unset (the detected backend stays).
pub fn backend_from_env() -> Result<Option<slicemask_simd::Backend>, BackendError> {
    let Ok(name) = std::env::var(BACKEND_ENV) else {
        return Ok(None);
    };
    let backend = slicemask_simd::Backend::from_name(&name)
        .ok_or_else(|| BackendError::Unknown { name: name.clone() })?;
    slicemask_simd::Dispatched::force(backend).map_err(BackendError::Unavailable)?;
    Ok(Some(backend))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backend_errors_name_the_value_and_the_choices() {
        let unknown = BackendError::Unknown {
            name: "sse9".into(),
        };
        let message = unknown.to_string();
        assert!(message.starts_with("SLICEMASK_BACKEND=sse9: unknown backend"));
        for backend in slicemask_simd::Backend::ALL {
            assert!(
                message.contains(backend.name()),
                "{message} lists {backend}"
            );
        }
        let scalar = slicemask_simd::Backend::ALL[0];
        let unavailable = BackendError::Unavailable(slicemask_simd::UnavailableBackend(scalar));
        assert!(unavailable
            .to_string()
            .starts_with(&format!("SLICEMASK_BACKEND={}: ", scalar.name())));
    }
}
