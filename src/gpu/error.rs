//! GPU errors. [`GpuError`] is the device's alone: every `vk::Result` goes through
//! [`vk_error`], which names the call that failed and maps the codes a caller can act on
//! to their own variants. [`enum@Error`], what the [`super::Tessellator`]'s calls return, adds
//! the refusals of the input (packing, adaptive) to it.

use crate::adaptive::AdaptiveError;
use crate::packing::PackingError;
use crate::packing::batch::PackError;
use ash::vk;
use thiserror::Error;

/// Why GPU work failed.
#[derive(Debug, Error)]
pub enum GpuError {
    /// The Vulkan loader (libvulkan.so.1) could not be loaded.
    #[error("cannot load the Vulkan loader: {0} (install libvulkan1 and mesa-vulkan-drivers)")]
    Loader(String),
    /// No physical device offers a compute queue.
    #[error("no Vulkan device with a compute queue (install mesa-vulkan-drivers for lavapipe)")]
    NoDevice,
    /// The device selection (CURVETESS_DEVICE or --device) matches no device.
    #[error("no Vulkan device matches `{selection}`; devices: {available}")]
    DeviceNotFound {
        /// The selection: a device index or part of a device name.
        selection: String,
        /// The devices there are, as `index: name` separated by commas.
        available: String,
    },
    /// A feature the request needs is missing (e.g. shaderFloat64 for f64 kernels).
    #[error("the device {device} lacks {feature}")]
    Unsupported {
        /// The device's name (or "the Vulkan loader").
        device: String,
        /// The missing feature.
        feature: &'static str,
    },
    /// Host memory ran out.
    #[error("{call}: out of host memory")]
    OutOfHostMemory {
        /// The call that failed.
        call: &'static str,
    },
    /// Device memory ran out.
    #[error("{call}: out of device memory")]
    OutOfDeviceMemory {
        /// The call that failed.
        call: &'static str,
    },
    /// The device was lost (driver crash, reset, timeout).
    #[error("{call}: the device was lost")]
    DeviceLost {
        /// The call that failed.
        call: &'static str,
    },
    /// Any other Vulkan error code.
    #[error("{call} failed: {result:?}")]
    Vulkan {
        /// The call that failed.
        call: &'static str,
        /// The error code it returned.
        result: vk::Result,
    },
    /// Memory allocation through gpu-allocator failed.
    #[error("allocating {what}: {source}")]
    Allocation {
        /// What the memory was for (or "the allocator" when creating it failed).
        what: &'static str,
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },
    /// A call that does not fit the job it is made on (a host-side condition, no Vulkan
    /// call failed).
    #[error("{call}: {why}")]
    Misuse {
        /// The call.
        call: &'static str,
        /// What does not fit.
        why: &'static str,
    },
    /// Memory the host must write or read is not mapped.
    #[error("{what}: the allocator gave memory the host cannot map")]
    NotMapped {
        /// The buffer.
        what: &'static str,
    },
    /// The validation layer reported errors or warnings (when validation is enabled).
    #[error("Vulkan validation reported {} message(s); first: {}", .0.len(), .0.first().map(String::as_str).unwrap_or(""))]
    Validation(Vec<String>),
}

/// Maps the result of the Vulkan call `call`. Handled codes: `ERROR_OUT_OF_HOST_MEMORY`,
/// `ERROR_OUT_OF_DEVICE_MEMORY`, `ERROR_DEVICE_LOST`; every other code becomes
/// [`GpuError::Vulkan`] with the call's name.
pub fn vk_error(call: &'static str) -> impl Fn(vk::Result) -> GpuError {
    move |result| match result {
        vk::Result::ERROR_OUT_OF_HOST_MEMORY => GpuError::OutOfHostMemory { call },
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => GpuError::OutOfDeviceMemory { call },
        vk::Result::ERROR_DEVICE_LOST => GpuError::DeviceLost { call },
        result => GpuError::Vulkan { call, result },
    }
}

/// Shorthand for results of GPU operations.
pub type GpuResult<T> = std::result::Result<T, GpuError>;

/// Why a tessellation on the GPU failed: the input cannot be packed for the kernels, an
/// adaptive request they cannot satisfy, or the device.
#[derive(Debug, Error)]
pub enum Error {
    /// The batch cannot be packed for the kernels.
    #[error(transparent)]
    Pack(#[from] PackError),
    /// An adaptive request the kernels cannot satisfy (tolerance, size).
    #[error(transparent)]
    Adaptive(#[from] AdaptiveError),
    /// The device failed.
    #[error(transparent)]
    Device(#[from] GpuError),
}

impl From<PackingError> for Error {
    fn from(e: PackingError) -> Self {
        match e {
            PackingError::Pack(p) => Error::Pack(p),
            PackingError::Adaptive(a) => Error::Adaptive(a),
        }
    }
}

impl Error {
    /// The error with the curve index of a packing refusal moved by `offset` (for a job of
    /// the curves from `offset` on).
    pub fn with_curve_offset(self, offset: usize) -> Self {
        match self {
            Error::Pack(p) => Error::Pack(p.with_curve_offset(offset)),
            Error::Adaptive(a) => Error::Adaptive(a.with_curve_offset(offset)),
            e => e,
        }
    }
}

/// Shorthand for the results of the Tessellator's calls.
pub type Result<T> = std::result::Result<T, Error>;
