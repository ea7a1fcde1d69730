//! Arbitrary bytes into the OBJ, PLY and NFF readers: never a panic (nor a huge
//! allocation: libFuzzer's malloc and RSS limits catch those), the same answer whatever
//! the reader's buffer size, and on `Ok` a scene whose every number is finite, every
//! radius `>= 0` and every bounding box finite with `lo <= hi`.

#![no_main]

use std::io::{BufRead, BufReader};

use libfuzzer_sys::fuzz_target;
use slicemask::Aabb;
use slicemask_std::scene::{read_nff, read_obj, read_ply, Primitive, Scene, SceneError};

type Reader = fn(&mut dyn BufRead) -> Result<Scene, SceneError>;

const READERS: [(&str, Reader); 3] = [
    ("read_obj", |r| read_obj(r)),
    ("read_ply", |r| read_ply(r)),
    ("read_nff", |r| read_nff(r)),
];

fn finite(v: &[f32]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn check_box(who: &str, what: &str, b: &Aabb<3>) {
    assert!(
        finite(&b.lo) && finite(&b.hi) && (0..3).all(|a| b.lo[a] <= b.hi[a]),
        "{who}: {what} has a bad box {b:?}"
    );
}

fn check_scene(who: &str, scene: &Scene) {
    let boxes = scene.aabbs();
    assert_eq!(boxes.len(), scene.len(), "{who}: aabbs() length");
    for (i, (p, b)) in scene.primitives.iter().zip(&boxes).enumerate() {
        check_box(who, &format!("primitive {i} ({p:?})"), b);
        let ok = match p {
            Primitive::Triangle(t) => finite(&t.a) && finite(&t.b) && finite(&t.c),
            Primitive::Sphere(s) => finite(&s.center) && s.radius.is_finite() && s.radius >= 0.0,
            Primitive::Cone(c) => {
                finite(&c.base)
                    && finite(&c.apex)
                    && c.base_radius.is_finite()
                    && c.base_radius >= 0.0
                    && c.apex_radius.is_finite()
                    && c.apex_radius >= 0.0
            }
        };
        assert!(
            ok,
            "{who}: primitive {i} has a non-finite value or a negative radius: {p:?}"
        );
    }
    match scene.bounds() {
        None => assert!(
            scene.is_empty(),
            "{who}: bounds() is None for a non-empty scene"
        ),
        Some(all) => {
            check_box(who, "bounds()", &all);
            for b in &boxes {
                let inside = (0..3).all(|a| all.lo[a] <= b.lo[a] && b.hi[a] <= all.hi[a]);
                assert!(inside, "{who}: bounds() {all:?} does not hold {b:?}");
            }
        }
    }
    let counted = scene.triangle_count() + scene.sphere_count() + scene.cone_count();
    assert_eq!(
        counted,
        scene.len(),
        "{who}: the per-kind counts do not add up"
    );
    if let Some(c) = &scene.camera {
        let ok = finite(&c.from) && finite(&c.at) && finite(&c.up);
        assert!(
            ok && c.angle_deg.is_finite() && c.hither.is_finite(),
            "{who}: camera {c:?}"
        );
    }
    for l in &scene.lights {
        assert!(
            finite(&l.position) && l.color.is_none_or(|c| finite(&c)),
            "{who}: light {l:?}"
        );
    }
    if let Some(bg) = &scene.background {
        assert!(finite(bg), "{who}: background {bg:?}");
    }
}

/// A comparable form of a result: errors by their message.
fn outcome(r: &Result<Scene, SceneError>) -> Result<&Scene, String> {
    r.as_ref().map_err(|e| e.to_string())
}

fuzz_target!(|data: &[u8]| {
    // The reader's buffer size: from a byte of the input, so line and token handling
    // across buffer refills is exercised (1 byte at a time, up to a few words).
    let cap = 1 + usize::from(data.first().copied().unwrap_or(0) % 13);
    for (name, read) in READERS {
        let mut whole: &[u8] = data;
        let first = read(&mut whole);
        let mut small = BufReader::with_capacity(cap, data);
        let second = read(&mut small);
        assert_eq!(
            outcome(&first),
            outcome(&second),
            "{name}: a {cap}-byte read buffer changes the answer"
        );
        if let Ok(scene) = &first {
            check_scene(name, scene);
        }
    }
});
