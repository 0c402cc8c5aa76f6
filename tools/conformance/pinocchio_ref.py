#!/usr/bin/env python3
"""Compute a dynamics-schema reference document (version 1, or 2) with Pinocchio.

    pinocchio_ref.py --urdf R.urdf --inputs IN.json --out REF.json [--verify]

Every output field of the schema is computed with Pinocchio (`pip install pin
numpy`). The document answers in the input's schema version; version 2's
`"mimic": "coupled"` (tools/conformance/schema-v2.md) selects the coupled model
below. Conventions handled here:

* fixed base: the URDF is loaded without a root joint, the root link is the
  world (Pinocchio's universe);
* `<mimic>`, independent (schema 1, the default): the model is built with
  mimic=False, so a mimic joint is an independent coordinate; nv is checked
  against the number of non-fixed joints;
* `<mimic>`, coupled (schema 2): the model is built with mimic=True, so a mimic
  joint (nv = 0 in Pinocchio) follows its leader, q_j = m q_p + o; chains are
  resolved to the degree of freedom at their end. Pinocchio 4.1's URDF parser
  refuses a mimic joint met before its leader in its depth-first joint order
  (talos_full_v2, romeo: "The parent joint of the mimic joint is not in the
  kinematic tree"); then the mimic=False model is rebuilt with siblings
  reordered so that every leader comes first, and each mimic joint is made one
  with pin.transformJointIntoMimic (the same Pinocchio mimic joint). Pinocchio
  4.1's aba and computeKineticEnergy refuse mimic joints, so in coupled mode
  qdd_aba = solve(M, tau - rnea(q, qd, 0)) and kinetic_energy = 1/2 qd' M qd,
  from Pinocchio's own crba (symmetrised) and rnea (schema-v2.md);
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
the worst discrepancies and exits 1 if one exceeds its bound. In coupled mode
the analytic RNEA derivatives and the potential energy (which Pinocchio 4.1
refuses for mimic joints) come from the independent model through the map
q_full = Gamma q + o, and every output is also checked against that model
(M = Gamma' M_full Gamma, C, G, tau_rnea, Jacobians, poses, and KE from
computeKineticEnergy); the qdd_aba and KE identities hold by construction there.

Exit status 3 when the URDF cannot be modelled (Pinocchio or the URDF reader
refuses it, or a coupled <mimic> is invalid): the reason is on stderr,
prefixed "pinocchio refused: ".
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

REFUSED = 3  # exit status: the URDF cannot be modelled


class Refused(Exception):
    """The URDF cannot be modelled (by Pinocchio, or as schema-v2.md wants)."""


def mimic_tags(path):
    """<mimic> of every joint: name -> (leader, multiplier, offset), URDF defaults 1 and 0."""
    import xml.etree.ElementTree as ET

    tags = {}
    for j in ET.parse(path).getroot().findall("joint"):
        m = j.find("mimic")
        if m is not None:
            tags[j.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0")))
    return tags


def resolve_mimics(urdf, tags):
    """Coupled mode: every non-fixed joint with a <mimic> -> (dof, multiplier, offset), chains
    resolved (q_j = m_j (m_p q_r + o_p) + o_j). A leader that does not exist, is fixed, or a loop
    is an error (schema-v2.md). A <mimic> on a fixed joint is ignored (the joint does not move)."""
    types = {j.name: j.type for j in urdf.joints}
    moving = [j.name for j in urdf.moving_joints]
    out = {}
    for name in moving:
        if name not in tags:
            continue
        mult, off, cur, seen = 1.0, 0.0, name, [name]
        while cur in tags and types.get(cur) != "fixed":
            leader, m, o = tags[cur]
            if leader not in types:
                raise Refused("mimic joint %s: its leader %r is not a joint of the URDF" % (cur, leader))
            if types[leader] == "fixed":
                raise Refused("mimic joint %s: its leader %s is a fixed joint" % (cur, leader))
            if leader in seen:
                raise Refused("mimic joints form a loop: %s" % " -> ".join(seen + [leader]))
            # q_name = mult q_cur + off and q_cur = m q_leader + o
            mult, off = mult * m, mult * o + off
            seen.append(leader)
            cur = leader
        out[name] = (cur, mult, off)
    return out


def reorder_leaders_first(m0, pairs):
    """m0 (a mimic-free model) rebuilt with the same joints, inertias and frames, the children
    of each joint visited so that every leader precedes its followers in the depth-first joint
    order (Pinocchio 4.1's mimic joints need index_mimicked < index_mimicking). `pairs`:
    (leader id, follower id) in m0."""
    n = m0.njoints
    children = {i: [] for i in range(n)}
    for i in range(1, n):
        children[m0.parents[i]].append(i)

    def to_root(i):
        out = [i]
        while i:
            i = m0.parents[i]
            out.append(i)
        return out

    before = {}  # joint -> {(a, b)}: its child a (with the leader) before its child b
    for lead, fol in pairs:
        pl, pf = to_root(lead), to_root(fol)
        if lead in pf:
            continue  # an ancestor comes first anyway
        if fol in pl:
            raise Refused("mimic joint %s is an ancestor of its leader %s" % (m0.names[fol], m0.names[lead]))
        k = next(k for k, x in enumerate(pl) if x in set(pf))
        lca = pl[k]
        before.setdefault(lca, set()).add((pl[k - 1], pf[pf.index(lca) - 1]))
    order = []

    def visit(i):
        rest, cons = list(children[i]), before.get(i, set())
        while rest:
            free = [c for c in rest if not any(b == c and a in rest for a, b in cons)]
            if not free:
                raise Refused("no joint order puts every mimic leader first below %s" % m0.names[i])
            rest.remove(free[0])
            order.append(free[0])
            visit(free[0])

    visit(0)
    new = pin.Model()
    new.name = m0.name
    ids = {0: 0}
    for i in order:
        ids[i] = new.addJoint(ids[m0.parents[i]], m0.joints[i], m0.jointPlacements[i], m0.names[i])
        new.inertias[ids[i]] = m0.inertias[i]  # bodies of fixed-joint children already lumped in
    for f in list(m0.frames)[1:]:  # same order: frame ids (and parentFrame) unchanged
        new.addFrame(pin.Frame(f.name, ids[f.parentJoint], f.parentFrame, f.placement, f.type, f.inertia), False)
    return new


def build_coupled(urdf_path, resolved):
    """Pinocchio's mimic model of `resolved` (see resolve_mimics) and how it was built."""
    def matches(m):
        got = {}
        for lead, fol in zip(m.mimicked_joints, m.mimicking_joints):
            e = m.joints[fol].extract()
            got[m.names[fol]] = (m.names[lead], e.scaling, e.offset)
        return set(got) == set(resolved) and all(
            got[k][0] == v[0] and abs(got[k][1] - v[1]) <= 1e-15 and abs(got[k][2] - v[2]) <= 1e-15
            for k, v in resolved.items()
        )

    try:
        m = pin.buildModelFromUrdf(urdf_path, mimic=True)
        if matches(m):
            return m, "buildModelFromUrdf(mimic=True)"
        why = "its mimic joints differ from the URDF's resolved <mimic> tags"
    except Exception as e:  # noqa: BLE001 - Pinocchio raises ValueError/RuntimeError
        why = str(e)
    try:
        m0 = pin.buildModelFromUrdf(urdf_path, mimic=False)
        m = reorder_leaders_first(m0, [(m0.getJointId(d), m0.getJointId(f)) for f, (d, _, _) in resolved.items()])
        for fol, (lead, mult, off) in resolved.items():
            m = pin.transformJointIntoMimic(m, m.getJointId(lead), m.getJointId(fol), mult, off)
    except Refused:
        raise
    except Exception as e:  # noqa: BLE001
        raise Refused("buildModelFromUrdf(mimic=True): %s; transformJointIntoMimic: %s" % (why, e))
    if not matches(m):
        raise Refused("the rebuilt mimic model does not match the URDF's <mimic> tags")
    return m, ("buildModelFromUrdf(mimic=False), siblings reordered leaders first, transformJointIntoMimic "
               "(buildModelFromUrdf(mimic=True) refused: %s)" % why)


class PinRobot:
    def __init__(self, urdf_path, joint_names, gravity, mimic="independent"):
        try:
            self.urdf = Urdf(urdf_path)
        except Exception as e:  # noqa: BLE001 - XML error, missing element, unsupported joint type
            raise Refused("urdfinfo: %s" % e)
        self.coupled = mimic == "coupled"
        self.mimics = {}  # coupled: mimic joint -> (dof, multiplier, offset)
        try:
            if self.coupled:
                self.mimics = resolve_mimics(self.urdf, mimic_tags(urdf_path))
                self.model, self.how = build_coupled(urdf_path, self.mimics)
            else:
                # mimic=False: a <mimic> joint stays an independent coordinate (schema 1).
                self.model = pin.buildModelFromUrdf(urdf_path, mimic=False)
                self.how = "buildModelFromUrdf(mimic=False)"
        except Refused:
            raise
        except Exception as e:  # noqa: BLE001
            raise Refused(str(e))
        self.model.gravity = pin.Motion(np.array(gravity, dtype=float), np.zeros(3))
        self.data = self.model.createData()
        m = self.model
        moving = [j.name for j in self.urdf.moving_joints if j.name not in self.mimics]
        if sorted(moving) != sorted(joint_names):
            raise SystemExit(
                "joint_names of the input differ from the URDF's %s:\n  input: %r\n  urdf:  %r"
                % ("degrees of freedom (non-fixed joints without <mimic>)" if self.coupled
                   else "non-fixed joints", joint_names, moving)
            )
        n_moving = len(self.urdf.moving_joints)
        if m.nv != len(joint_names) or m.njoints - 1 != n_moving:
            raise SystemExit(
                "Pinocchio model has nv=%d, njoints-1=%d but the URDF has %d degrees of freedom and %d "
                "non-fixed joints (mimic handling?)" % (m.nv, m.njoints - 1, len(joint_names), n_moving)
            )
        self.n = len(joint_names)
        self.joint_names = list(joint_names)
        # joint poses: every non-fixed joint (oMi), the degrees of freedom then the mimic joints
        pose_names = list(joint_names) + [j.name for j in self.urdf.moving_joints if j.name in self.mimics]
        self.pose_jid = {nm: m.getJointId(nm) for nm in pose_names}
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
        # coupled: the independent model and q_full = Gamma q + o (C, and the --verify checks)
        self.cp = Coupling(self, urdf_path, gravity) if self.coupled else None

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
        if self.coupled:
            # Pinocchio 4.1's computeCoriolisMatrix does not refuse mimic joints, but its result
            # breaks C qd + G = rnea(q, qd, 0) (pr2, baxter, panda): the schema's definition
            # C = Gamma' C_full(q_full, Gamma qd) Gamma from the independent model instead
            cp = self.cp
            return cp.sandwich(cp.full.C(cp.q(q), cp.v(qd)))
        return self.mat_doc(pin.computeCoriolisMatrix(self.model, self.data, self.q_pin(q), self.v_pin(qd)))

    def G(self, q):
        return self.v_doc(pin.computeGeneralizedGravity(self.model, self.data, self.q_pin(q)))

    def rnea(self, q, qd, qdd):
        return self.v_doc(pin.rnea(self.model, self.data, self.q_pin(q), self.v_pin(qd), self.v_pin(qdd)))

    def aba(self, q, qd, tau):
        if self.coupled:
            # Pinocchio 4.1's aba refuses mimic joints: M qdd = tau - rnea(q, qd, 0) (schema-v2.md)
            return np.linalg.solve(self.M(q), np.asarray(tau) - self.rnea(q, qd, np.zeros(self.n)))
        return self.v_doc(pin.aba(self.model, self.data, self.q_pin(q), self.v_pin(qd), self.v_pin(tau)))

    def kinetic_energy(self, q, qd):
        if self.coupled:
            # Pinocchio 4.1's computeKineticEnergy refuses mimic joints: 1/2 qd' M qd (schema-v2.md)
            qd = np.asarray(qd)
            return float(0.5 * qd @ self.M(q) @ qd)
        return float(pin.computeKineticEnergy(self.model, self.data, self.q_pin(q), self.v_pin(qd)))

    def kinematics(self, q, ee_links):
        m, d = self.model, self.data
        qp = self.q_pin(q)
        pin.forwardKinematics(m, d, qp)
        pin.updateFramePlacements(m, d)
        links = {ln: d.oMf[fid].copy() for ln, fid in self.link_fid.items()}
        joints = {nm: d.oMi[i].copy() for nm, i in self.pose_jid.items()}
        jac = {}
        if m.nv == 0:  # computeJointJacobians crashes (segfault, pin 4.1) without a degree of freedom
            return links, joints, {ln: (np.zeros((6, 0)), np.zeros((6, 0))) for ln in ee_links}
        pin.computeJointJacobians(m, d, qp)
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


def compute_sample(rob, s, ee_links, aba=True):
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
    try:
        if aba:
            out["qdd_aba"] = rob.aba(q, qd, tau).tolist()
    except np.linalg.LinAlgError as e:  # coupled mode's solve
        raise Refused("M(q) is singular (%s): qdd_aba is undefined" % e)
    out["kinetic_energy"] = rob.kinetic_energy(q, qd)
    bad = [k for k, v in out.items() if not np.all(np.isfinite(np.asarray(
        [x for T in v.values() for part in T.values() for x in np.ravel(part)] if isinstance(v, dict) else v,
        dtype=float)))]
    if bad:
        # e.g. a massless subtree: M(q) singular, aba gives NaN; the schema allows finite numbers only
        raise Refused("%s not finite (M(q) singular: a massless subtree?)" % ", ".join(bad))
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


class Coupling:
    """Coupled mode: the independent (mimic=False) model of the same URDF and the map
    q_full = Gamma q + o of schema-v2.md, to check the mimic model against its definition and
    to stand in for the algorithms Pinocchio 4.1 refuses with mimic joints."""

    def __init__(self, rob, urdf_path, gravity):
        self.full = PinRobot(urdf_path, [j.name for j in rob.urdf.moving_joints], gravity)
        col = {nm: k for k, nm in enumerate(rob.joint_names)}
        self.Gam = np.zeros((self.full.n, rob.n))
        self.off = np.zeros(self.full.n)
        for i, nm in enumerate(self.full.joint_names):
            dof, mult, off = rob.mimics.get(nm, (nm, 1.0, 0.0))
            self.Gam[i, col[dof]] = mult
            self.off[i] = off

    def q(self, q):
        return self.Gam @ q + self.off

    def v(self, v):
        return self.Gam @ v

    def sandwich(self, A):
        return self.Gam.T @ A @ self.Gam


def potential_energy(rob, q, cp):
    if cp is None:
        return pin.computePotentialEnergy(rob.model, rob.data, rob.q_pin(q))
    # Pinocchio 4.1 refuses mimic joints here: the independent model at q_full
    return pin.computePotentialEnergy(cp.full.model, cp.full.data, cp.full.q_pin(cp.q(q)))


def verify(rob, doc_in, ref, h, cp=None):
    worst = {}

    def upd(key, err, scale=1.0):
        worst[key] = max(worst.get(key, 0.0), float(err) / scale)

    def rel(a, b):  # max |a - b| / max(1, max |b|)
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return np.abs(a - b).max() / max(1.0, np.abs(b).max()) if b.size else 0.0

    tautology = " (by construction)" if cp else ""
    if rob.n == 0:
        print("verify (%s): nothing to check, no degree of freedom" % ref["robot"])
        return True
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
        if cp is None:
            upd("C vs 1/2 drnea/dqd (analytic)", np.abs(C - c_from_rnea_derivatives(rob, q, qd)).max(), cs)
        else:
            # computeRNEADerivatives refuses mimic joints: 1/2 Gamma' d rnea_full/d v Gamma
            Ca = cp.sandwich(c_from_rnea_derivatives(cp.full, cp.q(q), cp.v(qd)))
            upd("C vs 1/2 G'drnea_full/dv G (analytic)", np.abs(C - Ca).max(), cs)
            qf, vf = cp.q(q), cp.v(qd)
            f = cp.full
            upd("M vs G' M_full G", rel(M, cp.sandwich(f.M(qf))))
            upd("C - G' C_full(q_full, G qd) G (by construction)", rel(C, cp.sandwich(f.C(qf, vf))))
            Cm = rob.mat_doc(pin.computeCoriolisMatrix(rob.model, rob.data, rob.q_pin(q), rob.v_pin(qd)))
            upd("computeCoriolisMatrix(mimic model) - C (not used)", rel(Cm, C))
            upd("G vs G' G_full", rel(Gv, cp.Gam.T @ f.G(qf)))
            upd("tau_rnea vs G' rnea_full", rel(s["tau_rnea"], cp.Gam.T @ f.rnea(qf, vf, cp.v(qdd))))
            upd("qdd_aba vs full model",
                rel(s["qdd_aba"], np.linalg.solve(cp.sandwich(f.M(qf)), tau - cp.Gam.T @ f.rnea(qf, vf, 0 * vf))))
            upd("KE vs computeKineticEnergy(full)", rel(s["kinetic_energy"], f.kinetic_energy(qf, vf)))
            links, joints, jac = f.kinematics(qf, list(s["jacobians"]))
            for ln, T in links.items():
                upd("link poses vs full model", max(rel(s["link_poses"][ln]["translation"], T.translation),
                                                    rel(s["link_poses"][ln]["rotation"], T.rotation)))
            for nm, T in joints.items():
                upd("joint poses vs full model", max(rel(s["joint_poses"][nm]["translation"], T.translation),
                                                     rel(s["joint_poses"][nm]["rotation"], T.rotation)))
            for ln, (jw, jl) in jac.items():
                upd("J vs J_full G", max(rel(s["jacobians"][ln]["world"], jw @ cp.Gam),
                                         rel(s["jacobians"][ln]["local_world_aligned"], jl @ cp.Gam)))
        # dM/dt - 2C skew-symmetric
        Mdot = np.einsum("kij,k->ij", dM, qd)
        N = Mdot - 2 * C
        upd("Mdot-2C skew (FD)", np.abs(N + N.T).max(), cs)
        # C qd + G = rnea(q, qd, 0)
        upd("C qd + G - rnea(q,qd,0)", np.abs(C @ qd + Gv - rob.rnea(q, qd, np.zeros(rob.n))).max())
        # tau_rnea = M qdd + C qd + G
        upd("tau_rnea - (M qdd + C qd + G)", np.abs(np.array(s["tau_rnea"]) - (M @ qdd + C @ qd + Gv)).max())
        # qdd_aba = M^-1 (tau - C qd - G)
        upd("qdd_aba - M^-1(tau - C qd - G)" + tautology,
            np.abs(np.array(s["qdd_aba"]) - np.linalg.solve(M, tau - C @ qd - Gv)).max(),
            max(1.0, np.abs(s["qdd_aba"]).max()))
        upd("M min eigenvalue <= 0", 1.0 if np.linalg.eigvalsh(M).min() <= 0 else 0.0)
        upd("KE - 1/2 qd'M qd" + tautology, abs(s["kinetic_energy"] - 0.5 * qd @ M @ qd))
        # G = dV/dq by finite differences of the potential energy
        Gfd = np.zeros(rob.n)
        for k in range(rob.n):
            e = np.zeros(rob.n)
            e[k] = h
            vp = potential_energy(rob, q + e, cp)
            vm = potential_energy(rob, q - e, cp)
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
        "computeCoriolisMatrix(mimic model) - C (not used)": float("inf"),  # reported only
    }
    ok = True
    print("verify (%s, %s, h=%g, %d samples): worst over samples"
          % (ref["robot"], "coupled" if cp else "independent", h, len(ref["samples"])))
    for k, v in worst.items():
        b = bounds.get(k, 1e-10)
        flag = "ok" if v <= b else "FAIL"
        ok &= v <= b
        print("  %-50s %.3e  (bound %.0e) %s" % (k, v, b, flag))
    return ok


def notes(rob):
    if not rob.coupled:
        return ("buildModelFromUrdf(mimic=False); C = computeCoriolisMatrix; M = crba symmetrised; "
                "jacobians = getFrameJacobian(WORLD / LOCAL_WORLD_ALIGNED) of BODY frames")
    return (rob.how + "; M = crba symmetrised; G, tau_rnea, jacobians (WORLD / LOCAL_WORLD_ALIGNED of BODY "
            "frames), poses: the mimic model; C = Gamma' C_full(q_full, Gamma qd) Gamma with C_full = "
            "computeCoriolisMatrix of the mimic=False model (the mimic model's computeCoriolisMatrix breaks "
            "C qd + G = rnea(q, qd, 0) in Pinocchio 4.1); qdd_aba = solve(M, tau - rnea(q, qd, 0)) and "
            "kinetic_energy = 1/2 qd' M qd (Pinocchio 4.1's aba and computeKineticEnergy refuse mimic joints)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--verify", action="store_true", help="self-check the reference (finite differences etc.)")
    ap.add_argument("--fd-step", type=float, default=1e-5, help="finite-difference step for --verify")
    ap.add_argument("--no-aba", action="store_true",
                    help="leave qdd_aba out (M(q) singular, e.g. a massless subtree: it is undefined)")
    a = ap.parse_args(argv)
    if a.verify and a.no_aba:
        raise SystemExit("--verify needs qdd_aba: not with --no-aba")

    with open(a.inputs) as f:
        doc_in = json.load(f)
    version = doc_in.get("schema_version")
    if version not in (1, 2):
        raise SystemExit("input schema_version is %r, expected 1 or 2" % version)
    # schema 1 has no "mimic" (an extra field would be ignored): independent
    mimic = doc_in.get("mimic", "independent") if version == 2 else "independent"
    if mimic not in ("independent", "coupled"):
        raise SystemExit("input mimic is %r, expected \"independent\" or \"coupled\"" % mimic)
    gravity = doc_in.get("gravity", [0.0, 0.0, -9.81])
    joint_names = doc_in["joint_names"]
    try:
        rob = PinRobot(a.urdf, joint_names, gravity, mimic)
    except Refused as e:
        sys.stderr.write("pinocchio refused: %s\n" % e)
        sys.exit(REFUSED)
    ee_links = doc_in.get("ee_links") or list(rob.urdf.leaf_links)
    for ln in ee_links:
        if ln not in rob.link_fid:
            raise SystemExit("ee link %s is not a link of the URDF" % ln)

    with open(a.urdf, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    out_dir = os.path.dirname(os.path.abspath(a.out))
    ref = {
        "schema_version": version,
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
            "notes": notes(rob),
        },
        "samples": [],
    }
    try:
        for k, s in enumerate(doc_in["samples"]):
            ref["samples"].append(compute_sample(rob, s, ee_links, aba=not a.no_aba))
    except Refused as e:
        sys.stderr.write("pinocchio refused: sample %d: %s\n" % (k, e))
        sys.exit(REFUSED)
    if version == 2:
        # schema 2: "mimic" after the version; in coupled mode the resolved mimic joints too
        head = [("schema_version", 2), ("mimic", mimic)]
        if rob.coupled:
            head.append(("mimic_joints", {nm: {"mimics": d, "multiplier": m, "offset": o}
                                          for nm, (d, m, o) in rob.mimics.items()}))
        ref = dict(head + [kv for kv in ref.items() if kv[0] != "schema_version"])
    os.makedirs(out_dir, exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(ref, f, allow_nan=False)
        f.write("\n")
    print("%s: nv=%d%s, %d samples -> %s" % (
        ref["robot"], rob.n, ", %d mimic joints (coupled; %s)" % (len(rob.mimics), rob.how) if rob.coupled else "",
        len(ref["samples"]), a.out))
    if a.verify and not verify(rob, doc_in, ref, a.fd_step, rob.cp):
        sys.exit(1)


if __name__ == "__main__":
    main()
