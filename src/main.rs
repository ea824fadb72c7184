//! The `curvetess` command line. Exit codes: 0 success, 2 invalid input (the message on
//! stderr names the curve and field; no output file is written), 1 any other failure.

use clap::{Args, Parser, Subcommand, ValueEnum};
use curvetess::gpu::shaders::Precision as ShaderPrecision;
use curvetess::gpu::{ContextOptions, GpuContext, GpuError, TessellateOptions, Tessellator};
use curvetess::output::{self, OutputError};
use curvetess::scene::{DEFAULT_SCENE_JSON, Scene, SceneError};
use curvetess::tessellate::{self, DEFAULT_MAX_OUTPUT_BYTES, Request, TessellateError};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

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
    /// Lists the Vulkan devices, the one chosen, its limits and features.
    Info(InfoArgs),
}

#[derive(Args)]
struct InfoArgs {
    /// Device to choose: a name substring or an index (default: CURVETESS_DEVICE, else the best).
    #[arg(long)]
    device: Option<String>,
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
    /// Which implementation evaluates the curves (default: gpu when a Vulkan device exists,
    /// lavapipe included, else cpu).
    #[arg(long, value_enum)]
    backend: Option<Backend>,
    /// Arithmetic precision (default: f32 on the gpu, f64 on the cpu).
    #[arg(long, value_enum)]
    precision: Option<Precision>,
    /// Vulkan device: a name substring or an index from `curvetess info`
    /// (default: CURVETESS_DEVICE, else the best device).
    #[arg(long)]
    device: Option<String>,
    /// Also write first (1) or first and second (2) derivatives.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=2))]
    derivatives: u8,
    /// Refuse to produce more than this many bytes of vertices in memory.
    #[arg(long, default_value_t = DEFAULT_MAX_OUTPUT_BYTES)]
    max_output_bytes: u64,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum Backend {
    /// Vulkan compute kernels (a GPU, or lavapipe).
    Gpu,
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

impl From<GpuError> for Failure {
    fn from(e: GpuError) -> Self {
        match e {
            GpuError::Pack(_) => Failure::Input(e.to_string()),
            _ => Failure::Other(e.to_string()),
        }
    }
}

fn gpu_context(device: Option<String>) -> Result<Arc<GpuContext>, GpuError> {
    GpuContext::new(&ContextOptions {
        device,
        validation: None,
    })
    .map(Arc::new)
}

fn run_tessellate(args: TessellateArgs) -> Result<(), Failure> {
    // The gpu backend is the default where a device exists; say so when falling back.
    let (backend, ctx) = match args.backend {
        Some(Backend::Cpu) => (Backend::Cpu, None),
        Some(Backend::Gpu) => (Backend::Gpu, Some(gpu_context(args.device.clone())?)),
        None => match gpu_context(args.device.clone()) {
            Ok(ctx) => (Backend::Gpu, Some(ctx)),
            Err(e) => {
                eprintln!("note: {e}; using the cpu backend");
                (Backend::Cpu, None)
            }
        },
    };
    let precision = args.precision.unwrap_or(if backend == Backend::Gpu {
        Precision::F32
    } else {
        Precision::F64
    });
    if backend == Backend::Cpu && precision == Precision::F32 {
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
    tessellate::check_request(&scene.curve_list(), &request)?;
    let tess = match ctx {
        None => tessellate::tessellate(&scene.curve_list(), &request)?,
        Some(ctx) => {
            let options = TessellateOptions {
                precision: match precision {
                    Precision::F32 => ShaderPrecision::F32,
                    Precision::F64 => ShaderPrecision::F64,
                },
                derivatives: args.derivatives,
                ..Default::default()
            };
            Tessellator::new(ctx)?.tessellate(&scene.curve_list(), &request.samples, &options)?
        }
    };
    output::write(&tess, &args.output)?;
    Ok(())
}

fn run_info(args: InfoArgs) -> Result<(), Failure> {
    let devices = curvetess::gpu::context::list_devices()?;
    let ctx = gpu_context(args.device)?;
    for d in &devices {
        let mark = if d.name == ctx.info().name && d.index == ctx.info().index {
            "*"
        } else {
            " "
        };
        println!(
            "{mark} {}: {} ({:?}, Vulkan {}.{}.{})",
            d.index,
            d.name,
            d.device_type,
            vk_version(d.api_version).0,
            vk_version(d.api_version).1,
            vk_version(d.api_version).2
        );
    }
    let i = ctx.info();
    println!("chosen: {} — {}", i.name, i.driver);
    println!(
        "  maxStorageBufferRange          {} bytes",
        i.max_storage_buffer_range
    );
    println!(
        "  minStorageBufferOffsetAlignment {}",
        i.min_storage_buffer_offset_alignment
    );
    println!(
        "  maxComputeWorkGroupCount       {:?}",
        i.max_compute_work_group_count
    );
    println!(
        "  maxComputeWorkGroupInvocations {}",
        i.max_compute_work_group_invocations
    );
    println!(
        "  timestamps                     {} valid bits, {} ns per tick",
        i.timestamp_valid_bits, i.timestamp_period
    );
    println!(
        "  shaderFloat64                  {}",
        if i.shader_float64 {
            "yes (f64 kernels)"
        } else {
            "no (f32 only)"
        }
    );
    Ok(())
}

fn vk_version(v: u32) -> (u32, u32, u32) {
    (v >> 22 & 0x7f, v >> 12 & 0x3ff, v & 0xfff)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Tessellate(args) => run_tessellate(args),
        Command::Info(args) => run_info(args),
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
