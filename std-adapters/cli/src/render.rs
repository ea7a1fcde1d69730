//! `slicemask render`: a small ray tracer on BM, the visible demo of the ray queries.
//!
//! Primary rays from the camera find the closest hit ([`RayMasks::closest_hit`]); the hit
//! is shaded by Lambert's law with a shadow ray to every light ([`RayMasks::any_hit`]).
//! Scenes come from the OBJ/PLY/NFF readers (NFF camera and lights when the file has them,
//! else a camera framing the bounds and a light beside it), or, with no scene, the
//! built-in [`sphereflake`]. Rows are traced on all cores (rayon), with a progress bar on
//! a terminal, and written as an 8-bit RGB PNG.

mod error;
mod flake;
mod prep;
mod shapes;

use std::fs::File;
use std::io::{BufWriter, IsTerminal};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use slicemask::config::Workload;
use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{cross, dot, sub, Ray, RayStats, WatertightRay};
use slicemask::Kernel;

pub use error::{PrepError, RenderError};
pub use flake::sphereflake;
pub use prep::{curve_order, grid_for, RayScene, View};
pub use shapes::{hit_primitive, normal_at, ray_cone};

use slicemask_std::scene::{read_path_with, Light, Limits, Primitive, Scene};

use shapes::{add, normalize, scale};

/// Options of `slicemask render`.
#[derive(clap::Args, Clone, Debug)]
pub struct RenderArgs {
    /// Scene file (.obj, .ply, .nff, .stl, optionally .gz); none renders the built-in sphereflake.
    pub scene: Option<PathBuf>,
    /// Output PNG.
    #[arg(short = 'o', long, default_value = "render.png")]
    pub output: PathBuf,
    /// Image width (default: the NFF resolution, else 768).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: Option<u32>,
    /// Image height (default: the NFF resolution, else 576).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: Option<u32>,
    /// Slices on the grid's longest axis, the others by the aspect (default: the
    /// configuration chooser's grid for rays, `slicemask::config`).
    #[arg(short = 'm', long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub slices: Option<u32>,
    /// Levels of the built-in sphereflake (9^depth spheres at the last).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=6))]
    pub depth: u32,
    /// No shadow rays.
    #[arg(long)]
    pub no_shadows: bool,
    /// Limits of the scene readers.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// The scene readers' [`Limits`] as flags (defaults: `Limits::default()`).
#[derive(clap::Args, Clone, Debug)]
pub struct LimitArgs {
    /// Longest line of a text scene file, in bytes.
    #[arg(long, default_value_t = Limits::default().max_line_bytes)]
    pub max_line_bytes: usize,
    /// Most primitives (triangles, spheres, cones) in a scene.
    #[arg(long, default_value_t = Limits::default().max_primitives)]
    pub max_primitives: usize,
    /// Most vertices in a mesh.
    #[arg(long, default_value_t = Limits::default().max_vertices)]
    pub max_vertices: usize,
    /// Most corners of one polygon.
    #[arg(long, default_value_t = Limits::default().max_face_vertices)]
    pub max_face_vertices: usize,
    /// Most bytes read from a scene file, counted after decompression.
    #[arg(long, default_value_t = Limits::default().max_decompressed_bytes)]
    pub max_decompressed_bytes: u64,
}

impl LimitArgs {
    /// The reader limits these flags name.
    pub fn limits(&self) -> Limits {
        let mut limits = Limits::default();
        limits.max_line_bytes = self.max_line_bytes;
        limits.max_primitives = self.max_primitives;
        limits.max_vertices = self.max_vertices;
        limits.max_face_vertices = self.max_face_vertices;
        limits.max_decompressed_bytes = self.max_decompressed_bytes;
        limits
    }
}

/// What a primitive looks like.
#[derive(Clone, Copy, Debug)]
enum Material {
    Plain([f32; 3]),
    /// Two colours alternating in squares of the given size on the x-z plane.
    Checker([f32; 3], [f32; 3], f32),
}

impl Material {
    fn albedo(&self, at: [f32; 3]) -> [f32; 3] {
        match *self {
            Material::Plain(c) => c,
            Material::Checker(a, b, size) => {
                let i = (at[0] / size).floor() as i64 + (at[2] / size).floor() as i64;
                if i.rem_euclid(2) == 0 {
                    a
                } else {
                    b
                }
            }
        }
    }
}

/// Renders as `args` says, writes the PNG, and returns the summary line. Every error about a
/// scene file names the file.
pub fn run(args: &RenderArgs) -> Result<String, RenderError> {
    let (scene, name, materials) = load(args)?;
    let n = scene.len();
    let setup = Instant::now();
    let prepare = |source| RenderError::Prepare {
        scene: name.clone(),
        source,
    };
    let index_error = |what, source| RenderError::Index {
        scene: name.clone(),
        what,
        source,
    };
    // The chooser is told the rays this render casts: a camera ray a pixel and, where it
    // hits, a shadow ray from the surface to each light.
    let shadow_rays = match (args.no_shadows, scene.lights.len()) {
        (true, _) => 0,
        (false, 0) => DEFAULT_LIGHTS,
        (false, lights) => lights,
    };
    let workload = Workload::render(shadow_rays as f32);
    let rs = RayScene::for_workload(&scene.primitives, args.slices, &workload).map_err(prepare)?;
    let materials: Vec<Material> = rs.original.iter().map(|&i| materials[i as usize]).collect();
    let bm = rs.build_bm().map_err(|e| index_error("BM build", e))?;
    let index = bm.as_inner();
    let mut summary = vec![0u64; RayMasks::words_needed(index)];
    // Every primitive lies in the grid's domain (the scene bounds): walk no further.
    let rays = RayMasks::new(index, &mut summary)
        .and_then(|r| r.with_object_bounds(*rs.grid.domain()))
        .map_err(|e| index_error("ray summaries", e))?;
    let setup = setup.elapsed();

    let default_res = scene
        .camera
        .map_or([768, 576], |c| c.resolution.map(|x| x.max(1)));
    let width = args.width.unwrap_or(default_res[0]);
    let height = args.height.unwrap_or(default_res[1]);
    let camera = match scene.camera {
        Some(camera) => camera,
        None => rs.try_framing_camera([width, height]).map_err(prepare)?,
    };
    let view = View::new(&camera, width, height).map_err(prepare)?;
    let lights = if scene.lights.is_empty() {
        default_lights(&camera)
    } else {
        scene.lights.clone()
    };
    let background = scene.background.unwrap_or([0.1, 0.1, 0.13]);
    let d = rs.grid.domain();
    let diag = dot(sub(d.hi, d.lo), sub(d.hi, d.lo)).sqrt();
    let shader = Shader {
        rs: &rs,
        materials: &materials,
        lights: &lights,
        light_scale: 1.0 / (lights.len() as f32).sqrt(),
        background,
        offset: 1e-4 * diag,
        shadows: !args.no_shadows,
    };

    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(u64::from(height)), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    // The template is a constant; were it refused, the plain default bar would do.
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} rows ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(format!("rendering {name}"));
    let totals = [const { AtomicU64::new(0) }; 4];
    let mut image = vec![0u8; width as usize * height as usize * 3];
    let start = Instant::now();
    image
        .par_chunks_mut(width as usize * 3)
        .enumerate()
        .for_each_init(
            || vec![0u64; rays.scratch_words()],
            |buf, (y, row)| {
                let mut scratch = RayScratch::new(buf, &rays).expect("sized for these rays");
                let mut shadow_rays = 0u64;
                for x in 0..width {
                    let ray = view.ray(x, y as u32);
                    let rgb = shader.shade(&rays, &ray, &mut scratch, &mut shadow_rays);
                    let px = &mut row[3 * x as usize..3 * x as usize + 3];
                    for (p, c) in px.iter_mut().zip(rgb) {
                        *p = (c.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8;
                    }
                }
                let s = scratch.stats();
                for (total, v) in totals
                    .iter()
                    .zip([s.rays, s.cells, s.candidates, shadow_rays])
                {
                    total.fetch_add(v, Ordering::Relaxed);
                }
                bar.inc(1);
            },
        );
    let took = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    write_png(&args.output, width, height, &image)?;

    let [all, _cells, candidates, shadow] = totals.map(|t| t.into_inner());
    let stats = RayStats {
        rays: all,
        cells: 0,
        candidates,
    };
    let g = rs.grid.slices();
    Ok(format!(
        "slicemask render: {width}x{height} {name} ({n} objects, grid {}x{}x{}{}, setup {:.0} ms), \
         {} primary + {shadow} shadow rays in {took:.2} s = {:.2} Mrays/s on {} threads, \
         {:.2} candidates tested per ray, backend {} -> {}",
        g[0],
        g[1],
        g[2],
        if args.slices.is_some() { " from -m" } else { " chosen" },
        setup.as_secs_f64() * 1e3,
        all - shadow,
        all as f64 / took / 1e6,
        rayon::current_num_threads(),
        stats.candidates as f64 / stats.rays.max(1) as f64,
        Kernel::name(index.kernel()),
        args.output.display()
    ))
}

/// The scene, its name for the summary, and a material per primitive (input order).
fn load(args: &RenderArgs) -> Result<(Scene, String, Vec<Material>), RenderError> {
    match &args.scene {
        None => {
            let (scene, levels) = sphereflake(args.depth);
            let palette = [
                [0.85, 0.62, 0.25],
                [0.75, 0.35, 0.22],
                [0.35, 0.55, 0.75],
                [0.55, 0.75, 0.45],
                [0.8, 0.8, 0.78],
                [0.7, 0.5, 0.75],
                [0.9, 0.85, 0.5],
            ];
            let materials = levels
                .iter()
                .map(|&l| {
                    if l > args.depth {
                        Material::Checker([0.75, 0.75, 0.72], [0.25, 0.27, 0.3], 0.5)
                    } else {
                        Material::Plain(palette[l as usize % palette.len()])
                    }
                })
                .collect();
            Ok((
                scene,
                format!("sphereflake depth {}", args.depth),
                materials,
            ))
        }
        Some(path) => {
            let scene = read_path_with(path, &args.limits.limits()).map_err(|source| {
                RenderError::Read {
                    path: path.clone(),
                    source,
                }
            })?;
            if scene.is_empty() {
                return Err(RenderError::Prepare {
                    scene: path.display().to_string(),
                    source: PrepError::NoGeometry,
                });
            }
            let materials = scene
                .primitives
                .iter()
                .map(|p| {
                    Material::Plain(match p {
                        Primitive::Triangle(_) => [0.78, 0.76, 0.7],
                        Primitive::Sphere(_) => [0.85, 0.6, 0.35],
                        Primitive::Cone(_) => [0.45, 0.6, 0.8],
                    })
                })
                .collect();
            let name = path.display().to_string();
            Ok((scene, name, materials))
        }
    }
}

/// How many lights [`default_lights`] places.
const DEFAULT_LIGHTS: usize = 2;

/// A key light above and to the right of the camera, and a dim fill from the left.
fn default_lights(camera: &slicemask_std::scene::Camera) -> Vec<Light> {
    let back = sub(camera.from, camera.at);
    let dist = dot(back, back).sqrt();
    let fwd = normalize(scale(back, -1.0));
    let right = normalize(cross(fwd, camera.up));
    let up = cross(right, fwd);
    let place = |r: f32, u: f32, b: f32| {
        add(
            camera.at,
            add(
                scale(right, r * dist),
                add(scale(up, u * dist), scale(fwd, -b * dist)),
            ),
        )
    };
    let lights: [Light; DEFAULT_LIGHTS] = [
        Light {
            position: place(0.6, 0.9, 0.8),
            color: Some([1.0, 0.97, 0.9]),
        },
        Light {
            position: place(-0.9, 0.2, 0.5),
            color: Some([0.35, 0.38, 0.45]),
        },
    ];
    lights.to_vec()
}

struct Shader<'a> {
    rs: &'a RayScene,
    materials: &'a [Material],
    lights: &'a [Light],
    light_scale: f32,
    background: [f32; 3],
    offset: f32,
    shadows: bool,
}

impl Shader<'_> {
    fn shade<S: slicemask::Storage, K: Kernel>(
        &self,
        rays: &RayMasks<'_, '_, 3, S, K>,
        ray: &Ray<3>,
        scratch: &mut RayScratch<'_>,
        shadow_rays: &mut u64,
    ) -> [f32; 3] {
        let wt = WatertightRay::new(ray);
        let hit = rays
            .closest_hit(ray, scratch, |id, r| self.rs.hit(id, r, &wt))
            .expect("scratch sized for these rays");
        let Some(hit) = hit else {
            return self.background;
        };
        let at = ray.at(hit.t);
        let id = hit.id as usize;
        let mut n = normal_at(&self.rs.primitives[id], at);
        if dot(n, ray.direction()) > 0.0 {
            n = scale(n, -1.0);
        }
        let albedo = self.materials[id].albedo(at);
        let mut light = [0.06; 3];
        let from = add(at, scale(n, self.offset));
        for l in self.lights {
            let to = sub(l.position, from);
            let cos = dot(n, normalize(to));
            if cos <= 0.0 {
                continue;
            }
            if self.shadows {
                *shadow_rays += 1;
                let Ok(shadow) = Ray::new(from, to).and_then(|r| r.with_range(0.0, 0.9999)) else {
                    continue;
                };
                let swt = WatertightRay::new(&shadow);
                let blocked = rays
                    .any_hit(&shadow, scratch, |id, r| self.rs.hit(id, r, &swt))
                    .expect("scratch sized for these rays");
                if blocked.is_some() {
                    continue;
                }
            }
            let c = l.color.unwrap_or([1.0; 3]);
            for i in 0..3 {
                light[i] += c[i] * cos * self.light_scale;
            }
        }
        [
            albedo[0] * light[0],
            albedo[1] * light[1],
            albedo[2] * light[2],
        ]
    }
}

fn write_png(path: &PathBuf, width: u32, height: u32, rgb: &[u8]) -> Result<(), RenderError> {
    let io_error = |source| RenderError::Write {
        path: path.clone(),
        source,
    };
    let png_error = |e: png::EncodingError| io_error(std::io::Error::other(e));
    let file = File::create(path).map_err(io_error)?;
    let mut enc = png::Encoder::new(BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(png_error)?;
    writer.write_image_data(rgb).map_err(png_error)?;
    writer.finish().map_err(png_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        render: RenderArgs,
    }

    fn args(extra: &[&str]) -> RenderArgs {
        let mut argv = vec!["render"];
        argv.extend_from_slice(extra);
        Cli::parse_from(argv).render
    }

    /// A scratch file holding `text`.
    fn scratch(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("slicemask-render-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_missing_scene_file_is_named() {
        let path = PathBuf::from("no/such/dir/scene.obj");
        let mut args = args(&["--width", "2", "--height", "2"]);
        args.scene = Some(path.clone());
        args.output = PathBuf::from("never-written.png");
        let err = run(&args).unwrap_err();
        assert!(matches!(&err, RenderError::Read { path: p, .. } if *p == path));
        assert!(err.to_string().starts_with("no/such/dir/scene.obj: "));
    }

    #[test]
    fn limit_flags_reach_the_reader() {
        let a = args(&[]);
        assert_eq!(a.limits.limits(), Limits::default());
        let a = args(&[
            "--max-line-bytes",
            "10",
            "--max-primitives",
            "11",
            "--max-vertices",
            "12",
            "--max-face-vertices",
            "13",
            "--max-decompressed-bytes",
            "14",
        ]);
        let l = a.limits.limits();
        assert_eq!(
            (
                l.max_line_bytes,
                l.max_primitives,
                l.max_vertices,
                l.max_face_vertices,
                l.max_decompressed_bytes
            ),
            (10, 11, 12, 13, 14)
        );
        let path = scratch("long.obj", "v 0 0 0\nv 1 0 0 # a long comment\n");
        let mut a = args(&["--max-line-bytes", "16"]);
        a.scene = Some(path.clone());
        let e = run(&a).unwrap_err().to_string();
        let want = format!("{}: line 2: ", path.display());
        assert!(
            e.starts_with(&want) && e.contains("--max-line-bytes"),
            "{e}"
        );
    }

    #[test]
    fn every_scene_error_names_the_file() {
        // issue 15 item 14: spheres at ±3e38, and a radius of 3.4e38 with no camera in the file
        for (name, text) in [
            ("far.nff", "s 0 -3e38 0 1\ns 0 3e38 0 1\n"),
            ("huge.nff", "s 0 0 0 3.4e38\n"),
        ] {
            let path = scratch(name, text);
            let mut a = args(&[]);
            a.scene = Some(path.clone());
            a.output = path.with_extension("png");
            let e = run(&a).unwrap_err().to_string();
            assert!(e.starts_with(&path.display().to_string()), "{e}");
            assert!(e.contains("overflows f32"), "{e}");
            assert!(!e.contains("camera"), "{e}");
        }
        let path = scratch("empty.obj", "# nothing\n");
        let mut a = args(&[]);
        a.scene = Some(path.clone());
        let e = run(&a).unwrap_err().to_string();
        assert!(e.starts_with(&path.display().to_string()), "{e}");
    }
}
