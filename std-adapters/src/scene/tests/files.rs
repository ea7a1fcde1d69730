//! `read_path` on scratch files and on the third-party scenes of `../shared/data`.

use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::scene::*;

/// A fresh scratch directory under the system temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slicemask-scene-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn read_path_picks_reader_and_gunzips() {
    use std::io::Write;
    let dir = scratch("read_path");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
               property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
               end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    let nff = "s 0 0 0 1\ns 1 1 1 1\ns 2 2 2 1\n";
    let gz = |text: &str| {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(text.as_bytes()).unwrap();
        e.finish().unwrap()
    };
    let files: [(&str, Vec<u8>, usize); 6] = [
        ("a.obj", obj.into(), 1),
        ("b.OBJ.gz", gz(obj), 1),
        ("c.ply", ply.into(), 2),
        ("d.ply.gz", gz(ply), 2),
        ("e.nff", nff.into(), 3),
        ("f.nff.gz", gz(nff), 3),
    ];
    for (name, bytes, n) in files {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let s = read_path(&path).unwrap();
        assert_eq!(s.len(), n, "{name}");
    }
    // the same bytes through `read`
    assert_eq!(read(obj.as_bytes(), Format::Obj).unwrap().len(), 1);
    assert_eq!(read(ply.as_bytes(), Format::Ply).unwrap().len(), 2);
    assert_eq!(read(nff.as_bytes(), Format::Nff).unwrap().len(), 3);

    // every error names the file
    std::fs::write(dir.join("g.xyz"), obj).unwrap();
    let e = read_path(&dir.join("g.xyz")).unwrap_err();
    assert!(matches!(e.inner(), SceneError::Unsupported { .. }), "{e:?}");
    assert!(e.to_string().contains("g.xyz"), "{e}");
    let e = read_path(&dir.join("missing.obj")).unwrap_err();
    assert!(matches!(e.inner(), SceneError::Io(_)), "{e:?}");
    assert!(e.to_string().contains("missing.obj"), "{e}");
    // not gzip at all, and a gzip stream cut short
    std::fs::write(dir.join("h.obj.gz"), obj).unwrap();
    assert!(matches!(
        read_path(&dir.join("h.obj.gz")).unwrap_err().inner(),
        SceneError::Io(_)
    ));
    let mut cut = gz(&obj.repeat(50));
    cut.truncate(cut.len() / 2);
    std::fs::write(dir.join("i.obj.gz"), cut).unwrap();
    assert!(read_path(&dir.join("i.obj.gz")).is_err());
    // the wrong reader for the content fails cleanly
    std::fs::write(dir.join("j.ply"), obj).unwrap();
    let e = read_path(&dir.join("j.ply")).unwrap_err();
    assert!(
        matches!(e.inner(), SceneError::Parse { line: 1, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("j.ply: line 1: "), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---- the third-party scenes of ../shared/data -------------------------------------------

/// The data folder. CI always has it, so a missing one fails the test, naming the path;
/// `SLICEMASK_SKIP_MISSING_DATA=1` turns that into a printed skip for machines without it.
fn data_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data");
    if dir.is_dir() {
        return Some(dir);
    }
    missing(&dir)
}

fn missing(path: &Path) -> Option<PathBuf> {
    if std::env::var_os("SLICEMASK_SKIP_MISSING_DATA").is_some_and(|v| v == "1") {
        println!("skipping: {} not found", path.display());
        return None;
    }
    panic!(
        "{} not found: these tests read the shared scenes (set SLICEMASK_SKIP_MISSING_DATA=1 to skip them)",
        path.display()
    );
}

/// Reads `rel` under the data folder, timing it and checking every box.
fn load(rel: &str) -> Option<(Scene, PathBuf)> {
    let path = data_dir()?.join(rel);
    if !path.is_file() {
        missing(&path)?;
    }
    let start = Instant::now();
    let scene = read_path(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
    let took = start.elapsed();
    println!(
        "read {rel}: {} primitives in {:.1} ms",
        scene.len(),
        took.as_secs_f64() * 1e3
    );
    for (i, b) in scene.aabbs().iter().enumerate() {
        assert!(b.check().is_ok(), "{rel}: primitive {i} has box {b:?}");
    }
    assert!(scene.bounds().unwrap().check().is_ok());
    Some((scene, path))
}

/// Polygons in an NFF text and the triangles their fans make, counted from the raw lines.
fn nff_polygons(path: &Path) -> (usize, usize) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut polygons = 0;
    let mut triangles = 0;
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if let (Some("p" | "pp"), Some(n)) = (words.next(), words.next()) {
            let n: usize = n.parse().unwrap();
            polygons += 1;
            triangles += n - 2;
        }
    }
    (polygons, triangles)
}

fn count_lines_starting(path: &Path, word: &str) -> usize {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| l.split_whitespace().next() == Some(word))
        .count()
}

#[test]
fn mutated_real_files_never_panic() {
    let Some(dir) = data_dir() else {
        return;
    };
    let mut random = super::support::XorShift(0xdead_beef_cafe_f00d);
    let mut next = move || random.next_u64();
    for (rel, format) in [
        ("meshes/bunny-3674.obj", Format::Obj),
        ("spd/balls_s3.nff", Format::Nff),
        ("spd/rings_s3.nff", Format::Nff),
        ("spd/gears_default.nff", Format::Nff),
    ] {
        let path = dir.join(rel);
        if !path.is_file() && missing(&path).is_none() {
            continue;
        }
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let sample = &bytes[..bytes.len().min(3000)];
        for _ in 0..300 {
            let mut m = sample.to_vec();
            for _ in 0..1 + next() % 4 {
                let at = (next() % m.len() as u64) as usize;
                match next() % 3 {
                    0 => m[at] = next() as u8,
                    1 => {
                        m.remove(at);
                    }
                    _ => m.truncate(at),
                }
                if m.is_empty() {
                    break;
                }
            }
            if let Ok(s) = read(&m[..], format) {
                assert!(s.aabbs().iter().all(|b| b.check().is_ok()), "{rel}");
            }
        }
    }
    let ply = {
        let mut text = String::new();
        let mut gz = flate2::read::GzDecoder::new(
            File::open(dir.join("meshes/dragon_vrip_res4.ply.gz")).unwrap(),
        );
        io::Read::read_to_string(&mut gz, &mut text).unwrap();
        text.truncate(3000);
        text.into_bytes()
    };
    for _ in 0..300 {
        let mut m = ply.clone();
        let at = (next() % m.len() as u64) as usize;
        m[at] = next() as u8;
        m.truncate(m.len() - (next() % 100) as usize);
        if let Ok(s) = read_ply(&m[..]) {
            assert!(s.aabbs().iter().all(|b| b.check().is_ok()));
        }
    }
}

#[test]
fn real_bunny_obj() {
    let Some((s, path)) = load("meshes/bunny-3674.obj") else {
        return;
    };
    assert_eq!(s.triangle_count(), 3674);
    assert_eq!(s.len(), 3674);
    assert_eq!(count_lines_starting(&path, "f"), 3674);
}

#[test]
fn real_dragons_ply_gz() {
    for (rel, triangles) in [
        ("meshes/dragon_vrip_res4.ply.gz", 11_102),
        ("meshes/dragon_vrip_res3.ply.gz", 47_794),
        ("meshes/dragon_vrip_res2.ply.gz", 202_520),
    ] {
        let Some((s, _)) = load(rel) else {
            return;
        };
        assert_eq!(s.triangle_count(), triangles, "{rel}");
        assert_eq!(s.len(), triangles, "{rel}");
    }
}

#[test]
fn real_balls_nff() {
    let Some((s, path)) = load("spd/balls_s3.nff") else {
        return;
    };
    let (polygons, triangles) = nff_polygons(&path);
    assert_eq!(polygons, 1, "one floor polygon");
    assert_eq!(triangles, 2, "the floor is a quad");
    assert_eq!(s.sphere_count(), 820);
    assert_eq!(s.triangle_count(), 2);
    assert_eq!(s.cone_count(), 0);
    let cam = s.camera.expect("balls has a view");
    assert_eq!(cam.from, [2.1, 1.3, 1.7]);
    assert_eq!(cam.resolution, [512, 512]);
    assert_eq!(s.lights.len(), count_lines_starting(&path, "l"));
    assert_eq!(s.lights.len(), 3);
    assert!(s.background.is_some());
}

#[test]
fn real_tetra_nff() {
    let Some((s, path)) = load("spd/tetra_s6.nff") else {
        return;
    };
    assert_eq!(nff_polygons(&path), (4096, 4096));
    assert_eq!(s.triangle_count(), 4096);
    assert_eq!(s.len(), 4096);
    assert!(s.camera.is_some());
}

#[test]
fn real_rings_nff() {
    let Some((s, path)) = load("spd/rings_s3.nff") else {
        return;
    };
    assert_eq!(s.sphere_count(), 420);
    assert_eq!(s.cone_count(), 420);
    let (_, triangles) = nff_polygons(&path);
    assert_eq!(s.triangle_count(), triangles);
    assert_eq!(s.len(), 840 + triangles);
    assert!(s.camera.is_some());
    assert_eq!(s.lights.len(), count_lines_starting(&path, "l"));
    // the rings are cylinders: equal radii
    assert!(s.cones().all(|c| c.base_radius == c.apex_radius));
}

#[test]
fn real_gears_nff() {
    let Some((s, path)) = load("spd/gears_default.nff") else {
        return;
    };
    let (polygons, triangles) = nff_polygons(&path);
    assert_eq!(polygons, 9345);
    assert!(triangles > polygons);
    println!("gears: {polygons} polygons -> {triangles} triangles");
    assert_eq!(s.triangle_count(), triangles);
    assert_eq!(s.len(), triangles);
    assert_eq!(s.lights.len(), 5);
}
