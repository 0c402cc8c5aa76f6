"""Per-call time of `shri.rnea` from Python, beside `pin.rnea` from Python
on the same robot and state, and the Rust call alone (`shri dynamics
bench`, when a shri binary is found): the median over 10⁵ calls, timed in
blocks of 100 calls (a clock read per block, not per call), the two
Python bindings interleaved block by block so that a drift of the
machine's speed hits both alike.

    python crates/python/bench/rnea.py [--robots DIR] [--calls N] [--json]

A release build of the module is the one to time (`pip install
./crates/python`). Robots: iiwa14 and g1_29dof from --robots, else
SHRI_ROBOTS_DIR, else ../shared/robots beside the repository, else
example-robot-data's; the bundled arm7 always.
"""

import argparse
import json
import os
import pathlib
import platform
import statistics
import subprocess
import time

import numpy as np

import shri

ROOT = pathlib.Path(__file__).resolve().parents[3]
BLOCK = 100


def robot_paths(folder):
    dirs = [pathlib.Path(d) for d in (folder, os.environ.get("SHRI_ROBOTS_DIR")) if d]
    dirs.append(ROOT.parent / "shared" / "robots")
    out = {"arm7": ROOT / "crates" / "dynamics" / "robots" / "arm7.urdf"}
    for name in ("iiwa14", "g1_29dof"):
        for d in dirs:
            if (d / f"{name}.urdf").is_file():
                out[name] = d / f"{name}.urdf"
                break
        else:
            try:
                import example_robot_data as erd

                hits = list(pathlib.Path(erd.getModelPath("")).rglob(f"{name}.urdf"))
                if hits:
                    out[name] = hits[0]
            except ImportError:
                pass
    return out


def cli():
    env = os.environ.get("SHRI_CLI")
    if env:
        return env
    for p in ("release/shri", "debug/shri"):
        if (ROOT / "target" / p).is_file():
            return str(ROOT / "target" / p)
    return None


def block_time(f, args):
    t0 = time.perf_counter_ns()
    for _ in range(BLOCK):
        f(*args)
    return (time.perf_counter_ns() - t0) / BLOCK


def rust_rnea_ns(binary, urdf, calls):
    """The Rust call alone: `shri dynamics bench` (mean ns per call over
    `calls` calls on 1000 seeded states, no Python in the loop)."""
    out = subprocess.run(
        [binary, "dynamics", "bench", "--urdf", str(urdf), "--calls", str(calls), "--json"],
        capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout)["rnea"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robots")
    ap.add_argument("--calls", type=int, default=100_000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
    results = []
    rng = np.random.default_rng(42)
    for name, path in robot_paths(args.robots).items():
        model = shri.Model.from_urdf(path)
        data = model.create_data()
        q, v, a = (rng.uniform(-1, 1, model.nv) for _ in range(3))
        ours = (shri.rnea, (model, data, q, v, a))
        theirs = None
        if pin is not None:
            pmodel = pin.buildModelFromUrdf(str(path))
            pdata = pmodel.createData()
            idx = np.array([pmodel.idx_qs[pmodel.getJointId(n)] for n in model.joint_names])
            pq, pv, pa = (np.empty(model.nv) for _ in range(3))
            pq[idx], pv[idx], pa[idx] = q, v, a
            theirs = (pin.rnea, (pmodel, pdata, pq, pv, pa))
            assert np.allclose(pin.rnea(*theirs[1])[idx], shri.rnea(*ours[1]), atol=1e-9)
        for f, fa in [ours] + ([theirs] if theirs else []):  # warm up
            for _ in range(1000):
                f(*fa)
        t_ours, t_theirs = [], []
        for _ in range(args.calls // BLOCK):
            t_ours.append(block_time(*ours))
            if theirs:
                t_theirs.append(block_time(*theirs))
        row = {
            "robot": name,
            "nv": model.nv,
            "shri_python_ns": statistics.median(t_ours),
            "pin_python_ns": statistics.median(t_theirs) if theirs else None,
        }
        binary = cli()
        if binary:
            try:
                row["rust_ns"] = rust_rnea_ns(binary, path, args.calls)
            except (subprocess.CalledProcessError, json.JSONDecodeError, KeyError) as e:
                row["rust_ns"] = None
                row["rust_error"] = f"shri dynamics bench failed: {e}"
        results.append(row)
    meta = {
        "cpu": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": getattr(pin, "__version__", None),
        "calls": args.calls,
    }
    try:
        with open("/proc/cpuinfo") as f:
            meta["cpu"] = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    if args.json:
        print(json.dumps({"meta": meta, "results": results}, indent=2))
        return
    print(
        f"# rnea per call, median of {args.calls} calls from Python "
        f"({meta['cpu']}, Python {meta['python']}, Pinocchio {meta['pinocchio']})"
    )
    print("| robot | nv | shri from Python | pin from Python | shri / pin | Rust call alone (mean) |")
    print("|---|---|---|---|---|---|")
    for r in results:
        p = r["pin_python_ns"]
        ratio = f"{r['shri_python_ns'] / p:.2f}" if p else "-"
        ps = f"{p:.0f} ns" if p else "(pin not installed)"
        rust = f"{r['rust_ns']:.0f} ns" if r.get("rust_ns") else r.get("rust_error", "(no shri binary)")
        print(f"| {r['robot']} | {r['nv']} | {r['shri_python_ns']:.0f} ns | {ps} | {ratio} | {rust} |")


if __name__ == "__main__":
    main()
