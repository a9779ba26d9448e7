"""URDF of the WBRD generated from ``config/robot.yaml`` (one robot description).

The twin loads it into pybullet; the controller's pure-numpy nominal model g(x_a) = D^-1(x_a)
(paper eq. 2, 9; ``wbrd_control.nominal``) is checked against this URDF in tests/control. Geometry:

* ``link_1`` (rear end) .. ``link_6`` (front end), each a box of its length along +x, its
  origin at its rear marker, so ``joint_i`` sits at x = l_i of ``link_i``.
* every joint axis is +y (contract: positive angle = the next link pitches down).
* a suction cup (cylinder) under the middle of each end link; total height link + cup.
* 7 marker discs on the camera-facing side (-y): rear tip, joint 1..5, front tip.

``reverse=True`` builds the chain anchored at the front end (mode b of the paper, Table 1
numbering theta_{2,i}): links in reverse order, every axis +y of the reversed chain's own
frame. That frame faces -x, so its +y is the body's -y, and the reversed chain's angles are
``q_body[::-1]`` WITHOUT a sign flip (the rotation of link i relative to link i+1 about -y
equals that of link i+1 relative to link i about +y). The contract's mode-b numbering
(``contract.reverse_numbering``: reverse order AND flip signs) therefore reads this model at
``-q_b``: D_b(q_b) = D_rev(-q_b), G_b(q_b) = -G_rev(-q_b) (see wbrd_control.nominal).
"""

from __future__ import annotations

from html import escape  # (xml.sax.saxutils pulls in urllib.request: 40 ms of start-up)
from typing import Optional, Sequence

import numpy as np

from .config import RobotConfig


def _box_inertia(m: float, x: float, y: float, z: float):
    return (m * (y * y + z * z) / 12.0, m * (x * x + z * z) / 12.0, m * (x * x + y * y) / 12.0)


def make_urdf(
    robot: RobotConfig,
    *,
    reverse: bool = False,
    link_masses: Optional[Sequence[float]] = None,
    link_lengths: Optional[Sequence[float]] = None,
    cups: bool = True,
    markers: bool = True,
    name: str = "wbrd",
    rotor_inertia: Optional[Sequence[float]] = None,
) -> str:
    """The URDF text. ``link_masses`` / ``link_lengths`` override config (body order).

    ``rotor_inertia`` (optional, per body joint, kg m^2 at the output, e.g. J N^2 from
    ``RobotConfig.motor.reflected_inertia``): half of each joint's reflected rotor inertia is
    added to each of its two neighbouring links, to ixx AND iyy (pybullet silently zeroes an
    inertia tensor that breaks the triangle inequality). The split is symmetric, so the same
    option gives the same model for ``reverse=True``, and the moving side of every joint
    carries some rotor inertia whichever end is anchored (an explicit back-EMF damper on a
    bare end link is unstable at 1 kHz). Default None = no rotor inertia (unchanged output).
    """
    lengths = np.asarray(link_lengths if link_lengths is not None else robot.link_lengths, float)
    masses = np.asarray(link_masses if link_masses is not None else robot.link_masses, float)
    colours = list(robot.marker_colours)
    lower, upper = robot.lower.copy(), robot.upper.copy()
    extra = np.zeros(6)
    if rotor_inertia is not None:
        ri = np.asarray(rotor_inertia, float)
        if ri.shape != (5,) or np.any(ri < 0) or not np.all(np.isfinite(ri)):
            raise ValueError("rotor_inertia must be 5 finite values >= 0 (body joint order)")
        extra[:5] += ri / 2.0
        extra[1:] += ri / 2.0
    order = list(range(6))
    if reverse:
        order = order[::-1]
        colours = colours[::-1]
        # joint k of the reversed chain is body joint 6-k, same sign (see the docstring).
        lower, upper = lower[::-1], upper[::-1]
    w, h = robot.link_width, robot.link_height
    m = robot.motor
    torque_limit = m.stall_torque
    speed_limit = m.supply_voltage / (m.back_emf_constant * m.gear_ratio)
    out = [f'<?xml version="1.0"?>\n<robot name="{escape(name)}">']
    for c in sorted(set(colours)):
        r, g, b = robot.marker_rgb[c]
        out.append(f'  <material name="{c}"><color rgba="{r} {g} {b} 1"/></material>')
    out.append('  <material name="pla"><color rgba="0.85 0.85 0.8 1"/></material>')
    out.append('  <material name="cup"><color rgba="0.15 0.15 0.15 1"/></material>')
    for k, i in enumerate(order):
        L, M = lengths[i], masses[i]
        ixx, iyy, izz = _box_inertia(M, L, w, h)
        ixx, iyy = ixx + extra[i], iyy + extra[i]
        lk = f"link_{k + 1}"
        out.append(f'  <link name="{lk}">')
        out.append(
            f'    <inertial><origin xyz="{L / 2} 0 0"/><mass value="{M}"/>'
            f'<inertia ixx="{ixx:.9g}" ixy="0" ixz="0" iyy="{iyy:.9g}" iyz="0" izz="{izz:.9g}"/></inertial>'
        )
        out.append(
            f'    <visual><origin xyz="{L / 2} 0 0"/><geometry><box size="{L} {w} {h}"/></geometry>'
            f'<material name="pla"/></visual>'
        )
        out.append(
            f'    <collision><origin xyz="{L / 2} 0 0"/><geometry><box size="{L} {w} {h}"/></geometry></collision>'
        )
        is_end = k in (0, 5)
        if cups and is_end:
            cz = -(h / 2.0 + robot.cup_height / 2.0)
            cyl = f'<cylinder radius="{robot.cup_radius}" length="{robot.cup_height}"/>'
            out.append(
                f'    <visual><origin xyz="{L / 2} 0 {cz}"/><geometry>{cyl}</geometry><material name="cup"/></visual>'
            )
            out.append(f'    <collision><origin xyz="{L / 2} 0 {cz}"/><geometry>{cyl}</geometry></collision>')
        if markers:
            disc = f'<cylinder radius="{robot.marker_radius}" length="0.002"/>'
            y = -(w / 2.0 + 0.0011)
            # marker at this link's rear end only for the first link (rear tip), at its
            # front end for every link (joint k+1, or the front tip for the last link).
            spots = [(0.0, colours[0])] if k == 0 else []
            spots.append((L, colours[k + 1]))
            for x, col in spots:
                out.append(
                    f'    <visual><origin xyz="{x} {y} 0" rpy="1.5707963 0 0"/>'
                    f'<geometry>{disc}</geometry><material name="{col}"/></visual>'
                )
        out.append('  </link>')
        if k < 5:
            j = f"joint_{k + 1}"
            out.append(
                f'  <joint name="{j}" type="revolute"><parent link="{lk}"/><child link="link_{k + 2}"/>'
                f'<origin xyz="{L} 0 0"/><axis xyz="0 1 0"/>'
                f'<limit lower="{lower[k]:.9g}" upper="{upper[k]:.9g}" effort="{torque_limit:.6g}" velocity="{speed_limit:.6g}"/>'
                f'</joint>'
            )
    out.append('</robot>\n')
    return "\n".join(out)


def base_height(robot: RobotConfig) -> float:
    """z of the link centre line when the cups stand on the floor (z = 0)."""
    return robot.cup_height + robot.link_height / 2.0
