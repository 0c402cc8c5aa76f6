"""shri: safe human-robot interaction control, from Python.

Rigid-body dynamics of URDF robots on numpy arrays, in Pinocchio's idiom::

    import numpy as np, shri
    model = shri.Model.bundled("arm7")        # or Model.from_urdf(path)
    data = model.create_data()
    q = np.zeros(model.nq)
    tau = shri.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv))

The thesis's controllers and plants, each built from a scenario (a file,
TOML text or a dict of its tables), for sampled loops of your own::

    ctrl, plant = shri.Controller(path), shri.Plant(path)
    y = plant.output(t); u = ctrl.step(t, y, dt); plant.step(t, u, dt, 4)

and whole runs: ``shri.simulate(path)`` returns a :class:`Run` (the trace's
columns as arrays, the metrics; ``run.dataframe()`` with pandas).

An argument wrong in itself (shape, length, non-finite, out of range, an
unknown option) raises ``ValueError``, a wrong type ``TypeError``, an
unreadable file ``OSError``; everything else shri refuses raises a
subclass of :class:`ShriError`. The native part is
``shri._shri`` (Rust, built by maturin from ``crates/python``).
"""

from __future__ import annotations

import csv as _csv
import io as _io
import os as _os
from typing import Any, Dict, List, Optional, Union

import numpy as _np

from . import _shri
from ._shri import (  # noqa: F401  (re-exported)
    ControlError,
    Controller,
    Data,
    DynamicsError,
    Model,
    Plant,
    ScenarioError,
    ShriError,
    SimulationError,
    Transform,
    UrdfError,
    aba,
    bundled_robots,
    coriolis_matrix,
    crba,
    forward_kinematics,
    frame_jacobian,
    frame_placement,
    gravity,
    kinetic_energy,
    load_scenario,
    nonlinear_effects,
    potential_energy,
    rnea,
)

__version__ = _shri.__version__

Scenario = Union[str, "_os.PathLike[str]", Dict[str, Any]]


class Run:
    """A finished (or stopped) run of a scenario.

    Attributes:
        name: the scenario's name.
        columns: the trace's column names, in order (``t`` first).
        units: column name -> unit.
        values: the trace as a ``(rows, columns)`` float64 array.
        trace: column name -> 1-D array (views of ``values``).
        metrics: metric name -> float, as ``metrics.json`` holds them.
        stopped: ``None``, or why the run ended early (then
            :func:`simulate` raised :class:`SimulationError` with this run
            as its ``run``).
    """

    def __init__(self, name, columns, units, values, metrics, stopped):
        self.name: str = name
        self.columns: List[str] = list(columns)
        self.units: Dict[str, str] = dict(zip(columns, units))
        self.values: _np.ndarray = values
        self.trace: Dict[str, _np.ndarray] = {
            c: values[:, i] for i, c in enumerate(self.columns)
        }
        self.metrics: Dict[str, float] = dict(metrics)
        self.stopped: Optional[str] = stopped

    def __getitem__(self, column: str) -> _np.ndarray:
        return self.trace[column]

    def dataframe(self):
        """The trace as a pandas DataFrame (one column per signal).

        Raises ImportError, saying so, when pandas is not installed.
        """
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError(
                "Run.dataframe() needs pandas (pip install pandas); "
                "run.trace holds the same columns as numpy arrays"
            ) from e
        return pd.DataFrame(self.values, columns=self.columns)

    def __repr__(self) -> str:
        state = "complete" if self.stopped is None else f"stopped: {self.stopped}"
        return (
            f"Run('{self.name}', rows={self.values.shape[0]}, "
            f"columns={len(self.columns)}, metrics={len(self.metrics)}, {state})"
        )


def simulate(scenario: Scenario) -> Run:
    """Runs ``scenario`` as ``shri sim`` does (the same runner, trace and
    metrics as its ``trace.csv`` and ``metrics.json``), the GIL released.

    ``scenario`` is a path, TOML text or a dict of tables (see
    :func:`load_scenario`). Raises :class:`ScenarioError` for a scenario
    refused, and :class:`SimulationError` for a run that stopped before its
    end (e.g. a constraint crossed); its ``run`` attribute holds the run up
    to then.
    """
    run = Run(*_shri._simulate(scenario))
    if run.stopped is not None:
        err = SimulationError(f"the run stopped: {run.stopped}")
        err.run = run
        raise err
    return run


def _cell(x):
    """A CSV cell of runs.csv as a Python value: int, float, bool or text
    (an empty cell, a failed run's metric, is NaN)."""
    if x in ("", None):
        return float("nan")
    if x in ("true", "false"):
        return x == "true"
    for kind in (int, float):
        try:
            return kind(x)
        except ValueError:
            pass
    return x


class Sweep:
    """The result of :func:`monte_carlo`.

    Attributes:
        runs: column -> list, one entry per run, the columns of
            ``runs.csv`` (which depend on the sweep: ``run``, ``seed`` and a
            ``status`` or ``stop`` column, then metrics and flags; numbers
            as int or float, ``true``/``false`` as bool, other text as str,
            empty cells as NaN).
        summary: the sweep's summary metrics (counts of runs, and the mean
            and worst of each metric over the successful runs).
        line: the one-line summary ``shri sim --monte-carlo`` prints.
        csv: the per-run table as ``runs.csv`` holds it.
    """

    def __init__(self, csv_text: str, summary, line: str):
        self.csv: str = csv_text
        self.summary: Dict[str, float] = dict(summary)
        self.line: str = line
        rows = list(_csv.DictReader(_io.StringIO(csv_text)))
        names = rows[0].keys() if rows else []
        self.runs: Dict[str, list] = {}
        for n in names:
            self.runs[n] = [_cell(r[n]) for r in rows]

    def __repr__(self) -> str:
        return f"Sweep({self.line!r})"


def monte_carlo(scenario: Scenario, n: int, seed: int = 1) -> Sweep:
    """``n`` seeded variations of ``scenario`` in parallel (one worker per
    core), as ``shri sim --monte-carlo n --seed seed``, the GIL released."""
    return Sweep(*_shri._monte_carlo(scenario, n, seed))


__all__ = [
    "ControlError",
    "Controller",
    "Data",
    "DynamicsError",
    "Model",
    "Plant",
    "Run",
    "ScenarioError",
    "ShriError",
    "SimulationError",
    "Sweep",
    "Transform",
    "UrdfError",
    "aba",
    "bundled_robots",
    "coriolis_matrix",
    "crba",
    "forward_kinematics",
    "frame_jacobian",
    "frame_placement",
    "gravity",
    "kinetic_energy",
    "load_scenario",
    "monte_carlo",
    "nonlinear_effects",
    "potential_energy",
    "rnea",
    "simulate",
]
