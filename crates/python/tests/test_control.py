"""Controllers and plants from Python: a sampled loop written in Python is
`shri.simulate`'s, bit for bit; every scenario's controller and plant can
be built; bad input raises."""

import math

import numpy as np
import pytest

import shri

from conftest import SCENARIOS

ALL = sorted(SCENARIOS.glob("*.toml"))


def short(name, duration):
    sc = shri.load_scenario(SCENARIOS / name)
    sc["duration"] = duration
    return sc


@pytest.mark.parametrize("name", ["safety-arm7-1khz.toml", "ch2-case1-1khz.toml"])
def test_a_python_loop_is_the_simulation_bit_for_bit(name):
    sc = short(name, 0.25)
    assert sc["mode"]["kind"] == "sampled"
    period, substeps = sc["mode"]["period"], sc["mode"]["substeps"]
    run = shri.simulate(sc)
    ctrl, plant = shri.Controller(sc), shri.Plant(sc)
    n = math.ceil(sc["duration"] / period - 1e-9)
    xs, us = [], []
    for k in range(n):
        t = k * period
        xs.append(plant.state)
        y = plant.output(t)
        u = ctrl.step(t, y, period)
        us.append(u)
        plant.step(t, u, period, substeps)
    xs.append(plant.state)
    xs, us = np.array(xs), np.array(us)
    assert run.values.shape[0] == n + 1
    for i, col in enumerate(plant.state_names):
        assert np.array_equal(run[col], xs[:, i]), col
    for i, col in enumerate(ctrl.output_names):
        assert np.array_equal(run[col][:n], us[:, i]), col
    stats = ctrl.safety_stats()
    assert stats is not None and stats["filter_calls"] == n
    assert 0.0 <= stats["filter_active_fraction"] <= 1.0


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_every_scenario_builds_its_controller_and_plant(path):
    ctrl, plant = shri.Controller(path), shri.Plant(path)
    assert ctrl.n_outputs == plant.n_inputs == len(ctrl.output_names)
    assert plant.n_states == len(plant.state_names) == plant.state.shape[0]
    y = plant.output(0.0)
    u = ctrl.output(0.0, y)
    assert u.shape == (ctrl.n_outputs,) and np.all(np.isfinite(u))
    dxi = ctrl.derivative(0.0, y)
    assert dxi.shape == (ctrl.n_states,) and np.all(np.isfinite(dxi))
    assert np.all(np.isfinite(plant.derivative(0.0, u)))
    assert ctrl.kind in repr(ctrl)
    assert "n_states" in repr(plant)


def test_state_reset_and_reference():
    path = SCENARIOS / "ch6.toml"
    ctrl, plant = shri.Controller(path), shri.Plant(path)
    xi0, x0 = ctrl.state, plant.state
    y = plant.output(0.0)
    u0 = ctrl.output(0.0, y)
    for k in range(5):
        u = ctrl.step(k * 1e-3, plant.output(k * 1e-3), 1e-3)
        plant.step(k * 1e-3, u, 1e-3, 2)
    assert not np.array_equal(plant.state, x0)
    ctrl.reset()
    plant.reset()
    assert np.array_equal(ctrl.state, xi0) and np.array_equal(plant.state, x0)
    assert np.array_equal(ctrl.output(0.0, plant.output(0.0)), u0)
    r = ctrl.reference(0.3)
    assert set(r) == {"position", "velocity", "acceleration", "jerk"}
    y = plant.output(0.3)
    assert np.array_equal(ctrl.output(0.3, y, reference=r), ctrl.output(0.3, y))
    held = ctrl.output(0.3, y, reference={"position": r["position"]})
    assert held.shape == u0.shape
    assert ctrl.safety_stats() is None  # no [safety] table
    ctrl.state = np.zeros(ctrl.n_states)
    assert np.array_equal(ctrl.state, np.zeros(ctrl.n_states))


def test_scenarios_as_text_and_dicts_and_their_errors(tmp_path):
    text = (SCENARIOS / "ct-pd-two-link.toml").read_text()
    a, b = shri.Controller(text), shri.Controller(SCENARIOS / "ct-pd-two-link.toml")
    y = shri.Plant(text).output(0.0)
    assert np.array_equal(a.output(0.0, y), b.output(0.0, y))
    d = shri.load_scenario(SCENARIOS / "ct-pd-two-link.toml")
    d["controller"]["kp"] = np.array(d["controller"]["kp"]) * 2  # numpy values are fine
    c = shri.Controller(d)
    assert not np.array_equal(c.output(0.0, y), a.output(0.0, y))
    d["controller"]["gain_typo"] = 1.0
    with pytest.raises(shri.ScenarioError, match=r"gain_typo"):
        shri.Controller(d)
    with pytest.raises(shri.ScenarioError, match=r"no_such\.toml"):
        shri.Controller(tmp_path / "no_such.toml")
    with pytest.raises(shri.ScenarioError, match=r"scenario: "):
        shri.Plant("name = 3\n")
    with pytest.raises(TypeError, match=r"a scenario is a path, TOML text or a dict"):
        shri.Controller(42)
    with pytest.raises(ValueError, match=r"scenario value at 'controller.kp\[0\]'"):
        d["controller"]["kp"] = [object()]
        shri.Controller(d)
    loop = []
    loop.append(loop)
    d["controller"]["kp"] = loop
    with pytest.raises(ValueError, match=r"nested deeper than 32 levels"):
        shri.Controller(d)


def test_bad_steps_raise_and_leave_the_state_as_it_was():
    path = SCENARIOS / "ch2-case1.toml"
    ctrl, plant = shri.Controller(path), shri.Plant(path)
    y = plant.output(0.0)
    with pytest.raises(ValueError, match=rf"argument 'y' has length 2, expected {ctrl.n_measurements}"):
        ctrl.output(0.0, y[:2])
    bad = y.copy()
    bad[1] = np.inf
    with pytest.raises(ValueError, match=r"argument 'y'\[1\] is not finite: inf"):
        ctrl.step(0.0, bad, 1e-3)
    with pytest.raises(ValueError, match=r"'dt' must be a positive finite step"):
        ctrl.step(0.0, y, 0.0)
    with pytest.raises(ValueError, match=r"argument 't' is not finite"):
        ctrl.output(float("nan"), y)
    with pytest.raises(ValueError, match=r"'substeps' must be in 1\.\.=100000, got 0"):
        plant.step(0.0, np.zeros(plant.n_inputs), 1e-3, 0)
    x = plant.state
    with pytest.raises(ValueError, match=r"'substeps' must be in"):
        plant.step(0.0, np.zeros(plant.n_inputs), 1e-3, 10**9)
    assert np.array_equal(plant.state, x)
    with pytest.raises(ValueError, match=r"argument 'u' has length"):
        plant.step(0.0, np.zeros(plant.n_inputs + 1), 1e-3)
    with pytest.raises(ValueError, match=r"has no 'position'"):
        ctrl.output(0.0, y, reference={"velocity": np.zeros(3)})
    with pytest.raises(ValueError, match=r"unknown key"):
        ctrl.output(0.0, y, reference={"position": np.zeros(3), "pos": 1})
    # a joint beyond its barrier: the tan-BLF refuses the step
    xi = ctrl.state
    beyond = y.copy()
    beyond[0] = 5.0
    with pytest.raises(shri.ControlError, match=r"t = 0 s: "):
        ctrl.step(0.0, beyond, 1e-3)
    assert np.array_equal(ctrl.state, xi)
    assert issubclass(shri.ControlError, shri.ShriError)
