//! Scene readers: Wavefront OBJ, ASCII PLY and Eric Haines' NFF (the SPD format).
//!
//! Every reader turns a text file into a [`Scene`]: a flat list of [`Primitive`]s (triangles,
//! spheres, cones/cylinders) plus, for NFF, the camera, lights and background. Polygons with more
//! than three vertices are split into a fan of triangles around their first vertex.
//!
//! The readers are meant to be fed untrusted bytes: they never panic, never trust a count from a
//! header for more than a small pre-allocation, and report every problem as a [`SceneError`]
//! carrying the 1-based line number where it was found.
//!
//! ```
//! use slicemask_std::scene::read_obj;
//!
//! let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
//! let scene = read_obj(text.as_bytes()).unwrap();
//! assert_eq!(scene.triangle_count(), 2);
//! let b = scene.bounds().unwrap();
//! assert_eq!((b.lo, b.hi), ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]));
//! ```

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

mod error;
mod lines;
mod nff;
mod obj;
mod ply;
#[cfg(test)]
mod tests;
mod types;

pub use error::SceneError;
pub(crate) use lines::{
    parse_error, parse_exact, parse_f32, push_checked, push_fan, quote, LineReader, TokenReader,
};
pub use nff::read_nff;
pub use obj::read_obj;
pub use ply::read_ply;
pub use types::{Camera, Cone, Light, Primitive, Scene, Sphere, Triangle};

/// The most elements any reader reserves up front from a count found in the input; anything
/// beyond this grows as data actually arrives.
pub(crate) const PREALLOC_CAP: usize = 1 << 16;

/// The file formats the readers understand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ ([`read_obj`]).
    Obj,
    /// ASCII PLY ([`read_ply`]).
    Ply,
    /// Neutral File Format of the SPD ([`read_nff`]).
    Nff,
}

impl Format {
    /// The format named by a path's extension (case-insensitive), looking through a trailing
    /// `.gz`; the flag says whether the file is gzipped. `None` for an unknown extension.
    pub fn from_path(path: &Path) -> Option<(Format, bool)> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        let (stem, gz) = match name.strip_suffix(".gz") {
            Some(stem) => (stem, true),
            None => (name.as_str(), false),
        };
        let format = if stem.ends_with(".obj") {
            Format::Obj
        } else if stem.ends_with(".ply") {
            Format::Ply
        } else if stem.ends_with(".nff") {
            Format::Nff
        } else {
            return None;
        };
        Some((format, gz))
    }
}

/// Reads a scene in the given format.
pub fn read(r: impl BufRead, format: Format) -> Result<Scene, SceneError> {
    match format {
        Format::Obj => read_obj(r),
        Format::Ply => read_ply(r),
        Format::Nff => read_nff(r),
    }
}

/// Reads a scene file, choosing the reader by extension (`.obj`, `.ply`, `.nff`, each optionally
/// followed by `.gz`, which is decompressed on the fly).
pub fn read_path(path: &Path) -> Result<Scene, SceneError> {
    let Some((format, gz)) = Format::from_path(path) else {
        return Err(SceneError::Unsupported {
            message: format!(
                "cannot tell the format of {} (expected .obj, .ply or .nff, optionally .gz)",
                path.display()
            ),
        });
    };
    let file = File::open(path)?;
    if gz {
        read(
            BufReader::new(flate2::read::GzDecoder::new(BufReader::new(file))),
            format,
        )
    } else {
        read(BufReader::new(file), format)
    }
}
