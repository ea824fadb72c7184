//! Curves from the Rust 2D crates' paths (behind the features `kurbo` and `lyon`), and
//! flattening one curve with a callback in kurbo's style, for CPU users who want vertices
//! as they come rather than a [`crate::tessellate::Tessellation`].
//!
//! A path becomes one Bézier curve per segment, in order: lines of degree 1, quadratics
//! of degree 2, cubics of degree 3, and the closing line of a closed subpath where it has
//! length. A segment the model refuses (a non-finite coordinate) is named by its index in
//! that list, as `curves[i]` of a scene.
//!
//! ```
//! use curvetess::interop::{flatten, FlattenVertex};
//! let arc = curvetess::Curve::rational_bezier(
//!     vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]],
//!     vec![1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0],
//! )?;
//! let mut vertices = Vec::new();
//! flatten(&arc, 1e-3, |v: FlattenVertex| vertices.push(v.point))?;
//! // Every vertex on the unit circle, the polyline within 1e-3 of it.
//! assert!(vertices.iter().all(|p| (p.length() - 1.0).abs() < 1e-12));
//! assert!(vertices.len() > 4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::Curve;
use crate::adaptive::{AdaptiveError, tessellate_curve};
#[cfg(any(feature = "kurbo", feature = "lyon"))]
use crate::scene::SceneError;
use glam::DVec3;

/// One vertex handed to [`flatten`]'s callback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlattenVertex {
    /// The curve's parameter at the vertex.
    pub t: f64,
    /// The vertex, on the curve.
    pub point: DVec3,
    /// Whether the vertex starts a new polyline: the first vertex, and the right limit
    /// after a jump of a B-spline or NURBS curve (whose left limit, at the same `t`, ended
    /// the previous one).
    pub starts_polyline: bool,
}

/// Flattens `curve` adaptively: calls `callback` with each vertex, in order, such that
/// between consecutive vertices of a polyline the curve stays within `tolerance` (model
/// units) of the segment — the f64 reference's guarantee
/// ([`crate::adaptive::tessellate_curve`]).
pub fn flatten(
    curve: &Curve,
    tolerance: f64,
    mut callback: impl FnMut(FlattenVertex),
) -> Result<(), AdaptiveError> {
    let polyline = tessellate_curve(curve, 0, tolerance)?;
    let mut previous = None;
    for (&t, &point) in polyline.params.iter().zip(&polyline.points) {
        callback(FlattenVertex {
            t,
            point,
            starts_polyline: previous.is_none_or(|p| p == t),
        });
        previous = Some(t);
    }
    Ok(())
}

/// Bézier curves of 2D control points, named by their index on refusal.
#[cfg(any(feature = "kurbo", feature = "lyon"))]
fn curves_of(segments: impl IntoIterator<Item = Vec<[f64; 2]>>) -> Result<Vec<Curve>, SceneError> {
    segments
        .into_iter()
        .enumerate()
        .map(|(index, points)| {
            Curve::bezier(points.iter().map(|p| p.to_vec()).collect()).map_err(|source| {
                SceneError::Curve {
                    index,
                    kind: Some(crate::CurveKind::Bezier),
                    source,
                }
            })
        })
        .collect()
}

/// The segments of a kurbo path as Bézier curves (see the module docs).
///
/// ```
/// # #[cfg(feature = "kurbo")] {
/// let mut path = kurbo::BezPath::new();
/// path.move_to((0.0, 0.0));
/// path.quad_to((1.0, 2.0), (2.0, 0.0));
/// path.close_path();
/// let curves = curvetess::interop::from_kurbo(&path).unwrap();
/// assert_eq!(curves.iter().map(|c| c.degree()).collect::<Vec<_>>(), vec![2, 1]);
/// # }
/// ```
#[cfg(feature = "kurbo")]
pub fn from_kurbo(path: &kurbo::BezPath) -> Result<Vec<Curve>, SceneError> {
    use kurbo::PathSeg;
    let p = |q: kurbo::Point| [q.x, q.y];
    curves_of(path.segments().filter_map(|seg| match seg {
        PathSeg::Line(l) if l.p0 == l.p1 => None,
        PathSeg::Line(l) => Some(vec![p(l.p0), p(l.p1)]),
        PathSeg::Quad(q) => Some(vec![p(q.p0), p(q.p1), p(q.p2)]),
        PathSeg::Cubic(c) => Some(vec![p(c.p0), p(c.p1), p(c.p2), p(c.p3)]),
    }))
}

/// The segments of a lyon path as Bézier curves (see the module docs).
///
/// ```
/// # #[cfg(feature = "lyon")] {
/// use lyon_path::{Path, math::point};
/// let mut b = Path::builder();
/// b.begin(point(0.0, 0.0));
/// b.cubic_bezier_to(point(1.0, 2.0), point(2.0, 2.0), point(3.0, 0.0));
/// b.end(true);
/// let curves = curvetess::interop::from_lyon(&b.build()).unwrap();
/// assert_eq!(curves.iter().map(|c| c.degree()).collect::<Vec<_>>(), vec![3, 1]);
/// # }
/// ```
#[cfg(feature = "lyon")]
pub fn from_lyon(path: &lyon_path::Path) -> Result<Vec<Curve>, SceneError> {
    use lyon_path::Event;
    let p = |q: lyon_path::math::Point| [q.x as f64, q.y as f64];
    curves_of(path.iter().filter_map(|event| match event {
        Event::Begin { .. } => None,
        Event::Line { from, to } if from == to => None,
        Event::Line { from, to } => Some(vec![p(from), p(to)]),
        Event::Quadratic { from, ctrl, to } => Some(vec![p(from), p(ctrl), p(to)]),
        Event::Cubic {
            from,
            ctrl1,
            ctrl2,
            to,
        } => Some(vec![p(from), p(ctrl1), p(ctrl2), p(to)]),
        Event::End { last, first, close } if close && last != first => {
            Some(vec![p(last), p(first)])
        }
        Event::End { .. } => None,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flatten_marks_where_polylines_start() {
        // Degree 1 with a jump at 0.5: (0,0)-(1,0), then (2,1)-(3,1).
        let jump = Curve::bspline(
            1,
            vec![0.0, 0.0, 0.5, 0.5, 1.0, 1.0],
            vec![
                vec![0.0, 0.0],
                vec![1.0, 0.0],
                vec![2.0, 1.0],
                vec![3.0, 1.0],
            ],
        )
        .unwrap();
        let mut seen = Vec::new();
        flatten(&jump, 1e-3, |v| seen.push(v)).unwrap();
        let starts: Vec<f64> = seen
            .iter()
            .filter(|v| v.starts_polyline)
            .map(|v| v.t)
            .collect();
        assert_eq!(starts, vec![0.0, 0.5], "{seen:?}");
        assert!(flatten(&jump, -1.0, |_| {}).is_err());
    }

    #[cfg(feature = "kurbo")]
    #[test]
    fn kurbo_segments_become_curves_through_the_same_points() {
        let mut path = kurbo::BezPath::new();
        path.move_to((0.0, 0.0));
        path.line_to((1.0, 0.0));
        path.curve_to((2.0, 1.0), (2.0, 2.0), (1.0, 3.0));
        path.close_path();
        path.move_to((5.0, 5.0));
        path.quad_to((6.0, 7.0), (7.0, 5.0));
        let curves = from_kurbo(&path).unwrap();
        let segments: Vec<kurbo::PathSeg> = path.segments().collect();
        assert_eq!(curves.len(), segments.len());
        for (curve, seg) in curves.iter().zip(&segments) {
            for k in 0..=8 {
                let t = k as f64 / 8.0;
                let (a, b) = (curve.eval(t), kurbo::ParamCurve::eval(seg, t));
                assert!(
                    (a.x - b.x).abs() < 1e-14 && (a.y - b.y).abs() < 1e-14,
                    "{t}"
                );
            }
        }
        let mut bad = kurbo::BezPath::new();
        bad.move_to((0.0, 0.0));
        bad.line_to((1.0, 0.0));
        bad.line_to((f64::NAN, 0.0));
        let e = from_kurbo(&bad).unwrap_err().to_string();
        assert!(e.starts_with("curves[1] (bezier)"), "{e}");
    }

    #[cfg(feature = "lyon")]
    #[test]
    fn lyon_events_become_curves_through_the_same_points() {
        use lyon_path::math::point;
        let mut b = lyon_path::Path::builder();
        b.begin(point(0.0, 0.0));
        b.line_to(point(1.0, 0.0));
        b.quadratic_bezier_to(point(2.0, 1.0), point(1.0, 2.0));
        b.end(true);
        let curves = from_lyon(&b.build()).unwrap();
        assert_eq!(curves.len(), 3);
        assert_eq!(curves[1].eval(0.5), DVec3::new(1.5, 1.0, 0.0));
        assert_eq!(curves[2].eval(1.0), DVec3::ZERO);
    }
}
