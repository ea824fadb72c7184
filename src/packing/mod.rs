//! The device-neutral layer between the validated model and every backend: the structs the
//! kernels read ([`interface`]), the uniform batch ([`batch`]) and the adaptive batch
//! ([`adaptive`]), each packed in the kernels' precision ([`crate::real`]). The kernels'
//! CPU counterparts ([`crate::counterparts`]), cpu-parallel ([`crate::parallel`]) and the
//! Vulkan backend ([`crate::gpu`]) all start from these; nothing here knows a device.

pub mod adaptive;
pub mod batch;
pub mod dispatch;
pub mod fill;
pub mod interface;
pub mod layout;
pub mod range;

use crate::adaptive::AdaptiveError;
use batch::PackError;
use thiserror::Error;

/// Why a batch cannot be packed: a curve the kernels cannot take in this precision
/// ([`PackError`]) or an adaptive request they cannot satisfy ([`AdaptiveError`]).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PackingError {
    /// A curve the kernels cannot take.
    #[error(transparent)]
    Pack(#[from] PackError),
    /// An adaptive request the kernels cannot satisfy.
    #[error(transparent)]
    Adaptive(#[from] AdaptiveError),
}
