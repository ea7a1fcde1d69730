//! STL (stereolithography) meshes, ASCII and binary.

use std::io::{self, BufRead, Cursor, Read};

use super::limits::Budget;
use super::{
    parse_error, parse_exact, push_polygon, quote, LimitKind, Limits, LineReader, Position,
    Primitive, Scene, SceneError, Triangle, PREALLOC_CAP,
};

/// Size of a binary STL header plus its triangle count.
const BINARY_HEAD: usize = 84;
/// Size of one binary STL triangle record: normal, three corners, attribute word.
const RECORD: usize = 50;

/// Reads an STL mesh, ASCII or binary, with the default [`Limits`].
///
/// A file is ASCII when it starts with `solid` and its first 84 bytes are all printable text;
/// otherwise it is binary: an 80-byte header, a little-endian `u32` triangle count and 50 bytes
/// per triangle (normal, three corners as little-endian `f32`, a 2-byte attribute). Normals
/// and attributes are ignored. ASCII files hold one or more `solid ... endsolid` blocks of
/// `facet normal ... outer loop vertex x y z ... endloop endfacet`; a loop of more than three
/// vertices is ear-clipped. Binary bytes after the last triangle and a missing final
/// `endsolid` are counted in [`Scene::warnings`].
pub fn read_stl(r: impl BufRead) -> Result<Scene, SceneError> {
    read_stl_with(r, &Limits::default())
}

/// [`read_stl`] with the given limits.
pub fn read_stl_with(r: impl BufRead, limits: &Limits) -> Result<Scene, SceneError> {
    let mut input = Budget::new(r, limits.max_decompressed_bytes);
    let mut head = Vec::with_capacity(BINARY_HEAD);
    (&mut input)
        .take(BINARY_HEAD as u64)
        .read_to_end(&mut head)?;
    let text_start = head.strip_prefix(&[0xef, 0xbb, 0xbf]).unwrap_or(&head);
    let is_text = |b: &u8| matches!(b, b'\t' | b'\n' | b'\r' | 0x0c | b' '..=b'~');
    let ascii =
        text_start.trim_ascii_start().starts_with(b"solid") && text_start.iter().all(is_text);
    if ascii {
        read_ascii(Cursor::new(head).chain(input), limits)
    } else {
        read_binary(&head, input, limits)
    }
}

fn read_binary<R: BufRead>(
    head: &[u8],
    mut input: Budget<R>,
    limits: &Limits,
) -> Result<Scene, SceneError> {
    let Some(count) = head
        .get(80..BINARY_HEAD)
        .and_then(|b| <[u8; 4]>::try_from(b).ok())
        .map(u32::from_le_bytes)
    else {
        return Err(SceneError::Binary {
            at: Position::Byte(head.len() as u64),
            message: format!(
                "not an STL file: too short for a binary STL header ({} of 84 bytes) and \
                 not ASCII STL (no 'solid' at the start)",
                head.len()
            ),
        });
    };
    let count = usize::try_from(count).unwrap_or(usize::MAX);
    let mut scene = Scene::default();
    scene.primitives.reserve(count.min(PREALLOC_CAP));
    let mut record = [0u8; RECORD];
    for k in 0..count {
        let at = input.offset();
        let mut got = 0;
        while got < RECORD {
            match input.read(record.get_mut(got..).unwrap_or_default()) {
                Ok(0) => {
                    return Err(SceneError::Binary {
                        at: Position::Byte(at + got as u64),
                        message: format!("binary STL ends inside triangle {} of {count}", k + 1),
                    })
                }
                Ok(n) => got += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e.into()),
            }
        }
        limits.check_primitives(scene.len(), 1, Position::Byte(at))?;
        let mut corners = [[0.0f32; 3]; 3];
        for (c, corner) in corners.iter_mut().enumerate() {
            for (axis, value) in corner.iter_mut().enumerate() {
                // after the 12-byte normal, 12 bytes per corner
                let offset = 12 + 12 * c + 4 * axis;
                let bytes = record
                    .get(offset..offset + 4)
                    .and_then(|b| <[u8; 4]>::try_from(b).ok())
                    .unwrap_or_default();
                let v = f32::from_le_bytes(bytes);
                if !v.is_finite() {
                    return Err(SceneError::Binary {
                        at: Position::Byte(at + offset as u64),
                        message: "non-finite coordinate (NaN or infinity)".to_string(),
                    });
                }
                *value = v;
            }
        }
        let [a, b, c] = corners;
        scene
            .primitives
            .push(Primitive::Triangle(Triangle { a, b, c }));
    }
    let end = input.offset();
    if !input.fill_buf()?.is_empty() {
        scene
            .warnings
            .add(Position::Byte(end), "data after the last triangle ignored");
    }
    Ok(scene)
}

/// Where the ASCII reader is in the nesting of solids, facets and loops.
#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    Outside,
    Solid,
    Facet,
    Loop,
    LoopDone,
}

fn read_ascii(r: impl BufRead, limits: &Limits) -> Result<Scene, SceneError> {
    let mut lines = LineReader::new(r, limits);
    let mut scene = Scene::default();
    let mut state = State::Outside;
    let mut poly: Vec<[f32; 3]> = Vec::new();
    let mut loop_line = 0;
    while let Some((line, text)) = lines.next_line()? {
        let mut tokens = text.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let args: Vec<&str> = tokens.collect();
        let unexpected = |what: &str| {
            parse_error(
                line,
                format!("unexpected {} in ASCII STL ({what})", quote(keyword)),
            )
        };
        state = match (state, keyword) {
            (State::Outside, "solid") => State::Solid,
            (State::Solid, "facet") => {
                if args.first() != Some(&"normal") {
                    return Err(parse_error(line, "expected 'facet normal nx ny nz'"));
                }
                parse_exact::<3>(args.get(1..).unwrap_or_default(), line, "facet normal")?;
                State::Facet
            }
            (State::Solid, "endsolid") => State::Outside,
            (State::Facet, "outer") => {
                if args.as_slice() != ["loop"] {
                    return Err(parse_error(line, "expected 'outer loop'"));
                }
                poly.clear();
                loop_line = line;
                State::Loop
            }
            (State::Loop, "vertex") => {
                if poly.len() >= limits.max_face_vertices {
                    return Err(limits.exceeded(LimitKind::FaceVertices, Position::Line(line)));
                }
                poly.push(parse_exact::<3>(&args, line, "vertex")?);
                State::Loop
            }
            (State::Loop, "endloop") => {
                if poly.len() < 3 {
                    return Err(parse_error(
                        line,
                        format!("a loop needs at least 3 vertices, found {}", poly.len()),
                    ));
                }
                push_polygon(&mut scene, &poly, limits, Position::Line(loop_line))?;
                State::LoopDone
            }
            (State::LoopDone, "endfacet") => State::Solid,
            (State::Outside, _) => return Err(unexpected("expected 'solid'")),
            (State::Solid, _) => return Err(unexpected("expected 'facet' or 'endsolid'")),
            (State::Facet, _) => return Err(unexpected("expected 'outer loop'")),
            (State::Loop, _) => return Err(unexpected("expected 'vertex' or 'endloop'")),
            (State::LoopDone, _) => return Err(unexpected("expected 'endfacet'")),
        };
    }
    match state {
        State::Outside => {}
        State::Solid => scene.warnings.add(
            Position::Line(lines.line()),
            "no 'endsolid' at the end of the file",
        ),
        State::Facet | State::Loop | State::LoopDone => {
            return Err(parse_error(
                lines.line(),
                "unexpected end of file inside a facet",
            ))
        }
    }
    Ok(scene)
}
