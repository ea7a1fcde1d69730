//! `slicemask`: the main job. With no arguments it builds the built-in default scene
//! (4,000 small boxes in 3D from a fixed seed), asks BM, SS, RM and a brute-force oracle
//! every question, checks they agree, and prints memory beside the paper's formulas.
//! `slicemask render [scene] -o out.png` ray-traces a scene (or the built-in sphereflake).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use slicemask_cli::report::{run, JobConfig};

/// Binary Masks (Skala, SIP 2012) against SS, RM and brute force on a seeded scene.
#[derive(Parser, Debug)]
#[command(
    name = "slicemask",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    /// Number of objects, p.
    #[arg(short = 'p', long, default_value_t = JobConfig::default().objects as u32,
          value_parser = clap::value_parser!(u32).range(0..=1_000_000))]
    objects: u32,
    /// Dimension, k (2 or 3).
    #[arg(short = 'k', long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    dims: u8,
    /// Slices per axis, M (default: the configuration chooser's for the plain layout).
    #[arg(short = 'm', long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    slices: Option<u32>,
    /// Mean box edge as a fraction of the domain (0 < size <= 1).
    #[arg(short = 's', long, default_value_t = JobConfig::default().size, value_parser = parse_size)]
    size: f32,
    /// Scene seed.
    #[arg(long, default_value_t = JobConfig::default().seed)]
    seed: u64,
    /// Number of random box queries.
    #[arg(long, default_value_t = JobConfig::default().box_queries)]
    box_queries: usize,
}

/// Subcommands; without one, the main job runs.
#[derive(Subcommand, Debug)]
enum Command {
    /// Ray-trace a scene (OBJ/PLY/NFF/STL) or the built-in sphereflake to a PNG with BM.
    Render(slicemask_cli::render::RenderArgs),
}

fn parse_size(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!("{s} is not in (0, 1]"))
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Err(msg) = slicemask_std::backend_from_env() {
        eprintln!("slicemask: {msg}");
        return ExitCode::from(2);
    }
    if let Some(Command::Render(render)) = &args.command {
        return match slicemask_cli::render::run(render) {
            Ok(summary) => {
                println!("{summary}");
                ExitCode::SUCCESS
            }
            Err(msg) => {
                eprintln!("slicemask render: {msg}");
                ExitCode::from(2)
            }
        };
    }
    let cells = args
        .slices
        .map_or(0, |m| u64::from(m).pow(u32::from(args.dims)));
    if cells > 1 << 24 {
        eprintln!(
            "slicemask: M^k = {cells} cells is more than SS and RM should build here (max 2^24)"
        );
        return ExitCode::from(2);
    }
    let config = JobConfig {
        objects: args.objects as usize,
        dims: usize::from(args.dims),
        slices: args.slices.map(|m| m as usize),
        size: args.size,
        seed: args.seed,
        box_queries: args.box_queries,
    };
    match run(config) {
        Ok(report) => {
            println!("{report}");
            if report.passed() {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Err(msg) => {
            eprintln!("slicemask: {msg}");
            ExitCode::from(2)
        }
    }
}
