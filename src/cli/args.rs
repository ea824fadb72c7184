//! The command line's arguments: one struct per subcommand, parsed by clap.

use super::failure::Failure;
use clap::{Args, ValueEnum};
use curvetess::real::Precision as ShaderPrecision;
use curvetess::render::{Camera, Cap, Join, Rgba, ViewRect};
use curvetess::scene::Scene;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// The curves (all random, seeded; see BENCHMARKS.md for each workload).
    #[arg(long, value_enum)]
    pub(crate) workload: BenchWorkload,
    /// Number of curves (of every case but those of --sweep curves).
    #[arg(long, default_value_t = 100_000)]
    pub(crate) curves: usize,
    /// Samples per curve (uniform workloads; of every case but those of --sweep samples).
    #[arg(long, default_value_t = 64)]
    pub(crate) samples: u32,
    /// One degree instead of the workload's (bezier-degree: 7, 15 and 31; rational: 2;
    /// bspline, nurbs: 3).
    #[arg(long)]
    pub(crate) degree: Option<u32>,
    /// Adaptive workload: one tolerance, a fraction of each curve's size, instead of
    /// 1e-2, 1e-3 and 1e-4.
    #[arg(long)]
    pub(crate) tolerance_rel: Option<f64>,
    /// bspline and nurbs workloads: control points of each curve (default 16).
    #[arg(long)]
    pub(crate) points: Option<usize>,
    /// Vary one quantity: curves (1e3 to 1e6), samples (8 to 1024) or degree.
    #[arg(long, value_enum)]
    pub(crate) sweep: Option<BenchSweep>,
    /// Write PNG plots of throughput against the varied quantity into this folder.
    #[arg(long)]
    pub(crate) plot: Option<PathBuf>,
    /// Leave out the peer libraries (kurbo, lyon, curvo).
    #[arg(long)]
    pub(crate) no_peers: bool,
    /// Print one JSON array of rows on stdout instead of the table (no progress bar).
    #[arg(long)]
    pub(crate) json: bool,
    /// Steady-state runs of the gpu rows (use at least 10 for numbers to report).
    #[arg(long, default_value_t = 10)]
    pub(crate) runs: usize,
    /// Vulkan device: a name substring or an index from `curvetess info`
    /// (default: CURVETESS_DEVICE, else the best device).
    #[arg(long)]
    pub(crate) device: Option<String>,
    /// Precision of the gpu kernels and the cpu-parallel backend (the cpu reference is
    /// always f64).
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    pub(crate) precision: Precision,
    /// Work-to-invocation mapping (default: the device's, per-curve on lavapipe).
    #[arg(long, value_enum)]
    pub(crate) mapping: Option<BenchMapping>,
    /// Vector instructions of the cpu-parallel row (default: the widest the CPU has).
    #[arg(long, value_enum)]
    pub(crate) vector_unit: Option<BenchVectorUnit>,
    /// Seed of the random curves.
    #[arg(long, default_value_t = curvetess::bench::DEFAULT_SEED)]
    pub(crate) seed: u64,
    /// svg workload: the folder of SVG files.
    #[arg(long)]
    pub(crate) dir: Option<PathBuf>,
    /// glyphs workload: the font file.
    #[arg(long)]
    pub(crate) font: Option<PathBuf>,
    /// svg workload: the picture's side in pixels; glyphs: pixels per em.
    #[arg(long)]
    pub(crate) size: Option<u32>,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum BenchWorkload {
    /// Cubic Béziers in 3D.
    CubicBezier,
    /// Béziers of degree 7, 15 and 31 (or --degree) in 3D.
    BezierDegree,
    /// Conics: rational quadratic Béziers (or --degree) in 3D.
    Rational,
    /// Cubic B-splines (or --degree), 16 control points, non-uniform knots, in 3D.
    Bspline,
    /// The B-splines with random weights.
    Nurbs,
    /// Every kind in one batch.
    Mixed,
    /// 2D cubic Béziers tessellated adaptively to 1e-2, 1e-3, 1e-4 of their size (or
    /// --tolerance-rel), against the uniform kernel writing as many vertices.
    Adaptive,
    /// Every SVG file under --dir, tiled into one picture of --size pixels (default
    /// 4096), filled and stroked: against resvg and lyon.
    Svg,
    /// Every glyph of --font at --size pixels per em (default 64): against lyon and resvg.
    Glyphs,
    /// A page of 1,500 random stroked paths (lines and cubics, every join and cap, some
    /// translucent, some dashed), --size pixels square (default 2048): against lyon and
    /// resvg.
    Strokes,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum BenchSweep {
    Curves,
    Samples,
    Degree,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum BenchVectorUnit {
    /// AVX-512F (x86-64): 16 f32 per register.
    Avx512,
    /// AVX2 (x86-64): 8 f32 per register.
    Avx2,
    /// The target's baseline (SSE2 on x86-64, NEON on aarch64).
    Baseline,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum BenchMapping {
    /// One invocation per curve, looping over its samples.
    PerCurve,
    /// One invocation per sample.
    PerSample,
}

#[derive(Args)]
pub(crate) struct InfoArgs {
    /// Device to choose: a name substring or an index (default: CURVETESS_DEVICE, else the best).
    #[arg(long)]
    pub(crate) device: Option<String>,
}

/// The scene a command reads: a file, standard input, or the embedded default.
#[derive(Args)]
pub(crate) struct SceneArgs {
    /// Scene file (JSON), or - for standard input; see the README for the format. An
    /// .svg file gives its paths: `render` fills and strokes them, `tessellate` writes
    /// one curve per segment; a scene's shapes are treated the same way.
    #[arg(
        required_unless_present_any = ["default_scene", "text"],
        conflicts_with_all = ["default_scene", "text"]
    )]
    pub(crate) scene: Option<PathBuf>,
    /// Use the embedded default scene instead of a file.
    #[arg(long, conflicts_with = "text")]
    pub(crate) default_scene: bool,
    /// Text set in --font instead of a file (shaped by rustybuzz: kerning, ligatures):
    /// its glyphs' outlines, filled by `render`, one curve per segment for `tessellate`.
    #[arg(long, requires = "font")]
    pub(crate) text: Option<String>,
    /// The font of --text (TrueType or OpenType with CFF/CFF2 outlines).
    #[arg(long)]
    pub(crate) font: Option<PathBuf>,
    /// The font size of --text in pixels (em size).
    #[arg(long, default_value_t = 64.0)]
    pub(crate) size: f64,
}

/// What a scene argument names.
pub(crate) enum Input {
    /// A scene file with curves (and perhaps shapes too), or the default scene.
    Curves(Scene),
    /// An SVG file, text set in a font, or a scene file of shapes without curves.
    Shapes(curvetess::path::ShapeScene),
}

impl SceneArgs {
    /// The SVG file the argument names, if it names one (by its extension).
    pub(crate) fn svg_path(&self) -> Option<&std::path::Path> {
        self.scene.as_deref().filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
        })
    }

    /// The scene, the SVG file or the text.
    pub(crate) fn load_input(&self) -> Result<Input, Failure> {
        if let (Some(text), Some(font)) = (&self.text, &self.font) {
            if !(self.size.is_finite() && self.size > 0.0) {
                return Err(Failure::Input(format!(
                    "--size {}: must be a positive number of pixels",
                    self.size
                )));
            }
            let data =
                curvetess::font::read_file(font).map_err(|e| Failure::Other(e.to_string()))?;
            let face = curvetess::font::Font::new(&data, 0)
                .map_err(|e| Failure::Input(format!("{}: {e}", font.display())))?;
            return Ok(Input::Shapes(face.text(
                text,
                self.size,
                curvetess::path::Fill::default(),
            )));
        }
        match self.svg_path() {
            Some(path) => curvetess::svg::load_file(path)
                .map(Input::Shapes)
                .map_err(|e| match e {
                    curvetess::svg::SvgError::Io { .. } => Failure::Other(e.to_string()),
                    curvetess::svg::SvgError::Parse(_) => {
                        Failure::Input(format!("{}: {e}", path.display()))
                    }
                }),
            None => {
                let scene = self.load()?;
                // A scene of shapes alone is drawn as an SVG file is; one with curves too
                // stays a curve scene (`tessellate` samples both, `render` refuses it).
                Ok(match scene.shape_scene() {
                    Some(shapes) if scene.curves.is_empty() => Input::Shapes(shapes),
                    _ => Input::Curves(scene),
                })
            }
        }
    }

    /// The curves: a scene's, or an SVG file's segments (its skipped features are
    /// reported through `note`).
    pub(crate) fn load_curves(&self, note: impl Fn(&str)) -> Result<Scene, Failure> {
        // A scene file's shapes in the file's own coordinates (not moved onto the page of
        // its view box, as `load_input` does for drawing them).
        if self.text.is_none() && self.svg_path().is_none() {
            return Ok(self.load()?.with_shape_curves()?);
        }
        match self.load_input()? {
            Input::Curves(scene) => Ok(scene),
            Input::Shapes(shapes) => {
                for skipped in &shapes.skipped {
                    note(&skipped.to_string());
                }
                Ok(shapes.to_scene()?)
            }
        }
    }

    pub(crate) fn load(&self) -> Result<Scene, Failure> {
        Ok(match &self.scene {
            Some(path) if path.as_os_str() == "-" => {
                let mut text = String::new();
                std::io::Read::read_to_string(&mut std::io::stdin(), &mut text).map_err(
                    |source| curvetess::scene::SceneError::Io {
                        path: "standard input".into(),
                        source,
                    },
                )?;
                Scene::from_json(&text)?
            }
            Some(path) => Scene::from_file(path)?,
            None => Scene::default_scene(),
        })
    }
}

#[derive(Args)]
pub(crate) struct TessellateArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    /// Output file, or - for standard output; its extension picks the format (.json,
    /// .npy, .npz or .svg) unless --format does.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Output format (default: from the output's extension; needed with -o -).
    #[arg(long, value_enum)]
    pub(crate) format: Option<OutputFormat>,
    /// Element type of the .npy and .npz arrays of reals (default f64; f32 halves the file
    /// and holds the f32 kernels' output exactly).
    #[arg(long, value_enum)]
    pub(crate) dtype: Option<Precision>,
    /// Samples per curve for curves without their own `samples` (overrides the scene's).
    #[arg(long)]
    pub(crate) samples: Option<u32>,
    /// Which implementation evaluates the curves; auto picks the fastest for the job
    /// (README, "Choosing a backend"; --verbose says which).
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub(crate) backend: Backend,
    /// Say on stderr which backend and precision ran, and why.
    #[arg(long, short)]
    pub(crate) verbose: bool,
    /// Arithmetic precision (default: f64 on the cpu and for adaptive tessellation on
    /// cpu-parallel, else f32).
    #[arg(long, value_enum)]
    pub(crate) precision: Option<Precision>,
    /// Vulkan device: a name substring or an index from `curvetess info`
    /// (default: CURVETESS_DEVICE, else the best device).
    #[arg(long)]
    pub(crate) device: Option<String>,
    /// Adaptive tessellation: every curve gets few segments such that the curve stays
    /// within TOL (model units) of each segment, guaranteed (instead of uniform samples).
    #[arg(long, conflicts_with_all = ["samples", "derivatives"])]
    pub(crate) tolerance: Option<f64>,
    /// With --tolerance-px: the world rectangle XMIN,YMIN,XMAX,YMAX shown on the image.
    #[arg(long, requires = "tolerance_px", allow_hyphen_values = true, value_parser = parse_view)]
    pub(crate) view: Option<ViewRect>,
    /// With --tolerance-px on a 3D scene: the render command's perspective camera
    /// AZIMUTH,ELEVATION in degrees (z up; default -60,25), framed on the scene.
    #[arg(
        long,
        requires = "tolerance_px",
        conflicts_with = "view",
        allow_hyphen_values = true,
        value_parser = parse_camera
    )]
    pub(crate) camera: Option<Camera>,
    /// Adaptive tolerance in pixels of a WIDTHxHEIGHT image: of --view (2D), or of the
    /// scene through the camera (3D scenes), guaranteed on the image.
    #[arg(long, conflicts_with_all = ["tolerance", "samples", "derivatives"])]
    pub(crate) tolerance_px: Option<f64>,
    /// Image size for --tolerance-px, WIDTHxHEIGHT in pixels (render's default).
    #[arg(long, default_value = DEFAULT_IMAGE_SIZE, value_parser = parse_image_size)]
    pub(crate) image_size: ImageSize,
    /// Also write first (1) or first and second (2) derivatives.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=2))]
    pub(crate) derivatives: u8,
    /// Refuse to produce more than this many bytes of vertices in memory (a number, or
    /// with a binary suffix: 512K, 512M, 4G, 1T).
    #[arg(long, default_value = "4G", value_parser = parse_bytes)]
    pub(crate) max_output_bytes: u64,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum OutputFormat {
    Json,
    Npy,
    Npz,
    Svg,
}

impl From<OutputFormat> for curvetess::output::Format {
    fn from(f: OutputFormat) -> Self {
        use curvetess::output::Format;
        match f {
            OutputFormat::Json => Format::Json,
            OutputFormat::Npy => Format::Npy,
            OutputFormat::Npz => Format::Npz,
            OutputFormat::Svg => Format::Svg,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, ValueEnum)]
pub(crate) enum Backend {
    /// The fastest for the job (README, "Choosing a backend"): cpu-parallel, but the gpu
    /// when a device is named or adaptive tessellation in f32 is asked for.
    Auto,
    /// Vulkan compute kernels (a GPU, or lavapipe).
    Gpu,
    /// The f64 reference implementation (one thread).
    Cpu,
    /// Every core of this machine, f32 or f64.
    CpuParallel,
}

impl From<Backend> for curvetess::engine::Backend {
    fn from(b: Backend) -> Self {
        match b {
            Backend::Auto => Self::Auto,
            Backend::Gpu => Self::Gpu,
            Backend::Cpu => Self::Cpu,
            Backend::CpuParallel => Self::CpuParallel,
        }
    }
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum Precision {
    F32,
    F64,
}

impl From<Precision> for ShaderPrecision {
    fn from(p: Precision) -> Self {
        match p {
            Precision::F32 => ShaderPrecision::F32,
            Precision::F64 => ShaderPrecision::F64,
        }
    }
}

#[derive(Args)]
pub(crate) struct RenderArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    /// Output file (.png).
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Image size, WIDTHxHEIGHT in pixels; an SVG file or text without it is drawn at its
    /// own size, and with it fitted as resvg fits it (scaled to fit, centred).
    /// [default: 1024x768]
    #[arg(long, value_parser = parse_image_size)]
    pub(crate) image_size: Option<ImageSize>,
    /// World rectangle XMIN,YMIN,XMAX,YMAX mapped exactly onto the image (x right, y up);
    /// default: fitted to the scene (2D) or a perspective camera (3D).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_view)]
    pub(crate) view: Option<ViewRect>,
    /// 3D scenes: camera AZIMUTH,ELEVATION in degrees (z up; default -60,25); refused for
    /// a 2D scene.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_camera)]
    pub(crate) camera: Option<Camera>,
    /// Stroke width of curves in pixels (default 2); 0 draws one-pixel hairlines.
    #[arg(long)]
    pub(crate) stroke: Option<f32>,
    /// Joins of curves' thick strokes (default round).
    #[arg(long, value_enum)]
    pub(crate) join: Option<JoinArg>,
    /// Caps of curves' thick strokes (default round).
    #[arg(long, value_enum)]
    pub(crate) cap: Option<CapArg>,
    /// Draw control polygons and points (and knots of B-splines and NURBS).
    #[arg(long)]
    pub(crate) show_control: bool,
    /// Shade the convex hull of each curve's control points.
    #[arg(long)]
    pub(crate) show_hull: bool,
    /// Curve colours, cycled: #rrggbb[aa],...
    #[arg(long, value_parser = parse_palette)]
    pub(crate) colors: Option<Palette>,
    /// Tolerance in pixels on the image (default 0.25): uniform samples per curve from it,
    /// or with --adaptive the GPU's adaptive tessellation within it.
    #[arg(long, conflicts_with = "samples")]
    pub(crate) tolerance_px: Option<f64>,
    /// Adaptive tessellation on the GPU within --tolerance-px, guaranteed on the image
    /// (rational curves and perspective included), drawn from the GPU's indirect draws.
    #[arg(long, conflicts_with = "samples")]
    pub(crate) adaptive: bool,
    /// Uniform samples per curve instead, for curves without their own `samples`
    /// (overrides the scene's).
    #[arg(long)]
    pub(crate) samples: Option<u32>,
    /// Vulkan device: a name substring or an index from `curvetess info`
    /// (default: CURVETESS_DEVICE, else the best device).
    #[arg(long)]
    pub(crate) device: Option<String>,
    /// Print the frame time split (tessellation, stroke expansion, drawing) on stderr.
    #[arg(long)]
    pub(crate) timings: bool,
    /// SVG and text: painted under the picture, #rrggbb[aa] (default transparent).
    #[arg(long, value_parser = Rgba::parse)]
    pub(crate) background: Option<Rgba>,
    /// SVG: exit with 2 when anything of the file is not drawn as it says, instead of
    /// naming it on stderr and drawing the rest.
    #[arg(long)]
    pub(crate) strict: bool,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum JoinArg {
    Round,
    Miter,
}

impl From<JoinArg> for Join {
    fn from(j: JoinArg) -> Self {
        match j {
            JoinArg::Round => Join::Round,
            JoinArg::Miter => Join::Miter,
        }
    }
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub(crate) enum CapArg {
    Round,
    Butt,
}

impl From<CapArg> for Cap {
    fn from(c: CapArg) -> Self {
        match c {
            CapArg::Round => Cap::Round,
            CapArg::Butt => Cap::Butt,
        }
    }
}

/// The image size `render` draws and `tessellate --tolerance-px` measures pixels on.
pub(crate) const DEFAULT_IMAGE_SIZE: &str = "1024x768";

/// An image size, `WIDTHxHEIGHT`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ImageSize {
    pub(crate) width: u32,
    pub(crate) height: u32,
}

/// `WIDTHxHEIGHT`, both positive.
pub(crate) fn parse_image_size(text: &str) -> Result<ImageSize, String> {
    text.split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)))
        .filter(|&(w, h)| w > 0 && h > 0)
        .map(|(width, height)| ImageSize { width, height })
        .ok_or_else(|| "expected WIDTHxHEIGHT in pixels, both positive (such as 1920x1080)".into())
}

/// The reason of a library parser's message, without its echo of the value (clap quotes
/// the value itself).
fn reason(message: String) -> String {
    match message.split_once(": ") {
        Some((_, why)) => why.to_string(),
        None => message,
    }
}

/// `XMIN,YMIN,XMAX,YMAX`.
pub(crate) fn parse_view(text: &str) -> Result<ViewRect, String> {
    ViewRect::parse(text).map_err(reason)
}

/// `AZIMUTH,ELEVATION` in degrees.
pub(crate) fn parse_camera(text: &str) -> Result<Camera, String> {
    let angles: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()
        .filter(|a: &Vec<f64>| a.len() == 2 && a.iter().all(|v| v.is_finite()))
        .ok_or("expected AZIMUTH,ELEVATION in degrees (such as -60,25)")?;
    Ok(Camera {
        azimuth_deg: angles[0],
        elevation_deg: angles[1],
        ..Camera::default()
    })
}

/// Curve colours, cycled.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Palette(pub(crate) Vec<Rgba>);

/// `#rrggbb[aa],...`.
pub(crate) fn parse_palette(text: &str) -> Result<Palette, String> {
    Rgba::parse_list(text).map(Palette)
}

/// A byte count: digits, optionally followed by K, M, G or T (powers of 1024, optionally
/// with "iB" or "B").
pub(crate) fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let t = t
        .strip_suffix("iB")
        .or_else(|| t.strip_suffix('B'))
        .unwrap_or(t);
    let (digits, shift) = match t.char_indices().last() {
        Some((i, 'K' | 'k')) => (&t[..i], 10),
        Some((i, 'M' | 'm')) => (&t[..i], 20),
        Some((i, 'G' | 'g')) => (&t[..i], 30),
        Some((i, 'T' | 't')) => (&t[..i], 40),
        _ => (t, 0),
    };
    let n: u64 = digits
        .parse()
        .map_err(|_| format!("`{text}` is not a byte count (such as 4294967296, 512M or 4G)"))?;
    n.checked_mul(1u64 << shift)
        .ok_or_else(|| format!("`{text}` is more than {} bytes", u64::MAX))
}
