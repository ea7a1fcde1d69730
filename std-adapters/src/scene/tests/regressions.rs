//! Regression tests for the reader findings of issue 15 (items 10–13), each from the issue's
//! reproducer, and the formats and limits added for them.

use std::io::{Read, Write};

use super::convert::{ascii_ply_to_binary, ascii_stl, binary_stl};
use crate::scene::*;

fn triangles(s: &Scene) -> Vec<Triangle> {
    s.triangles().copied().collect()
}

fn centroid(t: &Triangle) -> [f64; 3] {
    [0, 1, 2].map(|a| (f64::from(t.a[a]) + f64::from(t.b[a]) + f64::from(t.c[a])) / 3.0)
}

fn area(t: &Triangle) -> f64 {
    let d = |p: [f32; 3], q: [f32; 3]| [0, 1, 2].map(|a| f64::from(q[a]) - f64::from(p[a]));
    let (u, v) = (d(t.a, t.b), d(t.a, t.c));
    let c = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() / 2.0
}

/// The reproducer: one 66-corner face, a ring of radius 2 around a hole of radius 1
/// (32 corners each, joined by a bridge walked twice), in the plane z = 0.5 x (tilted, so the
/// dominant-plane projection is exercised).
fn ring_face() -> Vec<[f32; 3]> {
    let at = |r: f64, k: usize| {
        let a = (k % 32) as f64 / 32.0 * std::f64::consts::TAU;
        let (x, y) = ((r * a.cos()) as f32, (r * a.sin()) as f32);
        [x, y, 0.5 * x]
    };
    let mut poly: Vec<[f32; 3]> = (0..=32).map(|k| at(2.0, k)).collect();
    poly.extend((0..=32).map(|k| at(1.0, 32 - k)));
    poly
}

#[track_caller]
fn check_ring(s: &Scene) {
    let tris = triangles(s);
    assert_eq!(tris.len(), 64);
    for t in &tris {
        let c = centroid(t);
        assert!(c[0].hypot(c[1]) > 0.9, "a triangle fills the hole: {t:?}");
    }
    // the ring's area, stretched by the tilt: sqrt(1 + 0.5²)
    let sector = (std::f64::consts::TAU / 32.0).sin() / 2.0 * 32.0;
    let want = (4.0 - 1.0) * sector * 1.25f64.sqrt();
    let got: f64 = tris.iter().map(area).sum();
    assert!((got - want).abs() < 1e-4, "area {got}, want {want}");
}

#[test]
fn concave_ring_with_a_hole_is_not_filled_in_any_format() {
    let poly = ring_face();
    let mut obj = String::new();
    for p in &poly {
        obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    obj.push('f');
    for i in 1..=poly.len() {
        obj.push_str(&format!(" {i}"));
    }
    obj.push('\n');
    let from_obj = read_obj(obj.as_bytes()).unwrap();
    check_ring(&from_obj);

    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
        poly.len()
    );
    for p in &poly {
        ply.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
    }
    ply.push_str(&poly.len().to_string());
    for i in 0..poly.len() {
        ply.push_str(&format!(" {i}"));
    }
    ply.push('\n');
    let from_ply = read_ply(ply.as_bytes()).unwrap();
    check_ring(&from_ply);
    assert_eq!(from_ply.primitives, from_obj.primitives);

    let mut nff = format!("p {}\n", poly.len());
    for p in &poly {
        nff.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
    }
    let from_nff = read_nff(nff.as_bytes()).unwrap();
    assert_eq!(from_nff.primitives, from_obj.primitives);
}

#[test]
fn blender_header_line_is_a_warning() {
    let text =
        "ply\nformat ascii 1.0\nCreated by Blender3D 2.79 - www.blender.org, source file: ''\n\
                element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                element face 1\nproperty list uchar uint vertex_indices\nend_header\n\
                0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let s = read_ply(text.as_bytes()).unwrap();
    assert_eq!(s.triangle_count(), 1);
    assert_eq!(s.warnings.count, 1);
    let (at, message) = &s.warnings.first[0];
    assert_eq!(*at, Position::Line(3));
    assert!(message.contains("'Created'"), "{message}");
    // a Latin-1 comment is not decoded at all
    let latin1 = text
        .replace("Created by", "comment caf\u{e9} by")
        .replace('\u{e9}', "\u{1}");
    let mut bytes = latin1.into_bytes();
    let at = bytes.iter().position(|&b| b == 1).unwrap();
    bytes[at] = 0xe9;
    let s = read_ply(&bytes[..]).unwrap();
    assert_eq!((s.triangle_count(), s.warnings.count), (1, 0));
}

#[test]
fn latin1_byte_in_an_ignored_obj_statement() {
    let bytes =
        b"mtllib scene.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl caf\xe9\ng gr\xfcn\nf 1 2 3\n";
    let s = read_obj(&bytes[..]).unwrap();
    assert_eq!(s.triangle_count(), 1);
    assert_eq!(s.warnings.count, 0);
    // in a statement the reader uses it is still an error, on its line
    match read_obj(&b"v 0 0 0\nv 1 0 \xe9\n"[..]) {
        Err(SceneError::Parse { line: 2, message }) => assert!(message.contains("UTF-8")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn byte_order_marks() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
               property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
               end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let nff = "s 0 0 0 1\n";
    let stl = ascii_stl(&[[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]);
    for (format, text) in [
        (Format::Obj, obj),
        (Format::Ply, ply),
        (Format::Nff, nff),
        (Format::Stl, stl.as_str()),
    ] {
        let plain = read(text.as_bytes(), format).unwrap();
        let mut with_bom = vec![0xef, 0xbb, 0xbf];
        with_bom.extend_from_slice(text.as_bytes());
        let bom = read(&with_bom[..], format).unwrap();
        assert_eq!(bom, plain, "{format:?}");
        assert_eq!(bom.len(), 1);
        if format == Format::Stl {
            continue;
        }
        for mark in [[0xff, 0xfe], [0xfe, 0xff]] {
            // UTF-16 text: every ASCII character followed (or preceded) by a zero byte
            let mut utf16 = mark.to_vec();
            for b in text.bytes() {
                if mark[0] == 0xff {
                    utf16.extend([b, 0]);
                } else {
                    utf16.extend([0, b]);
                }
            }
            match read(&utf16[..], format) {
                Err(SceneError::Unsupported { message }) => {
                    assert!(message.contains("UTF-16"), "{message}")
                }
                other => panic!("{format:?}: {other:?}"),
            }
        }
    }
}

#[test]
fn obj_line_continuation() {
    let plain = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n".as_bytes()).unwrap();
    let continued = "v 0 0 \\\n0\nv 1 0 0\nv 0 \\\r\n1 0\nv 1 1 0\nf 1 \\  \n 2 \\\n4 \\\n3\n";
    let s = read_obj(continued.as_bytes()).unwrap();
    assert_eq!(s.primitives, plain.primitives);
    assert_eq!(s.len(), 2);
    // errors name the statement's first line; a continuation at the end of the file ends it
    match read_obj("v 0 0 0\nv 1 \\\nx 0\n".as_bytes()) {
        Err(SceneError::Parse { line: 2, .. }) => {}
        other => panic!("{other:?}"),
    }
    assert_eq!(read_obj("v 0 0 0 \\".as_bytes()).unwrap().len(), 0);
    // joined lines count against the line limit together
    let limits = Limits {
        max_line_bytes: 12,
        ..Limits::default()
    };
    match read_obj_with("v 0 0 \\\n0 \\\n0 0\n".as_bytes(), &limits) {
        Err(SceneError::Limit {
            at: Position::Line(3),
            kind: LimitKind::LineBytes,
            limit: 12,
        }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn huge_line_is_a_limit_error_in_every_text_format() {
    let limit = Limits::default().max_line_bytes;
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf");
    while text.len() < limit + 100 {
        text.push_str(" 1 2 3");
    }
    text.push('\n');
    match read_obj(text.as_bytes()) {
        Err(e @ SceneError::Limit { .. }) => {
            assert!(matches!(
                e,
                SceneError::Limit {
                    at: Position::Line(4),
                    kind: LimitKind::LineBytes,
                    ..
                }
            ));
            let m = e.to_string();
            assert!(
                m.starts_with("line 4: ") && m.contains("max_line_bytes = 4194304"),
                "{m}"
            );
            assert!(m.contains("--max-line-bytes"), "{m}");
        }
        other => panic!("{other:?}"),
    }
    let limits = Limits {
        max_line_bytes: 18,
        ..Limits::default()
    };
    let long = "s 0 0 0 1.00000000000001\n";
    for (format, text, line) in [
        (Format::Obj, "v 0 0 0\nv 0.0000000000000001 0 0\n", 2),
        (Format::Nff, long, 1),
        (
            Format::Ply,
            "ply\nformat ascii 1.0\ncomment a long comment line\n",
            3,
        ),
        (Format::Stl, "solid x\nfacet normal 0 0 1.000000000\n", 2),
    ] {
        match read_with(text.as_bytes(), format, &limits) {
            Err(SceneError::Limit {
                at: Position::Line(l),
                kind: LimitKind::LineBytes,
                limit: 18,
            }) => assert_eq!(l, line, "{format:?}"),
            other => panic!("{format:?}: {other:?}"),
        }
    }
}

/// A reader that counts the bytes handed through it.
struct Counting<R> {
    inner: R,
    bytes: std::rc::Rc<std::cell::Cell<u64>>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(out)?;
        self.bytes.set(self.bytes.get() + n as u64);
        Ok(n)
    }
}

#[test]
fn small_obj_gz_with_one_face_of_20_million_refs_stops_at_the_line_limit() {
    // the 39 KB file: three vertices and one face referring to them 2·10^7 times
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf").unwrap();
    let chunk = " 1 2 3".repeat(10_000);
    for _ in 0..20_000_000 / 30_000 {
        gz.write_all(chunk.as_bytes()).unwrap();
    }
    gz.write_all(b"\n").unwrap();
    let compressed = gz.finish().unwrap();
    assert!(compressed.len() < 200_000, "{} bytes", compressed.len());

    let seen = std::rc::Rc::new(std::cell::Cell::new(0u64));
    let input = Counting {
        inner: flate2::read::GzDecoder::new(&compressed[..]),
        bytes: seen.clone(),
    };
    match read_obj(std::io::BufReader::new(input)) {
        Err(SceneError::Limit {
            at: Position::Line(4),
            kind: LimitKind::LineBytes,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // it stopped right after the limit, not after the 40 MB of text
    let limit = Limits::default().max_line_bytes as u64;
    assert!(seen.get() <= limit + (1 << 16), "read {} bytes", seen.get());
}

#[test]
fn decompressed_byte_limit_counts_what_the_reader_sees() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(text.as_bytes()).unwrap();
    let compressed = gz.finish().unwrap();
    let dir = std::env::temp_dir().join(format!("slicemask-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.obj.gz");
    std::fs::write(&path, &compressed).unwrap();
    let mut limits = Limits {
        max_decompressed_bytes: text.len() as u64,
        ..Limits::default()
    };
    assert_eq!(read_path_with(&path, &limits).unwrap().len(), 1);
    limits.max_decompressed_bytes = 20;
    let e = read_path_with(&path, &limits).unwrap_err();
    match e.inner() {
        SceneError::Limit {
            at: Position::Line(3),
            kind: LimitKind::DecompressedBytes,
            limit: 20,
        } => {}
        other => panic!("{other:?}"),
    }
    let m = e.to_string();
    assert!(m.contains("t.obj.gz: line 3: ") && m.contains("max_decompressed_bytes = 20"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_limit_names_its_place() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 1 2 3 4\n";
    let check = |r: Result<Scene, SceneError>, want: (Position, LimitKind, u64)| match r {
        Err(SceneError::Limit { at, kind, limit }) => assert_eq!((at, kind, limit), want),
        other => panic!("{other:?}"),
    };
    let l = Limits {
        max_vertices: 3,
        ..Limits::default()
    };
    check(
        read_obj_with(obj.as_bytes(), &l),
        (Position::Line(4), LimitKind::Vertices, 3),
    );
    let l = Limits {
        max_primitives: 2,
        ..Limits::default()
    };
    check(
        read_obj_with(obj.as_bytes(), &l),
        (Position::Line(6), LimitKind::Primitives, 2),
    );
    let l = Limits {
        max_face_vertices: 3,
        ..Limits::default()
    };
    check(
        read_obj_with(obj.as_bytes(), &l),
        (Position::Line(6), LimitKind::FaceVertices, 3),
    );
    let nff = "s 0 0 0 1\ns 1 1 1 1\np 4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n";
    let mut l = Limits {
        max_primitives: 1,
        ..Limits::default()
    };
    check(
        read_nff_with(nff.as_bytes(), &l),
        (Position::Line(2), LimitKind::Primitives, 1),
    );
    l.max_primitives = 3;
    check(
        read_nff_with(nff.as_bytes(), &l),
        (Position::Line(3), LimitKind::Primitives, 3),
    );
    // binary PLY: the byte of the record where the limit was crossed
    let ply = ascii_ply_to_binary(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
         property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
         0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
        false,
    );
    let body = ply.len() as u64 - 4 * 12 - 17;
    let l = Limits {
        max_vertices: 2,
        ..Limits::default()
    };
    check(
        read_ply_with(&ply[..], &l),
        (Position::Byte(body + 36), LimitKind::Vertices, 2),
    );
    let l = Limits {
        max_face_vertices: 3,
        ..Limits::default()
    };
    check(
        read_ply_with(&ply[..], &l),
        (Position::Byte(body + 48), LimitKind::FaceVertices, 3),
    );
    let l = Limits {
        max_primitives: 1,
        ..Limits::default()
    };
    check(
        read_ply_with(&ply[..], &l),
        (Position::Byte(body + 48), LimitKind::Primitives, 1),
    );
    // binary STL
    let tri = [[0.0f32; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let stl = binary_stl(b"x", &[tri, tri, tri]);
    let l = Limits {
        max_primitives: 2,
        ..Limits::default()
    };
    check(
        read_stl_with(&stl[..], &l),
        (Position::Byte(84 + 100), LimitKind::Primitives, 2),
    );
}

/// An ASCII PLY using every property type, list properties with several count and item
/// types, the face element before the vertex element and unknown elements around them.
const MIXED_PLY: &str = "ply\nformat ascii 1.0\ncomment every type\n\
    element material 2\nproperty uchar red\nproperty list int float weights\n\
    property char c\nproperty short s\nproperty ushort us\nproperty uint ui\n\
    element face 3\nproperty int8 flags\nproperty list ushort uint vertex_indices\n\
    property double quality\nproperty list uint8 int16 other\n\
    element edge 1\nproperty list uchar uchar ends\n\
    element vertex 5\nproperty double x\nproperty int16 nx\nproperty float32 y\n\
    property uint8 tag\nproperty int32 z\nproperty list char double extra\n\
    element tail 2\nproperty float64 t\n\
    end_header\n\
    200 2 0.5 -1.25 -128 -32768 65535 4294967295\n\
    0 0 127 32767 0 0\n\
    -3 3 0 1 2 0.25 2 -7 7\n\
    1 4 4 3 2 1 -1e300 0\n\
    0 3 1 2 4 1e-300 1 -32768\n\
    2 0 255\n\
    0.1 -5 0.25 255 -2147483648 0\n\
    1 0 0 0 1 3 1e300 -1 0\n\
    1 0 1 0 7 0\n\
    0.3333333333333333 0 2.5 9 2147483647 2 0.5 0.5\n\
    -1e-40 0 -0 0 3 0\n\
    1.5\n-2.5\n";

#[test]
fn binary_ply_little_and_big_endian_equal_the_ascii_form() {
    let ascii = read_ply(MIXED_PLY.as_bytes()).unwrap();
    assert_eq!(ascii.triangle_count(), 1 + 2 + 1);
    // face 0 is 0 1 2; the first vertex is x = 0.1 (a double rounded once), y 0.25, z = -2^31
    assert_eq!(
        triangles(&ascii)[0].a,
        [0.1f64 as f32, 0.25, -2_147_483_648.0]
    );
    for big in [false, true] {
        let bytes = ascii_ply_to_binary(MIXED_PLY, big);
        let binary = read_ply(&bytes[..]).unwrap();
        assert_eq!(binary.primitives, ascii.primitives, "big endian: {big}");
        assert_eq!(binary.warnings.count, 0);
    }
}

#[test]
fn binary_ply_errors_name_the_byte() {
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
                  property float y\nproperty float z\nelement face 1\n\
                  property list uchar int vertex_indices\nend_header\n";
    let h = header.len() as u64;
    let mut good = header.as_bytes().to_vec();
    for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for x in v {
            good.extend_from_slice(&x.to_le_bytes());
        }
    }
    good.push(3);
    for i in [0i32, 1, 2] {
        good.extend_from_slice(&i.to_le_bytes());
    }
    assert_eq!(read_ply(&good[..]).unwrap().triangle_count(), 1);
    let binary_err = |bytes: &[u8]| match read_ply(bytes) {
        Err(SceneError::Binary { at, message }) => (at, message),
        other => panic!("{other:?}"),
    };
    // cut inside the last index
    let (at, m) = binary_err(&good[..good.len() - 2]);
    assert_eq!(at, Position::Byte(good.len() as u64 - 2));
    assert!(m.contains("element 'face' (number 1 of 1)"), "{m}");
    // a NaN coordinate: the offset of the value
    let mut nan = good.clone();
    nan[h as usize + 16..h as usize + 20].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(binary_err(&nan).0, Position::Byte(h + 16));
    // an index out of range and a negative one: the offset of the face
    let mut bad = good.clone();
    let last = bad.len() - 4;
    bad[last..].copy_from_slice(&3i32.to_le_bytes());
    let (at, m) = binary_err(&bad);
    assert_eq!(at, Position::Byte(h + 36));
    assert!(m.contains("vertex index 3 out of range"), "{m}");
    bad[last..].copy_from_slice(&(-1i32).to_le_bytes());
    let (at, m) = binary_err(&bad);
    assert_eq!(at, Position::Byte(h + 37 + 8));
    assert!(m.contains("vertex index -1"), "{m}");
    // trailing bytes are a warning
    let mut trailing = good.clone();
    trailing.extend_from_slice(b"\n\n");
    let s = read_ply(&trailing[..]).unwrap();
    assert_eq!(s.warnings.count, 1);
    assert_eq!(s.warnings.first[0].0, Position::Byte(good.len() as u64));
    // a huge element count with no data is only a truncation
    let huge = header.replace("element vertex 3", "element vertex 4000000000");
    let (at, _) = binary_err(huge.as_bytes());
    assert_eq!(at, Position::Byte(huge.len() as u64));
}

#[test]
fn stl_ascii_and_binary() {
    let tris = [
        [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[0.5, -2.0, 3.25], [1e-3, 7.0, -1.0], [100.0, 0.1, 0.2]],
    ];
    let want: Vec<Triangle> = tris.iter().map(|&[a, b, c]| Triangle { a, b, c }).collect();
    let ascii = read_stl(ascii_stl(&tris).as_bytes()).unwrap();
    assert_eq!(triangles(&ascii), want);
    assert_eq!(ascii.warnings.count, 0);
    for header in [
        &b"binary STL from a CAD tool"[..],
        b"solid but really binary",
    ] {
        let bytes = binary_stl(header, &tris);
        let s = read_stl(&bytes[..]).unwrap();
        assert_eq!(triangles(&s), want, "{:?}", String::from_utf8_lossy(header));
        // one byte at a time gives the same answer
        let slow = read_stl(std::io::BufReader::with_capacity(1, &bytes[..])).unwrap();
        assert_eq!(slow, s);
    }
    // binary: truncated, NaN, trailing data, too short for a header
    let bytes = binary_stl(b"x", &tris);
    match read_stl(&bytes[..bytes.len() - 1]) {
        Err(SceneError::Binary { at, message }) => {
            assert_eq!(at, Position::Byte(bytes.len() as u64 - 1));
            assert!(message.contains("triangle 2 of 2"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let mut nan = bytes.clone();
    nan[84 + 50 + 12 + 4..84 + 50 + 12 + 8].copy_from_slice(&f32::INFINITY.to_le_bytes());
    match read_stl(&nan[..]) {
        Err(SceneError::Binary { at, .. }) => assert_eq!(at, Position::Byte(84 + 50 + 16)),
        other => panic!("{other:?}"),
    }
    let mut trailing = bytes.clone();
    trailing.extend_from_slice(b"xyz");
    assert_eq!(read_stl(&trailing[..]).unwrap().warnings.count, 1);
    assert!(matches!(
        read_stl(&b"short"[..]),
        Err(SceneError::Binary { .. })
    ));
    let mut huge = binary_stl(b"x", &[]);
    huge[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        read_stl(&huge[..]),
        Err(SceneError::Binary { .. })
    ));
    // ASCII: several solids, a quad loop, a missing endsolid, and errors on their line
    let two = format!("{}{}", ascii_stl(&tris[..1]), ascii_stl(&tris[1..]));
    assert_eq!(read_stl(two.as_bytes()).unwrap().len(), 2);
    let quad = "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                vertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\n";
    let s = read_stl(quad.as_bytes()).unwrap();
    assert_eq!((s.len(), s.warnings.count), (2, 1));
    for (text, line) in [
        ("solid x\nfacet normal 0 0\n", 2),
        (
            "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\n",
            4,
        ),
        (
            "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\n",
            5,
        ),
        ("solid x\nfacet normal 0 0 1\nloop\n", 3),
        ("solid x\nfacet normal 0 0 1\n", 2),
        ("solid x\nendsolid\nvertex 1 2 3\n", 3),
    ] {
        match read_stl(text.as_bytes()) {
            Err(SceneError::Parse { line: l, .. } | SceneError::NonFinite { line: l }) => {
                assert_eq!(l, line, "{text:?}")
            }
            other => panic!("{text:?}: {other:?}"),
        }
    }
}

#[test]
fn real_dragon_binary_ply_equals_its_ascii_form() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/meshes/dragon_vrip_res4.ply.gz");
    let Ok(file) = std::fs::File::open(&path) else {
        assert!(
            std::env::var_os("SLICEMASK_SKIP_MISSING_DATA").is_some_and(|v| v == "1"),
            "{} not found (set SLICEMASK_SKIP_MISSING_DATA=1 to skip)",
            path.display()
        );
        return;
    };
    let mut text = String::new();
    flate2::read::GzDecoder::new(file)
        .read_to_string(&mut text)
        .unwrap();
    let ascii = read_ply(text.as_bytes()).unwrap();
    assert_eq!(ascii.triangle_count(), 11_102);
    for big in [false, true] {
        let binary = read_ply(&ascii_ply_to_binary(&text, big)[..]).unwrap();
        assert_eq!(binary.primitives, ascii.primitives);
    }
}
