//! Wavefront OBJ: `v` and `f` statements; everything else a mesh file carries is skipped.

use std::io::BufRead;

use super::{
    parse_error, parse_f32, push_polygon, quote, LimitKind, Limits, LineReader, Position, Scene,
    SceneError,
};

/// Statements that are valid OBJ but carry nothing these readers use: other vertex data,
/// grouping and display attributes, points and lines, and free-form geometry.
#[rustfmt::skip]
const IGNORED: &[&str] = &[
    "vn", "vt", "vp",
    "o", "g", "s", "mg", "usemtl", "mtllib", "usemap", "maplib", "lod", "bevel", "c_interp",
    "d_interp", "shadow_obj", "trace_obj", "call", "csh",
    "p", "l",
    "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp",
    "end", "con", "ctech", "stech",
];

/// Reads a Wavefront OBJ mesh with the default [`Limits`].
///
/// Uses `v x y z [w]` vertices and `f` faces of any number (at least three) of vertex references,
/// each `v`, `v/vt`, `v//vn` or `v/vt/vn` with `v` 1-based or negative (relative to the vertices
/// read so far); faces are ear-clipped into triangles. Normals, texture coordinates, groups,
/// materials, smoothing groups, lines, free-form geometry and `#` comments are skipped without a
/// look at their bytes (a Latin-1 material name is fine); any other statement is skipped and
/// counted in [`Scene::warnings`]. A line ending in `\` continues on the next line. A face may
/// only refer to vertices defined above it.
pub fn read_obj(r: impl BufRead) -> Result<Scene, SceneError> {
    read_obj_with(r, &Limits::default())
}

/// [`read_obj`] with the given limits.
pub fn read_obj_with(r: impl BufRead, limits: &Limits) -> Result<Scene, SceneError> {
    let mut lines = LineReader::new(r, limits);
    let mut scene = Scene::default();
    let mut vertices: Vec<[f32; 3]> = Vec::new();
    let mut poly: Vec<[f32; 3]> = Vec::new();
    let mut statement: Vec<u8> = Vec::new();
    while let Some((line, bytes)) = lines.next_bytes()? {
        statement.clear();
        statement.extend_from_slice(bytes);
        // `\` at the end of a line joins the next one
        while let Some(cut) = continued(&statement) {
            statement.truncate(cut);
            statement.push(b' ');
            let Some((next, more)) = lines.next_bytes()? else {
                break;
            };
            if statement.len().saturating_add(more.len()) > limits.max_line_bytes {
                return Err(limits.exceeded(LimitKind::LineBytes, Position::Line(next)));
            }
            statement.extend_from_slice(more);
        }
        let content = match statement.iter().position(|&b| b == b'#') {
            Some(at) => statement.get(..at).unwrap_or_default(),
            None => &statement,
        };
        let Some(keyword) = content
            .split(u8::is_ascii_whitespace)
            .find(|w| !w.is_empty())
        else {
            continue;
        };
        if IGNORED.iter().any(|k| k.as_bytes() == keyword) {
            continue;
        }
        let Ok(text) = std::str::from_utf8(content) else {
            return Err(parse_error(line, "line is not valid UTF-8 text"));
        };
        let mut tokens = text.split_ascii_whitespace();
        let keyword = tokens.next().unwrap_or_default();
        match keyword {
            "v" => {
                let mut xyz = [0.0f32; 3];
                let mut n = 0;
                for t in tokens {
                    if let Some(slot) = xyz.get_mut(n) {
                        *slot = parse_f32(t, line)?;
                    } else if n < 7 {
                        // w, or the r g b some writers append: must be numbers, otherwise unused
                        t.parse::<f32>().map_err(|_| {
                            parse_error(line, format!("expected a number, found {}", quote(t)))
                        })?;
                    } else {
                        return Err(parse_error(line, "vertex with more than 7 numbers"));
                    }
                    n += 1;
                }
                if n < 3 {
                    return Err(parse_error(
                        line,
                        format!("vertex needs 3 coordinates, found {n}"),
                    ));
                }
                if vertices.len() >= limits.max_vertices {
                    return Err(limits.exceeded(LimitKind::Vertices, Position::Line(line)));
                }
                vertices.push(xyz);
            }
            "f" => {
                poly.clear();
                for t in tokens {
                    let index = vertex_ref(t, line)?;
                    let n = vertices.len();
                    let resolved = if index > 0 {
                        usize::try_from(index - 1).ok().filter(|&i| i < n)
                    } else if index < 0 {
                        usize::try_from(index.unsigned_abs())
                            .ok()
                            .and_then(|back| n.checked_sub(back))
                    } else {
                        None
                    };
                    match resolved.and_then(|i| vertices.get(i)) {
                        Some(&p) => {
                            if poly.len() >= limits.max_face_vertices {
                                return Err(
                                    limits.exceeded(LimitKind::FaceVertices, Position::Line(line))
                                );
                            }
                            poly.push(p);
                        }
                        None => {
                            return Err(SceneError::IndexOutOfRange {
                                line,
                                index,
                                vertices: n,
                            })
                        }
                    }
                }
                if poly.len() < 3 {
                    return Err(parse_error(
                        line,
                        format!("face needs at least 3 vertices, found {}", poly.len()),
                    ));
                }
                push_polygon(&mut scene, &poly, limits, Position::Line(line))?;
            }
            k => scene.warnings.add(
                Position::Line(line),
                format!("unknown OBJ statement {} ignored", quote(k)),
            ),
        }
    }
    Ok(scene)
}

/// Where a line ending in a `\` continuation mark (before its terminator and trailing
/// blanks) is to be cut, or `None` when it does not continue.
fn continued(line: &[u8]) -> Option<usize> {
    let end = line
        .iter()
        .rposition(|b| !b.is_ascii_whitespace())
        .map_or(0, |at| at + 1);
    match line.get(..end) {
        Some([.., b'\\']) => Some(end - 1),
        _ => None,
    }
}

/// The vertex index of a face reference `v`, `v/vt`, `v//vn` or `v/vt/vn`.
fn vertex_ref(token: &str, line: usize) -> Result<i64, SceneError> {
    let mut parts = token.split('/');
    let bad = || parse_error(line, format!("bad face vertex {}", quote(token)));
    let v = parts.next().unwrap_or("");
    let index = v.parse::<i64>().map_err(|_| bad())?;
    let mut extra = 0;
    for part in parts {
        extra += 1;
        if extra > 2 || !(part.is_empty() || part.parse::<i64>().is_ok()) {
            return Err(bad());
        }
    }
    Ok(index)
}

#[cfg(test)]
mod tests {
    use super::super::tests::support::*;
    use super::super::{Position, Triangle};
    use super::*;

    fn read(text: &str) -> Result<Scene, SceneError> {
        read_obj(text.as_bytes())
    }

    #[track_caller]
    fn index_err(text: &str, want: (usize, i64, usize)) {
        match read(text) {
            Err(SceneError::IndexOutOfRange {
                line,
                index,
                vertices,
            }) => assert_eq!((line, index, vertices), want),
            other => panic!("expected an index error, got {other:?}"),
        }
    }

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    #[test]
    fn triangle_and_bounds() {
        let s = read("v 0 0 0\nv 1 2 3\nv -1 0.5 1e1\nf 1 2 3\n").unwrap();
        assert_eq!(s.triangle_count(), 1);
        assert_eq!(
            triangle(&s, 0),
            Triangle {
                a: [0.0, 0.0, 0.0],
                b: [1.0, 2.0, 3.0],
                c: [-1.0, 0.5, 10.0]
            }
        );
        let b = s.bounds().unwrap();
        assert_eq!(b.lo, [-1.0, 0.0, 0.0]);
        assert_eq!(b.hi, [1.0, 2.0, 10.0]);
        assert!(s.camera.is_none() && s.lights.is_empty() && s.background.is_none());
    }

    #[test]
    fn polygons_are_fans() {
        let text = format!("{SQUARE}v 0.5 2 0\nf 1 2 3 4\nf 1 2 3 5 4\n");
        let s = read(&text).unwrap();
        assert_eq!(s.triangle_count(), 2 + 3);
        assert_eq!(triangle(&s, 0).a, [0.0, 0.0, 0.0]);
        assert_eq!(triangle(&s, 1).b, [1.0, 1.0, 0.0]);
        assert_eq!(triangle(&s, 1).c, [0.0, 1.0, 0.0]);
        for i in 2..5 {
            assert_eq!(triangle(&s, i).a, [0.0, 0.0, 0.0]);
        }
        assert_eq!(triangle(&s, 4).c, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn reference_forms_and_relative_indices() {
        let text = format!(
            "{SQUARE}vt 0 0\nvn 0 0 1\nf 1/1/1 2//1 3/1\nf -4 -3/1 -2//1 -1/1/1\nv 5 5 5\nf -1 1 2\n"
        );
        let s = read(&text).unwrap();
        assert_eq!(s.triangle_count(), 1 + 2 + 1);
        assert_eq!(
            triangle(&s, 1),
            triangle(&read(&format!("{SQUARE}f 1 2 3")).unwrap(), 0)
        );
        assert_eq!(triangle(&s, 3).a, [5.0, 5.0, 5.0]);
        assert_eq!(triangle(&s, 3).b, [0.0, 0.0, 0.0]);
    }

    #[test]
    fn ignored_statements_comments_and_crlf() {
        let text = "# a comment\r\nmtllib a.mtl\r\no thing\r\ng group one\r\ns off\r\n\
                    usemtl red\r\nv 0 0 0 1 # homogeneous w\r\nv 1 0 0 0.5 0.5 0.5\r\n\
                    v 0 1 0\r\nvt 0.5 0.5\r\nvn 0 0 1\r\nvp 0.1\r\n\r\n   \r\nl 1 2\r\n\
                    p 1\r\nf 1 2 3 # trailing\r\n#f 1 2 3\r\n\tf\t1 2  3";
        let s = read(text).unwrap();
        assert_eq!(s.triangle_count(), 2);
        assert_eq!(triangle(&s, 1).c, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn empty_input() {
        let s = read("").unwrap();
        assert!(s.is_empty());
        assert!(s.bounds().is_none());
        assert!(read("# nothing\n\n").unwrap().is_empty());
    }

    #[test]
    fn face_errors() {
        let m = parse_message(read(&format!("{SQUARE}f 1 2\n")), 5);
        assert!(m.contains("at least 3"), "{m}");
        parse_message(read(&format!("{SQUARE}f\n")), 5);
        parse_message(read(&format!("{SQUARE}f 1 2 x\n")), 5);
        parse_message(read(&format!("{SQUARE}f 1 2 /3\n")), 5);
        parse_message(read(&format!("{SQUARE}f 1 2 3/a\n")), 5);
        parse_message(read(&format!("{SQUARE}f 1 2 3/1/1/1\n")), 5);
        parse_message(read(&format!("{SQUARE}f 1 2 1.5\n")), 5);
        parse_message(read(&format!("{SQUARE}f 1 2 99999999999999999999\n")), 5);
        index_err(&format!("{SQUARE}f 1 2 5\n"), (5, 5, 4));
        index_err(&format!("{SQUARE}f 0 1 2\n"), (5, 0, 4));
        index_err(&format!("{SQUARE}f -1 -2 -5\n"), (5, -5, 4));
        index_err(&format!("{SQUARE}f 1 2 {}\n", i64::MIN), (5, i64::MIN, 4));
        index_err(&format!("{SQUARE}f 1 2 {}\n", i64::MAX), (5, i64::MAX, 4));
        // forward references are not allowed
        index_err("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", (3, 3, 2));
        index_err("f 1 2 3\n", (1, 1, 0));
    }

    #[test]
    fn vertex_errors() {
        parse_message(read("v 1 2\n"), 1);
        parse_message(read("v\n"), 1);
        parse_message(read("v 0 0 0\nv 1 two 3\n"), 2);
        parse_message(read("v 1 2 3 x\n"), 1);
        parse_message(read("v 1 2 3 4 5 6 7 8\n"), 1);
        for bad in ["nan", "inf", "-inf", "NaN", "infinity", "1e39", "-1e40"] {
            match read(&format!("v 0 0 0\n\nv 1 {bad} 2\n")) {
                Err(SceneError::NonFinite { line: 3 }) => {}
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn other_errors() {
        // an unknown statement is a warning naming it and its line
        let s = read("v 0 0 0\nply\nv 1 1 1\nfrobnicate 1 2\n").unwrap();
        assert_eq!(s.warnings.count, 2);
        assert_eq!(s.warnings.first[0].0, Position::Line(2));
        assert!(s.warnings.first[0].1.contains("'ply'"), "{:?}", s.warnings);
        assert_eq!(s.warnings.first[1].0, Position::Line(4));
        let s = read("v 0 0 0\n\u{a0}v 1 1 1\n").unwrap();
        assert_eq!(
            (s.warnings.count, s.warnings.first[0].0),
            (1, Position::Line(2))
        );
        match read_obj(&b"v 0 0 0\nv 1 1 \xff\n"[..]) {
            Err(SceneError::Parse { line: 2, message }) => assert!(message.contains("UTF-8")),
            other => panic!("{other:?}"),
        }
        struct Failing;
        impl std::io::Read for Failing {
            fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
                Err(std::io::Error::other("disk on fire"))
            }
        }
        match read_obj(std::io::BufReader::new(Failing)) {
            Err(e @ SceneError::Io(_)) => {
                assert!(e.to_string().contains("disk on fire"));
                assert!(std::error::Error::source(&e).is_some());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn garbage_never_panics() {
        super::super::tests::support::garbage_never_panics(
            0x1234_5678_9abc_def0u64,
            b"",
            b"vf 0123456789-./#\n\r\tenaixyzp",
            200,
            |bytes| read_obj(bytes),
        );
    }
}
