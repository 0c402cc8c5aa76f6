//! Forward kinematics: body and frame placements.

use crate::error::check_input;
use crate::spatial::{Mat3, Transform, axis_angle, sin_cos};
use crate::{Data, Error, FrameId, Model};

/// Placement of body `i`'s joint frame in its parent body frame at `q_i`:
/// `placement ∘ motion(q_i)`, with `motion` a rotation by `q_i` about the
/// axis (revolute, continuous) or a translation by `q_i · axis` (prismatic).
///
/// Axis-aligned revolute joints (the common case) skip Rodrigues' formula:
/// rotating by `θ` about `e_k` mixes only the two other columns of the
/// placement rotation, `P_a ← c P_a + s P_b`, `P_b ← −s P_a + c P_b` with
/// `(k, a, b)` cyclic.
#[inline]
pub(crate) fn joint_transform(model: &Model, i: usize, qi: f64) -> Transform {
    let p = &model.placements[i];
    let axis = &model.joints[i - 1].axis;
    if model.prismatic[i] {
        return Transform::new(p.rot, p.trans + p.rot * (axis * qi));
    }
    match model.axis_aligned[i] {
        Some((k, sign)) => {
            let (s, c) = sin_cos(qi);
            let s = s * sign;
            let rot = match k {
                0 => mix_columns::<1, 2>(&p.rot, c, s),
                1 => mix_columns::<2, 0>(&p.rot, c, s),
                _ => mix_columns::<0, 1>(&p.rot, c, s),
            };
            Transform::new(rot, p.trans)
        }
        None => Transform::new(p.rot * axis_angle(axis, qi), p.trans),
    }
}

/// `P · R_k(θ)` for a rotation about `e_k`, `(k, A, B)` cyclic.
#[inline(always)]
fn mix_columns<const A: usize, const B: usize>(p: &Mat3, c: f64, s: f64) -> Mat3 {
    let mut rot = *p;
    for r in 0..3 {
        let (pa, pb) = (p[(r, A)], p[(r, B)]);
        rot[(r, A)] = c * pa + s * pb;
        rot[(r, B)] = c * pb - s * pa;
    }
    rot
}

/// Computes the world placement of every body (`data.body_placements()`).
///
/// # Errors
/// `q` of the wrong length or non-finite; a `data` of another model.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), Error> {
    data.check(model)?;
    check_input(&model.joint_names, "q", q)?;
    match &model.coupling {
        Some(c) => forward_kinematics_coupled(model, c, data, q),
        None => {
            forward_kinematics_unchecked(model, data, q);
            Ok(())
        }
    }
}

/// [`forward_kinematics`] with coupled mimic joints, out of line, as the
/// coupled forward dynamics (which inlined made the plain path 14–18 %
/// slower).
#[inline(never)]
fn forward_kinematics_coupled(
    model: &Model,
    c: &crate::mimic::Coupling,
    data: &mut Data,
    q: &[f64],
) -> Result<(), Error> {
    let mut d = data.dof.take().ok_or_else(|| data.mismatch(model))?;
    c.expand_q(q, &mut d.q);
    forward_kinematics_unchecked(model, data, &d.q);
    data.dof = Some(d);
    Ok(())
}

fn forward_kinematics_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    // the previous body's placement stays in registers: along a chain the
    // parent is usually body i − 1, and reloading what was just stored can
    // miss store-to-load forwarding
    let mut prev = Transform::IDENTITY;
    for i in 1..=model.n_joints() {
        let li = joint_transform(model, i, q[i - 1]);
        let parent = model.parents[i];
        let o = if parent == i - 1 {
            prev.compose(&li)
        } else {
            data.o_mi[parent].compose(&li)
        };
        data.o_mi[i] = o;
        prev = o;
    }
}

/// World placement of `frame`, from the body placements of the last
/// [`forward_kinematics`].
///
/// # Errors
/// An unknown frame; a `data` of another model.
pub fn frame_placement(model: &Model, data: &Data, frame: FrameId) -> Result<Transform, Error> {
    data.check(model)?;
    if frame.0 >= model.frames.len() {
        return Err(Error::UnknownFrame {
            name: format!("#{}", frame.0),
        });
    }
    Ok(frame_placement_unchecked(model, data, frame))
}

/// [`frame_placement`] for a frame and data already checked.
#[inline]
pub(crate) fn frame_placement_unchecked(model: &Model, data: &Data, frame: FrameId) -> Transform {
    let f = &model.frames[frame.0];
    data.o_mi[f.body].compose(&f.placement)
}

/// Computes the world placement of every frame (every URDF link) from the
/// body placements of the last [`forward_kinematics`].
///
/// # Errors
/// A `data` of another model.
pub fn update_frame_placements<'a>(
    model: &Model,
    data: &'a mut Data,
) -> Result<&'a [Transform], Error> {
    data.check(model)?;
    for (k, f) in model.frames.iter().enumerate() {
        data.o_mf[k] = data.o_mi[f.body].compose(&f.placement);
    }
    Ok(&data.o_mf)
}
