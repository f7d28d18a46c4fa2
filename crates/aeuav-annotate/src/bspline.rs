//! Clamped cubic B-spline bases: knots, the four basis functions alive at a time with their first
//! and second derivatives (de Boor–Cox, as in Piegl and Tiller's algorithm A2.3), and the exact
//! curvature Gram matrix `Ω_jk = ∫ B_j''(t) B_k''(t) dt`.

use crate::banded::SymmetricBand;

/// Degree of the splines.
pub const DEGREE: usize = 3;
/// Basis functions alive on one knot span.
pub const ORDER: usize = DEGREE + 1;

/// A clamped cubic basis over strictly increasing breakpoints `u_0 < … < u_m`: knots
/// `[u_0 ×4, u_1, …, u_{m−1}, u_m ×4]`, `m + 3` basis functions. The spline is a cubic polynomial
/// on each `[u_j, u_{j+1}]` and C² at interior breakpoints.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicBasis {
    breakpoints: Vec<f64>,
    knots: Vec<f64>,
}

/// Values and derivatives of the four basis functions alive at one time: `values[d][a]` is the
/// `d`-th derivative of basis function `first + a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalBasis {
    /// Index of the first live basis function.
    pub first: usize,
    /// `[value, first derivative, second derivative]` of the four live functions.
    pub values: [[f64; ORDER]; 3],
}

impl CubicBasis {
    /// The basis over `breakpoints`, which must be at least two, finite and strictly increasing
    /// (callers check; this is the crate's internal contract).
    pub(crate) fn new(breakpoints: Vec<f64>) -> Self {
        debug_assert!(breakpoints.len() >= 2);
        debug_assert!(breakpoints.windows(2).all(|w| w[0] < w[1]));
        let (first, last) = (breakpoints[0], breakpoints[breakpoints.len() - 1]);
        let mut knots = Vec::with_capacity(breakpoints.len() + 2 * DEGREE);
        knots.extend([first; DEGREE]);
        knots.extend_from_slice(&breakpoints);
        knots.extend([last; DEGREE]);
        Self { breakpoints, knots }
    }

    /// The breakpoints (distinct knots).
    #[must_use]
    pub fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }

    /// The full knot vector, ends repeated four times.
    #[must_use]
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Number of basis functions (control points).
    #[must_use]
    pub fn len(&self) -> usize {
        self.breakpoints.len() + DEGREE - 1
    }

    /// Whether the basis has no functions (never, for a constructed basis).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The polynomial piece holding `t`: `j` with `u_j ≤ t < u_{j+1}`, clamped to the first and
    /// last piece (the last piece is closed at `u_m`).
    #[must_use]
    pub fn piece(&self, t: f64) -> usize {
        let pieces = self.breakpoints.len() - 1;
        self.breakpoints
            .partition_point(|&u| u <= t)
            .saturating_sub(1)
            .min(pieces - 1)
    }

    /// The live basis functions at `t` with two derivatives, as the polynomial of `piece`
    /// (exact inside it; outside it, the piece's polynomial continued).
    #[must_use]
    pub fn local(&self, t: f64, piece: usize) -> LocalBasis {
        let span = piece + DEGREE;
        let u = &self.knots;
        // ndu[j][r]: upper triangle the basis functions of degree j, lower triangle the knot
        // differences (Piegl & Tiller A2.3).
        let mut ndu = [[0.0f64; ORDER]; ORDER];
        let (mut left, mut right) = ([0.0f64; ORDER], [0.0f64; ORDER]);
        ndu[0][0] = 1.0;
        for j in 1..=DEGREE {
            left[j] = t - u[span + 1 - j];
            right[j] = u[span + j] - t;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        let mut values = [[0.0f64; ORDER]; 3];
        for (r, value) in values[0].iter_mut().enumerate() {
            *value = ndu[r][DEGREE];
        }
        for r in 0..ORDER {
            let mut a = [[0.0f64; ORDER]; 2];
            let (mut s1, mut s2) = (0, 1);
            a[0][0] = 1.0;
            for k in 1..=2usize {
                let mut d = 0.0;
                let (rk, pk) = (r as isize - k as isize, DEGREE - k);
                if rk >= 0 {
                    let rk = rk as usize;
                    a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                    d = a[s2][0] * ndu[rk][pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if r as isize - 1 <= pk as isize {
                    k - 1
                } else {
                    DEGREE - r
                };
                for j in j1..=j2 {
                    let index = (rk + j as isize) as usize;
                    a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][index];
                    d += a[s2][j] * ndu[index][pk];
                }
                if r <= pk {
                    a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                    d += a[s2][k] * ndu[r][pk];
                }
                values[k][r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let (d1, d2) = (DEGREE as f64, (DEGREE * (DEGREE - 1)) as f64);
        for v in &mut values[1] {
            *v *= d1;
        }
        for v in &mut values[2] {
            *v *= d2;
        }
        LocalBasis {
            first: piece,
            values,
        }
    }

    /// The live basis functions at `t` (its own piece).
    #[must_use]
    pub fn at(&self, t: f64) -> LocalBasis {
        self.local(t, self.piece(t))
    }

    /// The curvature Gram matrix `Ω_jk = ∫_{u_0}^{u_m} B_j'' B_k'' dt`, exactly: `B''` is linear
    /// on each piece, so two-point Gauss–Legendre per piece integrates the quadratic products
    /// without error.
    #[must_use]
    pub fn curvature_gram(&self) -> SymmetricBand {
        let mut omega = SymmetricBand::zeros(self.len());
        let offset = 0.5 / 3f64.sqrt();
        for (piece, w) in self.breakpoints.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (mid, length) = (0.5 * (a + b), b - a);
            for node in [mid - offset * length, mid + offset * length] {
                let local = self.local(node, piece);
                let second = local.values[2];
                for i in 0..ORDER {
                    for j in i..ORDER {
                        omega.add(piece + i, piece + j, 0.5 * length * second[i] * second[j]);
                    }
                }
            }
        }
        omega
    }
}

impl LocalBasis {
    /// `Σ_a values[derivative][a] · coefficients[first + a]`.
    #[must_use]
    pub fn combine(&self, derivative: usize, coefficients: &[f64]) -> f64 {
        self.values[derivative]
            .iter()
            .zip(&coefficients[self.first..self.first + ORDER])
            .map(|(b, c)| b * c)
            .sum()
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::float_cmp)] // matrix oracles index; exact values are the point
mod tests {
    use super::*;

    /// Cox–de Boor by its recursive definition, independent of the algorithm above.
    fn cox_de_boor(knots: &[f64], j: usize, p: usize, t: f64, last: bool) -> f64 {
        if p == 0 {
            let (a, b) = (knots[j], knots[j + 1]);
            let inside = a <= t && t < b;
            // Close the last non-empty span on the right so the basis covers t = u_m.
            let at_end = last && b == knots[knots.len() - 1] && a < b && t == b;
            return f64::from(u8::from(inside || at_end));
        }
        let mut value = 0.0;
        let d1 = knots[j + p] - knots[j];
        if d1 > 0.0 {
            value += (t - knots[j]) / d1 * cox_de_boor(knots, j, p - 1, t, last);
        }
        let d2 = knots[j + p + 1] - knots[j + 1];
        if d2 > 0.0 {
            value += (knots[j + p + 1] - t) / d2 * cox_de_boor(knots, j + 1, p - 1, t, last);
        }
        value
    }

    fn basis() -> CubicBasis {
        CubicBasis::new(vec![0.0, 0.07, 0.2, 0.21, 0.5, 0.9, 1.3])
    }

    #[test]
    fn local_values_match_the_recursive_definition_and_sum_to_one() {
        let b = basis();
        for k in 0..=260 {
            let t = 1.3 * f64::from(k) / 260.0;
            let local = b.at(t);
            let sum: f64 = local.values[0].iter().sum();
            assert!(
                (sum - 1.0).abs() < 1e-14,
                "partition of unity at {t}: {sum}"
            );
            for j in 0..b.len() {
                let want = cox_de_boor(b.knots(), j, DEGREE, t, true);
                let got = if (local.first..local.first + ORDER).contains(&j) {
                    local.values[0][j - local.first]
                } else {
                    0.0
                };
                assert!(
                    (got - want).abs() < 1e-13,
                    "B_{j}({t}) = {got}, want {want}"
                );
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let b = basis();
        let coefficients: Vec<f64> = (0..b.len()).map(|j| (j as f64 * 1.7).sin()).collect();
        let value = |t: f64, piece: usize, d: usize| b.local(t, piece).combine(d, &coefficients);
        for &t in &[0.03, 0.1, 0.205, 0.4, 0.77, 1.2] {
            let piece = b.piece(t);
            let h = 1e-5;
            let d1 = (value(t + h, piece, 0) - value(t - h, piece, 0)) / (2.0 * h);
            let d2 = (value(t + h, piece, 1) - value(t - h, piece, 1)) / (2.0 * h);
            assert!(
                (value(t, piece, 1) - d1).abs() < 1e-5 * (1.0 + d1.abs()),
                "f' at {t}"
            );
            assert!(
                (value(t, piece, 2) - d2).abs() < 1e-4 * (1.0 + d2.abs()),
                "f'' at {t}"
            );
        }
    }

    #[test]
    fn second_derivative_is_continuous_at_interior_breakpoints() {
        let b = basis();
        let coefficients: Vec<f64> = (0..b.len()).map(|j| (j as f64).powi(2) - 3.0).collect();
        for piece in 1..b.breakpoints().len() - 1 {
            let u = b.breakpoints()[piece];
            for d in 0..3 {
                let left = b.local(u, piece - 1).combine(d, &coefficients);
                let right = b.local(u, piece).combine(d, &coefficients);
                assert!(
                    (left - right).abs() < 1e-9 * (1.0 + left.abs()),
                    "d{d} at {u}: {left} vs {right}"
                );
            }
        }
    }

    #[test]
    fn curvature_gram_equals_a_numerical_integral() {
        let b = basis();
        let omega = b.curvature_gram();
        // Composite Simpson over 2000 panels per piece of the products of second derivatives.
        let n = b.len();
        let mut numeric = vec![vec![0.0f64; n]; n];
        for (piece, w) in b.breakpoints().windows(2).enumerate() {
            let panels = 2000;
            let h = (w[1] - w[0]) / f64::from(panels);
            for k in 0..=panels {
                let t = w[0] + h * f64::from(k);
                let weight = if k == 0 || k == panels {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let local = b.local(t, piece);
                for i in 0..ORDER {
                    for j in 0..ORDER {
                        numeric[piece + i][piece + j] +=
                            weight * h / 3.0 * local.values[2][i] * local.values[2][j];
                    }
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                let want = numeric[i][j];
                assert!(
                    (omega.get(i, j) - want).abs() < 1e-8 * (1.0 + want.abs()),
                    "Ω[{i}][{j}]"
                );
            }
        }
    }

    #[test]
    fn uniform_interior_rows_have_the_known_stencil() {
        let h = 0.25;
        let b = CubicBasis::new((0..=12).map(|k| h * f64::from(k)).collect());
        let omega = b.curvature_gram();
        let want = [1.0 / 6.0, 0.0, -1.5, 8.0 / 3.0, -1.5, 0.0, 1.0 / 6.0];
        let row = 7;
        for (k, w) in want.iter().enumerate() {
            let got = omega.get(row, row + k - 3);
            assert!((got - w / h.powi(3)).abs() < 1e-9, "offset {k}: {got}");
        }
    }
}
