//! Getting a scene ready for rays: ids along a Hilbert curve, a grid sized to the scene,
//! the indexes (BM with its ray summaries, SS), and cameras.

use slicemask::config::Workload;
use slicemask::curve::hilbert_key;
use slicemask::ray::{cross, sub, Ray, WatertightRay};
use slicemask::{Aabb, Error, Grid, ObjectId};
use slicemask_std::baseline::UniformGrid;
use slicemask_std::scene::{Camera, Primitive};
use slicemask_std::{GrowableMasks, SpatialIndex};

use super::error::PrepError;
use super::shapes::{hit_primitive, normalize, scale};

/// The most cells the chosen grid may have (SS keeps a list header per cell).
const MAX_CELLS: u64 = 1 << 24;

/// Primitives numbered for rays: object `id` is `primitives[id]`, in Hilbert order of the
/// box centres, so ids close in number are close in space and a cell's candidates sit in
/// few mask words.
#[derive(Clone, Debug)]
pub struct RayScene {
    /// The primitives, by id.
    pub primitives: Vec<Primitive>,
    /// Their boxes, by id.
    pub boxes: Vec<Aabb<3>>,
    /// `original[id]`: the primitive's position in the input.
    pub original: Vec<u32>,
    /// The grid every index of this scene uses.
    pub grid: Grid<3>,
}

impl RayScene {
    /// Numbers `primitives` along a Hilbert curve and sizes a grid for them: by default the
    /// configuration chooser's grid for rays from anywhere (`chosen_grid`); with
    /// `long_slices` the long axis of the bounds gets that many slices, the others as many
    /// as keeps cells near-cubic.
    pub fn new(primitives: &[Primitive], long_slices: Option<u32>) -> Result<Self, PrepError> {
        Self::for_workload(primitives, long_slices, &Workload::RAYS)
    }

    /// As [`RayScene::new`], with the chooser told which rays will be cast (a renderer's
    /// shadow rays start on surfaces: [`Workload::render`]).
    pub fn for_workload(
        primitives: &[Primitive],
        long_slices: Option<u32>,
        workload: &Workload,
    ) -> Result<Self, PrepError> {
        let boxes: Vec<Aabb<3>> = primitives.iter().map(Primitive::aabb).collect();
        let bounds = boxes
            .iter()
            .copied()
            .reduce(|a, b| a.union(&b))
            .ok_or(PrepError::NoGeometry)?;
        // Whichever grid is chosen, an extent that overflows f32 is named first.
        if let Some(axis) = (0..3).find(|&a| !(bounds.hi[a] - bounds.lo[a]).is_finite()) {
            return Err(PrepError::ExtentOverflow {
                axis,
                lo: bounds.lo[axis],
                hi: bounds.hi[axis],
            });
        }
        let grid = match long_slices {
            Some(_) => grid_for(&bounds, boxes.len(), long_slices)?,
            None => chosen_grid(&boxes, workload)?,
        };
        let order = curve_order(&boxes, &bounds);
        Ok(Self {
            primitives: order.iter().map(|&i| primitives[i as usize]).collect(),
            boxes: order.iter().map(|&i| boxes[i as usize]).collect(),
            original: order,
            grid,
        })
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.primitives.len()
    }

    /// Whether the scene is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.primitives.is_empty()
    }

    /// The exact test of object `id` (`wt` prepared from `ray`).
    #[inline]
    pub fn hit(&self, id: ObjectId, ray: &Ray<3>, wt: &WatertightRay) -> Option<f32> {
        self.primitives
            .get(id as usize)
            .and_then(|p| hit_primitive(p, ray, wt))
    }

    /// The BM index of the scene, on the dispatched SIMD kernel.
    pub fn build_bm(&self) -> Result<GrowableMasks<3>, Error> {
        let mut bm = GrowableMasks::with_capacity(self.grid, self.len())?;
        bm.build(&self.boxes)?;
        Ok(bm)
    }

    /// The SS index of the scene.
    pub fn build_ss(&self) -> Result<UniformGrid<3>, Error> {
        let mut ss = UniformGrid::new(self.grid)?;
        ss.build(&self.boxes)?;
        Ok(ss)
    }

    /// A camera framing the scene's bounds from the front (+z), a little above and to the
    /// right, `y` up. For a scene too large to place the eye in `f32` (see
    /// [`RayScene::try_framing_camera`]) the eye is at infinity, which [`View::new`] refuses.
    pub fn framing_camera(&self, resolution: [u32; 2]) -> Camera {
        self.try_framing_camera(resolution)
            .unwrap_or_else(|_| Camera {
                from: [f32::INFINITY; 3],
                at: self.grid.domain().center(),
                up: [0.0, 1.0, 0.0],
                angle_deg: 38.0,
                hither: 0.0,
                resolution,
            })
    }

    /// [`RayScene::framing_camera`], or an error naming the bounds when the scene is too
    /// large for the eye to be placed in `f32`.
    pub fn try_framing_camera(&self, resolution: [u32; 2]) -> Result<Camera, PrepError> {
        let d = self.grid.domain();
        // in f64: half a domain near f32::MAX still has a finite length there
        let lo = d.lo.map(f64::from);
        let hi = d.hi.map(f64::from);
        let center = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
        let half = [0, 1, 2].map(|a| 0.5 * (hi[a] - lo[a]));
        let radius = (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt();
        let angle: f64 = 38.0;
        let dist = 0.78 * radius / (0.5 * angle.to_radians()).sin();
        let dir = normalize([0.35, 0.3, 1.0]).map(f64::from);
        let from = [0, 1, 2].map(|a| (center[a] + dir[a] * dist) as f32);
        if from.iter().any(|x| !x.is_finite()) {
            return Err(PrepError::CameraTooLarge { lo: d.lo, hi: d.hi });
        }
        Ok(Camera {
            from,
            at: center.map(|x| x as f32),
            up: [0.0, 1.0, 0.0],
            angle_deg: angle as f32,
            hither: 0.0,
            resolution,
        })
    }
}

/// `hi - lo` of `b` per axis, or [`PrepError::ExtentOverflow`] for the first axis where it
/// is not finite.
fn finite_extent(b: &Aabb<3>) -> Result<[f32; 3], PrepError> {
    let ext = sub(b.hi, b.lo);
    match (0..3).find(|&a| !ext[a].is_finite()) {
        Some(axis) => Err(PrepError::ExtentOverflow {
            axis,
            lo: b.lo[axis],
            hi: b.hi[axis],
        }),
        None => Ok(ext),
    }
}

/// A grid over `bounds` (flat axes padded) with `long` slices on its longest axis
/// (default `ceil(2·cbrt(n))`) and the others scaled to the aspect, at most 2^24 cells.
pub fn grid_for(bounds: &Aabb<3>, n: usize, long: Option<u32>) -> Result<Grid<3>, PrepError> {
    let ext = finite_extent(bounds)?;
    let longest = ext.iter().copied().fold(0.0f32, f32::max);
    let pad = if longest > 0.0 { 1e-3 * longest } else { 1.0 };
    let mut domain = *bounds;
    for a in 0..3 {
        if ext[a] < pad {
            domain.lo[a] -= pad;
            domain.hi[a] += pad;
            if domain.lo[a] >= domain.hi[a] {
                // the pad vanished in rounding at this magnitude: one step of f32 each way
                domain.lo[a] = bounds.lo[a].next_down();
                domain.hi[a] = bounds.hi[a].next_up();
            }
        }
    }
    let ext = finite_extent(&domain)?;
    let longest = ext.iter().copied().fold(0.0f32, f32::max);
    let mut m_long = long.unwrap_or_else(|| (2.0 * (n.max(1) as f64).cbrt()).ceil() as u32);
    loop {
        // e / longest first: the product m_long * e can overflow f32 for huge scenes
        let slices = ext.map(|e| ((e / longest * m_long as f32).round() as usize).max(1));
        let cells = slices
            .iter()
            .fold(1u64, |acc, &m| acc.saturating_mul(m as u64));
        if cells <= MAX_CELLS || m_long <= 1 {
            return Grid::new(domain, slices).map_err(PrepError::Grid);
        }
        m_long = m_long * 9 / 10;
    }
}

/// The grid the configuration chooser picks for `workload`'s rays on `boxes` (slices per
/// axis by the spread of sizes and positions along it), scaled down if SS would need more
/// than 2^24 cells.
pub fn chosen_grid(boxes: &[Aabb<3>], workload: &Workload) -> Result<Grid<3>, PrepError> {
    let config = slicemask_std::auto::choose_for(boxes, workload);
    let mut slices = config.slices.map(|m| m as usize);
    while slices.iter().map(|&m| m as u64).product::<u64>() > MAX_CELLS {
        slices = slices.map(|m| (m * 9 / 10).max(1));
    }
    Grid::new(config.domain, slices).map_err(PrepError::Grid)
}

/// The permutation sorting `boxes` by the Hilbert key of their centres over `bounds`
/// (the core's curve, [`hilbert_key`]), ties by input order.
pub fn curve_order(boxes: &[Aabb<3>], bounds: &Aabb<3>) -> Vec<u32> {
    let mut keyed: Vec<(u32, u32)> = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| (hilbert_key(bounds, b), i as u32))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// A pinhole camera: primary rays through pixel centres, unit-length directions.
#[derive(Clone, Copy, Debug)]
pub struct View {
    eye: [f32; 3],
    forward: [f32; 3],
    right: [f32; 3],
    up: [f32; 3],
    width: u32,
    height: u32,
}

impl View {
    /// The view of `camera` for an image of `width × height`; the camera's angle spans the
    /// shorter image side (the NFF convention for square images).
    pub fn new(camera: &Camera, width: u32, height: u32) -> Result<Self, PrepError> {
        let forward = normalize(sub(camera.at, camera.from));
        let right = normalize(cross(forward, camera.up));
        let up = cross(right, forward);
        let finite = |v: [f32; 3]| v.iter().all(|x| x.is_finite());
        if !finite(forward) || !finite(right) || forward == [0.0; 3] || right == [0.0; 3] {
            return Err(PrepError::DegenerateCamera);
        }
        let half = (0.5 * camera.angle_deg.clamp(1.0, 170.0))
            .to_radians()
            .tan();
        let short = width.min(height).max(1) as f32;
        let unit = 2.0 * half / short;
        Ok(Self {
            eye: camera.from,
            forward,
            right: scale(right, unit),
            up: scale(up, unit),
            width,
            height,
        })
    }

    /// The ray through the centre of pixel `(x, y)` (row 0 at the top).
    pub fn ray(&self, x: u32, y: u32) -> Ray<3> {
        let px = x as f32 + 0.5 - 0.5 * self.width as f32;
        let py = 0.5 * self.height as f32 - (y as f32 + 0.5);
        let d = normalize([
            self.forward[0] + px * self.right[0] + py * self.up[0],
            self.forward[1] + px * self.right[1] + py * self.up[1],
            self.forward[2] + px * self.right[2] + py * self.up[2],
        ]);
        Ray::new(self.eye, d).expect("finite eye, unit direction")
    }

    /// Image width.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height.
    pub fn height(&self) -> u32 {
        self.height
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_order_follows_the_hilbert_curve() {
        let b = |x: f32, y: f32, z: f32| Aabb::new([x, y, z], [x, y, z]);
        let boxes = [b(1.0, 1.0, 1.0), b(0.0, 0.0, 0.0), b(1.0, 0.0, 0.0)];
        let bounds = Aabb::new([0.0; 3], [1.0; 3]);
        // The 3D curve starts at the origin's corner and ends at (1, 0, 0).
        assert_eq!(curve_order(&boxes, &bounds), [1, 0, 2]);
    }

    #[test]
    fn grid_follows_aspect() {
        let g = grid_for(&Aabb::new([0.0; 3], [4.0, 2.0, 0.0]), 1000, None).unwrap();
        assert_eq!(g.slices(), [20, 10, 1]);
        let g = grid_for(&Aabb::new([0.0; 3], [1.0; 3]), 1000, Some(7)).unwrap();
        assert_eq!(g.slices(), [7, 7, 7]);
    }

    #[test]
    fn unusable_scenes_and_cameras_are_named_errors() {
        assert_eq!(RayScene::new(&[], None).unwrap_err(), PrepError::NoGeometry);
        // Bounds the grid refuses (not finite).
        let infinite = Aabb::new([0.0; 3], [f32::INFINITY, 1.0, 1.0]);
        assert!(matches!(
            grid_for(&infinite, 10, None),
            Err(PrepError::ExtentOverflow { axis: 0, .. })
        ));
        let camera = |from: [f32; 3], at: [f32; 3], up: [f32; 3]| Camera {
            from,
            at,
            up,
            angle_deg: 45.0,
            hither: 0.0,
            resolution: [4, 4],
        };
        let good = camera([0.0, 0.0, 5.0], [0.0; 3], [0.0, 1.0, 0.0]);
        assert!(View::new(&good, 4, 4).is_ok());
        for bad in [
            camera([1.0; 3], [1.0; 3], [0.0, 1.0, 0.0]),
            camera([0.0, 0.0, 5.0], [0.0; 3], [0.0, 0.0, 1.0]),
            camera([f32::NAN, 0.0, 5.0], [0.0; 3], [0.0, 1.0, 0.0]),
        ] {
            assert_eq!(
                View::new(&bad, 4, 4).unwrap_err(),
                PrepError::DegenerateCamera
            );
        }
    }

    #[test]
    fn extents_that_overflow_f32_are_named() {
        // issue 15 item 14: spheres at ±3e38 on axis 1
        let e = grid_for(&Aabb::new([0.0, -3e38, 0.0], [1.0, 3e38, 1.0]), 2, None).unwrap_err();
        assert!(
            matches!(e, PrepError::ExtentOverflow { axis: 1, .. }),
            "{e:?}"
        );
        let e = e.to_string();
        assert!(e.contains("axis 1") && e.contains("overflows f32"), "{e}");
        // a flat scene whose padding would overflow
        let e = grid_for(&Aabb::new([f32::MAX; 3], [f32::MAX; 3]), 1, None).unwrap_err();
        assert!(e.to_string().contains("overflows f32"), "{e}");
    }

    #[test]
    fn framing_camera_of_a_huge_scene_is_an_error_not_a_bad_view() {
        use slicemask_std::scene::Sphere;
        let big = |r: f32| {
            Primitive::Sphere(Sphere {
                center: [0.0; 3],
                radius: r,
            })
        };
        // radius 1e38: the extent fits f32 and the camera is placed in f64
        let rs = RayScene::new(&[big(1e38)], None).unwrap();
        let cam = rs.try_framing_camera([64, 64]);
        match cam {
            Ok(c) => assert!(View::new(&c, 64, 64).is_ok()),
            Err(e) => assert!(matches!(e, PrepError::CameraTooLarge { .. }), "{e}"),
        }
        // radius 3.4e38 (the reproducer): the grid refuses the extent, naming it
        let e = RayScene::new(&[big(3.4e38)], None).unwrap_err();
        assert!(e.to_string().contains("overflows f32"), "{e}");
        let rs = RayScene::new(&[big(1.0)], None).unwrap();
        let c = rs.try_framing_camera([64, 64]).unwrap();
        assert_eq!(rs.framing_camera([64, 64]), c);
        assert!(View::new(&c, 64, 64).is_ok());
    }
}
