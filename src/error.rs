//! Typed errors. Every message names the field (and index) that is wrong; scene-level
//! errors add the curve index, so a message reads like a path into the scene file:
//! `curves[2] (bspline): knots[4] = 0.5 is less than knots[3] = 0.7 (knots must not decrease)`.

use std::fmt;
use thiserror::Error;

/// A number as error messages print it: integers without a fraction, very large and very
/// small magnitudes in exponent form (`1e300`, not 301 digits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_finite() && v != 0.0 && !(1e-4..1e16).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// The kind of a curve, as spelled in scene files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CurveKind {
    /// Polynomial Bézier curve, any degree ≥ 1.
    Bezier,
    /// Rational Bézier curve with positive weights.
    RationalBezier,
    /// Non-uniform polynomial B-spline.
    Bspline,
    /// Non-uniform rational B-spline.
    Nurbs,
    /// Cubic Hermite spline.
    Hermite,
    /// Catmull–Rom spline.
    CatmullRom,
    /// Polynomial in the monomial basis on a domain.
    Polynomial,
    /// Lagrange interpolating polynomial.
    Lagrange,
}

impl CurveKind {
    /// All kinds, in the order of the scene-file documentation.
    pub const ALL: [CurveKind; 8] = [
        CurveKind::Bezier,
        CurveKind::RationalBezier,
        CurveKind::Bspline,
        CurveKind::Nurbs,
        CurveKind::Hermite,
        CurveKind::CatmullRom,
        CurveKind::Polynomial,
        CurveKind::Lagrange,
    ];

    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            CurveKind::Bezier => "bezier",
            CurveKind::RationalBezier => "rational_bezier",
            CurveKind::Bspline => "bspline",
            CurveKind::Nurbs => "nurbs",
            CurveKind::Hermite => "hermite",
            CurveKind::CatmullRom => "catmull_rom",
            CurveKind::Polynomial => "polynomial",
            CurveKind::Lagrange => "lagrange",
        }
    }
}

impl std::str::FromStr for CurveKind {
    type Err = String;
    /// Parses a scene-file kind name; the error lists the valid names.
    fn from_str(s: &str) -> Result<Self, String> {
        CurveKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = CurveKind::ALL.iter().map(|k| k.name()).collect();
                format!("kind `{s}` is unknown (one of {})", names.join(", "))
            })
    }
}

impl fmt::Display for CurveKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A field of a curve description.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Field {
    /// `points`
    Points,
    /// `weights`
    Weights,
    /// `degree`
    Degree,
    /// `knots`
    Knots,
    /// `params`
    Params,
    /// `tangents`
    Tangents,
    /// `alpha`
    Alpha,
    /// `coefficients`
    Coefficients,
    /// `domain`
    Domain,
    /// `samples`
    Samples,
}

impl Field {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Field::Points => "points",
            Field::Weights => "weights",
            Field::Degree => "degree",
            Field::Knots => "knots",
            Field::Params => "params",
            Field::Tangents => "tangents",
            Field::Alpha => "alpha",
            Field::Coefficients => "coefficients",
            Field::Domain => "domain",
            Field::Samples => "samples",
        }
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Where a number sits in a curve description: `knots[4]`, `points[3][1]`, `alpha`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Loc {
    /// The field.
    pub field: Field,
    /// Index into the field's list, if it is a list.
    pub index: Option<usize>,
    /// Coordinate of a point, if the entry is a point.
    pub component: Option<usize>,
}

impl Loc {
    /// A scalar field such as `alpha`.
    pub fn scalar(field: Field) -> Self {
        Self {
            field,
            index: None,
            component: None,
        }
    }
    /// An entry of a list field such as `knots[4]`.
    pub fn entry(field: Field, index: usize) -> Self {
        Self {
            field,
            index: Some(index),
            component: None,
        }
    }
    /// A coordinate of a point such as `points[3][1]`.
    pub fn coord(field: Field, index: usize, component: usize) -> Self {
        Self {
            field,
            index: Some(index),
            component: Some(component),
        }
    }
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.field)?;
        if let Some(i) = self.index {
            write!(f, "[{i}]")?;
        }
        if let Some(c) = self.component {
            write!(f, "[{c}]")?;
        }
        Ok(())
    }
}

/// Why a single curve is invalid. The variants are the validation rules of
/// [`crate::validate`]; each names the field (and index) at fault.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum CurveError {
    /// The curve has no `kind`.
    #[error(
        "missing field `kind` (one of bezier, rational_bezier, bspline, nurbs, hermite, catmull_rom, polynomial, lagrange)"
    )]
    MissingKind,
    /// `kind` names no known kind.
    #[error(
        "kind `{kind}` is unknown (one of bezier, rational_bezier, bspline, nurbs, hermite, catmull_rom, polynomial, lagrange)"
    )]
    UnknownKind {
        /// The kind name as given.
        kind: String,
    },
    /// A field the kind needs is absent.
    #[error("missing field `{field}` (kind `{kind}` needs it)")]
    MissingField {
        /// The absent field.
        field: Field,
        /// The curve's kind.
        kind: CurveKind,
    },
    /// A field that means nothing for this kind is present (most likely a mistake).
    #[error("field `{field}` does not apply to kind `{kind}`")]
    UnexpectedField {
        /// The field that does not apply.
        field: Field,
        /// The curve's kind.
        kind: CurveKind,
    },
    /// A list field is empty.
    #[error("`{field}` is empty")]
    EmptyField {
        /// The empty field.
        field: Field,
    },
    /// A number is NaN or infinite.
    #[error("{loc} is {value}, not a finite number", value = Num(*.value))]
    NonFinite {
        /// Where the number is.
        loc: Loc,
        /// The number (NaN or infinite).
        value: f64,
    },
    /// A number is so large that derived quantities (differences, products, squared
    /// lengths) would overflow.
    #[error("{loc} = {value:e} is larger in magnitude than the limit {limit:e}")]
    TooLarge {
        /// Where the number is.
        loc: Loc,
        /// The number.
        value: f64,
        /// The largest accepted magnitude ([`crate::validate::MAX_MAGNITUDE`]).
        limit: f64,
    },
    /// A point has a dimension other than 2 or 3.
    #[error("{field}[{index}] has {found} coordinates; points have 2 or 3")]
    BadDimension {
        /// The list the point is in (`points`, `tangents` or `coefficients`).
        field: Field,
        /// Index of the point in the list.
        index: usize,
        /// Its number of coordinates.
        found: usize,
    },
    /// Points of one curve disagree in dimension.
    #[error(
        "{field}[{index}] has {found} coordinates but the curve is {expected}D (from its first point); all points of a curve share one dimension"
    )]
    MixedDimension {
        /// The list the point is in (`points`, `tangents` or `coefficients`).
        field: Field,
        /// Index of the point in the list.
        index: usize,
        /// The curve's dimension, that of its first point.
        expected: usize,
        /// The point's number of coordinates.
        found: usize,
    },
    /// Not enough points for the kind or degree.
    #[error("`{field}` has {found} entries but at least {needed} are needed{reason}")]
    TooFew {
        /// The list that is too short.
        field: Field,
        /// Its number of entries.
        found: usize,
        /// The fewest entries allowed.
        needed: usize,
        /// Why, appended to the message as is (e.g. `" (degree ≥ 1)"`).
        reason: &'static str,
    },
    /// A list must have exactly as many entries as another.
    #[error("`{field}` has {found} entries but {expected} are required ({rule})")]
    CountMismatch {
        /// The list with the wrong number of entries.
        field: Field,
        /// Its number of entries.
        found: usize,
        /// The number of entries required.
        expected: usize,
        /// The rule that sets that number (e.g. `"one weight per point"`).
        rule: &'static str,
    },
    /// The degree is not a positive integer.
    #[error("degree = {value} is not an integer from 1 to {}", u32::MAX, value = Num(*.value))]
    BadDegree {
        /// The degree as given.
        value: f64,
    },
    /// The degree is too high for the number of control points.
    #[error("degree = {degree} needs at least {needed} control points but `points` has {found}")]
    DegreeTooHigh {
        /// The degree.
        degree: usize,
        /// The control points it needs (degree + 1).
        needed: usize,
        /// The control points the curve has.
        found: usize,
    },
    /// Knots decrease.
    #[error("knots[{index}] = {value} is less than knots[{}] = {previous} (knots must not decrease)", index - 1, value = Num(*.value), previous = Num(*.previous))]
    DecreasingKnots {
        /// Index of the knot that is less than the one before it.
        index: usize,
        /// That knot (`knots[index]`).
        value: f64,
        /// The knot before it (`knots[index - 1]`).
        previous: f64,
    },
    /// A knot value repeats more often than degree + 1 (needs `t_i < t_{i+p+1}`).
    #[error(
        "knot {value} at knots[{first}] has multiplicity {multiplicity}, more than degree + 1 = {max}"
    , value = Num(*.value))]
    KnotMultiplicity {
        /// Index of the first knot with the value.
        first: usize,
        /// The repeated knot value.
        value: f64,
        /// How many times it occurs.
        multiplicity: usize,
        /// The highest multiplicity allowed (degree + 1).
        max: usize,
    },
    /// The parameter domain is empty.
    #[error("the parameter domain [{start}, {end}] from `{field}` is empty", start = Num(*.start), end = Num(*.end))]
    EmptyDomain {
        /// The field the domain comes from (`knots` or `domain`).
        field: Field,
        /// Start of the domain.
        start: f64,
        /// End of the domain, not greater than the start.
        end: f64,
    },
    /// A weight is zero or negative.
    #[error("weights[{index}] = {value} is not positive", value = Num(*.value))]
    NonPositiveWeight {
        /// Index of the weight (`weights[index]`).
        index: usize,
        /// The weight.
        value: f64,
    },
    /// Parameters are not strictly increasing.
    #[error("{field}[{index}] = {value} is not greater than {field}[{}] = {previous} (params must increase strictly)", index - 1, value = Num(*.value), previous = Num(*.previous))]
    NotIncreasing {
        /// The parameter list (`params`).
        field: Field,
        /// Index of the parameter that is not greater than the one before it.
        index: usize,
        /// That parameter.
        value: f64,
        /// The parameter before it.
        previous: f64,
    },
    /// Catmull–Rom alpha outside [0, 1].
    #[error("alpha = {value} is outside [0, 1] (0 uniform, 0.5 centripetal, 1 chordal)", value = Num(*.value))]
    BadAlpha {
        /// The alpha given.
        value: f64,
    },
    /// Two consecutive Catmull–Rom points coincide, so their knot interval is zero.
    #[error("points[{index}] and points[{}] coincide, which gives a zero knot interval for alpha = {alpha} (use alpha = 0 or remove the duplicate)", index + 1, alpha = Num(*.alpha))]
    CoincidentPoints {
        /// Index of the first of the two equal points (`points[index]`).
        index: usize,
        /// The parameterisation exponent (greater than 0).
        alpha: f64,
    },
    /// A Catmull–Rom knot interval is lost when added to the parameter before it (the
    /// points' distances span more than f64 resolves), so the knots stop increasing.
    #[error("points[{index}] and points[{}] are too close for the parameter t = {param} they follow: their knot interval {interval:e} (alpha = {alpha}) is lost when added to it", index + 1, param = Num(*.param), alpha = Num(*.alpha))]
    LostKnotInterval {
        /// The first point of the interval.
        index: usize,
        /// The knot interval `|P[index+1] − P[index]|^alpha`.
        interval: f64,
        /// The parameter it was added to.
        param: f64,
        /// The parameterisation exponent.
        alpha: f64,
    },
    /// The domain field must hold exactly two numbers.
    #[error("`domain` has {found} entries; it must be [start, end]")]
    BadDomain {
        /// The number of entries `domain` has.
        found: usize,
    },
    /// A sample count is not an integer ≥ 2 (or too large to represent).
    #[error("samples = {value} is not an integer between 2 and {max}", value = Num(*.value))]
    BadSamples {
        /// The sample count as given.
        value: f64,
        /// The largest sample count allowed ([`crate::validate::MAX_SAMPLES_PER_CURVE`]).
        max: u64,
    },
    /// Knot insertion outside the domain.
    #[error("cannot insert knot {value} outside the domain [{start}, {end}]", value = Num(*.value), start = Num(*.start), end = Num(*.end))]
    InsertOutsideDomain {
        /// The knot to insert.
        value: f64,
        /// Start of the curve's domain.
        start: f64,
        /// End of the curve's domain.
        end: f64,
    },
    /// Knot insertion beyond full multiplicity.
    #[error(
        "cannot insert knot {value}: it already has multiplicity {multiplicity} > degree {degree}"
    , value = Num(*.value))]
    InsertAboveMultiplicity {
        /// The knot to insert.
        value: f64,
        /// Its multiplicity in the knot vector before the insertion.
        multiplicity: usize,
        /// The curve's degree.
        degree: usize,
    },
}
