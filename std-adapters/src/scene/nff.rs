//! Eric Haines' Neutral File Format, the language of the Standard Procedural Databases.

use std::io::BufRead;

use super::{
    parse_error, parse_exact, push_checked, push_polygon, quote, Camera, Cone, Light, LimitKind,
    Limits, LineReader, Position, Primitive, Scene, SceneError, Sphere, PREALLOC_CAP,
};

/// Reads an NFF scene (as written by the SPD generators).
///
/// Entities, one a line (`#` starts a comment):
/// - `v` and then the lines `from x y z`, `at x y z`, `up x y z`, `angle deg`, `hither d` and
///   `resolution nx ny` (in any order) → [`Scene::camera`];
/// - `b r g b` → [`Scene::background`]; `l x y z [r g b]` → [`Scene::lights`];
/// - `f ...` material: skipped;
/// - `s cx cy cz r` → [`Sphere`];
/// - `c` and then two lines `x y z r` (base, apex), or all eight numbers on the `c` line as the
///   SPD generators write them → [`Cone`];
/// - `p n` and then `n` lines `x y z`, or `pp n` and then `n` lines `x y z nx ny nz` → a polygon,
///   split into a triangle fan (normals are dropped).
///
/// Radii must be `>= 0`, polygons need at least three vertices (and are ear-clipped into
/// triangles), and unknown entities are errors. Uses the default [`Limits`].
pub fn read_nff(r: impl BufRead) -> Result<Scene, SceneError> {
    read_nff_with(r, &Limits::default())
}

/// [`read_nff`] with the given limits.
pub fn read_nff_with(r: impl BufRead, limits: &Limits) -> Result<Scene, SceneError> {
    let mut lines = Lines(LineReader::new(r, limits));
    let mut scene = Scene::default();
    let mut poly: Vec<[f32; 3]> = Vec::new();
    while let Some((line, tokens)) = lines.next()? {
        let (keyword, args) = match tokens.split_first() {
            Some((k, rest)) => (*k, rest),
            None => continue,
        };
        match keyword {
            "v" => {
                no_args(keyword, args, line)?;
                scene.camera = Some(read_view(&mut lines, line)?);
            }
            "from" | "at" | "up" | "angle" | "hither" | "resolution" => {
                return Err(parse_error(
                    line,
                    format!("'{keyword}' outside a view ('v') block"),
                ))
            }
            "b" => scene.background = Some(parse_exact::<3>(args, line, "background")?),
            "l" => {
                let light = match args.len() {
                    3 => Light {
                        position: parse_exact::<3>(args, line, "light")?,
                        color: None,
                    },
                    6 => {
                        let v = parse_exact::<6>(args, line, "light")?;
                        Light {
                            position: [v[0], v[1], v[2]],
                            color: Some([v[3], v[4], v[5]]),
                        }
                    }
                    n => {
                        return Err(parse_error(
                            line,
                            format!("light: expected 3 or 6 numbers, found {n}"),
                        ))
                    }
                };
                scene.lights.push(light);
            }
            "f" => {}
            "s" => {
                let [x, y, z, radius] = parse_exact::<4>(args, line, "sphere")?;
                check_radius(radius, line)?;
                let sphere = Sphere {
                    center: [x, y, z],
                    radius,
                };
                limits.check_primitives(scene.len(), 1, Position::Line(line))?;
                push_checked(&mut scene, Primitive::Sphere(sphere), line)?;
            }
            "c" => {
                let v = match args.len() {
                    0 => {
                        let base = lines.expect(line, "cone base")?;
                        let base = parse_exact::<4>(&base.1, base.0, "cone base")?;
                        let apex = lines.expect(line, "cone apex")?;
                        let apex = parse_exact::<4>(&apex.1, apex.0, "cone apex")?;
                        [base, apex].concat()
                    }
                    _ => parse_exact::<8>(args, line, "cone")?.to_vec(),
                };
                check_radius(v[3], line)?;
                check_radius(v[7], line)?;
                let cone = Cone {
                    base: [v[0], v[1], v[2]],
                    base_radius: v[3],
                    apex: [v[4], v[5], v[6]],
                    apex_radius: v[7],
                };
                limits.check_primitives(scene.len(), 1, Position::Line(line))?;
                push_checked(&mut scene, Primitive::Cone(cone), line)?;
            }
            "p" | "pp" => {
                let [count] = args else {
                    return Err(parse_error(
                        line,
                        format!("'{keyword}': expected a vertex count"),
                    ));
                };
                let n = count.parse::<u64>().map_err(|_| {
                    parse_error(line, format!("bad polygon vertex count {}", quote(count)))
                })?;
                if n < 3 {
                    return Err(parse_error(
                        line,
                        format!("polygon needs at least 3 vertices, found {n}"),
                    ));
                }
                if n > limits.max_face_vertices as u64 {
                    return Err(limits.exceeded(LimitKind::FaceVertices, Position::Line(line)));
                }
                let with_normals = keyword == "pp";
                poly.clear();
                poly.reserve(usize::try_from(n).map_or(PREALLOC_CAP, |n| n.min(PREALLOC_CAP)));
                for _ in 0..n {
                    let (vline, vtokens) = lines.expect(line, "polygon vertex")?;
                    let v = if with_normals {
                        let v = parse_exact::<6>(&vtokens, vline, "polygon vertex and normal")?;
                        [v[0], v[1], v[2]]
                    } else {
                        parse_exact::<3>(&vtokens, vline, "polygon vertex")?
                    };
                    poly.push(v);
                }
                push_polygon(&mut scene, &poly, limits, Position::Line(line))?;
            }
            k => {
                return Err(parse_error(
                    line,
                    format!("unknown NFF entity {}", quote(k)),
                ))
            }
        }
    }
    Ok(scene)
}

/// Lines split into tokens, with comments and blank lines skipped.
struct Lines<R>(LineReader<R>);

impl<R: BufRead> Lines<R> {
    /// The next non-empty line's number and tokens. Comments are not decoded, so any bytes
    /// may follow a `#`; the rest of the line must be UTF-8.
    fn next(&mut self) -> Result<Option<(usize, Vec<&str>)>, SceneError> {
        let line = loop {
            let Some((line, bytes)) = self.0.next_bytes()? else {
                return Ok(None);
            };
            let content = bytes.split(|&b| b == b'#').next().unwrap_or_default();
            if !content.trim_ascii().is_empty() {
                break line;
            }
        };
        let bytes = self.0.bytes();
        let content = bytes.split(|&b| b == b'#').next().unwrap_or_default();
        let Ok(text) = std::str::from_utf8(content) else {
            return Err(parse_error(line, "line is not valid UTF-8 text"));
        };
        Ok(Some((line, text.split_ascii_whitespace().collect())))
    }

    /// Like `next`, but the end of the input is an error naming `what` was expected for the
    /// entity that started on line `start`.
    fn expect(&mut self, start: usize, what: &str) -> Result<(usize, Vec<&str>), SceneError> {
        let last = self.0.line();
        match self.next()? {
            Some(t) => Ok(t),
            None => Err(parse_error(
                last.max(start),
                format!(
                    "unexpected end of file: expected a {what} line for the entity on line {start}"
                ),
            )),
        }
    }
}

fn no_args(keyword: &str, args: &[&str], line: usize) -> Result<(), SceneError> {
    if args.is_empty() {
        Ok(())
    } else {
        Err(parse_error(
            line,
            format!("'{keyword}' takes no arguments on its line"),
        ))
    }
}

fn check_radius(r: f32, line: usize) -> Result<(), SceneError> {
    if r < 0.0 {
        Err(parse_error(line, format!("negative radius {r}")))
    } else {
        Ok(())
    }
}

/// Reads the six lines of a view block that started on line `start`.
fn read_view<R: BufRead>(lines: &mut Lines<R>, start: usize) -> Result<Camera, SceneError> {
    let mut from = None;
    let mut at = None;
    let mut up = None;
    let mut angle = None;
    let mut hither = None;
    let mut resolution = None;
    for _ in 0..6 {
        let (line, tokens) = lines.expect(start, "view")?;
        let (keyword, args) = tokens.split_first().map_or(("", &[][..]), |(k, a)| (*k, a));
        let seen = match keyword {
            "from" => from
                .replace(parse_exact::<3>(args, line, "from")?)
                .is_some(),
            "at" => at.replace(parse_exact::<3>(args, line, "at")?).is_some(),
            "up" => up.replace(parse_exact::<3>(args, line, "up")?).is_some(),
            "angle" => angle
                .replace(parse_exact::<1>(args, line, "angle")?[0])
                .is_some(),
            "hither" => hither
                .replace(parse_exact::<1>(args, line, "hither")?[0])
                .is_some(),
            "resolution" => {
                let [x, y] = args else {
                    return Err(parse_error(line, "resolution: expected 2 numbers"));
                };
                let size = |t: &str| {
                    t.parse::<u32>()
                        .map_err(|_| parse_error(line, format!("bad resolution {}", quote(t))))
                };
                resolution.replace([size(x)?, size(y)?]).is_some()
            }
            k => {
                return Err(parse_error(
                    line,
                    format!(
                        "view block (line {start}): expected from/at/up/angle/hither/resolution, \
                         found {}",
                        quote(k)
                    ),
                ))
            }
        };
        if seen {
            return Err(parse_error(
                line,
                format!("'{keyword}' given twice in a view block"),
            ));
        }
    }
    // six distinct keywords out of six were read, so every field is set
    match (from, at, up, angle, hither, resolution) {
        (Some(from), Some(at), Some(up), Some(angle_deg), Some(hither), Some(resolution)) => {
            Ok(Camera {
                from,
                at,
                up,
                angle_deg,
                hither,
                resolution,
            })
        }
        _ => Err(parse_error(start, "incomplete view block")),
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::support::*;
    use super::super::{LimitKind, Position, Triangle};
    use super::*;
    use slicemask::Aabb;

    fn read(text: &str) -> Result<Scene, SceneError> {
        read_nff(text.as_bytes())
    }

    const VIEW: &str = "v\nfrom 2.1 1.3 1.7\nat 0 0 0\nup 0 0 1\nangle 45\nhither 0.01\n\
                        resolution 512 256\n";

    #[test]
    fn every_entity() {
        let text = format!(
            "# a test scene\nb 0.078 0.361 0.753\n{VIEW}l 4 3 2\nl 1 -4 4 1 0.5 0.25\n\
             f 1 0.75 0.33 0.8 0 100000 0 1\n\
             p 4\n12 12 -0.5\n-12 12 -0.5\n-12 -12 -0.5\n12 -12 -0.5\n\
             s 0 0 0 0.5   # trailing comment\n\n\
             c\n0 0 0 1\n0 0 2 1\n\
             c 1 1 1 0.5 1 1 3 0\n\
             pp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n\n# between vertices\n0 1 0 0 0 1\n"
        );
        let s = read(&text).unwrap();
        let cam = s.camera.unwrap();
        assert_eq!(cam.from, [2.1, 1.3, 1.7]);
        assert_eq!(cam.at, [0.0; 3]);
        assert_eq!(cam.up, [0.0, 0.0, 1.0]);
        assert_eq!(cam.angle_deg, 45.0);
        assert_eq!(cam.hither, 0.01);
        assert_eq!(cam.resolution, [512, 256]);
        assert_eq!(s.background, Some([0.078, 0.361, 0.753]));
        assert_eq!(
            s.lights,
            vec![
                Light {
                    position: [4.0, 3.0, 2.0],
                    color: None
                },
                Light {
                    position: [1.0, -4.0, 4.0],
                    color: Some([1.0, 0.5, 0.25])
                }
            ]
        );
        assert_eq!(s.triangle_count(), 3);
        assert_eq!(s.sphere_count(), 1);
        assert_eq!(s.cone_count(), 2);
        assert_eq!(s.len(), 6);
        let floor: Vec<&Triangle> = s.triangles().take(2).collect();
        assert_eq!(floor[0].a, [12.0, 12.0, -0.5]);
        assert_eq!(floor[1].c, [12.0, -12.0, -0.5]);
        assert_eq!(
            s.triangles().nth(2).unwrap().c,
            [0.0, 1.0, 0.0],
            "pp normals are dropped"
        );
        assert_eq!(
            s.spheres().next(),
            Some(&Sphere {
                center: [0.0; 3],
                radius: 0.5
            })
        );
        let cones: Vec<&Cone> = s.cones().collect();
        assert_eq!(
            cones[0].aabb(),
            Aabb::new([-1.0, -1.0, 0.0], [1.0, 1.0, 2.0])
        );
        assert_eq!(
            *cones[1],
            Cone {
                base: [1.0; 3],
                base_radius: 0.5,
                apex: [1.0, 1.0, 3.0],
                apex_radius: 0.0
            }
        );
        let b = s.bounds().unwrap();
        assert_eq!((b.lo, b.hi), ([-12.0, -12.0, -0.5], [12.0, 12.0, 3.0]));
    }

    #[test]
    fn view_lines_in_any_order_and_last_background_wins() {
        let text = "b 0 0 0\nv\nresolution 1 2\nhither 1\nangle 30\nup 0 1 0\nat 1 1 1\n\
                    from 0 0 0\nb 1 1 1\n";
        let s = read(text).unwrap();
        assert_eq!(s.camera.unwrap().resolution, [1, 2]);
        assert_eq!(s.background, Some([1.0; 3]));
        assert!(s.is_empty());
        assert!(read("").unwrap().is_empty());
    }

    #[test]
    fn entity_errors() {
        parse_message(read("s 1 2 3\n"), 1);
        parse_message(read("s 1 2 3 4 5\n"), 1);
        parse_message(read("\ns 1 2 x 4\n"), 2);
        let m = parse_message(read("s 0 0 0 -1\n"), 1);
        assert!(m.contains("negative"), "{m}");
        parse_message(read("c 0 0 0 1 0 0 1 -1\n"), 1);
        parse_message(read("c\n0 0 0 -1\n0 0 1 1\n"), 1);
        parse_message(read("c 0 0 0 1 0 0 1\n"), 1);
        parse_message(read("c\n0 0 0 1\n0 0 1\n"), 3);
        parse_message(read("c\n0 0 0 1\n"), 2);
        parse_message(read("c\n"), 1);
        parse_message(read("b 1 2\n"), 1);
        parse_message(read("l 1 2\n"), 1);
        parse_message(read("l 1 2 3 4\n"), 1);
        parse_message(read("l 1 2 3 4 5 six\n"), 1);
        let m = parse_message(read("s 0 0 0 1\ntt 1 2 3\n"), 2);
        assert!(m.contains("'tt'"), "{m}");
        parse_message(read("ply\n"), 1);
        parse_message(read("s\u{a0}0 0 0 1\n"), 1);
        match read_nff(&b"s 0 0 0 1\n\xff\xfe\n"[..]) {
            Err(SceneError::Parse { line: 2, message }) => assert!(message.contains("UTF-8")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn polygon_errors() {
        let m = parse_message(read("p 2\n0 0 0\n1 0 0\n"), 1);
        assert!(m.contains("at least 3"), "{m}");
        parse_message(read("p 0\n"), 1);
        parse_message(read("p\n"), 1);
        parse_message(read("p 3 4\n"), 1);
        parse_message(read("p -3\n"), 1);
        parse_message(read("p three\n"), 1);
        parse_message(read("p 3\n0 0 0\n1 0 0\n"), 3);
        parse_message(read("p 3\n0 0 0\n1 0\n0 1 0\n"), 3);
        parse_message(read("p 3\n0 0 0\n1 0 0 1\n0 1 0\n"), 3);
        parse_message(read("pp 3\n0 0 0 0 0 1\n1 0 0\n0 1 0 0 0 1\n"), 3);
        // huge counts hit the corner limit before reading on; unparsable ones are errors
        match read("p 18446744073709551615\n0 0 0\n") {
            Err(SceneError::Limit {
                at: Position::Line(1),
                kind: LimitKind::FaceVertices,
                limit: 4096,
            }) => {}
            other => panic!("{other:?}"),
        }
        parse_message(read("p 99999999999999999999\n"), 1);
    }

    #[test]
    fn latin1_comment_is_not_decoded() {
        let s = read_nff(&b"# caf\xe9 scene\ns 0 0 0 1 # r\xe9sum\xe9\n"[..]).unwrap();
        assert_eq!(s.sphere_count(), 1);
        match read_nff(&b"s 0 0 0 1\ns 0 \xe9 0 1\n"[..]) {
            Err(SceneError::Parse { line: 2, message }) => assert!(message.contains("UTF-8")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn view_errors() {
        parse_message(read("from 0 0 0\n"), 1);
        parse_message(read("v 1\n"), 1);
        parse_message(read("v\nfrom 0 0 0\nat 0 0 1\n"), 3);
        parse_message(read("v\nfrom 0 0 0\nat 0 0 1\nfrom 1 1 1\n"), 4);
        parse_message(read("v\nfrom 0 0 0\nat 0 0 1\ns 0 0 0 1\n"), 4);
        parse_message(read("v\nfrom 0 0\n"), 2);
        parse_message(read("v\nangle 1 2\n"), 2);
        parse_message(read("v\nresolution 512\n"), 2);
        parse_message(read("v\nresolution 512 -1\n"), 2);
        parse_message(read("v\nresolution 512 1.5\n"), 2);
        match read("v\nfrom 0 0 0\nat 0 0 nan\n") {
            Err(SceneError::NonFinite { line: 3 }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn non_finite() {
        for (text, want) in [
            ("s nan 0 0 1\n", 1),
            ("s 0 0 0 inf\n", 1),
            ("\n\ns 0 0 0 1e39\n", 3),
            ("s 3e38 0 0 3e38\n", 1),
            ("c 0 0 0 1 0 0 1 nan\n", 1),
            ("c\n0 0 0 1\n0 0 -inf 1\n", 3),
            ("c -3e38 0 0 3e38 -3e38 0 1 1\n", 1),
            ("p 3\n0 0 0\n1 0 0\n0 NaN 0\n", 4),
            ("pp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 inf\n", 4),
            ("l 0 0 inf\n", 1),
            ("b 0 nan 0\n", 1),
        ] {
            match read(text) {
                Err(SceneError::NonFinite { line }) => assert_eq!(line, want, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
    }

    #[test]
    fn garbage_never_panics() {
        super::super::tests::support::garbage_never_panics(
            0x0123_4567_89ab_cdefu64,
            b"",
            b"vspcfblp 0123456789-.e\n\n#",
            150,
            |bytes| read_nff(bytes),
        );
    }
}
