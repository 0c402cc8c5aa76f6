#!/usr/bin/env python3
"""A second, Pinocchio-free reference: plain numpy, straight from the URDF text.

    numpy_ref.py --urdf R.urdf --inputs IN.json --out OUT.json

It exists to cross-check pinocchio_ref.py (URDF parsing, axis signs, rpy,
inertial frames, fixed-joint lumping, joint order) with a completely different
implementation of the schema's definitions:

* poses: T_child = T_parent . T(origin xyz, rpy) . T_motion(q), rpy = Rz(y) Ry(p) Rx(r);
* Jacobians from the joint axes in world coordinates;
* M = sum over links of m Jc' Jc + Jw' (R I R') Jw  (Jc: Jacobian of the link CoM);
* G = -sum m Jc' g;  kinetic energy = 1/2 qd' M qd;
* C: Christoffel symbols from a 5-point finite-difference stencil of M
  (h = 1e-3, truncation ~1e-12: *not* exact, agrees with the reference to about
  1e-11 absolute, enough for the schema's tolerances in practice);
* tau_rnea = M qdd + C qd + G, qdd_aba = solve(M, tau - C qd - G).

Standard library + numpy only. Slow (pure Python loops) but small robots are fine.
"""

import argparse
import json
import os
import sys

import numpy as np

sys.dont_write_bytecode = True  # keep the repo free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from urdfinfo import Urdf  # noqa: E402


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def axis_angle(a, t):
    a = np.asarray(a, dtype=float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * (K @ K)


def homog(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


class NumpyRobot:
    def __init__(self, urdf_path, joint_names):
        self.u = Urdf(urdf_path)
        self.joint_names = list(joint_names)
        self.col = {nm: k for k, nm in enumerate(joint_names)}
        self.n = len(joint_names)
        self.by_child = {j.child: j for j in self.u.joints}
        self.children = {}
        for j in self.u.joints:
            self.children.setdefault(j.parent, []).append(j)
        self.origin = {j.name: homog(rpy_matrix(*j.rpy), j.xyz) for j in self.u.joints}
        self.axis = {}
        for j in self.u.joints:
            a = np.array(j.axis, dtype=float)
            self.axis[j.name] = a / np.linalg.norm(a) if j.type != "fixed" else a
        # moving joints on the path root -> link
        self.path = {self.u.root_link: []}
        stack = [self.u.root_link]
        while stack:
            l = stack.pop()
            for j in self.children.get(l, []):
                self.path[j.child] = self.path[l] + ([j.name] if j.type != "fixed" else [])
                stack.append(j.child)

    def fk(self, q):
        T = {self.u.root_link: np.eye(4)}
        Tj = {}
        stack = [self.u.root_link]
        while stack:
            l = stack.pop()
            for j in self.children.get(l, []):
                M = T[l] @ self.origin[j.name]
                if j.type in ("revolute", "continuous"):
                    M = M @ homog(axis_angle(self.axis[j.name], q[self.col[j.name]]), np.zeros(3))
                elif j.type == "prismatic":
                    M = M @ homog(np.eye(3), q[self.col[j.name]] * self.axis[j.name])
                if j.type != "fixed":
                    Tj[j.name] = M
                T[j.child] = M
                stack.append(j.child)
        return T, Tj

    def point_jacobian(self, Tj, link, p):
        """[v_p; w] = J qd for the point p (world) rigidly attached to link."""
        J = np.zeros((6, self.n))
        types = {j.name: j.type for j in self.u.joints}
        for nm in self.path[link]:
            a = Tj[nm][:3, :3] @ self.axis[nm]
            k = self.col[nm]
            if types[nm] == "prismatic":
                J[:3, k] = a
            else:
                J[:3, k] = np.cross(a, p - Tj[nm][:3, 3])
                J[3:, k] = a
        return J

    def mass_and_gravity(self, q, gravity):
        T, Tj = self.fk(q)
        M = np.zeros((self.n, self.n))
        G = np.zeros(self.n)
        for l, (m, xyz, rpy, I6) in self.u.inertials.items():
            R = T[l][:3, :3] @ rpy_matrix(*rpy)
            c = T[l][:3, :3] @ np.array(xyz) + T[l][:3, 3]
            ixx, ixy, ixz, iyy, iyz, izz = I6
            I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            J = self.point_jacobian(Tj, l, c)
            Jv, Jw = J[:3], J[3:]
            M += m * Jv.T @ Jv + Jw.T @ (R @ I @ R.T) @ Jw
            G -= m * Jv.T @ np.asarray(gravity)
        return M, G

    def christoffel_C(self, q, qd, gravity, h=1e-3):
        n = self.n
        dM = np.zeros((n, n, n))
        for k in range(n):
            e = np.zeros(n)
            e[k] = h
            f = lambda x: self.mass_and_gravity(x, gravity)[0]  # noqa: E731
            dM[k] = (8 * (f(q + e) - f(q - e)) - (f(q + 2 * e) - f(q - 2 * e))) / (12 * h)
        Gam = 0.5 * (np.einsum("kij->ijk", dM) + np.einsum("jik->ijk", dM) - dM)
        return Gam @ qd


def pose_json(T):
    return {"translation": T[:3, 3].tolist(), "rotation": T[:3, :3].tolist()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    with open(a.inputs) as f:
        doc = json.load(f)
    g = doc.get("gravity", [0.0, 0.0, -9.81])
    rob = NumpyRobot(a.urdf, doc["joint_names"])
    ee = doc.get("ee_links") or rob.u.leaf_links
    out = {k: v for k, v in doc.items() if k != "samples"}
    out["generator"] = {"program": "tools/conformance/numpy_ref.py", "C": "5-point FD of M, h=1e-3"}
    out["samples"] = []
    for s in doc["samples"]:
        q, qd, qdd, tau = (np.array(s[k], dtype=float) for k in ("q", "qd", "qdd", "tau"))
        T, Tj = rob.fk(q)
        M, G = rob.mass_and_gravity(q, g)
        C = rob.christoffel_C(q, qd, g)
        jac = {}
        for l in ee:
            Jl = rob.point_jacobian(Tj, l, T[l][:3, 3])
            Jw = Jl.copy()
            p = T[l][:3, 3]
            Jw[:3] = Jl[:3] + np.cross(p[:, None], Jl[3:], axis=0)
            jac[l] = {"world": Jw.tolist(), "local_world_aligned": Jl.tolist()}
        out["samples"].append({
            "q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau": tau.tolist(),
            "link_poses": {l: pose_json(T[l]) for l in rob.u.link_names},
            "joint_poses": {nm: pose_json(Tj[nm]) for nm in doc["joint_names"]},
            "jacobians": jac,
            "M": M.tolist(), "C": C.tolist(), "G": G.tolist(),
            "tau_rnea": (M @ qdd + C @ qd + G).tolist(),
            "qdd_aba": np.linalg.solve(M, tau - C @ qd - G).tolist(),
            "kinetic_energy": float(0.5 * qd @ M @ qd),
        })
    with open(a.out, "w") as f:
        json.dump(out, f, allow_nan=False)
        f.write("\n")
    print("%s: numpy reference, %d samples -> %s" % (doc.get("robot"), len(out["samples"]), a.out))


if __name__ == "__main__":
    main()
