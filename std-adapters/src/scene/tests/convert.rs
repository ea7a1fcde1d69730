//! Test helpers that write mesh files independently of the readers: an ASCII-to-binary PLY
//! converter and STL writers. Also included by the `ply_load_time` example.

/// Converts an ASCII PLY file to binary PLY of the given byte order: the header is copied with
/// its format line replaced, and every value of the body is written in its declared type.
/// Panics on malformed input (test data only).
pub fn ascii_ply_to_binary(text: &str, big_endian: bool) -> Vec<u8> {
    let end = text.find("end_header").expect("no end_header");
    let body_start = end + text[end..].find('\n').expect("no newline after end_header") + 1;
    let header = &text[..body_start];
    let mut out = Vec::with_capacity(text.len());
    // (is a list, count type, item type) per property, per element with its count
    type Props = Vec<(bool, String, String)>;
    let mut elements: Vec<(u64, Props)> = Vec::new();
    for line in header.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", ..] => {
                let kind = if big_endian {
                    "binary_big_endian"
                } else {
                    "binary_little_endian"
                };
                out.extend_from_slice(format!("format {kind} 1.0\n").as_bytes());
                continue;
            }
            ["element", _, count] => elements.push((count.parse().unwrap(), Vec::new())),
            ["property", "list", count, item, _] => {
                elements
                    .last_mut()
                    .unwrap()
                    .1
                    .push((true, count.to_string(), item.to_string()))
            }
            ["property", ty, _] => {
                elements
                    .last_mut()
                    .unwrap()
                    .1
                    .push((false, String::new(), ty.to_string()))
            }
            _ => {}
        }
        out.extend_from_slice(line.as_bytes());
        out.push(b'\n');
    }
    let mut tokens = text[body_start..].split_ascii_whitespace();
    let put = |ty: &str, token: &str, out: &mut Vec<u8>| {
        macro_rules! put {
            ($t:ty) => {{
                let v: $t = token.parse().unwrap();
                if big_endian {
                    out.extend_from_slice(&v.to_be_bytes());
                } else {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }};
        }
        match ty {
            "char" | "int8" => put!(i8),
            "uchar" | "uint8" => put!(u8),
            "short" | "int16" => put!(i16),
            "ushort" | "uint16" => put!(u16),
            "int" | "int32" => put!(i32),
            "uint" | "uint32" => put!(u32),
            "float" | "float32" => put!(f32),
            "double" | "float64" => put!(f64),
            other => panic!("type {other}"),
        }
    };
    for (count, props) in &elements {
        if props.is_empty() {
            continue;
        }
        for _ in 0..*count {
            for (list, count_ty, item_ty) in props {
                let first = tokens.next().unwrap();
                if *list {
                    put(count_ty, first, &mut out);
                    let n: usize = first.parse().unwrap();
                    for _ in 0..n {
                        put(item_ty, tokens.next().unwrap(), &mut out);
                    }
                } else {
                    put(item_ty, first, &mut out);
                }
            }
        }
    }
    assert!(tokens.next().is_none(), "data after the last element");
    out
}

/// An ASCII STL of the triangles.
pub fn ascii_stl(triangles: &[[[f32; 3]; 3]]) -> String {
    let mut s = String::from("solid test\n");
    for t in triangles {
        s.push_str("  facet normal 0 0 1\n    outer loop\n");
        for v in t {
            s.push_str(&format!("      vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid test\n");
    s
}

/// A binary STL of the triangles with the given 80-byte header start.
pub fn binary_stl(header: &[u8], triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut out = vec![b' '; 80];
    out[..header.len()].copy_from_slice(header);
    out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        out.extend_from_slice(&[0u8; 12]);
        for v in t {
            for x in v {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0u8; 2]);
    }
    out
}
