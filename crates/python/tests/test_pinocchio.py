"""shri against Pinocchio (`pip install pin`) on real robots, within 1e-10.

Skipped, saying why, where `pin` is not installed or the robots are not
found: iiwa14 and g1_29dof from `SHRI_ROBOTS_DIR`, else `../shared/robots`
beside the repository (others' work, not copied into it), else
example-robot-data's (`pip install example-robot-data`).
"""

import os
import pathlib

import numpy as np
import pytest

import shri

from conftest import ROOT

pin = pytest.importorskip("pinocchio", reason="Pinocchio is not installed (pip install pin)")

TOL = 1e-10


def close(ours, theirs):
    """Within TOL, relative to the reference's scale where it exceeds 1."""
    theirs = np.asarray(theirs)
    scale = max(1.0, float(np.abs(theirs).max(initial=0.0)))
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOL * scale)


def robot_path(name):
    dirs = []
    if os.environ.get("SHRI_ROBOTS_DIR"):
        dirs.append(pathlib.Path(os.environ["SHRI_ROBOTS_DIR"]))
    dirs.append(ROOT.parent / "shared" / "robots")
    for d in dirs:
        if (d / f"{name}.urdf").is_file():
            return d / f"{name}.urdf"
    try:
        import example_robot_data as erd
    except ImportError:
        return None
    hits = list(pathlib.Path(erd.getModelPath("")).rglob(f"{name}.urdf"))
    return hits[0] if hits else None


@pytest.fixture(params=["iiwa14", "g1_29dof"])
def robots(request):
    path = robot_path(request.param)
    if path is None:
        pytest.skip(f"{request.param}.urdf not found (SHRI_ROBOTS_DIR, ../shared/robots)")
    return shri.Model.from_urdf(path), pin.buildModelFromUrdf(str(path))


def test_matches_pinocchio(robots):
    model, pmodel = robots
    data, pdata = model.create_data(), pmodel.createData()
    assert pmodel.nq == pmodel.nv == model.nv, "a joint with nq != nv (continuous) is not compared"
    # pin's q index of each of shri's joints
    pidx = np.array([pmodel.idx_qs[pmodel.getJointId(n)] for n in model.joint_names])

    def P(x):  # shri's order -> pin's
        out = np.empty_like(x)
        out[pidx] = x
        return out

    def S(x):  # pin's vector -> shri's order
        return np.asarray(x)[pidx]

    def SM(m):  # pin's matrix -> shri's order
        return np.asarray(m)[np.ix_(pidx, pidx)]

    rng = np.random.default_rng(5)
    lo, hi = model.position_limits
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    frames = [model.frames[-1], model.frames[len(model.frames) // 2]]
    for _ in range(20):
        q = rng.uniform(lo, hi)
        v, a, tau = (rng.uniform(-1, 1, model.nv) for _ in range(3))
        pq, pv, pa, ptau = P(q), P(v), P(a), P(tau)
        close(shri.rnea(model, data, q, v, a), S(pin.rnea(pmodel, pdata, pq, pv, pa)))
        M = pin.crba(pmodel, pdata, pq)
        M = np.triu(M) + np.triu(M, 1).T  # pin fills the upper triangle
        close(shri.crba(model, data, q), SM(M))
        close(shri.aba(model, data, q, v, tau), S(pin.aba(pmodel, pdata, pq, pv, ptau)))
        close(shri.coriolis_matrix(model, data, q, v), SM(pin.computeCoriolisMatrix(pmodel, pdata, pq, pv)))
        close(shri.gravity(model, data, q), S(pin.computeGeneralizedGravity(pmodel, pdata, pq)))
        pin.forwardKinematics(pmodel, pdata, pq)
        pin.updateFramePlacements(pmodel, pdata)
        shri.forward_kinematics(model, data, q)
        for f in frames:
            fid = pmodel.getFrameId(f, pin.BODY)
            x, px = shri.frame_placement(model, data, f), pdata.oMf[fid]
            close(x.translation, px.translation)
            close(x.rotation, px.rotation)
            for ours, theirs in (("local", pin.LOCAL), ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED), ("world", pin.WORLD)):
                J = pin.computeFrameJacobian(pmodel, pdata, pq, fid, theirs)
                close(shri.frame_jacobian(model, data, q, f, ours), J[:, pidx])
