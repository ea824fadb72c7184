//! The benchmark's curves: deterministic (seeded) random curves of each workload.
//!
//! - `cubic-bezier`: cubic Béziers in 3D, control-point coordinates uniform in [-1, 1];
//! - `bezier-degree`: Béziers of one degree (7, 15, 31 by default) in 3D, coordinates as
//!   above;
//! - `rational`: conics (rational quadratic Béziers, weights `1, w, 1`, `w` log-uniform in
//!   [0.1, 10]) in 3D; of another degree, every weight log-uniform in [0.1, 10];
//! - `bspline`: B-splines in 3D with [`BSPLINE_CONTROL_POINTS`] control points (coordinates
//!   uniform in [-1, 1]), degree 3 by default, and clamped non-uniform knots: the interior
//!   knots strictly increasing with random gaps (each between 1/3 and 3 times the average,
//!   so that no two knots coincide in f32);
//! - `nurbs`: the `bspline` curves with weights log-uniform in [0.1, 10];
//! - `mixed`: all kinds in one batch, in turn: cubic Bézier, conic, cubic B-spline, cubic
//!   NURBS, cubic Hermite (2 points), Catmull–Rom (6 points, centripetal), cubic
//!   polynomial, Lagrange (4 nodes);
//! - `adaptive`: cubic Béziers in 2D (what renderers and the peer flatteners take),
//!   coordinates uniform in [-1, 1].

use crate::Curve;
use std::str::FromStr;

/// Control points of a `bspline` or `nurbs` workload curve.
pub const BSPLINE_CONTROL_POINTS: usize = 16;
/// Seed of the workloads unless told otherwise.
pub const DEFAULT_SEED: u64 = 0x00C0_FFEE_2024;
/// Degrees of the `bezier-degree` workload unless one is given.
pub const BEZIER_DEGREES: [u32; 3] = [7, 15, 31];

/// What to tessellate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workload {
    /// Random cubic Béziers in 3D.
    CubicBezier,
    /// Random Béziers of a higher degree in 3D.
    BezierDegree,
    /// Random conics (rational quadratic Béziers) in 3D.
    Rational,
    /// Random clamped non-uniform B-splines in 3D with 16 control points.
    BSpline,
    /// The B-splines with random weights.
    Nurbs,
    /// Every kind in one batch.
    Mixed,
    /// Random cubic Béziers in 2D tessellated adaptively to a tolerance relative to each
    /// curve's size, against the uniform kernel producing the same number of vertices.
    Adaptive,
}

impl Workload {
    /// Every workload, in the order of the command line's help.
    pub const ALL: [Workload; 7] = [
        Workload::CubicBezier,
        Workload::BezierDegree,
        Workload::Rational,
        Workload::BSpline,
        Workload::Nurbs,
        Workload::Mixed,
        Workload::Adaptive,
    ];

    /// The name used on the command line and in the rows.
    pub fn name(self) -> &'static str {
        match self {
            Workload::CubicBezier => "cubic-bezier",
            Workload::BezierDegree => "bezier-degree",
            Workload::Rational => "rational",
            Workload::BSpline => "bspline",
            Workload::Nurbs => "nurbs",
            Workload::Mixed => "mixed",
            Workload::Adaptive => "adaptive",
        }
    }

    /// The degree of the curves unless one is asked for (`mixed`: the highest).
    pub fn default_degree(self) -> u32 {
        match self {
            Workload::BezierDegree => BEZIER_DEGREES[0],
            Workload::Rational => 2,
            _ => 3,
        }
    }

    /// Whether the workload's curves have a control-point count to choose (`--points`).
    pub fn has_points(self) -> bool {
        matches!(self, Workload::BSpline | Workload::Nurbs)
    }

    /// The degrees this workload can be generated in.
    pub fn degrees(self) -> std::ops::RangeInclusive<u32> {
        match self {
            Workload::BezierDegree => 1..=31,
            Workload::Rational => 1..=31,
            Workload::BSpline | Workload::Nurbs => 1..=(BSPLINE_CONTROL_POINTS as u32 - 1),
            Workload::CubicBezier | Workload::Mixed | Workload::Adaptive => 3..=3,
        }
    }
}

impl FromStr for Workload {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Workload::ALL
            .into_iter()
            .find(|w| w.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Workload::ALL.iter().map(|w| w.name()).collect();
                format!(
                    "unknown workload `{s}` (expected one of {})",
                    names.join(", ")
                )
            })
    }
}

/// SplitMix64: small, deterministic, good enough for test geometry.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn point(&mut self, dim: usize) -> Vec<f64> {
        (0..dim).map(|_| self.range(-1.0, 1.0)).collect()
    }

    fn points(&mut self, n: usize, dim: usize) -> Vec<Vec<f64>> {
        (0..n).map(|_| self.point(dim)).collect()
    }

    /// Log-uniform in [0.1, 10].
    fn weight(&mut self) -> f64 {
        10f64.powf(self.range(-1.0, 1.0))
    }
}

/// The clamped knot vector of a B-spline of `degree` with `controls` control points:
/// `degree + 1` zeros, `controls − degree − 1` strictly increasing interior knots with
/// random gaps, `degree + 1` ones.
fn random_clamped_knots(rng: &mut Rng, controls: usize, degree: usize) -> Vec<f64> {
    let interior = controls - degree - 1;
    // interior + 1 gaps, each in [0.5, 1.5): no gap below a third of the average.
    let gaps: Vec<f64> = (0..=interior).map(|_| rng.range(0.5, 1.5)).collect();
    let total: f64 = gaps.iter().sum();
    let mut knots = vec![0.0; degree + 1];
    let mut acc = 0.0;
    for g in &gaps[..interior] {
        acc += g;
        knots.push(acc / total);
    }
    knots.extend(std::iter::repeat_n(1.0, degree + 1));
    knots
}

/// One curve of `kind` (a uniform workload, or one of the kinds of `mixed`).
fn curve(rng: &mut Rng, workload: Workload, degree: usize) -> Curve {
    curve_with_points(rng, workload, degree, BSPLINE_CONTROL_POINTS)
}

/// A curve of `workload`; B-splines and NURBS with `points` control points.
fn curve_with_points(rng: &mut Rng, workload: Workload, degree: usize, points: usize) -> Curve {
    let valid = "the workload's random curves are valid";
    match workload {
        Workload::CubicBezier | Workload::BezierDegree => {
            Curve::bezier(rng.points(degree + 1, 3)).expect(valid)
        }
        Workload::Adaptive => Curve::bezier(rng.points(4, 2)).expect(valid),
        Workload::Rational => {
            let points = rng.points(degree + 1, 3);
            let weights = if degree == 2 {
                vec![1.0, rng.weight(), 1.0]
            } else {
                (0..=degree).map(|_| rng.weight()).collect()
            };
            Curve::rational_bezier(points, weights).expect(valid)
        }
        Workload::BSpline | Workload::Nurbs => {
            let knots = random_clamped_knots(rng, points, degree);
            let controls = rng.points(points, 3);
            if workload == Workload::BSpline {
                Curve::bspline(degree, knots, controls).expect(valid)
            } else {
                let weights = (0..points).map(|_| rng.weight()).collect();
                Curve::nurbs(degree, knots, controls, weights).expect(valid)
            }
        }
        Workload::Mixed => unreachable!("mixed curves are made by workload_curves"),
    }
}

/// The `n` curves of a workload at `degree` (ignored where the workload has one degree),
/// the same for the same seed.
pub fn workload_curves(workload: Workload, n: usize, degree: u32, seed: u64) -> Vec<Curve> {
    workload_curves_with_points(workload, n, degree, BSPLINE_CONTROL_POINTS, seed)
}

/// [`workload_curves`] with `points` control points for the B-splines and NURBS of the
/// `bspline` and `nurbs` workloads (at least `degree + 1`).
pub fn workload_curves_with_points(
    workload: Workload,
    n: usize,
    degree: u32,
    points: usize,
    seed: u64,
) -> Vec<Curve> {
    let mut rng = Rng(seed);
    let degree = degree as usize;
    let valid = "the workload's random curves are valid";
    (0..n)
        .map(|i| match workload {
            Workload::Mixed => match i % 8 {
                0 => curve(&mut rng, Workload::CubicBezier, 3),
                1 => curve(&mut rng, Workload::Rational, 2),
                2 => curve(&mut rng, Workload::BSpline, 3),
                3 => curve(&mut rng, Workload::Nurbs, 3),
                4 => {
                    Curve::hermite(vec![0.0, 1.0], rng.points(2, 3), rng.points(2, 3)).expect(valid)
                }
                5 => Curve::catmull_rom(rng.points(6, 3), 0.5).expect(valid),
                6 => Curve::polynomial(rng.points(4, 3), [0.0, 1.0]).expect(valid),
                _ => Curve::lagrange(vec![0.0, 0.3, 0.7, 1.0], rng.points(4, 3)).expect(valid),
            },
            Workload::CubicBezier | Workload::Adaptive => curve(&mut rng, workload, 3),
            _ => curve_with_points(&mut rng, workload, degree, points),
        })
        .collect()
}
