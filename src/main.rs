//! The `curvetess` command line. Exit codes: 0 success, 2 invalid input (the message on
//! stderr names the curve and field; no output file is written), 1 any other failure.

mod cli;

use clap::{Parser, Subcommand};
use cli::args::{
    BenchArgs, BenchMapping, BenchSweep, BenchVectorUnit, BenchWorkload, DEFAULT_IMAGE_SIZE,
    InfoArgs, Precision, RenderArgs, TessellateArgs, parse_image_size,
};
use cli::failure::Failure;
use cli::progress::{Progress, ProgressMode};
use curvetess::engine::{Backend as EngineBackend, Engine, Job};
use curvetess::gpu::{ContextOptions, GpuContext, GpuError};
use curvetess::output;
use curvetess::packing::adaptive::Tolerance;
use curvetess::real::Precision as ShaderPrecision;
use curvetess::scene::DEFAULT_SCENE_JSON;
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
    /// Show progress on stderr from the start (plain lines where stderr is not a
    /// terminal); by default a terminal shows it once a command has run for 2 s.
    #[arg(long, global = true, conflicts_with = "quiet")]
    progress: bool,
    /// Never show progress.
    #[arg(long, short, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Samples every curve of a scene uniformly and writes the vertices (.json, .npy, .npz or .svg).
    Tessellate(TessellateArgs),
    /// Prints the embedded default scene (one curve of every kind) as JSON.
    DefaultScene,
    /// Lists the Vulkan devices, the one chosen, its limits and features.
    Info(InfoArgs),
    /// Times the GPU kernels against the f64 CPU reference and memset of the same bytes.
    Bench(BenchArgs),
    /// Renders a scene headlessly (GPU tessellation, strokes, 4× MSAA) to a PNG.
    Render(RenderArgs),
}

fn gpu_context(device: Option<String>) -> Result<Arc<GpuContext>, GpuError> {
    GpuContext::new(&ContextOptions {
        device,
        validation: None,
        ..Default::default()
    })
    .map(Arc::new)
}

fn run_tessellate(args: TessellateArgs, mode: ProgressMode) -> Result<(), Failure> {
    if args.samples.is_some_and(|s| s < 2) {
        return Err(Failure::Input(format!(
            "--samples {}: at least 2 samples are needed",
            args.samples.unwrap_or(0)
        )));
    }
    // Reject a bad format or dtype before doing any work.
    let write_options = write_options(&args)?;
    let progress = Progress::start(mode);
    progress.phase("reading the scene");
    let scene = args.scene.load_curves(|line| progress.note(line))?;
    let curves = scene.curve_list();
    let job = Job {
        samples: scene.sample_counts(args.samples),
        derivatives: args.derivatives,
        tolerance: adaptive_tolerance(&args, &curves)?,
        precision: args.precision.map(ShaderPrecision::from),
        max_output_bytes: args.max_output_bytes,
    };
    let mut engine = Engine::new(args.backend.into(), args.device.clone());
    let plan = engine.plan(&job)?;
    for note in &plan.notes {
        progress.note(&format!("note: {note}"));
    }
    if args.verbose {
        let on = match &plan.device {
            Some(name) => format!(" on {name}"),
            None if plan.backend == EngineBackend::CpuParallel => {
                format!(" on {} threads", curvetess::parallel::threads())
            }
            None => String::new(),
        };
        progress.note(&format!(
            "backend: {}{on}, {} ({})",
            plan.backend.name(),
            plan.precision.name(),
            plan.why
        ));
    }
    progress.phase(format!(
        "tessellating {} curves on {}",
        curves.len(),
        plan.backend.name()
    ));
    let done = engine.run_planned(&curves, &job, plan)?;
    for note in done.clamp_notes() {
        progress.note(&format!("note: {note}"));
    }
    let tess = done.tessellation;
    progress.phase(format!("writing {} vertices", tess.params.len()));
    write_output(&tess, &args.output, &write_options)?;
    progress.done();
    Ok(())
}

/// The format (--format, else the output's extension) and the element type (--dtype, for
/// .npy and .npz only).
fn write_options(args: &TessellateArgs) -> Result<output::WriteOptions, Failure> {
    let to_stdout = args.output.as_os_str() == "-";
    let format = match args.format {
        Some(f) => output::Format::from(f),
        None if to_stdout => {
            return Err(Failure::Input(
                "-o -: name the format of standard output with --format json|npy|npz|svg".into(),
            ));
        }
        None => output::Format::from_path(&args.output)?,
    };
    let dtype = match (args.dtype, format) {
        (None | Some(Precision::F64), _) => output::Dtype::F64,
        (Some(Precision::F32), output::Format::Npy | output::Format::Npz) => output::Dtype::F32,
        (Some(Precision::F32), other) => {
            return Err(Failure::Input(format!(
                "--dtype f32: applies to .npy and .npz output, not .{}",
                other.extension()
            )));
        }
    };
    Ok(output::WriteOptions { format, dtype })
}

/// Writes to the output file atomically, or to standard output for `-`.
fn write_output(
    tess: &curvetess::tessellate::Tessellation,
    path: &std::path::Path,
    options: &output::WriteOptions,
) -> Result<(), output::OutputError> {
    if path.as_os_str() == "-" {
        output::write_stream(tess, &mut std::io::stdout().lock(), options)
    } else {
        output::write_file(tess, path, options)
    }
}

/// The tolerance in model units: --tolerance for every curve, or from --tolerance-px one
/// per curve, so that it holds in pixels on the image of --view (2D) or of the camera
/// (3D scenes): each curve's tolerance is the pixel tolerance over the largest stretch of
/// the projection across its control points' box (`Projection::model_tolerance`).
fn adaptive_tolerance(
    args: &TessellateArgs,
    curves: &[curvetess::Curve],
) -> Result<Option<Tolerance>, Failure> {
    use curvetess::render::Projection;
    if let Some(tol) = args.tolerance {
        return Ok(Some(Tolerance::Uniform(tol)));
    }
    let Some(px) = args.tolerance_px else {
        return Ok(None);
    };
    let bad = |what: String| Failure::Input(what);
    if !(px > 0.0 && px.is_finite()) {
        return Err(bad(format!(
            "--tolerance-px {px}: must be a positive number"
        )));
    }
    let (w, h) = (args.image_size.width, args.image_size.height);
    let projection = if let Some(view) = &args.view {
        Projection::view(view, w, h)
    } else if curves.iter().any(|c| c.dim() == 3) {
        let camera = args.camera.unwrap_or_default();
        curvetess::render::scene_camera(curves, &camera, w, h)
    } else {
        return Err(bad(
            "--tolerance-px: a 2D scene needs --view XMIN,YMIN,XMAX,YMAX (the image's world rectangle)"
                .into(),
        ));
    };
    let tolerances = curvetess::render::sampling::model_tolerances(curves, &projection, px)
        .map_err(|e| bad(format!("--tolerance-px: {e}")))?;
    Ok(Some(Tolerance::PerCurve(tolerances)))
}

fn run_info(args: InfoArgs) -> Result<(), Failure> {
    let devices = curvetess::gpu::list_devices()?;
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

/// `bench --workload svg|glyphs`: the fill path against resvg and lyon.
fn run_shape_bench(args: BenchArgs) -> Result<(), Failure> {
    use curvetess::bench::shapes::{
        ShapeBenchError, ShapeBenchOptions, ShapeWorkload, run_shapes, shape_table,
    };
    let workload = match (args.workload, &args.dir, &args.font) {
        (BenchWorkload::Svg, Some(dir), None) => ShapeWorkload::Svg(dir.clone()),
        (BenchWorkload::Glyphs, None, Some(font)) => ShapeWorkload::Glyphs(font.clone()),
        (BenchWorkload::Strokes, None, None) => ShapeWorkload::Strokes,
        (BenchWorkload::Strokes, _, _) => {
            return Err(Failure::Input(
                "--workload strokes takes neither --dir nor --font".into(),
            ));
        }
        (BenchWorkload::Svg, _, _) => {
            return Err(Failure::Input(
                "--workload svg takes --dir (and no --font)".into(),
            ));
        }
        _ => {
            return Err(Failure::Input(
                "--workload glyphs takes --font (and no --dir)".into(),
            ));
        }
    };
    if args.size == Some(0) {
        return Err(Failure::Input("--size must be at least 1".into()));
    }
    let rows = run_shapes(&ShapeBenchOptions {
        workload,
        size: args.size,
        runs: args.runs,
        tolerance_px: curvetess::render::FillOptions::default().tolerance_px,
        device: args.device,
    })
    .map_err(|e| match e {
        ShapeBenchError::Input(m) => Failure::Input(m),
        ShapeBenchError::Device(m) => Failure::Other(m),
    })?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&rows).map_err(|e| Failure::Other(e.to_string()))?
        );
    } else {
        println!(
            "{}",
            curvetess::bench::host_description(curvetess::parallel::threads())
        );
        print!("{}", shape_table(&rows));
    }
    Ok(())
}

fn run_bench(args: BenchArgs, mode: ProgressMode) -> Result<(), Failure> {
    use curvetess::bench::{self, BenchOptions, Sweep, Workload};
    use curvetess::packing::interface::Mapping;
    use curvetess::parallel::VectorUnit;
    if matches!(
        args.workload,
        BenchWorkload::Svg | BenchWorkload::Glyphs | BenchWorkload::Strokes
    ) {
        return run_shape_bench(args);
    }
    if args.dir.is_some() || args.font.is_some() || args.size.is_some() {
        return Err(Failure::Input(
            "--dir, --font and --size apply to the svg and glyphs workloads".into(),
        ));
    }
    let options = BenchOptions {
        workload: match args.workload {
            BenchWorkload::CubicBezier => Workload::CubicBezier,
            BenchWorkload::BezierDegree => Workload::BezierDegree,
            BenchWorkload::Rational => Workload::Rational,
            BenchWorkload::Bspline => Workload::BSpline,
            BenchWorkload::Nurbs => Workload::Nurbs,
            BenchWorkload::Mixed => Workload::Mixed,
            BenchWorkload::Adaptive => Workload::Adaptive,
            BenchWorkload::Svg | BenchWorkload::Glyphs | BenchWorkload::Strokes => {
                unreachable!("run_shape_bench")
            }
        },
        curves: args.curves,
        samples: args.samples,
        degree: args.degree,
        tolerance: args.tolerance_rel,
        points: args.points,
        sweep: args.sweep.map(|s| match s {
            BenchSweep::Curves => Sweep::Curves,
            BenchSweep::Samples => Sweep::Samples,
            BenchSweep::Degree => Sweep::Degree,
        }),
        runs: args.runs,
        device: args.device,
        precision: args.precision.into(),
        mapping: args.mapping.map(|m| match m {
            BenchMapping::PerCurve => Mapping::PerCurve,
            BenchMapping::PerSample => Mapping::PerSample,
        }),
        vector_unit: args.vector_unit.map(|u| match u {
            BenchVectorUnit::Avx512 => VectorUnit::Avx512,
            BenchVectorUnit::Avx2 => VectorUnit::Avx2,
            BenchVectorUnit::Baseline => VectorUnit::Baseline,
        }),
        seed: args.seed,
        peers: !args.no_peers,
        // The table's bar (on a terminal); with --json only when asked for.
        progress: match mode {
            ProgressMode::Auto => !args.json,
            other => other.wants_bar(),
        },
        ..Default::default()
    };
    // Refuse bad options, and --plot without several cases, before measuring anything.
    let cases = bench::cases(&options).map_err(|e| Failure::Input(e.to_string()))?;
    if args.plot.is_some() && cases.len() < 2 {
        return Err(Failure::Input(
            bench::report::PlotError::OneCase.to_string(),
        ));
    }
    let rows = bench::run(&options).map_err(|e| {
        if e.is_invalid_input() {
            Failure::Input(e.to_string())
        } else {
            Failure::Other(e.to_string())
        }
    })?;
    if args.json {
        let json = serde_json::to_string_pretty(&rows)
            .map_err(|e| Failure::Other(format!("serialising the rows: {e}")))?;
        println!("{json}");
    } else {
        print!("{}", bench::render_table(&rows));
    }
    if let Some(dir) = &args.plot {
        let files = bench::write_plots(&rows, dir, options.sweep)
            .map_err(|e| Failure::Other(e.to_string()))?;
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}

/// `render ICON.svg` or `render --text`: the shapes filled and stroked at the page's size
/// or the one asked for, fitted as resvg fits it; what is not drawn as the file says is
/// named on stderr.
fn run_render_shapes(
    args: RenderArgs,
    svg: curvetess::path::ShapeScene,
    progress: Progress,
) -> Result<(), Failure> {
    use curvetess::path::Color;
    use curvetess::render::{FillOptions, RenderError, Renderer, Rgba};
    let failure = |e: RenderError| {
        if e.is_invalid_input() {
            Failure::Input(e.to_string())
        } else {
            Failure::Other(e.to_string())
        }
    };
    // The options of curve scenes would be ignored here: say so rather than draw
    // something else than was asked for.
    let curve_only = [
        ("--view", args.view.is_some()),
        ("--camera", args.camera.is_some()),
        ("--stroke", args.stroke.is_some()),
        ("--join", args.join.is_some()),
        ("--cap", args.cap.is_some()),
        ("--show-control", args.show_control),
        ("--show-hull", args.show_hull),
        ("--colors", args.colors.is_some()),
        ("--adaptive", args.adaptive),
        ("--samples", args.samples.is_some()),
    ];
    if let Some((flag, _)) = curve_only.iter().find(|(_, given)| *given) {
        return Err(Failure::Input(format!(
            "{flag} applies to curve scenes; shapes carry their own fills and strokes \
             (and are tessellated adaptively within --tolerance-px)"
        )));
    }
    for skipped in &svg.skipped {
        progress.note(&skipped.to_string());
    }
    if args.strict && !svg.skipped.is_empty() {
        return Err(Failure::Input(format!(
            "--strict: {} feature(s) of the file are not drawn as it says (listed above)",
            svg.skipped.len()
        )));
    }
    let [w, h] = svg.size;
    let (width, height) = match args.image_size {
        Some(size) => (size.width, size.height),
        None => (w.ceil().max(1.0) as u32, h.ceil().max(1.0) as u32),
    };
    let options = FillOptions {
        width,
        height,
        view: svg.fit(width, height),
        background: args
            .background
            .map(|Rgba([r, g, b, a])| Color([r, g, b, a].map(|v| v as f64 / 255.0))),
        tolerance_px: args
            .tolerance_px
            .unwrap_or(FillOptions::default().tolerance_px),
        ..Default::default()
    };
    progress.phase(format!(
        "rendering {} shapes at {width}×{height}",
        svg.shapes.len()
    ));
    let ctx = gpu_context(args.device)?;
    let mut renderer = Renderer::new(ctx).map_err(failure)?;
    let image = renderer
        .render_shapes(&svg.shapes, &options)
        .map_err(failure)?;
    renderer.check_validation().map_err(failure)?;
    for segment in &image.clamped {
        progress.note(&format!(
            "note: segment {segment} is not within the tolerance (segment cap)"
        ));
    }
    progress.phase("writing the PNG");
    image.save_png(&args.output).map_err(failure)?;
    progress.done();
    if args.timings {
        let t = &image.timings;
        eprintln!(
            "{width}×{height}, {} shapes, {} vertices, {} stencil triangles, {}× MSAA; \
             setup {:.2} ms, tessellation {:.2} ms, draw {:.2} ms, readback {:.2} ms",
            svg.shapes.len(),
            image.stats.curve_vertices,
            image.stats.primitives,
            image.stats.samples_per_pixel,
            t.setup_s * 1e3,
            t.tessellator_prepare_s * 1e3,
            t.gpu_wall_s * 1e3,
            t.readback_s * 1e3
        );
    }
    Ok(())
}

fn run_render(args: RenderArgs, mode: ProgressMode) -> Result<(), Failure> {
    use curvetess::render::{
        DEFAULT_TOLERANCE_PX, PALETTE, RenderError, RenderOptions, Renderer, Sampling,
    };
    let failure = |e: RenderError| {
        if e.is_invalid_input() {
            Failure::Input(e.to_string())
        } else {
            Failure::Other(e.to_string())
        }
    };
    let is_png = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(Failure::Input(format!(
            "{}: the output of render must be a .png file",
            args.output.display()
        )));
    }
    if args.samples.is_some_and(|s| s < 2) {
        return Err(Failure::Input(format!(
            "--samples {}: at least 2 samples are needed",
            args.samples.unwrap_or(0)
        )));
    }
    let progress = Progress::start(mode);
    progress.phase("reading the scene");
    let scene = match args.scene.load_input()? {
        cli::args::Input::Shapes(shapes) => return run_render_shapes(args, shapes, progress),
        cli::args::Input::Curves(scene) if !scene.shapes.is_empty() => {
            return Err(Failure::Input(format!(
                "the scene has {} curves and {} shapes; render draws either curves or \
                 shapes, so split it into two scenes (tessellate takes both)",
                scene.curves.len(),
                scene.shapes.len()
            )));
        }
        cli::args::Input::Curves(scene) => scene,
    };
    if args.background.is_some() || args.strict {
        return Err(Failure::Input(
            "--background and --strict apply to shapes (SVG files, text, scenes of shapes); a curve scene has a white background"
                .into(),
        ));
    }
    let image_size = match args.image_size {
        Some(size) => size,
        None => parse_image_size(DEFAULT_IMAGE_SIZE).map_err(Failure::Input)?,
    };
    let curves = scene.curve_list();
    if args.camera.is_some() && curves.iter().all(|c| c.dim() == 2) {
        return Err(Failure::Input(
            "--camera: the scene is 2D; a camera applies to 3D scenes (2D scenes are fitted, or mapped by --view)"
                .into(),
        ));
    }
    let sampling = match (args.tolerance_px, args.samples) {
        _ if args.adaptive => Sampling::Adaptive(args.tolerance_px.unwrap_or(DEFAULT_TOLERANCE_PX)),
        (Some(tol), _) => Sampling::Tolerance(tol),
        (None, Some(n)) => Sampling::Counts(scene.sample_counts(Some(n))),
        (None, None) => Sampling::Tolerance(DEFAULT_TOLERANCE_PX),
    };
    let options = RenderOptions {
        width: image_size.width,
        height: image_size.height,
        view: args.view,
        camera: args.camera.unwrap_or_default(),
        stroke: args.stroke.unwrap_or(2.0),
        join: args.join.unwrap_or(cli::args::JoinArg::Round).into(),
        cap: args.cap.unwrap_or(cli::args::CapArg::Round).into(),
        show_control: args.show_control,
        show_hull: args.show_hull,
        sampling,
        palette: args.colors.map_or_else(|| PALETTE.to_vec(), |p| p.0),
        ..Default::default()
    };
    progress.phase(format!(
        "rendering {} curves at {}×{}",
        curves.len(),
        options.width,
        options.height
    ));
    let ctx = gpu_context(args.device)?;
    let mut renderer = Renderer::new(ctx).map_err(failure)?;
    let image = renderer.render(&curves, &options).map_err(failure)?;
    renderer.check_validation().map_err(failure)?;
    for curve in &image.clamped {
        progress.note(&format!(
            "note: curves[{curve}] is not within the tolerance (segment cap)"
        ));
    }
    if let Some(curve) = image.adaptive_for_corners {
        progress.note(&format!(
            "note: sampled adaptively within the tolerance: the corners of curves[{curve}] lie on no grid of uniform samples"
        ));
    }
    progress.phase("writing the PNG");
    image.save_png(&args.output).map_err(failure)?;
    progress.done();
    if args.timings {
        let t = &image.timings;
        let ms = |s: Option<f64>| s.map_or("-".to_string(), |s| format!("{:.2} ms", s * 1e3));
        eprintln!(
            "{}×{}, {} curves, {} vertices, {} primitives, {} chunks, {} pass(es), {}× MSAA",
            image.width,
            image.height,
            scene.curves.len(),
            image.stats.curve_vertices,
            image.stats.primitives,
            image.stats.chunks,
            image.stats.rounds,
            image.stats.samples_per_pixel
        );
        eprintln!(
            "gpu: tessellate {}, expand {}, raster {}, resolve {}; submit→fence {:.2} ms",
            ms(t.tessellate_s),
            ms(t.expand_s),
            ms(t.raster_s),
            ms(t.resolve_s),
            t.gpu_wall_s * 1e3
        );
        eprintln!(
            "host: setup {:.2} ms, tessellator prepare {:.2} ms, record {:.2} ms, readback {:.2} ms",
            t.setup_s * 1e3,
            t.tessellator_prepare_s * 1e3,
            t.record_s * 1e3,
            t.readback_s * 1e3
        );
    }
    Ok(())
}

fn vk_version(v: u32) -> (u32, u32, u32) {
    (v >> 22 & 0x7f, v >> 12 & 0x3ff, v & 0xfff)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            eprintln!("{}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    let mode = ProgressMode::from_flags(cli.progress, cli.quiet);
    let result = match cli.command {
        Command::Tessellate(args) => run_tessellate(args, mode),
        Command::Info(args) => run_info(args),
        Command::Bench(args) => run_bench(args, mode),
        Command::Render(args) => run_render(args, mode),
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

/// clap's message for a bad command line as one line, like every other refusal: its
/// lines joined, without the usage and the pointer to --help.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:")
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::cli::args::parse_bytes;

    #[test]
    fn command_line_errors_are_one_line() {
        let clap = "error: invalid value 'bevel' for '--join <JOIN>'\n  [possible values: round, miter]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            super::one_line(clap),
            "error: invalid value 'bevel' for '--join <JOIN>' [possible values: round, miter]"
        );
        let missing = "error: the following required arguments were not provided:\n  --output <OUTPUT>\n\nUsage: curvetess tessellate --output <OUTPUT> [SCENE]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            super::one_line(missing),
            "error: the following required arguments were not provided: --output <OUTPUT>"
        );
    }

    #[test]
    fn byte_counts_with_suffixes() {
        assert_eq!(
            parse_bytes("4G"),
            Ok(curvetess::tessellate::DEFAULT_MAX_OUTPUT_BYTES)
        );
        assert_eq!(parse_bytes("4GiB"), Ok(4 << 30));
        assert_eq!(parse_bytes("512M"), Ok(512 << 20));
        assert_eq!(parse_bytes("512k"), Ok(512 << 10));
        assert_eq!(parse_bytes("1T"), Ok(1 << 40));
        assert_eq!(parse_bytes("1000"), Ok(1000));
        assert_eq!(parse_bytes("18446744073709551615"), Ok(u64::MAX));
        assert!(parse_bytes("16777216T").is_err());
        assert!(parse_bytes("4X").is_err());
        assert!(parse_bytes("").is_err());
        assert!(parse_bytes("-1").is_err());
    }
}
