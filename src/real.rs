//! The two precisions the kernels are compiled in: [`Precision`] names one, [`Real`] is
//! its arithmetic on the host (the kernels' CPU counterparts, packing).

use bytemuck::Pod;
use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Sub};

/// f32 or f64: the arithmetic of one kernel variant and of its CPU counterpart.
pub trait Real:
    Pod
    + Send
    + Sync
    + Debug
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// Name of the kernel variant suffix (`f32`, `f64`).
    const NAME: &'static str;
    /// Rounds from f64.
    fn from_f64(v: f64) -> Self;
    /// Widens to f64.
    fn to_f64(self) -> f64;
    /// Converts a sample index or count as the shader does (`REAL(i)`).
    fn from_u32(v: u32) -> Self;
    /// Not NaN or infinite.
    fn is_finite(self) -> bool;
    /// Square root (correctly rounded, as GLSL's `sqrt` is within the Vulkan precision).
    fn sqrt(self) -> Self;
    /// Unit roundoff 2^-24 or 2^-53, for error bounds.
    const UNIT_ROUNDOFF: f64;
    /// The smallest positive normal value.
    const MIN_POSITIVE: Self;
    /// The largest finite value.
    const MAX: Self;
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    const UNIT_ROUNDOFF: f64 = 5.960_464_477_539_063e-8;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;
    const MAX: Self = f32::MAX;
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn from_u32(v: u32) -> Self {
        v as f32
    }
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    const UNIT_ROUNDOFF: f64 = 1.110_223_024_625_156_5e-16;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;
    const MAX: Self = f64::MAX;
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn from_u32(v: u32) -> Self {
        v as f64
    }
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// The floating-point type of the reals in a module's buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// `float` (no define).
    F32,
    /// `double` (compiled with `CURVETESS_F64`; needs `shaderFloat64`).
    F64,
}

impl Precision {
    /// Its name on the command line and in Python: `f32`, `f64`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }

    /// Bytes of one real.
    pub fn bytes(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }
}
