#!/usr/bin/env python3
"""Write a dynamics-schema *input* document for a URDF.

    make_inputs.py ROBOT.urdf OUT.in.json [--samples N] [--seed S] [--mimic independent|coupled]

joint_names = the non-fixed joints (revolute/continuous/prismatic) in URDF
document order; per sample q is uniform within the URDF position limits
(continuous joints or missing/degenerate limits: uniform in [-pi, pi]); qd, qdd
and tau are uniform in [-2, 2]. ee_links = the leaf links of the URDF tree.

--mimic independent (the default) writes schema version 1, byte for byte what
this script always wrote. --mimic coupled writes schema version 2 with
"mimic": "coupled" (tools/conformance/schema-v2.md): joint_names are then the
degrees of freedom only, the non-fixed joints without a <mimic> tag.

Exit status 3 when the URDF cannot be read (message on stderr).
Needs only the standard library and numpy.
"""

import argparse
import hashlib
import json
import os
import sys

import numpy as np

sys.dont_write_bytecode = True  # keep the repo free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from urdfinfo import Urdf  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("urdf")
    ap.add_argument("out")
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--range", type=float, default=2.0, help="qd, qdd, tau uniform in [-R, R] (default 2)")
    ap.add_argument(
        "--gravity", type=float, nargs=3, default=[0.0, 0.0, -9.81], metavar=("GX", "GY", "GZ")
    )
    ap.add_argument(
        "--mimic", choices=("independent", "coupled"), default="independent",
        help="independent: schema 1, every non-fixed joint a coordinate (default); "
             "coupled: schema 2, <mimic> joints follow their leader and are not in joint_names",
    )
    a = ap.parse_args(argv)

    try:
        u = Urdf(a.urdf)
    except Exception as e:  # unreadable file, XML error, missing element, unsupported joint type, ...
        sys.stderr.write("make_inputs.py: cannot read %s: %s\n" % (a.urdf, e))
        sys.exit(3)
    joints = u.moving_joints
    if a.mimic == "coupled":
        joints = [j for j in joints if j.mimic is None]
    n = len(joints)
    rng = np.random.default_rng(a.seed)
    lo = np.array([j.sample_range()[0] for j in joints])
    hi = np.array([j.sample_range()[1] for j in joints])

    samples = []
    for _ in range(a.samples):
        q = rng.uniform(lo, hi, size=n) if n else np.zeros(0)
        qd = rng.uniform(-a.range, a.range, size=n)
        qdd = rng.uniform(-a.range, a.range, size=n)
        tau = rng.uniform(-a.range, a.range, size=n)
        samples.append(
            {
                "q": [float(x) for x in q],
                "qd": [float(x) for x in qd],
                "qdd": [float(x) for x in qdd],
                "tau": [float(x) for x in tau],
            }
        )

    with open(a.urdf, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    out_dir = os.path.dirname(os.path.abspath(a.out))
    doc = {
        "schema_version": 1,
        "robot": os.path.splitext(os.path.basename(a.urdf))[0],
        "gravity": [float(g) for g in a.gravity],
        "base": "fixed",
        "urdf": os.path.relpath(os.path.abspath(a.urdf), out_dir),
        "urdf_sha256": sha,
        "root_link": u.root_link,
        "joint_names": [j.name for j in joints],
        "joint_types": [j.type for j in joints],
        "link_names": list(u.link_names),
        "ee_links": list(u.leaf_links),
        "n_samples": len(samples),
        "generator": {
            "program": "tools/conformance/make_inputs.py",
            "seed": a.seed,
            "q": "uniform in URDF limits; continuous or no limits: [-pi, pi]",
            "qd_qdd_tau": "uniform in [-%g, %g]" % (a.range, a.range),
        },
        "samples": samples,
    }
    if a.mimic == "coupled":
        # schema 2 (schema-v2.md); the independent document stays version 1, unchanged
        doc = dict([("schema_version", 2), ("mimic", "coupled")]
                   + [kv for kv in doc.items() if kv[0] != "schema_version"])
    os.makedirs(out_dir, exist_ok=True)
    with open(a.out, "w") as f:
        # json writes floats with repr(): shortest round-trip form.
        json.dump(doc, f, indent=1, allow_nan=False)
        f.write("\n")
    print("%s: %d joints, %d links, %d ee links, %d samples -> %s"
          % (doc["robot"], n, len(u.link_names), len(u.leaf_links), len(samples), a.out))


if __name__ == "__main__":
    main()
