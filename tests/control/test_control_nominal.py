"""The controller's pure-numpy chain model against pybullet on the twin's URDF.

Asserts, for both anchors (mode a: the body chain; mode b: ``make_urdf(reverse=True)`` read
at q_chain = -q_b, see nominal.py), over random poses and rates: D(q) equals pybullet's
``calculateMassMatrix`` and G(q), c(q, qd) + G(q) equal ``calculateInverseDynamics`` with
zero acceleration (relative error < 1e-9), on the URDF the twin loads (``make_urdf`` with
the same masses, cups and markers; its reflected rotor inertia split over the neighbouring
links as the twin does, given to the model as the same link inertia); the controller's model
adds J N^2 on the diagonal instead, by exactly that amount; the model's mass matrix is
symmetric positive definite. pybullet is used here only (the controller does not import it).
"""

import os
import tempfile

import numpy as np
import pybullet as pb
import pytest

from wbrd_common.config import load_robot
from wbrd_common.urdf import make_urdf
from wbrd_control.modes import Anchor
from wbrd_control.nominal import ChainModel

ROBOT = load_robot()
MASSES = np.asarray(ROBOT.link_masses) * np.array([1.1, 0.9, 1.2, 1.0, 0.8, 1.3])  # not the defaults
ROTOR = ROBOT.motor.reflected_inertia


def _pybullet(anchor: Anchor, rotor_split: bool):
    cid = pb.connect(pb.DIRECT)
    text = make_urdf(
        ROBOT,
        reverse=anchor is Anchor.FRONT,
        link_masses=MASSES,
        rotor_inertia=[ROTOR] * 5 if rotor_split else None,
    )
    fd, path = tempfile.mkstemp(suffix=".urdf")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    body = pb.loadURDF(path, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
    os.unlink(path)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    assert pb.getNumJoints(body, physicsClientId=cid) == 5
    return cid, body


def _rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def _twin_model(anchor: Anchor) -> ChainModel:
    """The model with the twin's rotor inertia: half of J N^2 on each neighbouring link."""
    m = ChainModel.from_robot(ROBOT, anchor, MASSES)
    extra = np.zeros(6)
    extra[:5] += ROTOR / 2.0
    extra[1:] += ROTOR / 2.0
    if anchor is Anchor.FRONT:
        extra = extra[::-1]
    return ChainModel(m.lengths, m.masses, m.inertia + extra, 0.0, sign=m.sign)


@pytest.mark.parametrize("anchor", list(Anchor))
@pytest.mark.parametrize("rotor_split", [False, True])
def test_matches_pybullet(anchor, rotor_split):
    cid, body = _pybullet(anchor, rotor_split)
    nominal = ChainModel.from_robot(ROBOT, anchor, MASSES)
    model = (
        _twin_model(anchor)
        if rotor_split
        else ChainModel(nominal.lengths, nominal.masses, nominal.inertia, 0.0, sign=nominal.sign)
    )
    sign = -1.0 if anchor is Anchor.FRONT else 1.0  # q_chain = -q_b in mode b
    rng = np.random.default_rng(7)
    worst = {"D": 0.0, "G": 0.0, "bias": 0.0}
    zero = [0.0] * 5
    try:
        for k in range(40):
            q = rng.uniform(-1.6, 1.6, 5) if k else np.zeros(5)
            qd = rng.uniform(-4.0, 4.0, 5)
            qc, qdc = (sign * q).tolist(), (sign * qd).tolist()
            D_pb = np.array(pb.calculateMassMatrix(body, qc, physicsClientId=cid))
            G_pb = sign * np.array(pb.calculateInverseDynamics(body, qc, zero, zero, physicsClientId=cid))
            B_pb = sign * np.array(pb.calculateInverseDynamics(body, qc, qdc, zero, physicsClientId=cid))
            D, G = model.mass_gravity(q)
            M, bias = model.dynamics(q, qd)
            worst["D"] = max(worst["D"], _rel(D, D_pb), _rel(M, D_pb))
            worst["G"] = max(worst["G"], _rel(G, G_pb))
            worst["bias"] = max(worst["bias"], _rel(bias, B_pb))
            # the controller's nominal model: the rigid body + J N^2 on the diagonal
            Dn, Gn = nominal.mass_gravity(q)
            if not rotor_split:
                np.testing.assert_allclose(Dn - D, ROTOR * np.eye(5), rtol=0, atol=1e-15)
                np.testing.assert_array_equal(Gn, G)
            assert np.allclose(Dn, Dn.T, rtol=0, atol=1e-15) and np.linalg.eigvalsh(Dn).min() > 0
    finally:
        pb.disconnect(physicsClientId=cid)
    assert max(worst.values()) < 1e-9, worst


def test_controller_does_not_need_pybullet():
    """The nominal model is numpy: building the controller's models imports no pybullet."""
    import subprocess
    import sys

    code = (
        "import sys; from wbrd_control import params; from wbrd_control.controller import WbrdController;"
        "p, r = params.load(); c = WbrdController(p, r); c.step(0.0, [0.0] * 5, steady=0.0);"
        "assert 'pybullet' not in sys.modules and 'rclpy' not in sys.modules, 'imported'"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
