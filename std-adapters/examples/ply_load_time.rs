//! Load time of a binary PLY against its ASCII form, side by side in one run.
//!
//! ```text
//! cargo run --release -p slicemask-std --example ply_load_time [file.ply[.gz]] [rounds]
//! ```
//!
//! Decompresses the mesh (default `../shared/data/meshes/dragon_vrip_res2.ply.gz`) into
//! memory, converts it to binary little-endian PLY there, checks both load to the same
//! primitives, then times `read_ply` on each alternately and prints the medians and their
//! ratio.

use std::io::Read;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use slicemask_std::scene::read_ply;

#[path = "../src/scene/tests/convert.rs"]
#[allow(dead_code)]
mod convert;

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/data/meshes/dragon_vrip_res2.ply.gz")
    });
    let rounds: usize = args.next().map_or(7, |r| r.parse().expect("rounds"));
    let raw = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut text = String::new();
    if path.extension().is_some_and(|e| e == "gz") {
        flate2::read::GzDecoder::new(&raw[..])
            .read_to_string(&mut text)
            .expect("gunzip");
    } else {
        text = String::from_utf8(raw).expect("ASCII PLY");
    }
    let binary = convert::ascii_ply_to_binary(&text, false);
    let a = read_ply(text.as_bytes()).expect("ASCII form");
    let b = read_ply(&binary[..]).expect("binary form");
    assert_eq!(a.primitives, b.primitives, "the two forms differ");
    let (mut ascii, mut bin) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let t = Instant::now();
        std::hint::black_box(read_ply(text.as_bytes()).unwrap());
        ascii.push(t.elapsed());
        let t = Instant::now();
        std::hint::black_box(read_ply(&binary[..]).unwrap());
        bin.push(t.elapsed());
    }
    let (ma, mb) = (median(ascii), median(bin));
    println!(
        "{}: {} triangles; ASCII {} bytes, binary {} bytes",
        path.display(),
        a.triangle_count(),
        text.len(),
        binary.len()
    );
    println!(
        "median of {rounds}: ASCII {:.1} ms, binary {:.1} ms, binary/ASCII = {:.3}",
        ma.as_secs_f64() * 1e3,
        mb.as_secs_f64() * 1e3,
        mb.as_secs_f64() / ma.as_secs_f64()
    );
}
