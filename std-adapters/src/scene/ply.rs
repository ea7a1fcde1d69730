//! ASCII PLY (Stanford polygon files): vertex positions and face index lists.

use std::io::BufRead;

use super::{
    parse_error, parse_f32, push_fan, quote, LineReader, Scene, SceneError, TokenReader,
    PREALLOC_CAP,
};

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(name: &str) -> Option<Ty> {
        Some(match name {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    /// The range of an integer type, `None` for floating point.
    fn int_range(self) -> Option<(i64, i64)> {
        Some(match self {
            Ty::I8 => (i8::MIN.into(), i8::MAX.into()),
            Ty::U8 => (0, u8::MAX.into()),
            Ty::I16 => (i16::MIN.into(), i16::MAX.into()),
            Ty::U16 => (0, u16::MAX.into()),
            Ty::I32 => (i32::MIN.into(), i32::MAX.into()),
            Ty::U32 => (0, u32::MAX.into()),
            Ty::F32 | Ty::F64 => return None,
        })
    }
}

#[derive(Debug)]
enum Kind {
    Scalar(Ty),
    List { count: Ty, item: Ty },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    line: usize,
    props: Vec<Property>,
}

/// Reads an ASCII PLY mesh.
///
/// The header must start with `ply` and `format ascii 1.0` (binary PLY is reported as
/// [`SceneError::Unsupported`]). The `vertex` element must have `x`, `y` and `z` properties (of
/// any type); its other properties are skipped. The `face` element must have a list property
/// named `vertex_indices` or `vertex_index` (any integer count and index types) holding 0-based
/// indices of at least three vertices; polygons are split into triangle fans. Other elements and
/// properties are read and discarded, and `comment`/`obj_info` lines are ignored. Tokens may be
/// spread over lines in any way; data after the last element is an error.
pub fn read_ply(r: impl BufRead) -> Result<Scene, SceneError> {
    let mut lines = LineReader::new(r);
    let elements = read_header(&mut lines)?;
    let mut tokens = TokenReader::new(lines);
    let mut scene = Scene::default();
    let mut vertices: Vec<[f32; 3]> = Vec::new();
    let mut poly: Vec<[f32; 3]> = Vec::new();

    for el in &elements {
        if el.props.is_empty() {
            // nothing to read, however large the count
            continue;
        }
        // where each property goes: an axis of the vertex position, the face's index list, or
        // nowhere
        let mut axis_of = vec![None; el.props.len()];
        let mut index_list = None;
        match el.name.as_str() {
            "vertex" => {
                for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
                    let Some(at) = el.props.iter().position(|p| p.name == name) else {
                        return Err(parse_error(
                            el.line,
                            format!("the vertex element has no '{name}' property"),
                        ));
                    };
                    if !matches!(el.props[at].kind, Kind::Scalar(_)) {
                        return Err(parse_error(
                            el.line,
                            format!("vertex property '{name}' is a list"),
                        ));
                    }
                    axis_of[at] = Some(axis);
                }
                vertices.reserve(clamp(el.count));
            }
            "face" => {
                let at = el
                    .props
                    .iter()
                    .position(|p| {
                        matches!(p.kind, Kind::List { .. })
                            && (p.name == "vertex_indices" || p.name == "vertex_index")
                    })
                    .ok_or_else(|| {
                        parse_error(el.line, "the face element has no vertex_indices list")
                    })?;
                if let Kind::List { item, .. } = el.props[at].kind {
                    if item.int_range().is_none() {
                        return Err(parse_error(
                            el.line,
                            "face vertex indices must have an integer type",
                        ));
                    }
                }
                index_list = Some(at);
                scene.primitives.reserve(clamp(el.count));
            }
            _ => {}
        }

        let truncated = |i: u64| {
            move |line: usize| {
                parse_error(
                    line,
                    format!(
                        "unexpected end of file in element '{}' (number {} of {})",
                        el.name,
                        i + 1,
                        el.count
                    ),
                )
            }
        };
        for i in 0..el.count {
            let mut xyz = [0.0f32; 3];
            for (pi, prop) in el.props.iter().enumerate() {
                match prop.kind {
                    Kind::Scalar(ty) => {
                        let (line, tok) = tokens.expect_token(truncated(i))?;
                        match axis_of[pi] {
                            Some(axis) if ty.int_range().is_none() => {
                                xyz[axis] = parse_f32(tok, line)?;
                            }
                            Some(axis) => xyz[axis] = value(tok, ty, line)? as f32,
                            None => {
                                value(tok, ty, line)?;
                            }
                        }
                    }
                    Kind::List { count, item } => {
                        let (line, tok) = tokens.expect_token(truncated(i))?;
                        let n = value(tok, count, line)?;
                        if n < 0.0 {
                            return Err(parse_error(
                                line,
                                format!("negative list length {}", quote(tok)),
                            ));
                        }
                        let n = n as u64;
                        let is_index = index_list == Some(pi);
                        if is_index {
                            if n < 3 {
                                return Err(parse_error(
                                    line,
                                    format!("face needs at least 3 vertices, found {n}"),
                                ));
                            }
                            poly.clear();
                        }
                        for _ in 0..n {
                            let (line, tok) = tokens.expect_token(truncated(i))?;
                            let v = value(tok, item, line)?;
                            if is_index {
                                // integer-typed, so `v` is an exact integer within i64
                                let index = v as i64;
                                let Some(p) =
                                    usize::try_from(index).ok().and_then(|k| vertices.get(k))
                                else {
                                    return Err(SceneError::IndexOutOfRange {
                                        line,
                                        index,
                                        vertices: vertices.len(),
                                    });
                                };
                                poly.push(*p);
                            }
                        }
                        if is_index {
                            push_fan(&mut scene, &poly);
                        }
                    }
                }
            }
            if el.name == "vertex" {
                vertices.push(xyz);
            }
        }
    }
    if let Some((line, tok)) = tokens.next_token()? {
        return Err(parse_error(
            line,
            format!("unexpected data {} after the last element", quote(tok)),
        ));
    }
    Ok(scene)
}

fn clamp(count: u64) -> usize {
    usize::try_from(count).map_or(PREALLOC_CAP, |n| n.min(PREALLOC_CAP))
}

/// Parses one value of type `ty`: an integer in range for integer types, any number for
/// floating-point types (NaN and infinities included; only positions are checked for those).
fn value(tok: &str, ty: Ty, line: usize) -> Result<f64, SceneError> {
    match ty.int_range() {
        Some((lo, hi)) => match tok.parse::<i64>() {
            Ok(v) if (lo..=hi).contains(&v) => Ok(v as f64),
            Ok(_) => Err(parse_error(
                line,
                format!("{} is out of range for {ty:?}", quote(tok)),
            )),
            Err(_) => Err(parse_error(
                line,
                format!("expected an integer, found {}", quote(tok)),
            )),
        },
        None => tok
            .parse::<f64>()
            .map_err(|_| parse_error(line, format!("expected a number, found {}", quote(tok)))),
    }
}

/// Reads the header up to and including `end_header`.
fn read_header<R: BufRead>(lines: &mut LineReader<R>) -> Result<Vec<Element>, SceneError> {
    match lines.next_line()? {
        Some((_, text)) if text.trim_ascii() == "ply" => {}
        Some((line, _)) => return Err(parse_error(line, "not a PLY file (no 'ply' line)")),
        None => return Err(parse_error(1, "empty input, expected a PLY header")),
    }
    let mut format_seen = false;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some((line, text)) = lines.next_line()? else {
            return Err(parse_error(
                lines.line(),
                "unexpected end of file in the PLY header (no end_header)",
            ));
        };
        let mut words = text.split_ascii_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        let words: Vec<&str> = words.collect();
        match keyword {
            "comment" | "obj_info" => {}
            "format" => {
                if format_seen {
                    return Err(parse_error(line, "second format line"));
                }
                format_seen = true;
                let [kind, version] = words[..] else {
                    return Err(parse_error(line, "expected 'format <kind> <version>'"));
                };
                match kind {
                    "ascii" => {}
                    "binary_little_endian" | "binary_big_endian" => {
                        return Err(SceneError::Unsupported {
                            message: format!(
                                "binary PLY ({kind}, line {line}); only ASCII PLY is read"
                            ),
                        })
                    }
                    _ => {
                        return Err(parse_error(
                            line,
                            format!("unknown PLY format {}", quote(kind)),
                        ))
                    }
                }
                if version != "1.0" {
                    return Err(SceneError::Unsupported {
                        message: format!("PLY version {} (line {line})", quote(version)),
                    });
                }
            }
            "element" => {
                if !format_seen {
                    return Err(parse_error(line, "element before the format line"));
                }
                let [name, count] = words[..] else {
                    return Err(parse_error(line, "expected 'element <name> <count>'"));
                };
                let count = count.parse::<u64>().map_err(|_| {
                    parse_error(line, format!("bad element count {}", quote(count)))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    line,
                    props: Vec::new(),
                });
            }
            "property" => {
                let Some(el) = elements.last_mut() else {
                    return Err(parse_error(line, "property before any element"));
                };
                let ty = |name: &str| {
                    Ty::parse(name).ok_or_else(|| {
                        parse_error(line, format!("unknown property type {}", quote(name)))
                    })
                };
                let (kind, name) = match words[..] {
                    ["list", count, item, name] => {
                        let count = ty(count)?;
                        if count.int_range().is_none() {
                            return Err(parse_error(
                                line,
                                "a list length must have an integer type",
                            ));
                        }
                        (
                            Kind::List {
                                count,
                                item: ty(item)?,
                            },
                            name,
                        )
                    }
                    [t, name] if t != "list" => (Kind::Scalar(ty(t)?), name),
                    _ => {
                        return Err(parse_error(
                            line,
                            "expected 'property <type> <name>' or \
                             'property list <count type> <item type> <name>'",
                        ))
                    }
                };
                if el.props.iter().any(|p| p.name == name) {
                    return Err(parse_error(
                        line,
                        format!("duplicate property {}", quote(name)),
                    ));
                }
                el.props.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => {
                if !words.is_empty() {
                    return Err(parse_error(line, "text after end_header"));
                }
                break;
            }
            k => {
                return Err(parse_error(
                    line,
                    format!("unknown PLY header line {}", quote(k)),
                ))
            }
        }
    }
    if !format_seen {
        return Err(parse_error(
            lines.line(),
            "PLY header without a format line",
        ));
    }
    let vertex_at = elements.iter().position(|e| e.name == "vertex");
    let face_at = elements.iter().position(|e| e.name == "face");
    if let Some(f) = face_at {
        match vertex_at {
            Some(v) if v < f => {}
            Some(_) => {
                return Err(SceneError::Unsupported {
                    message: "PLY face element before the vertex element".to_string(),
                })
            }
            None => {
                return Err(parse_error(
                    elements[f].line,
                    "a face element without a vertex element",
                ))
            }
        }
    }
    for (i, e) in elements.iter().enumerate() {
        if (e.name == "vertex" || e.name == "face")
            && elements[..i].iter().any(|o| o.name == e.name)
        {
            return Err(parse_error(e.line, format!("second '{}' element", e.name)));
        }
    }
    Ok(elements)
}

#[cfg(test)]
mod tests {
    use super::super::{Primitive, Triangle};
    use super::*;

    fn read(text: &str) -> Result<Scene, SceneError> {
        read_ply(text.as_bytes())
    }

    fn tri(scene: &Scene, i: usize) -> Triangle {
        match scene.primitives[i] {
            Primitive::Triangle(t) => t,
            other => panic!("primitive {i} is {other:?}"),
        }
    }

    #[track_caller]
    fn parse_err(text: &str, want_line: usize) -> String {
        match read(text) {
            Err(SceneError::Parse { line, message }) => {
                assert_eq!(line, want_line, "{message}");
                message
            }
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[track_caller]
    fn unsupported(text: &str) -> String {
        match read(text) {
            Err(SceneError::Unsupported { message }) => message,
            other => panic!("expected Unsupported, got {other:?}"),
        }
    }

    /// Header (10 lines, data starts on line 11) for `nv` vertices and `nf` faces.
    fn header(nv: &str, nf: &str) -> String {
        format!(
            "ply\nformat ascii 1.0\ncomment test\nelement vertex {nv}\nproperty float x\n\
             property float y\nproperty float z\nelement face {nf}\n\
             property list uchar int vertex_indices\nend_header\n"
        )
    }

    const VERTS: &str = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";

    #[test]
    fn basic_triangles_and_quads() {
        let text = format!("{}{VERTS}3 0 1 2\n4 0 1 2 3\n", header("4", "2"));
        let s = read(&text).unwrap();
        assert_eq!(s.triangle_count(), 3);
        assert_eq!(
            tri(&s, 0),
            Triangle {
                a: [0.0; 3],
                b: [1.0, 0.0, 0.0],
                c: [1.0, 1.0, 0.0]
            }
        );
        assert_eq!(tri(&s, 2).c, [0.0, 1.0, 0.0]);
        let b = s.bounds().unwrap();
        assert_eq!((b.lo, b.hi), ([0.0; 3], [1.0, 1.0, 0.0]));
    }

    #[test]
    fn extra_properties_other_elements_and_types() {
        let text = "ply\r\nformat ascii 1.0\r\nobj_info made by hand\r\n\
                    element material 1\r\nproperty uchar red\r\nproperty list int float weights\r\n\
                    element vertex 3\r\nproperty double nx\r\nproperty float32 z\r\n\
                    property int8 x\r\nproperty uchar flags\r\nproperty float64 y\r\n\
                    property list ushort uint16 neighbours\r\n\
                    element face 1\r\nproperty uchar material\r\n\
                    property list uint8 uint32 vertex_index\r\nproperty float quality\r\n\
                    element edge 2\r\nproperty int vertex1\r\nproperty int vertex2\r\n\
                    end_header\r\n\
                    200 2 0.5 nan\r\n\
                    0.1 3.5 -7 255 2.5 2 1 2\r\n\
                    0.1 0 1 0 0 0\r\n\
                    inf 0 0 0 1 1 0\r\n\
                    0 3 0 1\r\n2 -0.5\r\n\
                    0 1 1 2\r\n";
        let s = read(text).unwrap();
        assert_eq!(s.triangle_count(), 1);
        assert_eq!(
            tri(&s, 0),
            Triangle {
                a: [-7.0, 2.5, 3.5],
                b: [1.0, 0.0, 0.0],
                c: [0.0, 1.0, 0.0]
            }
        );
    }

    #[test]
    fn tokens_may_wrap_and_empty_elements() {
        let text = format!("{}0 0\n0 1 0\n0 1 1\n0\n3 0\n1 2", header("3", "1"));
        assert_eq!(read(&text).unwrap().triangle_count(), 1);
        let s = read(&header("0", "0")).unwrap();
        assert!(s.is_empty());
        let only_vertices =
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
             property float z\nend_header\n1 2 3\n";
        assert!(read(only_vertices).unwrap().is_empty());
    }

    #[test]
    fn huge_element_without_properties_is_instant() {
        let text = format!(
            "ply\nformat ascii 1.0\nelement nothing 18446744073709551615\n{}{VERTS}3 0 1 2\n",
            &header("4", "1")["ply\nformat ascii 1.0\n".len()..]
        );
        assert_eq!(read(&text).unwrap().triangle_count(), 1);
    }

    #[test]
    fn header_errors() {
        parse_err("", 1);
        parse_err("plyx\nformat ascii 1.0\n", 1);
        parse_err("v 0 0 0\n", 1);
        parse_err("ply\nformat ascii 1.0\nelement vertex 3\n", 3);
        parse_err("ply\nformat ascii 1.0\nformat ascii 1.0\n", 3);
        parse_err("ply\nformat ascii\nend_header\n", 2);
        parse_err("ply\nformat utf8 1.0\nend_header\n", 2);
        parse_err("ply\nelement vertex 1\nend_header\n", 2);
        parse_err("ply\nformat ascii 1.0\nproperty float x\nend_header\n", 3);
        parse_err("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", 3);
        parse_err("ply\nformat ascii 1.0\nelement vertex\nend_header\n", 3);
        parse_err(
            "ply\nformat ascii 1.0\nelement vertex 99999999999999999999\nend_header\n",
            3,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
            4,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\n",
            5,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement a 1\nproperty list float int b\nend_header\n",
            4,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement a 1\nproperty list int b\nend_header\n",
            4,
        );
        parse_err("ply\nformat ascii 1.0\nend_header junk\n", 3);
        parse_err("ply\nformat ascii 1.0\nelemnt vertex 1\n", 3);
        let m = parse_err(
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
             end_header\n1 2\n",
            3,
        );
        assert!(m.contains("'z'"), "{m}");
        parse_err(
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
             property list uchar float z\nend_header\n1 2\n",
            3,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
             property float z\nelement face 0\nproperty list uchar int vertex_list\n\
             end_header\n",
            7,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
             property float z\nelement face 0\nproperty list uchar float vertex_indices\n\
             end_header\n",
            7,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\n\
             end_header\n",
            3,
        );
        parse_err(
            "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
             property float z\nelement vertex 0\nend_header\n",
            7,
        );
    }

    #[test]
    fn unsupported_files() {
        let m = unsupported("ply\nformat binary_little_endian 1.0\nelement vertex 1\n\x01\x02");
        assert!(m.contains("binary"), "{m}");
        let mut bytes = b"ply\nformat binary_big_endian 1.0\nend_header\n".to_vec();
        bytes.extend([0xff, 0xfe, 0x00, 0x80]);
        assert!(matches!(
            read_ply(&bytes[..]),
            Err(SceneError::Unsupported { .. })
        ));
        unsupported("ply\nformat ascii 2.0\nend_header\n");
        unsupported(
            "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\n\
             element vertex 0\nproperty float x\nproperty float y\nproperty float z\n\
             end_header\n",
        );
    }

    #[test]
    fn body_errors() {
        // truncated vertex and face data; the line is the last one read
        let m = parse_err(&format!("{}0 0 0\n1 0 0\n", header("3", "1")), 12);
        assert!(m.contains("end of file"), "{m}");
        parse_err(&format!("{}{VERTS}3 0 1\n", header("4", "1")), 15);
        parse_err(&format!("{}{VERTS}", header("4", "1")), 14);
        // huge counts just run out of data
        parse_err(
            &format!("{}{VERTS}", header("18446744073709551615", "1")),
            14,
        );
        parse_err(
            &format!("{}{VERTS}3 0 1 2\n", header("4", "4000000000")),
            15,
        );
        parse_err(&format!("{}{VERTS}255 0 1 2\n", header("4", "1")), 15);
        // bad numbers
        parse_err(&format!("{}0 0 0\n1 x 0\n1 1 0\n", header("3", "0")), 12);
        parse_err(&format!("{}{VERTS}3 0 1 2.0\n", header("4", "1")), 15);
        parse_err(&format!("{}{VERTS}3 0 1 a\n", header("4", "1")), 15);
        parse_err(&format!("{}{VERTS}x 0 1 2\n", header("4", "1")), 15);
        parse_err(&format!("{}{VERTS}256 0 1 2\n", header("4", "1")), 15);
        parse_err(&format!("{}{VERTS}-3 0 1 2\n", header("4", "1")), 15);
        parse_err(
            &format!("{}{VERTS}3 0 1 2147483648\n", header("4", "1")),
            15,
        );
        // short faces
        let m = parse_err(&format!("{}{VERTS}2 0 1\n", header("4", "1")), 15);
        assert!(m.contains("at least 3"), "{m}");
        parse_err(&format!("{}{VERTS}0\n", header("4", "1")), 15);
        // trailing data
        parse_err(&format!("{}{VERTS}3 0 1 2\n\n7\n", header("4", "1")), 17);
        // invalid UTF-8 in the body
        let mut bytes = format!("{}0 0 0\n", header("2", "0")).into_bytes();
        bytes.extend(b"1 \xc3\x28 0\n");
        match read_ply(&bytes[..]) {
            Err(SceneError::Parse { line: 12, message }) => assert!(message.contains("UTF-8")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn index_and_value_errors() {
        for (face, index) in [
            ("3 0 1 4", 4),
            ("3 0 -1 2", -1),
            ("4 0 1 2 2147483647", i32::MAX.into()),
        ] {
            match read(&format!("{}{VERTS}3 0 1 2\n\n{face}\n", header("4", "2"))) {
                Err(SceneError::IndexOutOfRange {
                    line,
                    index: i,
                    vertices,
                }) => assert_eq!((line, i, vertices), (17, index, 4)),
                other => panic!("{face}: {other:?}"),
            }
        }
        for bad in ["nan", "inf", "-inf", "1e39"] {
            match read(&format!("{}0 0 0\n0 {bad} 0\n", header("2", "0"))) {
                Err(SceneError::NonFinite { line: 12 }) => {}
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn garbage_never_panics() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let prefix = header("3", "2");
        let alphabet = b"0123 -.\n\n\n3 1 2 e";
        for round in 0..2000 {
            let len = round % 120;
            let mut bytes = prefix.as_bytes().to_vec();
            if round % 3 == 0 {
                bytes.truncate(round % prefix.len());
            }
            bytes.extend((0..len).map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                if state.is_multiple_of(32) {
                    (state >> 24) as u8
                } else {
                    alphabet[(state >> 40) as usize % alphabet.len()]
                }
            }));
            if let Ok(s) = read_ply(&bytes[..]) {
                for b in s.aabbs() {
                    assert!(b.check().is_ok());
                }
            }
        }
    }
}
