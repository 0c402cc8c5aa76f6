"""shri from Python in one page: a robot's dynamics on numpy arrays, then
a thesis controller (chapter 6's assist-as-needed) driven by a loop
written in Python, then the same scenario as one `simulate` call.

    python crates/python/examples/quickstart.py [--plot FILE.png]

Plots with matplotlib when it is installed (and `--plot` is given).
"""

import argparse
import math
import pathlib

import numpy as np

import shri

HERE = pathlib.Path(__file__).resolve().parent
SCENARIO = HERE.parents[2] / "scenarios" / "ch6.toml"

parser = argparse.ArgumentParser()
parser.add_argument("--plot", help="write a figure of the run to this PNG file")
parser.add_argument("--seconds", type=float, default=2.0)
args = parser.parse_args()

# 1. dynamics, in Pinocchio's idiom
model = shri.Model.bundled("arm7")
data = model.create_data()
q = np.linspace(-0.5, 0.5, model.nq)
v = np.zeros(model.nv)
tau = shri.rnea(model, data, q, v, np.zeros(model.nv))  # = gravity torques
M = shri.crba(model, data, q)
print(model)
print("gravity torques at q:", np.round(tau, 3))
print("mass matrix condition number:", round(float(np.linalg.cond(M)), 1))
J = shri.frame_jacobian(model, data, q, model.frames[-1], "local_world_aligned")
print(f"Jacobian of '{model.frames[-1]}':", J.shape)

# 2. a thesis controller in a loop of your own (sampled at 1 kHz)
sc = shri.load_scenario(SCENARIO)
sc["duration"] = args.seconds
ctrl, plant = shri.Controller(sc), shri.Plant(sc)
period, substeps = 1e-3, 4
n = math.ceil(args.seconds / period)
ts, qs, refs = [], [], []
for k in range(n):
    t = k * period
    y = plant.output(t)
    u = ctrl.step(t, y, period)
    ts.append(t)
    qs.append(plant.state[:2])
    refs.append(ctrl.reference(t)["position"])
    plant.step(t, u, period, substeps)
err = np.abs(np.array(qs) - np.array(refs))
print(f"{ctrl!r}: |q - q_d| at t = 0: {np.round(err[0], 4)} rad, at the end: {np.round(err[-1], 4)} rad")

# 3. the whole scenario as `shri sim` runs it (continuous time)
run = shri.simulate(sc)
print(run)
print({k: round(v, 4) for k, v in list(run.metrics.items())[:4]})

if args.plot:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
    else:
        fig, ax = plt.subplots()
        ax.plot(ts, np.array(qs)[:, 0], label="q0 (Python loop, 1 kHz)")
        ax.plot(run["t"], run[plant.state_names[0]], "--", label="q0 (simulate)")
        ax.plot(ts, np.array(refs)[:, 0], ":", label="reference")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("rad")
        ax.legend()
        fig.savefig(args.plot, dpi=100)
        print("wrote", args.plot)
