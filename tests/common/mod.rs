//! Test data shared by the test binaries: a small deterministic generator and a set of
//! curves of every kind and every degree the kernels take.
#![allow(dead_code)] // each test binary uses its own part

use curvetess::Curve;
use curvetess::packing::batch;

pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    pub fn points(&mut self, n: usize, dim: usize, scale: f64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| (0..dim).map(|_| self.range(-scale, scale)).collect())
            .collect()
    }
    /// `n` increasing values from `start`, steps uniform in [lo, hi).
    pub fn increasing_by(&mut self, n: usize, start: f64, lo: f64, hi: f64) -> Vec<f64> {
        let mut acc = start;
        (0..n)
            .map(|_| {
                let v = acc;
                acc += self.range(lo, hi);
                v
            })
            .collect()
    }
    /// `n` increasing values from `start`, some steps tiny (clustered knots).
    pub fn increasing(&mut self, n: usize, start: f64, clustered: bool) -> Vec<f64> {
        let mut acc = start;
        (0..n)
            .map(|_| {
                let v = acc;
                acc += if clustered && self.next() < 0.3 {
                    self.range(1e-3, 2e-3)
                } else {
                    self.range(0.2, 1.5)
                };
                v
            })
            .collect()
    }
}

/// A knot vector for `n` control points of degree `p`: clamped or not, with clustered and
/// repeated interior knots.
pub fn knots(r: &mut Lcg, n: usize, p: usize, clamped: bool, clustered: bool) -> Vec<f64> {
    let start = r.range(-2.0, 2.0);
    let mut k = r.increasing(n + p + 1, start, clustered);
    if clamped {
        let (a, b) = (k[p], k[n]);
        k.iter_mut().take(p).for_each(|x| *x = a);
        k.iter_mut().skip(n + 1).for_each(|x| *x = b);
    }
    if p >= 2 && n > p + 2 {
        // A double interior knot.
        k[p + 2] = k[p + 1];
    }
    k
}

/// Curves of every kind and every degree the kernels take, at several scales, with
/// coincident points and extreme weights mixed in.
pub fn test_curves(seed: u64) -> Vec<Curve> {
    let mut r = Lcg(seed);
    let mut out = Vec::new();
    let scales = [1e-6, 1.0, 1e3, 1e6];
    for n in 1..=batch::MAX_BEZIER_DEGREE {
        let dim = 2 + n % 2;
        let s = scales[n % scales.len()];
        let mut pts = r.points(n + 1, dim, s);
        if n % 5 == 0 {
            pts[1] = pts[0].clone(); // coincident control points
        }
        out.push(Curve::bezier(pts.clone()).unwrap());
        let w: Vec<f64> = (0..=n)
            .map(|i| {
                if i % 3 == 0 {
                    1e-3
                } else {
                    10f64.powf(r.range(-3.0, 3.0))
                }
            })
            .collect();
        out.push(Curve::rational_bezier(pts, w).unwrap());
    }
    for p in 1..=batch::MAX_BSPLINE_DEGREE {
        let dim = 3 - p % 2;
        let n = p + 1 + (p % 4) * 2;
        let s = scales[p % scales.len()];
        let k = knots(&mut r, n, p, p % 2 == 0, p % 3 == 0);
        out.push(Curve::bspline(p, k.clone(), r.points(n, dim, s)).unwrap());
        let w: Vec<f64> = (0..n).map(|_| 10f64.powf(r.range(-3.0, 3.0))).collect();
        out.push(Curve::nurbs(p, k, r.points(n, dim, s), w).unwrap());
    }
    for m in 2..8 {
        let dim = 2 + m % 2;
        let start = r.range(-3.0, 3.0);
        let params = r.increasing(m, start, m % 2 == 0);
        out.push(
            Curve::hermite(
                params.clone(),
                r.points(m, dim, 10.0),
                r.points(m, dim, 10.0),
            )
            .unwrap(),
        );
        out.push(Curve::lagrange(r.increasing(m, 0.0, false), r.points(m, dim, 10.0)).unwrap());
        out.push(Curve::catmull_rom(r.points(m + 1, dim, 10.0), [0.0, 0.5, 1.0][m % 3]).unwrap());
        let a = r.range(-2.0, 0.0);
        out.push(Curve::polynomial(r.points(m, dim, 3.0), [a, a + r.range(0.5, 3.0)]).unwrap());
    }
    // The Bézier form of a B-spline above the de Boor kernel's degree limit.
    out.push(Curve::bspline(20, knots(&mut r, 24, 20, true, false), r.points(24, 2, 1.0)).unwrap());
    out
}
