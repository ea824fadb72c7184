//! Headless rendering of tessellated curves to PNG, on any Vulkan device (lavapipe in
//! CI), and the proof that the tessellator's embedding API is enough for a renderer: the
//! [`Renderer`] owns its command buffer, render passes, pipelines and images on the
//! context's device and queue, records the tessellation with
//! [`crate::gpu::Tessellator::record`], adds
//! [`crate::gpu::tessellator::VERTEX_INPUT_BARRIER`] and draws the job's positions buffer
//! directly — no CPU round trip.
//!
//! - Thick strokes: `shaders/stroke_expand.comp` expands each polyline into triangles of a
//!   width in pixels, with round or miter joins and round or butt caps
//!   (the `frame` module describes the chunked, bounded-memory layout); the join asked for
//!   goes at the curve's corners, smooth parts get round joins, caps are square to the
//!   end tangents, closed curves are joined ([`outline`]), and blended strokes paint each
//!   sample once per curve (a depth attachment, see `pipelines`).
//! - Hairlines (`stroke = 0`): the positions buffer bound as the vertex buffer of a line
//!   strip pipeline (`shaders/render_hairline.vert`).
//! - Target: RGBA8 sRGB, 4× multisampled (with a depth attachment), resolved by `shaders/resolve.comp` straight
//!   into a host-visible buffer ([`resolve`]), written as PNG with the `image` crate.
//! - Framing: 2D scenes fitted at equal scale, or a [`ViewRect`] mapped exactly; 3D scenes
//!   through a perspective [`Camera`].
//! - Overlay ([`overlay`]): control polygons and points, B-spline knots, Hermite tangents,
//!   convex hulls, as in the figures of the lecture notes.
//!
//! ```no_run
//! use curvetess::render::{Renderer, RenderOptions};
//! use curvetess::gpu::{GpuContext, ContextOptions};
//! let ctx = std::sync::Arc::new(GpuContext::new(&ContextOptions::default())?);
//! let mut renderer = Renderer::new(ctx)?;
//! let scene = curvetess::Scene::default_scene();
//! let image = renderer.render(&scene.curve_list(), &RenderOptions { show_control: true, ..Default::default() })?;
//! image.save_png(std::path::Path::new("out/default.png"))?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod check;
mod chunks;
pub mod fill;
mod fill_draws;
mod fill_frame;
pub mod fill_geometry;
mod fill_paint;
mod frame;
pub mod framing;
mod group_layers;
mod image;
pub mod interface;
pub mod options;
pub mod outline;
pub mod overlay;
mod pipelines;
mod plan;
mod record;
pub mod resolve;
mod resources;
pub mod sampling;
mod scene;
pub mod shape_strokes;
mod stroke_dispatch;
pub mod stroke_expand;
mod target;

pub use fill::FillOptions;
pub use frame::Renderer;
pub use framing::{Aabb, Projection};
pub use image::{FrameStats, FrameTimings, RenderedImage};
pub use options::{
    Camera, Cap, CurveStyle, DEFAULT_TOLERANCE_PX, Join, PALETTE, RenderError, RenderOptions,
    ResolvedStyle, Rgba, Sampling, ViewRect,
};
pub use plan::ARENA_MAX_BYTES;
pub use scene::{image_projection, scene_camera};
