//! Peak memory of the scene readers, measured with a counting global allocator: hostile
//! files are refused by a limit before they allocate much, and real meshes load within 4×
//! the memory of the geometry returned (issue 15, item 10 and its target).
//!
//! One test function, so nothing else in this binary allocates while it measures.

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::{BufReader, Read, Write};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use slicemask_std::scene::{
    read_nff, read_obj, read_ply, read_stl, LimitKind, Limits, Primitive, Scene, SceneError,
};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call forwards to the system allocator with the caller's layout and pointer
// unchanged; the counters are only bookkeeping.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's obligations for `alloc` are passed on unchanged.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::SeqCst) + layout.size();
            PEAK.fetch_max(now, Ordering::SeqCst);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::SeqCst);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f` and returns its result and the most bytes it had allocated at once beyond what
/// was live when it started.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.load(Ordering::SeqCst);
    PEAK.store(base, Ordering::SeqCst);
    let out = f();
    let peak = PEAK.load(Ordering::SeqCst).saturating_sub(base);
    (out, peak)
}

fn gz(parts: &[&[u8]], repeat_middle: usize) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(parts[0]).unwrap();
    for _ in 0..repeat_middle {
        e.write_all(parts[1]).unwrap();
    }
    e.write_all(parts[2]).unwrap();
    e.finish().unwrap()
}

#[track_caller]
fn expect_limit(r: Result<Scene, SceneError>, kind: LimitKind) {
    match r {
        Err(SceneError::Limit { kind: k, .. }) if k == kind => {}
        other => panic!("expected a {kind:?} limit error, got {other:?}"),
    }
}

const MIB: usize = 1 << 20;

fn geometry_bytes(s: &Scene) -> usize {
    s.len() * std::mem::size_of::<Primitive>()
}

#[test]
fn hostile_files_are_refused_early_and_real_ones_stay_within_4x() {
    // 1. the issue's .obj.gz: one face of 2·10^7 references, 40 MB of text
    let chunk = " 1 2 3".repeat(10_000);
    let file = gz(
        &[b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf", chunk.as_bytes(), b"\n"],
        20_000_000 / 30_000,
    );
    let (r, peak) = peak_of(|| read_obj(BufReader::new(flate2::read::GzDecoder::new(&file[..]))));
    expect_limit(r, LimitKind::LineBytes);
    let line_limit = Limits::default().max_line_bytes;
    println!("obj.gz face of 2e7 refs: peak {peak} bytes");
    assert!(peak <= 2 * line_limit + MIB, "peak {peak} bytes");

    // 2. a binary PLY header claiming 4·10^9 vertices and faces, with 1 KB of data
    let mut ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
                    property float x\nproperty float y\nproperty float z\n\
                    element face 4000000000\nproperty list uchar int vertex_indices\n\
                    end_header\n"
        .to_vec();
    ply.extend(std::iter::repeat_n(0u8, 1024));
    let (r, peak) = peak_of(|| read_ply(&ply[..]));
    assert!(matches!(r, Err(SceneError::Binary { .. })), "{r:?}");
    println!("PLY claiming 4e9 elements: peak {peak} bytes");
    assert!(peak <= 4 * MIB, "peak {peak} bytes");

    // 3. a binary STL claiming 2^32 - 1 triangles, holding 10
    let mut stl = vec![b' '; 80];
    stl.extend_from_slice(&u32::MAX.to_le_bytes());
    stl.extend(std::iter::repeat_n(0u8, 500));
    let (r, peak) = peak_of(|| read_stl(&stl[..]));
    assert!(matches!(r, Err(SceneError::Binary { .. })), "{r:?}");
    println!("STL claiming 2^32-1 triangles: peak {peak} bytes");
    assert!(peak <= 4 * MIB, "peak {peak} bytes");

    // 4. polygons with more corners than the limit: refused before they are collected
    let (r, peak) = peak_of(|| read_nff(&b"p 4000000000\n0 0 0\n"[..]));
    expect_limit(r, LimitKind::FaceVertices);
    assert!(peak <= MIB, "peak {peak} bytes");
    let mut obj = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf");
    for _ in 0..100_000 {
        obj.push_str(" 1");
    }
    let (r, peak) = peak_of(|| read_obj(obj.as_bytes()));
    expect_limit(r, LimitKind::FaceVertices);
    assert!(peak <= 2 * MIB, "peak {peak} bytes");

    // 5. a gzip bomb of empty lines: stopped by the decompressed-byte budget, not memory
    let bomb = gz(&[b"", &[b'\n'; 1 << 16], b""], 1 << 10);
    let mut limits = Limits::default();
    limits.max_decompressed_bytes = 1 << 20;
    let (r, peak) = peak_of(|| {
        slicemask_std::scene::read_obj_with(
            BufReader::new(flate2::read::GzDecoder::new(&bomb[..])),
            &limits,
        )
    });
    expect_limit(r, LimitKind::DecompressedBytes);
    assert!(peak <= MIB, "peak {peak} bytes");

    // 6. real meshes: the reader's peak within 4x the geometry it returns
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/meshes");
    for name in ["dragon_vrip_res2.ply.gz", "bunny-3674.obj"] {
        let path = data.join(name);
        let Ok(bytes) = std::fs::read(&path) else {
            assert!(
                std::env::var_os("SLICEMASK_SKIP_MISSING_DATA").is_some_and(|v| v == "1"),
                "{} not found (set SLICEMASK_SKIP_MISSING_DATA=1 to skip)",
                path.display()
            );
            continue;
        };
        // decompress first, so the gzip state is not charged to the reader
        let text = if name.ends_with(".gz") {
            let mut t = Vec::new();
            flate2::read::GzDecoder::new(&bytes[..])
                .read_to_end(&mut t)
                .unwrap();
            t
        } else {
            bytes
        };
        let (scene, peak) = peak_of(|| {
            if name.contains(".ply") {
                read_ply(&text[..])
            } else {
                read_obj(&text[..])
            }
        });
        let scene = scene.unwrap();
        let geometry = geometry_bytes(&scene);
        let ratio = peak as f64 / geometry as f64;
        println!(
            "{name}: {} primitives, geometry {geometry} bytes, reader peak {peak} bytes \
             ({ratio:.2}x)",
            scene.len()
        );
        assert!(ratio <= 4.0, "{name}: peak {ratio:.2}x the geometry");
    }
}
