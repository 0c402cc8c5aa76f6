//! Frame Jacobians and their time variation.
//!
//! Column `k` of a Jacobian belongs to joint `k` and is zero for joints that
//! do not move the frame. Rows 0–2 are linear, rows 3–5 angular velocity.
//! With `p` the frame origin in the world (see `../shared/dynamics-schema.md`):
//!
//! * [`ReferenceFrame::World`]: the frame's spatial velocity in world
//!   coordinates taken at the world origin, `[v_O; ω] = J q̇`,
//!   `v_O = v_p + p × ω`;
//! * [`ReferenceFrame::LocalWorldAligned`]: `[v_p; ω] = J q̇`, the linear part
//!   is `∂p/∂q`;
//! * [`ReferenceFrame::Local`]: the twist in the frame's own coordinates.

use nalgebra::DMatrix;

use crate::error::check_input;
use crate::kinematics::joint_transform;
use crate::mimic::with_dof;
use crate::spatial::{Motion, Vec3};
use crate::{Data, Error, FrameId, Model};

/// In which coordinates a Jacobian is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// World coordinates, spatial velocity at the world origin.
    World,
    /// World-aligned axes at the frame origin.
    LocalWorldAligned,
    /// The frame's own axes at its origin.
    Local,
}

/// Bodies from the root to `frame`'s body, in `data.chain` (root first).
fn fill_chain(model: &Model, data: &mut Data, frame: FrameId) -> Result<(), Error> {
    let f = model
        .frames
        .get(frame.0)
        .ok_or_else(|| Error::UnknownFrame {
            name: format!("#{}", frame.0),
        })?;
    let mut len = 0;
    let mut b = f.body;
    while b != 0 {
        len += 1;
        b = model.parents[b];
    }
    data.chain_len = len;
    let mut b = f.body;
    while b != 0 {
        len -= 1;
        data.chain[len] = b;
        b = model.parents[b];
    }
    Ok(())
}

#[inline]
fn write_col(m: &mut DMatrix<f64>, k: usize, lin: &Vec3, ang: &Vec3) {
    for r in 0..3 {
        m[(r, k)] = lin[r];
        m[(r + 3, k)] = ang[r];
    }
}

/// Jacobian of `frame` at `q` in `reference` coordinates (6 × n, in
/// `data.jacobian()`). Computes the placements of the bodies supporting the
/// frame on the way (the others in `data.body_placements()` are left as they
/// were).
///
/// # Errors
/// `q` of the wrong length or non-finite; an unknown frame; a `data` of another model.
pub fn frame_jacobian<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    frame: FrameId,
    reference: ReferenceFrame,
) -> Result<&'a DMatrix<f64>, Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    fill_chain(model, data, frame)?;
    if let Some(c) = &model.coupling {
        return with_dof(
            model,
            data,
            |data, d| {
                c.expand_q(q, &mut d.q);
                jacobian_unchecked(model, data, &d.q, frame, reference);
                c.project_columns(&data.jac, &mut d.jac);
                Ok(())
            },
            |d, ()| &d.jac,
        );
    }
    jacobian_unchecked(model, data, q, frame, reference);
    Ok(&data.jac)
}

/// The Jacobian on joint coordinates already checked, chain filled.
fn jacobian_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    frame: FrameId,
    reference: ReferenceFrame,
) {
    for idx in 0..data.chain_len {
        let i = data.chain[idx];
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        data.o_mi[i] = data.o_mi[model.parents[i]].compose(&li);
        data.s_w[i] = data.o_mi[i].act_motion(&model.subspaces[i]);
    }
    let f = &model.frames[frame.0];
    let o_mf = data.o_mi[f.body].compose(&f.placement);
    data.jac.fill(0.0);
    let p = o_mf.trans;
    for idx in 0..data.chain_len {
        let i = data.chain[idx];
        let s = &data.s_w[i];
        match reference {
            ReferenceFrame::World => write_col(&mut data.jac, i - 1, &s.lin, &s.ang),
            ReferenceFrame::LocalWorldAligned => {
                write_col(&mut data.jac, i - 1, &(s.lin + s.ang.cross(&p)), &s.ang)
            }
            ReferenceFrame::Local => {
                let l = o_mf.inv_act_motion(s);
                write_col(&mut data.jac, i - 1, &l.lin, &l.ang)
            }
        }
    }
}

/// Jacobian `J` of `frame` and its time derivative `J̇` along the motion
/// `(q, q̇)`, in `reference` coordinates (in `data.jacobian()` and
/// `data.jacobian_time_variation()`), so that the frame's acceleration is
/// `J q̈ + J̇ q̇` (for `World`: the spatial acceleration at the world origin;
/// for `LocalWorldAligned`: `[p̈; ω̇]`).
///
/// World columns vary as `Ṡ_k = v_k × S_k` (`v_k` the spatial velocity of
/// body `k`); the other two follow by differentiating their change of
/// coordinates.
///
/// # Errors
/// As [`frame_jacobian`], and `qd` of the wrong length or non-finite.
pub fn frame_jacobian_time_variation<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    frame: FrameId,
    reference: ReferenceFrame,
) -> Result<(&'a DMatrix<f64>, &'a DMatrix<f64>), Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    check_input(&model.joint_names, "qd", qd)?;
    fill_chain(model, data, frame)?;
    if let Some(c) = &model.coupling {
        let mut d = data.dof.take().ok_or_else(|| data.mismatch(model))?;
        c.expand_q(q, &mut d.q);
        c.expand_v(qd, &mut d.qd);
        jdot_unchecked(model, data, &d.q, &d.qd, frame, reference);
        c.project_columns(&data.jac, &mut d.jac);
        c.project_columns(&data.jdot, &mut d.jdot);
        let d = data.dof.insert(d);
        return Ok((&d.jac, &d.jdot));
    }
    jdot_unchecked(model, data, q, qd, frame, reference);
    Ok((&data.jac, &data.jdot))
}

/// `J` and `J̇` on joint coordinates already checked, chain filled.
fn jdot_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    frame: FrameId,
    reference: ReferenceFrame,
) {
    data.v_w[0] = Motion::ZERO;
    for idx in 0..data.chain_len {
        let i = data.chain[idx];
        let parent = model.parents[i];
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        data.o_mi[i] = data.o_mi[parent].compose(&li);
        let s = data.o_mi[i].act_motion(&model.subspaces[i]);
        data.s_w[i] = s;
        data.v_w[i] = data.v_w[parent] + s.scaled(qd[i - 1]);
        data.sdot_w[i] = data.v_w[i].cross(&s);
    }
    let f = &model.frames[frame.0];
    let o_mf = data.o_mi[f.body].compose(&f.placement);
    let vf = data.v_w[f.body];
    let p = o_mf.trans;
    let pdot = vf.lin + vf.ang.cross(&p);
    data.jac.fill(0.0);
    data.jdot.fill(0.0);
    for idx in 0..data.chain_len {
        let i = data.chain[idx];
        let s = data.s_w[i];
        let sd = data.sdot_w[i];
        let k = i - 1;
        match reference {
            ReferenceFrame::World => {
                write_col(&mut data.jac, k, &s.lin, &s.ang);
                write_col(&mut data.jdot, k, &sd.lin, &sd.ang);
            }
            ReferenceFrame::LocalWorldAligned => {
                write_col(&mut data.jac, k, &(s.lin + s.ang.cross(&p)), &s.ang);
                let lin = sd.lin + sd.ang.cross(&p) + s.ang.cross(&pdot);
                write_col(&mut data.jdot, k, &lin, &sd.ang);
            }
            ReferenceFrame::Local => {
                let l = o_mf.inv_act_motion(&s);
                write_col(&mut data.jac, k, &l.lin, &l.ang);
                let ld = o_mf.inv_act_motion(&(sd - vf.cross(&s)));
                write_col(&mut data.jdot, k, &ld.lin, &ld.ang);
            }
        }
    }
}
