//! The values the readers produce: primitives, camera, lights and the scene holding them.

use slicemask::Aabb;

use super::Position;

/// Things a reader skipped that a user may want to know about (unknown statements, unknown
/// header lines, trailing binary data): a count and the first few messages.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Warnings {
    /// How many warnings there were.
    pub count: u64,
    /// The first [`Warnings::KEPT`] of them, with where they were found.
    pub first: Vec<(Position, String)>,
}

impl Warnings {
    /// How many messages are kept.
    pub const KEPT: usize = 8;

    /// Records a warning at `at`.
    pub(crate) fn add(&mut self, at: Position, message: impl Into<String>) {
        self.count = self.count.saturating_add(1);
        if self.first.len() < Self::KEPT {
            self.first.push((at, message.into()));
        }
    }
}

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
    /// What the reader skipped.
    pub warnings: Warnings,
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

/// `x` rounded to an `f32` that is `<= x`.
pub(crate) fn round_down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x {
        f.next_down()
    } else {
        f
    }
}

/// `x` rounded to an `f32` that is `>= x`.
pub(crate) fn round_up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x {
        f.next_up()
    } else {
        f
    }
}
