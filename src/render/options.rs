//! What to draw and how: image size, framing, stroke style, overlays, colours, sampling.
//! Every field documents its default ([`RenderOptions::default`]).

use crate::gpu::GpuError;
use crate::output::OutputError;
use thiserror::Error;

/// An sRGB colour with straight alpha, 8 bits per channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
        Rgba([r, g, b, 255])
    }

    /// `#rrggbb` or `#rrggbbaa` (the `#` is optional).
    pub fn parse(text: &str) -> Result<Rgba, String> {
        let hex = text.trim();
        let hex = hex.strip_prefix('#').unwrap_or(hex);
        let bad = || format!("`{text}` is not a colour (#rrggbb or #rrggbbaa)");
        if !(hex.len() == 6 || hex.len() == 8) || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad());
        }
        let byte = |i: usize| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).map_err(|_| bad());
        let a = if hex.len() == 8 { byte(3)? } else { 255 };
        Ok(Rgba([byte(0)?, byte(1)?, byte(2)?, a]))
    }

    /// A comma-separated list of colours.
    pub fn parse_list(text: &str) -> Result<Vec<Rgba>, String> {
        let list: Vec<Rgba> = text.split(',').map(Rgba::parse).collect::<Result<_, _>>()?;
        if list.is_empty() {
            return Err("no colours given".into());
        }
        Ok(list)
    }

    /// Linear-light RGB and alpha, as the sRGB target blends them.
    pub fn to_linear(self) -> [f32; 4] {
        let lin = super::resolve::decode_srgb;
        let [r, g, b, a] = self.0;
        [lin(r), lin(g), lin(b), a as f32 / 255.0]
    }
}

/// Curve colours in order (cycled): dark blue, red, green, orange, purple, brown, teal,
/// magenta.
pub const PALETTE: [Rgba; 8] = [
    Rgba::rgb(0x1f, 0x4e, 0xa8),
    Rgba::rgb(0xc8, 0x1e, 0x1e),
    Rgba::rgb(0x1e, 0x8c, 0x3c),
    Rgba::rgb(0xe0, 0x7b, 0x00),
    Rgba::rgb(0x7b, 0x3f, 0xa8),
    Rgba::rgb(0x8c, 0x56, 0x3c),
    Rgba::rgb(0x00, 0x8c, 0x8c),
    Rgba::rgb(0xc0, 0x2c, 0x8c),
];

/// How the segments of a stroke meet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Join {
    /// A circular arc around the vertex (default).
    #[default]
    Round,
    /// The outer edges extended to their intersection, bevelled beyond the miter limit.
    Miter,
}

/// How a stroke ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Cap {
    /// A half disc beyond the end point (default).
    #[default]
    Round,
    /// Square, at the end point.
    Butt,
}

/// How many samples each curve gets.
#[derive(Clone, Debug, PartialEq)]
pub enum Sampling {
    /// As many uniform samples as keep the polyline within this many pixels of the curve
    /// (Wang's bound for polynomial pieces, a sampled bound for rational ones; see
    /// [`super::sampling`]); for strokes also enough to put a sample on each of the
    /// curve's corners ([`super::sampling::samples_on_corners`]), where the join goes. A
    /// stroked frame with a corner on no grid of uniform samples is drawn as
    /// [`Sampling::Adaptive`] of the same tolerance, which samples every break (where the
    /// device can draw it).
    Tolerance(f64),
    /// These counts, one per curve.
    Counts(Vec<u32>),
    /// Adaptive tessellation on the GPU ([`crate::gpu::adaptive`]) within this many pixels
    /// on the image, guaranteed: each curve gets the model tolerance
    /// [`super::sampling::model_tolerances`] derives from the projection, and the curves
    /// are drawn from the device buffers with the indirect draws the GPU wrote
    /// (`vkCmdDrawIndirectCount` where the device has it), without reading their vertices
    /// back. Needs `drawIndirectFirstInstance`.
    Adaptive(f64),
}

/// Default of [`Sampling::Tolerance`], in pixels.
pub const DEFAULT_TOLERANCE_PX: f64 = 0.25;

/// A 3D perspective camera looking at the centre of the scene's bounding box, as close as
/// the box's corners allow. z is up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Angle of the eye around the z axis from the x axis, in degrees (default −60).
    pub azimuth_deg: f64,
    /// Angle of the eye above the xy plane, in degrees (default 25).
    pub elevation_deg: f64,
    /// Vertical field of view in degrees (default 30).
    pub fov_y_deg: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            azimuth_deg: -60.0,
            elevation_deg: 25.0,
            fov_y_deg: 30.0,
        }
    }
}

/// A world rectangle mapped exactly onto the whole image (x to the right, y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewRect {
    /// Left edge.
    pub xmin: f64,
    /// Bottom edge.
    pub ymin: f64,
    /// Right edge.
    pub xmax: f64,
    /// Top edge.
    pub ymax: f64,
}

impl ViewRect {
    /// `XMIN,YMIN,XMAX,YMAX`, finite, with `XMIN < XMAX` and `YMIN < YMAX`.
    pub fn parse(text: &str) -> Result<ViewRect, String> {
        let values: Vec<f64> = text
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("view {text}: expected four numbers XMIN,YMIN,XMAX,YMAX"))?;
        let [xmin, ymin, xmax, ymax] = values[..] else {
            return Err(format!(
                "view {text}: expected four numbers XMIN,YMIN,XMAX,YMAX"
            ));
        };
        let view = ViewRect {
            xmin,
            ymin,
            xmax,
            ymax,
        };
        view.check().map(|()| view)
    }

    /// Finite, non-empty, and small enough that its extent is finite.
    pub fn check(&self) -> Result<(), String> {
        let ok = [self.xmin, self.ymin, self.xmax, self.ymax]
            .iter()
            .all(|v| v.is_finite() && v.abs() <= 1e150);
        if !ok {
            return Err("view: the numbers must be finite (magnitude at most 1e150)".into());
        }
        if self.xmin >= self.xmax || self.ymin >= self.ymax {
            return Err(format!(
                "view {},{},{},{}: need XMIN < XMAX and YMIN < YMAX",
                self.xmin, self.ymin, self.xmax, self.ymax
            ));
        }
        Ok(())
    }
}

/// Per-curve overrides of the global style.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurveStyle {
    /// The curve's colour (default: the palette's, by curve index).
    pub color: Option<Rgba>,
    /// Colour of its control polygon (default [`RenderOptions::control_color`]).
    pub control_color: Option<Rgba>,
    /// Colour of its control points (default [`RenderOptions::point_color`]).
    pub point_color: Option<Rgba>,
    /// Whether to draw its control polygon and points (default
    /// [`RenderOptions::show_control`]).
    pub show_control: Option<bool>,
    /// Whether to shade its convex hull (default [`RenderOptions::show_hull`]).
    pub show_hull: Option<bool>,
    /// Its stroke width in pixels, 0 for a hairline (default [`RenderOptions::stroke`]).
    pub width: Option<f32>,
}

/// Everything about a picture but the curves.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels (default 1024), at most the device's 2D image and framebuffer
    /// limits.
    pub width: u32,
    /// Image height in pixels (default 768).
    pub height: u32,
    /// 2D: the world rectangle mapped onto the image; default: the scene's bounding box
    /// with a margin, at equal scale in x and y. Given for a 3D scene, it shows the xy
    /// projection.
    pub view: Option<ViewRect>,
    /// 3D scenes (any curve with 3 coordinates, no `view`): the perspective camera
    /// (default [`Camera::default`]).
    pub camera: Camera,
    /// Stroke width of the curves in pixels (default 2); 0 draws one-pixel hairlines
    /// straight from the tessellator's vertex buffer.
    pub stroke: f32,
    /// Joins of thick strokes (default round).
    pub join: Join,
    /// Caps of thick strokes (default round).
    pub cap: Cap,
    /// Miter joins longer than this many half widths become bevels (default 4).
    pub miter_limit: f32,
    /// Draw every curve's control polygon and control points, and for B-splines and NURBS
    /// the points of their knots (default false).
    pub show_control: bool,
    /// Shade the convex hull of every curve's control points (default false).
    pub show_hull: bool,
    /// Samples per curve (default [`Sampling::Tolerance`] of [`DEFAULT_TOLERANCE_PX`]).
    pub sampling: Sampling,
    /// Curve colours by index, cycled (default [`PALETTE`]).
    pub palette: Vec<Rgba>,
    /// Per-curve overrides, by curve index (default none).
    pub styles: Vec<CurveStyle>,
    /// Background (default opaque white).
    pub background: Rgba,
    /// Control polygons (default grey #8c8c8c).
    pub control_color: Rgba,
    /// Control points (default near-black #303030).
    pub point_color: Rgba,
    /// Convex hulls (default pale blue #dfe7f5).
    pub hull_color: Rgba,
    /// Largest stroke geometry buffer in bytes (default [`super::ARENA_MAX_BYTES`], at
    /// least 4096); a frame that needs more is drawn in several rounds of expansion and
    /// drawing, with the same picture.
    pub arena_bytes: u64,
    /// Time the phases (tessellation, expansion, drawing, resolve) by submitting each on
    /// its own and waiting for it (default false). The picture is the same; use it where
    /// timestamps are not reliable (lavapipe takes them when it next flushes, not when the
    /// work before them is done).
    pub profile: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 1024,
            height: 768,
            view: None,
            camera: Camera::default(),
            stroke: 2.0,
            join: Join::Round,
            cap: Cap::Round,
            miter_limit: 4.0,
            show_control: false,
            show_hull: false,
            sampling: Sampling::Tolerance(DEFAULT_TOLERANCE_PX),
            palette: PALETTE.to_vec(),
            styles: Vec::new(),
            background: Rgba::rgb(255, 255, 255),
            control_color: Rgba::rgb(0x8c, 0x8c, 0x8c),
            point_color: Rgba::rgb(0x30, 0x30, 0x30),
            hull_color: Rgba::rgb(0xdf, 0xe7, 0xf5),
            arena_bytes: super::ARENA_MAX_BYTES,
            profile: false,
        }
    }
}

impl RenderOptions {
    /// The style of curve `i` with every default filled in.
    pub fn style(&self, i: usize) -> ResolvedStyle {
        let s = self.styles.get(i).cloned().unwrap_or_default();
        let palette = if self.palette.is_empty() {
            &PALETTE[..]
        } else {
            &self.palette[..]
        };
        ResolvedStyle {
            color: s.color.unwrap_or(palette[i % palette.len()]),
            control_color: s.control_color.unwrap_or(self.control_color),
            point_color: s.point_color.unwrap_or(self.point_color),
            show_control: s.show_control.unwrap_or(self.show_control),
            show_hull: s.show_hull.unwrap_or(self.show_hull),
            width: s.width.unwrap_or(self.stroke),
        }
    }
}

/// [`CurveStyle`] with the defaults applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResolvedStyle {
    /// The curve's colour.
    pub color: Rgba,
    /// Its control polygon's colour.
    pub control_color: Rgba,
    /// Its control points' colour.
    pub point_color: Rgba,
    /// Whether its control polygon and points are drawn.
    pub show_control: bool,
    /// Whether its convex hull is shaded.
    pub show_hull: bool,
    /// Its stroke width in pixels (0: hairline).
    pub width: f32,
}

/// Why a picture could not be made.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The options or curves cannot be drawn (bad size, view, stroke, sample counts).
    #[error("{0}")]
    Input(String),
    /// The device lacks something the renderer needs.
    #[error("the device {device} lacks {feature}")]
    Unsupported {
        /// Device name.
        device: String,
        /// What is missing.
        feature: String,
    },
    /// Vulkan or allocation failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The curves cannot be packed for the kernels.
    #[error(transparent)]
    Pack(#[from] crate::packing::batch::PackError),
    /// An adaptive request the kernels cannot satisfy.
    #[error(transparent)]
    Adaptive(#[from] crate::adaptive::AdaptiveError),
    /// The target cannot be resolved on this device.
    #[error("resolving the target: {0}")]
    Resolve(#[from] super::resolve::ResolvePlanError),
    /// The PNG could not be encoded.
    #[error("encoding the PNG: {0}")]
    Encode(String),
    /// The PNG could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A shape to fill or stroke is invalid.
    #[error(transparent)]
    Shape(#[from] crate::path::ShapeError),
}

impl RenderError {
    /// True for errors in the input (the CLI exits with 2).
    pub fn is_invalid_input(&self) -> bool {
        matches!(
            self,
            RenderError::Input(_)
                | RenderError::Pack(_)
                | RenderError::Adaptive(_)
                | RenderError::Shape(_)
        )
    }
}

impl From<crate::gpu::Error> for RenderError {
    fn from(e: crate::gpu::Error) -> Self {
        match e {
            crate::gpu::Error::Pack(p) => RenderError::Pack(p),
            crate::gpu::Error::Adaptive(a) => RenderError::Adaptive(a),
            crate::gpu::Error::Device(d) => RenderError::Gpu(d),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse_and_convert() {
        assert_eq!(Rgba::parse("#ff8000").unwrap(), Rgba([255, 128, 0, 255]));
        assert_eq!(Rgba::parse("10203040").unwrap(), Rgba([16, 32, 48, 64]));
        assert!(Rgba::parse("#ff80").is_err());
        assert!(Rgba::parse("#gg8000").is_err());
        assert_eq!(Rgba::parse_list("#000000,#ffffff").unwrap().len(), 2);
        let l = Rgba::rgb(255, 0, 188).to_linear();
        assert_eq!(l[0], 1.0);
        assert_eq!(l[1], 0.0);
        assert!((l[2] - 0.5029).abs() < 1e-3);
    }

    #[test]
    fn views_parse() {
        let v = ViewRect::parse("-1,-2,3,4").unwrap();
        assert_eq!((v.xmin, v.ymin, v.xmax, v.ymax), (-1.0, -2.0, 3.0, 4.0));
        assert!(ViewRect::parse("1,2,3").is_err());
        assert!(ViewRect::parse("0,0,0,1").is_err());
        assert!(ViewRect::parse("0,0,inf,1").is_err());
        assert!(ViewRect::parse("0,0,a,1").is_err());
    }
}
