//! Kinetic and potential energy.

use crate::error::check_input;
use crate::kinematics::joint_transform;
use crate::spatial::Motion;
use crate::{Data, Error, Model};

/// Kinetic energy `T = ½ q̇ᵀ M(q) q̇ = ½ Σ_i v_iᵀ I_i v_i` (J).
///
/// # Errors
/// `q` or `qd` of the wrong length or non-finite; a `data` of another model.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> Result<f64, Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    check_input(&model.joint_names, "qd", qd)?;
    if let Some(c) = &model.coupling {
        let mut d = data.dof.take().ok_or_else(|| data.mismatch(model))?;
        c.expand_q(q, &mut d.q);
        c.expand_v(qd, &mut d.qd);
        let t = kinetic_unchecked(model, data, &d.q, &d.qd);
        data.dof = Some(d);
        return Ok(t);
    }
    Ok(kinetic_unchecked(model, data, q, qd))
}

fn kinetic_unchecked(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    data.v[0] = Motion::ZERO;
    let mut t = 0.0;
    for i in 1..=model.n_joints() {
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        let v = li.inv_act_motion(&data.v[model.parents[i]]) + model.subspaces[i].scaled(qd[i - 1]);
        data.v[i] = v;
        t += v.dot(&model.inertias[i].mul_motion(&v));
    }
    0.5 * t
}

/// Potential energy in the gravity field, `V(q) = −Σ_i m_i gᵀ c_i(q)` (J),
/// zero with every centre of mass at the world origin; `G = ∂V/∂q`.
///
/// # Errors
/// `q` of the wrong length or non-finite; a `data` of another model.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64, Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    if let Some(c) = &model.coupling {
        let mut d = data.dof.take().ok_or_else(|| data.mismatch(model))?;
        c.expand_q(q, &mut d.q);
        let v = potential_unchecked(model, data, &d.q);
        data.dof = Some(d);
        return Ok(v);
    }
    Ok(potential_unchecked(model, data, q))
}

fn potential_unchecked(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    let mut v = 0.0;
    for i in 1..=model.n_joints() {
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        let o = data.o_mi[model.parents[i]].compose(&li);
        data.o_mi[i] = o;
        let inertia = &model.inertias[i];
        let h_world = o.rot * inertia.first_moment + o.trans * inertia.mass;
        v -= model.gravity.dot(&h_world);
    }
    v
}
