//! Getting a scene ready for rays: ids along a Morton curve, a grid sized to the scene,
//! the indexes (BM with its ray summaries, SS), and cameras.

use slicemask::ray::{Ray, WatertightRay};
use slicemask::{Aabb, Error, Grid, ObjectId, SpatialIndex};

use super::shapes::{cross, hit_primitive, normalize, scale, sub};
use slicemask_std::baseline::UniformGrid;
use slicemask_std::scene::{Camera, Primitive};
use slicemask_std::GrowableMasks;

/// The most cells the chosen grid may have (SS keeps a list header per cell).
const MAX_CELLS: u64 = 1 << 24;

/// Primitives numbered for rays: object `id` is `primitives[id]`, in Morton order of the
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
    /// Numbers `primitives` along a Morton curve and sizes a grid for them: by default the
    /// configuration chooser's grid for rays ([`chosen_grid`]); with `long_slices` the long
    /// axis of the bounds gets that many slices, the others as many as keeps cells
    /// near-cubic.
    pub fn new(primitives: &[Primitive], long_slices: Option<u32>) -> Result<Self, String> {
        let boxes: Vec<Aabb<3>> = primitives.iter().map(Primitive::aabb).collect();
        let bounds = boxes
            .iter()
            .copied()
            .reduce(|a, b| a.union(&b))
            .ok_or("the scene has no geometry")?;
        let grid = match long_slices {
            Some(_) => grid_for(&bounds, boxes.len(), long_slices)?,
            None => chosen_grid(&boxes)?,
        };
        let order = morton_order(&boxes, &bounds);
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
    /// right, `y` up.
    pub fn framing_camera(&self, resolution: [u32; 2]) -> Camera {
        let d = self.grid.domain();
        let center = d.center();
        let half = sub(d.hi, d.lo).map(|x| 0.5 * x);
        let radius = (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt();
        let angle: f32 = 38.0;
        let dist = 0.78 * radius / (0.5 * angle.to_radians()).sin();
        let dir = normalize([0.35, 0.3, 1.0]);
        Camera {
            from: [
                center[0] + dir[0] * dist,
                center[1] + dir[1] * dist,
                center[2] + dir[2] * dist,
            ],
            at: center,
            up: [0.0, 1.0, 0.0],
            angle_deg: angle,
            hither: 0.0,
            resolution,
        }
    }
}

/// A grid over `bounds` (flat axes padded) with `long` slices on its longest axis
/// (default `ceil(2·cbrt(n))`) and the others scaled to the aspect, at most 2^24 cells.
pub fn grid_for(bounds: &Aabb<3>, n: usize, long: Option<u32>) -> Result<Grid<3>, String> {
    let ext = sub(bounds.hi, bounds.lo);
    let longest = ext.iter().copied().fold(0.0f32, f32::max);
    let pad = if longest > 0.0 { 1e-3 * longest } else { 1.0 };
    let mut domain = *bounds;
    for a in 0..3 {
        if ext[a] < pad {
            domain.lo[a] -= pad;
            domain.hi[a] += pad;
        }
    }
    let ext = sub(domain.hi, domain.lo);
    let longest = ext.iter().copied().fold(0.0f32, f32::max);
    let mut m_long = long.unwrap_or_else(|| (2.0 * (n.max(1) as f64).cbrt()).ceil() as u32);
    loop {
        let slices = ext.map(|e| ((m_long as f32 * e / longest).round() as usize).max(1));
        let cells: u64 = slices.iter().map(|&m| m as u64).product();
        if cells <= MAX_CELLS || m_long <= 1 {
            return Grid::new(domain, slices).map_err(|e| format!("grid: {e}"));
        }
        m_long = m_long * 9 / 10;
    }
}

/// The grid the configuration chooser picks for rays on `boxes` (slices per axis by the
/// spread of sizes and positions along it), scaled down if SS would need more than 2^24
/// cells.
pub fn chosen_grid(boxes: &[Aabb<3>]) -> Result<Grid<3>, String> {
    let config = slicemask_std::auto::choose_for(boxes, &slicemask::config::Workload::RAYS);
    let mut slices = config.slices.map(|m| m as usize);
    while slices.iter().map(|&m| m as u64).product::<u64>() > MAX_CELLS {
        slices = slices.map(|m| (m * 9 / 10).max(1));
    }
    Grid::new(config.domain, slices).map_err(|e| format!("grid: {e}"))
}

/// The permutation sorting `boxes` by the Morton code of their centres (10 bits per axis
/// over `bounds`), ties by input order.
pub fn morton_order(boxes: &[Aabb<3>], bounds: &Aabb<3>) -> Vec<u32> {
    let ext = sub(bounds.hi, bounds.lo);
    let mut keyed: Vec<(u32, u32)> = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let c = b.center();
            let q = |a: usize| {
                let x = if ext[a] > 0.0 {
                    (c[a] - bounds.lo[a]) / ext[a]
                } else {
                    0.0
                };
                ((x * 1024.0) as u32).min(1023)
            };
            (
                spread(q(0)) | spread(q(1)) << 1 | spread(q(2)) << 2,
                i as u32,
            )
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The low 10 bits of `x`, two zero bits after each.
fn spread(x: u32) -> u32 {
    let mut x = x & 0x3ff;
    x = (x | x << 16) & 0x030000ff;
    x = (x | x << 8) & 0x0300f00f;
    x = (x | x << 4) & 0x030c30c3;
    x = (x | x << 2) & 0x09249249;
    x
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
    pub fn new(camera: &Camera, width: u32, height: u32) -> Result<Self, String> {
        let forward = normalize(sub(camera.at, camera.from));
        let right = normalize(cross(forward, camera.up));
        let up = cross(right, forward);
        let finite = |v: [f32; 3]| v.iter().all(|x| x.is_finite());
        if !finite(forward) || !finite(right) || forward == [0.0; 3] || right == [0.0; 3] {
            return Err("the camera's from, at and up do not make a view".into());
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
    fn morton_orders_by_curve() {
        let b = |x: f32, y: f32, z: f32| Aabb::new([x, y, z], [x, y, z]);
        let boxes = [b(1.0, 1.0, 1.0), b(0.0, 0.0, 0.0), b(1.0, 0.0, 0.0)];
        let bounds = Aabb::new([0.0; 3], [1.0; 3]);
        assert_eq!(morton_order(&boxes, &bounds), [1, 2, 0]);
        assert_eq!(spread(0b11), 0b1001);
    }

    #[test]
    fn grid_follows_aspect() {
        let g = grid_for(&Aabb::new([0.0; 3], [4.0, 2.0, 0.0]), 1000, None).unwrap();
        assert_eq!(g.slices(), [20, 10, 1]);
        let g = grid_for(&Aabb::new([0.0; 3], [1.0; 3]), 1000, Some(7)).unwrap();
        assert_eq!(g.slices(), [7, 7, 7]);
    }
}
