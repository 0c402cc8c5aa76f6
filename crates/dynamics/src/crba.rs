//! Composite-rigid-body algorithm: the joint-space mass matrix `M(q)`.
//!
//! Local body frames (Featherstone, *Rigid Body Dynamics Algorithms*,
//! Table 6.2): bodies are visited leaves first; `F = I^C_j S_j` (the
//! composite inertia of body `j`'s subtree times its motion subspace) gives
//! `M_jj = S_jᵀ F`, and `F` carried to each ancestor `i` frame by frame gives
//! `M_ij = S_iᵀ F`; then `I^C_j` is added, transformed, to its parent's.
//! (A world-frame variant, which adds composite inertias without changes of
//! coordinates but must place every body in the world first, measured
//! 5–10 % slower here.)

use nalgebra::DMatrix;

use crate::error::check_input;
use crate::kinematics::joint_transform;
use crate::mimic::with_dof;
use crate::{Data, Error, Model};

/// The mass matrix `M(q)` (symmetric, both triangles filled; in `data`).
/// Entries of joints on different branches are structurally zero: [`Data`]
/// starts them at zero and no algorithm writes them.
///
/// # Errors
/// `q` of the wrong length or non-finite; a `data` of another model.
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> Result<&'a DMatrix<f64>, Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    if let Some(c) = &model.coupling {
        return with_dof(
            model,
            data,
            |data, d| {
                c.expand_q(q, &mut d.q);
                crba_unchecked(model, data, &d.q);
                c.project_matrix(&data.mass, &mut d.mass);
                Ok(())
            },
            |d, ()| &d.mass,
        );
    }
    crba_unchecked(model, data, q);
    Ok(&data.mass)
}

/// CRBA on joint coordinates already checked (into `data.mass`).
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.n_joints();
    for i in 1..=n {
        data.li_mi[i] = joint_transform(model, i, q[i - 1]);
        data.ic_w[i] = model.inertias[i];
    }
    for j in (1..=n).rev() {
        let s = &model.subspaces[j];
        let mut f = data.ic_w[j].mul_motion(s);
        data.mass[(j - 1, j - 1)] = s.dot(&f);
        let mut k = j;
        let parent = model.parents[j];
        while model.parents[k] != 0 {
            f = data.li_mi[k].act_force(&f);
            k = model.parents[k];
            let mkj = model.subspaces[k].dot(&f);
            data.mass[(k - 1, j - 1)] = mkj;
            data.mass[(j - 1, k - 1)] = mkj;
        }
        if parent != 0 {
            let ic = data.ic_w[j].transformed(&data.li_mi[j]);
            data.ic_w[parent] += ic;
        }
    }
}

/// Solves `M(q) x = b` in place: `M` by [`crba`], factorised `M = L Lᵀ`
/// (Cholesky) in `data`'s buffers, `b` overwritten by `x`. Allocation-free:
/// for instance the joint accelerations of a generalized force, or
/// `M₀⁻¹(τ − M₀q̈ − C₀q̇ − G₀)`, the uncertainty of (6.8).
///
/// # Errors
/// `q` or `b` of the wrong length or non-finite; a `data` of another model;
/// [`Error::MassNotPositiveDefinite`] naming the joint whose Cholesky
/// pivot is not positive.
pub fn mass_matrix_solve(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    b: &mut [f64],
) -> Result<(), Error> {
    check_input(&model.joint_names, "b", b)?;
    crba(model, data, q)?;
    match data.dof.as_deref_mut() {
        Some(d) => solve(model, &d.mass, &mut d.chol, &mut d.rhs, b),
        None => solve(model, &data.mass, &mut data.chol, &mut data.rhs, b),
    }
}

/// `b ← M⁻¹ b` through the Cholesky factor `chol` of `mass` (in place).
pub(crate) fn solve(
    model: &Model,
    mass: &DMatrix<f64>,
    chol: &mut DMatrix<f64>,
    rhs: &mut DMatrix<f64>,
    b: &mut [f64],
) -> Result<(), Error> {
    chol.copy_from(mass);
    crate::linalg::cholesky_in_place(chol).map_err(|k| Error::MassNotPositiveDefinite {
        joint: model.joint_names.get(k).cloned().unwrap_or_default(),
        pivot: k,
    })?;
    for (r, v) in rhs.iter_mut().zip(b.iter()) {
        *r = *v;
    }
    crate::linalg::cholesky_solve_in_place(chol, rhs);
    for (v, r) in b.iter_mut().zip(rhs.iter()) {
        *v = *r;
    }
    Ok(())
}
