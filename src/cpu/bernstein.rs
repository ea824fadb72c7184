//! Bernstein polynomials `B_i^n(t) = C(n,i) t^i (1-t)^(n-i)` on [0, 1].

use super::vector::binomial;

/// All Bernstein polynomials of degree `n` at `t`, by the recursion
/// `B_i^n(t) = t·B_{i-1}^{n-1}(t) + (1-t)·B_i^{n-1}(t)` (no binomials, no powers, so it
/// is stable for any degree).
///
/// ```
/// let b = curvetess::cpu::bernstein::bernstein_all(2, 0.5);
/// assert_eq!(b, vec![0.25, 0.5, 0.25]);
/// ```
pub fn bernstein_all(n: usize, t: f64) -> Vec<f64> {
    let mut b = vec![0.0; n + 1];
    b[0] = 1.0;
    let s = 1.0 - t;
    for k in 1..=n {
        // Walk downwards so b[i-1] still holds degree k-1.
        for i in (1..=k).rev() {
            b[i] = t * b[i - 1] + s * b[i];
        }
        b[0] *= s;
    }
    b
}

/// One Bernstein polynomial `B_i^n(t)` by the recursion; zero for `i > n`.
pub fn bernstein(n: usize, i: usize, t: f64) -> f64 {
    if i > n {
        return 0.0;
    }
    bernstein_all(n, t)[i]
}

/// `B_i^n(t)` from the closed form `C(n,i) t^i (1-t)^(n-i)`; an independent check of
/// [`bernstein`] (less accurate for high degree).
pub fn bernstein_closed_form(n: usize, i: usize, t: f64) -> f64 {
    if i > n {
        return 0.0;
    }
    binomial(n, i) * t.powi(i as i32) * (1.0 - t).powi((n - i) as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recursion_matches_closed_form() {
        for n in 0..12 {
            for k in 0..=20 {
                let t = k as f64 / 20.0;
                for i in 0..=n {
                    let a = bernstein(n, i, t);
                    let b = bernstein_closed_form(n, i, t);
                    assert!((a - b).abs() < 1e-14, "n={n} i={i} t={t}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn out_of_range_index_is_zero() {
        assert_eq!(bernstein(3, 4, 0.5), 0.0);
        assert_eq!(bernstein_closed_form(3, 4, 0.5), 0.0);
    }
}
