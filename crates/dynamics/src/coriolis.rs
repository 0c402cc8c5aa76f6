//! The Coriolis/centrifugal matrix `C(q, q̇)` in Christoffel form.
//!
//! `C_ij = Σ_k Γ_ijk q̇_k`, `Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)`:
//! the unique factorisation with `C q̇ + G = rnea(q, q̇, 0)` built from the
//! Christoffel symbols, for which `Ṁ − 2C` is skew-symmetric — the property
//! the thesis's Lyapunov proofs use.
//!
//! Algorithm (after Echeandia & Wensing, 2021, in the world frame). With body
//! Jacobians `J_i`, `C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i)` where
//! `B_i = ½ ((v_i×*) I_i − I_i (v_i×) + (I_i v_i)×̄*)` and `f ×̄* x = x ×* f`.
//! Because `(v×*)I − I(v×) = İ` and `x ×* (I v)` is linear in the momentum,
//! the subtree sums need only three composite quantities per body: the
//! inertia `I^C`, its rate `İ^C` and the momentum `μ^C = Σ I_i v_i`. Then,
//! with `S_j`, `Ṡ_j = v_j × S_j` the world-frame subspace and its rate,
//!
//! * `C_aj = S_a · (I^C_j Ṡ_j + ½ İ^C_j S_j + ½ S_j ×* μ^C_j)` for `a` an
//!   ancestor of or equal to `j`,
//! * `C_ja = (I^C_j S_j) · Ṡ_a + (½ İ^C_j S_j − ½ S_j ×* μ^C_j) · S_a` for `a` a
//!   strict ancestor of `j`.

use nalgebra::DMatrix;

use crate::data::InertiaRate;
use crate::error::check_input;
use crate::kinematics::joint_transform;
use crate::mimic::with_dof;
use crate::spatial::{Force, Motion, skew};
use crate::{Data, Error, Model};

/// `İ x` for a world-frame inertia rate.
#[inline]
fn rate_mul(r: &InertiaRate, x: &Motion) -> Force {
    Force {
        lin: -r.first_moment.cross(&x.ang),
        ang: r.first_moment.cross(&x.lin) + r.rot_origin * x.ang,
    }
}

/// The Christoffel-form Coriolis matrix `C(q, q̇)` (in `data`). Entries of
/// joints on different branches are structurally zero and never written.
///
/// # Errors
/// `q` or `qd` of the wrong length or non-finite; a `data` of another model.
pub fn coriolis_matrix<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'a DMatrix<f64>, Error> {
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
                coriolis_unchecked(model, data, &d.q, &d.qd);
                c.project_matrix(&data.coriolis, &mut d.coriolis);
                Ok(())
            },
            |d, ()| &d.coriolis,
        );
    }
    coriolis_unchecked(model, data, q, qd);
    Ok(&data.coriolis)
}

/// The Coriolis matrix on joint coordinates already checked.
fn coriolis_unchecked(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = model.n_joints();
    data.v_w[0] = Motion::ZERO;
    for i in 1..=n {
        let parent = model.parents[i];
        let li = joint_transform(model, i, q[i - 1]);
        data.li_mi[i] = li;
        let o = data.o_mi[parent].compose(&li);
        data.o_mi[i] = o;
        let s = o.act_motion(&model.subspaces[i]);
        data.s_w[i] = s;
        let v = data.v_w[parent] + s.scaled(qd[i - 1]);
        data.v_w[i] = v;
        data.sdot_w[i] = v.cross(&s);
        let ic = model.inertias[i].transformed(&o);
        data.mu_w[i] = ic.mul_motion(&v);
        // İ = (v×*) I − I (v×): ḣ = m v_lin + ω × h,
        // İ_o = [ω]× I_o − I_o [ω]× − [v]×[h]× − [h]×[v]×, and −I_o [ω]× = ([ω]× I_o)ᵀ
        let h = ic.first_moment;
        let wio = skew(&v.ang) * ic.rot_origin;
        // −[v]×[h]× − [h]×[v]× = 2 (v·h) E − (h vᵀ + v hᵀ)
        let vh = 2.0 * v.lin.dot(&h);
        let mut rate = wio + wio.transpose() - (h * v.lin.transpose() + v.lin * h.transpose());
        rate[(0, 0)] += vh;
        rate[(1, 1)] += vh;
        rate[(2, 2)] += vh;
        data.icdot_w[i] = InertiaRate {
            first_moment: v.lin * ic.mass + v.ang.cross(&h),
            rot_origin: rate,
        };
        data.ic_w[i] = ic;
    }
    for i in (2..=n).rev() {
        let parent = model.parents[i];
        if parent != 0 {
            let (ic, icd, mu) = (data.ic_w[i], data.icdot_w[i], data.mu_w[i]);
            data.ic_w[parent] += ic;
            data.icdot_w[parent].first_moment += icd.first_moment;
            data.icdot_w[parent].rot_origin += icd.rot_origin;
            data.mu_w[parent] += mu;
        }
    }
    for j in 1..=n {
        let s = data.s_w[j];
        let ic_s = data.ic_w[j].mul_motion(&s);
        let half_rate = rate_mul(&data.icdot_w[j], &s).scaled(0.5);
        let half_cross = s.cross_force(&data.mu_w[j]).scaled(0.5);
        let f = data.ic_w[j].mul_motion(&data.sdot_w[j]) + half_rate + half_cross;
        let w = half_rate - half_cross;
        data.coriolis[(j - 1, j - 1)] = s.dot(&f);
        let mut a = model.parents[j];
        while a != 0 {
            data.coriolis[(a - 1, j - 1)] = data.s_w[a].dot(&f);
            data.coriolis[(j - 1, a - 1)] = data.sdot_w[a].dot(&ic_s) + data.s_w[a].dot(&w);
            a = model.parents[a];
        }
    }
}
