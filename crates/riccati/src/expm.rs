//! The matrix exponential `e^A` by scaling and squaring with Padé
//! approximants (Higham 2005, *The scaling and squaring method for the
//! matrix exponential revisited*, SIAM J. Matrix Anal. Appl. 26(4)).
//!
//! The degree m ∈ {3, 5, 7, 9, 13} is the smallest whose backward-error
//! bound θ_m covers `‖A‖₁`; beyond θ₁₃ the matrix is scaled by `2^{−s}`
//! and the [13/13] approximant squared s times. The backward error is below
//! the unit roundoff; the forward error is bounded by the condition number
//! of the exponential (measured in the tests: ~1e-15 relative on rotations
//! and nilpotent matrices, ~1e-14 against `e^A e^{−A} = I` on random 8×8).
//! This is the LTI state-transition matrix `Φ(t, t₀) = e^{A(t−t₀)}`.

use nalgebra::DMatrix;

use crate::Error;
use crate::system::check_finite;
use crate::weights::check_square;

const THETA: [(usize, f64); 4] = [
    (3, 1.495_585_217_958_292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504_178_996_162_932e-1),
    (9, 2.097_847_961_257_068),
];
const THETA_13: f64 = 5.371_920_351_148_152;

const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [
    17_297_280.0,
    8_648_640.0,
    1_995_840.0,
    277_200.0,
    25_200.0,
    1_512.0,
    56.0,
    1.0,
];
const B9: [f64; 10] = [
    17_643_225_600.0,
    8_821_612_800.0,
    2_075_673_600.0,
    302_702_400.0,
    30_270_240.0,
    2_162_160.0,
    110_880.0,
    3_960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// `e^A` for a square, finite `A` (field `"A"` in errors).
///
/// ```
/// use shri_riccati::{expm, nalgebra::DMatrix};
/// let t = 0.7;
/// let e = expm(&DMatrix::from_row_slice(2, 2, &[0.0, -t, t, 0.0]))?;
/// assert!((e[(0, 0)] - t.cos()).abs() < 1e-15 && (e[(1, 0)] - t.sin()).abs() < 1e-15);
/// # Ok::<(), shri_riccati::Error>(())
/// ```
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    check_finite("A", a)?;
    check_square("A", a)?;
    let norm = norm1(a);
    for &(m, theta) in &THETA {
        if norm <= theta {
            let coeffs: &[f64] = match m {
                3 => &B3,
                5 => &B5,
                7 => &B7,
                _ => &B9,
            };
            return pade_low(a, coeffs);
        }
    }
    let s = if norm > THETA_13 {
        (norm / THETA_13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let scaled = a * 2f64.powi(-s);
    let mut e = pade13(&scaled)?;
    for _ in 0..s {
        e = &e * &e;
    }
    if e.iter().all(|v| v.is_finite()) {
        Ok(e)
    } else {
        Err(Error::Overflow { what: "expm" })
    }
}

/// The 1-norm (max column sum).
pub(crate) fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn pade_low(a: &DMatrix<f64>, b: &[f64]) -> Result<DMatrix<f64>, Error> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let a2 = a * a;
    // U = A Σ b_{2j+1} A^{2j}, V = Σ b_{2j} A^{2j}
    let mut u_inner = &id * b[1];
    let mut v = &id * b[0];
    let mut p = id.clone();
    let mut j = 1;
    while 2 * j < b.len() {
        p = &p * &a2;
        v += &p * b[2 * j];
        if 2 * j + 1 < b.len() {
            u_inner += &p * b[2 * j + 1];
        }
        j += 1;
    }
    let u = a * u_inner;
    solve_pade(&u, &v)
}

fn pade13(a: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    let n = a.nrows();
    let b = &B13;
    let id = DMatrix::<f64>::identity(n, n);
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_in = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9])
        + &a6 * b[7]
        + &a4 * b[5]
        + &a2 * b[3]
        + &id * b[1];
    let u = a * u_in;
    let v = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8])
        + &a6 * b[6]
        + &a4 * b[4]
        + &a2 * b[2]
        + &id * b[0];
    solve_pade(&u, &v)
}

/// `(V − U)⁻¹(V + U)`.
fn solve_pade(u: &DMatrix<f64>, v: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    let den = v - u;
    let num = v + u;
    den.lu().solve(&num).ok_or(Error::NoConvergence {
        algorithm: "Padé denominator of expm (singular)",
    })
}
