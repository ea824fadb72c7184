//! Property tests of the f64 reference: basis identities, invariances, derivatives, and
//! that every exact transformation (subdivision, degree elevation, knot insertion, change
//! of basis) leaves the curve unchanged to 1e-12 of its extent.

use curvetess::Curve;
use curvetess::cpu::bspline::BSpline;
use curvetess::cpu::{bernstein, bezier, convert, hermite, polynomial};
use glam::{DMat3, DVec3};
use proptest::prelude::*;

/// Largest coordinate magnitude of a point set (at least 1), the scale of "1e-12 of extent".
fn extent(points: &[DVec3]) -> f64 {
    points
        .iter()
        .map(|p| p.abs().max_element())
        .fold(1.0, f64::max)
}

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).abs().max_element() <= tol
}

fn coord() -> impl Strategy<Value = f64> {
    -10.0..10.0f64
}

fn point(dim: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(coord(), dim)
}

/// 2 to `max` points, all of one dimension (2 or 3).
fn polygon(max: usize) -> impl Strategy<Value = Vec<Vec<f64>>> {
    (2usize..=3).prop_flat_map(move |dim| prop::collection::vec(point(dim), 2..=max))
}

fn to_dvec(p: &[Vec<f64>]) -> Vec<DVec3> {
    p.iter()
        .map(|q| DVec3::new(q[0], q[1], q.get(2).copied().unwrap_or(0.0)))
        .collect()
}

fn weights(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.05..20.0f64, n)
}

/// A valid B-spline: degree 1..=5, random (possibly repeated, possibly clamped) knots.
fn bspline_parts() -> impl Strategy<Value = (usize, Vec<f64>, Vec<Vec<f64>>)> {
    (1usize..=5, 0usize..=7, 2usize..=3, any::<bool>()).prop_flat_map(|(p, extra, dim, clamped)| {
        let n = p + 1 + extra;
        let steps =
            prop::collection::vec(prop_oneof![1 => Just(0.0), 3 => 0.05..1.0f64], n + p + 1);
        (
            Just(p),
            steps,
            prop::collection::vec(point(dim), n),
            Just(clamped),
        )
            .prop_filter_map("knot vector must be valid", |(p, steps, pts, clamped)| {
                let mut acc = 0.0;
                let mut knots: Vec<f64> = steps
                    .iter()
                    .map(|s| {
                        acc += s;
                        acc
                    })
                    .collect();
                if clamped {
                    let n = pts.len();
                    let (a, b) = (knots[p], knots[n]);
                    for k in knots.iter_mut().take(p) {
                        *k = a;
                    }
                    for k in knots.iter_mut().skip(n + 1) {
                        *k = b;
                    }
                }
                BSpline::new(p, knots.clone(), to_dvec(&pts))
                    .ok()
                    .map(|_| (p, knots, pts))
            })
    })
}

/// Parameters spread over [a, b]: the ends and `k` interior values from `u ∈ [0,1]`.
fn params_in(a: f64, b: f64, u: &[f64]) -> Vec<f64> {
    let mut t = vec![a, b];
    t.extend(u.iter().map(|s| a + (b - a) * s));
    t
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::with_cases(200) })]

    #[test]
    fn bernstein_partition_of_unity_positivity_symmetry(n in 0usize..40, t in 0.0..=1.0f64) {
        let b = bernstein::bernstein_all(n, t);
        let sum: f64 = b.iter().sum();
        prop_assert!((sum - 1.0).abs() <= 1e-14);
        prop_assert!(b.iter().all(|&x| x >= 0.0));
        let mirrored = bernstein::bernstein_all(n, 1.0 - t);
        for i in 0..=n {
            // 1 - t is rounded, and the recursion is backward stable with γ_{2n}: 4(n+1)ε.
            prop_assert!((b[i] - mirrored[n - i]).abs() <= 4.0 * (n + 1) as f64 * f64::EPSILON);
        }
    }

    #[test]
    fn bspline_basis_partition_of_unity_and_positivity((p, knots, pts) in bspline_parts(), u in 0.0..=1.0f64) {
        let c = BSpline::new(p, knots, to_dvec(&pts)).unwrap();
        let (a, b) = c.domain();
        let t = a + (b - a) * u;
        let n = c.basis_all(t);
        prop_assert!((n.iter().sum::<f64>() - 1.0).abs() <= 1e-13);
        prop_assert!(n.iter().all(|&x| x >= 0.0));
        // The fast triangular scheme agrees with the Cox–de Boor definition off the end knot.
        if t < b {
            for (i, &v) in n.iter().enumerate() {
                let slow = curvetess::cpu::bspline::cox_de_boor(c.knots(), i, p, t);
                prop_assert!((v - slow).abs() <= 1e-12, "N_{i} = {v} vs {slow}");
            }
        }
    }

    #[test]
    fn bezier_symmetry_endpoints_and_end_derivatives(pts in polygon(12), u in 0.0..=1.0f64) {
        let b = to_dvec(&pts);
        let n = (b.len() - 1) as f64;
        let tol = 1e-12 * extent(&b);
        let mut rev = b.clone();
        rev.reverse();
        prop_assert!(close(bezier::de_casteljau(&b, u), bezier::de_casteljau(&rev, 1.0 - u), tol));
        let c = Curve::bezier(pts).unwrap();
        let d0 = c.eval_derivs(0.0);
        let d1 = c.eval_derivs(1.0);
        prop_assert_eq!(d0.point, b[0]);
        prop_assert_eq!(d1.point, b[b.len() - 1]);
        prop_assert!(close(d0.d1, (b[1] - b[0]) * n, tol * n));
        prop_assert!(close(d1.d1, (b[b.len() - 1] - b[b.len() - 2]) * n, tol * n));
    }

    #[test]
    fn bezier_and_rational_stay_in_convex_hull(pts in polygon(10), ws in weights(10), u in 0.0..=1.0f64, dir in point(3)) {
        let b = to_dvec(&pts);
        let w = &ws[..b.len()];
        let v = DVec3::from_slice(&dir);
        let bound = b.iter().map(|q| q.dot(v)).fold(f64::NEG_INFINITY, f64::max);
        let tol = 1e-12 * extent(&b) * v.length().max(1.0);
        let p = Curve::bezier(pts.clone()).unwrap().eval(u);
        prop_assert!(p.dot(v) <= bound + tol);
        let r = Curve::rational_bezier(pts, w.to_vec()).unwrap().eval(u);
        prop_assert!(r.dot(v) <= bound + tol);
    }

    #[test]
    fn bspline_stays_in_local_convex_hull((p, knots, pts) in bspline_parts(), u in 0.0..=1.0f64, dir in point(3)) {
        let c = BSpline::new(p, knots, to_dvec(&pts)).unwrap();
        let (a, b) = c.domain();
        let t = a + (b - a) * u;
        let l = c.find_span(t);
        let v = DVec3::from_slice(&dir);
        let local = &c.points()[l - p..=l];
        let bound = local.iter().map(|q| q.dot(v)).fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(c.de_boor(t).dot(v) <= bound + 1e-12 * extent(c.points()) * v.length().max(1.0));
    }

    #[test]
    fn subdivision_leaves_the_curve_unchanged(pts in polygon(16), split in 0.01..0.99f64, u in 0.0..=1.0f64) {
        let b = to_dvec(&pts);
        let (left, right) = bezier::subdivide(&b, split);
        let tol = 1e-12 * extent(&b);
        prop_assert!(close(bezier::de_casteljau(&left, u), bezier::de_casteljau(&b, split * u), tol));
        prop_assert!(close(bezier::de_casteljau(&right, u), bezier::de_casteljau(&b, split + (1.0 - split) * u), tol));
    }

    #[test]
    fn degree_elevation_leaves_the_curve_unchanged(pts in polygon(12), times in 1usize..6, u in 0.0..=1.0f64) {
        let b = to_dvec(&pts);
        let e = bezier::elevate_by(&b, times);
        prop_assert_eq!(e.len(), b.len() + times);
        prop_assert!(close(bezier::de_casteljau(&e, u), bezier::de_casteljau(&b, u), 1e-12 * extent(&b)));
    }

    #[test]
    fn knot_insertion_leaves_the_curve_unchanged((p, knots, pts) in bspline_parts(), at in 0.0..=1.0f64, times in 1usize..=5, us in prop::collection::vec(0.0..=1.0f64, 8)) {
        let c = BSpline::new(p, knots, to_dvec(&pts)).unwrap();
        let (a, b) = c.domain();
        let t = a + (b - a) * at;
        let target = (c.multiplicity(t) + times).min(p);
        let r = c.insert_knot_to_multiplicity(t, target).unwrap();
        let tol = 1e-12 * extent(c.points());
        for s in params_in(a, b, &us) {
            prop_assert!(close(r.de_boor(s), c.de_boor(s), tol), "at {}", s);
        }
        // At full multiplicity p the curve passes through a control point.
        if r.multiplicity(t) == p && t > a && t < b {
            prop_assert!(r.points().iter().any(|q| close(*q, c.de_boor(t), tol)));
        }
    }

    #[test]
    fn bspline_bezier_decomposition_is_exact((p, knots, pts) in bspline_parts(), us in prop::collection::vec(0.0..=1.0f64, 8)) {
        let c = Curve::bspline(p, knots, pts).unwrap();
        let pieces = c.to_bezier_pieces();
        let tol = 1e-12 * extent(&c.control_points());
        let (a, b) = c.domain();
        for s in params_in(a, b, &us) {
            prop_assert!(close(pieces.eval_derivs(s).point.truncate(), c.eval(s), tol));
        }
    }

    #[test]
    fn clamped_single_span_bspline_is_bernstein(n in 1usize..12, u in 0.0..=1.0f64) {
        let mut knots = vec![0.0; n + 1];
        knots.extend(vec![1.0; n + 1]);
        let c = BSpline::new(n, knots, vec![0.0f64; n + 1]).unwrap();
        let basis = c.basis_all(u);
        let bern = bernstein::bernstein_all(n, u);
        for i in 0..=n {
            prop_assert!((basis[i] - bern[i]).abs() <= 1e-14);
        }
    }

    #[test]
    fn affine_invariance_of_every_affine_invariant_kind(
        pts in prop::collection::vec(point(3), 4..8),
        ws in weights(8),
        m in prop::collection::vec(-2.0..2.0f64, 9),
        shift in point(3),
        u in 0.0..=1.0f64,
    ) {
        let a = DMat3::from_cols_slice(&m);
        let s = DVec3::from_slice(&shift);
        let map = |p: &Vec<f64>| (a * DVec3::from_slice(p) + s).to_array().to_vec();
        let lin = |p: &Vec<f64>| (a * DVec3::from_slice(p)).to_array().to_vec();
        let n = pts.len();
        let mapped: Vec<Vec<f64>> = pts.iter().map(map).collect();
        let params: Vec<f64> = (0..n).map(|i| i as f64 * 0.7 + (i * i) as f64 * 0.1).collect();
        let mut knots = vec![0.0; 3];
        knots.extend((1..=n - 3).map(|i| i as f64));
        knots.extend(vec![(n - 2) as f64; 3]);
        let pairs: Vec<(Curve, Curve)> = vec![
            (Curve::bezier(pts.clone()).unwrap(), Curve::bezier(mapped.clone()).unwrap()),
            (Curve::rational_bezier(pts.clone(), ws[..n].to_vec()).unwrap(), Curve::rational_bezier(mapped.clone(), ws[..n].to_vec()).unwrap()),
            (Curve::bspline(2, knots.clone(), pts.clone()).unwrap(), Curve::bspline(2, knots.clone(), mapped.clone()).unwrap()),
            (Curve::nurbs(2, knots.clone(), pts.clone(), ws[..n].to_vec()).unwrap(), Curve::nurbs(2, knots, mapped.clone(), ws[..n].to_vec()).unwrap()),
            (Curve::lagrange(params.clone(), pts.clone()).unwrap(), Curve::lagrange(params.clone(), mapped.clone()).unwrap()),
            (
                Curve::hermite(params.clone(), pts.clone(), pts.iter().rev().cloned().collect()).unwrap(),
                Curve::hermite(params.clone(), mapped.clone(), pts.iter().rev().map(lin).collect()).unwrap(),
            ),
            (Curve::catmull_rom(pts.clone(), 0.0).unwrap(), Curve::catmull_rom(mapped.clone(), 0.0).unwrap()),
            (
                Curve::polynomial(pts.clone(), [-1.0, 2.0]).unwrap(),
                Curve::polynomial(std::iter::once(map(&pts[0])).chain(pts[1..].iter().map(lin)).collect(), [-1.0, 2.0]).unwrap(),
            ),
        ];
        for (orig, moved) in pairs {
            let (t0, t1) = orig.domain();
            let t = t0 + (t1 - t0) * u;
            let expect = a * orig.eval(t) + s;
            let scale = extent(&moved.control_points()).max(extent(&[expect]));
            // Lagrange and polynomial values can exceed the control points; compare relative to the value too.
            prop_assert!(close(moved.eval(t), expect, 1e-11 * scale), "{} at {}", orig.kind(), t);
        }
    }

    #[test]
    fn derivatives_match_finite_differences(pts in prop::collection::vec(point(2), 5..7), ws in weights(7), u in 0.05..0.95f64) {
        let n = pts.len();
        let params: Vec<f64> = (0..n).map(|i| i as f64 + 0.3 * (i % 2) as f64).collect();
        let uniform_knots: Vec<f64> = (0..n + 4).map(|i| i as f64).collect();
        let curves = vec![
            Curve::bezier(pts.clone()).unwrap(),
            Curve::rational_bezier(pts.clone(), ws[..n].to_vec()).unwrap(),
            Curve::bspline(3, uniform_knots.clone(), pts.clone()).unwrap(),
            Curve::nurbs(3, uniform_knots, pts.clone(), ws[..n].to_vec()).unwrap(),
            Curve::hermite(params.clone(), pts.clone(), pts.iter().rev().cloned().collect()).unwrap(),
            Curve::polynomial(pts.clone(), [-1.0, 1.5]).unwrap(),
            Curve::lagrange(params, pts.clone()).unwrap(),
        ];
        // Shrinking may make consecutive points equal, which centripetal Catmull–Rom rejects.
        let curves: Vec<Curve> = curves.into_iter().chain(Curve::catmull_rom(pts.clone(), 0.5).ok()).collect();
        for c in curves {
            let bp = c.breakpoints();
            // Stay inside one polynomial piece: pick the middle of the span containing u.
            let (t0, t1) = c.domain();
            let guess = t0 + (t1 - t0) * u;
            let i = bp.partition_point(|&b| b <= guess).clamp(1, bp.len() - 1);
            let (s0, s1) = (bp[i - 1], bp[i]);
            let t = 0.5 * (s0 + s1);
            let h = 1e-3 * (s1 - s0);
            let d = c.eval_derivs(t);
            // Central differences with one Richardson step: truncation error O(h⁴).
            let richardson = |f: &dyn Fn(f64) -> DVec3| {
                let central = |h: f64| (f(t + h) - f(t - h)) / (2.0 * h);
                (central(h / 2.0) * 4.0 - central(h)) / 3.0
            };
            let fd1 = richardson(&|x| c.eval(x));
            let fd2 = richardson(&|x| c.eval_derivs(x).d1);
            // Scale of a derivative: its size, or the size of what it is the derivative of
            // over the span (cancellation in the difference quotient is relative to that).
            let span = s1 - s0;
            let scale1 = d.d1.abs().max_element().max(d.point.abs().max_element() / span).max(1.0);
            let scale2 = d.d2.abs().max_element().max(d.d1.abs().max_element() / span).max(1.0);
            prop_assert!(close(d.d1, fd1, 1e-7 * scale1), "{} d1 {:?} vs {:?}", c.kind(), d.d1, fd1);
            prop_assert!(close(d.d2, fd2, 1e-7 * scale2), "{} d2 {:?} vs {:?}", c.kind(), d.d2, fd2);
        }
    }

    #[test]
    fn every_kind_converts_exactly_to_bezier_pieces(pts in prop::collection::vec(point(3), 2..8), ws in weights(8), alpha in prop_oneof![Just(0.0), Just(0.5), Just(1.0)], us in prop::collection::vec(0.0..=1.0f64, 8)) {
        let n = pts.len();
        let params: Vec<f64> = (0..n).map(|i| (i as f64).powf(1.3)).collect();
        let p = (n - 1).min(3);
        let mut knots = vec![0.0; p + 1];
        knots.extend((1..n - p).map(|i| i as f64 / (n - p) as f64));
        knots.extend(vec![1.0; p + 1]);
        let mut curves = vec![
            Curve::bezier(pts.clone()).unwrap(),
            Curve::rational_bezier(pts.clone(), ws[..n].to_vec()).unwrap(),
            Curve::bspline(p, knots.clone(), pts.clone()).unwrap(),
            Curve::nurbs(p, knots, pts.clone(), ws[..n].to_vec()).unwrap(),
            Curve::hermite(params.clone(), pts.clone(), pts.iter().rev().cloned().collect()).unwrap(),
            Curve::polynomial(pts.clone(), [0.5, 2.0]).unwrap(),
            Curve::lagrange(params, pts.clone()).unwrap(),
        ];
        if let Ok(cr) = Curve::catmull_rom(pts.clone(), alpha) {
            curves.push(cr);
        }
        for c in curves {
            let pieces = c.to_bezier_pieces();
            let (a, b) = c.domain();
            for t in params_in(a, b, &us) {
                let h = pieces.eval_derivs(t).point;
                let expect = c.eval(t);
                let got = h.truncate() / h.w;
                let scale = extent(&c.control_points()).max(extent(&[expect]));
                prop_assert!(close(got, expect, 1e-12 * scale), "{} at {}: {:?} vs {:?}", c.kind(), t, got, expect);
            }
        }
    }

    #[test]
    fn monomial_bezier_round_trip(c in prop::collection::vec(-10.0..10.0f64, 1..16)) {
        // The change of basis has condition number κ = ‖M‖∞‖M⁻¹‖∞ (48 for cubics, 5e7 for
        // degree 15), so a round trip may lose ε·κ relative to the coefficients.
        let n = c.len() - 1;
        let row_sum = |j: usize| (0..=j).map(|i| curvetess::cpu::vector::binomial(j, i) / curvetess::cpu::vector::binomial(n, i)).sum::<f64>();
        let inv_row_sum = |i: usize| curvetess::cpu::vector::binomial(n, i) * (0..=i).map(|j| curvetess::cpu::vector::binomial(i, j)).sum::<f64>();
        let kappa = (0..=n).map(row_sum).fold(0.0, f64::max) * (0..=n).map(inv_row_sum).fold(0.0, f64::max);
        let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let tol = 8.0 * f64::EPSILON * kappa * scale;
        let back = convert::bezier_to_monomial(&convert::monomial_to_bezier(&c));
        for (x, y) in c.iter().zip(&back) {
            prop_assert!((x - y).abs() <= tol, "{} vs {} (tol {})", x, y, tol);
        }
        let b = convert::monomial_to_bezier(&c);
        let again = convert::monomial_to_bezier(&convert::bezier_to_monomial(&b));
        let bscale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (x, y) in b.iter().zip(&again) {
            prop_assert!((x - y).abs() <= 8.0 * f64::EPSILON * kappa * bscale);
        }
        // Both forms are the same polynomial.
        for s in [0.0, 0.3, 1.0] {
            let magnitude: f64 = c.iter().map(|x| x.abs()).sum();
            prop_assert!((bezier::de_casteljau(&b, s) - polynomial::horner(&c, s)).abs() <= 4.0 * (n + 1) as f64 * f64::EPSILON * magnitude);
        }
    }

    #[test]
    fn hermite_bezier_round_trip(p0 in coord(), m0 in coord(), m1 in coord(), p1 in coord(), delta in 0.1..5.0f64, s in 0.0..=1.0f64) {
        let b = convert::hermite_segment_to_bezier(p0, m0, m1, p1, delta);
        // Back: tangents from the end differences of the Bézier polygon.
        let (m0b, m1b) = (3.0 * (b[1] - b[0]) / delta, 3.0 * (b[3] - b[2]) / delta);
        prop_assert!((m0b - m0).abs() <= 1e-12 * (1.0 + m0.abs()));
        prop_assert!((m1b - m1).abs() <= 1e-12 * (1.0 + m1.abs()));
        let h = hermite::segment_derivs(p0, m0, m1, p1, delta, s);
        prop_assert!((bezier::de_casteljau(&b, s) - h.point).abs() <= 1e-12 * 10.0 * (1.0 + delta));
    }

    #[test]
    fn lagrange_to_monomial_round_trip(ys in prop::collection::vec(coord(), 2..9)) {
        let n = ys.len();
        let params: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let mono = convert::lagrange_to_monomial(&params, &ys);
        for (t, y) in params.iter().zip(&ys) {
            let err = (polynomial::horner(&mono, *t) - y).abs();
            let magnitude: f64 = mono.iter().map(|x| x.abs()).sum();
            // Evaluating the monomial form loses ε·Σ|c_i| (equispaced interpolants have large
            // alternating coefficients); the expansion itself must not lose more than that.
            prop_assert!(err <= 4.0 * n as f64 * f64::EPSILON * magnitude.max(1.0), "error {} with coefficient magnitude {}", err, magnitude);
        }
    }
}
