//! Small dense linear algebra that works in caller buffers (no allocation):
//! Cholesky factorisation and solves for symmetric positive-definite
//! matrices such as `M(q)`.

use nalgebra::DMatrix;

/// Factorises the symmetric positive-definite `a = L Lᵀ` in place: on
/// success the lower triangle of `a` holds `L` (the strict upper triangle is
/// left as it was). Returns the index of the first non-positive pivot
/// otherwise.
///
/// # Panics
/// If `a` is not square.
///
/// # Errors
/// `Err(k)` when the `k`-th pivot is not positive (or not finite): `a` is
/// not positive definite.
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), usize> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "cholesky_in_place: matrix is not square");
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(j);
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place for every column of `b`, with `L` the lower
/// triangle left by [`cholesky_in_place`].
///
/// # Panics
/// If `b` has fewer rows than `l`.
pub(crate) fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let n = l.nrows();
    for c in 0..b.ncols() {
        for i in 0..n {
            let mut s = b[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
        for i in (0..n).rev() {
            let mut s = b[(i, c)];
            for k in i + 1..n {
                s -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
    }
}

/// Writes `a⁻¹` into `out` from the factor `l` of `a` (both n × n).
///
/// # Panics
/// If `out` is smaller than `l`.
pub(crate) fn cholesky_inverse(l: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    out.fill(0.0);
    out.fill_diagonal(1.0);
    cholesky_solve_in_place(l, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_solve_inverse() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0]);
        let mut l = a.clone();
        cholesky_in_place(&mut l).expect("SPD");
        let mut b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 2.0, 1.0, -1.0, 3.0]);
        let b0 = b.clone();
        cholesky_solve_in_place(&l, &mut b);
        assert!((&a * &b - b0).amax() < 1e-14);
        let mut inv = DMatrix::zeros(3, 3);
        cholesky_inverse(&l, &mut inv);
        assert!((&a * &inv - DMatrix::identity(3, 3)).amax() < 1e-14);
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(cholesky_in_place(&mut bad), Err(1));
    }
}
