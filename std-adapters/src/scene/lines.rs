//! Line and token readers shared by the text formats, and the small parsing helpers.

use std::io::BufRead;

use super::{Primitive, Scene, SceneError, Triangle};

/// Reads a text file line by line, counting lines and rejecting invalid UTF-8.
pub(crate) struct LineReader<R> {
    inner: R,
    text: String,
    line: usize,
}

impl<R: BufRead> LineReader<R> {
    pub(crate) fn new(inner: R) -> Self {
        Self {
            inner,
            text: String::new(),
            line: 0,
        }
    }

    /// Number of the line last returned (0 before the first).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// The text of the line last returned (empty before the first).
    pub(crate) fn text(&self) -> &str {
        &self.text
    }

    /// The next line and its number; the text keeps its line terminator. `None` at the end of
    /// the input.
    pub(crate) fn next_line(&mut self) -> Result<Option<(usize, &str)>, SceneError> {
        let mut bytes = std::mem::take(&mut self.text).into_bytes();
        bytes.clear();
        if self.inner.read_until(b'\n', &mut bytes)? == 0 {
            return Ok(None);
        }
        self.line += 1;
        match String::from_utf8(bytes) {
            Ok(text) => {
                self.text = text;
                Ok(Some((self.line, &self.text)))
            }
            Err(_) => Err(parse_error(self.line, "line is not valid UTF-8 text")),
        }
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

    /// The next token and its line, or `None` at the end of the input.
    pub(crate) fn next_token(&mut self) -> Result<Option<(usize, &str)>, SceneError> {
        Ok(self
            .advance()?
            .map(|(start, end)| (self.lines.line, &self.lines.text[start..end])))
    }

    /// The next token and its line; at the end of the input, the error `on_eof` makes from the
    /// number of the last line.
    pub(crate) fn expect_token(
        &mut self,
        on_eof: impl FnOnce(usize) -> SceneError,
    ) -> Result<(usize, &str), SceneError> {
        match self.advance()? {
            Some((start, end)) => Ok((self.lines.line, &self.lines.text[start..end])),
            None => Err(on_eof(self.lines.line)),
        }
    }

    /// Moves to the next token and returns its byte span in the current line.
    fn advance(&mut self) -> Result<Option<(usize, usize)>, SceneError> {
        loop {
            let bytes = self.lines.text.as_bytes();
            let mut start = self.pos.min(bytes.len());
            while start < bytes.len() && bytes[start].is_ascii_whitespace() {
                start += 1;
            }
            if start < bytes.len() {
                let mut end = start;
                while end < bytes.len() && !bytes[end].is_ascii_whitespace() {
                    end += 1;
                }
                self.pos = end;
                // ASCII whitespace bytes and the ends of the line are char boundaries, so the
                // span can be sliced out of the text.
                return Ok(Some((start, end)));
            }
            if self.lines.next_line()?.is_none() {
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

/// Splits a polygon (at least three vertices) into a fan of triangles around its first vertex.
pub(crate) fn push_fan(scene: &mut Scene, poly: &[[f32; 3]]) {
    if let Some((&a, rest)) = poly.split_first() {
        for pair in rest.windows(2) {
            scene.primitives.push(Primitive::Triangle(Triangle {
                a,
                b: pair[0],
                c: pair[1],
            }));
        }
    }
}
