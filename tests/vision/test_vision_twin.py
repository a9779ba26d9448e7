"""The twin's rendered images against its ground truth over a whole gait: RMS <= 1 deg at
320x240, in the contract's sign (issue 5, "Must show" 2).

Two renderers: the twin's own ``wbrd_sim.renderer.render_pose`` and pybullet driven directly (tests/vision/twin_render.py: the project's URDF, base
on the floor, config/sim.yaml's camera), so the test stands on its own."""

import numpy as np
import pytest

from twin_render import TwinCamera, gait_poses
from wbrd_sim import renderer
from wbrd_vision.pipeline import MarkerPipeline


@pytest.fixture(scope="module")
def cam():
    c = TwinCamera()
    yield c
    c.close()


def test_twin_package_renderer_gait(cfg):
    pipe = MarkerPipeline(cfg)
    errs = []
    for q, _ in gait_poses(24):
        img, marker_px = renderer.render_pose(q, 320, 240)
        m = pipe.process(img)
        assert np.all(np.isfinite(m.angles)) and m.side == 1
        assert np.abs(m.points - marker_px).max() < 0.6  # centroids vs the twin's projection
        errs.append(np.degrees(m.angles - q))
    rms = float(np.sqrt(np.mean(np.square(errs))))
    print(f"wbrd_sim.renderer gait: rms {rms:.3f} deg")
    assert rms <= 1.0


def test_twin_gait_rms_below_one_degree(cfg, cam):
    assert (cam.width, cam.height) == (320, 240)
    pipe = MarkerPipeline(cfg)
    errs = []
    poses = gait_poses(24)
    for q, pitch in poses:
        m = pipe.process(cam.render(q, pitch))
        assert np.all(np.isfinite(m.angles)), np.degrees(q)
        assert m.side == 1  # the twin's camera sees the robot's right side
        errs.append(np.degrees(m.angles - q))
    e = np.array(errs)
    rms = float(np.sqrt(np.mean(e**2)))
    print(f"twin gait: rms {rms:.3f} deg, max {np.abs(e).max():.3f} deg over {len(poses)} frames")
    assert rms <= 1.0
    # the contract's sign: the arch's joint 3 is +80 deg (next link pitches down), joint 1 -40
    mid = pipe.process(cam.render(np.radians([-40.0, 0.0, 80.0, 0.0, -40.0])))
    assert np.degrees(mid.angles[2]) == pytest.approx(80.0, abs=2.0)
    assert np.degrees(mid.angles[0]) == pytest.approx(-40.0, abs=2.0)


def test_twin_single_joint_signs(cfg, cam):
    """Each joint alone at +-30 deg (front part of the chain lifted or lowered)."""
    for j in range(5):
        for a in (-30.0, 30.0):
            q = np.zeros(5)
            q[j] = np.radians(a)
            # lowering the front below the floor is fine for a renderer
            m = MarkerPipeline(cfg, tracking=False).process(cam.render(q))
            assert np.degrees(m.angles[j]) == pytest.approx(a, abs=1.5), (j, a, np.degrees(m.angles))
