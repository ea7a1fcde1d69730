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

use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::path::Path;

use slicemask::Aabb;

mod nff;
mod obj;
mod ply;

pub use nff::read_nff;
pub use obj::read_obj;
pub use ply::read_ply;

/// The most elements any reader reserves up front from a count found in the input; anything
/// beyond this grows as data actually arrives.
pub(crate) const PREALLOC_CAP: usize = 1 << 16;

/// A triangle given by its three corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// First corner.
    pub a: [f32; 3],
    /// Second corner.
    pub b: [f32; 3],
    /// Third corner.
    pub c: [f32; 3],
}

impl Triangle {
    /// The exact bounding box of the three corners.
    pub fn aabb(&self) -> Aabb<3> {
        let mut lo = self.a;
        let mut hi = self.a;
        for axis in 0..3 {
            lo[axis] = lo[axis].min(self.b[axis]).min(self.c[axis]);
            hi[axis] = hi[axis].max(self.b[axis]).max(self.c[axis]);
        }
        Aabb { lo, hi }
    }
}

/// A sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: [f32; 3],
    /// Radius (the readers only produce radii `>= 0`).
    pub radius: f32,
}

impl Sphere {
    /// The bounding box `center ± |radius|`, rounded outwards to `f32`.
    pub fn aabb(&self) -> Aabb<3> {
        let r = f64::from(self.radius.abs());
        let mut out = Aabb {
            lo: [0.0; 3],
            hi: [0.0; 3],
        };
        for axis in 0..3 {
            let c = f64::from(self.center[axis]);
            out.lo[axis] = round_down(c - r);
            out.hi[axis] = round_up(c + r);
        }
        out
    }
}

/// A truncated cone between two circular caps (NFF's `c` entity); a cylinder when both radii
/// are equal, a cone when one is zero. The caps are perpendicular to the axis `base → apex`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// Centre of the base cap.
    pub base: [f32; 3],
    /// Radius of the base cap (the readers only produce radii `>= 0`).
    pub base_radius: f32,
    /// Centre of the apex cap.
    pub apex: [f32; 3],
    /// Radius of the apex cap (the readers only produce radii `>= 0`).
    pub apex_radius: f32,
}

impl Cone {
    /// The exact bounding box of the solid (up to `f64` rounding), rounded outwards to `f32`.
    ///
    /// A cap of radius `r` perpendicular to the unit axis `d` extends `r * sqrt(1 - d_i²)` along
    /// axis `i` around its centre; the solid is the convex hull of its two caps, so its box is the
    /// union of theirs. When both centres coincide the axis is unknown and each cap is bounded by
    /// the cube `centre ± r`.
    pub fn aabb(&self) -> Aabb<3> {
        let b = self.base.map(f64::from);
        let a = self.apex.map(f64::from);
        let rb = f64::from(self.base_radius.abs());
        let ra = f64::from(self.apex_radius.abs());
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let mut out = Aabb {
            lo: [0.0; 3],
            hi: [0.0; 3],
        };
        for axis in 0..3 {
            let e = if len > 0.0 && len.is_finite() {
                let u = d[axis] / len;
                (1.0 - u * u).max(0.0).sqrt()
            } else {
                1.0
            };
            let lo = (b[axis] - rb * e).min(a[axis] - ra * e);
            let hi = (b[axis] + rb * e).max(a[axis] + ra * e);
            out.lo[axis] = round_down(lo);
            out.hi[axis] = round_up(hi);
        }
        out
    }
}

/// One geometric object of a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A triangle (polygons are stored as fans of these).
    Triangle(Triangle),
    /// A sphere.
    Sphere(Sphere),
    /// A cone, truncated cone or cylinder.
    Cone(Cone),
}

impl Primitive {
    /// The primitive's bounding box.
    pub fn aabb(&self) -> Aabb<3> {
        match self {
            Primitive::Triangle(t) => t.aabb(),
            Primitive::Sphere(s) => s.aabb(),
            Primitive::Cone(c) => c.aabb(),
        }
    }
}

/// The NFF viewpoint (`v` block).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub from: [f32; 3],
    /// Point looked at.
    pub at: [f32; 3],
    /// Up direction.
    pub up: [f32; 3],
    /// Field of view in degrees.
    pub angle_deg: f32,
    /// Distance of the near (hither) plane.
    pub hither: f32,
    /// Image size in pixels, `[x, y]`.
    pub resolution: [u32; 2],
}

/// A point light (NFF `l`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Position.
    pub position: [f32; 3],
    /// Colour, when the file gives one.
    pub color: Option<[f32; 3]>,
}

/// Everything a reader found in a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// The geometry, in file order (a polygon's fan triangles are consecutive).
    pub primitives: Vec<Primitive>,
    /// The viewpoint, if the file has one (NFF only).
    pub camera: Option<Camera>,
    /// Lights (NFF only).
    pub lights: Vec<Light>,
    /// Background colour (NFF only).
    pub background: Option<[f32; 3]>,
}

impl Scene {
    /// One bounding box per primitive, in the order of [`Scene::primitives`].
    pub fn aabbs(&self) -> Vec<Aabb<3>> {
        self.primitives.iter().map(Primitive::aabb).collect()
    }

    /// The box holding every primitive, or `None` for a scene without geometry.
    pub fn bounds(&self) -> Option<Aabb<3>> {
        self.primitives
            .iter()
            .map(Primitive::aabb)
            .reduce(|a, b| a.union(&b))
    }

    /// Number of primitives.
    pub fn len(&self) -> usize {
        self.primitives.len()
    }

    /// `true` when the scene has no geometry.
    pub fn is_empty(&self) -> bool {
        self.primitives.is_empty()
    }

    /// Number of triangles (after splitting polygons).
    pub fn triangle_count(&self) -> usize {
        self.triangles().count()
    }

    /// Number of spheres.
    pub fn sphere_count(&self) -> usize {
        self.spheres().count()
    }

    /// Number of cones and cylinders.
    pub fn cone_count(&self) -> usize {
        self.cones().count()
    }

    /// The triangles, in file order.
    pub fn triangles(&self) -> impl Iterator<Item = &Triangle> + '_ {
        self.primitives.iter().filter_map(|p| match p {
            Primitive::Triangle(t) => Some(t),
            _ => None,
        })
    }

    /// The spheres, in file order.
    pub fn spheres(&self) -> impl Iterator<Item = &Sphere> + '_ {
        self.primitives.iter().filter_map(|p| match p {
            Primitive::Sphere(s) => Some(s),
            _ => None,
        })
    }

    /// The cones and cylinders, in file order.
    pub fn cones(&self) -> impl Iterator<Item = &Cone> + '_ {
        self.primitives.iter().filter_map(|p| match p {
            Primitive::Cone(c) => Some(c),
            _ => None,
        })
    }
}

/// What went wrong while reading a scene. Line numbers are 1-based.
#[derive(Debug)]
pub enum SceneError {
    /// The underlying reader failed (including a corrupt gzip stream).
    Io(io::Error),
    /// The text does not follow the format.
    Parse {
        /// Line of the offending text.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// A face refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Line of the face.
        line: usize,
        /// The index as written in the file (OBJ indices are 1-based or negative, PLY 0-based).
        index: i64,
        /// How many vertices were available.
        vertices: usize,
    },
    /// The file is valid but uses something these readers do not handle (binary PLY, an
    /// unknown file extension, ...).
    Unsupported {
        /// What is not supported.
        message: String,
    },
    /// A coordinate or radius is NaN or infinite, or a primitive's box overflows `f32`.
    NonFinite {
        /// Line of the value.
        line: usize,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Io(e) => write!(f, "I/O error: {e}"),
            SceneError::Parse { line, message } => write!(f, "line {line}: {message}"),
            SceneError::IndexOutOfRange {
                line,
                index,
                vertices,
            } => write!(
                f,
                "line {line}: vertex index {index} out of range ({vertices} vertices available)"
            ),
            SceneError::Unsupported { message } => write!(f, "unsupported: {message}"),
            SceneError::NonFinite { line } => {
                write!(
                    f,
                    "line {line}: non-finite value (NaN, infinity or overflow)"
                )
            }
        }
    }
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SceneError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for SceneError {
    fn from(e: io::Error) -> Self {
        SceneError::Io(e)
    }
}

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

// ---------------------------------------------------------------------------------------------
// Shared helpers for the readers.

/// `x` rounded to an `f32` that is `<= x`.
fn round_down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x {
        f.next_down()
    } else {
        f
    }
}

/// `x` rounded to an `f32` that is `>= x`.
fn round_up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x {
        f.next_up()
    } else {
        f
    }
}

/// Reads a text file line by line, counting lines and rejecting invalid UTF-8.
pub(crate) struct LineReader<R> {
    inner: R,
    text: String,
    line: usize,
}

impl<R: BufRead> LineReader<R> {
    pub(crate) fn new(inner: R) -> Self {
        Self {
            inner,
            text: String::new(),
            line: 0,
        }
    }

    /// Number of the line last returned (0 before the first).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// The text of the line last returned (empty before the first).
    pub(crate) fn text(&self) -> &str {
        &self.text
    }

    /// The next line and its number; the text keeps its line terminator. `None` at the end of
    /// the input.
    pub(crate) fn next_line(&mut self) -> Result<Option<(usize, &str)>, SceneError> {
        let mut bytes = std::mem::take(&mut self.text).into_bytes();
        bytes.clear();
        if self.inner.read_until(b'\n', &mut bytes)? == 0 {
            return Ok(None);
        }
        self.line += 1;
        match String::from_utf8(bytes) {
            Ok(text) => {
                self.text = text;
                Ok(Some((self.line, &self.text)))
            }
            Err(_) => Err(parse_error(self.line, "line is not valid UTF-8 text")),
        }
    }
}

/// Whitespace-separated tokens across lines (for the PLY body).
pub(crate) struct TokenReader<R> {
    lines: LineReader<R>,
    pos: usize,
}

impl<R: BufRead> TokenReader<R> {
    pub(crate) fn new(lines: LineReader<R>) -> Self {
        // Whatever line the reader last returned has been consumed by the caller.
        Self {
            lines,
            pos: usize::MAX,
        }
    }

    /// The next token and its line, or `None` at the end of the input.
    pub(crate) fn next_token(&mut self) -> Result<Option<(usize, &str)>, SceneError> {
        Ok(self
            .advance()?
            .map(|(start, end)| (self.lines.line, &self.lines.text[start..end])))
    }

    /// The next token and its line; at the end of the input, the error `on_eof` makes from the
    /// number of the last line.
    pub(crate) fn expect_token(
        &mut self,
        on_eof: impl FnOnce(usize) -> SceneError,
    ) -> Result<(usize, &str), SceneError> {
        match self.advance()? {
            Some((start, end)) => Ok((self.lines.line, &self.lines.text[start..end])),
            None => Err(on_eof(self.lines.line)),
        }
    }

    /// Moves to the next token and returns its byte span in the current line.
    fn advance(&mut self) -> Result<Option<(usize, usize)>, SceneError> {
        loop {
            let bytes = self.lines.text.as_bytes();
            let mut start = self.pos.min(bytes.len());
            while start < bytes.len() && bytes[start].is_ascii_whitespace() {
                start += 1;
            }
            if start < bytes.len() {
                let mut end = start;
                while end < bytes.len() && !bytes[end].is_ascii_whitespace() {
                    end += 1;
                }
                self.pos = end;
                // ASCII whitespace bytes and the ends of the line are char boundaries, so the
                // span can be sliced out of the text.
                return Ok(Some((start, end)));
            }
            if self.lines.next_line()?.is_none() {
                self.pos = usize::MAX;
                return Ok(None);
            }
            self.pos = 0;
        }
    }
}

/// A [`SceneError::Parse`].
pub(crate) fn parse_error(line: usize, message: impl Into<String>) -> SceneError {
    SceneError::Parse {
        line,
        message: message.into(),
    }
}

/// A token quoted for an error message, shortened if long.
pub(crate) fn quote(token: &str) -> String {
    const MAX: usize = 40;
    if token.len() <= MAX {
        format!("'{token}'")
    } else {
        let mut end = MAX;
        while !token.is_char_boundary(end) {
            end -= 1;
        }
        format!("'{}...'", &token[..end])
    }
}

/// Parses a finite `f32`.
pub(crate) fn parse_f32(token: &str, line: usize) -> Result<f32, SceneError> {
    match token.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(SceneError::NonFinite { line }),
        Err(_) => Err(parse_error(
            line,
            format!("expected a number, found {}", quote(token)),
        )),
    }
}

/// Parses the `N` tokens of a line into finite `f32`s; `what` names the line for the message.
pub(crate) fn parse_exact<const N: usize>(
    tokens: &[&str],
    line: usize,
    what: &str,
) -> Result<[f32; N], SceneError> {
    if tokens.len() != N {
        return Err(parse_error(
            line,
            format!("{what}: expected {N} numbers, found {}", tokens.len()),
        ));
    }
    let mut out = [0.0; N];
    for (o, t) in out.iter_mut().zip(tokens) {
        *o = parse_f32(t, line)?;
    }
    Ok(out)
}

/// Appends `prim` after checking that its box is finite (a huge radius can overflow `f32`).
pub(crate) fn push_checked(
    scene: &mut Scene,
    prim: Primitive,
    line: usize,
) -> Result<(), SceneError> {
    let b = prim.aabb();
    if b.lo.iter().chain(&b.hi).all(|v| v.is_finite()) {
        scene.primitives.push(prim);
        Ok(())
    } else {
        Err(SceneError::NonFinite { line })
    }
}

/// Splits a polygon (at least three vertices) into a fan of triangles around its first vertex.
pub(crate) fn push_fan(scene: &mut Scene, poly: &[[f32; 3]]) {
    if let Some((&a, rest)) = poly.split_first() {
        for pair in rest.windows(2) {
            scene.primitives.push(Primitive::Triangle(Triangle {
                a,
                b: pair[0],
                c: pair[1],
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::time::Instant;

    #[test]
    fn triangle_and_sphere_boxes() {
        let t = Triangle {
            a: [1.0, -2.0, 3.0],
            b: [-1.0, 5.0, 3.0],
            c: [0.5, 0.0, -4.0],
        };
        assert_eq!(t.aabb(), Aabb::new([-1.0, -2.0, -4.0], [1.0, 5.0, 3.0]));
        let s = Sphere {
            center: [1.0, 2.0, 3.0],
            radius: 0.5,
        };
        assert_eq!(s.aabb(), Aabb::new([0.5, 1.5, 2.5], [1.5, 2.5, 3.5]));
        // 0.1 + 0.2 is not an f32: the box must still contain the exact sum
        let s = Sphere {
            center: [0.1; 3],
            radius: 0.2,
        };
        let b = s.aabb();
        let exact_hi = f64::from(0.1f32) + f64::from(0.2f32);
        let exact_lo = f64::from(0.1f32) - f64::from(0.2f32);
        for axis in 0..3 {
            assert!(f64::from(b.hi[axis]) >= exact_hi);
            assert!(f64::from(b.hi[axis].next_down()) < exact_hi);
            assert!(f64::from(b.lo[axis]) <= exact_lo);
            assert!(f64::from(b.lo[axis].next_up()) > exact_lo);
        }
        assert_eq!(Primitive::Sphere(s).aabb(), b);
    }

    #[test]
    fn cone_boxes_axis_aligned_and_degenerate() {
        let cyl = Cone {
            base: [0.0, 0.0, -1.0],
            base_radius: 2.0,
            apex: [0.0, 0.0, 3.0],
            apex_radius: 2.0,
        };
        assert_eq!(cyl.aabb(), Aabb::new([-2.0, -2.0, -1.0], [2.0, 2.0, 3.0]));
        let cone = Cone {
            base: [1.0, 0.0, 0.0],
            base_radius: 1.0,
            apex: [-3.0, 0.0, 0.0],
            apex_radius: 0.0,
        };
        assert_eq!(cone.aabb(), Aabb::new([-3.0, -1.0, -1.0], [1.0, 1.0, 1.0]));
        let disk = Cone {
            base: [1.0, 1.0, 1.0],
            base_radius: 0.5,
            apex: [1.0, 1.0, 1.0],
            apex_radius: 0.25,
        };
        assert_eq!(disk.aabb(), Aabb::new([0.5; 3], [1.5; 3]));
        // a 45° tilt in the xy plane
        let tilted = Cone {
            base: [0.0; 3],
            base_radius: 1.0,
            apex: [1.0, 1.0, 0.0],
            apex_radius: 0.0,
        };
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let b = tilted.aabb();
        for axis in 0..2 {
            assert!((b.lo[axis] + h).abs() < 1e-6 && b.lo[axis] <= -h + 1e-7);
            assert_eq!(b.hi[axis], 1.0);
        }
        assert_eq!((b.lo[2], b.hi[2]), (-1.0, 1.0));
    }

    /// Orthonormal vectors perpendicular to the unit vector `d`.
    fn basis(d: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let helper = if d[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let u = cross(d, helper);
        let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        let u = u.map(|x| x / n);
        (u, cross(d, u))
    }

    #[test]
    fn cone_boxes_are_conservative_and_tight() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let cone = Cone {
                base: [rand() * 10.0, rand() * 10.0, rand() * 10.0].map(|x| x as f32),
                base_radius: (rand().abs() * 3.0) as f32,
                apex: [rand() * 10.0, rand() * 10.0, rand() * 10.0].map(|x| x as f32),
                apex_radius: (rand().abs() * 3.0) as f32,
            };
            let b = cone.aabb();
            assert!(b.check().is_ok());
            let c0 = cone.base.map(f64::from);
            let c1 = cone.apex.map(f64::from);
            let d = [c1[0] - c0[0], c1[1] - c0[1], c1[2] - c0[2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let (u, v) = basis(d.map(|x| x / len));
            let mut seen_lo = [f64::INFINITY; 3];
            let mut seen_hi = [f64::NEG_INFINITY; 3];
            for (c, r) in [
                (c0, f64::from(cone.base_radius)),
                (c1, f64::from(cone.apex_radius)),
            ] {
                for k in 0..2000 {
                    let t = k as f64 / 2000.0 * std::f64::consts::TAU;
                    for axis in 0..3 {
                        let p = c[axis] + r * (t.cos() * u[axis] + t.sin() * v[axis]);
                        assert!(p >= f64::from(b.lo[axis]) - 1e-9, "{cone:?} {b:?}");
                        assert!(p <= f64::from(b.hi[axis]) + 1e-9, "{cone:?} {b:?}");
                        seen_lo[axis] = seen_lo[axis].min(p);
                        seen_hi[axis] = seen_hi[axis].max(p);
                    }
                }
            }
            for axis in 0..3 {
                assert!(
                    seen_lo[axis] - f64::from(b.lo[axis]) < 1e-4,
                    "{cone:?} {b:?}"
                );
                assert!(
                    f64::from(b.hi[axis]) - seen_hi[axis] < 1e-4,
                    "{cone:?} {b:?}"
                );
            }
        }
    }

    #[test]
    fn scene_helpers() {
        let mut s = Scene::default();
        assert!(s.is_empty() && s.bounds().is_none() && s.aabbs().is_empty());
        push_fan(
            &mut s,
            &[[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        );
        s.primitives.push(Primitive::Sphere(Sphere {
            center: [5.0, 0.0, 0.0],
            radius: 1.0,
        }));
        s.primitives.push(Primitive::Cone(Cone {
            base: [0.0, 0.0, 0.0],
            base_radius: 0.0,
            apex: [0.0, 0.0, -4.0],
            apex_radius: 0.0,
        }));
        assert_eq!(
            (
                s.len(),
                s.triangle_count(),
                s.sphere_count(),
                s.cone_count()
            ),
            (4, 2, 1, 1)
        );
        assert_eq!(s.aabbs().len(), 4);
        assert_eq!(
            s.bounds(),
            Some(Aabb::new([0.0, -1.0, -4.0], [6.0, 1.0, 1.0]))
        );
        let overflow = Primitive::Sphere(Sphere {
            center: [f32::MAX, 0.0, 0.0],
            radius: f32::MAX,
        });
        assert!(matches!(
            push_checked(&mut s, overflow, 7),
            Err(SceneError::NonFinite { line: 7 })
        ));
        assert_eq!(s.len(), 4);
    }

    #[test]
    fn rounding_is_outward() {
        for x in [0.1f64, -0.1, 1e-40, -1e-40, 3.0, 1e30, -7.25e-3] {
            assert!(f64::from(round_down(x)) <= x && f64::from(round_up(x)) >= x);
            assert!(f64::from(round_down(x).next_up()) > x || f64::from(round_down(x)) == x);
        }
        assert_eq!(round_up(1e39), f32::INFINITY);
        assert_eq!(round_down(-1e39), f32::NEG_INFINITY);
        assert_eq!(round_down(1e39), f32::MAX);
    }

    #[test]
    fn quoting_and_display() {
        assert_eq!(quote("abc"), "'abc'");
        let long = "é".repeat(40);
        let q = quote(&long);
        assert!(q.ends_with("...'") && q.len() < 50);
        let errors = [
            (parse_error(3, "bad thing"), "line 3: bad thing"),
            (
                SceneError::IndexOutOfRange {
                    line: 4,
                    index: -9,
                    vertices: 2,
                },
                "line 4: vertex index -9 out of range (2 vertices available)",
            ),
            (
                SceneError::Unsupported {
                    message: "binary PLY".into(),
                },
                "unsupported: binary PLY",
            ),
            (
                SceneError::NonFinite { line: 5 },
                "line 5: non-finite value (NaN, infinity or overflow)",
            ),
        ];
        for (e, want) in errors {
            assert_eq!(e.to_string(), want);
            assert!(std::error::Error::source(&e).is_none());
        }
        let e = SceneError::from(io::Error::other("gone"));
        assert_eq!(e.to_string(), "I/O error: gone");
        assert!(std::error::Error::source(&e).is_some());
    }

    #[test]
    fn formats_from_paths() {
        let f = |p: &str| Format::from_path(Path::new(p));
        assert_eq!(f("a/b/bunny.obj"), Some((Format::Obj, false)));
        assert_eq!(f("BUNNY.OBJ.GZ"), Some((Format::Obj, true)));
        assert_eq!(f("d.ply.gz"), Some((Format::Ply, true)));
        assert_eq!(f("x.tar.nff"), Some((Format::Nff, false)));
        assert_eq!(f("x.nff.gz"), Some((Format::Nff, true)));
        for p in ["x.gz", "x.stl", "obj", "x.obj.zip", "", "/"] {
            assert_eq!(f(p), None, "{p}");
        }
    }

    /// A fresh scratch directory under the system temp dir.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("slicemask-scene-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn read_path_picks_reader_and_gunzips() {
        use std::io::Write;
        let dir = scratch("read_path");
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                   property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                   end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
        let nff = "s 0 0 0 1\ns 1 1 1 1\ns 2 2 2 1\n";
        let gz = |text: &str| {
            let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
            e.write_all(text.as_bytes()).unwrap();
            e.finish().unwrap()
        };
        let files: [(&str, Vec<u8>, usize); 6] = [
            ("a.obj", obj.into(), 1),
            ("b.OBJ.gz", gz(obj), 1),
            ("c.ply", ply.into(), 2),
            ("d.ply.gz", gz(ply), 2),
            ("e.nff", nff.into(), 3),
            ("f.nff.gz", gz(nff), 3),
        ];
        for (name, bytes, n) in files {
            let path = dir.join(name);
            std::fs::write(&path, bytes).unwrap();
            let s = read_path(&path).unwrap();
            assert_eq!(s.len(), n, "{name}");
        }
        // the same bytes through `read`
        assert_eq!(read(obj.as_bytes(), Format::Obj).unwrap().len(), 1);
        assert_eq!(read(ply.as_bytes(), Format::Ply).unwrap().len(), 2);
        assert_eq!(read(nff.as_bytes(), Format::Nff).unwrap().len(), 3);

        std::fs::write(dir.join("g.stl"), obj).unwrap();
        assert!(matches!(
            read_path(&dir.join("g.stl")),
            Err(SceneError::Unsupported { .. })
        ));
        assert!(matches!(
            read_path(&dir.join("missing.obj")),
            Err(SceneError::Io(_))
        ));
        // not gzip at all, and a gzip stream cut short
        std::fs::write(dir.join("h.obj.gz"), obj).unwrap();
        assert!(matches!(
            read_path(&dir.join("h.obj.gz")),
            Err(SceneError::Io(_))
        ));
        let mut cut = gz(&obj.repeat(50));
        cut.truncate(cut.len() / 2);
        std::fs::write(dir.join("i.obj.gz"), cut).unwrap();
        assert!(read_path(&dir.join("i.obj.gz")).is_err());
        // the wrong reader for the content fails cleanly
        std::fs::write(dir.join("j.ply"), obj).unwrap();
        assert!(matches!(
            read_path(&dir.join("j.ply")),
            Err(SceneError::Parse { line: 1, .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    // ---- the third-party scenes of ../shared/data -------------------------------------------

    fn data_dir() -> Option<PathBuf> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data");
        if dir.is_dir() {
            Some(dir)
        } else {
            println!(
                "skipping: ../shared/data not found (looked in {})",
                dir.display()
            );
            None
        }
    }

    /// Reads `rel` under the data folder, timing it and checking every box.
    fn load(rel: &str) -> Option<(Scene, PathBuf)> {
        let path = data_dir()?.join(rel);
        if !path.is_file() {
            println!("skipping: {} not found", path.display());
            return None;
        }
        let start = Instant::now();
        let scene = read_path(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let took = start.elapsed();
        println!(
            "read {rel}: {} primitives in {:.1} ms",
            scene.len(),
            took.as_secs_f64() * 1e3
        );
        for (i, b) in scene.aabbs().iter().enumerate() {
            assert!(b.check().is_ok(), "{rel}: primitive {i} has box {b:?}");
        }
        assert!(scene.bounds().unwrap().check().is_ok());
        Some((scene, path))
    }

    /// Polygons in an NFF text and the triangles their fans make, counted from the raw lines.
    fn nff_polygons(path: &Path) -> (usize, usize) {
        let text = std::fs::read_to_string(path).unwrap();
        let mut polygons = 0;
        let mut triangles = 0;
        for line in text.lines() {
            let mut words = line.split_whitespace();
            if let (Some("p" | "pp"), Some(n)) = (words.next(), words.next()) {
                let n: usize = n.parse().unwrap();
                polygons += 1;
                triangles += n - 2;
            }
        }
        (polygons, triangles)
    }

    fn count_lines_starting(path: &Path, word: &str) -> usize {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter(|l| l.split_whitespace().next() == Some(word))
            .count()
    }

    #[test]
    fn mutated_real_files_never_panic() {
        let Some(dir) = data_dir() else {
            return;
        };
        let mut state = 0xdead_beef_cafe_f00du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (rel, format) in [
            ("meshes/bunny-3674.obj", Format::Obj),
            ("spd/balls_s3.nff", Format::Nff),
            ("spd/rings_s3.nff", Format::Nff),
            ("spd/gears_default.nff", Format::Nff),
        ] {
            let Ok(bytes) = std::fs::read(dir.join(rel)) else {
                continue;
            };
            let sample = &bytes[..bytes.len().min(3000)];
            for _ in 0..300 {
                let mut m = sample.to_vec();
                for _ in 0..1 + next() % 4 {
                    let at = (next() % m.len() as u64) as usize;
                    match next() % 3 {
                        0 => m[at] = next() as u8,
                        1 => {
                            m.remove(at);
                        }
                        _ => m.truncate(at),
                    }
                    if m.is_empty() {
                        break;
                    }
                }
                if let Ok(s) = read(&m[..], format) {
                    assert!(s.aabbs().iter().all(|b| b.check().is_ok()), "{rel}");
                }
            }
        }
        let ply = {
            let mut text = String::new();
            let mut gz = flate2::read::GzDecoder::new(
                File::open(dir.join("meshes/dragon_vrip_res4.ply.gz")).unwrap(),
            );
            io::Read::read_to_string(&mut gz, &mut text).unwrap();
            text.truncate(3000);
            text.into_bytes()
        };
        for _ in 0..300 {
            let mut m = ply.clone();
            let at = (next() % m.len() as u64) as usize;
            m[at] = next() as u8;
            m.truncate(m.len() - (next() % 100) as usize);
            if let Ok(s) = read_ply(&m[..]) {
                assert!(s.aabbs().iter().all(|b| b.check().is_ok()));
            }
        }
    }

    #[test]
    fn real_bunny_obj() {
        let Some((s, path)) = load("meshes/bunny-3674.obj") else {
            return;
        };
        assert_eq!(s.triangle_count(), 3674);
        assert_eq!(s.len(), 3674);
        assert_eq!(count_lines_starting(&path, "f"), 3674);
    }

    #[test]
    fn real_dragons_ply_gz() {
        for (rel, triangles) in [
            ("meshes/dragon_vrip_res4.ply.gz", 11_102),
            ("meshes/dragon_vrip_res3.ply.gz", 47_794),
            ("meshes/dragon_vrip_res2.ply.gz", 202_520),
        ] {
            let Some((s, _)) = load(rel) else {
                return;
            };
            assert_eq!(s.triangle_count(), triangles, "{rel}");
            assert_eq!(s.len(), triangles, "{rel}");
        }
    }

    #[test]
    fn real_balls_nff() {
        let Some((s, path)) = load("spd/balls_s3.nff") else {
            return;
        };
        let (polygons, triangles) = nff_polygons(&path);
        assert_eq!(polygons, 1, "one floor polygon");
        assert_eq!(triangles, 2, "the floor is a quad");
        assert_eq!(s.sphere_count(), 820);
        assert_eq!(s.triangle_count(), 2);
        assert_eq!(s.cone_count(), 0);
        let cam = s.camera.expect("balls has a view");
        assert_eq!(cam.from, [2.1, 1.3, 1.7]);
        assert_eq!(cam.resolution, [512, 512]);
        assert_eq!(s.lights.len(), count_lines_starting(&path, "l"));
        assert_eq!(s.lights.len(), 3);
        assert!(s.background.is_some());
    }

    #[test]
    fn real_tetra_nff() {
        let Some((s, path)) = load("spd/tetra_s6.nff") else {
            return;
        };
        assert_eq!(nff_polygons(&path), (4096, 4096));
        assert_eq!(s.triangle_count(), 4096);
        assert_eq!(s.len(), 4096);
        assert!(s.camera.is_some());
    }

    #[test]
    fn real_rings_nff() {
        let Some((s, path)) = load("spd/rings_s3.nff") else {
            return;
        };
        assert_eq!(s.sphere_count(), 420);
        assert_eq!(s.cone_count(), 420);
        let (_, triangles) = nff_polygons(&path);
        assert_eq!(s.triangle_count(), triangles);
        assert_eq!(s.len(), 840 + triangles);
        assert!(s.camera.is_some());
        assert_eq!(s.lights.len(), count_lines_starting(&path, "l"));
        // the rings are cylinders: equal radii
        assert!(s.cones().all(|c| c.base_radius == c.apex_radius));
    }

    #[test]
    fn real_gears_nff() {
        let Some((s, path)) = load("spd/gears_default.nff") else {
            return;
        };
        let (polygons, triangles) = nff_polygons(&path);
        assert_eq!(polygons, 9345);
        assert!(triangles > polygons);
        println!("gears: {polygons} polygons -> {triangles} triangles");
        assert_eq!(s.triangle_count(), triangles);
        assert_eq!(s.len(), triangles);
        assert_eq!(s.lights.len(), 5);
    }
}
