//! Helpers the readers' unit tests share: a seeded byte stream, the n-th triangle, and the
//! expected-error matchers.

use crate::scene::{Primitive, Scene, SceneError, Triangle};

/// xorshift64: deterministic test input without a dependency.
pub(crate) struct XorShift(pub u64);

impl XorShift {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// Primitive `i` of `scene`, which the test expects to be a triangle.
#[track_caller]
pub(crate) fn triangle(scene: &Scene, i: usize) -> Triangle {
    match scene.primitives[i] {
        Primitive::Triangle(t) => t,
        other => panic!("primitive {i} is {other:?}"),
    }
}

/// The message of the parse error `result` must be, after checking it names `want_line`.
#[track_caller]
pub(crate) fn parse_message(result: Result<Scene, SceneError>, want_line: usize) -> String {
    match result {
        Err(SceneError::Parse { line, message }) => {
            assert_eq!(line, want_line, "{message}");
            message
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

/// Feeds 2,000 random inputs to `read`: `prefix` (cut short in every third round) followed by
/// up to `max_len` bytes drawn mostly from `alphabet`, the reader's own tokens, so that parsing
/// gets deep, with one arbitrary byte in 32. Whatever `read` accepts must hold only valid boxes.
pub(crate) fn garbage_never_panics(
    seed: u64,
    prefix: &[u8],
    alphabet: &[u8],
    max_len: usize,
    read: impl Fn(&[u8]) -> Result<Scene, SceneError>,
) {
    let mut random = XorShift(seed);
    for round in 0..2000 {
        let mut bytes = prefix.to_vec();
        if round % 3 == 0 && !prefix.is_empty() {
            bytes.truncate(round % prefix.len());
        }
        bytes.extend((0..round % max_len).map(|_| {
            let r = random.next_u64();
            if r.is_multiple_of(32) {
                (r >> 24) as u8
            } else {
                alphabet[(r >> 40) as usize % alphabet.len()]
            }
        }));
        if let Ok(scene) = read(&bytes) {
            for b in scene.aabbs() {
                assert!(b.check().is_ok(), "round {round}: accepted box {b:?}");
            }
        }
    }
}
