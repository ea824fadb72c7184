//! curvetess: tessellation of Bézier, rational Bézier, B-spline, NURBS, Hermite,
//! Catmull–Rom, polynomial and Lagrange curves, with an f64 CPU reference that checks
//! every other backend.
//!
//! Data flows one way: scene or API input ([`CurveSpec`]) → validated model ([`Curve`],
//! rules in [`validate`]) → tessellation ([`tessellate`]) → output files ([`output`]).
//!
//! ```
//! use curvetess::{Curve, tessellate::{tessellate, Request}};
//! let c = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]]).unwrap();
//! let out = tessellate(&[c], &Request { samples: vec![3], derivatives: 1, ..Default::default() }).unwrap();
//! assert_eq!(out.params, vec![0.0, 0.5, 1.0]);
//! assert_eq!(out.points[1].y, 1.0);
//! ```

pub mod adaptive;
#[cfg(feature = "bench")]
pub mod bench;
pub mod counterparts;
pub mod cpu;
pub mod engine;
pub mod error;
#[cfg(feature = "fonts")]
pub mod font;
pub mod gpu;
pub mod interop;
pub mod model;
pub mod output;
pub mod packing;
pub mod parallel;
pub mod path;
pub mod real;
pub mod render;
pub mod scene;
pub mod shader_constants;
#[cfg(feature = "svg")]
pub mod svg;
pub mod tessellate;
pub mod validate;

/// Uniform numbers in [0, 1) from a seeded LCG, for the unit tests' random cases.
#[cfg(test)]
pub(crate) fn test_uniforms(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub use error::{CurveError, CurveKind, Field, Loc};

/// The crates whose types appear in curvetess's public signatures, re-exported so that a
/// caller names the very versions curvetess was built with: `ash` (the Vulkan handles of
/// the embedding API), `gpu_allocator` (a borrowed device's allocator) and `glam` (the
/// points and vectors of every result).
///
/// ```
/// let p: curvetess::glam::DVec3 = curvetess::Curve::bezier(vec![vec![0.0, 0.0], vec![2.0, 2.0]])
///     .unwrap()
///     .eval(0.5);
/// assert_eq!(p, curvetess::glam::DVec3::new(1.0, 1.0, 0.0));
/// let _handle: curvetess::ash::vk::Buffer = curvetess::ash::vk::Buffer::null();
/// ```
pub use ash;
pub use glam;
pub use gpu_allocator;

/// Any refusal or failure of curvetess, for callers that handle them in one place (the
/// per-layer errors stay the precise types: [`SceneError`], [`CurveError`],
/// [`tessellate::TessellateError`], [`packing::batch::PackError`],
/// [`adaptive::AdaptiveError`], [`gpu::GpuError`], [`render::RenderError`],
/// [`output::OutputError`], [`engine::EngineError`]; each converts into this one).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene file is malformed or names a bad curve.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A curve's data is invalid.
    #[error(transparent)]
    Curve(#[from] CurveError),
    /// The uniform request (sample counts, derivatives, size) is invalid.
    #[error(transparent)]
    Tessellate(#[from] tessellate::TessellateError),
    /// A curve the kernels cannot take in their precision.
    #[error(transparent)]
    Pack(#[from] packing::batch::PackError),
    /// An adaptive request that cannot be satisfied.
    #[error(transparent)]
    Adaptive(#[from] adaptive::AdaptiveError),
    /// The device failed.
    #[error(transparent)]
    Gpu(#[from] gpu::GpuError),
    /// The picture could not be made.
    #[error(transparent)]
    Render(#[from] render::RenderError),
    /// An output file could not be written.
    #[error(transparent)]
    Output(#[from] output::OutputError),
    /// The backend cannot run the job as asked.
    #[error(transparent)]
    Engine(#[from] engine::EngineError),
}

impl From<gpu::Error> for Error {
    fn from(e: gpu::Error) -> Self {
        match e {
            gpu::Error::Pack(p) => Error::Pack(p),
            gpu::Error::Adaptive(a) => Error::Adaptive(a),
            gpu::Error::Device(d) => Error::Gpu(d),
        }
    }
}

impl From<packing::PackingError> for Error {
    fn from(e: packing::PackingError) -> Self {
        match e {
            packing::PackingError::Pack(p) => Error::Pack(p),
            packing::PackingError::Adaptive(a) => Error::Adaptive(a),
        }
    }
}

impl Error {
    /// Whether the input is at fault (the scene, a curve, the request), not the machine:
    /// the device, memory, or writing the output.
    pub fn is_input(&self) -> bool {
        match self {
            Error::Scene(_) | Error::Curve(_) | Error::Adaptive(_) | Error::Engine(_) => true,
            Error::Tessellate(e) => !matches!(e, tessellate::TessellateError::OutOfMemory { .. }),
            Error::Pack(e) => !matches!(e, packing::batch::PackError::OutOfMemory { .. }),
            Error::Render(e) => e.is_invalid_input(),
            Error::Gpu(_) => false,
            Error::Output(e) => !matches!(e, output::OutputError::Io { .. }),
        }
    }
}
pub use model::{Curve, CurveSpec};

pub use scene::{Scene, SceneError};

#[cfg(test)]
mod error_tests {
    use super::*;

    #[test]
    fn every_layer_converts_and_says_whose_fault_it_is() {
        let pack = packing::batch::PackError::DerivativeOrder { order: 3 };
        let e: Error = gpu::Error::Pack(pack.clone()).into();
        assert!(matches!(&e, Error::Pack(p) if *p == pack) && e.is_input());
        assert_eq!(e.to_string(), pack.to_string());
        let e: Error = gpu::Error::Device(gpu::GpuError::NoDevice).into();
        assert!(matches!(e, Error::Gpu(gpu::GpuError::NoDevice)) && !e.is_input());
        let e: Error =
            packing::PackingError::Adaptive(adaptive::AdaptiveError::BadTolerance(0.0)).into();
        assert!(e.is_input());
        let e: Error = packing::batch::PackError::OutOfMemory { bytes: 1 }.into();
        assert!(!e.is_input());
        let e: Error = render::RenderError::Input("bad".into()).into();
        assert!(e.is_input());
    }
}
