//! Puts `memory.x` where cortex-m-rt's `link.x` looks for it, and writes the ROM index:
//! the words of an index over the ROM scene, built here on the host with
//! `slicemask_std::rom`, as a `static` array the firmware keeps in flash.

use std::{env, fs, path::PathBuf};

#[allow(dead_code)]
#[path = "src/scene.rs"]
mod scene;

use slicemask::{Aabb, Grid, Options};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).expect("OUT_DIR is writable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=src/scene.rs");

    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), scene::SLICES).expect("valid grid");
    let boxes: Vec<Aabb<3>> = scene::rom_scene().iter().map(|b| b.aabb()).collect();
    let options = Options::PLAIN.with_summaries(true);
    let source = slicemask_std::rom::rust_source("SCENE", &grid, options, &boxes)
        .expect("the ROM scene fits its grid");
    fs::write(out.join("rom_scene.rs"), source).expect("OUT_DIR is writable");
}
