//! Uniform tessellation on the CPU reference: `N` samples per curve at
//! `t_i = a + (b − a)·i/(N − 1)` on the curve's domain `[a, b]` (the last exactly `b`).
//!
//! The output is flat, as the GPU's will be: all vertices of all curves in one array, with
//! each curve's first vertex and count. Every vertex records the parameter it was
//! evaluated at.

use crate::model::Curve;
use glam::DVec3;
use thiserror::Error;

/// Default budget for the output of one tessellation in memory (4 GiB).
pub const DEFAULT_MAX_OUTPUT_BYTES: u64 = 4 << 30;

/// What to compute.
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// Sample count per curve, one entry per curve, each ≥ 2.
    pub samples: Vec<u32>,
    /// 0: positions only; 1: and first derivatives; 2: and second derivatives.
    pub derivatives: u8,
    /// Refuse tessellations whose output would need more bytes than this (checked before
    /// anything is allocated). Default [`DEFAULT_MAX_OUTPUT_BYTES`].
    pub max_output_bytes: u64,
}

impl Default for Request {
    fn default() -> Self {
        Self {
            samples: Vec::new(),
            derivatives: 0,
            max_output_bytes: DEFAULT_MAX_OUTPUT_BYTES,
        }
    }
}

/// The vertices of a tessellation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tessellation {
    /// Dimension (2 or 3) of each curve; 2D vertices have `z = 0`.
    pub dims: Vec<u8>,
    /// Index of each curve's first vertex.
    pub first: Vec<usize>,
    /// Number of vertices of each curve.
    pub count: Vec<usize>,
    /// The parameter of every vertex.
    pub params: Vec<f64>,
    /// Positions.
    pub points: Vec<DVec3>,
    /// First derivatives (empty unless requested).
    pub d1: Vec<DVec3>,
    /// Second derivatives (empty unless requested).
    pub d2: Vec<DVec3>,
}

impl Tessellation {
    /// Appends `other`'s curves after this one's (moving it, when this one is empty, so
    /// that a single part is never held twice).
    pub fn append(&mut self, other: Tessellation) {
        // An empty result without reserved room takes `other` whole, without a copy.
        if self.first.is_empty() && self.params.capacity() == 0 {
            *self = other;
            return;
        }
        let base = self.params.len();
        self.dims.extend(other.dims);
        self.first.extend(other.first.into_iter().map(|f| f + base));
        self.count.extend(other.count);
        self.params.extend(other.params);
        self.points.extend(other.points);
        self.d1.extend(other.d1);
        self.d2.extend(other.d2);
    }

    /// Reserves room for `curves` more curves and `vertices` more vertices with
    /// `derivatives` orders of derivatives (0 to 2), or fails without aborting when the
    /// allocator cannot give it.
    pub fn try_reserve(
        &mut self,
        curves: usize,
        vertices: usize,
        derivatives: u8,
    ) -> Result<(), std::collections::TryReserveError> {
        self.dims.try_reserve_exact(curves)?;
        self.first.try_reserve_exact(curves)?;
        self.count.try_reserve_exact(curves)?;
        self.params.try_reserve_exact(vertices)?;
        self.points.try_reserve_exact(vertices)?;
        if derivatives >= 1 {
            self.d1.try_reserve_exact(vertices)?;
        }
        if derivatives >= 2 {
            self.d2.try_reserve_exact(vertices)?;
        }
        Ok(())
    }

    /// The vertex range of curve `i`.
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.first[i]..self.first[i] + self.count[i]
    }
}

/// Sample counts that do not fit the curves they are for: the one check every backend
/// (the reference, the packers, the GPU) makes of a uniform request.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SampleError {
    /// The sample list does not match the curves.
    #[error("{samples} sample counts given for {curves} curves")]
    CountMismatch {
        /// The number of curves.
        curves: usize,
        /// The number of sample counts given.
        samples: usize,
    },
    /// A sample count below 2.
    #[error("curves[{curve}]: samples = {samples} is below 2")]
    TooFew {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// Its sample count.
        samples: u32,
    },
}

impl SampleError {
    /// The error with its curve index moved by `offset` (for a batch that starts at curve
    /// `offset` of a larger one).
    pub fn with_curve_offset(mut self, offset: usize) -> Self {
        if let SampleError::TooFew { curve, .. } = &mut self {
            *curve += offset;
        }
        self
    }
}

/// Checks that `samples` holds one count of at least 2 for each of `curves` curves.
///
/// ```
/// use curvetess::tessellate::{SampleError, check_samples};
/// assert_eq!(check_samples(2, &[4, 4]), Ok(()));
/// assert_eq!(check_samples(2, &[4, 1]), Err(SampleError::TooFew { curve: 1, samples: 1 }));
/// ```
pub fn check_samples(curves: usize, samples: &[u32]) -> Result<(), SampleError> {
    if samples.len() != curves {
        return Err(SampleError::CountMismatch {
            curves,
            samples: samples.len(),
        });
    }
    match samples.iter().position(|&n| n < 2) {
        Some(curve) => Err(SampleError::TooFew {
            curve,
            samples: samples[curve],
        }),
        None => Ok(()),
    }
}

/// Why a tessellation was refused.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum TessellateError {
    /// Sample counts that do not fit the curves.
    #[error(transparent)]
    Samples(#[from] SampleError),
    /// Derivative order above 2.
    #[error("derivatives = {0}: only 0, 1 or 2 are supported")]
    BadDerivatives(u8),
    /// The output would not fit the budget.
    #[error(
        "the output would be {vertices} vertices ({bytes} bytes), more than the limit of {limit} bytes"
    )]
    OutputTooLarge {
        /// The total vertex count of the request.
        vertices: u64,
        /// The bytes those vertices would take in memory (saturating at `u64::MAX`).
        bytes: u64,
        /// The request's byte budget (`max_output_bytes`).
        limit: u64,
    },
    /// The budget allows the output but the machine cannot give the memory for it.
    #[error("out of memory: {bytes} bytes for {what}")]
    OutOfMemory {
        /// The bytes asked for.
        bytes: u64,
        /// What they were for.
        what: &'static str,
    },
    /// An evaluated value overflowed f64 (inputs near the magnitude limit, or knot spans so
    /// short that derivatives overflow).
    #[error("curves[{curve}]: the {quantity} at t = {} overflowed f64", crate::error::Num(*.t))]
    NonFinite {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The parameter at which it overflowed.
        t: f64,
        /// "point", "first derivative" or "second derivative".
        quantity: &'static str,
    },
}

/// Bytes held in memory per vertex: the parameter plus one `DVec3` per stored quantity.
pub fn bytes_per_vertex(derivatives: u8) -> u64 {
    8 + 24 * (1 + derivatives as u64)
}

/// The uniform parameters of `n ≥ 2` samples on `[a, b]`.
pub fn uniform_param(a: f64, b: f64, i: usize, n: usize) -> f64 {
    if i + 1 == n {
        b
    } else {
        a + (b - a) * (i as f64 / (n - 1) as f64)
    }
}

/// Checks a request against the curves and the byte budget; returns the total vertex count.
pub fn check_request(curves: &[Curve], request: &Request) -> Result<usize, TessellateError> {
    check_samples(curves.len(), &request.samples)?;
    if request.derivatives > 2 {
        return Err(TessellateError::BadDerivatives(request.derivatives));
    }
    let vertices: u64 = request.samples.iter().map(|&s| s as u64).sum();
    let bytes = vertices.saturating_mul(bytes_per_vertex(request.derivatives));
    if bytes > request.max_output_bytes {
        return Err(TessellateError::OutputTooLarge {
            vertices,
            bytes,
            limit: request.max_output_bytes,
        });
    }
    usize::try_from(vertices).map_err(|_| TessellateError::OutputTooLarge {
        vertices,
        bytes,
        limit: request.max_output_bytes,
    })
}

/// An empty vector with room for `n` elements, or [`TessellateError::OutOfMemory`] where
/// the allocator cannot give it (an allocation the budget allows may still be more than
/// the machine has).
pub fn reserve<T>(n: usize, what: &'static str) -> Result<Vec<T>, TessellateError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| TessellateError::OutOfMemory {
            bytes: (n as u64).saturating_mul(std::mem::size_of::<T>() as u64),
            what,
        })?;
    Ok(v)
}

/// Tessellates every curve uniformly with the f64 reference.
pub fn tessellate(curves: &[Curve], request: &Request) -> Result<Tessellation, TessellateError> {
    let total = check_request(curves, request)?;
    let with_d1 = request.derivatives >= 1;
    let with_d2 = request.derivatives >= 2;
    let mut out = Tessellation {
        dims: reserve(curves.len(), "curve dimensions")?,
        first: reserve(curves.len(), "curve ranges")?,
        count: reserve(curves.len(), "curve ranges")?,
        params: reserve(total, "parameters")?,
        points: reserve(total, "points")?,
        d1: reserve(if with_d1 { total } else { 0 }, "first derivatives")?,
        d2: reserve(if with_d2 { total } else { 0 }, "second derivatives")?,
    };
    for (ci, (curve, &n)) in curves.iter().zip(&request.samples).enumerate() {
        let n = n as usize;
        let (a, b) = curve.domain();
        out.dims.push(curve.dim() as u8);
        out.first.push(out.params.len());
        out.count.push(n);
        for i in 0..n {
            let t = uniform_param(a, b, i, n);
            let d = curve.eval_derivs(t);
            let overflow = if !d.point.is_finite() {
                Some("point")
            } else if with_d1 && !d.d1.is_finite() {
                Some("first derivative")
            } else if with_d2 && !d.d2.is_finite() {
                Some("second derivative")
            } else {
                None
            };
            if let Some(quantity) = overflow {
                return Err(TessellateError::NonFinite {
                    curve: ci,
                    t,
                    quantity,
                });
            }
            out.params.push(t);
            out.points.push(d.point);
            if with_d1 {
                out.d1.push(d.d1);
            }
            if with_d2 {
                out.d2.push(d.d2);
            }
        }
    }
    Ok(out)
}
