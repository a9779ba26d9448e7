"""Scenario keys users meet (config/sim.yaml errors + random): scheduled pulses (absolute and
phase-relative), separate Coulomb / viscous scales, per-joint backlash and dead zone, camera
noise in degrees-equivalent, seeded randomised plants. Real pybullet plants, no mocks."""

import math

import numpy as np
import pytest

from wbrd_sim.measure import render_frame
from wbrd_sim.params import load_sim_params, parse_pulses
from wbrd_sim.plant import Plant
from wbrd_sim.renderer import Renderer


def _plant(errors=None, random=None):
    over = {}
    if errors:
        over["errors"] = errors
    if random:
        over["random"] = random
    return Plant.from_params(load_sim_params(overrides=over))


def test_pulse_spec_parses_and_bad_entries_name_themselves():
    assert parse_pulses("3 0.6 2.0 0.1 absolute; 2 -0.4 1.5 0.1 phase") == (
        (3, 0.6, 2.0, 0.1, "absolute"),
        (2, -0.4, 1.5, 0.1, "phase"),
    )
    assert parse_pulses("") == ()
    with pytest.raises(ValueError, match="'7 0.6 2.0 0.1 absolute'"):
        parse_pulses("7 0.6 2.0 0.1 absolute")
    with pytest.raises(ValueError, match="absolute\\|phase"):
        parse_pulses("3 0.6 2.0 0.1 sometimes")


def test_phase_pulse_fires_relative_to_the_release_and_absolute_one_at_its_time():
    p = _plant({"pulses": "3 0.8 0.2 0.1 phase; 2 -0.5 0.1 0.05 absolute"})
    ref = _plant()  # the same plant without pulses
    try:
        for x in (p, ref):
            x.step(200)  # t = 0.2
        assert p.joint_state()[0][1] != ref.joint_state()[0][1]  # the absolute pulse on joint 2
        for x in (p, ref):
            x.set_pumps([1, 0])  # the front cup is released: a phase starts
        assert p.phase_starts == [pytest.approx(0.2)]
        assert any(abs(x[0] - 0.4) < 1e-9 and x[2] == 2 and x[3] == 0.8 for x in p.pulses)
        d_before = []
        for x in (p, ref):
            x.step(199)  # t = 0.399: before the phase pulse
        d_before = p.joint_state()[1][2] - ref.joint_state()[1][2]
        for x in (p, ref):
            x.step(100)  # during the pulse
        d_during = p.joint_state()[1][2] - ref.joint_state()[1][2]
        assert d_during - d_before > 0.05  # rad/s: +0.8 N m pushed joint 3
    finally:
        p.close()
        ref.close()


def test_friction_scales_and_per_joint_backlash_dead_zone_reach_the_motors():
    p = _plant(
        {
            "coulomb_scale": 2.0,
            "viscous_scale": 0.5,
            "dead_zone": 2.0,
            "joint_dead_zone": [0, 0, 10, 0, 0],
            "backlash_deg": 0.5,
            "joint_backlash_deg": [1.0, 0, 0, 0, 0],
        }
    )
    try:
        m, nominal = p.motors, p.robot.motor
        assert m.coulomb == pytest.approx(2.0 * nominal.coulomb_friction)
        assert m.viscous == pytest.approx(0.5 * nominal.viscous_friction)
        assert m.dead_zone.tolist() == [2.0, 2.0, 12.0, 2.0, 2.0]
        assert np.rad2deg(m.backlash).tolist() == pytest.approx([1.5, 0.5, 0.5, 0.5, 0.5])
        v = m.voltage([11.0, 11.0, 11.0, 11.0, 11.0])
        assert v[2] == 0.0 and v[0] > 0.0  # joint 3's larger dead zone
    finally:
        p.close()


def test_random_plants_are_seeded_and_within_their_ranges():
    a, b, c = (_plant(random={"enabled": True, "seed": s}) for s in (5, 5, 6))
    try:
        assert np.array_equal(a.masses, b.masses) and a.cfg.errors == b.cfg.errors
        assert not np.array_equal(a.masses, c.masses)
        r = a.cfg.random
        assert np.all((a.mass_scale >= r.mass_scale[0]) & (a.mass_scale <= r.mass_scale[1]))
        assert r.camera_noise_deg[0] <= a.cfg.errors.camera_noise_deg <= r.camera_noise_deg[1]
        assert np.all(a.motors.dead_zone <= r.dead_zone[1])
    finally:
        for p in (a, b, c):
            p.close()


def test_pinned_factors_keep_the_full_plants_values_and_nominal_elsewhere():
    from wbrd_sim.randomise import FACTORS, pinned_ranges

    rnd = {"enabled": True, "seed": 1003}
    full = _plant(random=rnd)
    some = _plant(random={**rnd, **pinned_ranges(["dead_zone", "camera_noise"])})
    none = _plant(random={**rnd, **pinned_ranges([])})
    try:
        f, s, n = full.cfg.errors, some.cfg.errors, none.cfg.errors
        # kept: exactly the full plant's draw (the stream is consumed as before)
        assert np.array_equal(some.motors.dead_zone, full.motors.dead_zone)
        assert np.any(full.motors.dead_zone > 1.0)
        assert s.camera_noise_deg == f.camera_noise_deg > 0.0
        # pinned: nominal
        assert np.all(some.mass_scale == 1.0) and not np.all(full.mass_scale == 1.0)
        assert np.all(some.motors.backlash == 0.0) and np.any(full.motors.backlash > 0.0)
        assert s.coulomb_scale == s.viscous_scale == 1.0 != f.coulomb_scale
        # nothing kept: the nominal plant
        assert np.all(none.motors.dead_zone == 0.0) and n.camera_noise_deg == 0.0
        assert n.pulses.strip() == "" and np.all(none.mass_scale == 1.0)
        assert set(pinned_ranges(FACTORS)) == set()
    finally:
        for p in (full, some, none):
            p.close()
    with pytest.raises(ValueError, match="unknown random factor.*known"):
        pinned_ranges(["camera"])


def test_camera_noise_moves_the_drawn_chain_and_restores_the_plant():
    p = _plant()
    try:
        cam = Renderer(p.cfg.camera)
        q0, qd0, _ = p.joint_state()
        clean = render_frame(p, cam, np.random.default_rng(0), 0.0)
        noisy = render_frame(p, cam, np.random.default_rng(0), math.radians(2.0))
        q1, qd1, _ = p.joint_state()
        assert np.array_equal(q0, q1) and np.array_equal(qd0, qd1)
        assert np.count_nonzero(np.any(clean != noisy, axis=2)) > 50  # marker pixels moved
    finally:
        p.close()
