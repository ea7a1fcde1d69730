//! What can go wrong getting a scene ready for rays and rendering it.

use std::fmt;
use std::path::PathBuf;

use slicemask::Error;
use slicemask_std::scene::SceneError;

/// Why a scene could not be made ready for rays ([`RayScene::new`](super::RayScene::new),
/// [`grid_for`](super::grid_for), [`View::new`](super::View::new)).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PrepError {
    /// The scene has no primitive, so there are no bounds to put a grid on.
    NoGeometry,
    /// The grid over the scene's bounds was refused (e.g. bounds at the edge of `f32`).
    Grid(Error),
    /// The camera's `from`, `at` and `up` do not span a view (coincident points, `up`
    /// along the line of sight, or non-finite values).
    DegenerateCamera,
    /// The scene's extent on an axis (padded or not) does not fit `f32`.
    ExtentOverflow {
        /// The axis.
        axis: usize,
        /// Low end of the extent.
        lo: f32,
        /// High end of the extent.
        hi: f32,
    },
    /// The scene is too large to place a framing camera's eye in `f32`.
    CameraTooLarge {
        /// Low corner of the scene's bounds.
        lo: [f32; 3],
        /// High corner of the scene's bounds.
        hi: [f32; 3],
    },
}

impl fmt::Display for PrepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PrepError::NoGeometry => f.write_str("the scene has no geometry"),
            PrepError::Grid(e) => write!(f, "no grid over the scene's bounds: {e}"),
            PrepError::DegenerateCamera => {
                f.write_str("the camera's from, at and up do not make a view")
            }
            PrepError::ExtentOverflow { axis, lo, hi } => write!(
                f,
                "the scene's extent on axis {axis} ({lo} to {hi}) overflows f32; the grid needs a finite size"
            ),
            PrepError::CameraTooLarge { lo, hi } => write!(
                f,
                "the scene (bounds {lo:?} to {hi:?}) is too large to place a camera in f32"
            ),
        }
    }
}

impl std::error::Error for PrepError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PrepError::Grid(e) => Some(e),
            _ => None,
        }
    }
}

/// Why `slicemask render` failed; every variant names the scene or file it was about.
#[derive(Debug)]
#[non_exhaustive]
pub enum RenderError {
    /// The scene file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// What the reader said.
        source: SceneError,
    },
    /// The scene could not be made ready for rays.
    Prepare {
        /// The scene (file name, or the built-in one).
        scene: String,
        /// Why.
        source: PrepError,
    },
    /// An index over the scene could not be built.
    Index {
        /// The scene.
        scene: String,
        /// Which structure: `"BM build"`, `"ray summaries"`.
        what: &'static str,
        /// Why.
        source: Error,
    },
    /// The output image could not be created or written.
    Write {
        /// The PNG file.
        path: PathBuf,
        /// What the file system or the encoder said.
        source: std::io::Error,
    },
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            // The readers' errors start with the file's name already.
            RenderError::Read { source, .. } => write!(f, "{source}"),
            RenderError::Prepare { scene, source } => write!(f, "{scene}: {source}"),
            RenderError::Index {
                scene,
                what,
                source,
            } => write!(f, "{scene}: {what}: {source}"),
            RenderError::Write { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for RenderError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RenderError::Read { source, .. } => Some(source),
            RenderError::Prepare { source, .. } => Some(source),
            RenderError::Index { source, .. } => Some(source),
            RenderError::Write { source, .. } => Some(source),
        }
    }
}
