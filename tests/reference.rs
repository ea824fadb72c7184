//! Exact cases from the lecture notes and closed forms: interpolation matrices, the Hermite
//! matrix, conics from rational curves, and the embedded default scene.

use curvetess::cpu::hermite::{HERMITE_CONDITIONS, HERMITE_MATRIX, hermite_basis};
use curvetess::cpu::polynomial::horner_derivs;
use curvetess::cpu::{convert, lagrange};
use curvetess::{Curve, CurveKind, Scene};
use std::f64::consts::{FRAC_1_SQRT_2, PI};

type M3 = [[f64; 3]; 3];

fn mul3(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Interpolation at u = 0, 1/2, 1: `C c = p` with `C = [[1,0,0],[1,1/2,1/4],[1,1,1]]` and
/// `C⁻¹ = [[1,0,0],[-3,4,-1],[2,-4,2]]`; our Lagrange → monomial conversion must produce the
/// columns of `C⁻¹` from unit data.
#[test]
fn interpolation_matrix_through_three_points() {
    let c: M3 = [[1.0, 0.0, 0.0], [1.0, 0.5, 0.25], [1.0, 1.0, 1.0]];
    let c_inv: M3 = [[1.0, 0.0, 0.0], [-3.0, 4.0, -1.0], [2.0, -4.0, 2.0]];
    assert_eq!(mul3(&c, &c_inv), IDENTITY);
    let params = [0.0, 0.5, 1.0];
    for j in 0..3 {
        let mut unit = [0.0; 3];
        unit[j] = 1.0;
        let mono = convert::lagrange_to_monomial(&params, &unit);
        for i in 0..3 {
            assert!((mono[i] - c_inv[i][j]).abs() < 1e-15, "C⁻¹[{i}][{j}]");
        }
    }
}

/// Value, first and second derivative at u = 1/2: `C = [[1,1/2,1/4],[0,1,1],[0,0,2]]`. Its
/// inverse is `[[1,-1/2,1/8],[0,1,-1/2],[0,0,1/2]]` (the notes print the last two rows as
/// `[0,1,1/2]`, `[0,0,1]`, which do not invert C; this test pins the true inverse).
#[test]
fn interpolation_matrix_from_midpoint_derivatives() {
    let c: M3 = [[1.0, 0.5, 0.25], [0.0, 1.0, 1.0], [0.0, 0.0, 2.0]];
    let c_inv: M3 = [[1.0, -0.5, 0.125], [0.0, 1.0, -0.5], [0.0, 0.0, 0.5]];
    assert_eq!(mul3(&c, &c_inv), IDENTITY);
    assert_eq!(mul3(&c_inv, &c), IDENTITY);
    // The polynomial with coefficients C⁻¹ (p0, p1, p2) meets the conditions at 1/2.
    let (p0, p1, p2) = (2.0, -3.0, 5.0);
    let coeffs: Vec<f64> = (0..3)
        .map(|i| c_inv[i][0] * p0 + c_inv[i][1] * p1 + c_inv[i][2] * p2)
        .collect();
    let d = horner_derivs(&coeffs, 0.5);
    assert_eq!((d.point, d.d1, d.d2), (p0, p1, p2));
}

#[test]
#[allow(clippy::needless_range_loop)] // matrix indices read best as i, j
fn hermite_matrix_is_the_inverse_and_reproduces_the_basis() {
    let expected = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [-3.0, -2.0, -1.0, 3.0],
        [2.0, 1.0, 1.0, -2.0],
    ];
    assert_eq!(HERMITE_MATRIX, expected);
    for i in 0..4 {
        for j in 0..4 {
            let p: f64 = (0..4)
                .map(|k| HERMITE_CONDITIONS[i][k] * HERMITE_MATRIX[k][j])
                .sum();
            assert_eq!(p, if i == j { 1.0 } else { 0.0 });
        }
    }
    // Column j of the matrix holds the monomial coefficients of H_j.
    for step in 0..=16 {
        let s = step as f64 / 16.0;
        let b = hermite_basis(s);
        for j in 0..4 {
            let h = (0..4)
                .rev()
                .fold(0.0, |acc, k| acc * s + HERMITE_MATRIX[k][j]);
            assert!((h - b[j]).abs() < 1e-15);
        }
    }
}

#[test]
fn rational_quadratic_is_a_quarter_circle() {
    let c = Curve::rational_bezier(
        vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]],
        vec![1.0, FRAC_1_SQRT_2, 1.0],
    )
    .unwrap();
    for step in 0..=1000 {
        let t = step as f64 / 1000.0;
        let d = c.eval_derivs(t);
        assert!((d.point.length() - 1.0).abs() <= 1e-14, "t = {t}");
        assert!(d.point.dot(d.d1).abs() <= 1e-14);
    }
    // Unnormalised weights give the same curve (only ratios matter).
    let scaled = Curve::rational_bezier(
        vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]],
        vec![3.0, 3.0 * FRAC_1_SQRT_2, 3.0],
    )
    .unwrap();
    assert!((scaled.eval(0.37) - c.eval(0.37)).length() <= 1e-15);
}

#[test]
fn nurbs_full_circle_from_the_default_scene() {
    let scene = Scene::default_scene();
    let circle = scene
        .curves
        .iter()
        .find(|c| c.curve.kind() == CurveKind::Nurbs)
        .unwrap();
    let center = glam::DVec3::new(1.5, -3.0, 0.0);
    for step in 0..=400 {
        let (a, b) = circle.curve.domain();
        let t = a + (b - a) * step as f64 / 400.0;
        assert!(
            ((circle.curve.eval(t) - center).length() - 1.5).abs() <= 1e-14 * 4.5,
            "t = {t}"
        );
    }
}

#[test]
fn conics_from_one_weight() {
    // w < 1 ellipse, w = 1 parabola, w > 1 hyperbola: the conic's shoulder point at t = 1/2
    // divides the segment from the chord midpoint M to b1 in the ratio w : 1.
    let (b0, b1, b2) = (vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]);
    for w in [0.25, 0.5, 1.0, 2.0, 8.0] {
        let c = Curve::rational_bezier(vec![b0.clone(), b1.clone(), b2.clone()], vec![1.0, w, 1.0])
            .unwrap();
        let shoulder = c.eval(0.5);
        let expected_y = 2.0 * w / (1.0 + w);
        assert!((shoulder.y - expected_y).abs() < 1e-15 && (shoulder.x - 1.0).abs() < 1e-15);
    }
}

#[test]
fn lagrange_basis_at_the_notes_nodes() {
    let params = [0.0, 0.5, 1.0];
    assert_eq!(lagrange::lagrange_basis(&params, 1, 0.25), 0.75);
    let curve = Curve::lagrange(
        params.to_vec(),
        vec![vec![0.0, 0.0], vec![1.0, 1.0], vec![2.0, 0.0]],
    )
    .unwrap();
    assert_eq!(curve.eval(0.5).y, 1.0);
    assert_eq!(curve.eval(0.25).y, 0.75);
}

#[test]
fn default_scene_has_every_kind_and_is_valid() {
    let scene = Scene::default_scene();
    for kind in CurveKind::ALL {
        assert!(
            scene.curves.iter().any(|c| c.curve.kind() == kind),
            "default scene lacks {kind}"
        );
    }
    assert_eq!(scene.samples, Some(64));
}

#[test]
fn quarter_circle_area_by_green() {
    // An independent global check of the rational evaluation: the area under the arc.
    let c = Curve::rational_bezier(
        vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]],
        vec![1.0, FRAC_1_SQRT_2, 1.0],
    )
    .unwrap();
    let n = 2000;
    let mut area = 0.0;
    // Gauss–Legendre 3-point per panel of (x y' − y x')/2.
    let nodes = [
        (-0.774_596_669_241_483_4, 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        (0.774_596_669_241_483_4, 5.0 / 9.0),
    ];
    for k in 0..n {
        let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        for (x, w) in nodes {
            let t = 0.5 * (a + b) + 0.5 * (b - a) * x;
            let d = c.eval_derivs(t);
            area += 0.5 * (b - a) * w * 0.5 * (d.point.x * d.d1.y - d.point.y * d.d1.x);
        }
    }
    assert!((area - PI / 4.0).abs() < 1e-13, "{area}");
}
