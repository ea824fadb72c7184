//! Filled and stroked shapes ([`crate::path::Shape`]) by stencil-then-cover, which needs
//! no triangulation and so cannot fail on self-intersections, coincident or zero-length
//! segments, or any number of them.
//!
//! The geometry of a frame is a [`FillGeometry`](super::fill_geometry::FillGeometry), drawn with
//! [`FillPipelines`]: both are the embedding API, so a renderer of its own can record
//! the fills into its render pass; [`Renderer::render_shapes`](super::Renderer::render_shapes)
//! uses only them (`render::fill_frame`).
//!
//! ```text
//! plan_fills (host) ── adaptive tessellation (its own submissions, device pixels) ──┐
//!   strokes: stroke expansion of their runs (its own submission) ◀─────────────────┤
//! ── compute write → vertex read ──                                                  │
//! render pass (colour cleared to the background, stencil to 0), per layer:         │
//!   stencil: one triangle fan per subpath from the positions buffer ◀──────────────┘
//!            nonzero: front faces increment, back faces decrement (wrapping);
//!            even-odd: invert the low bit; no colour written;
//!            a stroke: its triangles, each setting the count to 1
//!            (a clipped layer's fans and triangles count only inside the clip)
//!   cover:   the layer's bounding rectangle where the count ≠ 0, premultiplied paint,
//!            count reset to 0
//!   a clip, before a row of clipped layers: each level's parts as layers that mark
//!            their union instead of painting, the levels intersected; cleared after
//!   a group: its layer image (drawn before the pass, below) composited over its region
//! ── colour write → compute read ── resolve (mean of the samples, UNORM) → host
//!
//! before the render pass, per layer image (the slots of groups with an opacity or a
//! mask, and of masks, of one depth; inner groups and masks first): a render pass of
//! its own, cleared to transparency; in each slot, over the group's region, its layers
//! drawn as above, then for a masked group one step per mask multiplying it by the
//! mask's picture; the image is left for the composites' (and mask steps') reads
//! ```
//!
//! A fan from a subpath's first vertex covers each point as many times, with sign, as
//! the closed polygon of the subpath's vertices winds around it, so the stencil's count
//! bits ([`STENCIL_COUNT`]) hold the winding number modulo 64 (even-odd: its parity),
//! whatever the polygon looks like. A stroke's triangles (`super::shape_strokes`) set
//! every sample they cover, however often, so the parts where one stroke overlaps itself
//! are painted once. Winding numbers that are multiples of 64 read as outside: SVG
//! content does not come near that. The two high bits make clips ([`ClipStep`]):
//! [`STENCIL_UNION`] gathers the union of one clip level's parts, each filled by its own
//! rule, and [`STENCIL_CLIP`] the intersection of the levels. A clipped layer counts
//! only where that bit is set, so its count is 0 outside the clip and its cover is any
//! layer's. Both bits are 0 again after each clipped row.
//!
//! Colours: the target is RGBA8 UNORM and the paints are sRGB-encoded and premultiplied,
//! so blending and the resolve's averaging of the samples work on encoded values, as SVG
//! renderers and browsers composite (resvg among them). Anti-aliasing is multisampling
//! at the most samples the device offers for the target and a stencil, up to 16
//! ([`highest_sample_count`]; 4 on lavapipe), chosen over analytic coverage because the
//! stencil's winding count is exact per sample, which analytic coverage of overlapping
//! fans is not.

use super::interface::DrawVertex;
use super::options::RenderError;
use super::pipelines::{Blend, GraphicsDesc, Partial, Pipe, compute_pipe, graphics_in, layouts};
use super::target::{MSAA_USAGE, image_sample_counts};
use crate::gpu::GpuContext;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::shaders;
use crate::path::{Color, Transform};
use ash::vk;
use std::sync::Arc;

pub use super::fill_paint::{composite_pixel, layer_params, mask_value, paint_at, stop_records};

/// The colour format of fill targets: encoded values blended as they are.
pub const FILL_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The stencil bits of a layer's coverage: its winding number modulo 64 (nonzero), its
/// parity (even-odd, bit 0 only), or 1 where a stroke's triangles lie.
pub const STENCIL_COUNT: u32 = 0x3f;
/// The stencil bit of the union of a clip level's parts, set only while the clip is made.
pub const STENCIL_UNION: u32 = 0x40;
/// The stencil bit of the clip that a row of clipped layers is painted in, set only while
/// they are drawn.
pub const STENCIL_CLIP: u32 = 0x80;

/// A step that makes a clip in the stencil ([`FillPipelines::clip`]), each drawn over a
/// rectangle ([`super::interface::FillParams::rect`]) without colour. A clip is made only
/// around the *region* where the layers it clips may paint (the bounds of their
/// rectangles and of every level's parts): the parts' fans are drawn with the scissor a
/// pixel beyond it, the steps reach two.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClipStep {
    /// After a part's fans, over its rectangle near the region: where its count is not
    /// 0, sets [`STENCIL_UNION`] and resets the count.
    Part,
    /// After the first level's parts, around the region: [`STENCIL_CLIP`] where
    /// [`STENCIL_UNION`] is set, cleared elsewhere; the union cleared.
    First,
    /// After a further level's parts, around the region: [`STENCIL_CLIP`] kept where
    /// [`STENCIL_UNION`] is set too, cleared elsewhere; the union cleared.
    Within,
    /// After the clipped layers, around the region: both bits cleared.
    Clear,
}

/// Stencil formats a fill target may use, in order of preference.
pub(super) const STENCIL_FORMATS: [vk::Format; 3] = [
    vk::Format::S8_UINT,
    vk::Format::D24_UNORM_S8_UINT,
    vk::Format::D32_SFLOAT_S8_UINT,
];

/// Bytes per vertex of the adaptive output the stencil pipelines read.
pub(super) const VERTEX_STRIDE: u64 = 16;

/// How to draw shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct FillOptions {
    /// Width of the picture in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Maps the shapes' coordinates (after each shape's own transform) to pixels, y down
    /// (an SVG's viewBox fitted to the picture, for example).
    pub view: Transform,
    /// Painted under everything; transparent when `None`.
    pub background: Option<Color>,
    /// The largest distance, in pixels, of a drawn edge from the true curve (guaranteed
    /// by the adaptive tessellation). Default 0.1.
    pub tolerance_px: f64,
    /// The most bytes of stroke triangles expanded on the device for one frame (default
    /// [`super::fill_geometry::STROKE_VERTEX_BYTES`], 256 MiB, and never more than one
    /// storage binding); a frame whose strokes need more is drawn from their outlines,
    /// made on the host (tiny-skia-path's stroker, feature `strokes`) and filled.
    pub stroke_vertex_bytes: u64,
}

impl Default for FillOptions {
    fn default() -> Self {
        FillOptions {
            width: 256,
            height: 256,
            view: Transform::IDENTITY,
            background: None,
            tolerance_px: 0.1,
            stroke_vertex_bytes: super::fill_geometry::STROKE_VERTEX_BYTES,
        }
    }
}

/// The stencil and cover pipelines of fills, made for one subpass of a render pass
/// (the renderer's own, or an embedding renderer's): what [`FillGeometry::record`](super::fill_geometry::FillGeometry::record) draws
/// with. They share one layout: push constants [`super::interface::FillParams`] for the
/// vertex and fragment stages, set 0 binding 0 the gradient stops (a storage buffer of
/// [`super::interface::GradientStopRecord`]), each geometry's own set.
///
/// The states, for a renderer that builds pipelines of its own instead (`count` is
/// [`STENCIL_COUNT`], `union` [`STENCIL_UNION`], `clip` [`STENCIL_CLIP`]; no depth test,
/// depth-fail ops `KEEP`):
/// - **stencil** (`shaders/render_fill.vert`, vertex binding 0 of 16 bytes with the
///   position as `R32G32_SFLOAT` at offset 0, triangle fans, no culling, no fragment
///   shader, no colour writes): nonzero: front faces `INCREMENT_AND_WRAP`, back faces
///   `DECREMENT_AND_WRAP`, write mask `count`; even-odd: both faces `INVERT`, write mask
///   `0x01`; compare `ALWAYS`, or for a clipped layer
///   ([`super::fill_geometry::LayerDraw::clipped`]) `EQUAL` with compare mask and
///   reference `clip`; fail op `KEEP`;
/// - **stroke stencil** (`shaders/render_shape_stroke.vert`, vertex binding 0 of 16 bytes
///   with the position as `R32G32_SFLOAT` at offset 0, indexed triangle lists, no culling,
///   no fragment shader, no colour writes, push constants
///   [`super::interface::ShapeStrokeParams`]): both faces `REPLACE` with reference 1,
///   write mask `count`, compare `ALWAYS`, or for a clipped layer `EQUAL` with compare
///   mask `clip` and reference `clip | 1`;
/// - **stroke cover** (the stroke stencil's vertex input and shader, the cover's fragment
///   shader, stencil state and blending; push constants
///   [`super::fill_geometry::StrokeDraws::cover`]): the stroke's own triangles again;
/// - **cover** (`shaders/render_cover.vert`, no vertex input, a 4-vertex triangle strip
///   over the layer's rectangle): both faces compare `NOT_EQUAL` against reference 0 with
///   compare mask `count`, pass op `ZERO` (so the count is 0 again for the next layer),
///   fail op `KEEP`, write mask `count`; colour blended premultiplied (`ONE`,
///   `ONE_MINUS_SRC_ALPHA` for colour and alpha), or written unblended for opaque solid
///   paints ([`super::fill_geometry::LayerDraw::opaque`]);
/// - **clip steps** ([`ClipStep`]; the cover's vertex stage, no fragment shader, no colour
///   writes), as compare op, compare mask, reference, pass op, fail op,
///   write mask: `Part`: `NOT_EQUAL`, `count`, `union`, `REPLACE`, `KEEP`,
///   `count | union`; `First`: `NOT_EQUAL`, `union`, `clip`, `REPLACE`, `ZERO`,
///   `union | clip`; `Within`: `LESS`, `union | clip`, `clip`, `REPLACE`, `ZERO`,
///   `union | clip`; `Clear`: `ALWAYS`, `0xff`, 0, `ZERO`, `ZERO`, `union | clip`;
/// - **composite** (the cover's vertex stage over the group's region,
///   `shaders/render_composite.frag` reading the layer image as set 1 of
///   [`FillPipelines::composite_layout`]): no stencil test, blended premultiplied.
///
/// Group layers ([`super::fill_geometry::GroupDraw`]) are drawn with a second set of the
/// same pipelines, made for a render pass of their own (one colour attachment of the
/// caller's format and sample count, and a stencil) by the first frame with a group.
///
/// Viewport and scissor are dynamic.
pub struct FillPipelines {
    /// Fans and stroke triangles into the stencil.
    stencils: Stencils,
    /// The stroke expansion of device strokes (`shaders/stroke_expand.comp`, each record
    /// with its own style: `stroke_expand_shapes_f32`), made by the first frame with any:
    /// lavapipe takes about 100 ms to compile it, which frames of fills alone need not pay.
    expand: std::sync::OnceLock<Pipe>,
    /// The covers, of rectangles and of device strokes' own triangles.
    covers: Covers,
    /// The steps that make a clip ([`ClipStep`]).
    clip_part: vk::Pipeline,
    clip_first: vk::Pipeline,
    clip_within: vk::Pipeline,
    clip_clear: vk::Pipeline,
    /// The composite of a group's layer image ([`FillPipelines::composite`]).
    composite: vk::Pipeline,
    /// The step that multiplies a group's layer by its mask's picture: only in the layer
    /// pipelines (null in the caller's), since masks are applied inside layers.
    mask: vk::Pipeline,
    layout: vk::PipelineLayout,
    /// Set 0 of the fill passes: the gradient stops (`shaders/render_fill.frag`).
    set_layout: vk::DescriptorSetLayout,
    /// The composite's layout: set 0 as `layout`'s, set 1 the layer image, the same push
    /// constants (so binding set 1 keeps set 0 bound).
    composite_layout: vk::PipelineLayout,
    /// Set 1 of the composite: one layer image (`shaders/render_composite.frag`).
    layer_set_layout: vk::DescriptorSetLayout,
    /// The pipelines of the render pass that group layers are drawn in, made by the first
    /// frame with a group.
    layers: std::sync::OnceLock<LayerPipelines>,
    /// The colour format of the caller's attachment: the layer images'.
    colour_format: vk::Format,
    samples: vk::SampleCountFlags,
    /// `maxDrawIndirectCount`: the most fans one indirect draw may take.
    max_draw_indirect_count: u32,
    modules: Vec<vk::ShaderModule>,
    ctx: Arc<GpuContext>,
}

impl Drop for FillPipelines {
    fn drop(&mut self) {
        let device = self.ctx.device();
        // SAFETY: the owner drops these only once no command buffer using them is pending
        // (the renderer waits for its last frame; `FillGeometry::record`'s caller promised).
        unsafe {
            for p in [
                self.clip_part,
                self.clip_first,
                self.clip_within,
                self.clip_clear,
                self.composite,
                self.mask,
            ]
            .into_iter()
            .chain(self.covers.rectangle)
            .chain(self.covers.stroke)
            .chain(self.stencils.nonzero)
            .chain(self.stencils.even_odd)
            .chain(self.stencils.stroke)
            .filter(|&p| p != vk::Pipeline::null())
            {
                device.destroy_pipeline(p, None);
            }
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_pipeline_layout(self.composite_layout, None);
            device.destroy_descriptor_set_layout(self.set_layout, None);
            device.destroy_descriptor_set_layout(self.layer_set_layout, None);
            if let Some(expand) = self.expand.get() {
                device.destroy_pipeline(expand.pipeline, None);
                device.destroy_pipeline_layout(expand.layout, None);
                device.destroy_descriptor_set_layout(expand.set_layout, None);
            }
            for m in self.modules.drain(..) {
                device.destroy_shader_module(m, None);
            }
        }
    }
}

/// The render pass that group layers are drawn in (`fill_pass` of the layer images'
/// formats) and the fill pipelines made for it.
pub(super) struct LayerPipelines {
    /// The pipelines, drawing into layer images.
    pub(super) pipes: Box<FillPipelines>,
    /// The layer images' render pass: colour cleared to transparency and left for the
    /// composite's reads, stencil cleared.
    pub(super) pass: vk::RenderPass,
    /// The format of the layer images' stencil, the pass's second attachment.
    pub(super) stencil_format: vk::Format,
}

impl Drop for LayerPipelines {
    fn drop(&mut self) {
        // SAFETY: dropped with the pipelines that drew with it, once nothing is pending.
        unsafe { self.pipes.ctx.device().destroy_render_pass(self.pass, None) };
    }
}

/// The stencil pipelines, each for unclipped and clipped layers.
#[derive(Default)]
struct Stencils {
    nonzero: [vk::Pipeline; 2],
    even_odd: [vk::Pipeline; 2],
    stroke: [vk::Pipeline; 2],
}

/// The cover pipelines, premultiplied and (for opaque solid paints) without blending:
/// blending a multisampled target costs lavapipe several times the time.
#[derive(Default)]
struct Covers {
    /// Over a layer's rectangle.
    rectangle: [vk::Pipeline; 2],
    /// Over a device stroke's own triangles.
    stroke: [vk::Pipeline; 2],
}

/// Whether the device draws triangle fans: every device but a portability one
/// (`VK_KHR_portability_subset`) that lacks `triangleFans`.
fn triangle_fans_supported(ctx: &GpuContext) -> bool {
    let (instance, physical) = (ctx.instance(), ctx.physical_device());
    // SAFETY: a plain query on the context's physical device.
    let extensions =
        unsafe { instance.enumerate_device_extension_properties(physical) }.unwrap_or_default();
    let portability = extensions
        .iter()
        .any(|e| e.extension_name_as_c_str() == Ok(vk::KHR_PORTABILITY_SUBSET_NAME));
    if !portability {
        return true;
    }
    let mut subset = vk::PhysicalDevicePortabilitySubsetFeaturesKHR::default();
    let mut features = vk::PhysicalDeviceFeatures2::default().push_next(&mut subset);
    // SAFETY: a plain query (Vulkan 1.1, below the context's 1.2) into a valid chain.
    unsafe { instance.get_physical_device_features2(physical, &mut features) };
    subset.triangle_fans == vk::TRUE
}

/// The first stencil format the device renders with `samples` samples, in the order
/// `S8_UINT`, `D24_UNORM_S8_UINT`, `D32_SFLOAT_S8_UINT`: the stencil attachment a fill
/// target needs.
pub fn stencil_format(ctx: &GpuContext, samples: vk::SampleCountFlags) -> Option<vk::Format> {
    STENCIL_FORMATS.into_iter().find(|&format| {
        image_sample_counts(ctx, format, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT)
            .contains(samples)
    })
}

impl FillPipelines {
    /// The fill pipelines for subpass `subpass` of `render_pass`, at `samples` samples
    /// per pixel, whose colour attachment has the format `colour_format` (group layers,
    /// drawn in a render pass of the pipelines' own, take it too).
    ///
    /// The colour attachment should hold encoded values (UNORM, as [`FILL_FORMAT`]):
    /// SVG and browsers blend sRGB-encoded colours as they are, which an sRGB attachment
    /// would not.
    ///
    /// The stencil passes draw triangle fans: a portability device
    /// (`VK_KHR_portability_subset`, such as MoltenVK) without `triangleFans` is refused
    /// as [`RenderError::Unsupported`].
    ///
    /// # Safety
    /// `render_pass` is a render pass of `ctx`'s device whose subpass `subpass` has
    /// exactly one colour attachment, of a format that supports blending
    /// (`COLOR_ATTACHMENT_BLEND`), and a stencil attachment (with a stencil aspect), both
    /// of `samples` samples; it may be destroyed once this returns. On a portability
    /// device, `triangleFans` was enabled when the device was created.
    pub unsafe fn new(
        ctx: &Arc<GpuContext>,
        render_pass: vk::RenderPass,
        subpass: u32,
        samples: vk::SampleCountFlags,
        colour_format: vk::Format,
    ) -> Result<FillPipelines, RenderError> {
        if !triangle_fans_supported(ctx) {
            return Err(RenderError::Unsupported {
                device: ctx.info().name.clone(),
                feature: "triangle fans (VK_KHR_portability_subset's triangleFans)".into(),
            });
        }
        let mut partial = Partial::default();
        let target = PassTarget {
            pass: render_pass,
            subpass,
            samples,
            colour_format,
            layer: false,
        };
        match build(ctx, target, &mut partial) {
            Ok(p) => Ok(p),
            Err(e) => {
                // SAFETY: nothing was recorded with these objects.
                unsafe { partial.destroy(ctx.device()) };
                Err(e.into())
            }
        }
    }

    /// The stencil pipeline of `rule`, counting only inside the clip for a clipped layer.
    pub fn stencil(&self, rule: crate::path::FillRule, clipped: bool) -> vk::Pipeline {
        let at = usize::from(clipped);
        match rule {
            crate::path::FillRule::NonZero => self.stencils.nonzero[at],
            crate::path::FillRule::EvenOdd => self.stencils.even_odd[at],
        }
    }

    /// The stencil pipeline of strokes expanded on the device, marking only inside the
    /// clip for a clipped layer.
    pub fn stencil_stroke(&self, clipped: bool) -> vk::Pipeline {
        self.stencils.stroke[usize::from(clipped)]
    }

    /// The stroke expansion's compute pipeline, its layout and set layout.
    pub(super) fn expand(&self) -> GpuResult<&Pipe> {
        if let Some(pipe) = self.expand.get() {
            return Ok(pipe);
        }
        let device = self.ctx.device();
        let mut partial = Partial::default();
        let made = compute_pipe(&self.ctx, &mut partial, &shaders::STROKE_EXPAND_SHAPES_F32);
        // SAFETY: the module is only needed while the pipeline is created; on failure
        // nothing was recorded with any of the objects.
        unsafe {
            match made {
                Ok(pipe) => {
                    for m in partial.modules.drain(..) {
                        device.destroy_shader_module(m, None);
                    }
                    if let Err(twin) = self.expand.set(pipe) {
                        // Another thread made it first: this one was never used.
                        device.destroy_pipeline(twin.pipeline, None);
                        device.destroy_pipeline_layout(twin.layout, None);
                        device.destroy_descriptor_set_layout(twin.set_layout, None);
                    }
                }
                Err(e) => {
                    partial.destroy(device);
                    return Err(e);
                }
            }
        }
        Ok(self.expand.get().expect("set above"))
    }

    /// The cover pipeline of a device stroke, drawing its own triangles again (not its
    /// bounding rectangle, most of which a thin stroke leaves empty): unblended for an
    /// opaque solid paint, else premultiplied; painting only inside the clip for a
    /// clipped layer.
    pub fn cover_stroke(&self, opaque: bool) -> vk::Pipeline {
        self.covers.stroke[usize::from(opaque)]
    }

    /// The cover pipeline: unblended for an opaque solid paint, else premultiplied;
    /// painting only inside the clip for a clipped layer.
    pub fn cover(&self, opaque: bool) -> vk::Pipeline {
        self.covers.rectangle[usize::from(opaque)]
    }

    /// The pipeline of a step that makes a clip, drawn over a rectangle as a cover is.
    pub fn clip(&self, step: ClipStep) -> vk::Pipeline {
        match step {
            ClipStep::Part => self.clip_part,
            ClipStep::First => self.clip_first,
            ClipStep::Within => self.clip_within,
            ClipStep::Clear => self.clip_clear,
        }
    }

    /// The pipeline that composites a group's layer image
    /// ([`super::fill_geometry::LayerDraw::composite`]) over a rectangle: the mean of its
    /// samples times the group's opacity, blended premultiplied; no stencil test. Its
    /// layout is [`FillPipelines::composite_layout`].
    pub fn composite(&self) -> vk::Pipeline {
        self.composite
    }

    /// The mask step's pipeline (`shaders/render_composite.frag` with `MASK`, blended as
    /// `dst × src.alpha`, layout [`FillPipelines::composite_layout`]), in the layer
    /// pipelines only.
    pub(super) fn mask(&self) -> vk::Pipeline {
        self.mask
    }

    /// The layout of every fill pipeline.
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout
    }

    /// The composite's layout: set 0 and the push constants as [`FillPipelines::layout`]'s
    /// (compatible with it, so binding its set 1 leaves set 0 bound), set 1 a layer image
    /// ([`FillPipelines::layer_set_layout`]).
    pub fn composite_layout(&self) -> vk::PipelineLayout {
        self.composite_layout
    }

    /// The layout of the composite's set 1: the layer image (of the pipelines' sample
    /// count), a `SAMPLED_IMAGE` at binding 0, in `SHADER_READ_ONLY_OPTIMAL`.
    pub fn layer_set_layout(&self) -> vk::DescriptorSetLayout {
        self.layer_set_layout
    }

    /// The pipelines that draw into group layers and their render pass (made on first
    /// use): `Unsupported` when the device cannot sample multisampled images of the
    /// colour format.
    pub(super) fn layers(&self) -> Result<&LayerPipelines, RenderError> {
        if let Some(layers) = self.layers.get() {
            return Ok(layers);
        }
        let ctx = &self.ctx;
        let unsupported = |feature: String| RenderError::Unsupported {
            device: ctx.info().name.clone(),
            feature,
        };
        // SAFETY: a plain query on the context's physical device.
        let limits = unsafe {
            ctx.instance()
                .get_physical_device_properties(ctx.physical_device())
        }
        .limits;
        let counts = image_sample_counts(ctx, self.colour_format, MSAA_USAGE)
            & limits.sampled_image_color_sample_counts;
        if !counts.contains(self.samples) {
            return Err(unsupported(format!(
                "sampled {:?} images of {} samples, for the layers of groups with an opacity",
                self.colour_format,
                self.samples.as_raw()
            )));
        }
        let stencil = stencil_format(ctx, self.samples)
            .ok_or_else(|| unsupported("a stencil attachment format".into()))?;
        let device = ctx.device();
        let pass = fill_pass(device, self.samples, self.colour_format, stencil, true)?;
        let target = PassTarget {
            pass,
            subpass: 0,
            samples: self.samples,
            colour_format: self.colour_format,
            layer: true,
        };
        let mut partial = Partial::default();
        let pipes = match build(ctx, target, &mut partial) {
            Ok(pipes) => pipes,
            Err(e) => {
                // SAFETY: nothing was recorded with these objects.
                unsafe {
                    partial.destroy(device);
                    device.destroy_render_pass(pass, None);
                }
                return Err(e.into());
            }
        };
        let made = LayerPipelines {
            pipes: Box::new(pipes),
            pass,
            stencil_format: stencil,
        };
        // Another thread may have made them first: then these were never used and drop.
        let _ = self.layers.set(made);
        Ok(self.layers.get().expect("set above"))
    }

    /// The pipelines of group layers, if [`FillPipelines::layers`] has made them.
    pub(super) fn layers_made(&self) -> Option<&LayerPipelines> {
        self.layers.get()
    }

    /// The colour format of the caller's attachment, and of the layer images.
    pub(super) fn colour_format(&self) -> vk::Format {
        self.colour_format
    }

    /// The layout of set 0, the gradient stops.
    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout
    }

    /// The sample count the pipelines were made for.
    pub fn samples(&self) -> vk::SampleCountFlags {
        self.samples
    }

    /// `maxDrawIndirectCount` of the device.
    pub(super) fn max_draw_indirect_count(&self) -> u32 {
        self.max_draw_indirect_count
    }

    /// The context they belong to.
    pub(super) fn context(&self) -> &Arc<GpuContext> {
        &self.ctx
    }
}

/// The most samples per pixel fills take.
pub const MAX_FILL_SAMPLES: u32 = 16;

/// The highest sample count of `supported`, up to [`MAX_FILL_SAMPLES`] (none when it
/// holds none).
///
/// ```
/// use curvetess::ash::vk::SampleCountFlags as S;
/// use curvetess::render::fill::highest_sample_count;
/// assert_eq!(highest_sample_count(S::TYPE_1 | S::TYPE_4 | S::TYPE_8), Some(S::TYPE_8));
/// assert_eq!(highest_sample_count(S::TYPE_32 | S::TYPE_16 | S::TYPE_1), Some(S::TYPE_16));
/// assert_eq!(highest_sample_count(S::TYPE_32 | S::TYPE_64), None);
/// ```
pub fn highest_sample_count(supported: vk::SampleCountFlags) -> Option<vk::SampleCountFlags> {
    [16, 8, 4, 2, 1]
        .into_iter()
        .filter(|&n| n <= MAX_FILL_SAMPLES)
        .map(vk::SampleCountFlags::from_raw)
        .find(|&count| supported.contains(count))
}

/// The subpass fill pipelines are made for.
#[derive(Clone, Copy)]
struct PassTarget {
    pass: vk::RenderPass,
    subpass: u32,
    samples: vk::SampleCountFlags,
    colour_format: vk::Format,
    /// The layer pass of groups, which takes the mask step too.
    layer: bool,
}

fn build(
    ctx: &Arc<GpuContext>,
    target: PassTarget,
    partial: &mut Partial,
) -> GpuResult<FillPipelines> {
    let PassTarget {
        pass,
        subpass,
        samples,
        colour_format,
        layer,
    } = target;
    let device = ctx.device();
    // The fragment shader's bindings and push constants, reflected; the push constants
    // reach the vertex shaders too.
    let (set_layout, layout) = layouts(
        device,
        partial,
        &shaders::RENDER_FILL_FRAG,
        vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
    )?;
    let fill_vert = partial.module(device, &shaders::RENDER_FILL_VERT)?;
    let cover_vert = partial.module(device, &shaders::RENDER_COVER_VERT)?;
    let frag = partial.module(device, &shaders::RENDER_FILL_FRAG)?;
    let stroke_vert = partial.module(device, &shaders::RENDER_SHAPE_STROKE_VERT)?;
    let (layer_set_layout, composite_layout) = composite_layouts(device, partial, set_layout)?;
    let composite_info = if samples == vk::SampleCountFlags::TYPE_1 {
        &shaders::RENDER_COMPOSITE_SINGLE_FRAG
    } else {
        &shaders::RENDER_COMPOSITE_FRAG
    };
    let composite_frag = partial.module(device, composite_info)?;
    let mask_info = if samples == vk::SampleCountFlags::TYPE_1 {
        &shaders::RENDER_MASK_SINGLE_FRAG
    } else {
        &shaders::RENDER_MASK_FRAG
    };
    let mask_frag = if layer {
        partial.module(device, mask_info)?
    } else {
        vk::ShaderModule::null()
    };

    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: VERTEX_STRIDE as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attributes = [vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32_SFLOAT,
        offset: 0,
    }];
    // The stencil's bits (`STENCIL_COUNT`, `STENCIL_UNION`, `STENCIL_CLIP`): a layer's
    // coverage count in the low six, the union of a clip's parts while it is made, and
    // the clip a row of clipped layers is painted in.
    let op = |compare_op: vk::CompareOp,
              compare_mask: u32,
              reference: u32,
              [pass_op, fail_op]: [vk::StencilOp; 2],
              write_mask: u32| vk::StencilOpState {
        fail_op,
        pass_op,
        depth_fail_op: vk::StencilOp::KEEP,
        compare_op,
        compare_mask,
        write_mask,
        reference,
    };
    let stencil_state = |front: vk::StencilOpState, back: vk::StencilOpState| {
        vk::PipelineDepthStencilStateCreateInfo::default()
            .stencil_test_enable(true)
            .front(front)
            .back(back)
    };
    let (always, keep) = (vk::CompareOp::ALWAYS, vk::StencilOp::KEEP);
    let both = |op: vk::StencilOp| [op, op];
    // A clipped layer counts only inside the clip (`STENCIL_CLIP` set), so its count is 0
    // everywhere else and its cover is an unclipped layer's.
    let into_count = |clipped: bool, pass, write_mask, value: u32| {
        if clipped {
            let test = vk::CompareOp::EQUAL;
            op(
                test,
                STENCIL_CLIP,
                STENCIL_CLIP | value,
                [pass, keep],
                write_mask,
            )
        } else {
            op(always, 0xff, value, [pass, keep], write_mask)
        }
    };
    // Windings counted modulo 64 in the count's bits: the write mask keeps a carry or a
    // borrow out of the clip's bits.
    let nonzero = |clipped| {
        stencil_state(
            into_count(clipped, vk::StencilOp::INCREMENT_AND_WRAP, STENCIL_COUNT, 0),
            into_count(clipped, vk::StencilOp::DECREMENT_AND_WRAP, STENCIL_COUNT, 0),
        )
    };
    let even_odd = |clipped| {
        let invert = into_count(clipped, vk::StencilOp::INVERT, 0x01, 0);
        stencil_state(invert, invert)
    };
    // Stroke triangles: any number of them over a sample leaves its count 1.
    let mark = |clipped| {
        let mark = into_count(clipped, vk::StencilOp::REPLACE, STENCIL_COUNT, 1);
        stencil_state(mark, mark)
    };
    // Where the count is not 0: paint, and reset it for the next layer.
    let zero = vk::StencilOp::ZERO;
    let cover_test = op(
        vk::CompareOp::NOT_EQUAL,
        STENCIL_COUNT,
        0,
        [zero, keep],
        STENCIL_COUNT,
    );
    // No fragment shader: the stencil passes write no colour, and a fragment shader
    // would evaluate the paint for nothing at every covered sample.
    let stencil_desc = |stencil| GraphicsDesc {
        vertex: fill_vert,
        vertex_entry: shaders::RENDER_FILL_VERT.entry_point,
        fragment: vk::ShaderModule::null(),
        fragment_entry: shaders::RENDER_FILL_FRAG.entry_point,
        layout,
        bindings: &bindings,
        attributes: &attributes,
        topology: vk::PrimitiveTopology::TRIANGLE_FAN,
        restart: false,
        blend: Blend::NoColour,
        stencil: Some(stencil),
    };
    let mut make = |desc: GraphicsDesc| -> GpuResult<vk::Pipeline> {
        let p = graphics_in(device, ctx.pipeline_cache(), pass, subpass, samples, desc)?;
        partial.pipelines.push(p);
        Ok(p)
    };
    let stroke_bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: std::mem::size_of::<DrawVertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let stroke_attributes = [vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32_SFLOAT,
        offset: std::mem::offset_of!(DrawVertex, ndc) as u32,
    }];
    // Indexed by `clipped`.
    let mut stencils = Stencils::default();
    for (at, clipped) in [false, true].into_iter().enumerate() {
        stencils.nonzero[at] = make(stencil_desc(nonzero(clipped)))?;
        stencils.even_odd[at] = make(stencil_desc(even_odd(clipped)))?;
        stencils.stroke[at] = make(GraphicsDesc {
            vertex: stroke_vert,
            vertex_entry: shaders::RENDER_SHAPE_STROKE_VERT.entry_point,
            bindings: &stroke_bindings,
            attributes: &stroke_attributes,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            ..stencil_desc(mark(clipped))
        })?;
    }
    let cover_desc = |blend| GraphicsDesc {
        vertex: cover_vert,
        vertex_entry: shaders::RENDER_COVER_VERT.entry_point,
        fragment: frag,
        fragment_entry: shaders::RENDER_FILL_FRAG.entry_point,
        layout,
        bindings: &[],
        attributes: &[],
        topology: vk::PrimitiveTopology::TRIANGLE_STRIP,
        restart: false,
        blend,
        stencil: Some(stencil_state(cover_test, cover_test)),
    };
    let cover_stroke_desc = |blend| GraphicsDesc {
        vertex: stroke_vert,
        vertex_entry: shaders::RENDER_SHAPE_STROKE_VERT.entry_point,
        bindings: &stroke_bindings,
        attributes: &stroke_attributes,
        topology: vk::PrimitiveTopology::TRIANGLE_LIST,
        ..cover_desc(blend)
    };
    // Indexed by `opaque`.
    let mut covers = Covers::default();
    for (at, blend) in [Blend::Premultiplied, Blend::Opaque]
        .into_iter()
        .enumerate()
    {
        covers.rectangle[at] = make(cover_desc(blend))?;
        covers.stroke[at] = make(cover_stroke_desc(blend))?;
    }
    // The steps that make a clip, each over a rectangle, writing no colour. (A
    // replacing op writes the reference, under the write mask.)
    let clip_desc = |test: vk::StencilOpState| GraphicsDesc {
        fragment: vk::ShaderModule::null(),
        stencil: Some(stencil_state(test, test)),
        ..cover_desc(Blend::NoColour)
    };
    let replace = vk::StencilOp::REPLACE;
    let marks = STENCIL_UNION | STENCIL_CLIP;
    // A part: where its count is not 0, the union's bit set and the count reset.
    let clip_part = make(clip_desc(op(
        vk::CompareOp::NOT_EQUAL,
        STENCIL_COUNT,
        STENCIL_UNION,
        [replace, keep],
        STENCIL_COUNT | STENCIL_UNION,
    )))?;
    // The first level: the clip's bit where the union's is (`0 ≠ union`), else cleared;
    // the union's cleared.
    let clip_first = make(clip_desc(op(
        vk::CompareOp::NOT_EQUAL,
        STENCIL_UNION,
        STENCIL_CLIP,
        [replace, zero],
        marks,
    )))?;
    // Each further level: the clip's bit where both are (`clip < clip | union`), else
    // cleared; the union's cleared.
    let clip_within = make(clip_desc(op(
        vk::CompareOp::LESS,
        marks,
        STENCIL_CLIP,
        [replace, zero],
        marks,
    )))?;
    // After the row: both cleared.
    let clip_clear = make(clip_desc(op(always, 0xff, 0, both(zero), marks)))?;
    // Over the group's region, whatever the stencil holds (the layer holds the group's
    // clips and coverage).
    let composite = make(GraphicsDesc {
        fragment: composite_frag,
        fragment_entry: composite_info.entry_point,
        layout: composite_layout,
        stencil: Some(vk::PipelineDepthStencilStateCreateInfo::default()),
        ..cover_desc(Blend::Premultiplied)
    })?;
    let mask = if layer {
        make(GraphicsDesc {
            fragment: mask_frag,
            fragment_entry: mask_info.entry_point,
            layout: composite_layout,
            stencil: Some(vk::PipelineDepthStencilStateCreateInfo::default()),
            ..cover_desc(Blend::Mask)
        })?
    } else {
        vk::Pipeline::null()
    };
    Ok(FillPipelines {
        stencils,
        expand: std::sync::OnceLock::new(),
        covers,
        clip_part,
        clip_first,
        clip_within,
        clip_clear,
        composite,
        mask,
        layout,
        set_layout,
        composite_layout,
        layer_set_layout,
        layers: std::sync::OnceLock::new(),
        colour_format,
        samples,
        // SAFETY: a plain query on the context's physical device.
        max_draw_indirect_count: unsafe {
            ctx.instance()
                .get_physical_device_properties(ctx.physical_device())
        }
        .limits
        .max_draw_indirect_count,
        modules: std::mem::take(&mut partial.modules),
        ctx: ctx.clone(),
    })
}

/// The fill pass: colour (`colour_format`) cleared and stored, left in
/// `COLOR_ATTACHMENT_OPTIMAL` for the resolve, or for a group's layer (`layer`) in
/// `SHADER_READ_ONLY_OPTIMAL` for the composite; stencil cleared, not stored.
pub(super) fn fill_pass(
    device: &ash::Device,
    samples: vk::SampleCountFlags,
    colour_format: vk::Format,
    stencil_format: vk::Format,
    layer: bool,
) -> GpuResult<vk::RenderPass> {
    let colour_final = if layer {
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
    } else {
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
    };
    let attachments = [
        vk::AttachmentDescription::default()
            .format(colour_format)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(colour_final),
        vk::AttachmentDescription::default()
            .format(stencil_format)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::DONT_CARE)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .stencil_load_op(vk::AttachmentLoadOp::CLEAR)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
    ];
    let colour = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let stencil = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour)
        .depth_stencil_attachment(&stencil)];
    // The previous frame's resolve (a compute read of the colour) and its stencil tests
    // come before this pass's clears and writes.
    let mut dependencies = vec![vk::SubpassDependency {
        src_subpass: vk::SUBPASS_EXTERNAL,
        dst_subpass: 0,
        src_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
            | vk::PipelineStageFlags::COMPUTE_SHADER
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
        dst_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
            | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS,
        src_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dst_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_READ
            | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dependency_flags: vk::DependencyFlags::empty(),
    }];
    if layer {
        // A layer's colour writes come before the composite's reads of it (in the
        // picture's pass or in the layer of the group around it).
        dependencies.push(vk::SubpassDependency {
            src_subpass: 0,
            dst_subpass: vk::SUBPASS_EXTERNAL,
            src_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            dst_stage_mask: vk::PipelineStageFlags::FRAGMENT_SHADER,
            src_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            dst_access_mask: vk::AccessFlags::SHADER_READ,
            dependency_flags: vk::DependencyFlags::empty(),
        });
    }
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: valid create info; destroyed with the pipelines.
    unsafe { device.create_render_pass(&info, None) }.map_err(vk_error("vkCreateRenderPass"))
}

/// The composite's set 1 layout (the bindings of `shaders/render_composite.frag`'s set 1,
/// reflected) and its pipeline layout: `stops` as set 0, and the fill pipelines' push
/// constants.
fn composite_layouts(
    device: &ash::Device,
    partial: &mut Partial,
    stops: vk::DescriptorSetLayout,
) -> GpuResult<(vk::DescriptorSetLayout, vk::PipelineLayout)> {
    let info = &shaders::RENDER_COMPOSITE_FRAG;
    let bindings: Vec<vk::DescriptorSetLayoutBinding> = info
        .bindings
        .iter()
        .filter(|b| b.set == 1)
        .map(|b| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b.binding)
                .descriptor_type(crate::gpu::pipelines::descriptor_type(b.kind))
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        })
        .collect();
    let set_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: valid create info; destroyed with the pipelines (or by `partial`).
    let layer_set = unsafe { device.create_descriptor_set_layout(&set_info, None) }
        .map_err(vk_error("vkCreateDescriptorSetLayout"))?;
    partial.set_layouts.push(layer_set);
    let ranges = [vk::PushConstantRange {
        stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        offset: 0,
        size: shaders::RENDER_FILL_FRAG.push_constant_size,
    }];
    let sets = [stops, layer_set];
    let layout_info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(&sets)
        .push_constant_ranges(&ranges);
    // SAFETY: valid create info; destroyed with the pipelines (or by `partial`).
    let layout = unsafe { device.create_pipeline_layout(&layout_info, None) }
        .map_err(vk_error("vkCreatePipelineLayout"))?;
    partial.layouts.push(layout);
    Ok((layer_set, layout))
}
