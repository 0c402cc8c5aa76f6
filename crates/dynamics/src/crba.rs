//! Composite-rigid-body algorithm: the joint-space mass matrix `M(q)`.
//!
//! World-frame variant: with `S_j` the world-frame motion subspace of joint
//! `j` and `I^C_j` the world-frame inertia of the subtree of body `j`,
//! `M_ij = S_iᵀ I^C_j S_j` for `i` an ancestor of (or equal to) `j`, and 0 for
//! joints on different branches. Composite inertias in the world frame add
//! without any change of coordinates.

use nalgebra::DMatrix;

use crate::error::check_input;
use crate::kinematics::joint_transform;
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
    let n = model.nv();
    for i in 1..=n {
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        let o = data.o_mi[model.parents[i]].compose(&li);
        data.o_mi[i] = o;
        data.s_w[i] = o.act_motion(&model.subspaces[i]);
        data.ic_w[i] = model.inertias[i].transformed(&o);
    }
    for i in (2..=n).rev() {
        let parent = model.parents[i];
        if parent != 0 {
            let ic = data.ic_w[i];
            data.ic_w[parent] += ic;
        }
    }
    for j in 1..=n {
        let f = data.ic_w[j].mul_motion(&data.s_w[j]);
        let mut i = j;
        while i != 0 {
            let mij = data.s_w[i].dot(&f);
            data.mass[(i - 1, j - 1)] = mij;
            data.mass[(j - 1, i - 1)] = mij;
            i = model.parents[i];
        }
    }
    Ok(&data.mass)
}
