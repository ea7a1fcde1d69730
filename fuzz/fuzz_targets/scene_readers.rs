//! Arbitrary bytes into the OBJ, PLY (ASCII and binary), NFF and STL (ASCII and binary)
//! readers: never a panic (nor a huge allocation: libFuzzer's malloc and RSS limits catch
//! those), the same answer whatever the reader's buffer size, and on `Ok` a scene whose every
//! number is finite, every radius `>= 0` and every bounding box finite with `lo <= hi`.
//!
//! Input layout: byte 0 picks the read buffer size, byte 1 whether the rest is repeated
//! (so inputs reach 1 MB, past the default line limit's neighbourhood and into the byte
//! budget) and which [`Limits`] apply (the defaults or tiny ones, so every limit is crossed).

#![no_main]

use std::io::{BufRead, BufReader};

use libfuzzer_sys::fuzz_target;
use slicemask::Aabb;
use slicemask_std::scene::{read_with, Format, Limits, Primitive, Scene, SceneError, Warnings};

const FORMATS: [Format; 4] = [Format::Obj, Format::Ply, Format::Nff, Format::Stl];

/// The largest input after repetition.
const MAX_INPUT: usize = 1 << 20;

/// The limits selected by the low bits of `choice`: the defaults, or each limit tiny.
fn limits(choice: u8) -> Limits {
    let mut l = Limits::default();
    match choice % 8 {
        1 => l.max_line_bytes = 40,
        2 => l.max_primitives = 3,
        3 => l.max_vertices = 4,
        4 => l.max_face_vertices = 4,
        5 => l.max_decompressed_bytes = 200,
        6 => {
            l.max_line_bytes = 1000;
            l.max_primitives = 100;
            l.max_vertices = 100;
            l.max_face_vertices = 16;
            l.max_decompressed_bytes = 10_000;
        }
        _ => {}
    }
    l
}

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
    let Warnings { count, first } = &scene.warnings;
    assert!(
        first.len() <= Warnings::KEPT && *count >= first.len() as u64,
        "{who}: warnings {:?}",
        scene.warnings
    );
}

/// `true` when the error says a limit in `limits` was crossed, or is no limit error at all.
fn limit_is_honest(e: &SceneError, limits: &Limits) -> bool {
    match e.inner() {
        SceneError::Limit { limit, kind, .. } => {
            use slicemask_std::scene::LimitKind::*;
            let want = match kind {
                LineBytes => limits.max_line_bytes as u64,
                Primitives => limits.max_primitives as u64,
                Vertices => limits.max_vertices as u64,
                FaceVertices => limits.max_face_vertices as u64,
                DecompressedBytes => limits.max_decompressed_bytes,
                _ => return false,
            };
            *limit == want
        }
        _ => true,
    }
}

/// A comparable form of a result: errors by their message.
fn outcome(r: &Result<Scene, SceneError>) -> Result<&Scene, String> {
    r.as_ref().map_err(|e| e.to_string())
}

fuzz_target!(|data: &[u8]| {
    let [cap, shape, body @ ..] = data else {
        return;
    };
    // The reader's buffer size: so line and token handling across buffer refills is
    // exercised (1 byte at a time, up to a few words).
    let cap = 1 + usize::from(cap % 13);
    let limits = limits(*shape);
    // Repeat the body up to 64 KiB, 256 KiB or 1 MiB in 3 of 32 inputs, so most runs stay
    // fast and the large ones still come up.
    let target = match shape >> 3 {
        29 => 1 << 16,
        30 => 1 << 18,
        31 => MAX_INPUT,
        _ => 0,
    };
    let mut input = body.to_vec();
    while !body.is_empty() && input.len() + body.len() <= target {
        input.extend_from_slice(body);
    }
    for format in FORMATS {
        let name = format!("{format:?}");
        let mut whole: &[u8] = &input;
        let first = read_with(&mut whole, format, &limits);
        let mut small = BufReader::with_capacity(cap, &input[..]);
        let second = read_with(&mut small as &mut dyn BufRead, format, &limits);
        assert_eq!(
            outcome(&first),
            outcome(&second),
            "{name}: a {cap}-byte read buffer changes the answer"
        );
        match &first {
            Ok(scene) => {
                check_scene(&name, scene);
                assert!(
                    scene.len() <= limits.max_primitives,
                    "{name}: over max_primitives"
                );
            }
            Err(e) => assert!(
                limit_is_honest(e, &limits),
                "{name}: {e:?} under {limits:?}"
            ),
        }
    }
});
