//! Symmetric positive definite banded matrices with half-bandwidth 3 (the band of a cubic
//! B-spline's normal equations and curvature Gram matrix), and their Cholesky solve in O(n).

/// Half-bandwidth: a cubic B-spline basis function overlaps its three neighbours on each side.
pub const HALF_BANDWIDTH: usize = 3;
const BAND: usize = HALF_BANDWIDTH + 1;

/// A symmetric `n × n` matrix stored as its upper band: row `i` holds `A[i][i..=i+3]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetricBand {
    rows: Vec<[f64; BAND]>,
}

impl SymmetricBand {
    /// The `n × n` zero matrix.
    #[must_use]
    pub fn zeros(n: usize) -> Self {
        Self {
            rows: vec![[0.0; BAND]; n],
        }
    }

    /// The order `n`.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the matrix is empty (order 0).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Element `(i, j)`; zero outside the band.
    ///
    /// # Panics
    /// If `i` or `j` is not below the order.
    #[must_use]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        assert!(
            i < self.len() && j < self.len(),
            "({i}, {j}) outside {}",
            self.len()
        );
        let (i, j) = (i.min(j), i.max(j));
        if j - i > HALF_BANDWIDTH {
            0.0
        } else {
            self.rows[i][j - i]
        }
    }

    /// Adds `value` to `(i, j)` and, by symmetry, `(j, i)`; `|i − j| ≤ 3` (callers stay in the
    /// band by construction).
    pub(crate) fn add(&mut self, i: usize, j: usize, value: f64) {
        let (i, j) = (i.min(j), i.max(j));
        debug_assert!(j - i <= HALF_BANDWIDTH);
        self.rows[i][j - i] += value;
    }

    /// `self + scale · other`, element by element.
    pub(crate) fn add_scaled(&mut self, other: &Self, scale: f64) {
        for (row, other) in self.rows.iter_mut().zip(&other.rows) {
            for (a, b) in row.iter_mut().zip(other) {
                *a += scale * b;
            }
        }
    }

    /// The Cholesky factor `U` (`A = UᵀU`), in the same band layout; `Err(row)` when a pivot is
    /// not positive (the matrix is not positive definite to working precision).
    pub(crate) fn cholesky(&self) -> Result<Cholesky, usize> {
        let n = self.len();
        let scale = self.rows.iter().map(|r| r[0].abs()).fold(0.0, f64::max);
        let tiny = scale * 1e-13;
        let mut u = self.rows.clone();
        for i in 0..n {
            let mut pivot = u[i][0];
            for k in i.saturating_sub(HALF_BANDWIDTH)..i {
                pivot -= u[k][i - k] * u[k][i - k];
            }
            if pivot.is_nan() || pivot <= tiny {
                return Err(i);
            }
            let pivot = pivot.sqrt();
            u[i][0] = pivot;
            for j in i + 1..(i + BAND).min(n) {
                let mut value = u[i][j - i];
                for k in j.saturating_sub(HALF_BANDWIDTH)..i {
                    value -= u[k][i - k] * u[k][j - k];
                }
                u[i][j - i] = value / pivot;
            }
        }
        Ok(Cholesky { u })
    }
}

/// The Cholesky factor of a [`SymmetricBand`].
#[derive(Clone, Debug)]
pub(crate) struct Cholesky {
    u: Vec<[f64; BAND]>,
}

impl Cholesky {
    /// Solves `A x = b` in place (`b` becomes `x`), for `C` right-hand sides at once.
    pub(crate) fn solve_in_place<const C: usize>(&self, b: &mut [[f64; C]]) {
        let (u, n) = (&self.u, self.u.len());
        debug_assert_eq!(b.len(), n);
        for i in 0..n {
            for k in i.saturating_sub(HALF_BANDWIDTH)..i {
                let (bk, factor) = (b[k], u[k][i - k]);
                for (bi, bk) in b[i].iter_mut().zip(bk) {
                    *bi -= factor * bk;
                }
            }
            for bi in &mut b[i] {
                *bi /= u[i][0];
            }
        }
        for i in (0..n).rev() {
            for j in i + 1..(i + BAND).min(n) {
                let (bj, factor) = (b[j], u[i][j - i]);
                for (bi, bj) in b[i].iter_mut().zip(bj) {
                    *bi -= factor * bj;
                }
            }
            for bi in &mut b[i] {
                *bi /= u[i][0];
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::float_cmp)] // matrix oracles index; exact values are the point
mod tests {
    use super::*;

    #[test]
    fn solves_a_random_banded_system_like_a_dense_solve() {
        let n = 12;
        let mut a = SymmetricBand::zeros(n);
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for i in 0..n {
            for j in i..(i + 4).min(n) {
                let v = if i == j { 4.0 + next() } else { next() };
                a.add(i, j, v);
                dense[(i, j)] = v;
                dense[(j, i)] = v;
            }
        }
        let rhs: Vec<[f64; 2]> = (0..n).map(|_| [next(), next()]).collect();
        let mut x = rhs.clone();
        a.cholesky()
            .expect("diagonally dominant")
            .solve_in_place(&mut x);
        for c in 0..2 {
            let b = nalgebra::DVector::from_iterator(n, rhs.iter().map(|r| r[c]));
            let want = dense.clone().lu().solve(&b).expect("regular");
            for i in 0..n {
                assert!(
                    (x[i][c] - want[i]).abs() < 1e-12,
                    "{i}: {} vs {}",
                    x[i][c],
                    want[i]
                );
            }
        }
    }

    #[test]
    fn reports_where_positive_definiteness_fails() {
        let mut a = SymmetricBand::zeros(3);
        a.add(0, 0, 1.0);
        a.add(1, 1, 1.0);
        a.add(0, 1, 1.0); // [[1, 1], [1, 1]] is singular
        a.add(2, 2, 1.0);
        assert_eq!(a.cholesky().err(), Some(1));
    }
}
