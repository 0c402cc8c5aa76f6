#!/usr/bin/env python3
"""Compute a dynamics-schema (version 1) reference document with Pinocchio.

    pinocchio_ref.py --urdf R.urdf --inputs IN.json --out REF.json [--verify]

Every output field of the schema is computed with Pinocchio (`pip install pin
numpy`). Conventions handled here:

* fixed base: the URDF is loaded without a root joint, the root link is the
  world (Pinocchio's universe);
* `<mimic>`: the model is built with mimic=False, so a mimic joint is an
  independent coordinate; nv is checked against the number of non-fixed joints;
* joint order: Pinocchio orders joints depth-first, which may differ from the
  document's joint_names; everything is mapped by joint name through idx_q/idx_v;
* continuous joints are nq=2 (cos, sin) in Pinocchio: the plain angle of the
  document is converted (velocities are unchanged: nv=1);
* link frames are Pinocchio BODY frames (links attached by fixed joints are
  frames too); a link and a joint can share a name (ANYmal: `LF_HAA`), so frames
  are looked up by name *and* type;
* C is checked (see --verify) to be the Christoffel form of the schema.

--verify additionally checks, per sample, Pinocchio's C against the Christoffel
symbols from central finite differences of M, and against C = 1/2 d rnea(q,qd,0)/d qd
(analytic RNEA derivatives), and the other identities of the schema; it prints
the worst discrepancies and exits 1 if one exceeds its bound.
"""

import argparse
import datetime
import hashlib
import json
import os
import sys

import numpy as np
import pinocchio as pin

sys.dont_write_bytecode = True  # keep the repo free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from urdfinfo import Urdf  # noqa: E402


class PinRobot:
    def __init__(self, urdf_path, joint_names, gravity):
        self.urdf = Urdf(urdf_path)
        # mimic=False: a <mimic> joint stays an independent coordinate (schema).
        self.model = pin.buildModelFromUrdf(urdf_path, mimic=False)
        self.model.gravity = pin.Motion(np.array(gravity, dtype=float), np.zeros(3))
        self.data = self.model.createData()
        m = self.model
        moving = [j.name for j in self.urdf.moving_joints]
        if sorted(moving) != sorted(joint_names):
            raise SystemExit(
                "joint_names of the input differ from the URDF's non-fixed joints:\n  input: %r\n  urdf:  %r"
                % (joint_names, moving)
            )
        if m.nv != len(joint_names) or m.njoints - 1 != len(joint_names):
            raise SystemExit(
                "Pinocchio model has nv=%d, njoints-1=%d but the URDF has %d non-fixed joints "
                "(mimic handling?)" % (m.nv, m.njoints - 1, len(joint_names))
            )
        self.n = len(joint_names)
        self.joint_names = list(joint_names)
        self.jid = [m.getJointId(nm) for nm in joint_names]
        self.iq = [m.joints[i].idx_q for i in self.jid]
        self.nqj = [m.joints[i].nq for i in self.jid]
        self.iv = np.array([m.joints[i].idx_v for i in self.jid], dtype=int)
        for nm, i, k in zip(joint_names, self.jid, self.nqj):
            if m.joints[i].nv != 1 or k not in (1, 2):
                raise SystemExit("joint %s: unexpected nq=%d nv=%d" % (nm, k, m.joints[i].nv))
        # Link frames (BODY frames; the root link is attached to the universe).
        self.link_fid = {}
        for ln in self.urdf.link_names:
            if not m.existFrame(ln, pin.BODY):
                raise SystemExit("no BODY frame for link %s in the Pinocchio model" % ln)
            self.link_fid[ln] = m.getFrameId(ln, pin.BODY)
        root_fid = self.link_fid[self.urdf.root_link]
        if m.frames[root_fid].parentJoint != 0 or not m.frames[root_fid].placement.isIdentity():
            raise SystemExit("root link frame is not the world frame")

    # document coordinates (plain angles, document order) <-> Pinocchio vectors
    def q_pin(self, q):
        out = np.zeros(self.model.nq)
        for x, i, k in zip(q, self.iq, self.nqj):
            if k == 1:
                out[i] = x
            else:  # continuous joint: (cos, sin)
                out[i] = np.cos(x)
                out[i + 1] = np.sin(x)
        return out

    def v_pin(self, v):
        out = np.zeros(self.model.nv)
        out[self.iv] = v
        return out

    def v_doc(self, v):
        return np.asarray(v)[self.iv]

    def mat_doc(self, A):
        return np.asarray(A)[np.ix_(self.iv, self.iv)]

    def cols_doc(self, J):
        return np.asarray(J)[:, self.iv]

    # quantities, in document order
    def M(self, q):
        pin.crba(self.model, self.data, self.q_pin(q))
        Mp = np.triu(self.data.M) + np.triu(self.data.M, 1).T  # crba fills the upper triangle
        return self.mat_doc(Mp)

    def C(self, q, qd):
        return self.mat_doc(pin.computeCoriolisMatrix(self.model, self.data, self.q_pin(q), self.v_pin(qd)))

    def G(self, q):
        return self.v_doc(pin.computeGeneralizedGravity(self.model, self.data, self.q_pin(q)))

    def rnea(self, q, qd, qdd):
        return self.v_doc(pin.rnea(self.model, self.data, self.q_pin(q), self.v_pin(qd), self.v_pin(qdd)))

    def aba(self, q, qd, tau):
        return self.v_doc(pin.aba(self.model, self.data, self.q_pin(q), self.v_pin(qd), self.v_pin(tau)))

    def kinetic_energy(self, q, qd):
        return float(pin.computeKineticEnergy(self.model, self.data, self.q_pin(q), self.v_pin(qd)))

    def kinematics(self, q, ee_links):
        m, d = self.model, self.data
        qp = self.q_pin(q)
        pin.forwardKinematics(m, d, qp)
        pin.updateFramePlacements(m, d)
        pin.computeJointJacobians(m, d, qp)
        links = {ln: d.oMf[fid].copy() for ln, fid in self.link_fid.items()}
        joints = {nm: d.oMi[i].copy() for nm, i in zip(self.joint_names, self.jid)}
        jac = {}
        for ln in ee_links:
            fid = self.link_fid[ln]
            jw = pin.getFrameJacobian(m, d, fid, pin.WORLD)
            jl = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            jac[ln] = (self.cols_doc(jw), self.cols_doc(jl))
        return links, joints, jac


def pose_json(T):
    return {"translation": [float(x) for x in T.translation], "rotation": T.rotation.tolist()}


def skew(p):
    return np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])


def compute_sample(rob, s, ee_links):
    q, qd, qdd, tau = (np.array(s[k], dtype=float) for k in ("q", "qd", "qdd", "tau"))
    for k, v in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        if v.shape != (rob.n,):
            raise SystemExit("sample field %s has shape %s, expected (%d,)" % (k, v.shape, rob.n))
    links, joints, jac = rob.kinematics(q, ee_links)
    out = {"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau": tau.tolist()}
    out["link_poses"] = {ln: pose_json(T) for ln, T in links.items()}
    out["joint_poses"] = {nm: pose_json(T) for nm, T in joints.items()}
    out["jacobians"] = {ln: {"world": jw.tolist(), "local_world_aligned": jl.tolist()} for ln, (jw, jl) in jac.items()}
    out["M"] = rob.M(q).tolist()
    out["C"] = rob.C(q, qd).tolist()
    out["G"] = rob.G(q).tolist()
    out["tau_rnea"] = rob.rnea(q, qd, qdd).tolist()
    out["qdd_aba"] = rob.aba(q, qd, tau).tolist()
    out["kinetic_energy"] = rob.kinetic_energy(q, qd)
    return out


# ---------------------------------------------------------------- verification
def christoffel_fd(rob, q, qd, h, order=2):
    """C from finite differences of M (document coordinates): central
    differences (order 2) or the 5-point stencil (order 4)."""
    n = rob.n
    dM = np.zeros((n, n, n))  # dM[k] = dM/dq_k
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        if order == 2:
            dM[k] = (rob.M(q + e) - rob.M(q - e)) / (2 * h)
        else:
            dM[k] = (8 * (rob.M(q + e) - rob.M(q - e)) - (rob.M(q + 2 * e) - rob.M(q - 2 * e))) / (12 * h)
    # Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)
    G = 0.5 * (np.einsum("kij->ijk", dM) + np.einsum("jik->ijk", dM) - np.einsum("ijk->ijk", dM))
    return G @ qd, dM


def c_from_rnea_derivatives(rob, q, qd):
    """C = 1/2 d rnea(q, qd, 0)/d qd (exact for the Christoffel form)."""
    m, d = rob.model, rob.data
    pin.computeRNEADerivatives(m, d, rob.q_pin(q), rob.v_pin(qd), np.zeros(m.nv))
    return 0.5 * rob.mat_doc(d.dtau_dv)


def verify(rob, doc_in, ref, h):
    worst = {}

    def upd(key, err, scale=1.0):
        worst[key] = max(worst.get(key, 0.0), float(err) / scale)

    for s_in, s in zip(doc_in["samples"], ref["samples"]):
        q, qd, qdd, tau = (np.array(s_in[k], dtype=float) for k in ("q", "qd", "qdd", "tau"))
        C = np.array(s["C"])
        M = np.array(s["M"])
        Gv = np.array(s["G"])
        Cfd, dM = christoffel_fd(rob, q, qd, h)
        cs = max(1.0, np.abs(C).max())
        Cfd4, _ = christoffel_fd(rob, q, qd, 1e-3, order=4)
        upd("C vs Christoffel(central FD of M) abs", np.abs(C - Cfd).max())
        upd("C vs Christoffel(central FD of M) rel", np.abs(C - Cfd).max(), cs)
        upd("C vs Christoffel(5-pt FD h=1e-3) abs", np.abs(C - Cfd4).max())
        upd("C vs Christoffel(5-pt FD h=1e-3) rel", np.abs(C - Cfd4).max(), cs)
        upd("C vs 1/2 drnea/dqd (analytic)", np.abs(C - c_from_rnea_derivatives(rob, q, qd)).max(), cs)
        # dM/dt - 2C skew-symmetric
        Mdot = np.einsum("kij,k->ij", dM, qd)
        N = Mdot - 2 * C
        upd("Mdot-2C skew (FD)", np.abs(N + N.T).max(), cs)
        # C qd + G = rnea(q, qd, 0)
        upd("C qd + G - rnea(q,qd,0)", np.abs(C @ qd + Gv - rob.rnea(q, qd, np.zeros(rob.n))).max())
        # tau_rnea = M qdd + C qd + G
        upd("tau_rnea - (M qdd + C qd + G)", np.abs(np.array(s["tau_rnea"]) - (M @ qdd + C @ qd + Gv)).max())
        # qdd_aba = M^-1 (tau - C qd - G)
        upd("qdd_aba - M^-1(tau - C qd - G)",
            np.abs(np.array(s["qdd_aba"]) - np.linalg.solve(M, tau - C @ qd - Gv)).max(),
            max(1.0, np.abs(s["qdd_aba"]).max()))
        upd("M min eigenvalue <= 0", 1.0 if np.linalg.eigvalsh(M).min() <= 0 else 0.0)
        upd("KE - 1/2 qd'M qd", abs(s["kinetic_energy"] - 0.5 * qd @ M @ qd))
        # G = dV/dq by finite differences of the potential energy
        Gfd = np.zeros(rob.n)
        for k in range(rob.n):
            e = np.zeros(rob.n)
            e[k] = h
            vp = pin.computePotentialEnergy(rob.model, rob.data, rob.q_pin(q + e))
            vm = pin.computePotentialEnergy(rob.model, rob.data, rob.q_pin(q - e))
            Gfd[k] = (vp - vm) / (2 * h)
        upd("G vs FD of potential energy", np.abs(Gv - Gfd).max())
        # Jacobians: world vs local_world_aligned relation, and J_lwa[0:3] = dp/dq (FD)
        for ln, J in s["jacobians"].items():
            jw = np.array(J["world"])
            jl = np.array(J["local_world_aligned"])
            p = np.array(s["link_poses"][ln]["translation"])
            upd("J_world - (J_lwa with p x)", np.abs(jw[:3] - (jl[:3] + skew(p) @ jl[3:])).max())
            upd("J_world ang - J_lwa ang", np.abs(jw[3:] - jl[3:]).max())
            Jp = np.zeros((3, rob.n))
            fid = rob.link_fid[ln]
            for k in range(rob.n):
                e = np.zeros(rob.n)
                e[k] = h
                pin.framesForwardKinematics(rob.model, rob.data, rob.q_pin(q + e))
                pp = rob.data.oMf[fid].translation.copy()
                pin.framesForwardKinematics(rob.model, rob.data, rob.q_pin(q - e))
                pm = rob.data.oMf[fid].translation.copy()
                Jp[:, k] = (pp - pm) / (2 * h)
            upd("J_lwa linear vs FD dp/dq", np.abs(jl[:3] - Jp).max())
        # joint pose == child link pose (URDF convention)
        for j in rob.urdf.moving_joints:
            a = s["joint_poses"][j.name]
            b = s["link_poses"][j.child]
            upd("joint pose - child link pose",
                max(np.abs(np.array(a["translation"]) - b["translation"]).max(),
                    np.abs(np.array(a["rotation"]) - b["rotation"]).max()))
    bounds = {  # FD-based checks get a loose bound, exact identities a tight one
        "C vs Christoffel(central FD of M) rel": 1e-7,
        "C vs Christoffel(5-pt FD h=1e-3) rel": 1e-9,
        "C vs Christoffel(5-pt FD h=1e-3) abs": float("inf"),
        "Mdot-2C skew (FD)": 1e-7,
        "G vs FD of potential energy": 1e-6,
        "J_lwa linear vs FD dp/dq": 1e-8,
        "M min eigenvalue <= 0": 0.5,
        "C vs Christoffel(central FD of M) abs": float("inf"),
    }
    ok = True
    print("verify (%s, h=%g, %d samples): worst over samples" % (ref["robot"], h, len(ref["samples"])))
    for k, v in worst.items():
        b = bounds.get(k, 1e-10)
        flag = "ok" if v <= b else "FAIL"
        ok &= v <= b
        print("  %-42s %.3e  (bound %.0e) %s" % (k, v, b, flag))
    return ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--verify", action="store_true", help="self-check the reference (finite differences etc.)")
    ap.add_argument("--fd-step", type=float, default=1e-5, help="finite-difference step for --verify")
    a = ap.parse_args(argv)

    with open(a.inputs) as f:
        doc_in = json.load(f)
    if doc_in.get("schema_version") != 1:
        raise SystemExit("input schema_version is %r, expected 1" % doc_in.get("schema_version"))
    gravity = doc_in.get("gravity", [0.0, 0.0, -9.81])
    joint_names = doc_in["joint_names"]
    rob = PinRobot(a.urdf, joint_names, gravity)
    ee_links = doc_in.get("ee_links") or list(rob.urdf.leaf_links)
    for ln in ee_links:
        if ln not in rob.link_fid:
            raise SystemExit("ee link %s is not a link of the URDF" % ln)

    with open(a.urdf, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    out_dir = os.path.dirname(os.path.abspath(a.out))
    ref = {
        "schema_version": 1,
        "robot": doc_in.get("robot", os.path.splitext(os.path.basename(a.urdf))[0]),
        "gravity": [float(g) for g in gravity],
        "base": "fixed",
        "urdf": os.path.relpath(os.path.abspath(a.urdf), out_dir),
        "urdf_sha256": sha,
        "root_link": rob.urdf.root_link,
        "joint_names": list(joint_names),
        "joint_types": [{j.name: j.type for j in rob.urdf.moving_joints}[nm] for nm in joint_names],
        "link_names": list(rob.urdf.link_names),
        "ee_links": list(ee_links),
        "n_samples": len(doc_in["samples"]),
        "generator": {
            "program": "tools/conformance/pinocchio_ref.py",
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
            "inputs": os.path.basename(a.inputs),
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "notes": "buildModelFromUrdf(mimic=False); C = computeCoriolisMatrix; M = crba symmetrised; "
                     "jacobians = getFrameJacobian(WORLD / LOCAL_WORLD_ALIGNED) of BODY frames",
        },
        "samples": [compute_sample(rob, s, ee_links) for s in doc_in["samples"]],
    }
    os.makedirs(out_dir, exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(ref, f, allow_nan=False)
        f.write("\n")
    print("%s: nv=%d, %d samples -> %s" % (ref["robot"], rob.n, len(ref["samples"]), a.out))
    if a.verify and not verify(rob, doc_in, ref, a.fd_step):
        sys.exit(1)


if __name__ == "__main__":
    main()
