//! Recursive Newton–Euler inverse dynamics, `τ = M(q) q̈ + C(q, q̇) q̇ + G(q)`.
//!
//! Local body frames (Featherstone, *Rigid Body Dynamics Algorithms*,
//! Table 5.1). Gravity enters as a fictitious upward acceleration of the base,
//! `a₀ = −g`.

use crate::error::check_input;
use crate::kinematics::joint_transform;
use crate::mimic::with_dof;
use crate::spatial::Motion;
use crate::{Data, Error, Model};

/// Inverse dynamics: the joint torques/forces `τ` that produce `q̈` at
/// `(q, q̇)` (in `data`, returned as a slice).
///
/// # Errors
/// Any argument of the wrong length or non-finite; a `data` of another model.
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'a [f64], Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    check_input(&model.joint_names, "qd", qd)?;
    check_input(&model.joint_names, "qdd", qdd)?;
    if let Some(c) = &model.coupling {
        return with_dof(
            model,
            data,
            |data, d| {
                c.expand_q(q, &mut d.q);
                c.expand_v(qd, &mut d.qd);
                c.expand_v(qdd, &mut d.qdd);
                rnea_unchecked(model, data, &d.q, &d.qd, Some(&d.qdd));
                c.project(&data.tau, &mut d.tau);
                Ok(())
            },
            |d, ()| d.tau.as_slice(),
        );
    }
    rnea_unchecked(model, data, q, qd, Some(qdd));
    Ok(&data.tau)
}

/// RNEA with `q̈ = 0` when `qdd` is `None`. Inputs already checked.
pub(crate) fn rnea_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
) {
    let n = model.n_joints();
    data.v[0] = Motion::ZERO;
    data.a[0] = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    for i in 1..=n {
        let parent = model.parents[i];
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        let s = &model.subspaces[i];
        let vj = s.scaled(qd[i - 1]);
        let v = li.inv_act_motion(&data.v[parent]) + vj;
        let mut a = li.inv_act_motion(&data.a[parent]) + v.cross(&vj);
        if let Some(qdd) = qdd {
            a += s.scaled(qdd[i - 1]);
        }
        let inertia = &model.inertias[i];
        data.f[i] = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
        data.v[i] = v;
        data.a[i] = a;
    }
    for i in (1..=n).rev() {
        data.tau[i - 1] = model.subspaces[i].dot(&data.f[i]);
        let parent = model.parents[i];
        if parent != 0 {
            let fp = data.li_mi[i].act_force(&data.f[i]);
            data.f[parent] += fp;
        }
    }
}
