//! Articulated-body algorithm: forward dynamics
//! `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q))` in O(n).
//!
//! Local body frames (Featherstone, *Rigid Body Dynamics Algorithms*,
//! Table 7.1), 6 × 6 articulated inertias in `(linear, angular)` order.

use nalgebra::{Matrix3, Matrix6, Vector3};

use crate::crba::{crba_unchecked, solve};
use crate::error::check_input;
use crate::kinematics::joint_transform;
use crate::mimic::with_dof;
use crate::rnea::rnea_unchecked;
use crate::spatial::{Force, Inertia, Motion, Transform, skew};
use crate::{Data, Error, Model};

/// The 6 × 6 matrix of a rigid-body inertia: `[[m E, −[h]×], [[h]×, I_o]]`.
#[inline]
pub(crate) fn inertia_matrix(i: &Inertia) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    let hx = skew(&i.first_moment);
    for r in 0..3 {
        m[(r, r)] = i.mass;
        for c in 0..3 {
            m[(r, c + 3)] = -hx[(r, c)];
            m[(r + 3, c)] = hx[(r, c)];
            m[(r + 3, c + 3)] = i.rot_origin[(r, c)];
        }
    }
    m
}

#[inline]
fn mul6(m: &Matrix6<f64>, v: &Motion) -> Force {
    let x = nalgebra::Vector6::new(v.lin.x, v.lin.y, v.lin.z, v.ang.x, v.ang.y, v.ang.z);
    let y = m * x;
    Force::new(
        Vector3::new(y[0], y[1], y[2]),
        Vector3::new(y[3], y[4], y[5]),
    )
}

/// `I^a S` for a one-degree-of-freedom subspace: `S = (0, a)` (revolute)
/// reads only the angular columns of `I^a`, `S = (a, 0)` (prismatic) only
/// the linear ones (18 products, not 36; the same sums, as the skipped
/// terms are exact zeros, except that `0 · ∞` no longer makes a NaN).
#[inline]
fn ia_times_subspace(m: &Matrix6<f64>, s: &Motion, prismatic: bool) -> Force {
    let (a, c0) = if prismatic { (&s.lin, 0) } else { (&s.ang, 3) };
    let mut y = [0.0; 6];
    for (r, yr) in y.iter_mut().enumerate() {
        *yr = m[(r, c0)] * a.x + m[(r, c0 + 1)] * a.y + m[(r, c0 + 2)] * a.z;
    }
    Force::new(
        Vector3::new(y[0], y[1], y[2]),
        Vector3::new(y[3], y[4], y[5]),
    )
}

/// `X* I X⁻¹`: a 6 × 6 (articulated) inertia from a child frame into its
/// parent, `x` mapping child to parent coordinates. With `I = [[A, B], [Bᵀ, D]]`,
/// rotated blocks `A₁ = R A Rᵀ` (etc.) and `P = [p]×`:
/// `A' = A₁`, `B' = B₁ − A₁ P`, `D' = D₁ + P B₁ − B₁ᵀ P − P A₁ P` (and `−B₁ᵀ P = (P B₁)ᵀ`).
#[inline]
pub(crate) fn transform_inertia6(x: &Transform, m: &Matrix6<f64>, out: &mut Matrix6<f64>) {
    let r = &x.rot;
    let rt = r.transpose();
    let a: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let b: Matrix3<f64> = m.fixed_view::<3, 3>(0, 3).into_owned();
    let d: Matrix3<f64> = m.fixed_view::<3, 3>(3, 3).into_owned();
    let a1 = r * a * rt;
    let b1 = r * b * rt;
    let d1 = r * d * rt;
    let p = skew(&x.trans);
    let a1p = a1 * p;
    let pb1 = p * b1;
    let b_new = b1 - a1p;
    let d_new = d1 + pb1 + pb1.transpose() - p * a1p;
    for rr in 0..3 {
        for c in 0..3 {
            out[(rr, c)] += a1[(rr, c)];
            out[(rr, c + 3)] += b_new[(rr, c)];
            out[(rr + 3, c)] += b_new[(c, rr)];
            out[(rr + 3, c + 3)] += d_new[(rr, c)];
        }
    }
}

/// Forward dynamics: the accelerations `q̈` produced by `τ` at `(q, q̇)`
/// (in `data`). With coupled mimic joints, `M(q)⁻¹ (τ − C q̇ − G)` by CRBA,
/// RNEA and a Cholesky solve instead of the articulated-body recursion.
///
/// # Errors
/// Any argument of the wrong length or non-finite; a joint whose articulated
/// inertia about its axis is not positive (a massless subtree makes `M(q)`
/// singular: [`Error::SingularMassMatrix`]; with coupled mimic joints the
/// Cholesky factorisation says it: [`Error::MassNotPositiveDefinite`]); a
/// `data` of another model.
pub fn aba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'a [f64], Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    check_input(&model.joint_names, "qd", qd)?;
    check_input(&model.joint_names, "tau", tau)?;
    match &model.coupling {
        Some(c) => aba_coupled(model, c, data, q, qd, tau),
        None => aba_unchecked(model, data, q, qd, tau),
    }
}

/// Forward dynamics with coupled mimic joints: a mimic joint has no
/// articulated inertia of its own, so `M⁻¹(τ − C q̇ − G)` by CRBA, RNEA and
/// Cholesky. Kept out of line: the articulated-body recursion below is the
/// hot path, and inlining this into it measured 14–18 % slower.
#[inline(never)]
fn aba_coupled<'a>(
    model: &Model,
    c: &crate::mimic::Coupling,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'a [f64], Error> {
    with_dof(
        model,
        data,
        |data, d| {
            c.expand_q(q, &mut d.q);
            c.expand_v(qd, &mut d.qd);
            crba_unchecked(model, data, &d.q);
            c.project_matrix(&data.mass, &mut d.mass);
            rnea_unchecked(model, data, &d.q, &d.qd, None);
            c.project(&data.tau, &mut d.nle);
            for ((x, t), h) in d.qdd_out.iter_mut().zip(tau).zip(&d.nle) {
                *x = t - h;
            }
            solve(model, &d.mass, &mut d.chol, &mut d.rhs, &mut d.qdd_out)
        },
        |d, ()| d.qdd_out.as_slice(),
    )
}

/// The articulated-body algorithm on inputs already checked.
fn aba_unchecked<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'a [f64], Error> {
    let n = model.n_joints();
    data.v[0] = Motion::ZERO;
    for i in 1..=n {
        let parent = model.parents[i];
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        let vj = model.subspaces[i].scaled(qd[i - 1]);
        let v = li.inv_act_motion(&data.v[parent]) + vj;
        data.v[i] = v;
        data.c_aba[i] = v.cross(&vj);
        let inertia = &model.inertias[i];
        data.ia[i] = inertia_matrix(inertia);
        data.pa[i] = v.cross_force(&inertia.mul_motion(&v));
    }
    for i in (1..=n).rev() {
        let s = &model.subspaces[i];
        let u = ia_times_subspace(&data.ia[i], s, model.prismatic[i]);
        let d = s.dot(&u);
        if !(d > 0.0 && d.is_finite()) {
            return Err(Error::SingularMassMatrix {
                joint: model.joint_names[i - 1].clone(),
                value: d,
            });
        }
        let uu = tau[i - 1] - s.dot(&data.pa[i]);
        data.u_aba[i] = u;
        data.d_aba[i] = d;
        data.uu_aba[i] = uu;
        let parent = model.parents[i];
        if parent != 0 {
            let uv = nalgebra::Vector6::new(u.lin.x, u.lin.y, u.lin.z, u.ang.x, u.ang.y, u.ang.z);
            // one division, not 36: I^a − (U Uᵀ)/D, U Uᵀ exactly symmetric
            let inv_d = 1.0 / d;
            let ia = data.ia[i] - (uv * uv.transpose()) * inv_d;
            let pa = data.pa[i] + mul6(&ia, &data.c_aba[i]) + u.scaled(uu * inv_d);
            let li = data.li_mi[i];
            transform_inertia6(&li, &ia, &mut data.ia[parent]);
            data.pa[parent] += li.act_force(&pa);
        }
    }
    data.a[0] = Motion::new(-model.gravity, Vector3::zeros());
    for i in 1..=n {
        let parent = model.parents[i];
        let a = data.li_mi[i].inv_act_motion(&data.a[parent]) + data.c_aba[i];
        let u = &data.u_aba[i];
        let qdd = (data.uu_aba[i] - a.dot(u)) / data.d_aba[i];
        data.qdd[i - 1] = qdd;
        data.a[i] = a + model.subspaces[i].scaled(qdd);
    }
    Ok(&data.qdd)
}
