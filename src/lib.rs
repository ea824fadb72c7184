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
pub mod error;
pub mod gpu;
pub mod model;
pub mod output;
pub mod packing;
pub mod parallel;
pub mod real;
pub mod render;
pub mod scene;
pub mod shader_constants;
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
pub use model::{Curve, CurveSpec};
pub use scene::{Scene, SceneError};
