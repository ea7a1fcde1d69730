//! PLY (Stanford polygon files), ASCII and binary of either byte order: vertex positions and
//! face index lists.

use std::io::{self, BufRead, Read};

use super::limits::Budget;
use super::{
    parse_error, parse_f32, push_polygon, quote, LimitKind, Limits, LineReader, Position, Scene,
    SceneError, TokenReader, PREALLOC_CAP,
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

    /// Size of one binary value in bytes.
    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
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

/// How the body is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

/// Reads a PLY mesh (ASCII, `binary_little_endian` or `binary_big_endian`) with the default
/// [`Limits`].
///
/// The header must start with `ply` and a `format` line of version 1.0. The `vertex` element
/// must have `x`, `y` and `z` properties (of any type); its other properties are skipped. The
/// `face` element must have a list property named `vertex_indices` or `vertex_index` (any
/// integer count and index types) holding 0-based indices of at least three vertices; polygons
/// are ear-clipped into triangles. The two elements may come in either order, among any number
/// of other elements, whose data is read and discarded. `comment` and `obj_info` lines are
/// ignored; any other unknown header line is counted in [`Scene::warnings`]. In ASCII bodies
/// tokens may be spread over lines in any way and data after the last element is an error; in
/// binary bodies trailing bytes are a warning. A UTF-8 byte-order mark is skipped.
pub fn read_ply(r: impl BufRead) -> Result<Scene, SceneError> {
    read_ply_with(r, &Limits::default())
}

/// [`read_ply`] with the given limits.
pub fn read_ply_with(r: impl BufRead, limits: &Limits) -> Result<Scene, SceneError> {
    let mut lines = LineReader::new(r, limits);
    let mut scene = Scene::default();
    let (encoding, elements) = read_header(&mut lines, &mut scene)?;
    let mut mesh = Mesh::new(*limits);
    match encoding {
        Encoding::Ascii => {
            let mut source = Ascii(TokenReader::new(lines));
            read_body(&elements, &mut source, &mut mesh)?;
            if let Some((line, tok)) = source.0.next_token()? {
                return Err(parse_error(
                    line,
                    format!("unexpected data {} after the last element", quote(tok)),
                ));
            }
        }
        Encoding::LittleEndian | Encoding::BigEndian => {
            let mut source = Binary {
                input: lines.rest(),
                big_endian: encoding == Encoding::BigEndian,
                last: 0,
            };
            read_body(&elements, &mut source, &mut mesh)?;
            let at = source.position();
            if !source.input.fill_buf()?.is_empty() {
                scene
                    .warnings
                    .add(at, "data after the last element ignored");
            }
        }
    }
    mesh.finish(&mut scene)?;
    Ok(scene)
}

/// Vertices and faces as read; faces are resolved once every element has been read, since
/// the face element may come before the vertex element.
struct Mesh {
    limits: Limits,
    vertices: Vec<[f32; 3]>,
    /// Where each face was found and how many corners it has.
    faces: Vec<(Position, u32)>,
    /// Every face's corner indices, one after the other.
    indices: Vec<u32>,
    /// Triangles the faces read so far will make.
    triangles: usize,
}

impl Mesh {
    fn new(limits: Limits) -> Self {
        Mesh {
            limits,
            vertices: Vec::new(),
            faces: Vec::new(),
            indices: Vec::new(),
            triangles: 0,
        }
    }

    fn finish(self, scene: &mut Scene) -> Result<(), SceneError> {
        // the faces are all read, so this is what the scene will hold, not a claim of the header
        scene
            .primitives
            .try_reserve_exact(self.triangles)
            .map_err(|_| SceneError::Unsupported {
                message: format!("out of memory for {} triangles", self.triangles),
            })?;
        let mut poly: Vec<[f32; 3]> = Vec::new();
        let mut rest = self.indices.as_slice();
        for &(at, n) in &self.faces {
            let (face, tail) = rest.split_at(usize::try_from(n).unwrap_or(0).min(rest.len()));
            rest = tail;
            poly.clear();
            for &index in face {
                let Some(p) = usize::try_from(index)
                    .ok()
                    .and_then(|i| self.vertices.get(i))
                else {
                    return Err(index_error(at, index.into(), self.vertices.len()));
                };
                poly.push(*p);
            }
            push_polygon(scene, &poly, &self.limits, at)?;
        }
        Ok(())
    }
}

/// Where the values of a body come from.
trait Values {
    /// Where the next value starts (in text: the line of the last token read).
    fn position(&self) -> Position;
    /// Where the last value read started.
    fn last(&self) -> Position;
    /// The next value of type `ty` (integers checked to be in range), `None` at the end of
    /// the input.
    fn number(&mut self, ty: Ty) -> Result<Option<f64>, SceneError>;
    /// The next value as a vertex coordinate: finite, rounded once to `f32`.
    fn coordinate(&mut self, ty: Ty) -> Result<Option<f32>, SceneError>;
}

struct Ascii<R>(TokenReader<R>);

impl<R: BufRead> Values for Ascii<R> {
    fn position(&self) -> Position {
        Position::Line(self.0.line())
    }

    fn last(&self) -> Position {
        Position::Line(self.0.line())
    }

    fn number(&mut self, ty: Ty) -> Result<Option<f64>, SceneError> {
        match self.0.next_token()? {
            None => Ok(None),
            Some((line, tok)) => value(tok, ty, line).map(Some),
        }
    }

    fn coordinate(&mut self, ty: Ty) -> Result<Option<f32>, SceneError> {
        match self.0.next_token()? {
            None => Ok(None),
            // parsed straight to f32 so the decimal is rounded once
            Some((line, tok)) if ty.int_range().is_none() => parse_f32(tok, line).map(Some),
            Some((line, tok)) => value(tok, ty, line).map(|v| Some(v as f32)),
        }
    }
}

struct Binary<'a, R> {
    input: &'a mut Budget<R>,
    big_endian: bool,
    /// Offset of the last value read.
    last: u64,
}

impl<R: BufRead> Binary<'_, R> {
    /// The next `ty.size()` bytes, `None` if the input ends first.
    fn raw(&mut self, ty: Ty) -> Result<Option<[u8; 8]>, SceneError> {
        self.last = self.input.offset();
        let mut bytes = [0u8; 8];
        let want = bytes.get_mut(..ty.size()).unwrap_or_default();
        let mut got = 0;
        while got < want.len() {
            match self.input.read(want.get_mut(got..).unwrap_or_default()) {
                Ok(0) => return Ok(None),
                Ok(n) => got += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e.into()),
            }
        }
        Ok(Some(bytes))
    }
}

impl<R: BufRead> Values for Binary<'_, R> {
    fn position(&self) -> Position {
        Position::Byte(self.input.offset())
    }

    fn last(&self) -> Position {
        Position::Byte(self.last)
    }

    fn number(&mut self, ty: Ty) -> Result<Option<f64>, SceneError> {
        let Some(b) = self.raw(ty)? else {
            return Ok(None);
        };
        let big = self.big_endian;
        macro_rules! decode {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                f64::from(if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                })
            }};
        }
        Ok(Some(match ty {
            Ty::I8 => decode!(i8, 1),
            Ty::U8 => decode!(u8, 1),
            Ty::I16 => decode!(i16, 2),
            Ty::U16 => decode!(u16, 2),
            Ty::I32 => decode!(i32, 4),
            Ty::U32 => decode!(u32, 4),
            Ty::F32 => decode!(f32, 4),
            Ty::F64 => decode!(f64, 8),
        }))
    }

    fn coordinate(&mut self, ty: Ty) -> Result<Option<f32>, SceneError> {
        let at = self.position();
        let Some(v) = self.number(ty)? else {
            return Ok(None);
        };
        // f32 values convert exactly; f64 ones round once
        let v = v as f32;
        if v.is_finite() {
            Ok(Some(v))
        } else {
            Err(non_finite(at))
        }
    }
}

/// A `NonFinite` error at a line, or a binary-data error at a byte.
fn non_finite(at: Position) -> SceneError {
    match at {
        Position::Line(line) => SceneError::NonFinite { line },
        at => SceneError::Binary {
            at,
            message: "non-finite coordinate (NaN, infinity or overflow)".to_string(),
        },
    }
}

/// A vertex index out of range, at a line or a byte.
fn index_error(at: Position, index: i64, vertices: usize) -> SceneError {
    match at {
        Position::Line(line) => SceneError::IndexOutOfRange {
            line,
            index,
            vertices,
        },
        at => SceneError::Binary {
            at,
            message: format!("vertex index {index} out of range ({vertices} vertices available)"),
        },
    }
}

/// Malformed data at a line or a byte.
fn data_error(at: Position, message: String) -> SceneError {
    match at {
        Position::Line(line) => parse_error(line, message),
        at => SceneError::Binary { at, message },
    }
}

/// Reads every element's records into `mesh`.
fn read_body(
    elements: &[Element],
    source: &mut impl Values,
    mesh: &mut Mesh,
) -> Result<(), SceneError> {
    for el in elements {
        if el.props.is_empty() {
            // nothing to read, however large the count
            continue;
        }
        // where each property goes: an axis of the vertex position, the face's index list, or
        // nowhere
        let mut axis_of = vec![None; el.props.len()];
        let mut index_list = None;
        let is_vertex = el.name == "vertex";
        match el.name.as_str() {
            "vertex" => {
                for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
                    let Some(at) = el.props.iter().position(|p| p.name == name) else {
                        return Err(parse_error(
                            el.line,
                            format!("the vertex element has no '{name}' property"),
                        ));
                    };
                    if !matches!(el.props.get(at).map(|p| &p.kind), Some(Kind::Scalar(_))) {
                        return Err(parse_error(
                            el.line,
                            format!("vertex property '{name}' is a list"),
                        ));
                    }
                    if let Some(slot) = axis_of.get_mut(at) {
                        *slot = Some(axis);
                    }
                }
                mesh.vertices.reserve(clamp(el.count));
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
                if let Some(Kind::List { item, .. }) = el.props.get(at).map(|p| &p.kind) {
                    if item.int_range().is_none() {
                        return Err(parse_error(
                            el.line,
                            "face vertex indices must have an integer type",
                        ));
                    }
                }
                index_list = Some(at);
                mesh.faces.reserve(clamp(el.count));
            }
            _ => {}
        }

        let truncated = |i: u64, at: Position| {
            data_error(
                at,
                format!(
                    "unexpected end of file in element '{}' (number {} of {})",
                    el.name,
                    i + 1,
                    el.count
                ),
            )
        };
        for i in 0..el.count {
            let mut xyz = [0.0f32; 3];
            for (pi, prop) in el.props.iter().enumerate() {
                match prop.kind {
                    Kind::Scalar(ty) => {
                        match axis_of.get(pi).copied().flatten() {
                            Some(axis) => {
                                let Some(v) = source.coordinate(ty)? else {
                                    return Err(truncated(i, source.position()));
                                };
                                if let Some(slot) = xyz.get_mut(axis) {
                                    *slot = v;
                                }
                            }
                            None => {
                                if source.number(ty)?.is_none() {
                                    return Err(truncated(i, source.position()));
                                }
                            }
                        };
                    }
                    Kind::List { count, item } => {
                        let Some(n) = source.number(count)? else {
                            return Err(truncated(i, source.position()));
                        };
                        let at = source.last();
                        if n < 0.0 {
                            return Err(data_error(at, format!("negative list length {n}")));
                        }
                        // integer-typed, so `n` is an exact integer below 2^32
                        let n = n as u64;
                        let is_index = index_list == Some(pi);
                        if is_index {
                            if n < 3 {
                                return Err(data_error(
                                    at,
                                    format!("face needs at least 3 vertices, found {n}"),
                                ));
                            }
                            if n > mesh.limits.max_face_vertices as u64 {
                                return Err(mesh.limits.exceeded(LimitKind::FaceVertices, at));
                            }
                            let more = usize::try_from(n - 2).unwrap_or(usize::MAX);
                            mesh.triangles = match mesh.triangles.checked_add(more) {
                                Some(t) if t <= mesh.limits.max_primitives => t,
                                _ => return Err(mesh.limits.exceeded(LimitKind::Primitives, at)),
                            };
                            mesh.faces.push((at, u32::try_from(n).unwrap_or(u32::MAX)));
                        }
                        for _ in 0..n {
                            let Some(v) = source.number(item)? else {
                                return Err(truncated(i, source.position()));
                            };
                            let item_at = source.last();
                            if is_index {
                                // integer-typed, so `v` is an exact integer within i64
                                let index = v as i64;
                                let Ok(index) = u32::try_from(index) else {
                                    return Err(index_error(item_at, index, mesh.vertices.len()));
                                };
                                mesh.indices.push(index);
                            }
                        }
                    }
                }
            }
            if is_vertex {
                if mesh.vertices.len() >= mesh.limits.max_vertices {
                    return Err(mesh.limits.exceeded(LimitKind::Vertices, source.position()));
                }
                mesh.vertices.push(xyz);
            }
        }
    }
    Ok(())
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
fn read_header<R: BufRead>(
    lines: &mut LineReader<R>,
    scene: &mut Scene,
) -> Result<(Encoding, Vec<Element>), SceneError> {
    match lines.next_bytes()? {
        Some((_, text)) if text.trim_ascii() == b"ply" => {}
        Some((line, _)) => return Err(parse_error(line, "not a PLY file (no 'ply' line)")),
        None => return Err(parse_error(1, "empty input, expected a PLY header")),
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some((line, bytes)) = lines.next_bytes()? else {
            return Err(parse_error(
                lines.line(),
                "unexpected end of file in the PLY header (no end_header)",
            ));
        };
        let first = bytes.split(u8::is_ascii_whitespace).find(|w| !w.is_empty());
        let Some(first) = first else {
            continue;
        };
        if first == b"comment" || first == b"obj_info" {
            // free text, in whatever encoding the writer used
            continue;
        }
        let Ok(text) = std::str::from_utf8(bytes) else {
            scene.warnings.add(
                Position::Line(line),
                "header line that is not UTF-8 text ignored",
            );
            continue;
        };
        let mut words = text.split_ascii_whitespace();
        let keyword = words.next().unwrap_or_default();
        let words: Vec<&str> = words.collect();
        match keyword {
            "format" => {
                if encoding.is_some() {
                    return Err(parse_error(line, "second format line"));
                }
                let [kind, version] = words[..] else {
                    return Err(parse_error(line, "expected 'format <kind> <version>'"));
                };
                encoding = Some(match kind {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::LittleEndian,
                    "binary_big_endian" => Encoding::BigEndian,
                    _ => {
                        return Err(parse_error(
                            line,
                            format!("unknown PLY format {}", quote(kind)),
                        ))
                    }
                });
                if version != "1.0" {
                    return Err(SceneError::Unsupported {
                        message: format!("PLY version {} (line {line})", quote(version)),
                    });
                }
            }
            "element" => {
                if encoding.is_none() {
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
                // Blender writes "Created by Blender3D ..." without `comment`; such lines
                // carry nothing the reader needs
                scene.warnings.add(
                    Position::Line(line),
                    format!("unknown PLY header line {} ignored", quote(k)),
                );
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(parse_error(
            lines.line(),
            "PLY header without a format line",
        ));
    };
    let vertex_at = elements.iter().position(|e| e.name == "vertex");
    if let (Some(face), None) = (elements.iter().find(|e| e.name == "face"), vertex_at) {
        return Err(parse_error(
            face.line,
            "a face element without a vertex element",
        ));
    }
    for (i, e) in elements.iter().enumerate() {
        if (e.name == "vertex" || e.name == "face")
            && elements
                .get(..i)
                .unwrap_or_default()
                .iter()
                .any(|o| o.name == e.name)
        {
            return Err(parse_error(e.line, format!("second '{}' element", e.name)));
        }
    }
    Ok((encoding, elements))
}

#[cfg(test)]
mod tests {
    use super::super::tests::support::*;
    use super::super::Triangle;
    use super::*;

    fn read(text: &str) -> Result<Scene, SceneError> {
        read_ply(text.as_bytes())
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
            triangle(&s, 0),
            Triangle {
                a: [0.0; 3],
                b: [1.0, 0.0, 0.0],
                c: [1.0, 1.0, 0.0]
            }
        );
        assert_eq!(triangle(&s, 2).c, [0.0, 1.0, 0.0]);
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
            triangle(&s, 0),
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
        parse_message(read(""), 1);
        parse_message(read("plyx\nformat ascii 1.0\n"), 1);
        parse_message(read("v 0 0 0\n"), 1);
        parse_message(read("ply\nformat ascii 1.0\nelement vertex 3\n"), 3);
        parse_message(read("ply\nformat ascii 1.0\nformat ascii 1.0\n"), 3);
        parse_message(read("ply\nformat ascii\nend_header\n"), 2);
        parse_message(read("ply\nformat utf8 1.0\nend_header\n"), 2);
        parse_message(read("ply\nelement vertex 1\nend_header\n"), 2);
        parse_message(
            read("ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
            3,
        );
        parse_message(
            read("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n"),
            3,
        );
        parse_message(
            read("ply\nformat ascii 1.0\nelement vertex\nend_header\n"),
            3,
        );
        parse_message(
            read("ply\nformat ascii 1.0\nelement vertex 99999999999999999999\nend_header\n"),
            3,
        );
        parse_message(
            read("ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n"),
            4,
        );
        parse_message(
            read("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\n"),
            5,
        );
        parse_message(
            read("ply\nformat ascii 1.0\nelement a 1\nproperty list float int b\nend_header\n"),
            4,
        );
        parse_message(
            read("ply\nformat ascii 1.0\nelement a 1\nproperty list int b\nend_header\n"),
            4,
        );
        parse_message(read("ply\nformat ascii 1.0\nend_header junk\n"), 3);
        parse_message(read("ply\nformat ascii 1.0\nelemnt vertex 1\n"), 3);
        let m = parse_message(
            read(
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
             end_header\n1 2\n",
            ),
            3,
        );
        assert!(m.contains("'z'"), "{m}");
        parse_message(
            read(
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
             property list uchar float z\nend_header\n1 2\n",
            ),
            3,
        );
        parse_message(
            read(
                "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
             property float z\nelement face 0\nproperty list uchar int vertex_list\n\
             end_header\n",
            ),
            7,
        );
        parse_message(
            read(
                "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
             property float z\nelement face 0\nproperty list uchar float vertex_indices\n\
             end_header\n",
            ),
            7,
        );
        parse_message(
            read(
                "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\n\
             end_header\n",
            ),
            3,
        );
        parse_message(
            read(
                "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
             property float z\nelement vertex 0\nend_header\n",
            ),
            7,
        );
    }

    #[test]
    fn unsupported_files() {
        let m = unsupported("ply\nformat ascii 2.0\nend_header\n");
        assert!(m.contains("'2.0'"), "{m}");
        // binary data after the last element is a warning, not an error
        let mut bytes = b"ply\nformat binary_big_endian 1.0\nend_header\n".to_vec();
        bytes.extend([0xff, 0xfe, 0x00, 0x80]);
        let s = read_ply(&bytes[..]).unwrap();
        assert!(s.is_empty());
        assert_eq!(s.warnings.count, 1);
        assert_eq!(
            s.warnings.first[0].0,
            Position::Byte(bytes.len() as u64 - 4)
        );
    }

    #[test]
    fn body_errors() {
        // truncated vertex and face data; the line is the last one read
        let m = parse_message(read(&format!("{}0 0 0\n1 0 0\n", header("3", "1"))), 12);
        assert!(m.contains("end of file"), "{m}");
        parse_message(read(&format!("{}{VERTS}3 0 1\n", header("4", "1"))), 15);
        parse_message(read(&format!("{}{VERTS}", header("4", "1"))), 14);
        // huge counts just run out of data
        parse_message(
            read(&format!("{}{VERTS}", header("18446744073709551615", "1"))),
            14,
        );
        parse_message(
            read(&format!("{}{VERTS}3 0 1 2\n", header("4", "4000000000"))),
            15,
        );
        parse_message(read(&format!("{}{VERTS}255 0 1 2\n", header("4", "1"))), 15);
        // bad numbers
        parse_message(
            read(&format!("{}0 0 0\n1 x 0\n1 1 0\n", header("3", "0"))),
            12,
        );
        parse_message(read(&format!("{}{VERTS}3 0 1 2.0\n", header("4", "1"))), 15);
        parse_message(read(&format!("{}{VERTS}3 0 1 a\n", header("4", "1"))), 15);
        parse_message(read(&format!("{}{VERTS}x 0 1 2\n", header("4", "1"))), 15);
        parse_message(read(&format!("{}{VERTS}256 0 1 2\n", header("4", "1"))), 15);
        parse_message(read(&format!("{}{VERTS}-3 0 1 2\n", header("4", "1"))), 15);
        parse_message(
            read(&format!("{}{VERTS}3 0 1 2147483648\n", header("4", "1"))),
            15,
        );
        // short faces
        let m = parse_message(read(&format!("{}{VERTS}2 0 1\n", header("4", "1"))), 15);
        assert!(m.contains("at least 3"), "{m}");
        parse_message(read(&format!("{}{VERTS}0\n", header("4", "1"))), 15);
        // trailing data
        parse_message(
            read(&format!("{}{VERTS}3 0 1 2\n\n7\n", header("4", "1"))),
            17,
        );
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
        super::super::tests::support::garbage_never_panics(
            0x9e37_79b9_7f4a_7c15u64,
            header("3", "2").as_bytes(),
            b"0123 -.\n\n\n3 1 2 e",
            120,
            |bytes| read_ply(bytes),
        );
    }
}
