//! Elliptical arcs as SVG writes them (end point, radii, rotation, two flags), converted
//! to exact rational quadratics: each piece of at most a quarter turn is the affine image
//! of a circular arc of angle δ, whose conic has middle weight cos(δ/2).

use super::{Point, Segment};

/// An elliptical arc from the current point to `to`, in SVG's endpoint form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    /// The ellipse's radii along its own axes (signs are ignored, as SVG says).
    pub radii: [f64; 2],
    /// The angle of the ellipse's first axis to the x axis, in degrees.
    pub rotation_deg: f64,
    /// Take the arc of more than 180° of the two that fit.
    pub large_arc: bool,
    /// Go in the direction of increasing angle (clockwise on a y-down page).
    pub sweep: bool,
    /// Where it ends.
    pub to: Point,
}

impl Arc {
    /// The arc from `from` as 1 to 4 conics of at most 90° each, following SVG's
    /// implementation notes (F.6.5, F.6.6): no segment when the ends coincide, a line when
    /// a radius is zero, and radii scaled up uniformly when they are too small to reach.
    /// The first conic starts at `from` and the last ends exactly at `to`.
    ///
    /// ```
    /// use curvetess::path::{Arc, Segment};
    /// // A half circle of radius 1 from (1, 0) to (-1, 0): two quarter conics.
    /// let arc = Arc { radii: [1.0, 1.0], rotation_deg: 0.0, large_arc: false, sweep: true, to: [-1.0, 0.0] };
    /// let conics = arc.to_conics([1.0, 0.0]);
    /// assert_eq!(conics.len(), 2);
    /// let Segment::Conic { ctrl, weight, .. } = conics[0] else { unreachable!() };
    /// assert!((weight - 0.5f64.sqrt()).abs() < 1e-12);
    /// assert!((ctrl[0] - 1.0).abs() < 1e-12 && (ctrl[1] - 1.0).abs() < 1e-12);
    /// ```
    pub fn to_conics(&self, from: Point) -> Vec<Segment> {
        let to = self.to;
        if from == to {
            return Vec::new();
        }
        let (mut rx, mut ry) = (self.radii[0].abs(), self.radii[1].abs());
        if rx == 0.0 || ry == 0.0 {
            return vec![Segment::Line { to }];
        }
        let (sin, cos) = self.rotation_deg.to_radians().sin_cos();
        // The half chord in the ellipse's frame.
        let (hx, hy) = ((from[0] - to[0]) / 2.0, (from[1] - to[1]) / 2.0);
        let x1 = cos * hx + sin * hy;
        let y1 = -sin * hx + cos * hy;
        // The half chord in units of the radii: the arc's ends are ±(px, py) on the unit
        // circle's plane, d from its centre's mirror image. Working in these units keeps
        // rx²·ry² and its kin (F.6.5.2) from overflowing or underflowing for radii far
        // from the chord's length.
        let (px, py) = (x1 / rx, y1 / ry);
        let d = px.hypot(py);
        if !(d.is_finite() && d > 0.0) {
            // The ends coincide at this precision: SVG omits the arc.
            return if d == 0.0 {
                Vec::new()
            } else {
                vec![Segment::Line { to }]
            };
        }
        // Radii too small to span the chord grow until they just do (F.6.6).
        if d > 1.0 {
            rx *= d;
            ry *= d;
        }
        let (px, py) = (px / d.max(1.0), py / d.max(1.0));
        let d = d.min(1.0);
        // The centre in the ellipse's frame (F.6.5.2): ±√(1 − d²) along the unit normal
        // of the half chord, in the radii's units.
        let mut s = ((1.0 - d) * (1.0 + d)).max(0.0).sqrt();
        if self.large_arc == self.sweep {
            s = -s;
        }
        let (nx, ny) = (px / d, py / d);
        let (cx1, cy1) = (rx * s * ny, -ry * s * nx);
        let centre = [
            cos * cx1 - sin * cy1 + (from[0] + to[0]) / 2.0,
            sin * cx1 + cos * cy1 + (from[1] + to[1]) / 2.0,
        ];
        // Start angle and extent on the unit circle (F.6.5.5, F.6.5.6).
        let (ux, uy) = (px - s * ny, py + s * nx);
        let (vx, vy) = (-px - s * ny, -py + s * nx);
        let start = uy.atan2(ux);
        let mut extent = (ux * vy - uy * vx).atan2(ux * vx + uy * vy);
        if !self.sweep && extent > 0.0 {
            extent -= std::f64::consts::TAU;
        } else if self.sweep && extent < 0.0 {
            extent += std::f64::consts::TAU;
        }
        if !(extent.is_finite() && start.is_finite() && centre.iter().all(|c| c.is_finite())) {
            return vec![Segment::Line { to }];
        }
        // A point of the unit circle, mapped onto the ellipse.
        let on_ellipse = |x: f64, y: f64| {
            [
                centre[0] + rx * x * cos - ry * y * sin,
                centre[1] + rx * x * sin + ry * y * cos,
            ]
        };
        // Pieces of at most 90° (a little slack so that an exact quarter stays one piece).
        let pieces = ((extent.abs() / std::f64::consts::FRAC_PI_2) - 1e-9)
            .ceil()
            .clamp(1.0, 4.0) as usize;
        let step = extent / pieces as f64;
        let half = step / 2.0;
        let weight = half.cos();
        // The tangents at a piece's ends A and B meet at C = centre + M·(a + b)/(1 + cos δ)
        // (a, b its ends on the unit circle, M the ellipse's map), that is
        // C = (A + B)/(2 cos²(δ/2)) − centre·tan²(δ/2): from the ends themselves, so that an
        // arc of a radius far larger than its chord keeps its control point on the chord
        // instead of losing it to the centre's rounding.
        let (c2, t2) = (weight * weight, half.tan().powi(2));
        let mut a = from;
        let mut conics = Vec::with_capacity(pieces);
        for k in 0..pieces {
            let end = if k + 1 == pieces {
                to
            } else {
                let angle = start + step * (k + 1) as f64;
                on_ellipse(angle.cos(), angle.sin())
            };
            let ctrl = [
                (a[0] + end[0]) / (2.0 * c2) - centre[0] * t2,
                (a[1] + end[1]) / (2.0 * c2) - centre[1] * t2,
            ];
            conics.push(Segment::Conic {
                ctrl,
                to: end,
                weight,
            });
            a = end;
        }
        conics
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The conic's point at parameter `t`.
    fn conic_at(from: Point, seg: &Segment, t: f64) -> Point {
        let Segment::Conic { ctrl, to, weight } = *seg else {
            panic!("{seg:?} is not a conic");
        };
        let (b0, b1, b2) = ((1.0 - t).powi(2), 2.0 * t * (1.0 - t) * weight, t * t);
        let w = b0 + b1 + b2;
        [
            (b0 * from[0] + b1 * ctrl[0] + b2 * to[0]) / w,
            (b0 * from[1] + b1 * ctrl[1] + b2 * to[1]) / w,
        ]
    }

    /// Every conic lies on the ellipse `(centre, radii, rotation)` at many parameters.
    fn assert_on_ellipse(
        from: Point,
        conics: &[Segment],
        centre: Point,
        radii: [f64; 2],
        rotation_deg: f64,
    ) {
        let (sin, cos) = rotation_deg.to_radians().sin_cos();
        let mut start = from;
        for seg in conics {
            for i in 0..=16 {
                let p = conic_at(start, seg, i as f64 / 16.0);
                let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
                let (x, y) = (cos * dx + sin * dy, -sin * dx + cos * dy);
                let r = (x / radii[0]).powi(2) + (y / radii[1]).powi(2);
                assert!((r - 1.0).abs() < 1e-12, "{p:?} is off the ellipse: {r}");
            }
            start = seg.end();
        }
    }

    #[test]
    fn a_rotated_ellipse_arc_lies_on_its_ellipse_and_ends_where_asked() {
        // The ellipse centred at (10, 5), radii 4 and 2, rotated 30°: its points at
        // angles 10° and 250° of its own frame are the arc's ends.
        let (centre, radii, rot) = ([10.0, 5.0], [4.0, 2.0], 30.0);
        let (sin, cos) = f64::to_radians(rot).sin_cos();
        let at = |deg: f64| {
            let (s, c) = deg.to_radians().sin_cos();
            let (x, y) = (radii[0] * c, radii[1] * s);
            [centre[0] + cos * x - sin * y, centre[1] + sin * x + cos * y]
        };
        let (from, to) = (at(10.0), at(250.0));
        for (large_arc, sweep, pieces) in [
            (true, true, 3),   // 240° increasing
            (false, false, 2), // 120° decreasing
        ] {
            let arc = Arc {
                radii,
                rotation_deg: rot,
                large_arc,
                sweep,
                to,
            };
            let conics = arc.to_conics(from);
            assert_eq!(conics.len(), pieces, "large {large_arc} sweep {sweep}");
            assert_on_ellipse(from, &conics, centre, radii, rot);
            assert_eq!(conics.last().unwrap().end(), to);
        }
    }

    #[test]
    fn radii_too_small_grow_to_a_half_ellipse() {
        // A chord of length 10 with radii 1: scaled to 5, a half circle about the middle.
        let arc = Arc {
            radii: [1.0, 1.0],
            rotation_deg: 0.0,
            large_arc: false,
            sweep: true,
            to: [10.0, 0.0],
        };
        let conics = arc.to_conics([0.0, 0.0]);
        assert_eq!(conics.len(), 2);
        assert_on_ellipse([0.0, 0.0], &conics, [5.0, 0.0], [5.0, 5.0], 0.0);
        // Sweep (increasing angle, y down) from (0, 0) around (5, 0) passes through (5, -5).
        let middle = conics[0].end();
        assert!((middle[0] - 5.0).abs() < 1e-12 && (middle[1] + 5.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_arcs_are_nothing_or_a_line() {
        let arc = |radii, to| Arc {
            radii,
            rotation_deg: 0.0,
            large_arc: false,
            sweep: false,
            to,
        };
        assert!(arc([1.0, 1.0], [2.0, 3.0]).to_conics([2.0, 3.0]).is_empty());
        assert_eq!(
            arc([0.0, 1.0], [2.0, 3.0]).to_conics([0.0, 0.0]),
            vec![Segment::Line { to: [2.0, 3.0] }]
        );
    }

    #[test]
    fn a_full_turn_less_a_hair_is_four_pieces() {
        let arc = Arc {
            radii: [1.0, 1.0],
            rotation_deg: 0.0,
            large_arc: true,
            sweep: true,
            to: [1.0, -1e-9],
        };
        let conics = arc.to_conics([1.0, 0.0]);
        assert_eq!(conics.len(), 4);
        // The unit circle through (1, 0) and (1, −1e-9) is centred half the chord below
        // the x axis (its centre's x is 1 − √(1 − 2.5e-19), which is 0 in f64).
        assert_on_ellipse([1.0, 0.0], &conics, [0.0, -5e-10], [1.0, 1.0], 0.0);
    }

    #[test]
    fn radii_far_from_the_chords_length_neither_overflow_nor_vanish() {
        // Radii of 1e80 over a chord of 1: rx²·ry² would overflow f64.
        let huge = |large_arc| Arc {
            radii: [1e80, 1e80],
            rotation_deg: 0.0,
            large_arc,
            sweep: true,
            to: [1.0, 0.0],
        };
        let small = huge(false).to_conics([0.0, 0.0]);
        assert_eq!(small.len(), 1, "{small:?}");
        assert_eq!(small[0].end(), [1.0, 0.0]);
        let Segment::Conic { ctrl, weight, .. } = small[0] else {
            panic!("{small:?}")
        };
        // An all but straight arc: its control point on the chord, weight 1.
        assert!(
            (ctrl[0] - 0.5).abs() < 1e-9 && ctrl[1].abs() < 1e-9,
            "{ctrl:?}"
        );
        assert!((weight - 1.0).abs() < 1e-12);
        let large = huge(true).to_conics([0.0, 0.0]);
        assert_eq!(large.len(), 4);
        assert!(
            large
                .iter()
                .all(|s| s.points().all(|p| p.iter().all(|v| v.is_finite())))
        );
        // Radii of 1e-200: too small, grown to span the chord, a half circle of radius 1/2.
        let tiny = Arc {
            radii: [1e-200, 1e-200],
            rotation_deg: 0.0,
            large_arc: false,
            sweep: true,
            to: [1.0, 0.0],
        };
        let half = tiny.to_conics([0.0, 0.0]);
        assert_eq!(half.len(), 2);
        assert_on_ellipse([0.0, 0.0], &half, [0.5, 0.0], [0.5, 0.5], 0.0);
    }
}
