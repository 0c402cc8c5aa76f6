"""Minimal URDF structure reader (standard library only).

Shared by make_inputs.py and pinocchio_ref.py. Reads only what the dynamics
schema needs: link names, joints (name, type, parent, child, limits) in
document order, the root link and the leaf links.
"""

import math
import xml.etree.ElementTree as ET

MOVING_TYPES = ("revolute", "continuous", "prismatic")


def _vec(el, attr, default):
    if el is None or el.get(attr) is None:
        return list(default)
    return [float(x) for x in el.get(attr).split()]


class Joint:
    def __init__(self, name, jtype, parent, child, lower, upper, mimic, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=(1, 0, 0)):
        self.name = name
        self.type = jtype
        self.parent = parent
        self.child = child
        self.lower = lower  # None when absent
        self.upper = upper
        self.mimic = mimic  # name of the mimicked joint, or None
        self.xyz = list(xyz)  # <origin>
        self.rpy = list(rpy)
        self.axis = list(axis)  # <axis>, URDF default (1, 0, 0)

    def sample_range(self):
        """Range used to draw q: the URDF position limits, or [-pi, pi] for
        continuous joints and joints without a usable <limit>."""
        if self.type == "continuous":
            return (-math.pi, math.pi)
        lo, hi = self.lower, self.upper
        if lo is None or hi is None or not (hi > lo):
            return (-math.pi, math.pi)
        return (lo, hi)


class Urdf:
    def __init__(self, path):
        root = ET.parse(path).getroot()
        if root.tag != "robot":
            raise ValueError("%s: root element is <%s>, not <robot>" % (path, root.tag))
        self.name = root.get("name")
        # Only direct children: <link>/<joint> inside e.g. <gazebo> are not part
        # of the kinematic tree. Comments are dropped by ElementTree.
        self.link_names = [l.get("name") for l in root.findall("link")]
        # inertials: link -> (mass, xyz, rpy, [ixx, ixy, ixz, iyy, iyz, izz]); absent = massless
        self.inertials = {}
        for l in root.findall("link"):
            ine = l.find("inertial")
            if ine is None:
                continue
            org = ine.find("origin")
            mass = float(ine.find("mass").get("value"))
            I = ine.find("inertia")
            self.inertials[l.get("name")] = (
                mass,
                _vec(org, "xyz", (0, 0, 0)),
                _vec(org, "rpy", (0, 0, 0)),
                [float(I.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")],
            )
        self.joints = []
        for j in root.findall("joint"):
            lim = j.find("limit")
            lower = upper = None
            if lim is not None:
                # URDF: lower/upper default to 0 when the attribute is missing.
                lower = float(lim.get("lower", "0"))
                upper = float(lim.get("upper", "0"))
            mim = j.find("mimic")
            org = j.find("origin")
            self.joints.append(
                Joint(
                    j.get("name"),
                    j.get("type"),
                    j.find("parent").get("link"),
                    j.find("child").get("link"),
                    lower,
                    upper,
                    mim.get("joint") if mim is not None else None,
                    _vec(org, "xyz", (0, 0, 0)),
                    _vec(org, "rpy", (0, 0, 0)),
                    _vec(j.find("axis"), "xyz", (1, 0, 0)),
                )
            )
        bad = [j for j in self.joints if j.type not in MOVING_TYPES + ("fixed",)]
        if bad:
            raise ValueError(
                "%s: unsupported joint type(s): %s"
                % (path, ", ".join("%s (%s)" % (j.name, j.type) for j in bad))
            )
        children = {j.child for j in self.joints}
        parents = {j.parent for j in self.joints}
        roots = [l for l in self.link_names if l not in children]
        if len(roots) != 1:
            raise ValueError("%s: expected exactly one root link, found %r" % (path, roots))
        self.root_link = roots[0]
        # Leaf links: links that are not the parent of any joint, document order.
        self.leaf_links = [l for l in self.link_names if l not in parents]

    @property
    def moving_joints(self):
        return [j for j in self.joints if j.type in MOVING_TYPES]
