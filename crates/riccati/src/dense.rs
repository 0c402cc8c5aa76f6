//! Small row-major kernels for the integrators' inner loops (no allocation).

/// `out (r×c) = a (r×k) · b (k×c)`, all row-major.
#[inline(always)]
pub(crate) fn mul(r: usize, k: usize, c: usize, a: &[f64], b: &[f64], out: &mut [f64]) {
    let (a, b, out) = (&a[..r * k], &b[..k * c], &mut out[..r * c]);
    for i in 0..r {
        let row = &mut out[i * c..(i + 1) * c];
        let ai = &a[i * k..(i + 1) * k];
        for j in 0..c {
            let mut s = 0.0;
            for l in 0..k {
                s += ai[l] * b[l * c + j];
            }
            row[j] = s;
        }
    }
}

/// `out (r) = a (r×c) · x (c)`.
#[inline(always)]
pub(crate) fn mul_vec(r: usize, c: usize, a: &[f64], x: &[f64], out: &mut [f64]) {
    let (a, x, out) = (&a[..r * c], &x[..c], &mut out[..r]);
    for i in 0..r {
        out[i] = dot(&a[i * c..(i + 1) * c], x);
    }
}

/// `out (c) = aᵀ x` for `a` r×c, `x` of length r.
#[inline(always)]
pub(crate) fn mul_tr_vec(r: usize, c: usize, a: &[f64], x: &[f64], out: &mut [f64]) {
    let (a, x, out) = (&a[..r * c], &x[..r], &mut out[..c]);
    for j in 0..c {
        let mut s = 0.0;
        for i in 0..r {
            s += a[i * c + j] * x[i];
        }
        out[j] = s;
    }
}

/// `Σ aᵢbᵢ`.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `xᵀ M y` for `M` r×c row-major.
#[inline(always)]
pub(crate) fn quad(r: usize, c: usize, m: &[f64], x: &[f64], y: &[f64]) -> f64 {
    let (m, x, y) = (&m[..r * c], &x[..r], &y[..c]);
    let mut s = 0.0;
    for i in 0..r {
        s += x[i] * dot(&m[i * c..(i + 1) * c], y);
    }
    s
}

/// `out = y + h·k`.
#[inline(always)]
pub(crate) fn axpy_into(out: &mut [f64], y: &[f64], h: f64, k: &[f64]) {
    for ((o, &a), &b) in out.iter_mut().zip(y).zip(k) {
        *o = a + h * b;
    }
}

/// `y += h/6 (k1 + 2k2 + 2k3 + k4)`.
#[inline(always)]
pub(crate) fn rk4_combine(y: &mut [f64], h: f64, k1: &[f64], k2: &[f64], k3: &[f64], k4: &[f64]) {
    let h6 = h / 6.0;
    for i in 0..y.len() {
        y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

/// The infinity norm of a vector.
#[inline(always)]
pub(crate) fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The Euclidean norm of a vector.
#[inline(always)]
pub(crate) fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Whether every entry is finite.
#[inline(always)]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}
