//! The overlay of the notes' figures, built on the CPU from each curve's description:
//! control polygons (Bézier, B-spline and NURBS control points; for interpolating kinds the
//! polygon through the interpolated points; for Hermite curves the tangent vectors as
//! arrows of a third of their span along the Bézier handles, in the curve's colour),
//! control points as discs,
//! B-spline and NURBS knots as squares on the curve (degree ≥ 2; a degree-1 B-spline's
//! knots are its control points), and convex hulls of the control points.
//!
//! Polylines are stroked on the GPU like the curves; markers and hulls are filled
//! triangles made here in pixels once the projection is known.

use super::framing::{Aabb, Projection};
use super::options::{ResolvedStyle, Rgba};
use crate::{Curve, CurveKind};
use glam::{DVec2, DVec3};

/// A polyline of the overlay: `points[first .. first + count]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OverlayLine {
    /// First point.
    pub first: u32,
    /// Points (at least 2).
    pub count: u32,
    /// Colour.
    pub color: Rgba,
}

/// The shape of a marker, sized in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A filled disc (control points).
    Disc,
    /// A filled axis-aligned square (knots).
    Square,
    /// An arrowhead at the marker pointing away from `from` (tangent vectors).
    Arrow {
        /// The tail of the arrow.
        from: DVec3,
    },
}

/// A marker at a world point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Marker {
    /// Where (the tip, for arrows).
    pub at: DVec3,
    /// What.
    pub shape: Shape,
    /// Colour.
    pub color: Rgba,
}

/// Everything drawn besides the curves.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlay {
    /// Points of the polylines.
    pub points: Vec<DVec3>,
    /// Control polygons, handles and tangents.
    pub lines: Vec<OverlayLine>,
    /// Control points, knots, arrowheads.
    pub markers: Vec<Marker>,
    /// Point sets whose convex hulls are shaded, with their colour.
    pub hulls: Vec<(Vec<DVec3>, Rgba)>,
}

impl Overlay {
    /// The overlay of `curves` with their styles (`styles[i]` for `curves[i]`).
    pub fn build(curves: &[Curve], styles: &[ResolvedStyle], hull_color: Rgba) -> Overlay {
        let mut o = Overlay::default();
        for (curve, style) in curves.iter().zip(styles) {
            if style.show_hull {
                o.hulls.push((curve.control_points(), hull_color));
            }
            if style.show_control {
                o.add_control(curve, style);
            }
        }
        o
    }

    /// Bounding box of everything with a world position.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for &p in &self.points {
            b.extend(p);
        }
        for m in &self.markers {
            b.extend(m.at);
        }
        for (points, _) in &self.hulls {
            for &p in points {
                b.extend(p);
            }
        }
        b
    }

    fn line(&mut self, points: &[DVec3], color: Rgba) {
        if points.len() < 2 {
            return;
        }
        self.lines.push(OverlayLine {
            first: self.points.len() as u32,
            count: points.len() as u32,
            color,
        });
        self.points.extend_from_slice(points);
    }

    fn discs(&mut self, points: &[DVec3], color: Rgba) {
        self.markers.extend(points.iter().map(|&at| Marker {
            at,
            shape: Shape::Disc,
            color,
        }));
    }

    fn add_control(&mut self, curve: &Curve, style: &ResolvedStyle) {
        let points = curve.control_points();
        match curve.kind() {
            CurveKind::Hermite => {
                // Tangents as arrows along the Bézier handles of the segments: from p_i
                // to p_i + Δ_i m_i / 3 for each segment's start, and into the last point
                // from p_n − Δ m_n / 3, so the arrows stay within the control polygon.
                let pieces = curve.to_bezier_pieces().pieces;
                let handle = |piece: &Vec<glam::DVec4>, k: usize| piece[k].truncate();
                let mut arrows: Vec<(DVec3, DVec3)> = pieces
                    .iter()
                    .map(|piece| (handle(piece, 0), handle(piece, 1)))
                    .collect();
                if let Some(last) = pieces.last() {
                    arrows.push((handle(last, 2), handle(last, 3)));
                }
                for (from, to) in arrows {
                    if (to - from).length() > 0.0 {
                        self.line(&[from, to], style.color);
                        self.markers.push(Marker {
                            at: to,
                            shape: Shape::Arrow { from },
                            color: style.color,
                        });
                    }
                }
                self.discs(&points, style.point_color);
            }
            kind => {
                self.line(&points, style.control_color);
                self.discs(&points, style.point_color);
                if matches!(kind, CurveKind::Bspline | CurveKind::Nurbs) && curve.degree() >= 2 {
                    let (a, b) = curve.domain();
                    let mut knots: Vec<f64> = curve
                        .knots()
                        .unwrap_or(&[])
                        .iter()
                        .copied()
                        .filter(|&t| t >= a && t <= b)
                        .collect();
                    knots.dedup();
                    self.markers.extend(knots.iter().map(|&t| Marker {
                        at: curve.eval(t),
                        shape: Shape::Square,
                        color: style.color,
                    }));
                }
            }
        }
    }
}

/// Sizes of the markers in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkerSizes {
    /// Radius of control-point discs.
    pub disc: f64,
    /// Half the side of knot squares.
    pub square: f64,
    /// Length of arrowheads (their width is half of it).
    pub arrow: f64,
}

impl MarkerSizes {
    /// Sizes that suit a stroke of `stroke` pixels.
    pub fn for_stroke(stroke: f64) -> MarkerSizes {
        MarkerSizes {
            disc: (0.9 * stroke).max(2.75),
            square: (0.8 * stroke).max(2.5),
            arrow: (2.5 * stroke).max(7.0),
        }
    }
}

/// Filled triangles in pixels, three points each.
pub type Triangles = Vec<[DVec2; 3]>;

/// The triangles of a marker in pixels (none when it is behind the camera).
pub fn marker_triangles(m: &Marker, proj: &Projection, sizes: &MarkerSizes, out: &mut Triangles) {
    let Some(c) = proj.to_pixels(m.at) else {
        return;
    };
    match m.shape {
        Shape::Disc => disc(c, sizes.disc, out),
        Shape::Square => {
            let h = sizes.square;
            let (a, b, cc, d) = (
                c + DVec2::new(-h, -h),
                c + DVec2::new(h, -h),
                c + DVec2::new(h, h),
                c + DVec2::new(-h, h),
            );
            out.push([a, b, cc]);
            out.push([a, cc, d]);
        }
        Shape::Arrow { from } => {
            let Some(tail) = proj.to_pixels(from) else {
                return;
            };
            let d = c - tail;
            let len = d.length();
            if len <= 1e-9 {
                return;
            }
            let dir = d / len;
            let head = sizes.arrow.min(len);
            let base = c - dir * head;
            let side = dir.perp() * (head * 0.35);
            out.push([c, base + side, base - side]);
        }
    }
}

/// A disc of radius `r` around `c`, its polygon within 0.1 pixels of the circle.
pub fn disc(c: DVec2, r: f64, out: &mut Triangles) {
    let step = 2.0 * (1.0 - (0.1 / r).min(1.0)).acos();
    let n = ((std::f64::consts::TAU / step).ceil() as usize).clamp(8, 64);
    let at = |i: usize| {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        c + DVec2::new(a.cos(), a.sin()) * r
    };
    for i in 0..n {
        out.push([c, at(i), at(i + 1)]);
    }
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise, without
/// repeated or collinear points.
pub fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut p: Vec<DVec2> = points.iter().copied().filter(|p| p.is_finite()).collect();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// The triangles of the convex hull of `points` (a fan), in pixels.
pub fn hull_triangles(points: &[DVec3], proj: &Projection, out: &mut Triangles) {
    let px: Vec<DVec2> = points.iter().filter_map(|&p| proj.to_pixels(p)).collect();
    let hull = convex_hull(&px);
    for i in 1..hull.len().saturating_sub(1) {
        out.push([hull[0], hull[i], hull[i + 1]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_inner_points() {
        let pts = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.5, 0.5),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.0),
            DVec2::new(1.0, 1.0),
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        let area: f64 = (0..h.len())
            .map(|i| h[i].perp_dot(h[(i + 1) % h.len()]))
            .sum::<f64>()
            * 0.5;
        assert!(
            (area - 1.0).abs() < 1e-12,
            "counter-clockwise, area 1: {area}"
        );
    }

    #[test]
    fn overlays_follow_the_kind() {
        let style = ResolvedStyle {
            color: Rgba::rgb(1, 2, 3),
            control_color: Rgba::rgb(4, 5, 6),
            point_color: Rgba::rgb(7, 8, 9),
            show_control: true,
            show_hull: true,
            width: 2.0,
        };
        let spline = Curve::bspline(
            2,
            vec![0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 1.0],
            vec![
                vec![0.0, 0.0],
                vec![1.0, 1.0],
                vec![2.0, 0.0],
                vec![3.0, 1.0],
                vec![4.0, 0.0],
            ],
        )
        .unwrap();
        let o = Overlay::build(&[spline], &[style], Rgba::rgb(0, 0, 0));
        assert_eq!(o.lines.len(), 1);
        assert_eq!(o.lines[0].count, 5);
        let knots = o
            .markers
            .iter()
            .filter(|m| m.shape == Shape::Square)
            .count();
        assert_eq!(knots, 3, "distinct knots 0, 0.5, 1");
        assert_eq!(o.hulls.len(), 1);
        let hermite = Curve::hermite(
            vec![0.0, 1.0, 3.0],
            vec![vec![0.0, 0.0], vec![1.0, 1.0], vec![2.0, 0.0]],
            vec![vec![3.0, 0.0], vec![1.0, 0.0], vec![0.0, -3.0]],
        )
        .unwrap();
        let o = Overlay::build(&[hermite], &[style], Rgba::rgb(0, 0, 0));
        // One arrow per point, each a third of its segment's span times the tangent.
        assert_eq!(o.lines.len(), 3);
        let first = &o.points[0..2];
        assert!((first[1] - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        let second = &o.points[2..4];
        assert!((second[1] - DVec3::new(1.0 + 2.0 / 3.0, 1.0, 0.0)).length() < 1e-12);
        // The last arrow ends at the last point.
        let last = &o.points[4..6];
        assert!((last[0] - DVec3::new(2.0, 2.0, 0.0)).length() < 1e-12);
        assert!((last[1] - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12);
    }
}
