//! Scene readers: Wavefront OBJ, PLY (ASCII and binary), STL (ASCII and binary) and Eric
//! Haines' NFF (the SPD format).
//!
//! Every reader turns a file into a [`Scene`]: a flat list of [`Primitive`]s (triangles,
//! spheres, cones/cylinders) plus, for NFF, the camera, lights and background. Polygons with more
//! than three vertices are ear-clipped into triangles in their dominant plane, so concave faces
//! and keyhole faces around a hole are covered exactly.
//!
//! The readers are meant to be fed untrusted bytes: they never panic, never trust a count from a
//! header for more than a small pre-allocation, stay within the [`Limits`] given (line length,
//! primitives, vertices, corners per polygon, bytes after decompression), and report every
//! problem as a [`SceneError`] carrying the 1-based line (or, in binary data, the byte offset)
//! where it was found. Things they skip are counted in [`Scene::warnings`].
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
mod limits;
mod lines;
mod nff;
mod obj;
mod ply;
mod stl;
#[cfg(test)]
mod tests;
mod triangulate;
mod types;

pub use error::{LimitKind, Position, SceneError};
pub use limits::Limits;
pub(crate) use lines::{
    parse_error, parse_exact, parse_f32, push_checked, push_polygon, quote, LineReader, TokenReader,
};
pub use nff::{read_nff, read_nff_with};
pub use obj::{read_obj, read_obj_with};
pub use ply::{read_ply, read_ply_with};
pub use stl::{read_stl, read_stl_with};
pub use types::{Camera, Cone, Light, Primitive, Scene, Sphere, Triangle, Warnings};

/// The most elements any reader reserves up front from a count found in the input; anything
/// beyond this grows as data actually arrives.
pub(crate) const PREALLOC_CAP: usize = 1 << 16;

/// The file formats the readers understand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    /// Wavefront OBJ ([`read_obj`]).
    Obj,
    /// PLY, ASCII or binary ([`read_ply`]).
    Ply,
    /// Neutral File Format of the SPD ([`read_nff`]).
    Nff,
    /// STL, ASCII or binary ([`read_stl`]).
    Stl,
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
        } else if stem.ends_with(".stl") {
            Format::Stl
        } else {
            return None;
        };
        Some((format, gz))
    }
}

/// Reads a scene in the given format with the default [`Limits`].
pub fn read(r: impl BufRead, format: Format) -> Result<Scene, SceneError> {
    read_with(r, format, &Limits::default())
}

/// Reads a scene in the given format with the given limits.
pub fn read_with(r: impl BufRead, format: Format, limits: &Limits) -> Result<Scene, SceneError> {
    match format {
        Format::Obj => read_obj_with(r, limits),
        Format::Ply => read_ply_with(r, limits),
        Format::Nff => read_nff_with(r, limits),
        Format::Stl => read_stl_with(r, limits),
    }
}

/// Reads a scene file with the default [`Limits`], choosing the reader by extension (`.obj`,
/// `.ply`, `.nff`, `.stl`, each optionally followed by `.gz`, which is decompressed on the fly).
/// Every error is a [`SceneError::File`] naming the file.
pub fn read_path(path: &Path) -> Result<Scene, SceneError> {
    read_path_with(path, &Limits::default())
}

/// [`read_path`] with the given limits (`max_decompressed_bytes` counts the bytes after
/// decompression).
pub fn read_path_with(path: &Path, limits: &Limits) -> Result<Scene, SceneError> {
    let in_file = |error: SceneError| SceneError::File {
        path: path.to_path_buf(),
        error: Box::new(error),
    };
    let Some((format, gz)) = Format::from_path(path) else {
        return Err(in_file(SceneError::Unsupported {
            message: "cannot tell the format (expected .obj, .ply, .nff or .stl, optionally .gz)"
                .to_string(),
        }));
    };
    let file = File::open(path).map_err(|e| in_file(e.into()))?;
    let result = if gz {
        read_with(
            BufReader::new(flate2::read::GzDecoder::new(BufReader::new(file))),
            format,
            limits,
        )
    } else {
        read_with(BufReader::new(file), format, limits)
    };
    result.map_err(in_file)
}
