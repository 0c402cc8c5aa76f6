"""The dynamics from Python: equal to the Rust API bit for bit (through
`shri dynamics eval`), any array-like accepted, bad input raising."""

import json

import numpy as np
import pytest

import shri

from conftest import ROBOTS

BUNDLED = ["arm7", "tree", "rrp", "two_link_ch6"]


@pytest.mark.parametrize("robot", BUNDLED)
def test_equal_to_the_rust_api_bit_for_bit(robot, shri_cli, tmp_path):
    urdf = ROBOTS / f"{robot}.urdf"
    inputs, out = tmp_path / "in.json", tmp_path / "out.json"
    shri_cli("dynamics", "sample", "--urdf", urdf, "--samples", 8, "--seed", 7, "--out", inputs)
    shri_cli("dynamics", "eval", "--urdf", urdf, "--inputs", inputs, "--out", out)
    ref = json.loads(out.read_text())
    model = shri.Model.from_urdf(urdf)
    data = model.create_data()
    assert model.joint_names == ref["joint_names"]
    for s in ref["samples"]:
        q, qd, qdd, tau = (np.array(s[k]) for k in ("q", "qd", "qdd", "tau"))
        # exact equality: the same Rust code on the same bits
        assert np.array_equal(shri.rnea(model, data, q, qd, qdd), s["tau_rnea"])
        assert np.array_equal(shri.aba(model, data, q, qd, tau), s["qdd_aba"])
        assert np.array_equal(shri.crba(model, data, q), s["M"])
        assert np.array_equal(shri.coriolis_matrix(model, data, q, qd), s["C"])
        assert np.array_equal(shri.gravity(model, data, q), s["G"])
        assert shri.kinetic_energy(model, data, q, qd) == s["kinetic_energy"]
        shri.forward_kinematics(model, data, q)
        for link, pose in s["link_poses"].items():
            x = shri.frame_placement(model, data, link)
            assert np.array_equal(x.translation, pose["translation"]), link
            assert np.array_equal(x.rotation, pose["rotation"]), link
        for link, jac in s["jacobians"].items():
            for ref_frame in ("world", "local_world_aligned"):
                j = shri.frame_jacobian(model, data, q, link, ref_frame)
                assert np.array_equal(j, jac[ref_frame]), (link, ref_frame)


def test_any_array_like_is_accepted_and_gives_the_same_result():
    model = shri.Model.bundled("arm7")
    data = model.create_data()
    rng = np.random.default_rng(3)
    q, v, a = (rng.uniform(-1, 1, model.nv) for _ in range(3))
    tau = shri.rnea(model, data, q, v, a)
    assert tau.dtype == np.float64 and tau.shape == (model.nv,)
    assert np.array_equal(shri.rnea(model, data, list(q), tuple(v), list(a)), tau)
    wide = np.zeros((model.nv, 2))
    wide[:, 0] = q
    assert not wide[:, 0].flags["C_CONTIGUOUS"]
    assert np.array_equal(shri.rnea(model, data, wide[:, 0], v, a), tau)
    assert np.array_equal(shri.rnea(model, data, q.astype(np.float32).astype(np.float64), v, a),
                          shri.rnea(model, data, q.astype(np.float32), v, a))
    zeros_int = np.zeros(model.nv, dtype=np.int64)
    assert np.array_equal(
        shri.gravity(model, data, zeros_int), shri.gravity(model, data, np.zeros(model.nv))
    )


def test_the_inputs_are_not_modified_and_results_are_new_arrays():
    model = shri.Model.bundled("arm7")
    data = model.create_data()
    q = np.linspace(-0.5, 0.5, model.nv)
    before = q.copy()
    g1 = shri.gravity(model, data, q)
    g2 = shri.gravity(model, data, q + 0.1)
    assert np.array_equal(q, before)
    assert not np.array_equal(g1, g2)  # g1 is not a view of data's buffer


def test_aba_inverts_rnea_and_the_jacobian_frames_agree():
    model = shri.Model.bundled("tree")
    data = model.create_data()
    rng = np.random.default_rng(11)
    q, v, a = (rng.uniform(-1, 1, model.nv) for _ in range(3))
    tau = shri.rnea(model, data, q, v, a)
    assert np.allclose(shri.aba(model, data, q, v, tau), a, atol=1e-10)
    M = shri.crba(model, data, q)
    assert np.allclose(M, M.T, atol=0)
    h = shri.nonlinear_effects(model, data, q, v)
    assert np.allclose(M @ a + h, tau, atol=1e-10)
    frame = model.frames[-1]
    shri.forward_kinematics(model, data, q)
    p = shri.frame_placement(model, data, frame).translation
    jw = shri.frame_jacobian(model, data, q, frame, "world")
    jl = shri.frame_jacobian(model, data, q, frame, "local_world_aligned")
    skew = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    assert np.allclose(jw[:3], jl[:3] + skew @ jl[3:], atol=1e-12)
    # by index as by name; local is the default, as in Pinocchio
    idx = model.frame_id(frame)
    assert np.array_equal(shri.frame_jacobian(model, data, q, idx), shri.frame_jacobian(model, data, q, frame, "local"))
    x = shri.frame_placement(model, data, idx)
    assert np.allclose(x.homogeneous[:3, :3], x.rotation) and np.allclose(x.homogeneous[:3, 3], p)


def test_model_properties_and_reprs():
    model = shri.Model.bundled("arm7")
    assert model.nq == model.nv == len(model.joint_names) == 7
    assert model.root_link in model.frames
    assert np.array_equal(model.gravity, [0.0, 0.0, -9.81])
    lo, hi = model.position_limits
    assert lo.shape == hi.shape == (7,) and np.all(lo < hi)
    assert repr(model).startswith("Model('")
    assert "nq=7" in repr(model)
    assert repr(model.create_data()) == "Data(...)"
    assert "translation" in repr(shri.frame_placement(model, model.create_data(), 0))
    assert set(shri.bundled_robots()) >= {"arm7", "tree", "rrp"}
    urdf = (ROBOTS / "arm7.urdf").read_text()
    again = shri.Model.from_urdf_string(urdf)
    assert again.joint_names == model.joint_names


def test_bad_arguments_raise_value_errors_with_the_rust_messages():
    model = shri.Model.bundled("arm7")
    data = model.create_data()
    z = np.zeros(7)
    with pytest.raises(ValueError, match=r"argument 'q' has length 3, expected 7"):
        shri.rnea(model, data, np.zeros(3), z, z)
    bad = z.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match=r"argument 'qd'\[2\] \(joint '.*'\) is not finite: NaN"):
        shri.rnea(model, data, z, bad, z)
    with pytest.raises(ValueError, match=r"argument 'q' must be a 1-D array, got shape \(7, 1\)"):
        shri.crba(model, data, np.zeros((7, 1)))
    with pytest.raises(ValueError, match=r"argument 'q' must be a 1-D array, got shape \(\)"):
        shri.gravity(model, data, 1.0)
    with pytest.raises(ValueError, match=r"argument 'v': not an array of numbers"):
        shri.rnea(model, data, z, ["a"] * 7, z)
    other = shri.Model.bundled("tree").create_data()
    with pytest.raises(ValueError, match=r"Data was built for a model with"):
        shri.gravity(model, other, z)
    with pytest.raises(ValueError, match=r"reference 'base' is not one of"):
        shri.frame_jacobian(model, data, z, 0, "base")
    with pytest.raises(ValueError, match=r"frame index 99 is out of range"):
        shri.frame_placement(model, data, 99)
    with pytest.raises(ValueError, match=r"frame index -1 is out of range"):
        shri.frame_placement(model, data, -1)
    with pytest.raises(ValueError, match=r"frame name \(str\) or index \(int\)"):
        shri.frame_placement(model, data, 1.5)
    with pytest.raises(shri.DynamicsError, match=r"no frame named 'nowhere'"):
        shri.frame_jacobian(model, data, z, "nowhere")
    with pytest.raises(shri.DynamicsError):
        model.frame_id("nowhere")
    with pytest.raises(TypeError):
        shri.rnea(model, "not data", z, z, z)
    with pytest.raises(ValueError, match=r"no bundled robot 'r2d2' \(bundled: "):
        shri.Model.bundled("r2d2")


def test_bad_urdfs_raise_urdf_errors_naming_the_element(tmp_path):
    assert issubclass(shri.UrdfError, shri.ShriError) and issubclass(shri.ShriError, Exception)
    with pytest.raises(shri.UrdfError, match=r"malformed URDF"):
        shri.Model.from_urdf_string("<robot name='x'><link name='a'>")
    text = (ROBOTS / "arm7.urdf").read_text().replace('value="', 'value="-', 1)
    bad = tmp_path / "negative.urdf"
    bad.write_text(text)
    with pytest.raises(shri.UrdfError, match=str(bad)):
        shri.Model.from_urdf(bad)
    with pytest.raises(FileNotFoundError, match=r"nope\.urdf"):
        shri.Model.from_urdf(tmp_path / "nope.urdf")
