//! Lagrange interpolation: the polynomial of degree n through `P_0 … P_n` at strictly
//! increasing parameters `t_0 < … < t_n`.

use super::vector::{Derivs, Vector};

/// The Lagrange basis polynomial `L_i^n(t) = Π_{j≠i} (t - t_j)/(t_i - t_j)`; `L_i(t_k) = δ_ik`.
/// Zero for `i` out of range.
pub fn lagrange_basis(params: &[f64], i: usize, t: f64) -> f64 {
    if i >= params.len() {
        return 0.0;
    }
    params
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(_, &tj)| (t - tj) / (params[i] - tj))
        .product()
}

/// `Σ P_i L_i(t)` straight from the definition (O(n²)); the independent check of
/// [`NewtonForm`].
pub fn lagrange_eval<V: Vector>(params: &[f64], points: &[V], t: f64) -> V {
    points.iter().enumerate().fold(V::ZERO, |acc, (i, &p)| {
        acc + p * lagrange_basis(params, i, t)
    })
}

/// The interpolating polynomial in Newton form `Σ a_k Π_{j<k} (t - t_j)` with divided
/// differences `a_k = [t_0 … t_k]P`, evaluated with its derivatives by a Horner-like scheme.
#[derive(Clone, Debug, PartialEq)]
pub struct NewtonForm<V> {
    params: Vec<f64>,
    coefficients: Vec<V>,
}

impl<V: Vector> NewtonForm<V> {
    /// Divided differences of `points` at `params` (which must be strictly increasing, as
    /// the curve validation guarantees; lengths must match).
    pub fn new(params: &[f64], points: &[V]) -> Self {
        let n = params.len().min(points.len());
        let mut a: Vec<V> = points[..n].to_vec();
        for k in 1..n {
            for i in (k..n).rev() {
                a[i] = (a[i] - a[i - 1]) * (1.0 / (params[i] - params[i - k]));
            }
        }
        Self {
            params: params[..n].to_vec(),
            coefficients: a,
        }
    }

    /// The Newton coefficients `a_0 … a_n`.
    pub fn coefficients(&self) -> &[V] {
        &self.coefficients
    }

    /// `p(t)`, `p'(t)`, `p''(t)`.
    pub fn eval_derivs(&self, t: f64) -> Derivs<V> {
        let (mut p, mut d1, mut d2) = (V::ZERO, V::ZERO, V::ZERO);
        for k in (0..self.coefficients.len()).rev() {
            // p_k(t) = a_k + (t - t_k) p_{k+1}(t), differentiated twice.
            let x = t - self.params[k];
            d2 = d2 * x + d1 * 2.0;
            d1 = d1 * x + p;
            p = p * x + self.coefficients[k];
        }
        Derivs { point: p, d1, d2 }
    }

    /// The monomial coefficients `c_0 … c_n` of the same polynomial (expanding the Newton
    /// form; well conditioned when the parameters are near the unit interval).
    pub fn to_monomial(&self) -> Vec<V> {
        let n = self.coefficients.len();
        let mut c = vec![V::ZERO; n];
        // Horner in polynomial arithmetic: c ← c·(t - t_k) + a_k.
        for k in (0..n).rev() {
            let tk = self.params[k];
            for j in (0..n).rev() {
                let lower = if j > 0 { c[j - 1] } else { V::ZERO };
                c[j] = lower - c[j] * tk;
            }
            c[0] = c[0] + self.coefficients[k];
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_kronecker_at_nodes_and_sums_to_one() {
        let params = [0.0, 0.3, 0.5, 1.2];
        for (k, &tk) in params.iter().enumerate() {
            for i in 0..params.len() {
                assert_eq!(
                    lagrange_basis(&params, i, tk),
                    if i == k { 1.0 } else { 0.0 }
                );
            }
        }
        for j in 0..=20 {
            let t = -0.5 + j as f64 / 10.0;
            let s: f64 = (0..params.len())
                .map(|i| lagrange_basis(&params, i, t))
                .sum();
            assert!((s - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn newton_form_matches_definition_and_monomials() {
        let params = [0.0, 0.3, 0.5, 1.2];
        let points = [1.0, -2.0, 0.5, 3.0];
        let nf = NewtonForm::new(&params, &points);
        let mono = nf.to_monomial();
        for j in 0..=20 {
            let t = -0.5 + j as f64 / 10.0;
            let d = nf.eval_derivs(t);
            assert!((d.point - lagrange_eval(&params, &points, t)).abs() < 1e-12);
            let m = crate::cpu::polynomial::horner_derivs(&mono, t);
            assert!((d.point - m.point).abs() < 1e-11);
            assert!((d.d1 - m.d1).abs() < 1e-10);
            assert!((d.d2 - m.d2).abs() < 1e-9);
        }
    }
}
