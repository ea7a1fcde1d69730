//! The built-in scene: a sphereflake (after Eric Haines' SPD scene), generated here. Each
//! sphere carries nine children a third of its radius, six around its equator and three
//! above it, relative to the direction it grew in; on a square floor, with three lights.

use slicemask::ray::{cross, dot};
use slicemask_std::scene::{Camera, Light, Primitive, Scene, Sphere, Triangle};

use super::shapes::{add, normalize, scale};

/// The sphereflake of `depth` levels (`depth = 0`: one sphere; `9^depth` spheres at the
/// last level, `(9^(depth+1) - 1) / 8` in all) plus a floor of two triangles. Also returns
/// the level of every primitive (`depth + 1` for the floor), for colouring.
pub fn sphereflake(depth: u32) -> (Scene, Vec<u32>) {
    let mut scene = Scene::default();
    let mut levels = Vec::new();
    grow(
        &mut scene.primitives,
        &mut levels,
        [0.0, 0.0, 0.0],
        1.0,
        [0.0, 1.0, 0.0],
        0,
        depth,
    );
    let y = -1.0;
    let e = 3.2;
    let corners = [[-e, y, -e], [e, y, -e], [e, y, e], [-e, y, e]];
    for (a, b, c) in [(0, 2, 1), (0, 3, 2)] {
        scene.primitives.push(Primitive::Triangle(Triangle {
            a: corners[a],
            b: corners[b],
            c: corners[c],
        }));
        levels.push(depth + 1);
    }
    scene.camera = Some(Camera {
        from: [2.9, 1.8, 3.8],
        at: [0.0, 0.2, 0.0],
        up: [0.0, 1.0, 0.0],
        angle_deg: 42.0,
        hither: 0.0,
        resolution: [768, 576],
    });
    scene.lights = vec![
        Light {
            position: [4.0, 6.0, 3.0],
            color: Some([1.0, 0.95, 0.85]),
        },
        Light {
            position: [-5.0, 3.0, 2.0],
            color: Some([0.35, 0.4, 0.5]),
        },
        Light {
            position: [1.0, 4.0, -5.0],
            color: Some([0.3, 0.3, 0.3]),
        },
    ];
    scene.background = Some([0.08, 0.09, 0.12]);
    (scene, levels)
}

fn grow(
    out: &mut Vec<Primitive>,
    levels: &mut Vec<u32>,
    center: [f32; 3],
    radius: f32,
    up: [f32; 3],
    level: u32,
    depth: u32,
) {
    out.push(Primitive::Sphere(Sphere { center, radius }));
    levels.push(level);
    if level == depth {
        return;
    }
    // A frame around `up`.
    let helper = if up[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let side = normalize(cross(up, helper));
    let front = cross(side, up);
    let child = radius / 3.0;
    let reach = radius + child;
    let dirs = (0..9).map(|i: u32| {
        let (azimuth, elevation) = if i < 6 {
            (i as f32 * 60.0, -10.0f32)
        } else {
            (30.0 + (i - 6) as f32 * 120.0, 55.0)
        };
        let (az, el) = (azimuth.to_radians(), elevation.to_radians());
        let around = add(scale(side, az.cos()), scale(front, az.sin()));
        normalize(add(scale(around, el.cos()), scale(up, el.sin())))
    });
    for d in dirs {
        debug_assert!((dot(d, d) - 1.0).abs() < 1e-4);
        grow(
            out,
            levels,
            add(center, scale(d, reach)),
            child,
            d,
            level + 1,
            depth,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_bounds() {
        for depth in 0..4 {
            let (s, levels) = sphereflake(depth);
            let spheres = (9usize.pow(depth + 1) - 1) / 8;
            assert_eq!(s.sphere_count(), spheres);
            assert_eq!(s.triangle_count(), 2);
            assert_eq!(levels.len(), s.len());
            assert!(s.bounds().unwrap().check().is_ok());
        }
    }
}
