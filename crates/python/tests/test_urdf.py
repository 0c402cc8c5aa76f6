"""Loading URDFs as real robots write them: mimic joints independent or
coupled, the loader's warnings as Python warnings."""

import warnings

import numpy as np
import pytest

import shri
from conftest import ROBOTS

TREE = (ROBOTS / "tree.urdf").read_text()


def test_independent_mimic_joints_are_warned_about():
    with pytest.warns(UserWarning, match="joint 'r_wrist_1' mimics 'r_elbow'"):
        m = shri.Model.from_urdf_string(TREE)
    assert m.nv == 10


def test_coupled_mimic_joints_follow_and_are_not_degrees_of_freedom():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        coupled = shri.Model.from_urdf(ROBOTS / "tree.urdf", mimic="coupled")
    with pytest.warns(UserWarning):
        full = shri.Model.from_urdf_string(TREE)
    assert coupled.nv == full.nv - 1
    assert "r_wrist_1" not in coupled.joint_names
    # Γ: q_full = Γ q + o, r_wrist_1 = 0.5 r_elbow + 0.1 (the tree's <mimic>)
    names = full.joint_names
    gamma = np.zeros((full.nv, coupled.nv))
    offset = np.zeros(full.nv)
    for i, n in enumerate(names):
        if n == "r_wrist_1":
            gamma[i, coupled.joint_names.index("r_elbow")] = 0.5
            offset[i] = 0.1
        else:
            gamma[i, coupled.joint_names.index(n)] = 1.0
    rng = np.random.default_rng(3)
    q, v, a = (rng.uniform(-1, 1, coupled.nv) for _ in range(3))
    dc, df = coupled.create_data(), full.create_data()
    qf = gamma @ q + offset
    tau = shri.rnea(coupled, dc, q, v, a)
    tau_full = shri.rnea(full, df, qf, gamma @ v, gamma @ a)
    np.testing.assert_allclose(tau, gamma.T @ tau_full, rtol=1e-12, atol=1e-12)
    m = shri.crba(coupled, dc, q)
    np.testing.assert_allclose(m, gamma.T @ shri.crba(full, df, qf) @ gamma, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(shri.aba(coupled, dc, q, v, tau), a, rtol=1e-9, atol=1e-9)


def test_bad_loader_options_are_value_errors():
    with pytest.raises(ValueError, match="mimic mode 'both'"):
        shri.Model.from_urdf_string(TREE, mimic="both")
    with pytest.raises(ValueError, match="inertia_tolerance"):
        shri.Model.from_urdf_string(TREE, inertia_tolerance=-1.0)
    with pytest.raises(shri.UrdfError, match="cannot be coupled"):
        shri.Model.from_urdf_string(
            TREE.replace('mimic joint="r_elbow"', 'mimic joint="ghost"'), mimic="coupled"
        )
