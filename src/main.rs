//! The `curvetess` command line. Exit codes: 0 success, 2 invalid input (the message on
//! stderr names the curve and field; no output file is written), 1 any other failure.

use clap::{Args, Parser, Subcommand, ValueEnum};
use curvetess::output::{self, OutputError};
use curvetess::scene::{DEFAULT_SCENE_JSON, Scene, SceneError};
use curvetess::tessellate::{self, DEFAULT_MAX_OUTPUT_BYTES, Request, TessellateError};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "curvetess",
    version,
    about = "Tessellates Bézier, rational Bézier, B-spline, NURBS, Hermite, Catmull–Rom, polynomial and Lagrange curves"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Samples every curve of a scene uniformly and writes the vertices (.json, .npy, .npz or .svg).
    Tessellate(TessellateArgs),
    /// Prints the embedded default scene (one curve of every kind) as JSON.
    DefaultScene,
}

#[derive(Args)]
struct TessellateArgs {
    /// Scene file (JSON); see the README for the format.
    #[arg(
        required_unless_present = "default_scene",
        conflicts_with = "default_scene"
    )]
    scene: Option<PathBuf>,
    /// Use the embedded default scene instead of a file.
    #[arg(long)]
    default_scene: bool,
    /// Output file; its extension picks the format: .json, .npy, .npz or .svg.
    #[arg(short, long)]
    output: PathBuf,
    /// Samples per curve for curves without their own `samples` (overrides the scene's).
    #[arg(long)]
    samples: Option<u32>,
    /// Which implementation evaluates the curves.
    #[arg(long, value_enum, default_value_t = Backend::Cpu)]
    backend: Backend,
    /// Arithmetic precision.
    #[arg(long, value_enum, default_value_t = Precision::F64)]
    precision: Precision,
    /// Also write first (1) or first and second (2) derivatives.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=2))]
    derivatives: u8,
    /// Refuse to produce more than this many bytes of vertices in memory.
    #[arg(long, default_value_t = DEFAULT_MAX_OUTPUT_BYTES)]
    max_output_bytes: u64,
}

#[derive(Clone, Copy, ValueEnum)]
enum Backend {
    /// The f64 reference implementation.
    Cpu,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum Precision {
    F32,
    F64,
}

/// A failure with its exit code.
enum Failure {
    /// Exit 2: the input is wrong.
    Input(String),
    /// Exit 1: anything else.
    Other(String),
}

impl From<SceneError> for Failure {
    fn from(e: SceneError) -> Self {
        if e.is_invalid_input() {
            Failure::Input(e.to_string())
        } else {
            Failure::Other(e.to_string())
        }
    }
}

impl From<TessellateError> for Failure {
    fn from(e: TessellateError) -> Self {
        Failure::Input(e.to_string())
    }
}

impl From<OutputError> for Failure {
    fn from(e: OutputError) -> Self {
        match e {
            OutputError::UnknownFormat { .. } => Failure::Input(e.to_string()),
            OutputError::Io { .. } => Failure::Other(e.to_string()),
        }
    }
}

fn run_tessellate(args: TessellateArgs) -> Result<(), Failure> {
    if args.precision == Precision::F32 {
        return Err(Failure::Input(
            "--precision f32: the cpu backend computes in f64".into(),
        ));
    }
    if args.samples.is_some_and(|s| s < 2) {
        return Err(Failure::Input(format!(
            "--samples {}: at least 2 samples are needed",
            args.samples.unwrap_or(0)
        )));
    }
    // Reject a bad extension before doing any work.
    output::Format::from_path(&args.output)?;
    let scene = match &args.scene {
        Some(path) => Scene::from_file(path)?,
        None => Scene::default_scene(),
    };
    let request = Request {
        samples: scene.sample_counts(args.samples),
        derivatives: args.derivatives,
        max_output_bytes: args.max_output_bytes,
    };
    let tess = match args.backend {
        Backend::Cpu => tessellate::tessellate(&scene.curve_list(), &request)?,
    };
    output::write(&tess, &args.output)?;
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Tessellate(args) => run_tessellate(args),
        Command::DefaultScene => {
            print!("{DEFAULT_SCENE_JSON}");
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Other(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
    }
}
