//! What a curve's stroke needs to know beyond its polyline ([`CurveOutline`]), from the
//! curve's Bézier pieces: where its corners are, its tangents at its ends, and whether it
//! is closed. The stroke expansion (`shaders/stroke_expand.comp`) puts the join the user
//! asked for only at the corners and round joins everywhere else (the stroke of a smooth
//! curve is the union of discs along it), squares the caps to the end tangents rather
//! than to the first and last chords, and joins a closed curve's ends instead of capping
//! them.

use super::options::ResolvedStyle;
use crate::Curve;
use glam::{DVec3, DVec4};

/// The stroke's view of one curve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurveOutline {
    /// The tangent direction at the start of the domain (`None` where the whole curve is a
    /// point).
    pub start_tangent: Option<DVec3>,
    /// The tangent direction at the end of the domain.
    pub end_tangent: Option<DVec3>,
    /// The curve ends where it starts (and has both tangents).
    pub closed: bool,
    /// Parameters, ascending, of the interior breaks where the tangent's direction jumps
    /// (or the curve itself does).
    pub corners: Vec<f64>,
    /// The curve's domain (its sampled parameters lie in it).
    pub domain: (f64, f64),
}

/// Two tangent directions closer than this (the sine of their angle) are one.
const SAME_DIRECTION: f64 = 1e-6;
/// Points closer than this share of the control points' extent are one.
const SAME_POINT: f64 = 1e-9;

fn euclidean(q: DVec4) -> DVec3 {
    q.truncate() / q.w
}

/// The direction in which a Bézier piece leaves its first point: towards its first control
/// point apart from it (for rational pieces with positive weights too); `None` for a point.
fn leaving(points: &[DVec3], same: f64) -> Option<DVec3> {
    let p0 = points[0];
    points
        .iter()
        .map(|&q| q - p0)
        .find(|d| d.length() > same)
        .map(|d| d.normalize())
}

/// The outline of `curve`.
///
/// ```
/// use curvetess::render::outline::curve_outline;
/// use curvetess::Curve;
/// use glam::DVec3;
/// // A degree-1 B-spline: a polygon, with a corner at each interior knot.
/// let points = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
/// let polygon = Curve::bspline(1, vec![0.0, 0.0, 0.3, 1.0, 1.0], points)?;
/// let outline = curve_outline(&polygon);
/// assert_eq!(outline.corners, vec![0.3]);
/// assert_eq!(outline.start_tangent, Some(DVec3::X));
/// assert!(!outline.closed);
/// # Ok::<(), curvetess::CurveError>(())
/// ```
pub fn curve_outline(curve: &Curve) -> CurveOutline {
    let pw = curve.to_bezier_pieces();
    let pieces: Vec<Vec<DVec3>> = pw
        .pieces
        .iter()
        .map(|piece| piece.iter().map(|&q| euclidean(q)).collect())
        .collect();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in pieces.iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let extent = (hi - lo).length();
    if pieces.is_empty() || !extent.is_finite() {
        return CurveOutline {
            domain: curve.domain(),
            ..Default::default()
        };
    }
    let same = SAME_POINT * extent;
    let start = |piece: &Vec<DVec3>| leaving(piece, same);
    let end = |piece: &Vec<DVec3>| {
        let reversed: Vec<DVec3> = piece.iter().rev().copied().collect();
        leaving(&reversed, same).map(|d| -d)
    };
    let start_tangent = pieces.iter().find_map(start);
    let end_tangent = pieces.iter().rev().find_map(end);
    // Each piece against the last one before it that is not a point: a piece that is a
    // point has no direction, and the curve turns (or jumps) across it; both of its ends
    // are then corners, where the samples sit on the same point.
    let mut corners = Vec::new();
    let mut last: Option<(DVec3, DVec3, usize)> = None;
    for (j, piece) in pieces.iter().enumerate() {
        let Some(leaves) = start(piece) else {
            continue;
        };
        if let Some((point, arrives, i)) = last {
            let jumps = (point - piece[0]).length() > same;
            let turns =
                arrives.dot(leaves) <= 0.0 || arrives.cross(leaves).length() > SAME_DIRECTION;
            if jumps || turns {
                corners.extend(&pw.breaks[i + 1..=j]);
            }
        }
        if let Some(arrives) = end(piece) {
            last = Some((piece[piece.len() - 1], arrives, j));
        }
    }
    let first = pieces[0][0];
    let last = *pieces[pieces.len() - 1].last().unwrap_or(&first);
    CurveOutline {
        start_tangent,
        end_tangent,
        closed: (last - first).length() <= same && start_tangent.is_some() && end_tangent.is_some(),
        corners,
        domain: curve.domain(),
    }
}

/// The outlines of `curves` drawn with `styles`, in parallel: a hairline (width 0) has no
/// joins or caps, so its outline is left empty.
pub fn curve_outlines(curves: &[Curve], styles: &[ResolvedStyle]) -> Vec<CurveOutline> {
    use rayon::prelude::*;
    curves
        .par_iter()
        .zip(styles)
        .map(|(c, style)| {
            if style.width > 0.0 {
                curve_outline(c)
            } else {
                CurveOutline::default()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> DVec3 {
        DVec3::new(x, y, 0.0)
    }

    fn pts(points: &[DVec3]) -> Vec<Vec<f64>> {
        points.iter().map(|q| vec![q.x, q.y]).collect()
    }

    #[test]
    fn a_smooth_curve_has_no_corners_and_its_end_tangents() {
        let cubic = Curve::bezier(pts(&[p(0.0, 0.0), p(1.0, 1.0), p(2.0, 1.0), p(3.0, 0.0)]))
            .expect("a cubic");
        let o = curve_outline(&cubic);
        assert!(o.corners.is_empty());
        assert!((o.start_tangent.unwrap() - p(1.0, 1.0).normalize()).length() < 1e-15);
        assert!((o.end_tangent.unwrap() - p(1.0, -1.0).normalize()).length() < 1e-15);
        assert!(!o.closed);
    }

    #[test]
    fn coincident_control_points_give_the_next_direction() {
        let cubic = Curve::bezier(pts(&[p(0.0, 0.0), p(0.0, 0.0), p(1.0, 2.0), p(3.0, 0.0)]))
            .expect("a cubic");
        let o = curve_outline(&cubic);
        assert!((o.start_tangent.unwrap() - p(1.0, 2.0).normalize()).length() < 1e-15);
        let point = Curve::bezier(pts(&[p(1.0, 1.0), p(1.0, 1.0)])).expect("a point");
        assert_eq!(
            curve_outline(&point),
            CurveOutline {
                domain: (0.0, 1.0),
                ..Default::default()
            }
        );
    }

    #[test]
    fn knots_of_reduced_continuity_are_corners_and_smooth_ones_are_not() {
        // Degree 2: a simple knot is C1 (smooth), a double one C0 (a corner here).
        let points = pts(&[
            p(0.0, 0.0),
            p(1.0, 1.0),
            p(2.0, 0.0),
            p(3.0, 1.0),
            p(4.0, 0.0),
        ]);
        let simple = Curve::bspline(
            2,
            vec![0.0, 0.0, 0.0, 0.25, 0.7, 1.0, 1.0, 1.0],
            points.clone(),
        )
        .expect("a B-spline");
        assert!(curve_outline(&simple).corners.is_empty());
        let double = Curve::bspline(2, vec![0.0, 0.0, 0.0, 0.4, 0.4, 1.0, 1.0, 1.0], points)
            .expect("a B-spline");
        assert_eq!(curve_outline(&double).corners, vec![0.4]);
    }

    #[test]
    fn a_turn_across_a_point_piece_is_a_corner_at_both_its_ends() {
        // Degree 1 with a repeated point: the middle piece is the point (1, 0).
        let points = pts(&[p(0.0, 0.0), p(1.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)]);
        let knots = vec![0.0, 0.0, 1.0, 2.0, 3.0, 3.0];
        let polygon = Curve::bspline(1, knots, points).expect("a polygon");
        assert_eq!(curve_outline(&polygon).corners, vec![1.0, 2.0]);
        // Straight on across it: no corner.
        let points = pts(&[p(0.0, 0.0), p(1.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)]);
        let knots = vec![0.0, 0.0, 1.0, 2.0, 3.0, 3.0];
        let line = Curve::bspline(1, knots, points).expect("a line");
        assert!(curve_outline(&line).corners.is_empty());
    }

    #[test]
    fn a_nurbs_circle_is_closed_and_smooth() {
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let points = pts(&[
            p(1.0, 0.0),
            p(1.0, 1.0),
            p(0.0, 1.0),
            p(-1.0, 1.0),
            p(-1.0, 0.0),
            p(-1.0, -1.0),
            p(0.0, -1.0),
            p(1.0, -1.0),
            p(1.0, 0.0),
        ]);
        let weights = vec![1.0, w, 1.0, w, 1.0, w, 1.0, w, 1.0];
        let knots = vec![
            0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0,
        ];
        let circle = Curve::nurbs(2, knots, points, weights).expect("a circle");
        let o = curve_outline(&circle);
        assert!(o.closed);
        assert!(o.corners.is_empty(), "{:?}", o.corners);
        assert!((o.start_tangent.unwrap() - p(0.0, 1.0)).length() < 1e-12);
        assert!((o.end_tangent.unwrap() - p(0.0, 1.0)).length() < 1e-12);
    }
}
