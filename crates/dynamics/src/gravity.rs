//! Generalized gravity `G(q)` and nonlinear effects `C(q, q̇) q̇ + G(q)`.

use crate::error::check_input;
use crate::kinematics::joint_transform;
use crate::mimic::with_dof;
use crate::rnea::rnea_unchecked;
use crate::spatial::Force;
use crate::{Data, Error, Model};

/// Generalized gravity `G(q) = ∂V/∂q`, the torque that holds the robot still
/// at `q` (in `data`). RNEA specialised to `q̇ = q̈ = 0`: each body's
/// acceleration is the (rotated) base acceleration `−g`, without angular part.
///
/// # Errors
/// `q` of the wrong length or non-finite; a `data` of another model.
pub fn gravity<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> Result<&'a [f64], Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    if let Some(c) = &model.coupling {
        return with_dof(
            model,
            data,
            |data, d| {
                c.expand_q(q, &mut d.q);
                gravity_unchecked(model, data, &d.q);
                c.project(&data.g, &mut d.g);
                Ok(())
            },
            |d, ()| d.g.as_slice(),
        );
    }
    gravity_unchecked(model, data, q);
    Ok(&data.g)
}

/// Generalized gravity on joint coordinates already checked.
fn gravity_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.n_joints();
    data.a[0].lin = -model.gravity;
    data.a[0].ang = nalgebra::Vector3::zeros();
    for i in 1..=n {
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        let a = li.rot.tr_mul(&data.a[model.parents[i]].lin);
        data.a[i].lin = a;
        let inertia = &model.inertias[i];
        data.f[i] = Force::new(a * inertia.mass, inertia.first_moment.cross(&a));
    }
    for i in (1..=n).rev() {
        data.g[i - 1] = model.subspaces[i].dot(&data.f[i]);
        let parent = model.parents[i];
        if parent != 0 {
            let fp = data.li_mi[i].act_force(&data.f[i]);
            data.f[parent] += fp;
        }
    }
}

/// Nonlinear effects `C(q, q̇) q̇ + G(q) = rnea(q, q̇, 0)` (in `data`).
///
/// # Errors
/// `q` or `qd` of the wrong length or non-finite; a `data` of another model.
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'a [f64], Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    check_input(&model.joint_names, "qd", qd)?;
    if let Some(c) = &model.coupling {
        return with_dof(
            model,
            data,
            |data, d| {
                c.expand_q(q, &mut d.q);
                c.expand_v(qd, &mut d.qd);
                rnea_unchecked(model, data, &d.q, &d.qd, None);
                c.project(&data.tau, &mut d.nle);
                Ok(())
            },
            |d, ()| d.nle.as_slice(),
        );
    }
    rnea_unchecked(model, data, q, qd, None);
    data.nle.copy_from_slice(&data.tau);
    Ok(&data.nle)
}
