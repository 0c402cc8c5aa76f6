#!/usr/bin/env python3
"""Compare a candidate dynamics document against a reference (schema version 1 or 2).

    compare.py CAND.json REF.json [--rtol 1e-8] [--atol 1e-10] [--only Q,...] [--skip Q,...] [--json FILE]

An element passes when |cand - ref| <= max(atol, rtol * |ref|). Joints, links
and end-effector links are matched by name (the candidate may use any joint
order). Each quantity below is one check over all samples; a missing field, a
wrong shape, a non-finite or non-numeric value fails it; a quantity with no
element fails too, unless the robot has no degree of freedom (then the
joint-indexed quantities, joint poses and Jacobians are empty). The structure
check (schema_version 1 or 2, mimic mode, robot, joint set, sample count)
always runs: when it fails, nothing else can be compared. The mimic mode is
version 2's "mimic" (default "independent"; version 1 is always independent,
tools/conformance/schema-v2.md) and must be the reference's.

Quantities: q qd qdd tau link_poses.translation link_poses.rotation
joint_poses.translation joint_poses.rotation jacobians.world
jacobians.local_world_aligned M C G tau_rnea qdd_aba kinetic_energy
(`link_poses`, `joint_poses`, `jacobians` select both of their parts).

Prints the worst error of each quantity and ends with `check: N passed, M failed`;
--json FILE also writes that summary machine-readably (per check: ok, elements,
out of tolerance, max |err|, max relative error, max err/tol, where; totals).
Exit status 0 when all pass, 1 otherwise (2 for a usage error). Standard library only.
"""

import argparse
import json
import math
import sys

QUANTITIES = [
    "q", "qd", "qdd", "tau",
    "link_poses.translation", "link_poses.rotation",
    "joint_poses.translation", "joint_poses.rotation",
    "jacobians.world", "jacobians.local_world_aligned",
    "M", "C", "G", "tau_rnea", "qdd_aba", "kinetic_energy",
]
VECTORS = {"q", "qd", "qdd", "tau", "G", "tau_rnea", "qdd_aba"}
MATRICES = {"M", "C"}


class Fail(Exception):
    pass


def is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


class Check:
    """Accumulates element comparisons of one quantity."""

    def __init__(self, name, rtol, atol):
        self.name, self.rtol, self.atol = name, rtol, atol
        self.n = 0
        self.bad = 0
        self.errors = []  # structural problems (first few kept)
        self.n_errors = 0
        self.worst_abs = (0.0, None)
        self.worst_rel = (0.0, None)
        self.worst_ratio = (0.0, None, None, None)  # err/tol, where, cand, ref

    def error(self, msg):
        self.n_errors += 1
        if len(self.errors) < 5:
            self.errors.append(msg)

    def elem(self, c, r, where):
        self.n += 1
        if not is_num(c) or not math.isfinite(c):
            self.bad += 1
            self.error("%s: candidate value %r is not a finite number" % (where, c))
            return
        if not is_num(r) or not math.isfinite(r):
            self.bad += 1
            self.error("%s: reference value %r is not a finite number" % (where, r))
            return
        err = abs(c - r)
        tol = max(self.atol, self.rtol * abs(r))
        if err > tol:
            self.bad += 1
        if err > self.worst_abs[0]:
            self.worst_abs = (err, where)
        rel = err / abs(r) if r != 0 else (math.inf if err > 0 else 0.0)
        if rel > self.worst_rel[0] and abs(r) > self.atol:
            self.worst_rel = (rel, where)
        ratio = err / tol
        if ratio > self.worst_ratio[0]:
            self.worst_ratio = (ratio, where, c, r)

    @property
    def ok(self):
        return self.bad == 0 and self.n_errors == 0

    def summary(self, ok):
        def num(x):  # JSON has no inf/NaN
            return x if math.isfinite(x) else None

        return {
            "name": self.name, "ok": ok, "elements": self.n, "out_of_tolerance": self.bad,
            "max_abs_err": num(self.worst_abs[0]), "max_abs_err_at": self.worst_abs[1],
            "max_rel_err": num(self.worst_rel[0]), "max_rel_err_at": self.worst_rel[1],
            "max_err_over_tol": num(self.worst_ratio[0]), "max_err_over_tol_at": self.worst_ratio[1],
            "problems": self.errors, "n_problems": self.n_errors,
        }

    def report(self):
        status = "ok  " if self.ok else "FAIL"
        line = "%s %-30s %6d elems" % (status, self.name, self.n)
        if self.n:
            line += "  max|err| %.3e" % self.worst_abs[0]
            line += "  max rel %.3e" % self.worst_rel[0] if self.worst_rel[0] != math.inf else "  max rel inf"
            line += "  max err/tol %.3g" % self.worst_ratio[0]
        if self.bad:
            line += "  (%d elements out of tolerance)" % self.bad
        out = [line]
        if self.worst_ratio[0] > 1 and self.worst_ratio[1] is not None:
            _, where, c, r = self.worst_ratio
            out.append("       worst at %s: candidate %r, reference %r" % (where, c, r))
        for e in self.errors:
            out.append("       " + e)
        if self.n_errors > len(self.errors):
            out.append("       ... %d more problems" % (self.n_errors - len(self.errors)))
        return "\n".join(out)


def get(obj, key, where):
    if not isinstance(obj, dict) or key not in obj:
        raise Fail("%s: missing field %r" % (where, key))
    return obj[key]


def cmp_vector(chk, c, r, perm, where):
    """c indexed by candidate joint order, r by reference order; perm[i] = cand index of ref joint i."""
    n = len(perm)
    if not isinstance(r, list) or len(r) != n:
        raise Fail("%s: reference has wrong shape" % where)
    if not isinstance(c, list) or len(c) != n:
        raise Fail("%s: candidate has wrong shape (expected [%d], got %s)" % (where, n, shape(c)))
    for i in range(n):
        chk.elem(c[perm[i]], r[i], "%s[%d]" % (where, i))


def cmp_matrix(chk, c, r, rows, cols, where, rowperm=None, colperm=None):
    rowperm = rowperm or list(range(rows))
    colperm = colperm or list(range(cols))
    if not (isinstance(r, list) and len(r) == rows and all(isinstance(x, list) and len(x) == cols for x in r)):
        raise Fail("%s: reference has wrong shape" % where)
    if not (isinstance(c, list) and len(c) == rows and all(isinstance(x, list) and len(x) == cols for x in c)):
        raise Fail("%s: candidate has wrong shape (expected %dx%d, got %s)" % (where, rows, cols, shape(c)))
    for i in range(rows):
        for j in range(cols):
            chk.elem(c[rowperm[i]][colperm[j]], r[i][j], "%s[%d][%d]" % (where, i, j))


def shape(x):
    if isinstance(x, list):
        inner = {shape(y) for y in x}
        return "[%d%s]" % (len(x), "" if not inner else "x" + "|".join(sorted(inner)) if inner != {"scalar"} else "")
    return "scalar" if is_num(x) else type(x).__name__


def mimic_mode(doc):
    """Version 2's "mimic" (default independent); version 1 has none (an extra field is ignored)."""
    return doc.get("mimic", "independent") if doc.get("schema_version") == 2 else "independent"


def structure(cand, ref):
    errs = []
    if cand.get("schema_version") not in (1, 2):
        errs.append("candidate schema_version is %r, expected 1 or 2" % cand.get("schema_version"))
    elif mimic_mode(cand) not in ("independent", "coupled"):
        errs.append("candidate mimic is %r, expected \"independent\" or \"coupled\"" % mimic_mode(cand))
    elif mimic_mode(cand) != mimic_mode(ref):
        errs.append("candidate mimic mode %r differs from reference %r" % (mimic_mode(cand), mimic_mode(ref)))
    if "robot" not in cand:
        errs.append("candidate has no 'robot'")
    elif cand["robot"] != ref.get("robot"):
        errs.append("robot %r differs from reference %r" % (cand["robot"], ref.get("robot")))
    cj, rj = cand.get("joint_names"), ref.get("joint_names")
    perm = None
    if not isinstance(cj, list):
        errs.append("candidate has no joint_names list")
    elif len(set(cj)) != len(cj):
        errs.append("candidate joint_names has duplicates")
    elif set(cj) != set(rj):
        errs.append("joint set differs: missing %s, extra %s"
                    % (sorted(set(rj) - set(cj)), sorted(set(cj) - set(rj))))
    else:
        idx = {nm: k for k, nm in enumerate(cj)}
        perm = [idx[nm] for nm in rj]
    if not isinstance(cand.get("samples"), list):
        errs.append("candidate has no samples list")
    elif len(cand["samples"]) != len(ref["samples"]):
        errs.append("sample count %d differs from reference %d" % (len(cand["samples"]), len(ref["samples"])))
    if "gravity" in cand and isinstance(cand["gravity"], list) and len(cand["gravity"]) == 3:
        if any(not is_num(a) or abs(a - b) > 1e-12 for a, b in zip(cand["gravity"], ref["gravity"])):
            errs.append("gravity %r differs from reference %r" % (cand["gravity"], ref["gravity"]))
    else:
        errs.append("candidate has no gravity [3]")
    return errs, perm


def run_quantity(qname, chk, cand, ref, perm):
    n = len(perm)
    for si, (cs, rs) in enumerate(zip(cand["samples"], ref["samples"])):
        w = "sample %d" % si
        try:
            if qname in VECTORS:
                cmp_vector(chk, get(cs, qname, w), get(rs, qname, w + " (reference)"), perm, "%s %s" % (w, qname))
            elif qname in MATRICES:
                cmp_matrix(chk, get(cs, qname, w), get(rs, qname, w + " (reference)"), n, n,
                           "%s %s" % (w, qname), perm, perm)
            elif qname == "kinetic_energy":
                chk.elem(get(cs, qname, w), get(rs, qname, w + " (reference)"), "%s %s" % (w, qname))
            elif qname.startswith(("link_poses.", "joint_poses.")):
                group, part = qname.split(".")
                rg = get(rs, group, w + " (reference)")
                cg = get(cs, group, w)
                if not isinstance(cg, dict):
                    raise Fail("%s: %s is not an object" % (w, group))
                for name, rp in rg.items():
                    if name not in cg:
                        chk.error("%s %s: missing %r" % (w, group, name))
                        continue
                    try:
                        cp = get(cg[name], part, "%s %s[%s]" % (w, group, name))
                        where = "%s %s[%s].%s" % (w, group, name, part)
                        if part == "translation":
                            cmp_matrix(chk, [cp], [rp[part]], 1, 3, where)
                        else:
                            cmp_matrix(chk, cp, rp[part], 3, 3, where)
                    except Fail as e:
                        chk.error(str(e))
            elif qname.startswith("jacobians."):
                part = qname.split(".")[1]
                rg = get(rs, "jacobians", w + " (reference)")
                cg = get(cs, "jacobians", w)
                if not isinstance(cg, dict):
                    raise Fail("%s: jacobians is not an object" % w)
                for name, rj in rg.items():
                    if name not in cg:
                        chk.error("%s jacobians: missing ee link %r" % (w, name))
                        continue
                    try:
                        cj = get(cg[name], part, "%s jacobians[%s]" % (w, name))
                        cmp_matrix(chk, cj, rj[part], 6, n, "%s jacobians[%s].%s" % (w, name, part),
                                   None, perm)
                    except Fail as e:
                        chk.error(str(e))
            else:
                raise AssertionError(qname)
        except Fail as e:
            chk.error(str(e))


def select(only, skip):
    def expand(spec):
        out = []
        for item in spec.replace(",", " ").split():
            hits = [q for q in QUANTITIES if q == item or q.startswith(item + ".")]
            if not hits:
                sys.stderr.write("unknown quantity %r; known: %s\n" % (item, " ".join(QUANTITIES)))
                sys.exit(2)
            out += hits
        return out

    sel = expand(" ".join(only)) if only else list(QUANTITIES)
    if skip:
        drop = set(expand(" ".join(skip)))
        sel = [q for q in sel if q not in drop]
    return sel


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("candidate")
    ap.add_argument("reference")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-10)
    ap.add_argument("--only", action="append", default=[], metavar="Q[,Q...]")
    ap.add_argument("--skip", action="append", default=[], metavar="Q[,Q...]")
    ap.add_argument("--json", metavar="FILE", help="also write the summary as JSON to FILE")
    a = ap.parse_args(argv)
    sel = select(a.only, a.skip)
    summary = {"candidate": a.candidate, "reference": a.reference, "rtol": a.rtol, "atol": a.atol, "checks": []}

    def finish(passed, failed):
        print("check: %d passed, %d failed" % (passed, failed))
        if a.json:
            summary.update(passed=passed, failed=failed)
            with open(a.json, "w") as f:
                json.dump(summary, f, indent=1, allow_nan=False)
                f.write("\n")
        return 0 if failed == 0 else 1

    def load(path):
        try:
            with open(path) as f:
                return json.load(f), None
        except (OSError, ValueError) as e:
            return None, "%s: %s" % (path, e)

    ref, err = load(a.reference)
    if err:
        sys.stderr.write("cannot read reference: %s\n" % err)
        sys.exit(2)
    cand, err = load(a.candidate)
    print("candidate %s vs reference %s (robot %s, rtol %g, atol %g)"
          % (a.candidate, a.reference, ref.get("robot"), a.rtol, a.atol))
    summary.update(robot=ref.get("robot"), schema_version=ref.get("schema_version"), mimic=mimic_mode(ref))
    passed = failed = 0
    if err or not isinstance(cand, dict):
        msg = "cannot read candidate: %s" % (err or "not a JSON object")
        print("FAIL structure: " + msg)
        summary["checks"].append({"name": "structure", "ok": False, "problems": [msg]})
        summary["compared"] = False
        return finish(0, 1 + len(sel))
    errs, perm = structure(cand, ref)
    summary["checks"].append({"name": "structure", "ok": not errs, "problems": errs})
    if errs:
        print("FAIL structure")
        for e in errs:
            print("       " + e)
        failed += 1
        if perm is None or not isinstance(cand.get("samples"), list) or len(cand["samples"]) != len(ref["samples"]):
            print("(no quantity compared)")
            summary["compared"] = False
            return finish(passed, failed + len(sel))
    else:
        print("ok   structure (%d joints, %d samples)" % (len(perm), len(ref["samples"])))
        passed += 1
    summary["compared"] = True
    for qn in sel:
        chk = Check(qn, a.rtol, a.atol)
        run_quantity(qn, chk, cand, ref, perm)
        print(chk.report())
        # no element: a failure (nothing compared), unless the robot has no degree of freedom
        # and the quantity is indexed by joint (joint poses: every moving joint, none then)
        empty_ok = not perm and len(ref["samples"]) > 0 and qn != "kinetic_energy" and not qn.startswith("link_")
        ok = chk.ok and (chk.n > 0 or empty_ok)
        summary["checks"].append(chk.summary(ok))
        if ok:
            passed += 1
        else:
            failed += 1
    return finish(passed, failed)


if __name__ == "__main__":
    sys.exit(main())
