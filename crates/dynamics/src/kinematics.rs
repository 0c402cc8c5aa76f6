//! Forward kinematics: body and frame placements.

use crate::error::check_input;
use crate::spatial::{Transform, axis_angle};
use crate::{Data, Error, FrameId, Model};

/// Placement of body `i`'s joint frame in its parent body frame at `q_i`:
/// `placement ∘ motion(q_i)`, with `motion` a rotation by `q_i` about the
/// axis (revolute, continuous) or a translation by `q_i · axis` (prismatic).
#[inline]
pub(crate) fn joint_transform(model: &Model, i: usize, qi: f64) -> Transform {
    let p = &model.placements[i];
    let axis = &model.joints[i - 1].axis;
    if model.prismatic[i] {
        Transform::new(p.rot, p.trans + p.rot * (axis * qi))
    } else {
        Transform::new(p.rot * axis_angle(axis, qi), p.trans)
    }
}

/// Computes the world placement of every body (`data.body_placements()`).
///
/// # Errors
/// `q` of the wrong length or non-finite; a `data` of another model.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    for i in 1..=model.nv() {
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        data.o_mi[i] = data.o_mi[model.parents[i]].compose(&li);
    }
    Ok(())
}

/// World placement of `frame`, from the body placements of the last
/// [`forward_kinematics`].
pub fn frame_placement(model: &Model, data: &Data, frame: FrameId) -> Transform {
    let f = &model.frames[frame.0];
    data.o_mi[f.body].compose(&f.placement)
}

/// Computes the world placement of every frame (every URDF link) from the
/// body placements of the last [`forward_kinematics`].
pub fn update_frame_placements<'a>(model: &Model, data: &'a mut Data) -> &'a [Transform] {
    for (k, f) in model.frames.iter().enumerate() {
        data.o_mf[k] = data.o_mi[f.body].compose(&f.placement);
    }
    &data.o_mf
}
