"""What the twin measures at a tick, shared by the graph's twin node (sim_node) and the
in-process runner (inprocess), so both draw the same random numbers in the same order.

* ``measurement: image``: the dolly follows the chain, then the frame is rendered. With
  ``errors.camera_noise_deg`` > 0 the chain is drawn at ``q + n`` (n ~ N(0, sigma) per
  joint, rad, from the measurement stream) and put back exactly afterwards: camera noise in
  degrees-equivalent, i.e. the markers move in the image as if every joint angle were off
  by n (a stand-in for marker-centroid jitter of a real camera, where the pipeline's own
  error at 320x240 adds to it). The image noise ``camera.noise_std`` (counts) is drawn after.
* ``measurement: joint_states``: ground truth + N(0, ``noise_std_deg``).
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb


def render_frame(plant, camera, rng: np.random.Generator, angle_noise: float) -> np.ndarray:
    """The camera frame of the plant now (HxWx3 uint8), the chain drawn with Gaussian joint
    noise ``angle_noise`` rad (0 = none; the plant's state is restored bit for bit)."""
    camera.follow(plant.marker_points())  # dolly mode: keep the chain in view
    if angle_noise <= 0:
        return camera.render(plant.cid, rng, plant)
    c, b = plant.cid, plant.body
    states = pb.getJointStates(b, plant.joints, physicsClientId=c)
    noise = rng.normal(0.0, angle_noise, len(plant.joints))
    for j, s, n in zip(plant.joints, states, noise):
        pb.resetJointState(b, j, s[0] + float(n), s[1], physicsClientId=c)
    try:
        return camera.render(c, rng, plant)
    finally:
        for j, s in zip(plant.joints, states):
            pb.resetJointState(b, j, s[0], s[1], physicsClientId=c)


def joint_noise_rad(cfg) -> float:
    """``noise_std_deg`` (joint_states measurement) in rad."""
    return math.radians(cfg.noise_std_deg)


def camera_noise_rad(cfg) -> float:
    """``errors.camera_noise_deg`` (image measurement) in rad."""
    return math.radians(getattr(cfg.errors, "camera_noise_deg", 0.0))
