"""`shri.simulate` is `shri sim`: the same trace values and metrics."""

import csv
import json

import numpy as np
import pytest

import shri

from conftest import SCENARIOS


def test_simulate_equals_the_cli_trace_csv(shri_cli, tmp_path, root):
    shri_cli("sim", "scenarios/ch2-case1.toml", "--out", tmp_path, cwd=root)
    with open(tmp_path / "trace.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    run = shri.simulate(SCENARIOS / "ch2-case1.toml")
    names = [h.split(" [")[0].split("[")[0] for h in header]
    assert len(header) == len(run.columns)
    assert run.values.shape == (len(body), len(header))
    csv_values = np.array([[float(x) for x in r] for r in body])
    assert np.array_equal(run.values, csv_values, equal_nan=True)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert run.metrics == metrics
    assert names[0] == "t" and run.columns[0] == "t"
    assert np.array_equal(run["t"], csv_values[:, 0])


def test_a_run_as_columns_and_a_dataframe():
    sc = shri.load_scenario(SCENARIOS / "ct-pd-two-link.toml")
    sc["duration"] = 0.5
    run = shri.simulate(sc)
    assert run.stopped is None
    assert run.columns[0] == "t" and run["t"][-1] == pytest.approx(0.5)
    assert all(run.trace[c].shape == (run.values.shape[0],) for c in run.columns)
    assert run.units["t"] == "s"
    assert "complete" in repr(run)
    pd = pytest.importorskip("pandas", reason="pandas is not installed")
    df = run.dataframe()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == run.columns
    assert np.array_equal(df["t"].to_numpy(), run["t"])


def test_a_stopped_run_raises_with_the_run_attached():
    # the unfiltered negative control of the 1 kHz chapter-2 loop crosses
    # its barrier: the tan-BLF refuses the step and the run stops there
    with pytest.raises(shri.SimulationError, match=r"the run stopped: .*infeasible at t = ") as e:
        shri.simulate(SCENARIOS / "ch2-case1-1khz-unfiltered.toml")
    run = e.value.run
    assert run.stopped is not None and "outside its bound" in run.stopped
    assert run.values.shape[0] > 100 and run["t"][-1] < 1.0
    assert "stopped" in repr(run)
    # at t = 0 already: no rows, still a Run
    sc = shri.load_scenario(SCENARIOS / "ch2-case1.toml")
    sc["initial"]["q"] = [2.5, 0.8, -0.6]
    with pytest.raises(shri.SimulationError, match=r"infeasible at t = 0 s") as e:
        shri.simulate(sc)
    assert e.value.run.values.shape[0] == 0


@pytest.mark.parametrize("name", ["ct-pd-two-link.toml", "ch2-case1.toml"])
def test_monte_carlo_as_the_cli(name, shri_cli, tmp_path, root):
    sc = shri.load_scenario(SCENARIOS / name)
    sc["duration"] = 0.2
    sweep = shri.monte_carlo(sc, 3, seed=2)
    assert sweep.runs["run"] == [0, 1, 2]
    assert len(sweep.summary) > 0 and isinstance(sweep.line, str)
    with pytest.raises(ValueError, match=r"argument 'n' must be in 1\.\.="):
        shri.monte_carlo(sc, 0)
    text = (SCENARIOS / name).read_text().replace("duration = ", "duration = 0.2 #", 1)
    f = tmp_path / name
    f.write_text(text)
    shri_cli("sim", f, "--out", tmp_path / "mc", "--monte-carlo", 3, "--seed", 2, cwd=root)
    assert (tmp_path / "mc" / "runs.csv").read_text() == sweep.csv
