#!/usr/bin/env python3
"""Sanity checks for the hand-written URDFs in this folder (not part of the Rust build).

    python3 check_urdfs.py

Checks: XML parses; exactly one root link; no cycles; every joint's parent/child
exists; each link is the child of at most one joint; inertias positive definite
with the triangle inequality; DoF counts. If `pinocchio` is importable it also
loads each file and compares the two-link mass matrices and gravity vectors with
the closed forms quoted in the files' comments, and the ch. 6 file with
ERRATA's M0 to 1e-12.
"""
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "dynamics", "robots")
FILES = ["rrp.urdf", "two_link_ch3.urdf", "two_link_ch4.urdf", "two_link_ch5.urdf",
         "two_link_ch6.urdf", "arm7.urdf", "tree.urdf"]
MOVING = {"revolute", "continuous", "prismatic"}
G = 9.81
fail = 0


def bad(msg):
    global fail
    fail += 1
    print("  FAIL:", msg)


def structure(path):
    root = ET.parse(path).getroot()
    assert root.tag == "robot" and root.get("name"), "no <robot name>"
    links = {l.get("name"): l for l in root.findall("link")}
    joints = root.findall("joint")
    parent_of = {}
    children = {n: [] for n in links}
    dof = 0
    for j in joints:
        jt = j.get("type")
        p, c = j.find("parent").get("link"), j.find("child").get("link")
        if p not in links or c not in links:
            bad(f"joint {j.get('name')}: missing link {p} or {c}")
            continue
        if c in parent_of:
            bad(f"link {c} has two parents")
        parent_of[c] = p
        children[p].append(c)
        if jt in MOVING:
            dof += 1
            ax = j.find("axis")
            a = np.array([float(x) for x in ax.get("xyz").split()]) if ax is not None else np.array([1., 0, 0])
            if np.linalg.norm(a) == 0:
                bad(f"moving joint {j.get('name')} has zero axis")
            lim = j.find("limit")
            if jt in ("revolute", "prismatic") and (lim is None or lim.get("lower") is None):
                bad(f"{j.get('name')}: revolute/prismatic without lower/upper")
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        bad(f"roots = {roots}")
    # cycles / reachability
    seen, stack = set(), list(roots)
    while stack:
        n = stack.pop()
        if n in seen:
            bad(f"cycle at {n}")
            break
        seen.add(n)
        stack.extend(children[n])
    if seen != set(links):
        bad(f"unreachable links {set(links) - seen}")
    # inertias
    massless = []
    for n, l in links.items():
        ine = l.find("inertial")
        if ine is None:
            massless.append(n)
            continue
        m = float(ine.find("mass").get("value"))
        I = ine.find("inertia").attrib
        T = np.array([[float(I["ixx"]), float(I["ixy"]), float(I["ixz"])],
                      [float(I["ixy"]), float(I["iyy"]), float(I["iyz"])],
                      [float(I["ixz"]), float(I["iyz"]), float(I["izz"])]])
        ev = np.linalg.eigvalsh(T)
        if m <= 0 or ev[0] <= 0:
            bad(f"link {n}: m={m}, eig={ev}")
        a, b, c = ev
        if not (a + b >= c - 1e-15 and a + c >= b and b + c >= a):
            bad(f"link {n}: triangle inequality {ev}")
    branching = {n: len(c) for n, c in children.items() if len(c) > 1}
    print(f"  root={roots[0]} links={len(links)} joints={len(joints)} dof={dof} "
          f"massless={massless} branching={branching}")
    return dof


def planar_closed_form(m1, m2, l1, lc1, lc2, I1, I2, q):
    c2 = math.cos(q[1])
    M = np.array([[m1 * lc1**2 + I1 + I2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2),
                   m2 * (lc2**2 + l1 * lc2 * c2) + I2],
                  [m2 * (lc2**2 + l1 * lc2 * c2) + I2, m2 * lc2**2 + I2]])
    g = G * np.array([(m1 * lc1 + m2 * l1) * math.cos(q[0]) + m2 * lc2 * math.cos(q[0] + q[1]),
                      m2 * lc2 * math.cos(q[0] + q[1])])
    return M, g


PLANAR = {  # m1, m2, l1, lc1, lc2, I1, I2
    "two_link_ch3.urdf": (4.0, 2.0, 1.0, 0.5, 0.25, 0.2, 0.2),
    "two_link_ch4.urdf": (3.0, 3.0, 1.0, 0.5, 0.5, 0.25, 0.25),
    "two_link_ch5.urdf": (5.0, 5.0, 1.5, 0.75, 0.75, 0.9375, 0.9375),
    "two_link_ch6.urdf": (12.5, 8.75, 1.0, 0.5, 1.0, 1.455, 0.23),
}
QS = [np.array(q) for q in ([0.0, 0.0], [0.3, -0.7], [1.2, 2.1], [-2.5, 3.0], [0.7, math.pi / 2])]


def rrp_closed_form(q):
    """Lagrangian of the RRP arm (ERRATA ch. 2 model), independent of pinocchio."""
    m1, m2, m3, L1, L2 = 2.0, 1.0, 0.2, 0.35, 0.32
    I1, I2, I3 = m1 * L1**2 / 12, m2 * L2**2 / 12, m3 * 0.2**2 / 12
    q1, q2, q3 = q
    r = L2 + q3                       # joint 2 -> rod COM
    c2 = math.cos(q2)
    M = np.zeros((3, 3))
    M[0, 0] = (I1 + m1 * (L1 / 2)**2 + I2 + m2 * (L1**2 + (L2 / 2)**2 + L1 * L2 * c2)
               + I3 + m3 * (L1**2 + r**2 + 2 * L1 * r * c2))
    M[0, 1] = M[1, 0] = I2 + m2 * ((L2 / 2)**2 + L1 * L2 / 2 * c2) + I3 + m3 * (r**2 + L1 * r * c2)
    M[1, 1] = I2 + m2 * (L2 / 2)**2 + I3 + m3 * r**2
    M[0, 2] = M[2, 0] = m3 * L1 * math.sin(q2)
    M[2, 2] = m3
    c1, c12, s12 = math.cos(q1), math.cos(q1 + q2), math.sin(q1 + q2)
    g = G * np.array([(m1 * L1 / 2 + (m2 + m3) * L1) * c1 + (m2 * L2 / 2 + m3 * r) * c12,
                      (m2 * L2 / 2 + m3 * r) * c12,
                      m3 * s12])
    return M, g


def with_pinocchio():
    import pinocchio as pin
    print(f"\npinocchio {pin.__version__}")
    for f in FILES:
        model = pin.buildModelFromUrdf(os.path.join(HERE, f))
        data = model.createData()
        print(f"  {f}: nq={model.nq} nv={model.nv} njoints={model.njoints - 1} nframes={model.nframes}")
        if f in PLANAR or f == "rrp.urdf":
            err_M = err_g = 0.0
            for q in QS:
                qq = q if f != "rrp.urdf" else np.array([q[0], q[1], 0.37 * q[1] - 0.2])
                M = pin.crba(model, data, qq)
                M = np.triu(M) + np.triu(M, 1).T
                g = pin.computeGeneralizedGravity(model, data, qq)
                Mc, gc = planar_closed_form(*PLANAR[f], qq) if f in PLANAR else rrp_closed_form(qq)
                err_M = max(err_M, np.abs(M - Mc).max())
                err_g = max(err_g, np.abs(g - gc).max())
            q0 = np.zeros(model.nq)
            M0 = pin.crba(model, data, q0)
            M0 = np.triu(M0) + np.triu(M0, 1).T
            g0 = pin.computeGeneralizedGravity(model, data, q0)
            print(f"    M(q=0) = {np.array2string(M0, precision=6, separator=', ').replace(chr(10), '')}")
            print(f"    g(q=0) = {np.array2string(g0, precision=6, separator=', ')}")
            print(f"    max |M - closed form| = {err_M:.2e}, max |g - closed form| = {err_g:.2e} over {len(QS)} q")
            if err_M > 1e-12 or err_g > 1e-10:
                bad(f"{f}: closed-form mismatch")
        if f == "two_link_ch6.urdf":
            v, q01, q02 = 13.33, 8.98, 8.75
            err = 0.0
            for q in QS:
                M = pin.crba(model, data, q)
                M = np.triu(M) + np.triu(M, 1).T
                c2 = math.cos(q[1])
                Me = np.array([[v + q01 + 2 * q02 * c2, q01 + q02 * c2], [q01 + q02 * c2, q01]])
                err = max(err, np.abs(M - Me).max())
                g = pin.computeGeneralizedGravity(model, data, q)
                ge = G * np.array([15 * math.cos(q[0]) + 8.75 * math.cos(q[0] + q[1]), 8.75 * math.cos(q[0] + q[1])])
                err = max(err, np.abs(g - ge).max() / G)
            lam = min(np.linalg.eigvalsh(np.array([[v + q01 + 2 * q02 * math.cos(t), q01 + q02 * math.cos(t)],
                                                   [q01 + q02 * math.cos(t), q01]]))[0]
                      for t in np.linspace(-math.pi, math.pi, 20001))
            print(f"    ERRATA M0 and G0/g: max error {err:.2e}; m0 = min_q2 lambda_min(M0) = {lam:.4f}")
            if err > 1e-12:
                bad("ch6 M0 mismatch")
        if f in ("arm7.urdf", "tree.urdf"):
            q = pin.randomConfiguration(model) if f == "arm7.urdf" else pin.neutral(model)
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T
            ev = np.linalg.eigvalsh(M)
            print(f"    total mass = {pin.computeTotalMass(model):.4f} kg, eig(M) in [{ev[0]:.3e}, {ev[-1]:.3e}]")
            if ev[0] <= 0:
                bad(f"{f}: M not PD")


if __name__ == "__main__":
    for f in FILES:
        print(f)
        structure(os.path.join(HERE, f))
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        print("\npinocchio not installed: skipped the dynamics checks")
    else:
        with_pinocchio()
    print("\nOK" if fail == 0 else f"\n{fail} FAILURES")
    sys.exit(1 if fail else 0)
