"""Chain geometry, sign convention, assignment, rebuild, configuration errors (no images)."""

import numpy as np
import pytest

from synth import L, chain_points
from wbrd_common.config import ConfigError
from wbrd_vision import chain
from wbrd_vision.params import load_vision_config
from wbrd_vision.pipeline import MarkerPipeline


def test_wrap_range_is_half_open():
    a = chain.wrap([np.pi, -np.pi, 3 * np.pi, 0.0, -3.5, 3.5, 2 * np.pi + 0.1])
    assert np.all(a > -np.pi) and np.all(a <= np.pi)
    assert a[0] == pytest.approx(np.pi) and a[1] == pytest.approx(np.pi)
    assert a[6] == pytest.approx(0.1)


def test_sign_convention_right_side_clockwise_is_positive():
    # camera on the robot's right: rear left, front right, v down. Link 2 turns clockwise on
    # screen (its far end lower = larger v): joint 1 must be positive (next link pitches down).
    p = np.array([[0, 0], [100, 0], [100 + 100 * np.cos(0.3), 100 * np.sin(0.3)]], float)
    p = np.vstack([p, p[-1] + [[100, 30], [200, 60], [300, 90], [400, 120]]])
    th = chain.joint_angles(p, side=1)
    assert th[0] == pytest.approx(0.3)
    # the mirror image (camera on the other side) reads the same robot pose: same angles
    m = p.copy()
    m[:, 0] = -m[:, 0]
    assert chain.decide_side(m, 1.0, L) == -1 and chain.decide_side(p, 1.0, L) == 1
    assert chain.joint_angles(m, side=-1) == pytest.approx(th)


def test_atan2_handles_vertical_and_backward_links():
    th = np.radians([60.0, 60.0, -30.0, 80.0, 50.0])  # link 3 points up-left, past vertical
    p = chain_points(th, (0, 0), np.radians(-30.0), 500.0)
    assert np.any(np.abs(chain.link_angles(p)) > np.pi / 2)
    assert chain.joint_angles(p, 1) == pytest.approx(th)
    v = chain_points(np.radians([90.0, -90.0, 0, 0, 0]), (0, 0), 0.0, 500.0)  # exactly vertical link 2
    assert chain.joint_angles(v, 1) == pytest.approx(np.radians([90.0, -90.0, 0, 0, 0]))


def test_assignment_from_colours_and_lengths_only(cfg):
    rng = np.random.default_rng(3)
    seq = np.array([cfg.palette.index(c) for c in cfg.colours])
    for _ in range(50):
        th = rng.uniform(0.7 * cfg.lower, 0.7 * cfg.upper)
        p = chain_points(th, (300, 300), rng.uniform(-1, 1), 400.0)
        perm = rng.permutation(7)  # blobs arrive in any order
        fit = chain.fit_chain(p[perm], seq[perm], cfg, None, len(cfg.palette))
        assert fit is not None and np.all(perm[fit.index] == np.arange(7))
        assert fit.scale == pytest.approx(400.0, rel=1e-6)


def test_circle_intersection_and_rebuild_prior(cfg):
    th = np.radians([10.0, 30.0, -40.0, 20.0, 0.0])
    p = chain_points(th, (100, 300), 0.0, 500.0)
    s1, s2 = chain.circle_intersections(p[1], 500 * L[1], p[3], 500 * L[2])
    assert min(np.hypot(*(s1 - p[2])), np.hypot(*(s2 - p[2]))) < 1e-6
    hidden = p.copy()
    hidden[2] = np.nan
    # the prior's sign picks the branch: the true marker, its angle, a small spread ...
    q, ang, sig = chain.rebuild_joint(
        hidden, 2, 500.0, cfg, 0.001, 0.1, 1, (np.radians(25.0), np.radians(5.0) ** 2)
    )
    assert q == pytest.approx(p[2], abs=0.05) and np.degrees(abs(ang - th[1])) < 0.1 and np.degrees(sig) < 1.0
    # ... the opposite prior picks the mirror solution; no prior: no choice
    q2, ang2, _ = chain.rebuild_joint(
        hidden, 2, 500.0, cfg, 0.001, 0.1, 1, (np.radians(-25.0), np.radians(5.0) ** 2)
    )
    assert np.hypot(*(q2 - p[2])) > 10 and ang2 < 0
    assert chain.rebuild_joint(hidden, 2, 500.0, cfg, 0.001, 0.1, 1, None)[0] is None
    # a prior that cannot tell the branches apart: a wide posterior
    _, _, sig = chain.rebuild_joint(hidden, 2, 500.0, cfg, 0.001, 0.1, 1, (0.0, np.radians(60.0) ** 2))
    assert 3 * np.degrees(sig) > cfg.chain.rebuild_max_err_deg
    # nearly straight: the intersection is ill-posed, the prior carries the angle
    st = chain_points(np.radians([0.0, 2.0, 0.0, 0.0, 0.0]), (100, 300), 0.0, 500.0)
    st[2] = np.nan
    _, ang, sig = chain.rebuild_joint(
        st, 2, 500.0, cfg, 0.001, 0.1, 1, (np.radians(2.5), np.radians(0.5) ** 2)
    )
    assert abs(np.degrees(ang) - 2.0) < 1.0 and np.degrees(sig) < 0.6


def test_joint_filter_follows_a_constant_rate(cfg):
    f = chain.JointFilter(cfg)
    for i in range(5):
        f.predict()
        f.update(0, np.radians(10.0 - 2.0 * i), np.radians(0.1) ** 2)
    for _ in range(5):  # unmeasured: the rate carries on, the spread grows
        f.predict()
    mu, var = f.prior(0)
    assert abs(np.degrees(mu) - (10.0 - 2.0 * 9)) < 0.5 and np.degrees(np.sqrt(var)) > 0.3
    for _ in range(int(cfg.chain.rebuild_max_age)):
        f.predict()
    assert f.prior(0) is None  # forgotten


def test_config_errors_are_clear():
    with pytest.raises(ConfigError, match="overlap"):
        load_vision_config(overrides={"hsv": {"green": [20, 90]}})
    with pytest.raises(ConfigError, match="hsv.blue"):
        load_vision_config(overrides={"hsv": {"blue": [100]}})
    with pytest.raises(ConfigError, match="literal rule"):
        load_vision_config(overrides={"literal": {"orange": "B<10"}})


def test_bad_images_give_nan_with_a_clear_reason(cfg):
    """The pipeline never raises on a frame (issue 13): check_image says what is wrong, and
    process() turns that into all-NaN angles with the reason."""
    from wbrd_vision.pipeline import check_image

    pipe = MarkerPipeline(cfg)
    for bad in (
        np.zeros((480, 640), np.uint8),
        np.zeros((480, 640, 3), np.float32),
        "image",
        np.zeros((4, 4, 3), np.uint8),
        None,
        np.zeros((480, 640, 4), np.uint8),
    ):
        with pytest.raises(ValueError, match="image"):
            check_image(bad)
        m = pipe.process(bad)
        assert np.all(np.isnan(m.angles)) and m.reason.startswith("bad image:"), m.reason


def test_empty_frame_gives_all_nan(cfg):
    m = MarkerPipeline(cfg).process(np.full((240, 320, 3), 128, np.uint8))
    assert np.all(np.isnan(m.angles))
