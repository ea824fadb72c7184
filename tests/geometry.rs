//! Differential geometry, arc length and continuity of the f64 reference against closed
//! forms: the examples of the notes (`(cos t², sin t²)` has arc length `t²`, `(t³, t²)` has
//! a cusp at 0 whose halves are `C^n` but not `G^n`), circles, and Bézier joints built by
//! the `C^k` and β-constraint rules.

use curvetess::Curve;
use curvetess::cpu::arclength::{
    ArcLengthTable, DEFAULT_ACCURACY, arc_length, arc_length_between, arc_length_params,
    param_at_arc_length,
};
use curvetess::cpu::continuity::{DEFAULT_TOLERANCE, classify_joint};
use curvetess::cpu::differential::{
    DEFAULT_SINGULAR_TOL, curvature, curvature_vector, signed_curvature_2d, singular_parameters,
    tangent,
};
use curvetess::cpu::{Derivs, ParametricCurve};
use glam::{DVec2, DVec3};
use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2};

/// The twelve accuracies of the sweep: 1e-1 … 1e-12.
fn accuracies() -> impl Iterator<Item = f64> {
    (1..=12).map(|k| 10f64.powi(-k))
}

/// `(cos t², sin t²)` on `[0, T]`, with closed-form derivatives: `|p'| = 2t`, `ŝ(t) = t²`.
struct SquaredAngle {
    end: f64,
}

impl ParametricCurve for SquaredAngle {
    fn domain(&self) -> (f64, f64) {
        (0.0, self.end)
    }
    fn eval_derivs(&self, t: f64) -> Derivs<DVec3> {
        let (s, c) = (t * t).sin_cos();
        Derivs {
            point: DVec3::new(c, s, 0.0),
            d1: DVec3::new(-2.0 * t * s, 2.0 * t * c, 0.0),
            d2: DVec3::new(-2.0 * s - 4.0 * t * t * c, 2.0 * c - 4.0 * t * t * s, 0.0),
        }
    }
}

/// A circle of radius `r` about `centre`, counter-clockwise for `turn = 1`, clockwise for
/// `turn = -1`, on `[0, 2π]`.
struct Circle {
    centre: DVec3,
    r: f64,
    turn: f64,
}

impl ParametricCurve for Circle {
    fn domain(&self) -> (f64, f64) {
        (0.0, std::f64::consts::TAU)
    }
    fn eval_derivs(&self, t: f64) -> Derivs<DVec3> {
        let (s, c) = (self.turn * t).sin_cos();
        let (r, w) = (self.r, self.turn);
        Derivs {
            point: self.centre + DVec3::new(r * c, r * s, 0.0),
            d1: DVec3::new(-r * w * s, r * w * c, 0.0),
            d2: DVec3::new(-r * c, -r * s, 0.0),
        }
    }
}

/// The rational quadratic quarter circle from `(r, 0)` to `(0, r)` about `centre`.
fn quarter_circle(centre: DVec2, r: f64) -> Curve {
    let p = |x: f64, y: f64| vec![centre.x + r * x, centre.y + r * y];
    Curve::rational_bezier(
        vec![p(1., 0.), p(1., 1.), p(0., 1.)],
        vec![1.0, FRAC_1_SQRT_2, 1.0],
    )
    .unwrap()
}

/// `(t³, t²)` on `domain`: the cusp example of the notes.
fn cusp(domain: [f64; 2]) -> Curve {
    Curve::polynomial(
        vec![vec![0., 0.], vec![0., 0.], vec![0., 1.], vec![1., 0.]],
        domain,
    )
    .unwrap()
}

#[test]
fn arc_length_of_squared_angle_is_t_squared_at_every_accuracy() {
    for end in [1.0, 2.5, 4.0] {
        let c = SquaredAngle { end };
        for acc in accuracies() {
            let err = (arc_length(&c, acc) - end * end).abs();
            assert!(err <= acc, "T={end} acc={acc:e} err={err:e}");
        }
        let part = arc_length_between(&c, 0.5, 1.0, 1e-12);
        assert!((part - 0.75).abs() <= 1e-12);
    }
}

#[test]
fn arc_length_of_bezier_lines_at_every_accuracy() {
    let segment = Curve::bezier(vec![vec![1., 2.], vec![4., 6.]]).unwrap();
    // A cubic on the line y = x whose speed varies but never changes sign.
    let cubic = Curve::bezier(vec![
        vec![0., 0.],
        vec![0.5, 0.5],
        vec![2.5, 2.5],
        vec![3., 3.],
    ])
    .unwrap();
    for acc in accuracies() {
        assert!(
            (arc_length(&segment, acc) - 5.0).abs() <= acc,
            "acc={acc:e}"
        );
        let err = (arc_length(&cubic, acc) - 3.0 * 2f64.sqrt()).abs();
        assert!(err <= acc, "acc={acc:e} err={err:e}");
    }
}

#[test]
fn arc_length_of_rational_quarter_circle_at_every_accuracy() {
    let c = quarter_circle(DVec2::ZERO, 1.0);
    for acc in accuracies() {
        let err = (arc_length(&c, acc) - FRAC_PI_2).abs();
        assert!(err <= acc, "acc={acc:e} err={err:e}");
    }
    // Scaled by 3: three times as long.
    let big = quarter_circle(DVec2::new(-1.0, 5.0), 3.0);
    assert!((arc_length(&big, 1e-11) - 3.0 * FRAC_PI_2).abs() <= 1e-11);
}

#[test]
fn param_at_arc_length_inverts_arc_length() {
    let c = SquaredAngle { end: 2.0 };
    for j in 0..=16 {
        let s = 4.0 * j as f64 / 16.0;
        let t = param_at_arc_length(&c, s, 1e-12);
        // ŝ(t) = t², so t = √s; near t = 0 the speed 2t is small and t less sharply fixed.
        assert!((t * t - s).abs() <= 1e-11, "s={s} t={t}");
        assert!((arc_length_between(&c, 0.0, t, 1e-12) - s).abs() <= 1e-11);
    }
    // Outside [0, L] the length is clamped.
    assert_eq!(param_at_arc_length(&c, -1.0, 1e-9), 0.0);
    assert_eq!(param_at_arc_length(&c, 10.0, 1e-9), 2.0);

    let q = quarter_circle(DVec2::ZERO, 1.0);
    let table = ArcLengthTable::new(&q, 1e-12);
    assert!((table.length() - FRAC_PI_2).abs() <= 1e-12);
    for j in 0..=10 {
        let t = j as f64 / 10.0;
        let s = table.arc_length_at(t);
        assert!((table.param_at(s) - t).abs() <= 1e-10, "t={t}");
    }
}

#[test]
fn arc_length_params_of_quarter_circle_give_equal_angles() {
    let q = quarter_circle(DVec2::ZERO, 1.0);
    let n = 9;
    let ts = arc_length_params(&q, n, 1e-12);
    assert_eq!(ts.len(), n);
    assert_eq!((ts[0], ts[n - 1]), (0.0, 1.0));
    assert!(ts.windows(2).all(|w| w[0] < w[1]));
    for (i, &t) in ts.iter().enumerate() {
        let p = q.eval(t);
        let angle = p.y.atan2(p.x);
        let want = FRAC_PI_2 * i as f64 / (n - 1) as f64;
        assert!(
            (angle - want).abs() <= 1e-11,
            "i={i} angle={angle} want={want}"
        );
    }
    // The parameterisation is not by arc length: uniform t would not give equal angles.
    let p = q.eval(0.25);
    assert!((p.y.atan2(p.x) - FRAC_PI_2 / 4.0).abs() > 1e-3);

    // On (cos t², sin t²) arc-length-uniform parameters are √(i/(n-1))·T.
    let c = SquaredAngle { end: 3.0 };
    let ts = arc_length_params(&c, 31, DEFAULT_ACCURACY);
    for (i, &t) in ts.iter().enumerate() {
        let want = 9.0 * i as f64 / 30.0;
        assert!((t * t - want).abs() <= 1e-8, "i={i}");
    }
}

#[test]
fn cusp_of_the_notes_is_detected_and_circles_have_none() {
    let c = cusp([-2.0, 2.0]);
    let s = singular_parameters(&c, DEFAULT_SINGULAR_TOL);
    assert_eq!(s.len(), 1, "{s:?}");
    assert!(s[0].abs() <= 1e-9, "{s:?}");
    assert_eq!(tangent(&c.eval_derivs(0.0)), None);
    assert_eq!(curvature(&c.eval_derivs(0.0)), None);

    let circle = Circle {
        centre: DVec3::new(1.0, 2.0, 0.0),
        r: 3.0,
        turn: 1.0,
    };
    assert!(singular_parameters(&circle, DEFAULT_SINGULAR_TOL).is_empty());
    assert!(
        singular_parameters(&quarter_circle(DVec2::ZERO, 1.0), DEFAULT_SINGULAR_TOL).is_empty()
    );
    // A regular cubic with an inflection is regular too.
    let s_curve = Curve::bezier(vec![
        vec![0., 0.],
        vec![1., 2.],
        vec![2., -2.],
        vec![3., 0.],
    ])
    .unwrap();
    assert!(singular_parameters(&s_curve, DEFAULT_SINGULAR_TOL).is_empty());
}

#[test]
fn curvature_of_a_circle_is_one_over_radius() {
    for r in [0.01, 1.0, 250.0] {
        let centre = DVec3::new(-3.0, 0.5, 0.0);
        for turn in [1.0, -1.0] {
            let circle = Circle { centre, r, turn };
            for j in 0..12 {
                let t = 0.5 * j as f64;
                let d = circle.eval_derivs(t);
                let k = curvature(&d).unwrap();
                assert!((k * r - 1.0).abs() <= 1e-12, "r={r} t={t}");
                let signed = signed_curvature_2d(&d).unwrap();
                assert!((signed * r - turn).abs() <= 1e-12, "r={r} turn={turn}");
                // K points to the centre, with length 1/r: K = (centre - p)/r².
                let kv = curvature_vector(&d).unwrap();
                assert!((kv - (centre - d.point) / (r * r)).length() * r <= 1e-12);
                assert!(tangent(&d).unwrap().dot(kv).abs() * r <= 1e-12);
            }
        }
    }
    // The rational quarter circle of radius 2 about (1, -1), and reversed.
    let q = quarter_circle(DVec2::new(1.0, -1.0), 2.0);
    let centre = DVec3::new(1.0, -1.0, 0.0);
    let reversed = Curve::rational_bezier(
        vec![vec![1., 1.], vec![3., 1.], vec![3., -1.]],
        vec![1.0, FRAC_1_SQRT_2, 1.0],
    )
    .unwrap();
    for j in 0..=10 {
        let t = j as f64 / 10.0;
        let d = q.eval_derivs(t);
        assert!((curvature(&d).unwrap() - 0.5).abs() <= 1e-12);
        assert!((signed_curvature_2d(&d).unwrap() - 0.5).abs() <= 1e-12);
        assert!((curvature_vector(&d).unwrap() - (centre - d.point) / 4.0).length() <= 1e-12);
        let e = reversed.eval_derivs(t);
        assert!((signed_curvature_2d(&e).unwrap() + 0.5).abs() <= 1e-12);
        assert!((curvature_vector(&e).unwrap() - (centre - e.point) / 4.0).length() <= 1e-12);
    }
}

/// Cubic Bézier pieces for the joint tests.
fn bezier(points: &[DVec2]) -> Curve {
    Curve::bezier(points.iter().map(|p| vec![p.x, p.y]).collect()).unwrap()
}

/// The first piece `b10 … b13`.
fn first() -> [DVec2; 4] {
    [
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 2.0),
        DVec2::new(3.0, 2.5),
        DVec2::new(4.0, 1.0),
    ]
}

#[test]
fn joints_built_by_the_bezier_rules_are_classified() {
    let b1 = first();
    let q1 = bezier(&b1);
    let b20 = b1[3]; // C0: b20 = b13
    let b21 = b20 + (b1[3] - b1[2]); // C1: b21 = b20 + (b13 - b12)
    let b22 = 2.0 * b21 - 2.0 * b1[2] + b1[1]; // C2
    let b23 = DVec2::new(7.0, 3.0);

    // C0 only: b21 off the tangent line.
    let c0 = bezier(&[b20, DVec2::new(5.0, 3.0), DVec2::new(6.0, 0.0), b23]);
    let j = classify_joint(&q1, &c0, DEFAULT_TOLERANCE);
    assert_eq!((j.c, j.g, j.beta1, j.beta2), (Some(0), Some(0), None, None));

    // C1: b22 free.
    let c1 = bezier(&[b20, b21, DVec2::new(6.0, 3.0), b23]);
    let j = classify_joint(&q1, &c1, DEFAULT_TOLERANCE);
    assert_eq!((j.c, j.g), (Some(1), Some(1)));
    assert!((j.beta1.unwrap() - 1.0).abs() <= 1e-12);
    assert_eq!(j.beta2, None);

    // C2.
    let c2 = bezier(&[b20, b21, b22, b23]);
    let j = classify_joint(&q1, &c2, DEFAULT_TOLERANCE);
    assert_eq!((j.c, j.g), (Some(2), Some(2)));
    assert!((j.beta1.unwrap() - 1.0).abs() <= 1e-12);
    assert!(j.beta2.unwrap().abs() <= 1e-12);

    // Tangents aligned, twice as long: G1 but not C1.
    let g1 = bezier(&[b20, b20 + 2.0 * (b1[3] - b1[2]), DVec2::new(6.0, 3.0), b23]);
    let j = classify_joint(&q1, &g1, DEFAULT_TOLERANCE);
    assert_eq!((j.c, j.g), (Some(0), Some(1)));
    assert!((j.beta1.unwrap() - 2.0).abs() <= 1e-12);

    // An extra 1e-6 turn of b21 spoils G1 at the default tolerance.
    let turned = b20 + DVec2::from_angle(1e-6).rotate(b1[3] - b1[2]);
    let j = classify_joint(&q1, &bezier(&[b20, turned, b22, b23]), DEFAULT_TOLERANCE);
    assert_eq!((j.c, j.g), (Some(0), Some(0)));
}

#[test]
fn g2_joint_from_beta_constraints_recovers_the_betas() {
    let b1 = first();
    let q1 = bezier(&b1);
    let d1 = 3.0 * (b1[3] - b1[2]); // q1'(1)
    let d2 = 6.0 * (b1[3] - 2.0 * b1[2] + b1[1]); // q1''(1)
    for (beta1, beta2) in [(2.0, 0.7), (0.3, -1.5), (1.0, 4.0), (5.0, 0.0)] {
        // q2'(0) = 3(b21 - b20) = β1 q1'(1), q2''(0) = 6(b22 - 2b21 + b20) = β1² q1'' + β2 q1'.
        let b20 = b1[3];
        let b21 = b20 + beta1 * d1 / 3.0;
        let b22 = (beta1 * beta1 * d2 + beta2 * d1) / 6.0 + 2.0 * b21 - b20;
        let q2 = bezier(&[b20, b21, b22, DVec2::new(9.0, -2.0)]);
        let j = classify_joint(&q1, &q2, DEFAULT_TOLERANCE);
        let c = if beta1 == 1.0 { Some(1) } else { Some(0) };
        assert_eq!((j.c, j.g), (c, Some(2)), "β=({beta1}, {beta2})");
        assert!((j.beta1.unwrap() - beta1).abs() <= 1e-12 * beta1);
        assert!((j.beta2.unwrap() - beta2).abs() <= 1e-12 * beta1 * beta1.max(1.0));

        // Moving b22 off that point by a little normal to the tangent keeps G1, loses G2.
        let normal = DVec2::new(-d1.y, d1.x).normalize();
        let q2 = bezier(&[b20, b21, b22 + 1e-4 * normal, DVec2::new(9.0, -2.0)]);
        let j = classify_joint(&q1, &q2, DEFAULT_TOLERANCE);
        assert_eq!(j.g, Some(1), "β=({beta1}, {beta2})");
        assert_eq!(j.beta2, None);
    }
}

#[test]
fn halves_of_the_cusp_are_c2_but_not_g1() {
    let q1 = cusp([-1.0, 0.0]);
    let q2 = cusp([0.0, 1.0]);
    let j = classify_joint(&q1, &q2, DEFAULT_TOLERANCE);
    assert_eq!((j.c, j.g, j.beta1, j.beta2), (Some(2), Some(0), None, None));
    // The same curve split at a regular parameter is C2 and G2.
    let j = classify_joint(&cusp([-1.0, 0.5]), &cusp([0.5, 1.0]), DEFAULT_TOLERANCE);
    assert_eq!((j.c, j.g), (Some(2), Some(2)));
}
