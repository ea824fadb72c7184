//! Vulkan compute backend: Vulkan code only.
//!
//! Data flows one way: validated curves → [`crate::packing::batch::pack`] (flat arrays, one
//! record per curve, grouped by kernel and degree; device-neutral) →
//! [`tessellator::Tessellator::prepare`] (upload, output buffers, dispatches) → `record`
//! into a caller's command buffer or `submit` on curvetess's queue → vertex buffers, or read
//! back to the host. Every kernel has a CPU counterpart in [`crate::counterparts`] with the
//! same inputs.

pub mod adaptive;
pub mod context;
pub mod device;
pub mod error;
pub mod job;
pub mod memory;
pub mod pipeline_cache;
pub mod pipelines;
pub mod shaders;
pub mod tessellator;

pub use context::{ContextOptions, GpuContext};
pub use device::{DeviceInfo, IndirectDrawFeatures, list_devices};
pub use error::{Error, GpuError};
pub use job::Job;
pub use tessellator::{TessellateOptions, Tessellator};
