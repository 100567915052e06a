"""URDF generation from RobotParams (the pinned chain of ``chain.py``).

The URDF's root link is the stance toe; the toe's spherical joint is three revolute joints (yaw,
pitch, roll) with massless links between them. Pinocchio loads it pinned (9 DoF) or, with a 3-D
translation root joint, in the extended coordinates used by the impact map
(docs/architecture.md §2).
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from .params import RobotParams
from .chain import build_chain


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
