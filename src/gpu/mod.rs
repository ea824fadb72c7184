//! Vulkan compute backend.
//!
//! Data flows one way: validated curves → [`batch::pack`] (flat arrays, one record per
//! curve, grouped by kernel and degree) → [`tessellator::Tessellator::prepare`] (upload,
//! output buffers, dispatches) → `record` into a caller's command buffer or `submit` on
//! curvetess's queue → vertex buffers, or read back to the host. Every kernel has a CPU
//! counterpart in [`kernels`] with the same inputs.

pub mod adaptive;
pub mod batch;
pub mod context;
pub mod error;
pub mod interface;
pub mod kernels;
pub mod memory;
pub mod pipelines;
pub mod real;
pub mod shaders;
pub mod tessellator;

pub use context::{ContextOptions, DeviceInfo, GpuContext, IndirectDrawFeatures};
pub use error::GpuError;
pub use tessellator::{Job, TessellateOptions, Tessellator};
