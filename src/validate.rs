//! The validation rules, all in one place. Every curve constructor, the scene loader and the
//! tessellator call these; nothing downstream re-checks or assumes more.
//!
//! | rule | error |
//! |---|---|
//! | fields the kind needs are present, fields it does not use are absent | [`CurveError::MissingField`], [`CurveError::UnexpectedField`] |
//! | lists are not empty | [`CurveError::EmptyField`] |
//! | every number is finite and at most [`MAX_MAGNITUDE`] in magnitude | [`CurveError::NonFinite`], [`CurveError::TooLarge`] |
//! | points have 2 or 3 coordinates, all points (tangents, coefficients) of a curve the same | [`CurveError::BadDimension`], [`CurveError::MixedDimension`] |
//! | Bézier and rational Bézier: at least 2 points (degree ≥ 1) | [`CurveError::TooFew`] |
//! | weights: one per point, each > 0 | [`CurveError::CountMismatch`], [`CurveError::NonPositiveWeight`] |
//! | B-spline/NURBS degree p: a positive integer, at most points − 1 | [`CurveError::BadDegree`], [`CurveError::DegreeTooHigh`] |
//! | knots: exactly points + p + 1, non-decreasing, no value more than p + 1 times (`t_i < t_{i+p+1}`), domain `[t_p, t_{m+1}]` not empty | [`CurveError::CountMismatch`], [`CurveError::DecreasingKnots`], [`CurveError::KnotMultiplicity`], [`CurveError::EmptyDomain`] |
//! | Hermite and Lagrange params: one per point, strictly increasing; Hermite: one tangent per point; at least 2 points | [`CurveError::CountMismatch`], [`CurveError::NotIncreasing`], [`CurveError::TooFew`] |
//! | Catmull–Rom: at least 2 points, alpha in [0, 1], no two consecutive points equal when alpha > 0, knots (sums of intervals) strictly increasing and finite | [`CurveError::TooFew`], [`CurveError::BadAlpha`], [`CurveError::CoincidentPoints`], [`CurveError::LostKnotInterval`] |
//! | polynomial: at least one coefficient, domain `[a, b]` with a < b | [`CurveError::BadDomain`], [`CurveError::EmptyDomain`] |
//! | samples: an integer from 2 to [`MAX_SAMPLES_PER_CURVE`] | [`CurveError::BadSamples`] |
//!
//! The total output size of a tessellation is checked against a byte budget before anything
//! is allocated, in [`crate::tessellate`].

use crate::error::{CurveError, Field, Loc};
use glam::DVec3;

/// Largest accepted magnitude of any coordinate, weight, knot or parameter. Far below
/// `f64::MAX` (1.8e308) so that differences, products with weights and squared lengths of
/// accepted values stay finite.
pub const MAX_MAGNITUDE: f64 = 1e150;

/// Largest sample count of one curve (vertex counts are 32-bit on the GPU).
pub const MAX_SAMPLES_PER_CURVE: u64 = u32::MAX as u64;

/// A finite number of acceptable magnitude.
pub fn number(loc: Loc, value: f64) -> Result<f64, CurveError> {
    if !value.is_finite() {
        return Err(CurveError::NonFinite { loc, value });
    }
    if value.abs() > MAX_MAGNITUDE {
        return Err(CurveError::TooLarge {
            loc,
            value,
            limit: MAX_MAGNITUDE,
        });
    }
    Ok(value)
}

/// A list of numbers: not empty, each finite.
pub fn numbers(field: Field, values: &[f64]) -> Result<(), CurveError> {
    if values.is_empty() {
        return Err(CurveError::EmptyField { field });
    }
    for (i, &v) in values.iter().enumerate() {
        number(Loc::entry(field, i), v)?;
    }
    Ok(())
}

/// [`points`] of plane points, which have their dimension by type: each coordinate
/// finite; z is 0.
pub fn plane_points(field: Field, raw: &[[f64; 2]]) -> Result<Vec<DVec3>, CurveError> {
    if raw.is_empty() {
        return Err(CurveError::EmptyField { field });
    }
    raw.iter()
        .enumerate()
        .map(|(i, p)| {
            for (c, &v) in p.iter().enumerate() {
                number(Loc::coord(field, i, c), v)?;
            }
            Ok(DVec3::new(p[0], p[1], 0.0))
        })
        .collect()
}

/// A list of points (or tangents, or coefficients): not empty, 2 or 3 coordinates each,
/// all of dimension `dim` (or of the first entry's dimension when `dim` is `None`), finite.
/// Returns the dimension and the points with `z = 0` for 2D.
pub fn points(
    field: Field,
    raw: &[Vec<f64>],
    dim: Option<usize>,
) -> Result<(usize, Vec<DVec3>), CurveError> {
    let first = raw.first().ok_or(CurveError::EmptyField { field })?;
    let expected = dim.unwrap_or(first.len());
    let mut out = Vec::with_capacity(raw.len());
    for (i, p) in raw.iter().enumerate() {
        if p.len() != 2 && p.len() != 3 {
            return Err(CurveError::BadDimension {
                field,
                index: i,
                found: p.len(),
            });
        }
        if p.len() != expected {
            return Err(CurveError::MixedDimension {
                field,
                index: i,
                expected,
                found: p.len(),
            });
        }
        for (c, &v) in p.iter().enumerate() {
            number(Loc::coord(field, i, c), v)?;
        }
        out.push(DVec3::new(p[0], p[1], p.get(2).copied().unwrap_or(0.0)));
    }
    Ok((expected, out))
}

/// At least `needed` entries.
pub fn at_least(
    field: Field,
    found: usize,
    needed: usize,
    reason: &'static str,
) -> Result<(), CurveError> {
    if found < needed {
        return Err(CurveError::TooFew {
            field,
            found,
            needed,
            reason,
        });
    }
    Ok(())
}

/// Exactly `expected` entries.
pub fn count(
    field: Field,
    found: usize,
    expected: usize,
    rule: &'static str,
) -> Result<(), CurveError> {
    if found != expected {
        return Err(CurveError::CountMismatch {
            field,
            found,
            expected,
            rule,
        });
    }
    Ok(())
}

/// A degree given as a JSON number: a positive integer.
pub fn degree(value: f64) -> Result<usize, CurveError> {
    if !(value.is_finite() && value >= 1.0 && value.fract() == 0.0 && value <= u32::MAX as f64) {
        return Err(CurveError::BadDegree { value });
    }
    Ok(value as usize)
}

/// Degree `p ≥ 1` with at least `p + 1` control points.
pub fn degree_fits(degree: usize, n_points: usize) -> Result<(), CurveError> {
    if degree == 0 {
        return Err(CurveError::BadDegree { value: 0.0 });
    }
    if n_points < degree + 1 {
        return Err(CurveError::DegreeTooHigh {
            degree,
            needed: degree + 1,
            found: n_points,
        });
    }
    Ok(())
}

/// A knot vector for degree `p` and `n_points = m + 1` control points: length `m + p + 2`,
/// finite, non-decreasing, multiplicity at most `p + 1`, non-empty domain `[t_p, t_{m+1}]`.
pub fn knot_vector(knots: &[f64], degree: usize, n_points: usize) -> Result<(), CurveError> {
    numbers(Field::Knots, knots)?;
    count(
        Field::Knots,
        knots.len(),
        n_points + degree + 1,
        "points + degree + 1",
    )?;
    for i in 1..knots.len() {
        if knots[i] < knots[i - 1] {
            return Err(CurveError::DecreasingKnots {
                index: i,
                value: knots[i],
                previous: knots[i - 1],
            });
        }
    }
    let mut first = 0;
    while first < knots.len() {
        let run = knots[first..]
            .iter()
            .take_while(|&&u| u == knots[first])
            .count();
        if run > degree + 1 {
            return Err(CurveError::KnotMultiplicity {
                first,
                value: knots[first],
                multiplicity: run,
                max: degree + 1,
            });
        }
        first += run;
    }
    let (start, end) = (knots[degree], knots[n_points]);
    if start >= end {
        return Err(CurveError::EmptyDomain {
            field: Field::Knots,
            start,
            end,
        });
    }
    Ok(())
}

/// One positive finite weight per point.
pub fn weights(weights: &[f64], n_points: usize) -> Result<(), CurveError> {
    numbers(Field::Weights, weights)?;
    count(
        Field::Weights,
        weights.len(),
        n_points,
        "one weight per point",
    )?;
    for (i, &w) in weights.iter().enumerate() {
        if w <= 0.0 {
            return Err(CurveError::NonPositiveWeight { index: i, value: w });
        }
    }
    Ok(())
}

/// Finite, strictly increasing parameters, one per point.
pub fn increasing_params(field: Field, params: &[f64], n_points: usize) -> Result<(), CurveError> {
    numbers(field, params)?;
    count(field, params.len(), n_points, "one parameter per point")?;
    for i in 1..params.len() {
        if params[i] <= params[i - 1] {
            return Err(CurveError::NotIncreasing {
                field,
                index: i,
                value: params[i],
                previous: params[i - 1],
            });
        }
    }
    Ok(())
}

/// Catmull–Rom alpha in [0, 1].
pub fn alpha(value: f64) -> Result<f64, CurveError> {
    if !(0.0..=1.0).contains(&value) {
        return Err(CurveError::BadAlpha { value });
    }
    Ok(value)
}

/// Catmull–Rom knots built by summing intervals increase strictly and stay finite: an
/// interval that rounding loses (or a sum that overflows) would make a segment of zero
/// length, which no evaluation can divide by.
pub fn knots_increase(points: &[DVec3], knots: &[f64], alpha: f64) -> Result<(), CurveError> {
    match knots
        .windows(2)
        .position(|w| !(w[1] > w[0] && w[1].is_finite()))
    {
        Some(index) => Err(CurveError::LostKnotInterval {
            index,
            interval: crate::cpu::catmull_rom::knot_interval(
                points[index],
                points[index + 1],
                alpha,
            ),
            param: knots[index],
            alpha,
        }),
        None => Ok(()),
    }
}

/// No two consecutive equal points (a zero knot interval) when alpha > 0.
pub fn distinct_consecutive(points: &[DVec3], alpha: f64) -> Result<(), CurveError> {
    if let Some(index) = points.windows(2).position(|w| w[0] == w[1])
        && alpha > 0.0
    {
        return Err(CurveError::CoincidentPoints { index, alpha });
    }
    Ok(())
}

/// A domain `[a, b]`, finite, `a < b`.
pub fn domain(values: &[f64]) -> Result<(f64, f64), CurveError> {
    if values.len() != 2 {
        return Err(CurveError::BadDomain {
            found: values.len(),
        });
    }
    let a = number(Loc::entry(Field::Domain, 0), values[0])?;
    let b = number(Loc::entry(Field::Domain, 1), values[1])?;
    if a >= b {
        return Err(CurveError::EmptyDomain {
            field: Field::Domain,
            start: a,
            end: b,
        });
    }
    Ok((a, b))
}

/// A sample count given as a JSON number: an integer in `2..=MAX_SAMPLES_PER_CURVE`.
pub fn samples(value: f64) -> Result<u32, CurveError> {
    if !(value.is_finite()
        && value.fract() == 0.0
        && value >= 2.0
        && value <= MAX_SAMPLES_PER_CURVE as f64)
    {
        return Err(CurveError::BadSamples {
            value,
            max: MAX_SAMPLES_PER_CURVE,
        });
    }
    Ok(value as u32)
}
