//! Line and token readers shared by the text formats, and the small parsing helpers.

use std::io::{self, BufRead};

use super::limits::Budget;
use super::triangulate::triangulate;
use super::{LimitKind, Limits, Position, Primitive, Scene, SceneError};

/// Reads a text file line by line without ever buffering more than the line limit, counting
/// lines, skipping a UTF-8 byte-order mark and refusing UTF-16.
pub(crate) struct LineReader<R> {
    inner: Budget<R>,
    bytes: Vec<u8>,
    line: usize,
    limits: Limits,
}

impl<R: BufRead> LineReader<R> {
    pub(crate) fn new(inner: R, limits: &Limits) -> Self {
        Self {
            inner: Budget::new(inner, limits.max_decompressed_bytes),
            bytes: Vec::new(),
            line: 0,
            limits: *limits,
        }
    }

    /// Number of the line last returned (0 before the first).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// The input after the lines returned so far (for a binary body after a text header).
    pub(crate) fn rest(&mut self) -> &mut Budget<R> {
        &mut self.inner
    }

    /// The bytes of the next line, terminator included, and its number; `None` at the end of
    /// the input.
    pub(crate) fn next_bytes(&mut self) -> Result<Option<(usize, &[u8])>, SceneError> {
        self.bytes.clear();
        let number = self.line.saturating_add(1);
        loop {
            let available = match self.inner.fill_buf() {
                Ok(a) => a,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(at_line(e.into(), number)),
            };
            if available.is_empty() {
                break;
            }
            let (take, done) = match available.iter().position(|&b| b == b'\n') {
                Some(at) => (at + 1, true),
                None => (available.len(), false),
            };
            if self.bytes.len().saturating_add(take) > self.limits.max_line_bytes {
                return Err(self
                    .limits
                    .exceeded(LimitKind::LineBytes, Position::Line(number)));
            }
            let needed = self.bytes.len() + take;
            if needed > self.bytes.capacity() {
                // grow by doubling but never past the limit, so a line just under it costs
                // the limit, not twice it
                let target = needed
                    .checked_next_power_of_two()
                    .unwrap_or(needed)
                    .min(self.limits.max_line_bytes)
                    .max(needed);
                self.bytes.reserve_exact(target - self.bytes.len());
            }
            self.bytes
                .extend_from_slice(available.get(..take).unwrap_or_default());
            self.inner.consume(take);
            if done {
                break;
            }
        }
        if self.bytes.is_empty() {
            return Ok(None);
        }
        self.line = number;
        if number == 1 {
            if self.bytes.starts_with(&[0xef, 0xbb, 0xbf]) {
                self.bytes.drain(..3);
            } else if self.bytes.starts_with(&[0xff, 0xfe]) || self.bytes.starts_with(&[0xfe, 0xff])
            {
                return Err(SceneError::Unsupported {
                    message: "the file is UTF-16 text (it starts with a UTF-16 byte-order mark); \
                              save it as UTF-8 or ASCII"
                        .to_string(),
                });
            }
        }
        Ok(Some((self.line, &self.bytes)))
    }

    /// The next line as text and its number; the text keeps its line terminator. `None` at the
    /// end of the input.
    pub(crate) fn next_line(&mut self) -> Result<Option<(usize, &str)>, SceneError> {
        match self.next_bytes()? {
            None => Ok(None),
            Some((line, bytes)) => match std::str::from_utf8(bytes) {
                Ok(text) => Ok(Some((line, text))),
                Err(_) => Err(parse_error(line, "line is not valid UTF-8 text")),
            },
        }
    }

    /// The bytes of the line last returned (empty before the first).
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.bytes
    }
}

/// An input-budget error from the I/O layer, placed at `line`.
fn at_line(e: SceneError, line: usize) -> SceneError {
    match e {
        SceneError::Limit {
            kind: LimitKind::DecompressedBytes,
            limit,
            ..
        } => SceneError::Limit {
            at: Position::Line(line),
            kind: LimitKind::DecompressedBytes,
            limit,
        },
        other => other,
    }
}

/// Whitespace-separated tokens across lines (for the PLY body).
pub(crate) struct TokenReader<R> {
    lines: LineReader<R>,
    pos: usize,
}

impl<R: BufRead> TokenReader<R> {
    pub(crate) fn new(lines: LineReader<R>) -> Self {
        // Whatever line the reader last returned has been consumed by the caller.
        Self {
            lines,
            pos: usize::MAX,
        }
    }

    /// Number of the line the last token came from.
    pub(crate) fn line(&self) -> usize {
        self.lines.line
    }

    /// The next token and its line, or `None` at the end of the input.
    pub(crate) fn next_token(&mut self) -> Result<Option<(usize, &str)>, SceneError> {
        match self.advance()? {
            None => Ok(None),
            Some((start, end)) => Ok(Some((self.lines.line, self.token(start, end)?))),
        }
    }

    fn token(&self, start: usize, end: usize) -> Result<&str, SceneError> {
        let bytes = self.lines.bytes().get(start..end).unwrap_or_default();
        std::str::from_utf8(bytes)
            .map_err(|_| parse_error(self.lines.line, "line is not valid UTF-8 text"))
    }

    /// Moves to the next token and returns its byte span in the current line.
    fn advance(&mut self) -> Result<Option<(usize, usize)>, SceneError> {
        loop {
            let bytes = self.lines.bytes();
            let mut start = self.pos.min(bytes.len());
            while bytes.get(start).is_some_and(u8::is_ascii_whitespace) {
                start += 1;
            }
            if start < bytes.len() {
                let mut end = start;
                while bytes.get(end).is_some_and(|b| !b.is_ascii_whitespace()) {
                    end += 1;
                }
                self.pos = end;
                return Ok(Some((start, end)));
            }
            if self.lines.next_bytes()?.is_none() {
                self.pos = usize::MAX;
                return Ok(None);
            }
            self.pos = 0;
        }
    }
}

/// A [`SceneError::Parse`].
pub(crate) fn parse_error(line: usize, message: impl Into<String>) -> SceneError {
    SceneError::Parse {
        line,
        message: message.into(),
    }
}

/// A token quoted for an error message, shortened if long.
pub(crate) fn quote(token: &str) -> String {
    const MAX: usize = 40;
    if token.len() <= MAX {
        format!("'{token}'")
    } else {
        let mut end = MAX;
        while !token.is_char_boundary(end) {
            end -= 1;
        }
        format!("'{}...'", &token[..end])
    }
}

/// Parses a finite `f32`.
pub(crate) fn parse_f32(token: &str, line: usize) -> Result<f32, SceneError> {
    match token.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(SceneError::NonFinite { line }),
        Err(_) => Err(parse_error(
            line,
            format!("expected a number, found {}", quote(token)),
        )),
    }
}

/// Parses the `N` tokens of a line into finite `f32`s; `what` names the line for the message.
pub(crate) fn parse_exact<const N: usize>(
    tokens: &[&str],
    line: usize,
    what: &str,
) -> Result<[f32; N], SceneError> {
    if tokens.len() != N {
        return Err(parse_error(
            line,
            format!("{what}: expected {N} numbers, found {}", tokens.len()),
        ));
    }
    let mut out = [0.0; N];
    for (o, t) in out.iter_mut().zip(tokens) {
        *o = parse_f32(t, line)?;
    }
    Ok(out)
}

/// Appends `prim` after checking that its box is finite (a huge radius can overflow `f32`).
pub(crate) fn push_checked(
    scene: &mut Scene,
    prim: Primitive,
    line: usize,
) -> Result<(), SceneError> {
    let b = prim.aabb();
    if b.lo.iter().chain(&b.hi).all(|v| v.is_finite()) {
        scene.primitives.push(prim);
        Ok(())
    } else {
        Err(SceneError::NonFinite { line })
    }
}

/// Splits a polygon (at least three vertices) into triangles by ear clipping in its dominant
/// plane (see [`triangulate`]) and appends them, after checking the primitive limit.
pub(crate) fn push_polygon(
    scene: &mut Scene,
    poly: &[[f32; 3]],
    limits: &Limits,
    at: Position,
) -> Result<(), SceneError> {
    limits.check_primitives(scene.primitives.len(), poly.len().saturating_sub(2), at)?;
    triangulate(poly, |t| scene.primitives.push(Primitive::Triangle(t)));
    Ok(())
}
