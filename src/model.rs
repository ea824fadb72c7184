//! The validated curve model: a [`CurveSpec`] (the raw description, as in a scene file)
//! becomes a [`Curve`] only through [`Curve::new`], which applies the rules of
//! [`crate::validate`]. A `Curve` can always be evaluated; its f64 evaluation is the
//! reference every other backend is checked against.

use crate::cpu::bspline::{BSpline, BSplineEvaluator};
use crate::cpu::compensated::{self, DoubleDouble};
use crate::cpu::convert::{self, PiecewiseBezier};
use crate::cpu::lagrange::NewtonForm;
use crate::cpu::vector::Derivs;
use crate::cpu::{bezier, catmull_rom, hermite, polynomial, rational};
use crate::error::{CurveError, CurveKind, Field};
use crate::validate;
use glam::{DVec3, DVec4};
use serde::Deserialize;

/// The raw description of one curve, field for field as in the scene file (see the
/// README). Every field but `kind` is optional here; [`Curve::new`] decides which the kind
/// needs and rejects the ones it does not use.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CurveSpec {
    /// The curve kind.
    #[serde(default, deserialize_with = "kind_by_name")]
    pub kind: Option<CurveKind>,
    /// Control points (Bézier, B-spline, NURBS), interpolated points (Hermite,
    /// Catmull–Rom, Lagrange); 2 or 3 coordinates each.
    pub points: Option<Vec<Vec<f64>>>,
    /// Rational weights, one per point.
    pub weights: Option<Vec<f64>>,
    /// B-spline / NURBS degree.
    pub degree: Option<f64>,
    /// B-spline / NURBS knot vector.
    pub knots: Option<Vec<f64>>,
    /// Hermite / Lagrange parameters, one per point.
    pub params: Option<Vec<f64>>,
    /// Hermite tangents (derivatives with respect to the parameter), one per point.
    pub tangents: Option<Vec<Vec<f64>>>,
    /// Catmull–Rom parameterisation exponent (default 0.5).
    pub alpha: Option<f64>,
    /// Polynomial monomial coefficients `c_0 … c_n`.
    pub coefficients: Option<Vec<Vec<f64>>>,
    /// Polynomial domain `[a, b]` (default [0, 1]).
    pub domain: Option<Vec<f64>>,
    /// Sample count for uniform tessellation of this curve.
    pub samples: Option<f64>,
}

/// Reads `kind` from its name, with an error that lists the valid names.
fn kind_by_name<'de, D: serde::Deserializer<'de>>(de: D) -> Result<Option<CurveKind>, D::Error> {
    struct KindName;
    impl serde::de::Visitor<'_> for KindName {
        type Value = CurveKind;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a curve kind name such as \"bezier\"")
        }
        fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<CurveKind, E> {
            s.parse().map_err(E::custom)
        }
    }
    de.deserialize_str(KindName).map(Some)
}

/// The Catmull–Rom alpha used when a scene gives none: centripetal.
pub const DEFAULT_ALPHA: f64 = 0.5;

/// How well a curve's Bézier form ([`Curve::to_bezier_pieces`]) represents it: see
/// [`Curve::conversion_error`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConversionAccuracy {
    /// The largest distance of the Bézier form from the curve: a bound (the Lebesgue
    /// constant times the differences at the check's parameters, each with the
    /// double-double rounding of the check added).
    pub error: f64,
    /// A distance the Bézier form certainly reaches somewhere (the largest difference at
    /// the check's parameters less that rounding; 0 or below when none is certain).
    pub at_least: f64,
    /// The curve's largest coordinate magnitude, at the same parameters.
    pub scale: f64,
}

/// A validated curve in 2D or 3D (2D curves have `z = 0` throughout).
#[derive(Clone, Debug)]
pub struct Curve {
    dim: usize,
    repr: Repr,
}

#[derive(Clone, Debug)]
enum Repr {
    Bezier(Vec<DVec3>),
    RationalBezier {
        points: Vec<DVec3>,
        weights: Vec<f64>,
        homogeneous: Vec<DVec4>,
    },
    BSpline(BSplineEvaluator<DVec3>),
    Nurbs {
        eval: BSplineEvaluator<DVec4>,
        points: Vec<DVec3>,
        weights: Vec<f64>,
    },
    Hermite {
        params: Vec<f64>,
        points: Vec<DVec3>,
        tangents: Vec<DVec3>,
    },
    CatmullRom {
        points: Vec<DVec3>,
        alpha: f64,
        knots: Vec<f64>,
        tangents: Vec<DVec3>,
    },
    Polynomial {
        coefficients: Vec<DVec3>,
        domain: (f64, f64),
    },
    Lagrange {
        params: Vec<f64>,
        points: Vec<DVec3>,
        newton: NewtonForm<DVec3>,
    },
}

/// Which fields each kind reads (besides `kind` and `samples`).
fn fields_of(kind: CurveKind) -> &'static [Field] {
    use Field::*;
    match kind {
        CurveKind::Bezier => &[Points],
        CurveKind::RationalBezier => &[Points, Weights],
        CurveKind::Bspline => &[Degree, Knots, Points],
        CurveKind::Nurbs => &[Degree, Knots, Points, Weights],
        CurveKind::Hermite => &[Params, Points, Tangents],
        CurveKind::CatmullRom => &[Points, Alpha],
        CurveKind::Polynomial => &[Coefficients, Domain],
        CurveKind::Lagrange => &[Params, Points],
    }
}

/// Fields a kind may omit.
fn optional(field: Field) -> bool {
    matches!(field, Field::Alpha | Field::Domain)
}

impl CurveSpec {
    fn has(&self, field: Field) -> bool {
        match field {
            Field::Points => self.points.is_some(),
            Field::Weights => self.weights.is_some(),
            Field::Degree => self.degree.is_some(),
            Field::Knots => self.knots.is_some(),
            Field::Params => self.params.is_some(),
            Field::Tangents => self.tangents.is_some(),
            Field::Alpha => self.alpha.is_some(),
            Field::Coefficients => self.coefficients.is_some(),
            Field::Domain => self.domain.is_some(),
            Field::Samples => self.samples.is_some(),
        }
    }
}

const ALL_FIELDS: [Field; 9] = [
    Field::Points,
    Field::Weights,
    Field::Degree,
    Field::Knots,
    Field::Params,
    Field::Tangents,
    Field::Alpha,
    Field::Coefficients,
    Field::Domain,
];

/// Unwraps a field whose presence [`Curve::new`] has already checked.
fn present<T>(value: &Option<T>, field: Field, kind: CurveKind) -> Result<&T, CurveError> {
    value
        .as_ref()
        .ok_or(CurveError::MissingField { field, kind })
}

impl Curve {
    /// Validates a raw description. The error names the first field that breaks a rule.
    ///
    /// ```
    /// use curvetess::{Curve, CurveSpec, CurveKind};
    /// let spec = CurveSpec { kind: Some(CurveKind::Bezier), points: Some(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![3.0, 1.0]]), ..Default::default() };
    /// let c = Curve::new(&spec).unwrap();
    /// assert_eq!(c.dim(), 2);
    /// assert_eq!(c.eval(1.0).x, 3.0);
    /// ```
    pub fn new(spec: &CurveSpec) -> Result<Curve, CurveError> {
        let kind = spec.kind.ok_or(CurveError::MissingKind)?;
        let needed = fields_of(kind);
        for field in ALL_FIELDS {
            if spec.has(field) && !needed.contains(&field) {
                return Err(CurveError::UnexpectedField { field, kind });
            }
        }
        for &field in needed {
            if !spec.has(field) && !optional(field) {
                return Err(CurveError::MissingField { field, kind });
            }
        }
        if let Some(s) = spec.samples {
            validate::samples(s)?;
        }
        let pts = |field| -> Result<(usize, Vec<DVec3>), CurveError> {
            validate::points(field, present(&spec.points, Field::Points, kind)?, None)
        };
        let (dim, repr) = match kind {
            CurveKind::Bezier => {
                let (dim, points) = pts(Field::Points)?;
                validate::at_least(Field::Points, points.len(), 2, " (degree ≥ 1)")?;
                (dim, Repr::Bezier(points))
            }
            CurveKind::RationalBezier => {
                let (dim, points) = pts(Field::Points)?;
                validate::at_least(Field::Points, points.len(), 2, " (degree ≥ 1)")?;
                let weights = present(&spec.weights, Field::Weights, kind)?.clone();
                validate::weights(&weights, points.len())?;
                let homogeneous = rational::homogeneous_points(&points, &weights);
                (
                    dim,
                    Repr::RationalBezier {
                        points,
                        weights,
                        homogeneous,
                    },
                )
            }
            CurveKind::Bspline | CurveKind::Nurbs => {
                let degree = validate::degree(*present(&spec.degree, Field::Degree, kind)?)?;
                let (dim, points) = pts(Field::Points)?;
                let knots = present(&spec.knots, Field::Knots, kind)?.clone();
                validate::degree_fits(degree, points.len())?;
                validate::knot_vector(&knots, degree, points.len())?;
                if kind == CurveKind::Bspline {
                    let curve = BSpline::from_valid_parts(degree, knots, points);
                    (dim, Repr::BSpline(BSplineEvaluator::new(curve)))
                } else {
                    let weights = present(&spec.weights, Field::Weights, kind)?.clone();
                    validate::weights(&weights, points.len())?;
                    let h = rational::homogeneous_points(&points, &weights);
                    let eval = BSplineEvaluator::new(BSpline::from_valid_parts(degree, knots, h));
                    (
                        dim,
                        Repr::Nurbs {
                            eval,
                            points,
                            weights,
                        },
                    )
                }
            }
            CurveKind::Hermite => {
                let (dim, points) = pts(Field::Points)?;
                validate::at_least(Field::Points, points.len(), 2, " (one segment)")?;
                let params = present(&spec.params, Field::Params, kind)?.clone();
                validate::increasing_params(Field::Params, &params, points.len())?;
                let raw_tangents = present(&spec.tangents, Field::Tangents, kind)?;
                let (_, tangents) = validate::points(Field::Tangents, raw_tangents, Some(dim))?;
                validate::count(
                    Field::Tangents,
                    tangents.len(),
                    points.len(),
                    "one tangent per point",
                )?;
                (
                    dim,
                    Repr::Hermite {
                        params,
                        points,
                        tangents,
                    },
                )
            }
            CurveKind::CatmullRom => {
                let (dim, points) = pts(Field::Points)?;
                validate::at_least(Field::Points, points.len(), 2, " (one segment)")?;
                let alpha = validate::alpha(spec.alpha.unwrap_or(DEFAULT_ALPHA))?;
                validate::distinct_consecutive(&points, alpha)?;
                let knots = catmull_rom::knots(&points, alpha);
                validate::knots_increase(&points, &knots, alpha)?;
                let tangents = catmull_rom::tangents(&points, alpha);
                (
                    dim,
                    Repr::CatmullRom {
                        points,
                        alpha,
                        knots,
                        tangents,
                    },
                )
            }
            CurveKind::Polynomial => {
                let raw = present(&spec.coefficients, Field::Coefficients, kind)?;
                let (dim, coefficients) = validate::points(Field::Coefficients, raw, None)?;
                let domain = match &spec.domain {
                    Some(d) => validate::domain(d)?,
                    None => (0.0, 1.0),
                };
                (
                    dim,
                    Repr::Polynomial {
                        coefficients,
                        domain,
                    },
                )
            }
            CurveKind::Lagrange => {
                let (dim, points) = pts(Field::Points)?;
                validate::at_least(Field::Points, points.len(), 2, " (degree ≥ 1)")?;
                let params = present(&spec.params, Field::Params, kind)?.clone();
                validate::increasing_params(Field::Params, &params, points.len())?;
                let newton = NewtonForm::new(&params, &points);
                (
                    dim,
                    Repr::Lagrange {
                        params,
                        points,
                        newton,
                    },
                )
            }
        };
        Ok(Curve { dim, repr })
    }

    /// A Bézier curve through [`Curve::new`].
    pub fn bezier(points: Vec<Vec<f64>>) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::Bezier),
            points: Some(points),
            ..Default::default()
        })
    }

    /// A Bézier curve in the plane, from points by value: the rules of [`Curve::new`]
    /// without the detour through a [`CurveSpec`] (what vector content, with its
    /// millions of segments, is packed with).
    pub fn plane_bezier(points: &[[f64; 2]]) -> Result<Curve, CurveError> {
        let points = validate::plane_points(Field::Points, points)?;
        validate::at_least(Field::Points, points.len(), 2, " (degree ≥ 1)")?;
        Ok(Curve {
            dim: 2,
            repr: Repr::Bezier(points),
        })
    }

    /// A rational Bézier curve in the plane, as [`Curve::plane_bezier`].
    pub fn plane_rational_bezier(
        points: &[[f64; 2]],
        weights: &[f64],
    ) -> Result<Curve, CurveError> {
        let points = validate::plane_points(Field::Points, points)?;
        validate::at_least(Field::Points, points.len(), 2, " (degree ≥ 1)")?;
        validate::weights(weights, points.len())?;
        let homogeneous = rational::homogeneous_points(&points, weights);
        Ok(Curve {
            dim: 2,
            repr: Repr::RationalBezier {
                points,
                weights: weights.to_vec(),
                homogeneous,
            },
        })
    }

    /// A rational Bézier curve through [`Curve::new`].
    pub fn rational_bezier(points: Vec<Vec<f64>>, weights: Vec<f64>) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::RationalBezier),
            points: Some(points),
            weights: Some(weights),
            ..Default::default()
        })
    }

    /// A B-spline through [`Curve::new`].
    pub fn bspline(
        degree: usize,
        knots: Vec<f64>,
        points: Vec<Vec<f64>>,
    ) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::Bspline),
            degree: Some(degree as f64),
            knots: Some(knots),
            points: Some(points),
            ..Default::default()
        })
    }

    /// A NURBS curve through [`Curve::new`].
    pub fn nurbs(
        degree: usize,
        knots: Vec<f64>,
        points: Vec<Vec<f64>>,
        weights: Vec<f64>,
    ) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::Nurbs),
            degree: Some(degree as f64),
            knots: Some(knots),
            points: Some(points),
            weights: Some(weights),
            ..Default::default()
        })
    }

    /// A cubic Hermite spline through [`Curve::new`].
    pub fn hermite(
        params: Vec<f64>,
        points: Vec<Vec<f64>>,
        tangents: Vec<Vec<f64>>,
    ) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::Hermite),
            params: Some(params),
            points: Some(points),
            tangents: Some(tangents),
            ..Default::default()
        })
    }

    /// A Catmull–Rom spline through [`Curve::new`].
    pub fn catmull_rom(points: Vec<Vec<f64>>, alpha: f64) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::CatmullRom),
            points: Some(points),
            alpha: Some(alpha),
            ..Default::default()
        })
    }

    /// A polynomial `Σ c_i t^i` on `[a, b]` through [`Curve::new`].
    pub fn polynomial(coefficients: Vec<Vec<f64>>, domain: [f64; 2]) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::Polynomial),
            coefficients: Some(coefficients),
            domain: Some(domain.to_vec()),
            ..Default::default()
        })
    }

    /// A Lagrange interpolant through [`Curve::new`].
    pub fn lagrange(params: Vec<f64>, points: Vec<Vec<f64>>) -> Result<Curve, CurveError> {
        Curve::new(&CurveSpec {
            kind: Some(CurveKind::Lagrange),
            params: Some(params),
            points: Some(points),
            ..Default::default()
        })
    }

    /// The curve kind.
    pub fn kind(&self) -> CurveKind {
        match &self.repr {
            Repr::Bezier(_) => CurveKind::Bezier,
            Repr::RationalBezier { .. } => CurveKind::RationalBezier,
            Repr::BSpline(_) => CurveKind::Bspline,
            Repr::Nurbs { .. } => CurveKind::Nurbs,
            Repr::Hermite { .. } => CurveKind::Hermite,
            Repr::CatmullRom { .. } => CurveKind::CatmullRom,
            Repr::Polynomial { .. } => CurveKind::Polynomial,
            Repr::Lagrange { .. } => CurveKind::Lagrange,
        }
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The polynomial degree (of each piece, for splines).
    pub fn degree(&self) -> usize {
        match &self.repr {
            Repr::Bezier(p) | Repr::RationalBezier { points: p, .. } => p.len() - 1,
            Repr::BSpline(e) => e.curve().degree(),
            Repr::Nurbs { eval, .. } => eval.curve().degree(),
            Repr::Hermite { .. } | Repr::CatmullRom { .. } => 3,
            Repr::Polynomial { coefficients, .. } => coefficients.len() - 1,
            Repr::Lagrange { points, .. } => points.len() - 1,
        }
    }

    /// The parameter domain `[a, b]`: [0, 1] for (rational) Bézier, `[t_p, t_{m+1}]` for
    /// B-splines and NURBS, the first and last param for Hermite and Lagrange, `[0, t_n]` for
    /// Catmull–Rom (see [`crate::cpu::catmull_rom`]), the given domain for polynomials.
    pub fn domain(&self) -> (f64, f64) {
        match &self.repr {
            Repr::Bezier(_) | Repr::RationalBezier { .. } => (0.0, 1.0),
            Repr::BSpline(e) => e.curve().domain(),
            Repr::Nurbs { eval, .. } => eval.curve().domain(),
            Repr::Hermite { params, .. } | Repr::Lagrange { params, .. } => {
                (params[0], params[params.len() - 1])
            }
            Repr::CatmullRom { knots, .. } => (0.0, knots[knots.len() - 1]),
            Repr::Polynomial { domain, .. } => *domain,
        }
    }

    /// How far the Bézier pieces of [`Self::to_bezier_pieces`] may be from the curve, for
    /// the kinds whose change of basis can lose more than rounding explains: polynomials
    /// (monomials over a wide or far domain) and Lagrange curves (the Bernstein collocation
    /// system of clustered params). 0 for every other kind, whose conversion is exact up to
    /// a few roundings of its own points.
    ///
    /// The difference of the piece and the curve is a polynomial of the curve's degree
    /// `n`, so its largest value on the domain is at most `Λ` times its largest value at
    /// `m = 2n + 2` Chebyshev points, `Λ = 1 + (2/π)·ln m` (the Lebesgue constant of those
    /// points bounds it); the differences are evaluated in double-double (de Casteljau
    /// against Horner for polynomials, against the interpolant's definition for Lagrange
    /// curves), and their rounding is added.
    pub fn conversion_error(&self) -> f64 {
        self.conversion_accuracy().map_or(0.0, |a| a.error)
    }

    /// [`Self::conversion_error`] with the curve's own scale beside it; `None` for the
    /// kinds whose conversion is exact up to rounding.
    pub fn conversion_accuracy(&self) -> Option<ConversionAccuracy> {
        if !matches!(self.repr, Repr::Polynomial { .. } | Repr::Lagrange { .. }) {
            return None;
        }
        let pw = self.to_bezier_pieces();
        let (Some(piece), [a, b]) = (pw.pieces.first(), pw.breaks.as_slice()) else {
            return None;
        };
        let points: Vec<DVec3> = piece.iter().map(|h| h.truncate() / h.w).collect();
        let n = self.degree() as f64;
        let m = 2 * self.degree() + 2;
        // Both forms are evaluated in double-double (cpu::compensated), each step within a
        // few u² of its result: de Casteljau's intermediates stay within max|b_i|, the
        // polynomial's (Horner) and the interpolant's (from its definition) within the sum
        // of their terms' magnitudes, so over n steps the check is off by at most
        // 16(n + 2)·u² times those, plus the final rounding of the difference (a few u of
        // it). That keeps "certainly further than the bound" and "within the bound" apart
        // for every curve whose terms are below about 1/u times its Bézier points.
        let u = f64::EPSILON / 2.0;
        let largest_point = points.iter().map(|p| p.length()).fold(0.0f64, f64::max);
        let exact_at = |t: DoubleDouble| match &self.repr {
            Repr::Polynomial { coefficients, .. } => {
                let terms = coefficients
                    .iter()
                    .rev()
                    .fold(0.0, |acc, c| acc * t.hi.abs() + c.length());
                (compensated::horner(coefficients, t), terms)
            }
            Repr::Lagrange { params, points, .. } => compensated::lagrange(params, points, t),
            _ => Default::default(),
        };
        let width = DoubleDouble::difference(*b, *a);
        let (mut upper, mut lower, mut scale) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..m {
            let x = (std::f64::consts::PI * (k as f64 + 0.5) / m as f64).cos();
            let s = DoubleDouble::new(0.5 - 0.5 * x);
            // t = a + (b − a)·s, so the Bézier form is compared at its own parameter.
            let t = DoubleDouble::new(*a) + width * s;
            let (exact, terms) = exact_at(t);
            let difference = compensated::distance(compensated::de_casteljau(&points, s), exact);
            let noise = 16.0 * (n + 2.0) * u * u * (largest_point + terms) + 4.0 * u * difference;
            upper = upper.max(difference + noise);
            lower = lower.max(difference - noise);
            scale = scale.max(self.eval(t.hi).abs().max_element());
        }
        Some(ConversionAccuracy {
            error: (1.0 + std::f64::consts::FRAC_2_PI * (m as f64).ln()) * upper,
            at_least: lower,
            scale,
        })
    }

    /// Parameters where the curve may lose smoothness (ends of polynomial pieces), domain
    /// ends included, increasing.
    pub fn breakpoints(&self) -> Vec<f64> {
        match &self.repr {
            Repr::BSpline(e) => e.curve().breakpoints(),
            Repr::Nurbs { eval, .. } => eval.curve().breakpoints(),
            Repr::Hermite { params, .. } => params.clone(),
            Repr::CatmullRom { knots, .. } => knots.clone(),
            _ => {
                let (a, b) = self.domain();
                vec![a, b]
            }
        }
    }

    /// The control polygon (Bézier, B-spline and NURBS control points; interpolated
    /// points for the interpolating kinds; the Bézier points of the polynomial).
    pub fn control_points(&self) -> Vec<DVec3> {
        match &self.repr {
            Repr::Bezier(p) => p.clone(),
            Repr::RationalBezier { points, .. } | Repr::Nurbs { points, .. } => points.clone(),
            Repr::BSpline(e) => e.curve().points().to_vec(),
            Repr::Hermite { points, .. }
            | Repr::CatmullRom { points, .. }
            | Repr::Lagrange { points, .. } => points.clone(),
            Repr::Polynomial { .. } => self
                .to_bezier_pieces()
                .pieces
                .into_iter()
                .flatten()
                .map(|h| h.truncate())
                .collect(),
        }
    }

    /// Rational weights (NURBS and rational Bézier), `None` for polynomial kinds.
    pub fn weights(&self) -> Option<&[f64]> {
        match &self.repr {
            Repr::RationalBezier { weights, .. } | Repr::Nurbs { weights, .. } => Some(weights),
            _ => None,
        }
    }

    /// The knot vector of B-splines and NURBS, `None` for other kinds.
    pub fn knots(&self) -> Option<&[f64]> {
        match &self.repr {
            Repr::BSpline(e) => Some(e.curve().knots()),
            Repr::Nurbs { eval, .. } => Some(eval.curve().knots()),
            _ => None,
        }
    }

    /// Catmull–Rom alpha, `None` for other kinds.
    pub fn alpha(&self) -> Option<f64> {
        match &self.repr {
            Repr::CatmullRom { alpha, .. } => Some(*alpha),
            _ => None,
        }
    }

    /// `p(t)` by the kind's own algorithm, in f64.
    pub fn eval(&self, t: f64) -> DVec3 {
        match &self.repr {
            Repr::Bezier(p) => bezier::de_casteljau(p, t),
            Repr::RationalBezier { homogeneous, .. } => {
                let h = bezier::de_casteljau(homogeneous, t);
                h.truncate() / h.w
            }
            Repr::BSpline(e) => e.curve().de_boor(t),
            Repr::Nurbs { eval, .. } => {
                let h = eval.curve().de_boor(t);
                h.truncate() / h.w
            }
            _ => self.eval_derivs(t).point,
        }
    }

    /// `p(t)` as the limit from the left: [`Self::eval`] but at a jump (a B-spline or
    /// NURBS knot of multiplicity `p + 1` between distinct points), where the curve's
    /// value is the right limit and this is the end of the part before it.
    pub fn eval_left(&self, t: f64) -> DVec3 {
        match &self.repr {
            Repr::BSpline(e) => e.curve().de_boor_left(t),
            Repr::Nurbs { eval, .. } => {
                let h = eval.curve().de_boor_left(t);
                h.truncate() / h.w
            }
            _ => self.eval(t),
        }
    }

    /// `p(t)`, `p'(t)`, `p''(t)` by the kind's own algorithm (de Casteljau, de Boor,
    /// homogeneous coordinates for rational kinds, Hermite basis, Horner, Newton form), in
    /// f64. On a breakpoint the derivatives are taken from the right, at the end of the
    /// domain from the left.
    pub fn eval_derivs(&self, t: f64) -> Derivs {
        match &self.repr {
            Repr::Bezier(p) => bezier::eval_derivs(p, t),
            Repr::RationalBezier { homogeneous, .. } => {
                rational::project_derivs(bezier::eval_derivs(homogeneous, t))
            }
            Repr::BSpline(e) => e.eval_derivs(t),
            Repr::Nurbs { eval, .. } => rational::project_derivs(eval.eval_derivs(t)),
            Repr::Hermite {
                params,
                points,
                tangents,
            } => hermite::spline_derivs(params, points, tangents, t),
            Repr::CatmullRom {
                knots,
                points,
                tangents,
                ..
            } => hermite::spline_derivs(knots, points, tangents, t),
            Repr::Polynomial { coefficients, .. } => polynomial::horner_derivs(coefficients, t),
            Repr::Lagrange { newton, .. } => newton.eval_derivs(t),
        }
    }

    /// The homogeneous control points of a (rational) Bézier curve, written into `out`: its
    /// one Bézier piece on `[0, 1]`, as [`Curve::to_bezier_pieces`] gives it, without
    /// allocating. `None` for the other kinds, and when `out` is too short.
    ///
    /// ```
    /// use curvetess::Curve;
    /// use glam::DVec4;
    ///
    /// let c = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]]).unwrap();
    /// let mut out = [DVec4::ZERO; 8];
    /// let piece = c.single_bezier_piece(&mut out).unwrap();
    /// assert_eq!(piece, c.to_bezier_pieces().pieces[0].as_slice());
    /// ```
    pub fn single_bezier_piece<'a>(&self, out: &'a mut [DVec4]) -> Option<&'a [DVec4]> {
        match &self.repr {
            Repr::Bezier(p) if p.len() <= out.len() => {
                for (o, q) in out.iter_mut().zip(p) {
                    *o = q.extend(1.0);
                }
                Some(&out[..p.len()])
            }
            Repr::RationalBezier { homogeneous, .. } if homogeneous.len() <= out.len() => {
                out[..homogeneous.len()].copy_from_slice(homogeneous);
                Some(&out[..homogeneous.len()])
            }
            _ => None,
        }
    }

    /// The curve as (rational) Bézier pieces in homogeneous coordinates `(w·x, w·y, w·z, w)`,
    /// `w = 1` for polynomial kinds: the exact conversion every kind admits, and the form the
    /// GPU kernels evaluate.
    pub fn to_bezier_pieces(&self) -> PiecewiseBezier<DVec4> {
        let lift = |pw: PiecewiseBezier<DVec3>| PiecewiseBezier {
            breaks: pw.breaks,
            pieces: pw
                .pieces
                .into_iter()
                .map(|p| p.into_iter().map(|q| q.extend(1.0)).collect())
                .collect(),
        };
        match &self.repr {
            Repr::Bezier(p) => lift(PiecewiseBezier {
                breaks: vec![0.0, 1.0],
                pieces: vec![p.clone()],
            }),
            Repr::RationalBezier { homogeneous, .. } => PiecewiseBezier {
                breaks: vec![0.0, 1.0],
                pieces: vec![homogeneous.clone()],
            },
            Repr::BSpline(e) => {
                let (breaks, pieces) = e.curve().to_bezier_pieces();
                lift(PiecewiseBezier { breaks, pieces })
            }
            Repr::Nurbs { eval, .. } => {
                let (breaks, pieces) = eval.curve().to_bezier_pieces();
                PiecewiseBezier { breaks, pieces }
            }
            Repr::Hermite {
                params,
                points,
                tangents,
            } => lift(convert::hermite_to_bezier(params, points, tangents)),
            Repr::CatmullRom {
                knots,
                points,
                tangents,
                ..
            } => lift(convert::hermite_to_bezier(knots, points, tangents)),
            Repr::Polynomial {
                coefficients,
                domain,
            } => lift(convert::polynomial_to_bezier(
                coefficients,
                domain.0,
                domain.1,
            )),
            Repr::Lagrange { params, points, .. } => {
                lift(convert::lagrange_to_bezier(params, points))
            }
        }
    }
}
