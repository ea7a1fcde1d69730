//! # slicemask-std: slicemask for `std` users
//!
//! One dependency for the fast path: the core's [`BinaryMasks`](slicemask::BinaryMasks)
//! with the runtime-dispatched SIMD kernel of `slicemask-simd`, plus
//! - [`GrowableMasks`]: capacity and subdivisions chosen at run time, growing on demand;
//! - [`baseline`]: the paper's SS and RM methods and a brute-force oracle, same trait;
//! - [`bits`]: bitvec interop;
//! - [`scene`]: OBJ, PLY (gzipped too) and NFF readers;
//! - [`synthetic`]: seeded scenes;
//! - [`ray_grid`]: rays through SS (3D-DDA with mailboxing), to compare with BM's rays;
//!
//! The `slicemask` command line (main job, report, `render`) is the `slicemask-cli` crate.

pub mod baseline;
pub mod bits;
mod growable;
pub mod ray_grid;
pub mod rom;
pub mod scene;
pub mod synthetic;

pub use growable::{GrowableMasks, VecStorage};
pub use slicemask::*;

/// The kernel the std adapters use by default: the best backend the CPU has, detected once.
pub type DefaultKernel = slicemask_simd::Dispatched;

/// Name of the environment variable that forces a backend (e.g. `SLICEMASK_BACKEND=avx2`).
pub const BACKEND_ENV: &str = "SLICEMASK_BACKEND";

/// Applies [`BACKEND_ENV`] if set: forces that backend, or says why it cannot.
pub fn backend_from_env() -> Result<Option<slicemask_simd::Backend>, String> {
    let Ok(name) = std::env::var(BACKEND_ENV) else {
        return Ok(None);
    };
    let backend = slicemask_simd::Backend::from_name(&name).ok_or_else(|| {
        let known: Vec<&str> = slicemask_simd::Backend::ALL
            .iter()
            .map(|b| b.name())
            .collect();
        format!(
            "{BACKEND_ENV}={name}: unknown backend (known: {})",
            known.join(", ")
        )
    })?;
    slicemask_simd::Dispatched::force(backend).map_err(|e| format!("{BACKEND_ENV}={name}: {e}"))?;
    Ok(Some(backend))
}
