"""URDF generation from RobotParams (the pinned chain of ``chain.py``).

The URDF's root link is the stance toe; the toe's spherical joint is three revolute joints (yaw,
pitch, roll) with massless links between them. Pinocchio loads it pinned (9 DoF) or, with a 3-D
translation root joint, in the extended coordinates used by the impact map
(docs/architecture.md §2).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import ConfigError
from .chain import build_chain
from .params import RobotParams


def _v(t) -> str:
    return " ".join(repr(float(x)) for x in t)


def urdf_string(params: RobotParams, side: int = 1, name: str = "driftless_biped") -> str:
    """The URDF text of the biped in stance ``side`` (+1 left, -1 right)."""
    ch = build_chain(params, side)
    out = ['<?xml version="1.0"?>', f"<robot name={quoteattr(name)}>", '  <link name="stance_toe"/>']
    parent = "stance_toe"
    for j in ch.joints:
        b = j.body
        if b is None:
            out.append(f'  <link name="{j.child}"/>')
        else:
            ixx, iyy, izz = b.inertia
            out += [
                f'  <link name="{j.child}">',
                "    <inertial>",
                f'      <origin xyz="{_v(b.com)}" rpy="0 0 0"/>',
                f'      <mass value="{b.mass!r}"/>',
                f'      <inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>',
                "    </inertial>",
                "  </link>",
            ]
        out += [
            f'  <joint name="{j.name}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{j.child}"/>',
            f'    <origin xyz="{_v(j.origin)}" rpy="0 0 0"/>',
            f'    <axis xyz="{_v(j.axis)}"/>',
            '    <limit lower="-1e3" upper="1e3" effort="1e6" velocity="1e6"/>',
            "  </joint>",
        ]
        parent = j.child
    for fname, (link, off) in ch.frames.items():
        out += [
            f'  <link name="{fname}"/>',
            f'  <joint name="{fname}_fixed" type="fixed">',
            f'    <parent link="{link}"/>',
            f'    <child link="{fname}"/>',
            f'    <origin xyz="{_v(off)}" rpy="0 0 0"/>',
            "  </joint>",
        ]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _floats(text: str | None, n: int, what: str) -> tuple[float, ...]:
    try:
        v = tuple(float(x) for x in (text or "").split())
    except ValueError:
        v = ()
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise ConfigError(f"{what}: expected {n} finite numbers, got {text!r}", what)
    return v


def params_from_urdf(path: str | Path, gravity: float = RobotParams().gravity) -> RobotParams:
    """Robot parameters from a URDF of this structure (as ``driftless urdf`` writes it).

    The joints q1..q9 must have the names, types, axes and parent/child links of ``chain.py``;
    lengths come from the joint origins, hip width from the swing hip's offset, masses, CoM
    fractions and principal inertias from the links, and stance and swing legs must agree. A URDF
    holds no gravity: ``gravity`` is used.

    Args:
        path: the URDF file.
        gravity: m/s^2.
    Returns:
        RobotParams (validated against the physical envelope).
    Raises:
        ConfigError: an unreadable file, or one line saying how the URDF differs from this structure.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such file", str(p))
    try:
        root = ET.fromstring(p.read_bytes())
    except ET.ParseError as exc:
        raise ConfigError(f"{p}: not valid XML ({exc})", str(p)) from None
    if root.tag != "robot":
        raise ConfigError(f"{p}: not a URDF (root element <{root.tag}>, expected <robot>)", str(p))
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {link.get("name"): link for link in root.findall("link")}
    ref = build_chain(RobotParams())
    try:
        return _params(p, joints, links, ref, gravity)
    except ConfigError as exc:
        raise ConfigError(f"{p}: not a URDF of this biped's structure: {exc}", str(p)) from None


def _structure(ref_urdf: str) -> tuple[set[str], set[str], set[str]]:
    """(joint names, link names, links that carry mass) of a URDF that ``urdf_string`` wrote."""
    root = ET.fromstring(ref_urdf)
    massive = {ln.get("name") for ln in root.findall("link") if ln.find("inertial") is not None}
    return {j.get("name") for j in root.findall("joint")}, {ln.get("name") for ln in root.findall("link")}, massive


def _params(p, joints, links, ref, gravity) -> RobotParams:
    ref_joints, ref_links, massive = _structure(urdf_string(RobotParams()))
    missing = [j.name for j in ref.joints if j.name not in joints]
    if missing:
        raise ConfigError(f"missing joint(s) {missing} (expected {[j.name for j in ref.joints]})")
    extra_j, extra_l = sorted(set(joints) - ref_joints), sorted(set(links) - ref_links)
    if extra_j or extra_l:
        what = "; ".join(x for x in (f"joint(s) {extra_j}" if extra_j else "", f"link(s) {extra_l}" if extra_l else "")
                         if x)
        raise ConfigError(f"it has {what} that this biped lacks (9 joints, the links of driftless urdf)")
    for name in sorted(ref_links - massive):
        inert = links[name].find("inertial") if name in links else None
        if inert is not None and inert.find("mass") is not None and float(inert.find("mass").get("value", "0")) != 0:
            raise ConfigError(f"link {name} carries mass, but in this structure it is a massless frame")
    parent = "stance_toe"
    origins, bodies = {}, {}
    for j in ref.joints:
        e = joints[j.name]
        if e.get("type") != "revolute":
            raise ConfigError(f"joint {j.name} is {e.get('type')!r}, expected 'revolute'")
        got = (e.find("parent").get("link") if e.find("parent") is not None else None,
               e.find("child").get("link") if e.find("child") is not None else None)
        if got != (parent, j.child):
            raise ConfigError(f"joint {j.name} connects {got[0]} -> {got[1]}, expected {parent} -> {j.child}")
        axis = _floats(e.find("axis").get("xyz") if e.find("axis") is not None else None, 3, f"{j.name} axis")
        if not np.allclose(axis, j.axis, atol=1e-9):
            raise ConfigError(f"joint {j.name} has axis {list(axis)}, expected {list(j.axis)}")
        o = e.find("origin")
        origins[j.name] = _floats(o.get("xyz") if o is not None else "0 0 0", 3, f"{j.name} origin")
        if o is not None and not np.allclose(_floats(o.get("rpy") or "0 0 0", 3, f"{j.name} rpy"), 0.0):
            raise ConfigError(f"joint {j.name} has a rotated origin (rpy), expected none")
        if j.body is not None:
            bodies[j.child] = _inertial(links.get(j.child), j.child)
        parent = j.child
    n = [j.name for j in ref.joints]
    lt, lf = origins[n[3]][2], origins[n[4]][2]
    w = -origins[n[6]][1]
    side = 1.0 if w >= 0 else -1.0
    w = abs(w)
    (mt, ct_t, it), (mf, cf_f, if_) = bodies["stance_tibia"], bodies["stance_femur"]
    (mto, cto, ito) = bodies["torso"]
    for leg, (m, c, i), (m2, c2, i2) in (("tibia", bodies["stance_tibia"], bodies["swing_tibia"]),
                                         ("femur", bodies["stance_femur"], bodies["swing_femur"])):
        if not (np.isclose(m, m2) and np.allclose(i, i2)):
            raise ConfigError(f"the stance and swing {leg}s differ in mass or inertia")
    vals = dict(femur_length=lf, femur_mass=mf, femur_inertia=if_, femur_com_fraction=1.0 - cf_f[2] / lf,
                tibia_length=lt, tibia_mass=mt, tibia_inertia=it, tibia_com_fraction=1.0 - ct_t[2] / lt,
                torso_mass=mto, torso_com_height=cto[2], torso_inertia=ito, hip_width=w, gravity=gravity)
    vals = {k: (tuple(round(x, 12) for x in v) if isinstance(v, tuple) else round(float(v), 12))
            for k, v in vals.items()}
    params = RobotParams.from_dict(vals)
    expect = build_chain(params, int(side))
    for j, e in zip(expect.joints, ref.joints):
        if not np.allclose(origins[j.name], j.origin, atol=1e-9):
            raise ConfigError(f"joint {j.name} sits at {list(origins[j.name])}, but this structure puts it at "
                              f"{list(j.origin)}")
        if j.body is not None:
            m, c, i = bodies[j.child]
            if not np.allclose(c, j.body.com, atol=1e-9):
                raise ConfigError(f"link {j.child} has its CoM at {list(c)}, but this structure puts it at "
                                  f"{list(j.body.com)}")
    for e in ET.fromstring(urdf_string(params, int(side))).findall("joint"):  # the fixed frames too
        got = joints[e.get("name")]
        for tag in ("parent", "child"):
            if (got.find(tag).get("link") if got.find(tag) is not None else None) != e.find(tag).get("link"):
                raise ConfigError(f"joint {e.get('name')}'s {tag} is not {e.find(tag).get('link')}")
        o = got.find("origin")
        xyz = _floats(o.get("xyz") if o is not None else "0 0 0", 3, f"{e.get('name')} origin")
        if got.get("type") != e.get("type") or not np.allclose(xyz, _floats(e.find("origin").get("xyz"), 3, ""),
                                                                 atol=1e-9):
            raise ConfigError(f"joint {e.get('name')} is not where (or what) this structure puts it")
    return params


def _inertial(link, name):
    if link is None or link.find("inertial") is None:
        raise ConfigError(f"link {name} has no <inertial>")
    inert = link.find("inertial")
    m = _floats(inert.find("mass").get("value") if inert.find("mass") is not None else None, 1, f"{name} mass")[0]
    o = inert.find("origin")
    com = _floats(o.get("xyz") if o is not None else "0 0 0", 3, f"{name} CoM")
    if o is not None and not np.allclose(_floats(o.get("rpy") or "0 0 0", 3, f"{name} CoM rpy"), 0.0):
        raise ConfigError(f"link {name}'s inertia frame is rotated (rpy), expected principal axes on the link axes")
    ie = inert.find("inertia")
    if ie is None:
        raise ConfigError(f"link {name} has no <inertia>")
    try:
        I = {k: float(ie.get(k, "0")) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    except ValueError:
        raise ConfigError(f"link {name}: inertia values must be numbers") from None
    if any(abs(I[k]) > 1e-12 for k in ("ixy", "ixz", "iyz")):
        raise ConfigError(f"link {name} has products of inertia, expected principal axes on the link axes")
    return m, com, (I["ixx"], I["iyy"], I["izz"])


def load_robot(path: str | Path | None) -> RobotParams:
    """RobotParams from a TOML file or a URDF of this structure (``.urdf``), or the defaults.

    Args:
        path: a TOML or URDF file, or None for the defaults.
    Returns:
        RobotParams.
    """
    if path is None:
        return RobotParams()
    p = Path(path)
    if p.suffix.lower() == ".urdf":
        return params_from_urdf(path)
    if p.is_file() and p.read_bytes()[:200].lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"<"):
        head = p.read_bytes()[:2000]
        if b"<mujoco" in head:
            raise ConfigError(f"{p}: an MJCF (MuJoCo) model; --robot takes robot parameters (.toml) or a URDF of "
                              "this biped (.urdf, as driftless urdf writes it)", str(p))
        return params_from_urdf(path)  # XML: a URDF, whatever its suffix
    return RobotParams.from_toml(path)
