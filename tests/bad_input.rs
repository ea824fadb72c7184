//! Malformed scene input: every validation rule of `src/validate.rs` and every
//! `CurveError` variant that scene input can reach, each row pinning the exact error
//! variant (with the curve index and the field/index data it carries) and the full
//! message. Then direct API cases, tessellation requests, and a property test feeding
//! mutated scene files into the loader.

use curvetess::cpu::bspline::BSpline;
use curvetess::tessellate::{self, Request, SampleError, TessellateError};
use curvetess::validate::{MAX_MAGNITUDE, MAX_SAMPLES_PER_CURVE};
use curvetess::{Curve, CurveError as C, CurveKind as K, Field as F, Loc, Scene, SceneError as S};
use glam::DVec3;
use proptest::prelude::*;

/// One malformed scene: its text, a predicate (a `matches!`) on the error, and the full
/// message.
struct Row {
    name: &'static str,
    json: &'static str,
    check: fn(&S) -> bool,
    message: &'static str,
}

/// `rows![ "name": json => pattern (if guard)?, "message"; ... ]`
macro_rules! rows {
    ($($name:literal : $json:expr => $pat:pat $(if $guard:expr)?, $msg:expr;)*) => {
        vec![$(Row {
            name: $name,
            json: $json,
            check: |e: &S| matches!(e, $pat $(if $guard)?),
            message: $msg,
        },)*]
    };
}

fn table() -> Vec<Row> {
    rows![
        // ---- kind and fields -------------------------------------------------------
        "missing kind":
            r#"{"curves": [{"points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: None, source: C::MissingKind },
            "curves[0]: missing field `kind` (one of bezier, rational_bezier, bspline, nurbs, hermite, catmull_rom, polynomial, lagrange)";
        "kind null":
            r#"{"curves": [{"kind": null, "points": [[0, 0], [1, 1]]}]}"#
            => S::Json { path, .. } if path == "curves[0].kind",
            "curves[0].kind: invalid type: null, expected a curve kind name such as \"bezier\" at line 1 column 25";
        "trailing text after the scene":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}]} x"#
            => S::Json { path, .. } if path == "scene",
            "scene: trailing characters at line 1 column 62";
        "a second scene after the first":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}]}{"curves": []}"#
            => S::Json { path, .. } if path == "scene",
            "scene: trailing characters at line 1 column 61";
        "scene written as a list":
            r#"[16, [{"kind": "bezier", "points": [[0, 0], [1, 1]]}]]"#
            => S::Json { path, .. } if path == "scene",
            "scene: invalid type: sequence, expected a scene object such as {\"curves\": [...]} at line 1 column 0";
        "curve written as a list":
            r#"{"curves": [["bezier", [[0, 0], [1, 1]]]]}"#
            => S::Json { path, .. } if path == "curves[0]",
            "curves[0]: invalid type: sequence, expected a curve object such as {\"kind\": \"bezier\", \"points\": [[0, 0], [1, 1]]} at line 1 column 12";
        "unknown kind":
            r#"{"curves": [{"kind": "splin", "points": [[0, 0], [1, 1]]}]}"#
            => S::Json { path, .. } if path == "curves[0].kind",
            "curves[0].kind: kind `splin` is unknown (one of bezier, rational_bezier, bspline, nurbs, hermite, catmull_rom, polynomial, lagrange) at line 1 column 28";
        "kind in the wrong case":
            r#"{"curves": [{"kind": "Bezier", "points": [[0, 0], [1, 1]]}]}"#
            => S::Json { path, .. } if path == "curves[0].kind",
            "curves[0].kind: kind `Bezier` is unknown (one of bezier, rational_bezier, bspline, nurbs, hermite, catmull_rom, polynomial, lagrange) at line 1 column 29";
        "unknown field (typo weight)":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1]], "weight": [1, 1]}]}"#
            => S::Json { path, .. } if path == "curves[0].weight",
            "curves[0].weight: unknown field `weight`, expected one of `kind`, `points`, `weights`, `degree`, `knots`, `params`, `tangents`, `alpha`, `coefficients`, `domain`, `samples` at line 1 column 76";
        "unknown top-level field":
            r#"{"curve": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}]}"#
            => S::Json { path, .. } if path == "curve",
            "curve: unknown field `curve`, expected one of `samples`, `curves`, `shapes`, `clips`, `groups`, `masks`, `view_box` at line 1 column 8";
        "duplicate field":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]], "kind": "bspline"}]}"#
            => S::Json { path, .. } if path == "curves[0]",
            "curves[0]: duplicate field `kind` at line 1 column 65";
        "knots on a bezier":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]], "knots": [0, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::UnexpectedField { field: F::Knots, kind: K::Bezier } },
            "curves[0] (bezier): field `knots` does not apply to kind `bezier`";
        "weights on a bspline":
            r#"{"curves": [{"kind": "bspline", "degree": 1, "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]], "weights": [1, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::UnexpectedField { field: F::Weights, kind: K::Bspline } },
            "curves[0] (bspline): field `weights` does not apply to kind `bspline`";
        "alpha on a hermite":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0], [1, 1]], "tangents": [[1, 0], [1, 0]], "alpha": 0.5}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::UnexpectedField { field: F::Alpha, kind: K::Hermite } },
            "curves[0] (hermite): field `alpha` does not apply to kind `hermite`";
        "points on a polynomial":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::UnexpectedField { field: F::Points, kind: K::Polynomial } },
            "curves[0] (polynomial): field `points` does not apply to kind `polynomial`";
        "bezier without points":
            r#"{"curves": [{"kind": "bezier"}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::MissingField { field: F::Points, kind: K::Bezier } },
            "curves[0] (bezier): missing field `points` (kind `bezier` needs it)";
        "rational_bezier without weights":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::RationalBezier), source: C::MissingField { field: F::Weights, kind: K::RationalBezier } },
            "curves[0] (rational_bezier): missing field `weights` (kind `rational_bezier` needs it)";
        "bspline without degree":
            r#"{"curves": [{"kind": "bspline", "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::MissingField { field: F::Degree, kind: K::Bspline } },
            "curves[0] (bspline): missing field `degree` (kind `bspline` needs it)";
        "bspline without knots":
            r#"{"curves": [{"kind": "bspline", "degree": 1, "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::MissingField { field: F::Knots, kind: K::Bspline } },
            "curves[0] (bspline): missing field `knots` (kind `bspline` needs it)";
        "nurbs without weights":
            r#"{"curves": [{"kind": "nurbs", "degree": 1, "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Nurbs), source: C::MissingField { field: F::Weights, kind: K::Nurbs } },
            "curves[0] (nurbs): missing field `weights` (kind `nurbs` needs it)";
        "hermite without tangents":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::MissingField { field: F::Tangents, kind: K::Hermite } },
            "curves[0] (hermite): missing field `tangents` (kind `hermite` needs it)";
        "hermite without params":
            r#"{"curves": [{"kind": "hermite", "points": [[0, 0], [1, 1]], "tangents": [[1, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::MissingField { field: F::Params, kind: K::Hermite } },
            "curves[0] (hermite): missing field `params` (kind `hermite` needs it)";
        "catmull_rom without points":
            r#"{"curves": [{"kind": "catmull_rom", "alpha": 0.5}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::MissingField { field: F::Points, kind: K::CatmullRom } },
            "curves[0] (catmull_rom): missing field `points` (kind `catmull_rom` needs it)";
        "polynomial without coefficients":
            r#"{"curves": [{"kind": "polynomial", "domain": [0, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::MissingField { field: F::Coefficients, kind: K::Polynomial } },
            "curves[0] (polynomial): missing field `coefficients` (kind `polynomial` needs it)";
        "lagrange without params":
            r#"{"curves": [{"kind": "lagrange", "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::MissingField { field: F::Params, kind: K::Lagrange } },
            "curves[0] (lagrange): missing field `params` (kind `lagrange` needs it)";
        // ---- empty lists -----------------------------------------------------------
        "empty points":
            r#"{"curves": [{"kind": "bezier", "points": []}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::EmptyField { field: F::Points } },
            "curves[0] (bezier): `points` is empty";
        "empty knots":
            r#"{"curves": [{"kind": "bspline", "degree": 1, "knots": [], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::EmptyField { field: F::Knots } },
            "curves[0] (bspline): `knots` is empty";
        "empty weights":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1]], "weights": []}]}"#
            => S::Curve { index: 0, kind: Some(K::RationalBezier), source: C::EmptyField { field: F::Weights } },
            "curves[0] (rational_bezier): `weights` is empty";
        "empty params (hermite)":
            r#"{"curves": [{"kind": "hermite", "params": [], "points": [[0, 0], [1, 1]], "tangents": [[1, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::EmptyField { field: F::Params } },
            "curves[0] (hermite): `params` is empty";
        "empty params (lagrange)":
            r#"{"curves": [{"kind": "lagrange", "params": [], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::EmptyField { field: F::Params } },
            "curves[0] (lagrange): `params` is empty";
        "empty tangents":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0], [1, 1]], "tangents": []}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::EmptyField { field: F::Tangents } },
            "curves[0] (hermite): `tangents` is empty";
        "empty coefficients":
            r#"{"curves": [{"kind": "polynomial", "coefficients": []}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::EmptyField { field: F::Coefficients } },
            "curves[0] (polynomial): `coefficients` is empty";
        // ---- dimensions ------------------------------------------------------------
        "1D point":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::BadDimension { field: F::Points, index: 1, found: 1 } },
            "curves[0] (bezier): points[1] has 1 coordinates; points have 2 or 3";
        "4D point":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0, 0, 0], [1, 1, 1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::BadDimension { field: F::Points, index: 0, found: 4 } },
            "curves[0] (bezier): points[0] has 4 coordinates; points have 2 or 3";
        "0D point":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[]]}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::BadDimension { field: F::Points, index: 0, found: 0 } },
            "curves[0] (catmull_rom): points[0] has 0 coordinates; points have 2 or 3";
        "mixed 2D then 3D":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1], [2, 2, 2]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::MixedDimension { field: F::Points, index: 2, expected: 2, found: 3 } },
            "curves[0] (bezier): points[2] has 3 coordinates but the curve is 2D (from its first point); all points of a curve share one dimension";
        "mixed 3D then 2D":
            r#"{"curves": [{"kind": "lagrange", "params": [0, 1], "points": [[0, 0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::MixedDimension { field: F::Points, index: 1, expected: 3, found: 2 } },
            "curves[0] (lagrange): points[1] has 2 coordinates but the curve is 3D (from its first point); all points of a curve share one dimension";
        "3D tangents of a 2D hermite":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0], [1, 1]], "tangents": [[1, 0, 0], [1, 0, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::MixedDimension { field: F::Tangents, index: 0, expected: 2, found: 3 } },
            "curves[0] (hermite): tangents[0] has 3 coordinates but the curve is 2D (from its first point); all points of a curve share one dimension";
        "2D tangent of a 3D hermite":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0, 0], [1, 1, 1]], "tangents": [[1, 0, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::MixedDimension { field: F::Tangents, index: 1, expected: 3, found: 2 } },
            "curves[0] (hermite): tangents[1] has 2 coordinates but the curve is 3D (from its first point); all points of a curve share one dimension";
        "1D tangent":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0], [1, 1]], "tangents": [[1, 0], [1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::BadDimension { field: F::Tangents, index: 1, found: 1 } },
            "curves[0] (hermite): tangents[1] has 1 coordinates; points have 2 or 3";
        "4D coefficient":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0, 0, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::BadDimension { field: F::Coefficients, index: 0, found: 4 } },
            "curves[0] (polynomial): coefficients[0] has 4 coordinates; points have 2 or 3";
        // ---- too few points --------------------------------------------------------
        "bezier with 1 point":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::TooFew { field: F::Points, found: 1, needed: 2, reason: " (degree ≥ 1)" } },
            "curves[0] (bezier): `points` has 1 entries but at least 2 are needed (degree ≥ 1)";
        "rational_bezier with 1 point":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0]], "weights": [1]}]}"#
            => S::Curve { index: 0, kind: Some(K::RationalBezier), source: C::TooFew { field: F::Points, found: 1, needed: 2, reason: " (degree ≥ 1)" } },
            "curves[0] (rational_bezier): `points` has 1 entries but at least 2 are needed (degree ≥ 1)";
        "hermite with 1 point":
            r#"{"curves": [{"kind": "hermite", "params": [0], "points": [[0, 0]], "tangents": [[1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::TooFew { field: F::Points, found: 1, needed: 2, reason: " (one segment)" } },
            "curves[0] (hermite): `points` has 1 entries but at least 2 are needed (one segment)";
        "lagrange with 1 point":
            r#"{"curves": [{"kind": "lagrange", "params": [0], "points": [[0, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::TooFew { field: F::Points, found: 1, needed: 2, reason: " (degree ≥ 1)" } },
            "curves[0] (lagrange): `points` has 1 entries but at least 2 are needed (degree ≥ 1)";
        "catmull_rom with 1 point":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::TooFew { field: F::Points, found: 1, needed: 2, reason: " (one segment)" } },
            "curves[0] (catmull_rom): `points` has 1 entries but at least 2 are needed (one segment)";
        // ---- weights ---------------------------------------------------------------
        "too few weights (rational_bezier)":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1], [2, 0]], "weights": [1, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::RationalBezier), source: C::CountMismatch { field: F::Weights, found: 2, expected: 3, rule: "one weight per point" } },
            "curves[0] (rational_bezier): `weights` has 2 entries but 3 are required (one weight per point)";
        "too many weights (nurbs)":
            r#"{"curves": [{"kind": "nurbs", "degree": 1, "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]], "weights": [1, 1, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Nurbs), source: C::CountMismatch { field: F::Weights, found: 3, expected: 2, rule: "one weight per point" } },
            "curves[0] (nurbs): `weights` has 3 entries but 2 are required (one weight per point)";
        "zero weight":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1], [2, 0]], "weights": [1, 0, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::RationalBezier), source: C::NonPositiveWeight { index: 1, value: 0.0 } },
            "curves[0] (rational_bezier): weights[1] = 0 is not positive";
        "negative weight":
            r#"{"curves": [{"kind": "nurbs", "degree": 1, "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]], "weights": [1, -0.5]}]}"#
            => S::Curve { index: 0, kind: Some(K::Nurbs), source: C::NonPositiveWeight { index: 1, value: -0.5 } },
            "curves[0] (nurbs): weights[1] = -0.5 is not positive";
        "negative zero weight":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1]], "weights": [-0.0, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::RationalBezier), source: C::NonPositiveWeight { index: 0, value } } if value.is_sign_negative() && *value == 0.0,
            "curves[0] (rational_bezier): weights[0] = -0 is not positive";
        // ---- degree ----------------------------------------------------------------
        "degree 0":
            r#"{"curves": [{"kind": "bspline", "degree": 0, "knots": [0, 1, 2], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::BadDegree { value: 0.0 } },
            "curves[0] (bspline): degree = 0 is not an integer from 1 to 4294967295";
        "degree 2.5":
            r#"{"curves": [{"kind": "nurbs", "degree": 2.5, "knots": [0, 0, 0, 1, 1, 1], "points": [[0, 0], [1, 1], [2, 0]], "weights": [1, 1, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Nurbs), source: C::BadDegree { value: 2.5 } },
            "curves[0] (nurbs): degree = 2.5 is not an integer from 1 to 4294967295";
        "negative degree":
            r#"{"curves": [{"kind": "bspline", "degree": -1, "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::BadDegree { value: -1.0 } },
            "curves[0] (bspline): degree = -1 is not an integer from 1 to 4294967295";
        "degree as a string":
            r#"{"curves": [{"kind": "bspline", "degree": "3", "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]]}]}"#
            => S::Json { path, .. } if path == "curves[0].degree",
            "curves[0].degree: invalid type: string \"3\", expected f64 at line 1 column 45";
        "degree too high for the points":
            r#"{"curves": [{"kind": "bspline", "degree": 3, "knots": [0, 0, 0, 0, 1, 1, 1], "points": [[0, 0], [1, 1], [2, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::DegreeTooHigh { degree: 3, needed: 4, found: 3 } },
            "curves[0] (bspline): degree = 3 needs at least 4 control points but `points` has 3";
        // ---- knots -----------------------------------------------------------------
        "too few knots":
            r#"{"curves": [{"kind": "bspline", "degree": 2, "knots": [0, 0, 0, 1, 1], "points": [[0, 0], [1, 1], [2, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::CountMismatch { field: F::Knots, found: 5, expected: 6, rule: "points + degree + 1" } },
            "curves[0] (bspline): `knots` has 5 entries but 6 are required (points + degree + 1)";
        "too many knots":
            r#"{"curves": [{"kind": "nurbs", "degree": 1, "knots": [0, 0, 0.5, 1, 1], "points": [[0, 0], [1, 1]], "weights": [1, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Nurbs), source: C::CountMismatch { field: F::Knots, found: 5, expected: 4, rule: "points + degree + 1" } },
            "curves[0] (nurbs): `knots` has 5 entries but 4 are required (points + degree + 1)";
        "decreasing knots":
            r#"{"curves": [{"kind": "bspline", "degree": 2, "knots": [0, 0, 0, 0.7, 0.5, 1, 1, 1], "points": [[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::DecreasingKnots { index: 4, value: 0.5, previous: 0.7 } },
            "curves[0] (bspline): knots[4] = 0.5 is less than knots[3] = 0.7 (knots must not decrease)";
        "interior knot multiplicity above p + 1":
            r#"{"curves": [{"kind": "bspline", "degree": 1, "knots": [0, 0, 0.5, 0.5, 0.5, 1], "points": [[0, 0], [1, 1], [2, 0], [3, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::KnotMultiplicity { first: 2, value: 0.5, multiplicity: 3, max: 2 } },
            "curves[0] (bspline): knot 0.5 at knots[2] has multiplicity 3, more than degree + 1 = 2";
        "start knot multiplicity above p + 1":
            r#"{"curves": [{"kind": "bspline", "degree": 2, "knots": [0, 0, 0, 0, 1, 1, 1], "points": [[0, 0], [1, 1], [2, 0], [3, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::KnotMultiplicity { first: 0, value: 0.0, multiplicity: 4, max: 3 } },
            "curves[0] (bspline): knot 0 at knots[0] has multiplicity 4, more than degree + 1 = 3";
        "end knot multiplicity above p + 1":
            r#"{"curves": [{"kind": "nurbs", "degree": 2, "knots": [0, 0, 0, 1, 1, 1, 1], "points": [[0, 0], [1, 1], [2, 0], [3, 1]], "weights": [1, 1, 1, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Nurbs), source: C::KnotMultiplicity { first: 3, value: 1.0, multiplicity: 4, max: 3 } },
            "curves[0] (nurbs): knot 1 at knots[3] has multiplicity 4, more than degree + 1 = 3";
        "empty knot domain (degree 1)":
            r#"{"curves": [{"kind": "bspline", "degree": 1, "knots": [0, 1, 1, 2], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::EmptyDomain { field: F::Knots, start: 1.0, end: 1.0 } },
            "curves[0] (bspline): the parameter domain [1, 1] from `knots` is empty";
        "all knots equal within the domain":
            r#"{"curves": [{"kind": "bspline", "degree": 2, "knots": [0, 1, 2, 2, 2, 3, 4], "points": [[0, 0], [1, 1], [2, 0], [3, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::EmptyDomain { field: F::Knots, start: 2.0, end: 2.0 } },
            "curves[0] (bspline): the parameter domain [2, 2] from `knots` is empty";
        // ---- params ----------------------------------------------------------------
        "hermite equal params":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1, 1], "points": [[0, 0], [1, 1], [2, 0]], "tangents": [[1, 0], [1, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::NotIncreasing { field: F::Params, index: 2, value: 1.0, previous: 1.0 } },
            "curves[0] (hermite): params[2] = 1 is not greater than params[1] = 1 (params must increase strictly)";
        "hermite decreasing params":
            r#"{"curves": [{"kind": "hermite", "params": [0, 2, 1], "points": [[0, 0], [1, 1], [2, 0]], "tangents": [[1, 0], [1, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::NotIncreasing { field: F::Params, index: 2, value: 1.0, previous: 2.0 } },
            "curves[0] (hermite): params[2] = 1 is not greater than params[1] = 2 (params must increase strictly)";
        "lagrange equal params":
            r#"{"curves": [{"kind": "lagrange", "params": [0.5, 0.5], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::NotIncreasing { field: F::Params, index: 1, value: 0.5, previous: 0.5 } },
            "curves[0] (lagrange): params[1] = 0.5 is not greater than params[0] = 0.5 (params must increase strictly)";
        "lagrange decreasing params":
            r#"{"curves": [{"kind": "lagrange", "params": [0, 1, 3, 2], "points": [[0, 0], [1, 1], [2, 0], [3, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::NotIncreasing { field: F::Params, index: 3, value: 2.0, previous: 3.0 } },
            "curves[0] (lagrange): params[3] = 2 is not greater than params[2] = 3 (params must increase strictly)";
        "hermite param count":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0], [1, 1], [2, 0]], "tangents": [[1, 0], [1, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::CountMismatch { field: F::Params, found: 2, expected: 3, rule: "one parameter per point" } },
            "curves[0] (hermite): `params` has 2 entries but 3 are required (one parameter per point)";
        "lagrange param count":
            r#"{"curves": [{"kind": "lagrange", "params": [0, 1, 2], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::CountMismatch { field: F::Params, found: 3, expected: 2, rule: "one parameter per point" } },
            "curves[0] (lagrange): `params` has 3 entries but 2 are required (one parameter per point)";
        "hermite tangent count":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1, 2], "points": [[0, 0], [1, 1], [2, 0]], "tangents": [[1, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::CountMismatch { field: F::Tangents, found: 2, expected: 3, rule: "one tangent per point" } },
            "curves[0] (hermite): `tangents` has 2 entries but 3 are required (one tangent per point)";
        // ---- Catmull–Rom -----------------------------------------------------------
        "alpha -0.1":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1, 1]], "alpha": -0.1}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::BadAlpha { value: -0.1 } },
            "curves[0] (catmull_rom): alpha = -0.1 is outside [0, 1] (0 uniform, 0.5 centripetal, 1 chordal)";
        "alpha 1.5":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1, 1]], "alpha": 1.5}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::BadAlpha { value: 1.5 } },
            "curves[0] (catmull_rom): alpha = 1.5 is outside [0, 1] (0 uniform, 0.5 centripetal, 1 chordal)";
        "coincident points, alpha 0.5":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1, 1], [1, 1], [2, 0]], "alpha": 0.5}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::CoincidentPoints { index: 1, alpha: 0.5 } },
            "curves[0] (catmull_rom): points[1] and points[2] coincide, which gives a zero knot interval for alpha = 0.5 (use alpha = 0 or remove the duplicate)";
        "coincident points, default alpha":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0, 0], [0, 0, 0], [1, 1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::CoincidentPoints { index: 0, alpha: 0.5 } },
            "curves[0] (catmull_rom): points[0] and points[1] coincide, which gives a zero knot interval for alpha = 0.5 (use alpha = 0 or remove the duplicate)";
        "coincident last points, alpha 1":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1, 1], [2, 0], [2, 0]], "alpha": 1}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::CoincidentPoints { index: 2, alpha: 1.0 } },
            "curves[0] (catmull_rom): points[2] and points[3] coincide, which gives a zero knot interval for alpha = 1 (use alpha = 0 or remove the duplicate)";
        // ---- polynomial domain -----------------------------------------------------
        "domain with 1 entry":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "domain": [0]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::BadDomain { found: 1 } },
            "curves[0] (polynomial): `domain` has 1 entries; it must be [start, end]";
        "domain with 3 entries":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "domain": [0, 1, 2]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::BadDomain { found: 3 } },
            "curves[0] (polynomial): `domain` has 3 entries; it must be [start, end]";
        "empty domain list":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "domain": []}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::BadDomain { found: 0 } },
            "curves[0] (polynomial): `domain` has 0 entries; it must be [start, end]";
        "domain [1, 1]":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "domain": [1, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::EmptyDomain { field: F::Domain, start: 1.0, end: 1.0 } },
            "curves[0] (polynomial): the parameter domain [1, 1] from `domain` is empty";
        "domain [2, 1]":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "domain": [2, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::EmptyDomain { field: F::Domain, start: 2.0, end: 1.0 } },
            "curves[0] (polynomial): the parameter domain [2, 1] from `domain` is empty";
        // ---- samples ---------------------------------------------------------------
        "curve samples 1":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]], "samples": 1}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::BadSamples { value: 1.0, max: MAX_SAMPLES_PER_CURVE } },
            "curves[0] (bezier): samples = 1 is not an integer between 2 and 4294967295";
        "curve samples 2.5":
            r#"{"curves": [{"kind": "lagrange", "params": [0, 1], "points": [[0, 0], [1, 1]], "samples": 2.5}]}"#
            => S::Curve { index: 0, kind: Some(K::Lagrange), source: C::BadSamples { value: 2.5, max: MAX_SAMPLES_PER_CURVE } },
            "curves[0] (lagrange): samples = 2.5 is not an integer between 2 and 4294967295";
        "curve samples -3":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "samples": -3}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::BadSamples { value: -3.0, max: MAX_SAMPLES_PER_CURVE } },
            "curves[0] (polynomial): samples = -3 is not an integer between 2 and 4294967295";
        "curve samples 1e30":
            r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1, 1]], "samples": 1e30}]}"#
            => S::Curve { index: 0, kind: Some(K::CatmullRom), source: C::BadSamples { value: 1e30, max: MAX_SAMPLES_PER_CURVE } },
            "curves[0] (catmull_rom): samples = 1e30 is not an integer between 2 and 4294967295";
        "curve samples one above the maximum":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]], "samples": 4294967296}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::BadSamples { value: 4294967296.0, max: MAX_SAMPLES_PER_CURVE } },
            "curves[0] (bezier): samples = 4294967296 is not an integer between 2 and 4294967295";
        "top-level samples 1":
            r#"{"samples": 1, "curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}]}"#
            => S::Samples(C::BadSamples { value: 1.0, max: MAX_SAMPLES_PER_CURVE }),
            "samples = 1 is not an integer between 2 and 4294967295";
        "top-level samples 0.5":
            r#"{"samples": 0.5, "curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}]}"#
            => S::Samples(C::BadSamples { value: 0.5, max: MAX_SAMPLES_PER_CURVE }),
            "samples = 0.5 is not an integer between 2 and 4294967295";
        "top-level samples as a string":
            r#"{"samples": "8", "curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}]}"#
            => S::Json { path, .. } if path == "samples",
            "samples: invalid type: string \"8\", expected f64 at line 1 column 15";
        // ---- numbers that overflow f64 (serde path) --------------------------------
        "1e400 in knots of curve 1":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}, {"kind": "bspline", "degree": 1, "points": [[0, 0], [1, 1], [2, 0]], "knots": [0, 0, 0.5, 1, 1e400]}]}"#
            => S::Json { path, .. } if path == "curves[1].knots[4]",
            "curves[1].knots[4]: number out of range at line 1 column 158";
        "1e400 in points":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1e400, 1]]}]}"#
            => S::Json { path, .. } if path == "curves[0].points[1][0]",
            "curves[0].points[1][0]: number out of range at line 1 column 56";
        "-1e400 in weights":
            r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1]], "weights": [1, -1e400]}]}"#
            => S::Json { path, .. } if path == "curves[0].weights[1]",
            "curves[0].weights[1]: number out of range at line 1 column 89";
        "1e400 samples":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]], "samples": 1e400}]}"#
            => S::Json { path, .. } if path == "curves[0].samples",
            "curves[0].samples: number out of range at line 1 column 75";
        // ---- wrong JSON types ------------------------------------------------------
        "points as a string":
            r#"{"curves": [{"kind": "bezier", "points": "abc"}]}"#
            => S::Json { path, .. } if path == "curves[0].points",
            "curves[0].points: invalid type: string \"abc\", expected a sequence at line 1 column 46";
        "curves as an object":
            r#"{"curves": {"kind": "bezier", "points": [[0, 0], [1, 1]]}}"#
            => S::Json { path, .. } if path == "curves",
            "curves: invalid type: map, expected a sequence at line 1 column 11";
        "point as an object":
            r#"{"curves": [{"kind": "bezier", "points": [{"x": 0, "y": 0}, [1, 1]]}]}"#
            => S::Json { path, .. } if path == "curves[0].points[0]",
            "curves[0].points[0]: invalid type: map, expected a sequence at line 1 column 42";
        "coordinate as a string":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, "1"]]}]}"#
            => S::Json { path, .. } if path == "curves[0].points[1][1]",
            "curves[0].points[1][1]: invalid type: string \"1\", expected f64 at line 1 column 57";
        "coordinate null":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, null]]}]}"#
            => S::Json { path, .. } if path == "curves[0].points[1][1]",
            "curves[0].points[1][1]: invalid type: null, expected f64 at line 1 column 58";
        "knots as an object":
            r#"{"curves": [{"kind": "bspline", "degree": 1, "points": [[0, 0], [1, 1]], "knots": {"0": 0}}]}"#
            => S::Json { path, .. } if path == "curves[0].knots",
            "curves[0].knots: invalid type: map, expected a sequence at line 1 column 82";
        // ---- JSON syntax -----------------------------------------------------------
        "missing comma":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1 1]]}]}"#
            => S::Json { path, .. } if path == "curves[0].points[1]",
            "curves[0].points[1]: expected `,` or `]` at line 1 column 54";
        "truncated inside a point":
            "{\"curves\": [{\"kind\": \"bezier\", \"points\": [[0, 0], [1,"
            => S::Json { path, .. } if path == "curves[0].points[1]",
            "curves[0].points[1]: EOF while parsing a value at line 1 column 53";
        "truncated inside the kind":
            "{\"curves\": [{\"kind\": \"bez"
            => S::Json { path, .. } if path == "curves[0].kind",
            "curves[0].kind: EOF while parsing a string at line 1 column 25";
        "truncated after the curves list opens":
            "{\"curves\": [\n  {\"kind\": \"bezier\", \"points\": [[0, 0], [1, 1]]},\n"
            => S::Json { path, .. } if path == "curves",
            "curves: EOF while parsing a value at line 3 column 0";
        "empty file":
            ""
            => S::Json { path, .. } if path == "scene",
            "scene: EOF while parsing a value at line 1 column 0";
        // ---- no curves -------------------------------------------------------------
        "empty scene {}":
            "{}"
            => S::NoCurves,
            "curves: the scene has no curves and no shapes";
        "empty curves list":
            r#"{"curves": []}"#
            => S::NoCurves,
            "curves: the scene has no curves and no shapes";
        "curves null, samples given":
            r#"{"samples": 8, "curves": null}"#
            => S::NoCurves,
            "curves: the scene has no curves and no shapes";
        // ---- magnitude -------------------------------------------------------------
        "point coordinate 1e200":
            r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1e200, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bezier), source: C::TooLarge { loc: Loc { field: F::Points, index: Some(1), component: Some(0) }, value: 1e200, limit: MAX_MAGNITUDE } },
            "curves[0] (bezier): points[1][0] = 1e200 is larger in magnitude than the limit 1e150";
        "knot -1.5e151":
            r#"{"curves": [{"kind": "bspline", "degree": 1, "knots": [-1.5e151, 0, 1, 1], "points": [[0, 0], [1, 1]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Bspline), source: C::TooLarge { loc: Loc { field: F::Knots, index: Some(0), component: None }, value: -1.5e151, limit: MAX_MAGNITUDE } },
            "curves[0] (bspline): knots[0] = -1.5e151 is larger in magnitude than the limit 1e150";
        "weight 1e200":
            r#"{"curves": [{"kind": "nurbs", "degree": 1, "knots": [0, 0, 1, 1], "points": [[0, 0], [1, 1]], "weights": [1, 1e200]}]}"#
            => S::Curve { index: 0, kind: Some(K::Nurbs), source: C::TooLarge { loc: Loc { field: F::Weights, index: Some(1), component: None }, value: 1e200, limit: MAX_MAGNITUDE } },
            "curves[0] (nurbs): weights[1] = 1e200 is larger in magnitude than the limit 1e150";
        "param 1e200":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1e200], "points": [[0, 0], [1, 1]], "tangents": [[1, 0], [1, 0]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::TooLarge { loc: Loc { field: F::Params, index: Some(1), component: None }, value: 1e200, limit: MAX_MAGNITUDE } },
            "curves[0] (hermite): params[1] = 1e200 is larger in magnitude than the limit 1e150";
        "tangent 1e200":
            r#"{"curves": [{"kind": "hermite", "params": [0, 1], "points": [[0, 0, 0], [1, 1, 1]], "tangents": [[1, 0, 0], [1, 0, 1e200]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Hermite), source: C::TooLarge { loc: Loc { field: F::Tangents, index: Some(1), component: Some(2) }, value: 1e200, limit: MAX_MAGNITUDE } },
            "curves[0] (hermite): tangents[1][2] = 1e200 is larger in magnitude than the limit 1e150";
        "coefficient 1e200":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [0, -1e200]]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::TooLarge { loc: Loc { field: F::Coefficients, index: Some(1), component: Some(1) }, value: -1e200, limit: MAX_MAGNITUDE } },
            "curves[0] (polynomial): coefficients[1][1] = -1e200 is larger in magnitude than the limit 1e150";
        "domain -1e200":
            r#"{"curves": [{"kind": "polynomial", "coefficients": [[0, 0], [1, 1]], "domain": [-1e200, 1]}]}"#
            => S::Curve { index: 0, kind: Some(K::Polynomial), source: C::TooLarge { loc: Loc { field: F::Domain, index: Some(0), component: None }, value: -1e200, limit: MAX_MAGNITUDE } },
            "curves[0] (polynomial): domain[0] = -1e200 is larger in magnitude than the limit 1e150";
        // ---- the curve index is the right one --------------------------------------
        "error in curve 3 of 5":
            r#"{"samples": 16, "curves": [
                {"kind": "bezier", "points": [[0, 0], [1, 1]]},
                {"kind": "catmull_rom", "points": [[0, 0], [1, 1], [2, 0]]},
                {"kind": "lagrange", "params": [0, 1], "points": [[0, 0], [1, 1]]},
                {"kind": "nurbs", "degree": 2, "knots": [0, 0, 0, 0.5, 0.4, 1, 1, 1], "points": [[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]], "weights": [1, 1, 1, 1, 1]},
                {"kind": "polynomial", "coefficients": [[0, 0], [1, 1]]}
            ]}"#
            => S::Curve { index: 3, kind: Some(K::Nurbs), source: C::DecreasingKnots { index: 4, value: 0.4, previous: 0.5 } },
            "curves[3] (nurbs): knots[4] = 0.4 is less than knots[3] = 0.5 (knots must not decrease)";
        "JSON error in curve 3 of 5":
            r#"{"curves": [
  {"kind": "bezier", "points": [[0, 0], [1, 1]]},
  {"kind": "bezier", "points": [[0, 0], [1, 1]]},
  {"kind": "bezier", "points": [[0, 0], [1, 1]]},
  {"kind": "bspline", "degree": 1, "knots": [0, 0, 1, 1e999], "points": [[0, 0], [1, 1]]},
  {"kind": "bezier", "points": [[0, 0], [1, 1]]}
]}"#
            => S::Json { path, .. } if path == "curves[3].knots[3]",
            "curves[3].knots[3]: number out of range at line 5 column 59";
    ]
}

#[test]
fn malformed_scenes_report_the_exact_error() {
    let rows = table();
    assert!(rows.len() >= 45, "only {} rows", rows.len());
    let mut failures = Vec::new();
    for row in &rows {
        match Scene::from_json(row.json) {
            Ok(_) => failures.push(format!("{}: accepted", row.name)),
            Err(e) => {
                if !(row.check)(&e) {
                    failures.push(format!("{}: unexpected variant {e:?}", row.name));
                }
                let msg = e.to_string();
                if msg != row.message {
                    failures.push(format!(
                        "{}: message\n    actual:   {msg}\n    expected: {}",
                        row.name, row.message
                    ));
                }
                assert!(e.is_invalid_input(), "{}: not an input error", row.name);
            }
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn table_rows_are_distinct() {
    let rows = table();
    let mut names: Vec<_> = rows.iter().map(|r| r.name).collect();
    let mut inputs: Vec<_> = rows.iter().map(|r| r.json).collect();
    names.sort_unstable();
    inputs.sort_unstable();
    let n = rows.len();
    names.dedup();
    inputs.dedup();
    assert_eq!(names.len(), n, "duplicate row names");
    assert_eq!(inputs.len(), n, "duplicate row inputs");
}

/// Inputs next to the rejected ones that the rules accept.
#[test]
fn boundary_inputs_are_accepted() {
    let ok = [
        // alpha 0 (uniform) tolerates coincident consecutive points
        r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1, 1], [1, 1], [2, 0]], "alpha": 0}]}"#,
        // alpha at the ends of [0, 1]
        r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1, 1], [2, 0]], "alpha": 1}]}"#,
        // samples 2 and the maximum, written as floats
        r#"{"samples": 2.0, "curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]], "samples": 4294967295}]}"#,
        // degree written as a float, multiplicity exactly p + 1 in the interior
        r#"{"curves": [{"kind": "bspline", "degree": 1.0, "knots": [0, 0, 0.5, 0.5, 1, 1], "points": [[0, 0], [1, 1], [2, 0], [3, 1]]}]}"#,
        // unclamped knots
        r#"{"curves": [{"kind": "bspline", "degree": 2, "knots": [0, 1, 2, 3, 4, 5, 6], "points": [[0, 0], [1, 1], [2, 0], [3, 1]]}]}"#,
        // magnitudes exactly at the limit
        r#"{"curves": [{"kind": "bezier", "points": [[-1e150, 0], [1e150, 1e150]]}]}"#,
        // a constant polynomial, domain given
        r#"{"curves": [{"kind": "polynomial", "coefficients": [[1, 2, 3]], "domain": [-1, 1]}]}"#,
        // small positive weights
        r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1]], "weights": [1e-6, 1]}]}"#,
    ];
    for text in ok {
        let scene = Scene::from_json(text).unwrap_or_else(|e| panic!("{text}\n{e}"));
        let curves = scene.curve_list();
        let request = Request {
            samples: vec![8; curves.len()],
            derivatives: 2,
            ..Default::default()
        };
        tessellate::tessellate(&curves, &request).unwrap_or_else(|e| panic!("{text}\n{e}"));
    }
}

/// A weight ratio of 1e300 is valid input; positions and first derivatives stay finite,
/// the second derivative (~ratio²) overflows and is reported, not written.
#[test]
fn tiny_weight_overflows_only_the_second_derivative() {
    let scene = Scene::from_json(
        r#"{"curves": [{"kind": "rational_bezier", "points": [[0, 0], [1, 1]], "weights": [1e-300, 1]}]}"#,
    )
    .unwrap();
    let curves = scene.curve_list();
    for derivatives in [0, 1] {
        let request = Request {
            samples: vec![8],
            derivatives,
            ..Default::default()
        };
        tessellate::tessellate(&curves, &request).unwrap();
    }
    let request = Request {
        samples: vec![8],
        derivatives: 2,
        ..Default::default()
    };
    let e = tessellate::tessellate(&curves, &request).unwrap_err();
    assert_eq!(
        e,
        TessellateError::NonFinite {
            curve: 0,
            t: 0.0,
            quantity: "second derivative"
        }
    );
    assert_eq!(
        e.to_string(),
        "curves[0]: the second derivative at t = 0 overflowed f64"
    );
}

// ---- direct API ---------------------------------------------------------------------

fn pts2() -> Vec<Vec<f64>> {
    vec![vec![0.0, 0.0], vec![1.0, 1.0]]
}

#[test]
fn api_nan_point() {
    let e = Curve::bezier(vec![vec![f64::NAN, 0.0], vec![1.0, 1.0]]).unwrap_err();
    assert!(
        matches!(e, C::NonFinite { loc: Loc { field: F::Points, index: Some(0), component: Some(0) }, value } if value.is_nan()),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "points[0][0] is NaN, not a finite number");
}

#[test]
fn api_infinite_knot() {
    let e = Curve::bspline(1, vec![0.0, 0.0, 1.0, f64::INFINITY], pts2()).unwrap_err();
    assert!(
        matches!(e, C::NonFinite { loc: Loc { field: F::Knots, index: Some(3), component: None }, value } if value == f64::INFINITY),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "knots[3] is inf, not a finite number");

    let e = Curve::bspline(1, vec![f64::NEG_INFINITY, 0.0, 1.0, 1.0], pts2()).unwrap_err();
    assert!(
        matches!(e, C::NonFinite { loc: Loc { field: F::Knots, index: Some(0), component: None }, value } if value == f64::NEG_INFINITY),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "knots[0] is -inf, not a finite number");
}

#[test]
fn api_nurbs_non_finite() {
    let knots = vec![0.0, 0.0, 1.0, 1.0];
    let e = Curve::nurbs(1, knots.clone(), pts2(), vec![1.0, f64::INFINITY]).unwrap_err();
    assert!(
        matches!(e, C::NonFinite { loc: Loc { field: F::Weights, index: Some(1), component: None }, value } if value == f64::INFINITY),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "weights[1] is inf, not a finite number");

    let e = Curve::nurbs(1, knots, pts2(), vec![f64::NAN, 1.0]).unwrap_err();
    assert!(
        matches!(e, C::NonFinite { loc: Loc { field: F::Weights, index: Some(0), component: None }, value } if value.is_nan()),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "weights[0] is NaN, not a finite number");

    let e = Curve::nurbs(1, vec![0.0, 0.0, f64::NAN, 1.0], pts2(), vec![1.0, 1.0]).unwrap_err();
    assert!(
        matches!(e, C::NonFinite { loc: Loc { field: F::Knots, index: Some(2), component: None }, value } if value.is_nan()),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "knots[2] is NaN, not a finite number");
}

#[test]
fn api_other_non_finite_inputs() {
    let e = Curve::hermite(vec![0.0, f64::NAN], pts2(), pts2()).unwrap_err();
    assert!(
        matches!(
            e,
            C::NonFinite {
                loc: Loc {
                    field: F::Params,
                    index: Some(1),
                    component: None
                },
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "params[1] is NaN, not a finite number");

    let e = Curve::hermite(
        vec![0.0, 1.0],
        pts2(),
        vec![vec![1.0, 0.0], vec![0.0, f64::INFINITY]],
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            C::NonFinite {
                loc: Loc {
                    field: F::Tangents,
                    index: Some(1),
                    component: Some(1)
                },
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "tangents[1][1] is inf, not a finite number");

    let e = Curve::polynomial(pts2(), [0.0, f64::INFINITY]).unwrap_err();
    assert!(
        matches!(
            e,
            C::NonFinite {
                loc: Loc {
                    field: F::Domain,
                    index: Some(1),
                    component: None
                },
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "domain[1] is inf, not a finite number");

    let e = Curve::lagrange(
        vec![0.0, 1.0],
        vec![vec![0.0, 0.0], vec![1.0, 1.0, f64::NAN]],
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            C::MixedDimension {
                field: F::Points,
                index: 1,
                expected: 2,
                found: 3
            }
        ),
        "{e:?}"
    );

    let e = Curve::catmull_rom(pts2(), f64::NAN).unwrap_err();
    assert!(
        matches!(e, C::BadAlpha { value } if value.is_nan()),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "alpha = NaN is outside [0, 1] (0 uniform, 0.5 centripetal, 1 chordal)"
    );

    let e = Curve::bspline(0, vec![0.0, 1.0, 2.0], pts2()).unwrap_err();
    assert!(matches!(e, C::BadDegree { value: 0.0 }), "{e:?}");
    assert_eq!(
        e.to_string(),
        "degree = 0 is not an integer from 1 to 4294967295"
    );
}

fn clamped_quadratic() -> BSpline<DVec3> {
    BSpline::new(
        2,
        vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        vec![
            DVec3::ZERO,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
        ],
    )
    .unwrap()
}

#[test]
fn api_insert_knot_outside_domain() {
    let b = clamped_quadratic();
    for t in [1.5, -0.5, 1.0 + f64::EPSILON] {
        let e = b.insert_knot(t).unwrap_err();
        assert!(
            matches!(e, C::InsertOutsideDomain { value, start: 0.0, end: 1.0 } if value == t),
            "{e:?}"
        );
    }
    assert_eq!(
        b.insert_knot(1.5).unwrap_err().to_string(),
        "cannot insert knot 1.5 outside the domain [0, 1]"
    );
    let e = b.insert_knot(f64::NAN).unwrap_err();
    assert!(
        matches!(e, C::InsertOutsideDomain { value, .. } if value.is_nan()),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "cannot insert knot NaN outside the domain [0, 1]"
    );
}

#[test]
fn api_insert_knot_above_multiplicity() {
    let b = clamped_quadratic();
    let e = b.insert_knot(0.0).unwrap_err();
    assert!(
        matches!(
            e,
            C::InsertAboveMultiplicity {
                value: 0.0,
                multiplicity: 3,
                degree: 2
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "cannot insert knot 0: it already has multiplicity 3 > degree 2"
    );
    // An interior knot can be inserted up to multiplicity p + 1, not beyond.
    let b = b.insert_knot(0.5).unwrap().insert_knot(0.5).unwrap();
    assert_eq!(b.multiplicity(0.5), 2);
    let b = b.insert_knot(0.5).unwrap();
    assert_eq!(b.multiplicity(0.5), 3);
    let e = b.insert_knot(0.5).unwrap_err();
    assert!(
        matches!(
            e,
            C::InsertAboveMultiplicity {
                value: 0.5,
                multiplicity: 3,
                degree: 2
            }
        ),
        "{e:?}"
    );
}

#[test]
fn api_bspline_new_validates_knots() {
    let pts = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
    let e = BSpline::new(2, vec![0.0, 0.0, 0.0, 1.0, 1.0], pts.clone()).unwrap_err();
    assert!(
        matches!(
            e,
            C::CountMismatch {
                field: F::Knots,
                found: 5,
                expected: 6,
                ..
            }
        ),
        "{e:?}"
    );
    let e = BSpline::new(3, vec![0.0; 7], pts.clone()).unwrap_err();
    assert!(
        matches!(
            e,
            C::DegreeTooHigh {
                degree: 3,
                needed: 4,
                found: 3
            }
        ),
        "{e:?}"
    );
    let e = BSpline::new(0, vec![0.0, 1.0, 2.0, 3.0], pts).unwrap_err();
    assert!(matches!(e, C::BadDegree { value: 0.0 }), "{e:?}");
}

// ---- tessellation requests ----------------------------------------------------------

fn three_curves() -> Vec<Curve> {
    vec![
        Curve::bezier(pts2()).unwrap(),
        Curve::catmull_rom(vec![vec![0.0, 0.0], vec![1.0, 1.0], vec![2.0, 0.0]], 0.5).unwrap(),
        Curve::lagrange(vec![0.0, 1.0], pts2()).unwrap(),
    ]
}

#[test]
fn tessellate_too_few_sample_entries() {
    let curves = three_curves();
    let request = Request {
        samples: vec![8, 8],
        ..Default::default()
    };
    let e = tessellate::tessellate(&curves, &request).unwrap_err();
    assert_eq!(
        e,
        TessellateError::Samples(SampleError::CountMismatch {
            curves: 3,
            samples: 2
        })
    );
    assert_eq!(e.to_string(), "2 sample counts given for 3 curves");

    let e = tessellate::tessellate(&curves, &Request::default()).unwrap_err();
    assert!(matches!(
        e,
        TessellateError::Samples(SampleError::CountMismatch {
            curves: 3,
            samples: 0
        })
    ));
}

#[test]
fn tessellate_samples_below_two() {
    let curves = three_curves();
    for (samples, curve, n) in [(vec![8, 1, 8], 1, 1), (vec![0, 8, 8], 0, 0)] {
        let request = Request {
            samples,
            ..Default::default()
        };
        let e = tessellate::tessellate(&curves, &request).unwrap_err();
        assert_eq!(
            e,
            TessellateError::Samples(SampleError::TooFew { curve, samples: n })
        );
        assert_eq!(
            e.to_string(),
            format!("curves[{curve}]: samples = {n} is below 2")
        );
    }
}

#[test]
fn tessellate_derivatives_3() {
    let curves = three_curves();
    let request = Request {
        samples: vec![8; 3],
        derivatives: 3,
        ..Default::default()
    };
    let e = tessellate::tessellate(&curves, &request).unwrap_err();
    assert_eq!(e, TessellateError::BadDerivatives(3));
    assert_eq!(
        e.to_string(),
        "derivatives = 3: only 0, 1 or 2 are supported"
    );
}

#[test]
fn tessellate_output_over_budget_fails_before_allocating() {
    // 3 × (2^32 − 1) vertices × 80 bytes ≈ 1 TB: if anything were allocated first, this
    // test would abort, not return an error.
    let curves = three_curves();
    let request = Request {
        samples: vec![u32::MAX; 3],
        derivatives: 2,
        ..Default::default()
    };
    let vertices = 3 * u32::MAX as u64;
    let bytes = vertices * 80;
    let e = tessellate::tessellate(&curves, &request).unwrap_err();
    assert_eq!(
        e,
        TessellateError::OutputTooLarge {
            vertices,
            bytes,
            limit: tessellate::DEFAULT_MAX_OUTPUT_BYTES
        }
    );
    assert_eq!(
        e.to_string(),
        "the output would be 12884901885 vertices (1030792150800 bytes), more than the limit of 4294967296 bytes"
    );
    assert_eq!(tessellate::check_request(&curves, &request), Err(e));
}

#[test]
fn tessellate_budget_boundary() {
    let curves = three_curves();
    // 3 × 4 vertices × (8 + 24) bytes = 384 bytes with positions only.
    let mut request = Request {
        samples: vec![4; 3],
        derivatives: 0,
        max_output_bytes: 384,
    };
    let t = tessellate::tessellate(&curves, &request).unwrap();
    assert_eq!(t.params.len(), 12);
    request.max_output_bytes = 383;
    let e = tessellate::tessellate(&curves, &request).unwrap_err();
    assert_eq!(
        e,
        TessellateError::OutputTooLarge {
            vertices: 12,
            bytes: 384,
            limit: 383
        }
    );
    assert_eq!(
        e.to_string(),
        "the output would be 12 vertices (384 bytes), more than the limit of 383 bytes"
    );
}

#[test]
fn tessellate_overflow_is_an_error() {
    // Valid input whose Newton coefficients overflow: params 1e-300 apart, points 1e150
    // apart.
    let curves = vec![
        Curve::bezier(pts2()).unwrap(),
        Curve::lagrange(vec![0.0, 1e-300], vec![vec![0.0, 0.0], vec![1e150, 0.0]]).unwrap(),
    ];
    let request = Request {
        samples: vec![4, 4],
        ..Default::default()
    };
    let e = tessellate::tessellate(&curves, &request).unwrap_err();
    assert!(
        matches!(e, TessellateError::NonFinite { curve: 1, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with("curves[1]: the point at t = "),
        "{e}"
    );
}

// ---- property test: mutated scene files ---------------------------------------------

const SCENE_3D: &str = r#"{"samples": 12, "curves": [
  {"kind": "bezier", "points": [[0, 0, 0], [1, 2, 1], [3, 1, -1]]},
  {"kind": "rational_bezier", "points": [[1, 0, 0], [1, 1, 0], [0, 1, 1]], "weights": [1, 0.7, 1]},
  {"kind": "bspline", "degree": 2, "knots": [0, 0, 0, 0.5, 1, 1, 1], "points": [[0, 0, 0], [1, 1, 0], [2, 0, 1], [3, 1, 1]]},
  {"kind": "nurbs", "degree": 1, "knots": [0, 0, 1, 2, 2], "points": [[0, 0, 0], [1, 1, 1], [2, 0, 2]], "weights": [1, 2, 1], "samples": 5},
  {"kind": "hermite", "params": [0, 1, 2.5], "points": [[0, 0, 0], [1, 1, 1], [2, 0, 0]], "tangents": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
  {"kind": "catmull_rom", "points": [[0, 0, 0], [1, 1, 0], [2, 1, 1], [3, 0, 1]], "alpha": 1},
  {"kind": "polynomial", "coefficients": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], "domain": [-1, 2]},
  {"kind": "lagrange", "params": [0, 0.3, 1], "points": [[0, 0, 0], [1, 1, 1], [2, 0, 2]]}
]}"#;

const NASTY_NUMBERS: &[&str] = &[
    "1e400",
    "-1e400",
    "1e200",
    "1e150",
    "-1e150",
    "1.0000001e150",
    "1e-300",
    "1e-320",
    "-0",
    "0",
    "-1",
    "-3",
    "2.5",
    "0.5",
    "1",
    "2",
    "1e30",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999999",
    "NaN",
    "nan",
    "Infinity",
    "-Infinity",
    "1e",
    "--1",
    "0x10",
    "\"1\"",
    "null",
    "[]",
    "[1, 2, 3, 4]",
];

/// Byte ranges of the number tokens of a JSON text.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'-' || b[i].is_ascii_digit() {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b"+-.eE".contains(&b[i])) {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}

#[derive(Clone, Debug)]
enum Mutation {
    Truncate(usize),
    ReplaceByte(usize, u8),
    ReplaceNumber(usize, usize),
    DeleteRange(usize, usize),
    DuplicateRange(usize, usize),
}

fn apply(text: &str, mutations: &[Mutation]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        let n = bytes.len().max(1);
        match *m {
            Mutation::Truncate(at) => bytes.truncate(at % n),
            Mutation::ReplaceByte(at, b) => {
                if !bytes.is_empty() {
                    bytes[at % n] = b;
                }
            }
            Mutation::ReplaceNumber(which, value) => {
                let s = String::from_utf8_lossy(&bytes).into_owned();
                let spans = number_spans(&s);
                if !spans.is_empty() {
                    let (a, b) = spans[which % spans.len()];
                    let mut out = s[..a].to_string();
                    out.push_str(NASTY_NUMBERS[value % NASTY_NUMBERS.len()]);
                    out.push_str(&s[b..]);
                    bytes = out.into_bytes();
                }
            }
            Mutation::DeleteRange(at, len) => {
                let a = at % n;
                let b = (a + len).min(bytes.len());
                bytes.drain(a..b);
            }
            Mutation::DuplicateRange(at, len) => {
                let a = at % n;
                let b = (a + len).min(bytes.len());
                let copy = bytes[a..b].to_vec();
                bytes.splice(b..b, copy);
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => any::<usize>().prop_map(Mutation::Truncate),
        3 => (any::<usize>(), prop_oneof![
            Just(b'0'), Just(b'9'), Just(b'-'), Just(b'.'), Just(b'e'), Just(b','),
            Just(b'['), Just(b']'), Just(b'{'), Just(b'}'), Just(b'"'), Just(b':'),
            Just(b' '), any::<u8>(),
        ]).prop_map(|(at, b)| Mutation::ReplaceByte(at, b)),
        6 => (any::<usize>(), any::<usize>()).prop_map(|(w, v)| Mutation::ReplaceNumber(w, v)),
        1 => (any::<usize>(), 1usize..40).prop_map(|(a, l)| Mutation::DeleteRange(a, l)),
        1 => (any::<usize>(), 1usize..40).prop_map(|(a, l)| Mutation::DuplicateRange(a, l)),
    ]
}

/// Loads a (possibly malformed) scene; an accepted scene must tessellate to finite
/// values or be refused with a `TessellateError`.
fn load_and_tessellate(text: &str) {
    match Scene::from_json(text) {
        Err(e) => {
            // Rendering the message must not panic either (it does index arithmetic).
            let msg = e.to_string();
            assert!(!msg.is_empty());
            assert!(e.is_invalid_input());
        }
        Ok(scene) => {
            let curves = scene.curve_list();
            assert_eq!(scene.sample_counts(None).len(), curves.len());
            let request = Request {
                samples: vec![8; curves.len()],
                derivatives: 2,
                ..Default::default()
            };
            match tessellate::tessellate(&curves, &request) {
                Ok(t) => {
                    assert_eq!(t.params.len(), 8 * curves.len());
                    assert_eq!(t.points.len(), t.params.len());
                    assert_eq!(t.d1.len(), t.params.len());
                    assert_eq!(t.d2.len(), t.params.len());
                    for (i, c) in curves.iter().enumerate() {
                        let (a, b) = c.domain();
                        assert!(a < b && a.is_finite() && b.is_finite());
                        let r = t.range(i);
                        assert_eq!(t.params[r.start], a);
                        assert_eq!(t.params[r.end - 1], b);
                    }
                    assert!(t.params.iter().all(|p| p.is_finite()));
                    assert!(t.points.iter().all(|p| p.is_finite()));
                    assert!(t.d1.iter().all(|p| p.is_finite()));
                    assert!(t.d2.iter().all(|p| p.is_finite()));
                }
                Err(e) => {
                    assert!(
                        matches!(e, TessellateError::NonFinite { .. }),
                        "only evaluation overflow is expected here: {e:?}"
                    );
                    let _ = e.to_string();
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 768, ..ProptestConfig::default() })]

    #[test]
    fn mutated_default_scene_never_panics(mutations in prop::collection::vec(mutation(), 1..4)) {
        load_and_tessellate(&apply(curvetess::scene::DEFAULT_SCENE_JSON, &mutations));
    }

    #[test]
    fn mutated_3d_scene_never_panics(mutations in prop::collection::vec(mutation(), 1..4)) {
        load_and_tessellate(&apply(SCENE_3D, &mutations));
    }

    #[test]
    fn many_number_replacements_never_panic(
        replacements in prop::collection::vec((any::<usize>(), any::<usize>()), 1..12)
    ) {
        let mutations: Vec<_> = replacements
            .into_iter()
            .map(|(w, v)| Mutation::ReplaceNumber(w, v))
            .collect();
        load_and_tessellate(&apply(SCENE_3D, &mutations));
    }
}

#[test]
fn unmutated_scenes_load_and_tessellate() {
    load_and_tessellate(curvetess::scene::DEFAULT_SCENE_JSON);
    load_and_tessellate(SCENE_3D);
    assert!(Scene::from_json(SCENE_3D).is_ok());
}

#[test]
fn weights_of_any_magnitude_reach_the_kernels_in_range() {
    // Weights are scale-invariant: all 1e-300 is the same curve as all 1, and must not
    // round to zero in f32 (0/0 for every vertex).
    use curvetess::counterparts as kernels;
    use curvetess::packing::batch;
    let points = vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]];
    let knots = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let unit = [
        Curve::rational_bezier(points.clone(), vec![1.0, 0.5, 1.0]).unwrap(),
        Curve::nurbs(2, knots.clone(), points.clone(), vec![1.0, 0.5, 1.0]).unwrap(),
    ];
    let reference = kernels::run_batch(&batch::pack::<f32>(&unit, &[9, 9]).unwrap(), 2);
    for scale in [1e-300, 2f64.powi(-1000), 1e-40, 1e30, 2f64.powi(450), 1e140] {
        let curves = vec![
            Curve::rational_bezier(points.clone(), vec![scale, scale * 0.5, scale]).unwrap(),
            Curve::nurbs(
                2,
                knots.clone(),
                points.clone(),
                vec![scale, scale * 0.5, scale],
            )
            .unwrap(),
        ];
        let out = kernels::run_batch(&batch::pack::<f32>(&curves, &[9, 9]).unwrap(), 2);
        if scale.log2().fract() == 0.0 {
            // A power-of-two scaling changes no bit of what the kernels compute.
            assert_eq!(out, reference, "weights × {scale:e}");
        }
        let rows = |o: &kernels::Outputs<f32>| {
            [
                o.positions.clone(),
                o.first_derivatives.clone(),
                o.second_derivatives.clone(),
            ]
            .concat()
        };
        for (a, b) in rows(&out).iter().zip(&rows(&reference)) {
            for k in 0..4 {
                assert!(a[k].is_finite(), "weights × {scale:e}: {a:?}");
                assert!(
                    (a[k] - b[k]).abs() <= 1e-5,
                    "weights × {scale:e}: {a:?} {b:?}"
                );
            }
        }
    }
}

#[test]
fn weights_beyond_the_precision_are_refused_naming_the_curve_and_weight() {
    use curvetess::packing::batch::{self, PackError};
    let points = vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]];
    let curves = vec![
        Curve::bezier(points.clone()).unwrap(),
        Curve::rational_bezier(points.clone(), vec![1e30, 1.0, 1e-30]).unwrap(),
    ];
    let e = batch::pack::<f32>(&curves, &[5, 5]).unwrap_err();
    assert!(
        matches!(
            e,
            PackError::WeightRange {
                curve: 1,
                index: 2,
                precision: "f32",
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "curves[1] (rational_bezier): weights[2] is 1.000e-60 times the largest weight, less than f32 holds (2.351e-38)"
    );
    // f64 holds the ratio.
    let packed = batch::pack::<f64>(&curves, &[5, 5]).unwrap();
    let out = curvetess::counterparts::run_batch(&packed, 2);
    assert!(out.positions.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn pack_messages_name_their_precision_and_leave_advice_to_the_cli() {
    use curvetess::packing::batch;
    let curves = vec![Curve::bezier(vec![vec![0.0, 0.0], vec![1e39, 0.0]]).unwrap()];
    let e = batch::pack::<f32>(&curves, &[3]).unwrap_err().to_string();
    assert_eq!(
        e,
        "curves[0] (bezier): control point coordinate 1e39 does not fit in f32"
    );
    assert!(batch::pack::<f64>(&curves, &[3]).is_ok());
}

#[test]
fn user_text_in_messages_is_shortened_and_escaped() {
    let long = "x".repeat(50_000);
    let text =
        format!(r#"{{"curves": [{{"kind": "{long}\u0000y", "points": [[0, 0], [1, 1]]}}]}}"#);
    let e = Scene::from_json(&text).unwrap_err().to_string();
    let shown = format!("kind `{}…` is unknown", "x".repeat(60));
    assert!(e.starts_with(&format!("curves[0].kind: {shown}")), "{e}");
    assert!(e.len() < 400, "{} bytes", e.len());
    // A control character is shown escaped, never raw.
    let text = r#"{"curves": [{"kind": "be\u0000zier", "points": [[0, 0], [1, 1]]}]}"#;
    let e = Scene::from_json(text).unwrap_err().to_string();
    assert!(e.contains(r"kind `be\0zier` is unknown"), "{e}");
    assert!(!e.contains('\0'));
    // An unknown field of any length: shortened in the path and in the message.
    let text =
        format!(r#"{{"curves": [{{"kind": "bezier", "points": [[0, 0], [1, 1]], "{long}": 1}}]}}"#);
    let e = Scene::from_json(&text).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!(
            "curves[0].{}…: unknown field `{}…`",
            "x".repeat(60),
            "x".repeat(60)
        )),
        "{e}"
    );
    assert!(e.len() < 600, "{} bytes", e.len());
}

#[test]
fn a_byte_order_mark_before_the_scene_is_accepted() {
    let text = "\u{feff}{\"curves\": [{\"kind\": \"bezier\", \"points\": [[0, 0], [1, 1]]}]}";
    assert_eq!(Scene::from_json(text).unwrap().curves.len(), 1);
}

#[test]
fn catmull_rom_knots_that_stop_increasing_are_refused() {
    // A point at 1e39 makes the first centripetal interval 3.2e19; the unit intervals
    // after it vanish when added (t₂ − t₁ would be exactly 0).
    let text = r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [1e39, 0], [1e39, 1], [1e39, 2]]}]}"#;
    let e = Scene::from_json(text).unwrap_err();
    assert!(
        matches!(
            e,
            S::Curve {
                index: 0,
                source: C::LostKnotInterval { index: 1, .. },
                ..
            }
        ),
        "{e:?}"
    );
    let message = e.to_string();
    assert!(
        message.starts_with("curves[0] (catmull_rom): points[1] and points[2] are too close"),
        "{message}"
    );
    // Uniform parameters (alpha = 0) do not depend on the distances.
    let text = r#"{"curves": [{"kind": "catmull_rom", "alpha": 0, "points": [[0, 0], [1e39, 0], [1e39, 1], [1e39, 2]]}]}"#;
    assert!(Scene::from_json(text).is_ok());
}

#[test]
fn curves_below_the_precisions_normal_range_are_refused() {
    // A curve at 1e-35 in f32 lives in subnormals (or flushed zeros): refused, naming the
    // curve; f64 holds it. A tiny coordinate on a curve of ordinary size is harmless.
    use curvetess::packing::batch::{self, PackError};
    let tiny =
        vec![Curve::bezier(vec![vec![0.0, 0.0], vec![1e-35, 2e-35], vec![3e-35, 0.0]]).unwrap()];
    let e = batch::pack::<f32>(&tiny, &[5]).unwrap_err();
    assert!(
        matches!(
            e,
            PackError::BelowRange {
                curve: 0,
                precision: "f32",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("curves[0] (bezier): its largest coordinate 3.000e-35 is below 1.972e-31"),
        "{e}"
    );
    let out = curvetess::counterparts::run_batch(&batch::pack::<f64>(&tiny, &[5]).unwrap(), 0);
    assert!(
        (out.positions[2][0] - 1.25e-35).abs() < 1e-48,
        "{:?}",
        out.positions[2]
    );
    let ordinary = vec![Curve::bezier(vec![vec![0.0, 1e-42], vec![1.0, 1.0]]).unwrap()];
    assert!(batch::pack::<f32>(&ordinary, &[5]).is_ok());
    let zero = vec![Curve::bezier(vec![vec![0.0, 0.0], vec![0.0, 0.0]]).unwrap()];
    assert!(batch::pack::<f32>(&zero, &[5]).is_ok());
}

/// A jump (an interior knot repeated degree + 1 times between different points) keeps both
/// limits as vertices at the knot, left one first, on every backend and precision; the
/// polyline then stays within the tolerance of each part.
#[test]
fn a_jump_keeps_both_limits_on_every_backend() {
    let scene = r#"{"curves": [
        {"kind": "bspline", "degree": 2, "knots": [0,0,0,0.5,0.5,0.5,1,1,1],
         "points": [[0,0],[1,0],[2,0],[3,1],[4,1],[5,1]]},
        {"kind": "nurbs", "degree": 1, "knots": [0,0,0.25,0.25,0.75,0.75,1,1],
         "points": [[0,0],[1,1],[2,0],[3,1],[4,0],[5,1]], "weights": [1,2,1,3,1,1]}
    ]}"#;
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("jump.json");
    std::fs::write(&input, scene).unwrap();
    let curves: Vec<Curve> = Scene::from_json(scene)
        .unwrap()
        .curves
        .into_iter()
        .map(|c| c.curve)
        .collect();
    let backends: [&[&str]; 4] = [
        &["--backend", "cpu"],
        &["--backend", "cpu-parallel"],
        &["--backend", "gpu"],
        &["--backend", "gpu", "--precision", "f64"],
    ];
    for flags in backends {
        let out = dir.path().join("out.json");
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_curvetess"))
            .arg("tessellate")
            .arg(&input)
            .args(["--tolerance", "0.01", "-o"])
            .arg(&out)
            .args(flags)
            .status()
            .unwrap();
        assert!(status.success(), "{flags:?}");
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        for (i, curve) in curves.iter().enumerate() {
            let c = &v["curves"][i];
            let params: Vec<f64> = serde_json::from_value(c["params"].clone()).unwrap();
            let points: Vec<DVec3> = c["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| DVec3::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), 0.0))
                .collect();
            let jumps: Vec<f64> = if i == 0 { vec![0.5] } else { vec![0.25, 0.75] };
            for t in jumps {
                let at: Vec<usize> = (0..params.len()).filter(|&k| params[k] == t).collect();
                assert_eq!(
                    at.len(),
                    2,
                    "{flags:?} curves[{i}]: vertices at {t}: {params:?}"
                );
                let (left, right) = (points[at[0]], points[at[1]]);
                assert!(
                    (left - curve.eval_left(t)).length() < 1e-5
                        && (right - curve.eval(t)).length() < 1e-5,
                    "{flags:?} curves[{i}] at {t}: {left} then {right}"
                );
            }
            let dev = curvetess::adaptive::max_deviation(curve, &params, &points);
            assert!(dev <= 0.01, "{flags:?} curves[{i}]: deviation {dev}");
        }
    }
}

/// Derivatives f32 cannot hold are refused before anything runs, naming the curve and the
/// order; below the bound every written value is finite. Control points up to f32's
/// largest value and knot spans down to 1e-35, through cpu-parallel (the kernels'
/// arithmetic on the CPU) in both precisions.
#[test]
fn derivatives_beyond_the_precision_are_refused_and_the_rest_is_finite() {
    use curvetess::packing::batch::PackError;
    use curvetess::parallel;
    use curvetess::real::Precision;
    let mut refused = [0usize; 2];
    let mut accepted = 0usize;
    for (k, scale) in [1.0, 1e10, 1e30, 1e37, 1e38, 3.4e38]
        .into_iter()
        .enumerate()
    {
        for (j, span) in [0.5, 1e-10, 1e-19, 1e-30, 1e-35].into_iter().enumerate() {
            let s = if (k + j) % 2 == 0 { scale } else { -scale };
            let pts = vec![
                vec![0.0, 0.0],
                vec![s, 0.5 * s],
                vec![-s, s],
                vec![0.25 * s, -s],
                vec![s, s],
            ];
            let knots = vec![0.0, 0.0, 0.0, 0.0, span, 1.0, 1.0, 1.0, 1.0];
            let curves = [
                Curve::bezier(pts.clone()).unwrap(),
                Curve::bspline(3, knots.clone(), pts.clone()).unwrap(),
                Curve::nurbs(3, knots, pts, vec![1.0, 1e-3, 2.0, 1e3, 1.0]).unwrap(),
            ];
            for precision in [Precision::F32, Precision::F64] {
                for derivatives in [1u8, 2] {
                    for (i, c) in curves.iter().enumerate() {
                        let one = std::slice::from_ref(c);
                        match parallel::tessellate(one, &[9], precision, derivatives) {
                            Ok(t) => {
                                accepted += 1;
                                let values = t.points.iter().chain(&t.d1).chain(&t.d2);
                                assert!(
                                    values.clone().all(|v| v.is_finite()),
                                    "curve {i} at scale {scale:e}, span {span:e}, {precision:?}, d{derivatives}: {:?}",
                                    values.collect::<Vec<_>>()
                                );
                                assert_eq!(t.d1.len(), 9);
                                assert_eq!(t.d2.len(), if derivatives == 2 { 9 } else { 0 });
                            }
                            Err(PackError::DerivativeOutOfRange {
                                curve,
                                order,
                                bound,
                                ..
                            }) => {
                                assert_eq!(curve, 0);
                                assert!(order >= 1 && order <= derivatives);
                                assert!(bound > f32::MAX as f64 / 2.0);
                                refused[precision as usize % 2] += 1;
                            }
                            Err(e) => {
                                // Points that f32 cannot hold are refused by packing.
                                assert!(
                                    matches!(e, PackError::OutOfRange { .. }),
                                    "curve {i} at scale {scale:e}, span {span:e}: {e}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(
        accepted > 100 && refused.iter().sum::<usize>() > 20,
        "{accepted} {refused:?}"
    );
}

/// The same refusal through the CLI on the GPU, with the precision advice; f64 then holds
/// the short span's derivatives.
#[test]
fn gpu_refuses_derivatives_f32_cannot_hold() {
    let scene = r#"{"curves": [
        {"kind": "bezier", "points": [[-3.4e38, 0], [3.4e38, 1e30], [-3.4e38, 3e38]]}
    ]}"#;
    let short_span = r#"{"curves": [
        {"kind": "bspline", "degree": 3, "knots": [0,0,0,0,1e-30,1,1,1,1],
         "points": [[0,0],[1,1],[2,0],[3,1],[4,0]]}
    ]}"#;
    let dir = tempfile::tempdir().unwrap();
    let run = |text: &str, args: &[&str]| {
        let input = dir.path().join("scene.json");
        std::fs::write(&input, text).unwrap();
        let out = dir.path().join("out.json");
        let _ = std::fs::remove_file(&out);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_curvetess"))
            .arg("tessellate")
            .arg(&input)
            .args(["--samples", "5", "--backend", "gpu", "-o"])
            .arg(&out)
            .args(args)
            .output()
            .unwrap();
        let written = std::fs::read(&out).ok();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
            written,
        )
    };
    let (code, err, written) = run(scene, &["--derivatives", "1"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("curves[0] (bezier): its first derivative may reach")
            && err.contains("(use --precision f64)"),
        "{err}"
    );
    assert!(written.is_none());
    let (code, err, _) = run(short_span, &["--derivatives", "2"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("curves[0] (bspline): its second derivative"),
        "{err}"
    );
    for args in [
        &["--derivatives", "1"][..],
        &["--derivatives", "2", "--precision", "f64"],
    ] {
        let (code, err, written) = run(short_span, args);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        let v: serde_json::Value = serde_json::from_slice(&written.unwrap()).unwrap();
        let text = v.to_string();
        assert!(!text.contains("null"), "{args:?}: non-finite output {text}");
    }
}

/// Polynomial and Lagrange curves reach the kernels as Bézier pieces, converted in
/// double-double. Clustered Lagrange params and a degree-15 polynomial on a wide domain,
/// whose f64 conversion was hundreds to millions of times the kernels' bound off, now
/// convert to within rounding and come out within the bound of the reference in both
/// precisions. Where even the double-double solve certainly loses more than the f64
/// kernels' bound (10 geometric params from 1e-8 to 1: an interpolant of scale 5e30 whose
/// collocation system is conditioned far beyond 1/u), f64 packing refuses the curve, naming
/// it, and the f64 reference still tessellates it; f32's wider bound holds. Where the bound
/// is meaningless next to the curve's size (T_15 in f32), the packing refuses it too.
#[test]
fn conversions_that_break_the_kernel_bound_are_refused() {
    use curvetess::packing::batch::{self, PackError};
    use curvetess::parallel;
    use curvetess::real::Precision;
    let zigzag = |n: usize| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| vec![i as f64, if i % 2 == 0 { 0.0 } else { 1.0 }])
            .collect()
    };
    let clustered =
        Curve::lagrange(vec![0.0, 0.1, 0.100001, 0.100002, 0.9, 1.0], zigzag(6)).unwrap();
    let geometric = Curve::lagrange(
        (0..10)
            .map(|k| 1e-8 * 1e8f64.powf(k as f64 / 9.0))
            .collect(),
        zigzag(10),
    )
    .unwrap();
    let mut coefficients = vec![vec![0.0, 0.0]; 16];
    coefficients[0] = vec![0.0, 16.0];
    coefficients[1] = vec![1e-4, 0.0];
    coefficients[15] = vec![1e-60, 0.0];
    let wide = Curve::polynomial(coefficients, [-1e4, 1e4]).unwrap();
    // (t, T_15(t)) on [−1, 1]: its Bernstein coefficients are thousands of times its
    // values, so the f32 kernels' bound (a quarter of the curve's size) says nothing.
    let chebyshev = {
        let (mut previous, mut current) = (vec![1.0f64], vec![0.0, 1.0]);
        for _ in 1..15 {
            let mut next = vec![0.0; current.len() + 1];
            for (i, v) in current.iter().enumerate() {
                next[i + 1] += 2.0 * v;
            }
            for (i, v) in previous.iter().enumerate() {
                next[i] -= v;
            }
            (previous, current) = (current, next);
        }
        let coefficients = current
            .iter()
            .enumerate()
            .map(|(i, &y)| vec![if i == 1 { 1.0 } else { 0.0 }, y])
            .collect();
        Curve::polynomial(coefficients, [-1.0, 1.0]).unwrap()
    };
    let fine = Curve::lagrange(vec![0.0, 0.3, 0.5, 1.0], zigzag(4)).unwrap();
    let plain = Curve::polynomial(
        vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![0.5, -1.0]],
        [0.0, 3.0],
    )
    .unwrap();
    for (name, curve, refused_in) in [
        ("clustered", &clustered, &[][..]),
        ("geometric", &geometric, &[Precision::F64]),
        ("wide", &wide, &[]),
        ("chebyshev", &chebyshev, &[Precision::F32]),
        ("fine", &fine, &[]),
        ("plain", &plain, &[]),
    ] {
        let curves = [fine.clone(), curve.clone()];
        for precision in [Precision::F32, Precision::F64] {
            let result = parallel::tessellate(&curves, &[9, 9], precision, 0);
            if refused_in.contains(&precision) {
                match result {
                    Err(PackError::ConversionInaccurate {
                        curve,
                        error,
                        bound,
                        scale,
                        ..
                    }) => {
                        assert_eq!(curve, 1, "{name}");
                        assert!(
                            error > bound || bound > batch::MAX_RELATIVE_BOUND * scale,
                            "{name}: {error} {bound} {scale}"
                        );
                    }
                    other => panic!("{name} {precision:?}: {other:?}"),
                }
            } else {
                // Within the kernels' documented bound of the reference.
                let out = result.unwrap_or_else(|e| panic!("{name} {precision:?}: {e}"));
                for (v, &t) in out.params.iter().enumerate() {
                    let c = &curves[usize::from(v >= 9)];
                    let pw = c.to_bezier_pieces();
                    let controls: Vec<_> = pw.pieces.concat();
                    let bound = match precision {
                        Precision::F32 => batch::kernel_bound::<f32>(c, &controls, &pw.breaks),
                        Precision::F64 => batch::kernel_bound::<f64>(c, &controls, &pw.breaks),
                    };
                    let off = (out.points[v] - c.eval(t)).abs().max_element();
                    assert!(
                        off <= bound,
                        "{name} {precision:?} at {t}: {off:e} > {bound:e}"
                    );
                }
            }
        }
        // The f64 reference evaluates every kind in its own basis.
        let request = Request {
            samples: vec![9, 9],
            ..Default::default()
        };
        tessellate::tessellate(&curves, &request).unwrap();
    }
}
