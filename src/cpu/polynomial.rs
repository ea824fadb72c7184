//! Polynomials in the monomial basis, `p(t) = c_0 + c_1 t + … + c_n t^n`, evaluated by
//! Horner's scheme.

use super::vector::{Derivs, Vector};

/// `p(t)` by Horner's scheme `(…((c_n t + c_{n-1}) t + c_{n-2}) t + …) t + c_0`:
/// n multiplications and n additions. Zero for no coefficients.
///
/// ```
/// // 1 + 2t + 3t² at t = 2
/// assert_eq!(curvetess::cpu::polynomial::horner(&[1.0, 2.0, 3.0], 2.0), 17.0);
/// ```
pub fn horner<V: Vector>(coefficients: &[V], t: f64) -> V {
    coefficients
        .iter()
        .rev()
        .fold(V::ZERO, |acc, &c| acc * t + c)
}

/// `p(t)`, `p'(t)` and `p''(t)` in one pass (Horner's scheme applied to the value and its
/// derivatives together).
pub fn horner_derivs<V: Vector>(coefficients: &[V], t: f64) -> Derivs<V> {
    let (mut p, mut d1, mut d2) = (V::ZERO, V::ZERO, V::ZERO);
    for &c in coefficients.iter().rev() {
        d2 = d2 * t + d1 * 2.0;
        d1 = d1 * t + p;
        p = p * t + c;
    }
    Derivs { point: p, d1, d2 }
}

/// The coefficients of `p'`: `(c_1, 2 c_2, …, n c_n)`.
pub fn derivative_coefficients<V: Vector>(coefficients: &[V]) -> Vec<V> {
    coefficients
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, &c)| c * i as f64)
        .collect()
}

/// The coefficients of `q(s) = p(a + h·s)`: a Taylor shift to `a` followed by a scaling by
/// `h`. Used to move a polynomial on `[a, a+h]` to the unit interval.
pub fn reparameterize<V: Vector>(coefficients: &[V], a: f64, h: f64) -> Vec<V> {
    // Repeated synthetic division by (t - a) gives the Taylor coefficients at a.
    let mut c = coefficients.to_vec();
    let n = c.len();
    for k in 0..n {
        for j in (k..n - 1).rev() {
            let next = c[j + 1];
            c[j] = c[j] + next * a;
        }
    }
    let mut scale = 1.0;
    for ck in c.iter_mut() {
        *ck = *ck * scale;
        scale *= h;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_coefficient_derivatives() {
        let c = [3.0, -1.0, 0.5, 2.0, -0.25];
        let dc = derivative_coefficients(&c);
        let ddc = derivative_coefficients(&dc);
        for j in -10..=10 {
            let t = j as f64 / 4.0;
            let d = horner_derivs(&c, t);
            assert!((d.point - horner(&c, t)).abs() < 1e-12);
            assert!((d.d1 - horner(&dc, t)).abs() < 1e-12);
            assert!((d.d2 - horner(&ddc, t)).abs() < 1e-12);
        }
    }

    #[test]
    fn reparameterization_is_a_substitution() {
        let c = [3.0, -1.0, 0.5, 2.0];
        let q = reparameterize(&c, -1.5, 2.5);
        for j in 0..=10 {
            let s = j as f64 / 10.0;
            assert!((horner(&q, s) - horner(&c, -1.5 + 2.5 * s)).abs() < 1e-12);
        }
    }
}
